"""Linear response against independent results: finite differences of the engine's own
stress and forces, a dense pseudo-inverse of an independent Hessian, the analytic triangular
crystal, and the unjammed case."""

import numpy as np
import pytest
from helpers import engine_params
from test_dem_measure import triangular_lattice
from test_dem_minimise import elastic_hessian

from biaxial.dem import hessian as second
from biaxial.dem import scales
from biaxial.dem.linear_response import linear_response
from biaxial.dem.measure import _contact_list
from biaxial.dem.protocols import prepare
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import make_state
from biaxial.errors import SimulationError
from engine_settings import engine, random_start

FD_FORCE_TOL = 1e-10  # the finite differences' minimisations (largest net force / mean force)
STRAIN_STEP = 1e-7


def copy_state(state, density):
    zeros = np.zeros(state.n)
    return make_state(state.x, state.y, zeros, zeros, state.r, state.Lx, state.Ly, density)


def minimised(state, p, force_tol=FD_FORCE_TOL):
    """A simulation of a copy of ``state`` at its nearest energy minimum (FIRE)."""
    sim = Simulation(copy_state(state, p["density"]), engine(p))
    sim.minimise(force_tol, 10**6, scales.time_step(p, "quasistatic.dt_max"), "test")
    return sim


def stress_after(state, p, eps_xx, eps_yy, relax):
    """The engine's stress (eq. 22) after the true strain (eps_xx, eps_yy) applied to the box by
    an affine move, then (``relax``) a minimisation at the new box."""
    sim = minimised(state, p)
    sim.deform_affinely(sim.state.Lx * np.exp(-eps_xx), sim.state.Ly * np.exp(-eps_yy))
    if relax:
        sim.minimise(FD_FORCE_TOL, 10**6, scales.time_step(p, "quasistatic.dt_max"), "test")
    return sim.measure()


def stress_derivatives(state, p, relax, h=STRAIN_STEP):
    """Central differences: d sigma_v/d eps_v, d tau/d eps_v, d tau/d gamma, d sigma_v/d gamma,
    and d sigma_ij/d eps_xx for ij = xx, yy, xy (N/m)."""
    def central(strain, names):
        plus = stress_after(state, p, *(h * np.array(strain)), relax)
        minus = stress_after(state, p, *(-h * np.array(strain)), relax)
        return [(plus[name] - minus[name]) / (2 * h) for name in names]

    out = dict(zip(("dsv_dev", "dtau_dev"), central((1, 1), ("sigma_v", "tau")), strict=True))
    out.update(zip(("dtau_dg", "dsv_dg"), central((1, -1), ("tau", "sigma_v")), strict=True))
    out.update(zip(("dsxx_dexx", "dsyy_dexx", "dsxy_dexx"),
                   central((1, 0), ("sigma_xx", "sigma_yy", "sigma_xy")), strict=True))
    return out


def predicted_derivatives(m, suffix=""):
    """The same derivatives from a linear-response result (the prestress terms written out:
    d sigma_xx/d eps_xx = C1111 - sigma_xx, d sigma_yy/d eps_xx = C1122 + sigma_yy,
    d sigma_xy/d eps_xx = C1112, d sigma_v/d gamma = A - 2 tau)."""
    return {"dsv_dev": 2 * m[f"B{suffix}"], "dtau_dev": m[f"A{suffix}"], "dtau_dg": 2 * m[f"G{suffix}"],
            "dsv_dg": m[f"A{suffix}"] - 2 * m["tau"],
            "dsxx_dexx": m[f"C1111{suffix}"] - m["sigma_xx"],
            "dsyy_dexx": m[f"C1122{suffix}"] + m["sigma_yy"],
            "dsxy_dexx": m[f"C1112{suffix}"]}


@pytest.fixture(scope="module")
def packing_64():
    p = engine_params(n_particles=64)
    return p, prepare(engine(p), seed=3).state


def test_relaxed_moduli_are_the_finite_difference_of_the_minimised_stress(small_params, small_packing):
    """2B, 2G, A and the other stress derivatives against central differences of the engine's
    stress over +-1e-7 true strain, each side minimised to 1e-10 of the mean contact force
    (200 discs).

    Tolerance 1e-4 of 2B on every derivative: a residual force rho f (f ~ 1 N the mean
    contact force) leaves each disc about rho f / k ~ 1e-14 m off its minimum, so the stress
    is off by about sqrt(N) k (rho f / k) d / (Lx Ly) ~ 1e-9 N/m, against a stress difference
    2B 2h ~ 2e-3 N/m: 1e-6 relative; the curvature of sigma(eps) over h = 1e-7 is smaller still.
    """
    p = small_params
    result = linear_response(copy_state(small_packing.state, p["density"]), engine(p))
    assert result["residual_force"] < 1e-10 and result["solve_residual"] < 1e-10
    measured = stress_derivatives(small_packing.state, p, relax=True)
    predicted = predicted_derivatives(result)
    for name, value in measured.items():
        assert value == pytest.approx(predicted[name], abs=1e-4 * 2 * result["B"]), name
    # the relaxation is not negligible: the affine moduli are far off the minimised stress
    assert measured["dtau_dg"] < 0.5 * 2 * result["G_affine"]


def test_affine_moduli_are_the_affine_derivative_of_the_stress_and_eq_23(packing_64):
    """The ``_affine`` twins: eq. 23 as the run files measure it (``Simulation.measure``) and,
    with the prestress terms, the derivative of the engine's stress under an affine strain
    (no minimisation; +-1e-7, exact up to the curvature: tolerance 1e-6 of 2B)."""
    p, packing = packing_64
    state = copy_state(packing, p["density"])
    result = linear_response(state, engine(p))  # leaves ``state`` relaxed
    fabric = Simulation(copy_state(state, p["density"]), engine(p)).measure()
    for name in ("C1111", "C2222", "C1122", "C1212", "C1112", "C2212", "B"):
        assert result[f"{name}_affine"] == pytest.approx(fabric[name], rel=1e-12), name
    measured = stress_derivatives(state, p, relax=False)
    predicted = predicted_derivatives(result, "_affine")
    for name, value in measured.items():
        assert value == pytest.approx(predicted[name], abs=1e-6 * 2 * result["B"]), name


def test_kernel_matches_finite_differences_of_the_engine_forces(packing_64):
    """The Hessian against an independent dense one and against central differences of the
    engine's forces (disc moved by +-1e-9 m); Xi_xx, Xi_yy against central differences of the
    forces under an affine change of the box, Xi_xy of forces written with numpy under a
    simple shear of the branch vectors."""
    p, packing = packing_64
    sim = minimised(packing, p)
    s, nl = sim.state, sim.neighbours
    contacts = second.contact_derivatives(sim.discs, nl.pairs, s.Lx, s.Ly, sim.k)
    H = second.hessian(*contacts[:3], s.n).toarray()
    xi = second.mixed_derivatives(contacts[0], contacts[1], contacts[3], s.n)
    order = np.concatenate([np.arange(s.n) * 2, np.arange(s.n) * 2 + 1])  # to x_1..x_n, y_1..y_n
    dense = elastic_hessian(np.concatenate([s.x, s.y]), s.r, s.Lx, s.Ly, sim.k)
    scale = np.abs(dense).max()
    np.testing.assert_allclose(H[np.ix_(order, order)], dense, rtol=0, atol=1e-10 * scale)

    def forces():
        sim.evaluate_forces()
        return np.column_stack([sim.fx, sim.fy]).ravel().copy()

    h = 1e-9
    for dof in (0, 1, 2 * 17, 2 * 40 + 1):
        axis = s.x if dof % 2 == 0 else s.y
        axis[dof // 2] += h
        plus = forces()
        axis[dof // 2] -= 2 * h
        minus = forces()
        axis[dof // 2] += h
        np.testing.assert_allclose(-(plus - minus) / (2 * h), H[:, dof], rtol=0, atol=1e-5 * scale)

    e = 1e-7
    Lx, Ly = s.Lx, s.Ly
    for column, (ex, ey) in enumerate(((1, 0), (0, 1))):
        sim.deform_affinely(Lx * np.exp(-e * ex), Ly * np.exp(-e * ey))
        plus = forces()
        sim.deform_affinely(Lx * np.exp(e * ex), Ly * np.exp(e * ey))
        minus = forces()
        sim.deform_affinely(Lx, Ly)
        np.testing.assert_allclose(-(plus - minus) / (2 * e), xi[:, column], rtol=0, atol=1e-5 * scale * s.r.mean())

    def gradient_sheared(shear):
        """dU/dx (x_1, y_1, ...) with the branch vectors l -> (I - eps) l, eps_xy = eps_yx = shear."""
        lx = s.x[None, :] - s.x[:, None]
        ly = s.y[None, :] - s.y[:, None]
        lx -= s.Lx * np.round(lx / s.Lx)
        ly -= s.Ly * np.round(ly / s.Ly)
        lx, ly = lx - shear * ly, ly - shear * lx
        d = np.hypot(lx, ly)
        np.fill_diagonal(d, np.inf)
        overlap = np.clip(s.r[:, None] + s.r[None, :] - d, 0.0, None)
        return np.column_stack([np.sum(sim.k * overlap * lx / d, axis=1),
                                np.sum(sim.k * overlap * ly / d, axis=1)]).ravel()

    # the symmetric shear drives eps_xy and eps_yx: twice the derivative by one component
    fd = (gradient_sheared(e) - gradient_sheared(-e)) / (2 * e)
    np.testing.assert_allclose(fd, 2 * xi[:, 2], rtol=0, atol=1e-5 * scale * s.r.mean())


def test_relaxation_is_the_pseudo_inverse_of_an_independent_dense_hessian(packing_64):
    """All six components, the simple shear ones included, against Xi^T H^+ Xi / (Lx Ly) with
    the dense Hessian of every disc (rattlers and translations left in, removed by the
    pseudo-inverse) and Xi by central differences of the numpy gradient under the affine map
    (I - eps) of the branch vectors: no rattler removal, no held disc, no kernel."""
    p, packing = packing_64
    state = copy_state(packing, p["density"])
    result = linear_response(state, engine(p))
    s = state
    n = s.n

    def gradient(eps):
        lx = s.x[None, :] - s.x[:, None]
        ly = s.y[None, :] - s.y[:, None]
        lx -= s.Lx * np.round(lx / s.Lx)
        ly -= s.Ly * np.round(ly / s.Ly)
        lx, ly = lx - eps[0, 0] * lx - eps[0, 1] * ly, ly - eps[1, 0] * lx - eps[1, 1] * ly
        d = np.hypot(lx, ly)
        np.fill_diagonal(d, np.inf)
        overlap = np.clip(s.r[:, None] + s.r[None, :] - d, 0.0, None)
        return np.concatenate([np.sum(p["k"] * overlap * lx / d, axis=1),
                               np.sum(p["k"] * overlap * ly / d, axis=1)])

    e = 1e-7
    units = {"xx": np.array([[1.0, 0], [0, 0]]), "yy": np.array([[0, 0], [0, 1.0]]),
             "xy": np.array([[0, 0.5], [0.5, 0]])}  # the symmetric shear, per tensor component
    xi = np.column_stack([(gradient(e * u) - gradient(-e * u)) / (2 * e) for u in units.values()])
    H = elastic_hessian(np.concatenate([s.x, s.y]), s.r, s.Lx, s.Ly, p["k"])
    relaxation = xi.T @ np.linalg.pinv(H, rcond=1e-10, hermitian=True) @ xi / (s.Lx * s.Ly)
    index = {"1111": (0, 0), "2222": (1, 1), "1122": (0, 1), "1212": (2, 2), "1112": (0, 2), "2212": (1, 2)}
    for name, (a, b) in index.items():
        drop = result[f"C{name}_affine"] - result[f"C{name}"]
        assert drop == pytest.approx(relaxation[a, b], abs=1e-6 * 2 * result["B"]), name
    assert n - result["n_rattlers"] > 3


def test_triangular_crystal_has_its_analytic_moduli():
    """Equal discs (radius r, R = 2r) on a compressed triangular lattice of spacing a
    (overlap Delta = R - a): every disc is a centre of inversion, so the forces balance and the
    non-affine relaxation vanishes (Xi sums to zero on each disc). Per disc, area
    sqrt(3) a^2 / 2 and three bonds at 0, 60 and 120 degrees, with sum n_x^4 = sum n_y^4 = 9/8
    and sum n_x^2 n_y^2 = 3/8, sum n_x^3 n_y = sum n_x n_y^3 = 0:

        C1111 = C2222 = 3 sqrt(3)/4 kR/a,  C1122 = C1212 = sqrt(3)/4 kR/a,  C1112 = C2212 = 0,
        sigma_xx = sigma_yy = sqrt(3) k Delta / a,  sigma_xy = 0,

    so 2B = sqrt(3) kR/a and 2G = sqrt(3)/2 kR/a - 2 sqrt(3) k Delta / a; without prestress
    (Delta = 0) these are the spring network's 2B = sqrt(3) k, 2G = sqrt(3) k/2. The
    simple-shear modulus C1212 - sigma_v equals G (the lattice is isotropic).
    """
    p = engine_params()
    radius, overlap = 5e-3, 1e-4
    R, a = 2 * radius, 2 * radius - overlap
    x, y, Lx, Ly = triangular_lattice(6, 8, radius, a)
    zeros = np.zeros(x.size)
    result = linear_response(make_state(x, y, zeros, zeros, np.full(x.size, radius), Lx, Ly, p["density"]), engine(p))
    k = p["k"]
    unit = k * R / a
    expected = {"C1111": 3 * np.sqrt(3) / 4 * unit, "C2222": 3 * np.sqrt(3) / 4 * unit,
                "C1122": np.sqrt(3) / 4 * unit, "C1212": np.sqrt(3) / 4 * unit,
                "B": np.sqrt(3) / 2 * unit, "G": np.sqrt(3) / 4 * unit - np.sqrt(3) * k * overlap / a}
    for name, value in expected.items():
        assert result[name] == pytest.approx(value, rel=1e-9), name
        assert result[f"{name}_affine"] == pytest.approx(value, rel=1e-9), name
    for name in ("C1112", "C2212", "A", "C1112_affine", "C2212_affine"):
        assert abs(result[name]) < 1e-9 * unit, name
    assert result["sigma_v"] == pytest.approx(np.sqrt(3) * k * overlap / a, rel=1e-9)
    assert result["C1212"] - result["sigma_v"] == pytest.approx(result["G"], rel=1e-9)
    assert result["n_rattlers"] == 0


@pytest.mark.parametrize("expansion", [None, 1.02])
def test_unjammed_packing_is_an_error_not_a_nan(small_params, small_packing, expansion):
    """A dilute random state (no contacts) and a packing expanded by 2 % (it unjams when
    relaxed) both give a one-line SimulationError."""
    p = small_params
    if expansion is None:
        state = random_start(p, seed=2)
        no_forces = np.zeros(state.n)
        assert _contact_list(state.discs(no_forces, no_forces), _all_pairs(state), state.Lx, state.Ly)[4] == 0
    else:
        packed = small_packing.state
        state = make_state(packed.x * expansion, packed.y * expansion, np.zeros(packed.n), np.zeros(packed.n),
                           packed.r, packed.Lx * expansion, packed.Ly * expansion, p["density"])
    with pytest.raises(SimulationError, match="unjammed"):
        linear_response(state, engine(p))


def _all_pairs(state):
    """A half pair list of every pair (minimum image), for counting contacts."""
    n = state.n
    i, j = np.triu_indices(n, 1)
    sx = -np.round((state.x[j] - state.x[i]) / state.Lx)
    sy = -np.round((state.y[j] - state.y[i]) / state.Ly)
    start = np.concatenate([[0], np.cumsum(np.bincount(i, minlength=n))]).astype(np.int64)
    return start, j.astype(np.int64), sx, sy
