"""Quasi-static loading: its small-strain limit, its convergence, and its failures."""

import numpy as np
import pytest
from helpers import cli_packing, engine_params, run_biaxial

from biaxial import params
from biaxial.dem import scales
from biaxial.dem.protocols import prepare
from biaxial.dem.state import make_state
from engine_settings import engine, run_path


def fresh(state, density):
    return make_state(state.x, state.y, state.vx, state.vy, state.r, state.Lx, state.Ly, density)


def duration_at_inertial_number(p, protocol, inertial):
    """Ramp duration (s) whose peak inertial number is ``inertial`` (peak rate pi a/(2T))."""
    peak_rate = scales.inertial_number(1.0, p)  # I per unit strain rate
    return np.pi * p[f"{protocol}.strain"] / (2.0 * inertial / peak_rate)


def elastic_slope(strain, stress, events_from):
    """d stress / d strain by a straight line through the samples before the first stress drop
    of ``events_from`` (the first plastic rearrangement); None when fewer than 6 samples."""
    drops = np.flatnonzero(np.diff(events_from) < 0)
    end = drops[0] + 1 if drops.size else strain.size
    if end < 6:
        return None
    return np.polyfit(strain[:end], stress[:end], 1)[0]


def test_small_strain_moduli_agree_with_a_slow_dynamic_ramp():
    """2B and 2G S0 of the quasi-static method against a dynamic ramp at peak I = 1e-5 (long
    against the packing's relaxation time: 0.39 s), on 400-disc packings, each over its strain
    range before the first rearrangement of the quasi-static run."""
    p = engine_params(n_particles=400, n_samples=51, **{"shear.strain": 5e-4, "isotropic.strain": 5e-4,
                                                        "quasistatic.strain_step": 1e-5})
    compared = {"isotropic": [], "shear": []}
    for seed in range(1, 7):
        packing = prepare(engine(p), seed).state
        for protocol in ("isotropic", "shear"):
            runs = {}
            for loading in ("dynamic", "quasistatic"):
                q = {**p, "loading": loading,
                     f"{protocol}.duration": duration_at_inertial_number(p, protocol, 1e-5)}
                run, _ = run_path(fresh(packing, p["density"]), params.validate(q), protocol)
                runs[loading] = run.to_dataset()
            driving = "eps_v" if protocol == "isotropic" else "gamma"
            stress = "sigma_v" if protocol == "isotropic" else "tau"
            quasi = runs["quasistatic"][stress].values
            slopes = [elastic_slope(runs[loading][driving].values, runs[loading][stress].values, quasi)
                      for loading in ("dynamic", "quasistatic")]
            if slopes[1] is not None:
                compared[protocol].append(slopes[1] / slopes[0])
    for protocol, ratios in compared.items():
        assert len(ratios) >= 3, protocol
        np.testing.assert_allclose(ratios, 1.0, rtol=0.01, err_msg=protocol)


def ensemble_curves(packings, q):
    """Per-seed tau/sigma_v and A/2B (realization x sample) of quasistatic shear runs."""
    ratio, anisotropy = [], []
    for state in packings:
        run = run_path(fresh(state, q["density"]), q, "shear")[0].to_dataset()
        ratio.append(run.tau.values / run.sigma_v.values)
        anisotropy.append(run.anisotropy.values)
    return np.array(ratio), np.array(anisotropy)


def test_halving_the_step_or_tightening_the_tolerance_moves_the_mean_curves_less_than_their_error():
    """On a small ensemble (4 packings of 200 discs, gamma to 0.05) the ensemble-mean
    tau/sigma_v and A/2B curves at half the strain step, or a tenth of the force tolerance,
    differ from the default ones by less than the statistical error of that difference: the
    RMS over the samples of the mean difference stays below twice the RMS of its standard
    error (the same packings, so the difference is paired seed by seed)."""
    base = engine_params(n_particles=200, loading="quasistatic", n_samples=26,
                         **{"shear.strain": 0.05})
    packings = [prepare(engine(base), seed).state for seed in (1, 2, 3, 4)]
    default = ensemble_curves(packings, base)
    finer = {
        "strain_step / 2": {**base, "quasistatic.strain_step": base["quasistatic.strain_step"] / 2},
        "force_tol / 10": {**base, "quasistatic.force_tol": base["quasistatic.force_tol"] / 10},
    }
    for label, q in finer.items():
        for name, reference, careful in zip(("tau/sigma_v", "A/2B"), default, ensemble_curves(packings, q), strict=True):
            difference = careful - reference
            change = np.sqrt(np.mean(difference.mean(axis=0) ** 2))
            error = np.sqrt(np.mean(difference.var(axis=0, ddof=1) / difference.shape[0]))
            assert change < 2.0 * error, (label, name, change, error)
            assert change > 0.0  # the finer setting did change the trajectories


SMALL = ["--set", "n_particles=64", "--set", "n_samples=5", "--set", "shear.strain=0.002",
         "--set", "isotropic.strain=0.002"]


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    return cli_packing(tmp_path_factory.mktemp("quasistatic"), 4, SMALL)[0]


@pytest.mark.parametrize("protocol", ["shear", "isotropic"])
def test_quasistatic_run_file_holds_the_dynamic_variables_and_the_minimiser_record(packing, tmp_path, protocol):
    import xarray as xr

    dynamic, quasi = tmp_path / "dynamic.nc", tmp_path / "quasi.nc"
    assert run_biaxial("run", "--protocol", protocol, "--packing", packing, *SMALL, "--out", dynamic).returncode == 0
    result = run_biaxial("run", "--protocol", protocol, "--packing", packing, *SMALL,
                     "--set", "loading=quasistatic", "--set", "quasistatic.strain_step=1e-4", "--out", quasi)
    assert result.returncode == 0, result.stderr
    d, q = xr.open_dataset(dynamic), xr.open_dataset(quasi)
    assert set(d.variables) <= set(q.variables)
    assert {"minimiser_iterations", "residual_force"} <= set(q.data_vars) - set(d.data_vars)
    for attr in ("loading", "n_force_evaluations", "strain_step", "force_tol"):
        assert attr in q.attrs, attr
    assert q.attrs["loading"] == "quasistatic" and d.attrs["loading"] == "dynamic"
    assert "dynamic ramp passes" in q.time.attrs["long_name"]


def test_bad_quasistatic_input_exits_2_with_one_line_naming_the_key(packing, tmp_path):
    cases = [
        (["run", "--protocol", "shear", "--packing", packing, "--set", "loading=bogus"], "loading"),
        (["run", "--protocol", "shear", "--packing", packing, "--set", "loading=quasistatic",
          "--set", "quasistatic.strain_step=0"], "quasistatic.strain_step"),
        (["run", "--protocol", "shear", "--packing", packing, "--set", "loading=quasistatic",
          "--set", "quasistatic.strain_step=1e-9"], "quasistatic.strain_step"),
        (["run", "--protocol", "shear", "--packing", packing, "--set", "quasistatic.force_tol=0"],
         "quasistatic.force_tol"),
        (["run", "--protocol", "shear", "--packing", packing, "--set", "quasistatic.max_iterations=0"],
         "quasistatic.max_iterations"),
        (["run", "--protocol", "shear", "--packing", packing, "--set", "quasistatic.between_samples_factor=0.5"],
         "quasistatic.between_samples_factor"),
        (["prepare", "--seed", 1, "--set", "prepare.method=anneal"], "prepare.method"),
    ]
    for args, key in cases:
        out = tmp_path / "out.nc"
        result = run_biaxial(*args, *SMALL[:2], "--out", out)
        assert result.returncode == 2, (args, result.stderr)
        assert f"'{key}'" in result.stderr, (args, result.stderr)
        assert len(result.stderr.strip().splitlines()) == 1 and "Traceback" not in result.stderr
        assert not out.exists() and not list(tmp_path.glob(".out.nc.*"))


def test_a_minimisation_that_does_not_converge_exits_3_naming_the_increment(packing, tmp_path):
    out = tmp_path / "out.nc"
    result = run_biaxial("run", "--protocol", "shear", "--packing", packing, *SMALL, "--set", "loading=quasistatic",
                     "--set", "quasistatic.strain_step=1e-4", "--set", "quasistatic.max_iterations=5",
                     "--set", "quasistatic.force_tol=1e-9", "--out", out)
    assert result.returncode == 3, result.stderr
    message = result.stderr.strip()
    assert len(message.splitlines()) == 1
    assert "energy minimisation failed at" in message and "quasistatic.max_iterations = 5" in message
    assert "residual force" in message
    assert not out.exists()


def test_minimiser_benchmark_reports_iterations_per_increment_in_both_regimes():
    from biaxial.dem.bench import run_minimiser_benchmark
    from biaxial.params.engine import strain_path

    p = engine_params(n_particles=64, **{"shear.strain": 0.01, "shear.duration": 0.05})
    results = run_minimiser_benchmark(engine(p), strain_path("shear", p), seed=2, increments=3)
    assert [r.regime for r in results] == ["small strain", "critical state"]
    for res in results:
        assert len(res.iterations) == 3 and min(res.iterations) > 0
        assert res.evaluations >= sum(res.iterations)
        assert res.ns_per_particle_iteration > 0
