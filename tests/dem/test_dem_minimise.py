"""The FIRE minimiser against an independent one, force balance, and the analytic lattice."""

import copy

import numpy as np
import pytest
from helpers import all_pairs, engine_params
from scipy.optimize import minimize
from test_dem_measure import triangular_lattice

from biaxial import params
from biaxial.dem import minimise, scales
from biaxial.dem.protocols import prepare
from biaxial.dem.simulation import UNJAMMED_FORCE, MinimisationError, Simulation
from biaxial.dem.state import make_state
from biaxial.errors import SimulationError
from engine_settings import engine, run_path


def copy_state(state, density):
    return make_state(state.x, state.y, np.zeros(state.n), np.zeros(state.n), state.r,
                      state.Lx, state.Ly, density)


def elastic_energy_and_gradient(flat, r, Lx, Ly, k):
    """U = sum k Delta^2/2 over overlapping pairs (minimum image) and dU/dx, written with numpy."""
    n = r.size
    x, y = flat[:n], flat[n:]
    lx = x[None, :] - x[:, None]
    ly = y[None, :] - y[:, None]
    lx -= Lx * np.round(lx / Lx)
    ly -= Ly * np.round(ly / Ly)
    d = np.hypot(lx, ly)
    np.fill_diagonal(d, np.inf)
    overlap = np.clip(r[:, None] + r[None, :] - d, 0.0, None)
    energy = 0.25 * k * np.sum(overlap**2)  # each pair twice
    # dU/dx_i = sum_j k Delta_ij n_ij, n_ij = l_ij/|l_ij| from i to j
    gx = np.sum(k * overlap * lx / d, axis=1)
    gy = np.sum(k * overlap * ly / d, axis=1)
    return energy, np.concatenate([gx, gy])


def elastic_hessian(flat, r, Lx, Ly, k):
    """d^2U/dx^2 (ordering x_1..x_n, y_1..y_n): per contact K = k n n^T - (k Delta/d)(1 - n n^T)."""
    n = r.size
    x, y = flat[:n], flat[n:]
    hessian = np.zeros((2 * n, 2 * n))
    for i in range(n):
        for j in range(i + 1, n):
            lx = x[j] - x[i] - Lx * np.round((x[j] - x[i]) / Lx)
            ly = y[j] - y[i] - Ly * np.round((y[j] - y[i]) / Ly)
            d = np.hypot(lx, ly)
            overlap = r[i] + r[j] - d
            if overlap <= 0:
                continue
            normal = np.array([lx, ly]) / d
            block = k * np.outer(normal, normal) - k * overlap / d * (np.eye(2) - np.outer(normal, normal))
            for a in range(2):
                for b in range(2):
                    hessian[a * n + i, b * n + i] += block[a, b]
                    hessian[a * n + j, b * n + j] += block[a, b]
                    hessian[a * n + i, b * n + j] -= block[a, b]
                    hessian[a * n + j, b * n + i] -= block[a, b]
    return hessian


def lbfgs_minimum(start, r, Lx, Ly, k):
    """L-BFGS on U (scipy), then Newton steps with the pseudo-inverse of the Hessian: L-BFGS
    stops where the energy's rounding hides its progress (gradient ~1e-7 N)."""
    result = minimize(elastic_energy_and_gradient, start, args=(r, Lx, Ly, k), jac=True,
                      method="L-BFGS-B", options={"gtol": 1e-13, "ftol": 1e-30, "maxiter": 100000,
                                                  "maxcor": 50, "maxls": 100})
    assert np.abs(result.jac).max() < 1e-6
    flat = result.x
    for _ in range(3):
        gradient = elastic_energy_and_gradient(flat, r, Lx, Ly, k)[1]
        flat = flat - np.linalg.lstsq(elastic_hessian(flat, r, Lx, Ly, k), gradient, rcond=1e-10)[0]
    assert np.abs(elastic_energy_and_gradient(flat, r, Lx, Ly, k)[1]).max() < 1e-11
    return flat


def nonrattlers(state):
    """Discs left after peeling those with fewer than 3 contacts, repeatedly (dense matrix)."""
    touching = all_pairs(state)[3] > 0
    keep = np.ones(state.n, dtype=bool)
    while True:
        degree = (touching & keep[None, :] & keep[:, None]).sum(axis=1)
        drop = keep & (degree < 3)
        if not drop.any():
            return keep
        keep &= ~drop


def wrapped_difference(a, b, L):
    d = a - b
    return d - L * np.round(d / L)


def scipy_minimum_from(start, Lx, Ly, p):
    """scipy's L-BFGS-B minimum from ``start`` (a state in label order): its positions and its
    state, the mask of its non-rattlers (most of the discs) and how far each of them moved from
    the start (off the affine map)."""
    r = start["r"]
    reference = lbfgs_minimum(np.concatenate([start["x"], start["y"]]), r, Lx, Ly, p["k"])
    n = r.size
    x, y = reference[:n], reference[n:]
    state = make_state(x, y, np.zeros(n), np.zeros(n), r, Lx, Ly, p["density"])
    keep = nonrattlers(state)
    assert keep.sum() > 0.8 * n
    moved = np.hypot(wrapped_difference(x, start["x"], Lx), wrapped_difference(y, start["y"], Ly))[keep]
    assert moved.max() > 1e-7  # the increment did move the discs off the affine map
    return x, y, state, keep, moved


@pytest.fixture(scope="module")
def packing_50():
    p = engine_params(n_particles=50)
    return p, prepare(engine(p), seed=5).state


FIRE_TUNINGS = {"published": {}, "alpha0 0.1, delay 5": {"quasistatic.fire_alpha0": 0.1, "quasistatic.fire_delay": 5}}


@pytest.mark.parametrize("tuning", FIRE_TUNINGS.values(), ids=FIRE_TUNINGS.keys())
def test_fire_reaches_the_minimum_that_lbfgs_finds_after_an_affine_increment(packing_50, tuning):
    p, packing = packing_50
    p = params.validate({**p, **tuning})
    gamma = 2e-4
    sim = Simulation(copy_state(packing, p["density"]), engine(p))
    Lx, Ly = packing.Lx * np.exp(-gamma), packing.Ly * np.exp(gamma)
    sim.deform_affinely(Lx, Ly)
    start = sim.state.in_label_order()
    tol = 1e-11
    _, _, residual = sim.minimise(tol, 200000, scales.time_step(p, "quasistatic.dt_max"), "the test increment")
    assert residual < tol
    fire = sim.state.in_label_order()
    fire_stress = sim.stress

    lbfgs_x, lbfgs_y, lbfgs_state, keep, moved = scipy_minimum_from(start, Lx, Ly, p)
    dx = wrapped_difference(fire["x"], lbfgs_x, Lx)[keep]
    dy = wrapped_difference(fire["y"], lbfgs_y, Ly)[keep]
    assert np.hypot(dx, dy).max() < 1e-8 * Lx
    assert np.hypot(dx, dy).max() < 1e-5 * moved.max()
    lbfgs_stress = Simulation(lbfgs_state, engine(p)).stress
    for fire_value, lbfgs_value in zip(fire_stress[:2], lbfgs_stress[:2], strict=True):
        assert fire_value == pytest.approx(lbfgs_value, rel=1e-8)
    assert fire_stress[2] == pytest.approx(lbfgs_stress[2], abs=1e-8 * lbfgs_stress[0])


def brute_force_residual(state, k):
    """Largest net elastic force on a non-rattler over the mean contact force (numpy, O(N^2))."""
    lx, ly, d, overlap = all_pairs(state)
    touching = overlap > 0
    f = np.where(touching, k * overlap, 0.0)
    fx = -np.sum(np.where(touching, f * lx / d, 0.0), axis=1)
    fy = -np.sum(np.where(touching, f * ly / d, 0.0), axis=1)
    mean_force = f[touching].mean()
    return np.hypot(fx, fy)[nonrattlers(state)].max() / mean_force


def test_every_sample_of_a_quasistatic_run_is_in_force_balance(small_packing, small_params):
    q = params.validate({**small_params, "loading": "quasistatic", "shear.strain": 0.02,
                         "n_samples": 11, "quasistatic.strain_step": 5e-4, "quasistatic.force_tol": 1e-6})
    run, sim = run_path(copy_state(small_packing.state, q["density"]), q, "shear")
    ds = run.to_dataset()
    assert ds.sizes["sample"] == 11
    assert (ds.residual_force < q["quasistatic.force_tol"]).all()
    assert (ds.minimiser_iterations[1:] > 0).all()
    assert brute_force_residual(sim.state, q["k"]) < q["quasistatic.force_tol"]
    assert float(ds.kinetic_energy.max()) == 0.0
    assert ds.attrs["loading"] == "quasistatic"
    assert ds.attrs["n_force_evaluations"] == ds.attrs["n_steps"] >= int(ds.minimiser_iterations.sum())
    assert ds.attrs["n_increments"] >= 0.02 / 5e-4
    assert ds.attrs["n_minimiser_restarts"] == sim.n_restarts


def test_quasistatic_run_passes_the_sample_strains_of_the_dynamic_ramp(small_packing, small_params):
    base = {**small_params, "shear.strain": 0.004, "shear.duration": 0.064, "n_samples": 9}
    dynamic = run_path(copy_state(small_packing.state, base["density"]), params.validate(base),
                           "shear")[0].to_dataset()
    quasi = run_path(copy_state(small_packing.state, base["density"]),
                         params.validate({**base, "loading": "quasistatic"}), "shear")[0].to_dataset()
    np.testing.assert_allclose(quasi.gamma, dynamic.gamma, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(quasi.time, dynamic.time, rtol=1e-12)
    np.testing.assert_allclose(quasi.eps_v, 0.0, atol=1e-14)


def test_triangular_lattice_under_quasistatic_shear_has_the_analytic_stress_and_stiffness():
    """A perfect lattice deforms affinely (every site is a centre of symmetry): the stress and
    fabric stiffness of the sheared lattice are sums over its three strained bond directions."""
    p = engine_params()
    radius, overlap = 5e-3, 1e-4
    spacing = 2 * radius - overlap
    x, y, Lx, Ly = triangular_lattice(12, 14, radius, spacing)
    n = x.size
    state = make_state(x, y, np.zeros(n), np.zeros(n), np.full(n, radius), Lx, Ly, p["density"])
    gamma = 2e-3
    q = params.validate({**p, "n_particles": n, "r_min": 0.9 * radius, "r_max": 1.1 * radius,
                         "loading": "quasistatic", "shear.strain": gamma, "n_samples": 5,
                         "quasistatic.strain_step": 2e-4})
    ds = run_path(state, q, "shear")[0].to_dataset()
    bonds = np.array([[np.cos(a), np.sin(a)] for a in (0.0, np.pi / 3, 2 * np.pi / 3)]) * spacing
    bonds = bonds * np.array([np.exp(-gamma), np.exp(gamma)])  # x compressed, y extended
    length = np.hypot(bonds[:, 0], bonds[:, 1])
    normal = bonds / length[:, None]
    area_per_disc = Lx * Ly * np.exp(-gamma) * np.exp(gamma) / n
    force = p["k"] * (2 * radius - length)
    sigma_xx = np.sum(force * normal[:, 0] * bonds[:, 0]) / area_per_disc
    sigma_yy = np.sum(force * normal[:, 1] * bonds[:, 1]) / area_per_disc
    stiffness = p["k"] * 2 * radius * length / area_per_disc
    c1111 = np.sum(stiffness * normal[:, 0] ** 4)
    c2222 = np.sum(stiffness * normal[:, 1] ** 4)
    c1122 = np.sum(stiffness * normal[:, 0] ** 2 * normal[:, 1] ** 2)
    last = ds.isel(sample=-1)
    assert float(last.gamma) == pytest.approx(gamma, rel=1e-12)
    assert float(last.sigma_xx) == pytest.approx(sigma_xx, rel=1e-9)
    assert float(last.sigma_yy) == pytest.approx(sigma_yy, rel=1e-9)
    assert sigma_xx > sigma_yy  # x is compressed
    assert float(last.C1111) == pytest.approx(c1111, rel=1e-9)
    assert float(last.C2222) == pytest.approx(c2222, rel=1e-9)
    assert float(last.C1122) == pytest.approx(c1122, rel=1e-9)
    assert float(last.n_contacts) == 3 * n
    assert int(ds.minimiser_iterations.sum()) == 0  # balanced by symmetry after every increment


def test_minimising_preparation_reaches_p0_isotropic_and_balanced_from_the_same_random_start(small_params):
    p = params.validate({**small_params, "prepare.method": "minimise"})
    prep = prepare(engine(p), seed=11)
    sigma_xx, sigma_yy, _ = Simulation(copy_state(prep.state, p["density"]), engine(p)).stress
    pressure, tau = 0.5 * (sigma_xx + sigma_yy), 0.5 * (sigma_xx - sigma_yy)
    assert abs(pressure - p["p0"]) < p["prepare.pressure_tol"] * p["p0"]
    assert abs(tau) < p["prepare.shear_tol"] * pressure
    assert brute_force_residual(prep.state, p["k"]) < p["quasistatic.force_tol"]
    assert prep.time == 0.0 and prep.n_steps > 0
    assert np.all(prep.state.vx == 0.0) and np.all(prep.state.vy == 0.0)
    walls = prepare(engine(small_params), seed=11)  # the same radii: one random state per seed
    np.testing.assert_array_equal(np.sort(prep.state.r), np.sort(walls.state.r))
    area_fraction = np.sum(np.pi * prep.state.r**2) / (prep.state.Lx * prep.state.Ly)
    assert 0.83 < area_fraction < 0.9


def test_a_tolerance_below_the_rounding_of_the_positions_converges_at_the_force_resolution():
    """A triangular lattice with overlaps of 1e-12 m, its discs displaced by up to 1e-13 m:
    force_tol times the mean contact force (1e-14 N) lies far below the net force that the
    rounding of the positions leaves (of order k eps L), so no iteration can reach it; the
    minimisation stops at the force resolution instead, with the discs back on the lattice."""
    p = engine_params()
    radius, overlap = 5e-3, 1e-12
    x, y, Lx, Ly = triangular_lattice(12, 14, radius, 2 * radius - overlap)
    n = x.size
    q = params.validate({**p, "n_particles": n, "r_min": 0.9 * radius, "r_max": 1.1 * radius})
    rng = np.random.default_rng(1)
    shaken_x, shaken_y = x + rng.uniform(-1e-13, 1e-13, n), y + rng.uniform(-1e-13, 1e-13, n)
    sim = Simulation(make_state(shaken_x, shaken_y, np.zeros(n), np.zeros(n), np.full(n, radius),
                                Lx, Ly, q["density"]), engine(q))
    force_tol = 1e-6
    _, mean_force = sim.force_balance()
    assert mean_force == pytest.approx(q["k"] * overlap, rel=1e-2)
    assert mean_force > UNJAMMED_FORCE * q["p0"] * scales.mean_diameter(q)  # a jammed state
    assert force_tol * mean_force < 0.1 * q["k"] * np.finfo(float).eps * max(Lx, Ly)
    iterations, _, residual = sim.minimise(force_tol, 100000, scales.time_step(q, "quasistatic.dt_max"),
                                           "the lattice")
    assert iterations < minimise.STALL_WINDOW and sim.n_restarts == 0
    assert residual * mean_force < minimise.force_resolution(q["k"], Lx, Ly)
    relaxed = sim.state.in_label_order()
    dx, dy = wrapped_difference(relaxed["x"], x, Lx), wrapped_difference(relaxed["y"], y, Ly)
    assert np.abs(dx - dx.mean()).max() < 1e-14 and np.abs(dy - dy.mean()).max() < 1e-14


def test_the_kernel_reports_a_stall_when_the_largest_net_force_stops_falling(packing_50):
    """No disc may move (max_move 0): the forces never change, and the kernel says STALLED
    after STALL_WINDOW iterations, or NOT_CONVERGED when its budget ends first."""
    p, packing = packing_50
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    for budget, expected in ((10 * minimise.STALL_WINDOW, minimise.STALLED),
                             (minimise.STALL_WINDOW // 2, minimise.NOT_CONVERGED)):
        sim = Simulation(copy_state(packing, p["density"]), engine(p))
        sim.deform_affinely(packing.Lx * np.exp(-1e-3), packing.Ly * np.exp(1e-3))
        before = sim.fx.copy()
        nl = sim.neighbours
        progress = minimise.fire_state(0.1 * dt_max, p["quasistatic.fire_alpha0"])
        settings = (1.0 / scales.mass(p["r_min"], p["density"]), 0.1 * dt_max, dt_max, 0.0, budget, 0.0,
                    p["quasistatic.fire_alpha0"], p["quasistatic.fire_delay"])
        status = minimise.fire_iterate(sim.discs, sim.box, nl.pairs, nl.reference, sim.elastic,
                                       settings, progress)
        assert status == expected
        assert progress[minimise.ITERATIONS] == min(budget, minimise.STALL_WINDOW)
        np.testing.assert_array_equal(sim.fx, before)


@pytest.mark.parametrize("alpha0", [0.25, 0.1])
def test_the_kernel_takes_its_alpha0_and_holds_its_step_and_mixing_for_its_delay(packing_50, alpha0):
    """From rest after an affine increment the first iteration has P = 0 and the next ones go
    downhill: with a delay of 1, each downhill step after the first grows the step by DT_GROW
    (up to dt_max) and shrinks alpha by ALPHA_SHRINK from alpha0; with a delay longer than
    the budget, neither moves."""
    p, packing = packing_50
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    budget = 10
    for delay in (1, 1000):
        sim = Simulation(copy_state(packing, p["density"]), engine(p))
        sim.deform_affinely(packing.Lx * np.exp(-1e-3), packing.Ly * np.exp(1e-3))
        nl = sim.neighbours
        progress = minimise.fire_state(0.1 * dt_max, alpha0)
        settings = (1.0 / scales.mass(p["r_min"], p["density"]), 0.1 * dt_max, dt_max, 0.0, budget,
                    0.1 * p["r_min"], alpha0, delay)
        status = minimise.fire_iterate(sim.discs, sim.box, nl.pairs, nl.reference, sim.elastic,
                                       settings, progress)
        assert status == minimise.NOT_CONVERGED
        assert progress[minimise.NONPOSITIVE_RUN] == 0
        grown = max(budget - 1 - delay, 0)
        assert progress[minimise.ALPHA] == pytest.approx(alpha0 * minimise.ALPHA_SHRINK**grown, rel=1e-12)
        assert progress[minimise.DT] == pytest.approx(min(0.1 * dt_max * minimise.DT_GROW**grown, dt_max),
                                                      rel=1e-12)


def test_a_minimisation_that_stalls_restarts_at_smaller_steps_then_fails_naming_the_stall(packing_50):
    """FIRE's steps so short (1e-9 of the default dt_max) that the forces cannot fall: each stall is
    detected after STALL_WINDOW iterations, long before the budget, and restarts FIRE at half
    the step, MAX_RESTARTS times; then the error names the stall."""
    p, packing = packing_50
    sim = Simulation(copy_state(packing, p["density"]), engine(p))
    sim.deform_affinely(packing.Lx * np.exp(-1e-3), packing.Ly * np.exp(1e-3))
    with pytest.raises(MinimisationError, match="did not halve within") as failure:
        sim.minimise(1e-5, 100 * minimise.STALL_WINDOW, 1e-9 * scales.time_step(p, "quasistatic.dt_max"), "the test increment")
    assert failure.value.status == minimise.STALLED
    assert sim.n_restarts == minimise.MAX_RESTARTS
    assert sim.n_steps <= (minimise.MAX_RESTARTS + 1) * minimise.STALL_WINDOW + 10


def cut_budget(monkeypatch, low_pressure):
    """Simulation.minimise with a budget of 50 iterations. A minimisation that does not finish
    within it fails as usual when it stopped at a pressure below ``low_pressure`` (N/m), and
    is otherwise redone from its start with its own budget. Returns the pressures at which
    minimisations failed."""
    failed_at = []
    original = Simulation.minimise

    def minimise_with_cut(self, force_tol, max_iterations, dt_max, where):
        start = copy.deepcopy(self.__dict__)
        try:
            return original(self, force_tol, 50, dt_max, where)
        except MinimisationError:
            pressure = 0.5 * (self.stress[0] + self.stress[1])
            if pressure < low_pressure:
                failed_at.append(pressure)
                raise
        self.__dict__.update(start)
        return original(self, force_tol, max_iterations, dt_max, where)

    monkeypatch.setattr(Simulation, "minimise", minimise_with_cut)
    return failed_at


def test_minimising_preparation_goes_on_past_relaxations_that_cannot_finish_at_the_jamming_point(
        small_params, monkeypatch):
    """The relaxations that end below 1 % of p0 (around the jamming point) get 50 iterations,
    too few to finish: each box update goes on from where its relaxation stopped, and the
    packing still ends at p0, isotropic and balanced."""
    p = params.validate({**small_params, "prepare.method": "minimise"})
    failed_at = cut_budget(monkeypatch, 0.01 * p["p0"])
    prep = prepare(engine(p), seed=11)
    assert len(failed_at) > 0
    assert abs(prep.pressure - p["p0"]) < p["prepare.pressure_tol"] * p["p0"]
    assert abs(prep.tau) < p["prepare.shear_tol"] * prep.pressure
    assert brute_force_residual(prep.state, p["k"]) < p["quasistatic.force_tol"]


def test_minimising_preparation_fails_where_a_relaxation_above_the_jamming_point_cannot_finish(
        small_params, monkeypatch):
    """Every relaxation gets 50 iterations: those at the jamming point are passed (above), the
    first one that stops at a pressure of the jammed packing ends the preparation."""
    p = params.validate({**small_params, "prepare.method": "minimise"})
    failed_at = cut_budget(monkeypatch, np.inf)
    with pytest.raises(MinimisationError, match="quasistatic.max_iterations = 50"):
        prepare(engine(p), seed=11)
    assert failed_at[-1] > 0.01 * p["p0"]


def test_minimising_preparation_says_when_no_packing_at_p0_exists():
    """p0 = 3 k: the overlaps would have to exceed the radii (Table 1: p0/k = 0.01)."""
    p = engine_params(n_particles=50, p0=3e4, **{"prepare.method": "minimise"})
    with pytest.raises(SimulationError, match=r"no packing at p0 = 30000 N/m exists within the contact law"):
        prepare(engine(p), seed=3)
