"""Two smallest discs colliding head-on against the analytic linear spring-dashpot."""

import math

import numpy as np
import pytest
from helpers import constant_box_steps, engine_params

from biaxial import params
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import make_state


def analytic_collision(p):
    """Contact duration and restitution of two equal discs of mass m (reduced mass m/2)."""
    m = p["density"] * math.pi * p["r_min"] ** 2
    m_red = m / 2
    omega0_sq = p["k"] / m_red
    eta = p["gamma_p"] / (2 * m_red)
    omega = math.sqrt(omega0_sq - eta**2)
    return math.pi / omega, math.exp(-eta * math.pi / omega)


def collide(p, dt, v0=0.01):
    """Simulate the head-on collision; return (contact duration, restitution coefficient)."""
    r = p["r_min"]
    L = 0.1
    gap = 1e-3 * r
    x = np.array([0.5 * L - r - gap / 2, 0.5 * L + r + gap / 2])
    state = make_state(x, [0.5 * L, 0.5 * L], [v0, -v0], [0.0, 0.0], [r, r], L, L, p["density"])
    sim = Simulation(state, p, dt=dt)
    t_prev, d_prev = 0.0, np.inf
    start = end = None
    while end is None:
        constant_box_steps(sim, 1)
        s = sim.state
        d = abs(s.x[1] - s.x[0]) - 2 * r  # gap: negative while in contact
        if start is None and d < 0:
            start = t_prev + dt * d_prev / (d_prev - d)  # linear interpolation of the crossing
        elif start is not None and d >= 0:
            end = t_prev + dt * d_prev / (d_prev - d)
        t_prev, d_prev = sim.time, d
        assert sim.time < 1.0, "the discs never separated"
    order = np.argsort(sim.state.ids)
    v_after = sim.state.vx[order]
    restitution = (v_after[1] - v_after[0]) / (2 * v0)
    return end - start, restitution


def test_defaults_give_the_papers_restitution():
    p = engine_params(gamma_b=0.0)
    _, e = analytic_collision(p)
    assert e == pytest.approx(0.800, abs=5e-4)
    m_min = params.mass(p["r_min"], p["density"])
    assert params.contact_time(p["k"], m_min) == pytest.approx(6.5e-4, rel=0.01)
    assert params.time_step(p) == pytest.approx(1.3e-5, rel=0.01)


def test_fine_time_step_matches_analytic_to_half_a_percent():
    p = engine_params(gamma_b=0.0)
    t_exact, e_exact = analytic_collision(p)
    t_contact, e = collide(p, dt=t_exact / 2000)
    assert t_contact == pytest.approx(t_exact, rel=5e-3)
    assert e == pytest.approx(e_exact, rel=5e-3)


def test_default_time_step_error_is_the_schemes():
    """At dt = t_c/50 and below: the contact time converges at first order, and the
    restitution error stays below the one-step impulse of the damping force that eq. 5 leaves
    at separation (gamma_p * relative speed, acting for at most one step: 2 eta dt)."""
    p = engine_params(gamma_b=0.0)
    t_exact, e_exact = analytic_collision(p)
    eta = p["gamma_p"] / (params.mass(p["r_min"], p["density"]))  # gamma_p / (2 m_red)
    dt = params.time_step(p)
    time_errors = []
    for factor in (1, 2, 4, 8):
        t_contact, e = collide(p, dt=dt / factor)
        time_errors.append(abs(t_contact / t_exact - 1))
        assert abs(e - e_exact) < 2 * eta * dt / factor
    assert time_errors[0] < 0.005
    ratios = [a / b for a, b in zip(time_errors[:-1], time_errors[1:], strict=True)]
    assert all(1.8 < q < 2.2 for q in ratios), (time_errors, ratios)
