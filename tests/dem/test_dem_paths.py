"""Strain paths of segments: composition, mixed strain/stress control, elastic return, bad
specifications, and the fitted protocols as the paper's ramps written out."""

import copy
import math

import numpy as np
import pytest
import xarray as xr
from helpers import cli_packing, engine_params, run_biaxial
from test_dem_measure import triangular_lattice

from biaxial import params
from biaxial.dem import scales
from biaxial.dem.box import (
    DRIVING_STRAIN,
    PATH_PROTOCOLS,
    PROTOCOLS,
    Segment,
    StrainPath,
    preset_path,
)
from biaxial.dem.protocols import prepare
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import make_state
from biaxial.errors import ParameterError
from engine_settings import engine, run_path


@pytest.fixture(scope="module")
def packing_100():
    """100 discs of Table 1 prepared by the walls from seed 3, and their parameters."""
    p = engine_params(n_particles=100, **{"shear.strain": 0.005, "shear.duration": 0.05,
                                          "isotropic.strain": 0.002, "isotropic.duration": 0.05,
                                          "n_samples": 5})
    return p, prepare(engine(p), 3)


def paper_ramp(state, p, protocol):
    """A fitted protocol written out from its definition (Sec. 2.3) with the engine's own
    primitives, independently of the path machinery: eps(t) = strain (1 - cos(pi t/T))/2,
    held after T, on eps_xx = eps_yy (isotropic) or eps_xx = -eps_yy (pure shear), the box at
    L0 exp(-eps); ``n_samples`` samples equally spaced in ceil(T/dt) steps of dt = T/steps.
    Dynamic: velocity-Verlet steps along that box path. Quasi-static: the relaxed packing,
    then between two samples equal affine increments of at most quasistatic.strain_step, each
    minimised. Returns the samples' (sigma_xx, sigma_yy, Lx, Ly) and the steps (evaluations)."""
    strain, duration = p[f"{protocol}.strain"], p[f"{protocol}.duration"]
    sign = 1.0 if protocol == "isotropic" else -1.0
    n_steps = math.ceil(duration / scales.time_step(p) - 1e-9)
    dt = duration / n_steps
    sample_steps = np.rint(np.linspace(0, n_steps, p["n_samples"])).astype(np.int64)
    Lx0, Ly0 = state.Lx, state.Ly

    def eps(t):
        return strain * 0.5 * (1.0 - np.cos(np.pi * np.clip(t / duration, 0.0, 1.0)))

    def sample(sim):
        sigma_xx, sigma_yy, _ = sim.stress
        return sigma_xx, sigma_yy, sim.state.Lx, sim.state.Ly

    if p["loading"] == "dynamic":
        sim = Simulation(state, engine(p), dt=dt)
        ramp = eps(np.arange(n_steps + 1) * dt)
        Lx, Ly = Lx0 * np.exp(-ramp), Ly0 * np.exp(-(sign * ramp))
        samples = [sample(sim)]
        for first, last in zip(sample_steps[:-1], sample_steps[1:], strict=True):
            sim.follow_path(Lx[first:last + 1], Ly[first:last + 1])
            samples.append(sample(sim))
        return np.array(samples), sim.n_steps
    force_tol, max_iterations = p["quasistatic.force_tol"], p["quasistatic.max_iterations"]
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    sim = Simulation(state, engine(p))
    sim.minimise(force_tol, max_iterations, dt_max, "the start")
    samples = [sample(sim)]
    targets = eps(sample_steps * dt)
    for before, after in zip(targets[:-1], targets[1:], strict=True):
        count = max(1, math.ceil(abs(after - before) / p["quasistatic.strain_step"] - 1e-9))
        for fraction in np.arange(1, count + 1) / count:
            step = before + fraction * (after - before)
            sim.deform_affinely(Lx0 * np.exp(-step), Ly0 * np.exp(-(sign * step)))
            sim.minimise(force_tol, max_iterations, dt_max, "an increment")
        samples.append(sample(sim))
    return np.array(samples), sim.n_steps


@pytest.mark.parametrize("loading", ["dynamic", "quasistatic"])
@pytest.mark.parametrize("protocol", PROTOCOLS)
def test_the_fitted_protocols_are_the_papers_ramps_written_out(packing_100, protocol, loading):
    """Each fitted protocol by each method, run through its one-segment preset of the path
    machinery, gives the samples of the ramp written out from its definition (paper_ramp):
    the same box at every sample, the same stresses, the same step or evaluation count. Both
    run in this process on copies of one packing, the same steps on the same numbers, so on
    any machine they agree to rounding (the stresses are summed in another order by the
    measurement than by the force loop)."""
    p, prep = packing_100
    q = params.validate({**p, "loading": loading})
    run, _ = run_path(copy.deepcopy(prep.state), q, protocol)
    ds = run.to_dataset()
    expected, n_steps = paper_ramp(copy.deepcopy(prep.state), q, protocol)
    found = np.column_stack([ds[name].values for name in ("sigma_xx", "sigma_yy", "Lx", "Ly")])
    np.testing.assert_allclose(found[:, 2:], expected[:, 2:], rtol=1e-14)
    np.testing.assert_allclose(found[:, :2], expected[:, :2], rtol=1e-12)
    assert ds.attrs["n_steps"] == n_steps
    assert "segment" not in ds.coords and "max_held_stress_error" not in ds.attrs
    assert abs(float(ds[DRIVING_STRAIN[protocol]][-1])) > 0.0  # the ramp did strain the box


def test_the_preparation_by_the_walls_stops_at_p0_on_a_check(packing_100):
    """Walls on both axes (eqs. 7-8) bring packing_100 to p0 within prepare.pressure_tol and
    stop at a check, every prepare.check_interval."""
    p, prep = packing_100
    assert abs(prep.pressure - p["p0"]) / p["p0"] < p["prepare.pressure_tol"]
    assert abs(prep.tau) < p["prepare.shear_tol"] * prep.pressure
    check_steps = round(p["prepare.check_interval"] / scales.time_step(p, "prepare.dt_fraction"))
    assert prep.n_steps > 0 and prep.n_steps % check_steps == 0


def test_two_segments_at_the_same_peak_rate_pass_the_box_states_of_their_sum():
    """Segments (d1, T1) and (d2, T2) in one direction with |d|/T equal: the same straight
    line in (eps_xx, eps_yy), traversed monotonically, to the same end box, at the same peak
    rate, in the same total time, as the one segment (d1 + d2, T1 + T2)."""
    direction = np.array([0.01, -0.004])
    one = StrainPath((Segment(1.0, *direction),))
    two = StrainPath((Segment(0.3, *(0.3 * direction)), Segment(0.7, *(0.7 * direction))))
    t = np.linspace(0.0, 1.0, 2001)
    for path in (one, two):
        eps_xx, eps_yy = path.strains(t)
        np.testing.assert_allclose(eps_yy, eps_xx * direction[1] / direction[0], rtol=1e-12, atol=1e-18)
        assert np.all(np.diff(eps_xx) >= 0.0)
        np.testing.assert_allclose((eps_xx[-1], eps_yy[-1]), direction, rtol=1e-14)
    assert two.peak_rate == pytest.approx(one.peak_rate, rel=1e-14)
    np.testing.assert_allclose(two.box_lengths(0.3, 0.2, t[-1:]), one.box_lengths(0.3, 0.2, t[-1:]), rtol=1e-14)
    # the time parameterisation differs: the two-segment path rests at the junction
    assert two.strains(np.array([0.3]))[0][0] == pytest.approx(0.003, rel=1e-14)
    assert one.strains(np.array([0.3]))[0][0] != pytest.approx(0.003, rel=1e-3)


def test_two_segments_load_an_elastic_packing_to_the_state_of_their_sum(packing_100):
    """Quasi-statically (rate-free), the two-segment path and its one-segment sum bring a
    packing within its elastic range to the same state: same end box, same stress."""
    p, prep = packing_100
    q = params.validate({**p, "loading": "quasistatic", "quasistatic.strain_step": 5e-6,
                         "quasistatic.force_tol": 1e-8})
    one = {**q, "custom.segments": [{"duration": 0.02, "eps_xx": 2e-5, "eps_yy": -1e-5}]}
    two = {**q, "custom.segments": [{"duration": 0.01, "eps_xx": 1e-5, "eps_yy": -5e-6},
                                    {"duration": 0.01, "eps_xx": 1e-5, "eps_yy": -5e-6}]}
    runs = [run_path(copy.deepcopy(prep.state), params.validate(r), "custom")[0].to_dataset()
            for r in (one, two)]
    assert runs[0].sizes["sample"] == 5 and runs[1].sizes["sample"] == 9
    for name in ("Lx", "Ly"):
        assert float(runs[1][name][-1]) == pytest.approx(float(runs[0][name][-1]), rel=1e-14)
    load = abs(float(runs[0].sigma_xx[-1] - runs[0].sigma_xx[0]))
    assert load > 1e-4 * p["p0"]  # the path does load the packing
    for name in ("sigma_xx", "sigma_yy"):
        assert float(runs[1][name][-1]) == pytest.approx(float(runs[0][name][-1]), abs=1e-4 * load)


def test_the_held_axis_keeps_its_stress_within_the_preparation_tolerance_quasi_statically(small_packing, small_params):
    """Biaxial compression in x with sigma_yy held at 1.2 p0 (so the hold must first move the
    wall): every sample within prepare.pressure_tol of the target, while eps_xx follows its
    ramp, y expands and sigma_xx rises."""
    q = params.validate({**small_params, "loading": "quasistatic", "biaxial.strain": 0.01,
                         "biaxial.duration": 0.16, "biaxial.stress_ratio": 1.2, "n_samples": 11})
    ds = run_path(copy.deepcopy(small_packing.state), q, "biaxial")[0].to_dataset()
    target = 1.2 * q["p0"]
    held = np.abs(ds.sigma_yy.values[1:] - target) / target
    assert held.max() < q["prepare.pressure_tol"]
    assert ds.attrs["max_held_stress_error"] == pytest.approx(held.max(), rel=1e-12)
    assert float(ds.eps_xx[-1]) == pytest.approx(0.01, rel=1e-12)
    assert float(ds.eps_yy[1]) > 0.0  # compressed in y at first to raise sigma_yy to 1.2 p0
    assert float(ds.eps_yy[-1]) < float(ds.eps_yy[1])  # then y expands as x is compressed
    assert float(ds.sigma_xx[-1]) > max(target, float(ds.sigma_xx[1]))
    assert ds.segment.values.tolist() == [0] * 11


# Largest |sigma_yy - target|/target of the dynamic hold at the default peak rate (peak
# inertial number 4.9e-4) on small_packing (N = 200, eps_xx 0.02 in 0.32 s): measured 0.0037
# (0.028 at ten times the rate; 0.019 with the preparation's wall_mass and gamma_w).
DYNAMIC_HOLD_BOUND = 0.006


def test_the_held_axis_keeps_its_stress_within_a_bound_dynamically(small_packing, small_params):
    """The y wall of eqs. 7-8 (hold.wall_mass, hold.gamma_w) holds sigma_yy at p0 within
    DYNAMIC_HOLD_BOUND at the shear ramp's peak rate; a ten times faster ramp strays further
    (the error is mostly the wall's viscous lag, hold.gamma_w times the strain rate)."""
    q = params.validate({**small_params, "biaxial.strain": 0.02, "biaxial.duration": 0.32, "n_samples": 21})
    ds = run_path(copy.deepcopy(small_packing.state), q, "biaxial")[0].to_dataset()
    assert ds.attrs["peak_inertial_number"] == pytest.approx(4.9e-4, rel=0.05)
    error = np.abs(ds.sigma_yy.values[1:] - q["p0"]) / q["p0"]
    assert error.max() < DYNAMIC_HOLD_BOUND
    assert ds.attrs["max_held_stress_error"] == pytest.approx(error.max(), rel=1e-12)
    assert float(ds.eps_yy[-1]) < -0.005  # y gave way: eps_yy = 0 would have sigma_yy rise
    fast = run_path(copy.deepcopy(small_packing.state), {**q, "biaxial.duration": 0.032},
                        "biaxial")[0].to_dataset()
    assert fast.attrs["max_held_stress_error"] > error.max()


@pytest.fixture(scope="module")
def elastic_crystal():
    """120 nearly equal discs (radii within 0.5 %) on a triangular lattice, every contact
    overlapping by about 2 % of the radius, relaxed to its energy minimum: an elastic solid
    whose response is not affine (the radii differ)."""
    p = engine_params()
    radius = 5e-3
    x, y, Lx, Ly = triangular_lattice(10, 12, radius, 2 * radius - 2e-4)
    n = x.size
    r = radius * (1 + 0.005 * np.random.default_rng(1).uniform(-1, 1, n))
    q = params.validate({**p, "n_particles": n, "r_min": 0.99 * radius, "r_max": 1.01 * radius,
                         "cyclic.amplitude": 1e-3, "cyclic.cycles": 1, "cyclic.duration": 0.2,
                         "n_samples": 11, "quasistatic.force_tol": 1e-9, "quasistatic.strain_step": 1e-4})
    sim = Simulation(make_state(x, y, np.zeros(n), np.zeros(n), r, Lx, Ly, q["density"]), engine(q))
    sim.minimise(1e-9, 100000, scales.time_step(q, "quasistatic.dt_max"), "the crystal")
    return q, sim.state


@pytest.mark.parametrize("loading,displacement_bound,stress_rtol", [("quasistatic", 1e-8, 1e-9),
                                                                     ("dynamic", 1e-7, 1e-8)])
def test_an_elastic_crystal_sheared_forth_and_back_returns_to_its_start(elastic_crystal, loading,
                                                                       displacement_bound, stress_rtol):
    """One pure-shear cycle 0 -> +1e-3 -> -1e-3 -> 0: positions (over the radius) and stress
    return to the start; measured 3e-10 (quasistatic) and 5e-9 (dynamic, the damped lag)."""
    q, start = elastic_crystal
    run, sim = run_path(copy.deepcopy(start), params.validate({**q, "loading": loading}), "cyclic")
    ds = run.to_dataset()
    assert float(ds.gamma.max()) == pytest.approx(1e-3, rel=1e-9)
    assert float(ds.gamma.min()) == pytest.approx(-1e-3, rel=1e-9)
    assert float(ds.tau.max()) > 1e-3 * float(ds.sigma_v[0])  # the cycle does load the crystal
    assert ds.n_contacts.values.min() == 3 * start.n  # no contact opens: elastic
    a, b = start.in_label_order(), sim.state.in_label_order()
    dx = np.mod(b["x"] - a["x"] + 0.5 * start.Lx, start.Lx) - 0.5 * start.Lx
    dy = np.mod(b["y"] - a["y"] + 0.5 * start.Ly, start.Ly) - 0.5 * start.Ly
    assert np.max(np.hypot(dx, dy)) < displacement_bound * q["r_min"]
    for name in ("sigma_xx", "sigma_yy"):
        assert float(ds[name][-1]) == pytest.approx(float(ds[name][0]), rel=stress_rtol)
    if loading == "quasistatic":
        assert int(ds.minimiser_iterations[1:].sum()) > 0  # not affine: the discs relaxed


def test_path_presets_sample_each_segment_at_the_same_density_in_time():
    p = params.validate({"n_samples": 11})
    reversal = preset_path("reversal", p)
    assert [s.duration for s in reversal.segments] == [1.6, 3.2]
    cyclic = preset_path("cyclic", p)
    assert len(cyclic.segments) == 2 * p["cyclic.cycles"] + 1
    assert cyclic.peak_rate == pytest.approx(reversal.peak_rate, rel=1e-12)
    assert cyclic.peak_rate == pytest.approx(preset_path("shear", p).peak_rate, rel=1e-12)
    assert preset_path("biaxial", p).segments[0].hold_yy == p["p0"]
    assert set(PATH_PROTOCOLS).isdisjoint(PROTOCOLS)


def test_runs_of_a_reversal_stack_into_an_ensemble_with_a_non_monotonic_gamma(tmp_path):
    options = ["--set", "n_particles=64", "--set", "reversal.strain=0.004", "--set",
               "reversal.duration=0.02", "--set", "n_samples=5"]
    runs = []
    for seed in (2, 1):
        folder = tmp_path / f"packing{seed}"
        folder.mkdir()
        packing, _ = cli_packing(folder, seed, options)
        runs.append(tmp_path / f"seed{seed}.nc")
        result = run_biaxial("run", "--protocol", "reversal", "--packing", packing, *options, "--out", runs[-1])
        assert result.returncode == 0, result.stderr
    out = tmp_path / "ensemble_reversal.nc"
    result = run_biaxial("gather", *runs, "--out", out)
    assert result.returncode == 0, result.stderr
    with xr.open_dataset(out) as ens:
        gamma = ens.gamma.values
        assert ens.seed.values.tolist() == [1, 2]
        assert gamma.argmax() == 4 and gamma[-1] == pytest.approx(-0.004, rel=1e-9)
        assert ens.segment.values.tolist() == [0] * 5 + [1] * 8
        assert ens.tau.dims == ("realization", "sample") and ens.tau_mean.size == 13
        assert ens.attrs["protocol"] == "reversal"


BAD_SPECS = {
    "zero duration": (["--set", "reversal.duration=0"], "'reversal.duration'"),
    "zero duration of a custom segment": (
        ["--protocol", "custom", "--set", "custom.segments=[{duration: 0, eps_xx: 0.01}]"], "'custom.segments'"),
    "both axes hold": (
        ["--protocol", "custom", "--set",
         "custom.segments=[{duration: 0.1, eps_xx: 0.01, sigma_xx: 100, sigma_yy: 100}]"],
        "holds a stress on both axes"),
    "unknown preset": (["--protocol", "spiral"], "invalid choice 'spiral'"),
    "stress target 0": (["--protocol", "biaxial", "--set", "biaxial.stress_ratio=0"], "'biaxial.stress_ratio'"),
    "negative stress target": (
        ["--protocol", "custom", "--set", "custom.segments=[{duration: 0.1, eps_xx: 0.01, sigma_yy: -5}]"],
        "'custom.segments'"),
}


@pytest.fixture(scope="module")
def cli_packing_64(tmp_path_factory):
    out, _ = cli_packing(tmp_path_factory.mktemp("paths"), 5, ["--set", "n_particles=64"])
    return out


@pytest.mark.parametrize("case", BAD_SPECS)
def test_a_bad_path_spec_exits_2_in_one_line_and_writes_nothing(cli_packing_64, tmp_path, case):
    options, expected = BAD_SPECS[case]
    if "--protocol" not in options:
        options = ["--protocol", "reversal", *options]
    out = tmp_path / "run.nc"
    result = run_biaxial("run", "--packing", cli_packing_64, *options, "--out", out)
    assert result.returncode == 2
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and expected in lines[0], result.stderr
    assert list(tmp_path.iterdir()) == []


def test_a_path_no_simulation_can_follow_is_refused_when_the_parameters_are_validated():
    with pytest.raises(ParameterError, match="custom.segments.*segment 1: axis yy both ramps"):
        params.validate({"custom.segments": [{"duration": 1.0, "eps_xx": 0.01},
                                             {"duration": 1.0, "eps_yy": 0.01, "sigma_yy": 100.0}]})
    with pytest.raises(ValueError, match="one segment at least"):
        StrainPath(())
