"""Conservation laws of the time integration."""

import numpy as np
from helpers import constant_box_steps, engine_params

from biaxial.dem.simulation import Simulation
from engine_settings import engine, random_start


def jammed_ish_state(seed, p, velocity):
    """A random dilute start, isotropically squeezed into contact, with random velocities."""
    state = random_start(p, seed)
    factor = np.sqrt(0.5 / 0.86)  # area fraction 0.5 -> 0.86: many contacts, modest overlaps
    state.x *= factor
    state.y *= factor
    state.Lx *= factor
    state.Ly *= factor
    rng = np.random.default_rng(seed)
    state.vx[:], state.vy[:] = rng.normal(0, velocity, (2, state.n))
    return state


def momentum(sim):
    s = sim.state
    return np.array([np.sum(s.vx / s.inv_mass), np.sum(s.vy / s.inv_mass)])


def total_energy(sim):
    m = sim.measure()
    return m["kinetic_energy"] + m["elastic_energy"]


def test_momentum_is_conserved_without_background_damping():
    p = engine_params(**{"gamma_b": 0.0, "n_particles": 300, "prepare.packing_fraction": 0.5})
    sim = Simulation(jammed_ish_state(1, p, 0.05), engine(p))
    scale = np.sum(np.hypot(sim.state.vx, sim.state.vy) / sim.state.inv_mass)
    before = momentum(sim)
    constant_box_steps(sim, 3000)
    assert sim.neighbours.n_builds > 1
    assert sim.measure()["n_contacts"] > 100
    np.testing.assert_allclose(momentum(sim), before, rtol=0, atol=1e-12 * scale)


def test_background_damping_removes_momentum_at_its_rate():
    """With gamma_b alone the total momentum decays as exp(-gamma_b t / m) for equal masses.

    Each explicit half kick multiplies v by (1 - c), c = dt gamma_b / 2m, instead of exp(-c):
    a relative error of c^2 per step, so n c^2 after n steps (first order in dt).
    """
    p = engine_params(**{"gamma_b": 0.05, "gamma_p": 0.0, "n_particles": 300,
                         "r_min": 5e-3, "r_max": 5e-3 * (1 + 1e-9), "prepare.packing_fraction": 0.3})
    state = random_start(p, 2)
    state.vx[:] = 0.02
    state.vy[:] = -0.01
    sim = Simulation(state, engine(p))
    before = momentum(sim)
    constant_box_steps(sim, 4000)
    mass = 1.0 / sim.state.inv_mass[0]
    expected = before * np.exp(-p["gamma_b"] * sim.time / mass)
    c = sim.dt * p["gamma_b"] / (2 * mass)
    discretisation = 4000 * c**2
    assert discretisation < 1e-3
    np.testing.assert_allclose(momentum(sim), expected, rtol=1.5 * discretisation)


def energy_error(dt_fraction):
    p = engine_params(**{"gamma_b": 0.0, "gamma_p": 0.0, "n_particles": 300,
                         "dt_fraction": dt_fraction, "prepare.packing_fraction": 0.5})
    sim = Simulation(jammed_ish_state(3, p, 0.02), engine(p))
    e0 = total_energy(sim)
    n_steps = round(0.004 / sim.dt)
    worst = 0.0
    for _ in range(20):
        constant_box_steps(sim, n_steps // 20)
        worst = max(worst, abs(total_energy(sim) - e0))
    return worst / e0


def test_energy_is_conserved_to_second_order_without_damping():
    errors = [energy_error(f) for f in (0.04, 0.02, 0.01)]
    assert errors[1] < 1e-3
    ratios = [a / b for a, b in zip(errors[:-1], errors[1:], strict=True)]
    assert all(3.0 < q < 5.0 for q in ratios), (errors, ratios)
