"""The L-BFGS prototype of ``tools/quasistatic_methods.py`` (the minimiser its measurements
compare with FIRE) against scipy's L-BFGS-B and FIRE, an analytic lattice, the neighbour
list's rebuild contract, its stall, and a quasi-static shear run with it."""

import importlib.util
import sys
from pathlib import Path

import numpy as np
import pytest
from helpers import engine_params
from test_dem_measure import triangular_lattice
from test_dem_minimise import copy_state, nonrattlers, scipy_minimum_from, wrapped_difference

from biaxial import params
from biaxial.dem import minimise, scales
from biaxial.dem.protocols import prepare
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import make_state
from engine_settings import engine, run_path

REPO = Path(__file__).resolve().parents[2]


def _load_tool():
    spec = importlib.util.spec_from_file_location("quasistatic_methods", REPO / "tools" / "quasistatic_methods.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


tool = _load_tool()


@pytest.fixture(scope="module")
def packing_50():
    p = engine_params(n_particles=50)
    return p, prepare(engine(p), seed=5).state


def sheared(packing, p, gamma):
    """A simulation of ``packing`` after the affine pure-shear increment ``gamma``."""
    sim = Simulation(copy_state(packing, p["density"]), engine(p))
    sim.deform_affinely(packing.Lx * np.exp(-gamma), packing.Ly * np.exp(gamma))
    return sim


def relax(sim, tol, max_iterations=200000):
    return tool.lbfgs_minimise(sim, tol, max_iterations, "the test increment")


def relax_fire(sim, p, tol):
    return sim.minimise(tol, 200000, scales.time_step(p, "quasistatic.dt_max"), "the test increment")


def test_lbfgs_reaches_the_minimum_that_scipy_and_fire_reach_after_an_affine_increment(packing_50):
    p, packing = packing_50
    sim = sheared(packing, p, 2e-4)
    start = sim.state.in_label_order()
    Lx, Ly = sim.state.Lx, sim.state.Ly
    tol = 1e-11
    _, _, residual = relax(sim, tol)
    assert residual < tol
    fire = sheared(packing, p, 2e-4)
    relax_fire(fire, p, tol)

    ref_x, ref_y, ref_state, keep, moved = scipy_minimum_from(start, Lx, Ly, p)
    for other in (sim, fire):
        found = other.state.in_label_order()
        shift = np.hypot(wrapped_difference(found["x"], ref_x, Lx), wrapped_difference(found["y"], ref_y, Ly))[keep]
        assert shift.max() < 1e-8 * Lx and shift.max() < 1e-5 * moved.max()
    reference_energy = Simulation(ref_state, engine(p)).measure()["elastic_energy"]
    assert sim.measure()["elastic_energy"] == pytest.approx(reference_energy, rel=1e-10)
    assert sim.stress[0] == pytest.approx(fire.stress[0], rel=1e-8)
    assert sim.stress[1] == pytest.approx(fire.stress[1], rel=1e-8)


def test_lbfgs_brings_a_shaken_triangular_lattice_back_to_the_lattice():
    """Equal discs on a triangular lattice with overlaps of 1e-4 m (every disc a centre of
    symmetry: the lattice is the minimum, its energy 3 n k overlap^2 / 2), shaken by up to
    2e-5 m."""
    p = engine_params()
    radius, overlap = 5e-3, 1e-4
    x, y, Lx, Ly = triangular_lattice(12, 14, radius, 2 * radius - overlap)
    n = x.size
    q = params.validate({**p, "n_particles": n, "r_min": 0.9 * radius, "r_max": 1.1 * radius})
    rng = np.random.default_rng(3)
    shaken = make_state(x + rng.uniform(-2e-5, 2e-5, n), y + rng.uniform(-2e-5, 2e-5, n), np.zeros(n),
                        np.zeros(n), np.full(n, radius), Lx, Ly, q["density"])
    sim = Simulation(shaken, engine(q))
    assert sim.measure()["elastic_energy"] > 1.01 * 1.5 * n * q["k"] * overlap**2  # shaken off the minimum
    _, _, residual = relax(sim, 1e-10)
    assert residual < 1e-10
    relaxed = sim.state.in_label_order()
    dx, dy = wrapped_difference(relaxed["x"], x, Lx), wrapped_difference(relaxed["y"], y, Ly)
    assert np.abs(dx - dx.mean()).max() < 1e-9 * radius and np.abs(dy - dy.mean()).max() < 1e-9 * radius
    assert sim.measure()["elastic_energy"] == pytest.approx(1.5 * n * q["k"] * overlap**2, rel=1e-9)
    assert sim.measure()["n_contacts"] == 3 * n


def iterate(sim, state, history, budget):
    nl = sim.neighbours
    settings = (0.0, budget, 0.1 * sim.settings.discs.r_min)
    return tool.lbfgs_iterate(sim.discs, sim.box, nl.pairs, nl.reference, sim.elastic, settings, state, history)


def test_the_memory_follows_the_discs_when_a_rebuild_re_sorts_them(packing_50):
    """20 L-BFGS iterations, a neighbour rebuild, 20 more: once with the discs shuffled before
    the rebuild (which stores them in another order) and the memory re-sorted with them, once
    without. Both end at the same positions to rounding; a memory left in the old order points
    the steps elsewhere."""
    p, packing = packing_50
    ends, orders = [], []
    for shuffle in (False, True):
        sim = sheared(packing, p, 2e-3)
        sim._evaluate_elastic_forces()
        state, history = tool.lbfgs_state(1.0 / p["k"]), tool.lbfgs_history(sim.state.n)
        assert iterate(sim, state, history, 20) == minimise.NOT_CONVERGED
        ids = sim.state.ids
        if shuffle:
            sim.state.permute(np.random.default_rng(1).permutation(sim.state.n))
        sim._rebuild()
        tool.resort(history, ids, sim.state.ids)
        sim._evaluate_elastic_forces()
        orders.append(sim.state.ids.copy())
        assert iterate(sim, state, history, 40) == minimise.NOT_CONVERGED
        ends.append(sim.state.in_label_order())
    assert not np.array_equal(orders[0], orders[1])
    start = sheared(packing, p, 2e-3).state
    Lx, Ly = start.Lx, start.Ly
    start = start.in_label_order()
    moved = np.hypot(wrapped_difference(ends[0]["x"], start["x"], Lx), wrapped_difference(ends[0]["y"], start["y"], Ly))
    shift = np.hypot(wrapped_difference(ends[1]["x"], ends[0]["x"], Lx), wrapped_difference(ends[1]["y"], ends[0]["y"], Ly))
    assert moved.max() > 1e-4 * p["r_min"]
    assert shift.max() < 1e-6 * moved.max()


def test_a_run_with_rebuilds_reaches_the_same_minimum(packing_50):
    p, packing = packing_50
    ends = []
    for skin in (p["verlet_skin"], 1e-5):
        q = params.validate({**p, "verlet_skin": skin})
        sim = sheared(packing, q, 2e-3)
        before = sim.neighbours.n_builds
        _, _, residual = relax(sim, 1e-11)
        assert residual < 1e-11
        ends.append((sim.state.in_label_order(), sim.stress, sim.neighbours.n_builds - before))
    assert ends[0][2] == 0 and ends[1][2] >= 3
    (first, stress, _), (second, other_stress, _) = ends
    Lx, Ly = packing.Lx * np.exp(-2e-3), packing.Ly * np.exp(2e-3)
    n = packing.n
    keep = nonrattlers(make_state(first["x"], first["y"], np.zeros(n), np.zeros(n), first["r"], Lx, Ly, p["density"]))
    shift = np.hypot(wrapped_difference(second["x"], first["x"], Lx), wrapped_difference(second["y"], first["y"], Ly))
    assert shift[keep].max() < 1e-8 * Lx
    np.testing.assert_allclose(other_stress[:2], stress[:2], rtol=1e-8)


def test_the_kernel_reports_a_stall_when_the_largest_net_force_stops_falling(packing_50):
    """No disc may move (max_move 0): the forces never change, and the kernel says STALLED
    after STALL_WINDOW iterations, or NOT_CONVERGED when its budget ends first."""
    p, packing = packing_50
    for budget, expected in ((10 * minimise.STALL_WINDOW, minimise.STALLED),
                             (minimise.STALL_WINDOW // 2, minimise.NOT_CONVERGED)):
        sim = sheared(packing, p, 1e-3)
        before = sim.fx.copy()
        nl = sim.neighbours
        state = tool.lbfgs_state(1.0 / p["k"])
        status = tool.lbfgs_iterate(sim.discs, sim.box, nl.pairs, nl.reference, sim.elastic,
                                    (0.0, budget, 0.0), state, tool.lbfgs_history(sim.state.n))
        assert status == expected
        assert state[minimise.ITERATIONS] == min(budget, minimise.STALL_WINDOW)
        np.testing.assert_array_equal(sim.fx, before)


def test_a_quasistatic_shear_with_lbfgs_follows_fire_where_the_response_is_elastic(small_packing):
    """Over gamma = 4e-4 of a 200-disc packing in increments of 5e-5 (no rearrangement, so each
    state has one nearest minimum), the two minimisers end every sample at the same minimum:
    stresses within 1e-5 p0, the same contacts, every residual below force_tol."""
    q = engine_params(n_particles=200, loading="quasistatic", n_samples=5,
                      **{"shear.strain": 4e-4, "quasistatic.strain_step": 5e-5, "quasistatic.force_tol": 1e-6})
    fire = run_path(copy_state(small_packing.state, q["density"]), q, "shear")[0].to_dataset()
    with tool.lbfgs_everywhere(tool.LBFGS_PAIRS):
        lbfgs = run_path(copy_state(small_packing.state, q["density"]), q, "shear")[0].to_dataset()
    assert np.all(lbfgs.residual_force.values < q["quasistatic.force_tol"])
    assert np.all(lbfgs.minimiser_iterations.values[1:] > 0)
    assert int(lbfgs.minimiser_iterations.sum()) != int(fire.minimiser_iterations.sum())  # another minimiser ran
    for name in ("sigma_xx", "sigma_yy", "tau"):
        np.testing.assert_allclose(lbfgs[name].values, fire[name].values, rtol=0, atol=1e-5 * q["p0"], err_msg=name)
    np.testing.assert_array_equal(lbfgs.n_contacts.values, fire.n_contacts.values)
    assert float(np.abs(fire.tau.values).max()) > 100 * 1e-5 * q["p0"]  # the shear did load it
