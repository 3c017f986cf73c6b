"""Forces through the cell list + Verlet list equal a brute-force O(N^2) evaluation."""

import numpy as np
import pytest
from helpers import brute_force_forces, dense_random_state, engine_params, moving_random_state

from biaxial.dem import box, neighbours
from biaxial.dem import integrator as kernel
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import make_state
from engine_settings import engine


def sim_forces_in_label_order(sim):
    order = np.argsort(sim.state.ids)
    return sim.fx[order], sim.fy[order]


def state_in_label_order(state, p):
    order = np.argsort(state.ids)
    return make_state(state.x[order], state.y[order], state.vx[order], state.vy[order],
                      state.r[order], state.Lx, state.Ly, p["density"])


def assert_list_forces_equal_brute_force(sim, p, rel, elastic=False):
    """Forces of the current state (full-step velocities, the box's affine rate) under the
    simulation's law, or with ``elastic`` its elastic law (k, None), against brute force with
    the damping of eq. 5 (0 for ``elastic``), to ``rel`` of the largest force; returns the
    affine rates (rate_x, rate_y)."""
    # the steps themselves use half-step velocities
    kernel.evaluate_forces(sim.discs, sim.box, sim.neighbours.pairs, sim.elastic if elastic else sim.law)
    fx, fy = sim_forces_in_label_order(sim)
    reference = state_in_label_order(sim.state, p)
    rate_x, rate_y = sim.box[2] / sim.box[0], sim.box[3] / sim.box[1]
    bx, by = brute_force_forces(reference, p["k"], 0.0 if elastic else p["gamma_p"], rate_x, rate_y)
    scale = max(np.abs(bx).max(), 1e-3)
    np.testing.assert_allclose(fx, bx, rtol=0, atol=rel * scale)
    np.testing.assert_allclose(fy, by, rtol=0, atol=rel * scale)
    return rate_x, rate_y


def ramp_path(protocol, strain, duration, n_steps, L):
    t = np.arange(n_steps + 1) * (duration / n_steps)
    return box.protocol_path(protocol, strain, duration).box_lengths(L, L, t)


@pytest.mark.parametrize("aspect", [1.0, 0.37, 2.9])
@pytest.mark.parametrize("seed", [1, 2])
def test_forces_equal_brute_force_with_edges_and_corners(aspect, seed):
    p = engine_params()
    n = 400
    area = n * np.pi * ((p["r_min"] + p["r_max"]) / 2) ** 2 / 0.9
    Lx, Ly = np.sqrt(area * aspect), np.sqrt(area / aspect)
    state = dense_random_state(n, Lx, Ly, seed, p)
    reference = state_in_label_order(state, p)
    sim = Simulation(state, engine(p))
    fx, fy = sim_forces_in_label_order(sim)
    bx, by = brute_force_forces(reference, p["k"], p["gamma_p"])
    scale = np.abs(bx).max()
    assert scale > 0
    np.testing.assert_allclose(fx, bx, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(fy, by, rtol=0, atol=1e-12 * scale)


def sheared_mid_ramp(p, seed):
    """Moving discs (600, dilute start) sheared to gamma ~ 0.8 (aspect ratio e^1.6 ~ 5) and
    stopped mid-ramp, where the affine rate is large."""
    state = moving_random_state(p, seed, velocity=0.3)
    sim = Simulation(state, engine(p))
    Lx, Ly = ramp_path("shear", 1.2, 0.05, 2000, state.Lx)
    sim.follow_path(Lx[:1200], Ly[:1200])
    return sim


def test_forces_equal_brute_force_after_large_deformation():
    """Pure shear to gamma ~ 0.8 with list rebuilds on the way."""
    p = engine_params(**{"gamma_b": 0.0, "n_particles": 600, "prepare.packing_fraction": 0.5})
    sim = sheared_mid_ramp(p, 3)
    assert sim.neighbours.n_builds > 2
    assert sim.state.Ly / sim.state.Lx > 4.5
    assert sim.measure()["n_contacts"] > 20
    rate_x, rate_y = assert_list_forces_equal_brute_force(sim, p, 1e-9)
    assert rate_x < 0 < rate_y  # x compressed, y extended


def test_cell_list_and_all_pairs_build_the_same_list():
    p = engine_params()
    n = 300
    L = np.sqrt(n * np.pi * 0.0055**2 / 0.85)
    state = dense_random_state(n, 1.3 * L, L / 1.3, 4, p)
    nl = neighbours.NeighbourList(0.3 * p["r_min"], state.r.max())
    nl.rebuild(state)
    listed_start, listed_j, _, _ = nl.pairs
    assert listed_start[-1] > n
    pairs_cells = set()
    for i in range(n):
        for q in range(listed_start[i], listed_start[i + 1]):
            a, b = state.ids[i], state.ids[listed_j[q]]
            pairs_cells.add((min(a, b), max(a, b)))
    start, js, _, _ = neighbours.build_all_pairs(state.x, state.y, state.r, state.Lx, state.Ly, nl.skin)
    pairs_all = {(min(state.ids[i], state.ids[j]), max(state.ids[i], state.ids[j]))
                 for i in range(n) for j in js[start[i]:start[i + 1]]}
    assert pairs_cells == pairs_all


def test_rebuild_criterion_is_conservative():
    """No contact is ever missed: compare contacts of the list with brute force at every step."""
    p = engine_params(**{"gamma_b": 0.0, "n_particles": 200, "prepare.packing_fraction": 0.5})
    state = moving_random_state(p, 5, velocity=0.5)
    sim = Simulation(state, engine(p))
    Lx, Ly = ramp_path("isotropic", 0.15, 0.01, 400, state.Lx)
    for step in range(400):
        sim.follow_path(Lx[step:step + 2], Ly[step:step + 2])
        assert_list_forces_equal_brute_force(sim, p, 1e-9)
    assert sim.neighbours.n_builds > 3
    assert sim.measure()["n_contacts"] > 50


def test_elastic_law_gives_the_undamped_forces_of_a_moving_state():
    """The elastic law (k, None), compiled without the damping term, against brute force at
    gamma_p = 0, on moving discs in a deforming box, where the damped law's forces differ."""
    p = engine_params(**{"gamma_b": 0.0, "n_particles": 600, "prepare.packing_fraction": 0.5})
    sim = sheared_mid_ramp(p, 6)
    assert sim.elastic[1] is None
    assert sim.measure()["n_contacts"] > 20
    rate_x, rate_y = assert_list_forces_equal_brute_force(sim, p, 1e-9, elastic=True)
    assert rate_x < 0 < rate_y
    reference = state_in_label_order(sim.state, p)
    elastic = brute_force_forces(reference, p["k"], 0.0, rate_x, rate_y)
    damped = brute_force_forces(reference, p["k"], p["gamma_p"], rate_x, rate_y)
    assert np.abs(damped[0] - elastic[0]).max() > 1e-3 * np.abs(elastic[0]).max()
