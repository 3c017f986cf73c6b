"""`biaxial moduli`: its file, its errors, and its moduli against the quasi-static runs'
initial slopes."""

import numpy as np
import pytest
import xarray as xr

from biaxial.dem.linear_response import VARIABLES, linear_response
from biaxial.dem.state import make_state, packing_dataset, packing_state
from biaxial.failures import Failure, failed_attempts, read_record, write_record
from biaxial.files import open_netcdf, read_netcdf, read_packing_file, write_netcdf
from biaxial.params import validate
from cli_runner import run_cli
from engine_settings import engine
from test_cf import cf_findings

N = 100


@pytest.fixture(scope="module")
def packings(tmp_path_factory):
    """Packings of 100 discs made by `biaxial prepare`, seeds 1-4."""
    folder = tmp_path_factory.mktemp("packings")
    paths = []
    with pytest.MonkeyPatch.context() as monkeypatch:
        for seed in range(1, 5):
            path = folder / f"packing{seed}.nc"
            assert run_cli(monkeypatch, ["prepare", "--seed", str(seed), "--set", f"n_particles={N}",
                                         "--out", str(path)]) == 0
            paths.append(path)
    return paths


def test_file_holds_every_variable_and_the_library_values(monkeypatch, packings, tmp_path, capsys):
    out = tmp_path / "moduli.nc"
    assert run_cli(monkeypatch, ["moduli", "--packing", str(packings[0]), "--out", str(out)]) == 0
    summary = capsys.readouterr().out.strip()
    assert "\n" not in summary and str(out) in summary and "2B =" in summary
    moduli = open_netcdf(out, "moduli")
    p = validate({"n_particles": N})
    expected = linear_response(packing_state(read_packing_file(packings[0]), engine(p).discs), engine(p))  # the same code in one process
    for name, (units, _) in VARIABLES.items():
        assert moduli[name].dims == () and moduli[name].attrs["units"] == units, name
        assert float(moduli[name]) == pytest.approx(expected[name], rel=1e-9, abs=1e-9), name
    assert moduli.attrs["protocol"] == "moduli" and moduli.attrs["seed"] == 1
    assert moduli.attrs["n_particles"] == N and moduli.attrs["quasistatic.dt_max"] == p["quasistatic.dt_max"]
    for key in ("biaxial_version", "numba_version", "wall_seconds", "cpu_seconds", "n_steps"):
        assert key in moduli.attrs, key
    with xr.open_dataset(out) as raw:
        assert raw.attrs["Conventions"] == "CF-1.8"
        assert not [name for name in raw.attrs if "." in name]
    assert cf_findings(out, tmp_path) == []


def test_bad_input_is_one_line_and_writes_nothing(monkeypatch, packings, tmp_path, capsys):
    out = tmp_path / "moduli.nc"
    cases = [
        (["--packing", str(tmp_path / "missing.nc")], 2, "does not exist"),
        (["--packing", str(packings[0]), "--set", "n_particles=200"], 2, "n_particles"),
        (["--packing", str(packings[0]), "--set", "no_such_key=1"], 2, "no_such_key"),
    ]
    for options, code, cause in cases:
        assert run_cli(monkeypatch, ["moduli", *options, "--out", str(out)]) == code
        error = capsys.readouterr().err.strip()
        assert "\n" not in error and cause in error
        assert not out.exists()


def loose_packing(packing, path):
    """``packing`` expanded by 3 % (it unjams when relaxed), written at ``path``."""
    values, attrs = read_netcdf(packing, "packing", variables=("x", "y", "r", "vx", "vy"))
    p = validate({"n_particles": N})
    state = make_state(values["x"] * 1.03, values["y"] * 1.03, values["vx"], values["vy"], values["r"],
                       attrs["Lx"] * 1.03, attrs["Ly"] * 1.03, p["density"])
    write_netcdf(packing_dataset(state, {key: attrs[key] for key in ("n_particles", "seed")}), path)
    return path


def test_unjammed_packing_exits_as_a_failed_simulation(monkeypatch, packings, tmp_path, capsys):
    """A packing file expanded by 3 % (it unjams when relaxed): exit code 3, no file."""
    loose = loose_packing(packings[1], tmp_path / "loose.nc")
    out = tmp_path / "moduli.nc"
    assert run_cli(monkeypatch, ["moduli", "--packing", str(loose), "--out", str(out)]) == 3
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "unjammed" in error and "nan" not in error.lower()
    assert not out.exists()


def test_moduli_are_the_quasistatic_runs_initial_slopes(monkeypatch, packings, tmp_path):
    """2B, 2G and the couplings against the first increment of `biaxial run --set
    loading=quasistatic` (isotropic and shear, 11 samples to a strain of 2e-5, so the first
    sample is at 4.9e-7; increments of 2e-6; minimised to 1e-9 of the mean contact force) on
    four packings of 100 discs.

    Tolerance 2e-4 of 2B: the secant over the first sample differs from the tangent by the
    curvature of the stress, about 5e-7 d ln(2G)/d gamma ~ 2e-5 relative (the slope over the
    whole 2e-5 is off by a few 1e-4), and the residual force of 1e-9 moves the stress by about
    1e-8 N/m against a stress change 2G 4.9e-7 ~ 6e-4 N/m: 2e-5.
    """
    for path in packings:
        moduli_file = tmp_path / f"{path.stem}_moduli.nc"
        assert run_cli(monkeypatch, ["moduli", "--packing", str(path), "--out", str(moduli_file)]) == 0
        moduli = open_netcdf(moduli_file, "moduli")
        two_B = 2 * float(moduli["B"])
        slopes = {}
        for protocol, driving in (("isotropic", "eps_v"), ("shear", "gamma")):
            run_file = tmp_path / f"{path.stem}_{protocol}.nc"
            assert run_cli(monkeypatch, [
                "run", "--protocol", protocol, "--packing", str(path), "--set", "loading=quasistatic",
                "--set", f"{protocol}.strain=2e-5", "--set", "n_samples=11",
                "--set", "quasistatic.strain_step=2e-6", "--set", "quasistatic.force_tol=1e-9",
                "--out", str(run_file)]) == 0
            run = open_netcdf(run_file, "run")
            strain = run[driving].values
            for stress in ("sigma_v", "tau"):
                values = run[stress].values
                slopes[stress, driving] = (values[1] - values[0]) / (strain[1] - strain[0])
        predicted = {("sigma_v", "eps_v"): two_B, ("tau", "eps_v"): float(moduli["A"]),
                     ("tau", "gamma"): 2 * float(moduli["G"]),
                     ("sigma_v", "gamma"): float(moduli["A"]) - 2 * float(moduli["tau"])}
        for key, value in predicted.items():
            assert slopes[key] == pytest.approx(value, abs=2e-4 * two_B), (path.name, key)
        assert np.isfinite(list(slopes.values())).all()


def test_a_failed_calculation_or_packing_leaves_a_failure_record(monkeypatch, packings, tmp_path,
                                                                 capsys):
    """With --failure-record (as the workflow runs it): exit 0 and a failure record of the
    stage that failed, for the unjammed packing and for a packing that is itself a record."""
    loose = loose_packing(packings[1], tmp_path / "loose.nc")
    out = tmp_path / "moduli.nc"
    assert run_cli(monkeypatch, ["moduli", "--packing", str(loose), "--out", str(out),
                                 "--failure-record"]) == 0
    assert "unjammed" in capsys.readouterr().err
    failure = read_record(out)
    assert (failure.stage, failure.seed, failure.exit_code) == ("moduli", 2, 3)
    assert "unjammed" in failure.message and failed_attempts(out) == 1
    assert open_netcdf(out, "failure record").attrs["protocol"] == "moduli"

    failed_packing = tmp_path / "failed_packing.nc"
    write_record(failed_packing, Failure("prepare", 5, 3, "no packing at p0"), validate({"n_particles": N}))
    inherited = tmp_path / "inherited.nc"
    assert run_cli(monkeypatch, ["moduli", "--packing", str(failed_packing), "--out", str(inherited),
                                 "--failure-record"]) == 0
    assert read_record(inherited) == Failure("prepare", 5, 3, "no packing at p0")
    capsys.readouterr()
    refused = tmp_path / "refused.nc"
    assert run_cli(monkeypatch, ["moduli", "--packing", str(failed_packing), "--out", str(refused)]) == 2
    assert "is a failure record" in capsys.readouterr().err and not refused.exists()
