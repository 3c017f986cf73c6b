"""Preparation and strain-controlled protocols: criteria, invariances, determinism, stability."""

import numpy as np
import pytest
import xarray as xr
from helpers import engine_params

from biaxial.dem.protocols import prepare
from biaxial.dem.state import make_state
from biaxial.errors import ParameterError, SimulationError
from engine_settings import engine, run_path


def copy_state(s, p, order=None, shift=(0.0, 0.0)):
    order = np.arange(s.n) if order is None else order
    return make_state(np.mod(s.x[order] + shift[0], s.Lx), np.mod(s.y[order] + shift[1], s.Ly),
                      s.vx[order], s.vy[order], s.r[order], s.Lx, s.Ly, p["density"])


def elastic_ramp(p, protocol):
    """A short ramp within the elastic range (no rearrangement)."""
    q = dict(p)
    q.update({f"{protocol}.strain": 2e-5, f"{protocol}.duration": 0.01, "n_samples": 11})
    return q


def test_prepared_packing_is_static_isotropic_and_at_p0(small_packing, small_params):
    p, prep = small_params, small_packing
    m = prep.measurement
    assert m["sigma_v"] == pytest.approx(p["p0"], rel=0.01)
    assert abs(m["tau"]) < 0.01 * m["sigma_v"]
    assert abs(m["sigma_xy"]) < 0.01 * m["sigma_v"]
    r_mean = 0.5 * (p["r_min"] + p["r_max"])
    assert m["kinetic_energy"] / prep.state.n < p["prepare.kinetic_tol"] * p["p0"] * r_mean**2
    assert 4.0 <= m["coordination_nonrattler"] < 4.8  # isostatic 4 plus the finite-pressure excess
    assert m["rattler_fraction"] < 0.1
    area_fraction = np.sum(np.pi * prep.state.r**2) / (prep.state.Lx * prep.state.Ly)
    assert 0.82 < area_fraction < 0.88
    assert prep.time < p["prepare.max_time"]


@pytest.mark.parametrize("protocol", ["isotropic", "shear"])
def test_relabelling_and_periodic_shift_leave_the_stress_path_unchanged(small_packing, small_params, protocol):
    p = elastic_ramp(small_params, protocol)
    s = small_packing.state
    reference = run_path(copy_state(s, p), p, protocol)[0].to_dataset()
    perm = np.random.default_rng(0).permutation(s.n)
    relabelled = run_path(copy_state(s, p, order=perm), p, protocol)[0].to_dataset()
    shifted = run_path(copy_state(s, p, shift=(0.37 * s.Lx, 0.81 * s.Ly)), p, protocol)[0].to_dataset()
    change = float(abs(reference.sigma_v[-1] - reference.sigma_v[0]))
    assert change > 1e-3 * p["p0"] * 1e-3  # the ramp does load the packing
    for other in (relabelled, shifted):
        for name in ("sigma_xx", "sigma_yy", "sigma_xy", "C1111", "C2222", "n_contacts"):
            np.testing.assert_allclose(other[name], reference[name], rtol=1e-9, atol=1e-9 * p["p0"])


def swapped_axes(s, p):
    """The packing reflected through the diagonal: x and y (positions, velocities, box) swapped."""
    return make_state(s.y.copy(), s.x.copy(), s.vy.copy(), s.vx.copy(), s.r.copy(), s.Ly, s.Lx,
                      p["density"])


@pytest.mark.parametrize("loading", ["dynamic", "quasistatic"])
def test_the_mirrored_shear_is_the_shear_of_the_packing_reflected_through_its_diagonal(
        small_packing, small_params, loading):
    """Compressing y of a packing is compressing x of its mirror image: the mirrored shear's
    run is the reflected packing's shear with x and y exchanged (tau, gamma and A negated)."""
    p = {**elastic_ramp(small_params, "shear"), "loading": loading}
    s = small_packing.state
    image = run_path(copy_state(s, p), p, "mirrored_shear")[0].to_dataset()
    reflected = run_path(swapped_axes(s, p), p, "shear")[0].to_dataset()
    assert float(image.gamma[-1]) == pytest.approx(-2e-5)
    assert float(image.tau[-1]) < float(image.tau[0])  # y compressed: tau falls
    pairs = [("sigma_v", "sigma_v", 1), ("sigma_xx", "sigma_yy", 1), ("sigma_yy", "sigma_xx", 1),
             ("tau", "tau", -1), ("gamma", "gamma", -1), ("C1111", "C2222", 1),
             ("C1122", "C1122", 1), ("anisotropy", "anisotropy", -1), ("n_contacts", "n_contacts", 1)]
    for mine, theirs, sign in pairs:
        np.testing.assert_allclose(image[mine], sign * reflected[theirs], rtol=1e-9,
                                   atol=1e-9 * p["p0"], err_msg=mine)


def test_sampling_does_not_change_the_dynamics(small_packing, small_params):
    """Splitting the ramp into more segments gives bit-identical states at the common samples."""
    p = dict(small_params)
    p.update({"shear.strain": 0.002, "shear.duration": 0.05})
    s = small_packing.state
    coarse = run_path(copy_state(s, p), {**p, "n_samples": 3}, "shear")[0].to_dataset()
    fine = run_path(copy_state(s, p), {**p, "n_samples": 5}, "shear")[0].to_dataset()
    common = np.isin(fine.time.values, coarse.time.values)
    assert common.sum() == 3
    for name in ("sigma_xx", "sigma_yy", "kinetic_energy", "Lx"):
        np.testing.assert_array_equal(fine[name].values[common], coarse[name].values)


def test_same_seed_same_bits_different_seed_different(small_params):
    p = engine_params(n_particles=64, **{"shear.strain": 0.01, "shear.duration": 0.02, "n_samples": 5})
    a, b, c = prepare(engine(p), 5), prepare(engine(p), 5), prepare(engine(p), 6)
    for name in ("x", "y", "vx", "vy", "r"):
        np.testing.assert_array_equal(a.state.in_label_order()[name], b.state.in_label_order()[name])
    assert not np.array_equal(a.state.in_label_order()["r"], c.state.in_label_order()["r"])
    run_a = run_path(a.state, p, "shear")[0].to_dataset()
    run_b = run_path(b.state, p, "shear")[0].to_dataset()
    run_c = run_path(c.state, p, "shear")[0].to_dataset()
    xr.testing.assert_identical(run_a.drop_attrs(), run_b.drop_attrs())
    assert not np.array_equal(run_a.sigma_xx.values, run_c.sigma_xx.values)


def test_isotropic_compression_raises_the_pressure_and_keeps_tau_small(small_packing, small_params):
    p = dict(small_params)
    p.update({"isotropic.strain": 0.005, "isotropic.duration": 0.16, "n_samples": 21})
    ds = run_path(copy_state(small_packing.state, p), p, "isotropic")[0].to_dataset()
    np.testing.assert_allclose(ds.eps_xx, ds.eps_yy, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(ds.gamma, 0.0, atol=1e-14)
    assert float(ds.eps_v[-1]) == pytest.approx(0.005, rel=1e-12)
    slope = np.polyfit(ds.eps_v, ds.sigma_v, 1)[0]
    assert 0.5 * 2 * ds.B[0] < slope < 2 * ds.B[0]  # of the order of the fabric bulk modulus
    assert float(abs(ds.tau).max()) < 0.05 * float(ds.sigma_v[-1])
    assert ds.time.attrs["units"] == "s" and ds.sigma_v.attrs["units"] == "N/m"


def test_pure_shear_keeps_the_area_and_builds_positive_tau_and_anisotropy(small_packing, small_params):
    p = dict(small_params)
    p.update({"shear.strain": 0.03, "shear.duration": 0.5, "n_samples": 31})
    ds = run_path(copy_state(small_packing.state, p), p, "shear")[0].to_dataset()
    area = ds.Lx * ds.Ly
    np.testing.assert_allclose(area, area[0], rtol=1e-12)
    np.testing.assert_allclose(ds.eps_v, 0.0, atol=1e-14)
    assert float(ds.gamma[-1]) == pytest.approx(0.03, rel=1e-12)
    assert float(ds.tau[-1]) > 0.02 * p["p0"]  # x compressed: sigma_xx > sigma_yy
    assert float(ds.anisotropy[-1]) > float(ds.anisotropy[0])  # contacts align with x


def test_unstable_time_step_is_caught_with_its_cause(small_packing, small_params):
    p = dict(small_params)
    p.update({"dt_fraction": 0.9, "shear.duration": 0.05, "n_samples": 5})
    with pytest.raises(SimulationError, match="unstable simulation.*dt_fraction = 0.9"):
        run_path(copy_state(small_packing.state, p), p, "shear")


def test_preparation_that_cannot_converge_fails_naming_the_criteria():
    p = engine_params(n_particles=64, **{"prepare.max_time": 0.02})
    with pytest.raises(SimulationError, match=r"did not converge within prepare.max_time.*\|p - p0\|/p0"):
        prepare(engine(p), 1)


def test_too_many_samples_for_the_steps_is_a_parameter_error(small_packing, small_params):
    p = dict(small_params)
    p.update({"shear.duration": 1e-4, "n_samples": 50})
    with pytest.raises(ParameterError, match="n_samples"):
        run_path(copy_state(small_packing.state, p), p, "shear")


def test_a_violent_ramp_is_flagged_as_not_quasi_static(small_packing, small_params):
    p = dict(small_params)
    p.update({"shear.strain": 0.05, "shear.duration": 0.02, "n_samples": 11})
    fast = run_path(copy_state(small_packing.state, p), p, "shear")[0].to_dataset()
    assert fast.attrs["peak_inertial_number"] > 1e-3
    assert "not quasi-static" in fast.attrs["quasi_static_warning"]
    assert "peak inertial number" in fast.attrs["quasi_static_warning"]
    p.update({"shear.strain": 0.005, "shear.duration": 0.2})
    slow = run_path(copy_state(small_packing.state, p), p, "shear")[0].to_dataset()
    assert slow.attrs["peak_inertial_number"] < 1e-3
    assert slow.attrs["quasi_static_warning"] == ""
    assert slow.attrs["max_kinetic_to_elastic"] < fast.attrs["max_kinetic_to_elastic"]
