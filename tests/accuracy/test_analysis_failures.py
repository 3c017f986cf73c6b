"""Where the methods fail, seen from the accuracy study: each failure is detected and named."""

from __future__ import annotations

import copy
from dataclasses import replace

import pytest

from biaxial import params
from biaxial.accuracy.analysis import Ensembles, quasi_static_verdicts
from biaxial.dem.protocols import prepare
from biaxial.ensemble import stack
from biaxial.errors import SimulationError
from biaxial.files import write_netcdf
from cli_runner import run_cli
from engine_settings import engine, run_path


@pytest.fixture(scope="module")
def tiny():
    p = params.validate({"n_particles": 30, "n_samples": 11})
    return p, prepare(engine(p), seed=2).state


def test_preparation_with_heavy_sluggish_walls_does_not_converge_and_says_why():
    p = params.validate({"n_particles": 20, "wall_mass": 50.0, "gamma_w": 1e4,
                         "prepare.max_time": 0.05})
    with pytest.raises(SimulationError) as info:
        prepare(engine(p), seed=1)
    message = str(info.value)
    assert "did not converge within prepare.max_time = 0.05 s" in message
    assert "|p - p0|/p0" in message and "wall_mass, gamma_w" in message


def test_the_prepare_command_reports_the_unconverged_preparation_in_one_line(
        tmp_path, monkeypatch, capsys):
    out = tmp_path / "packing.nc"
    code = run_cli(monkeypatch, ["prepare", "--seed", "1", "--set", "n_particles=20", "--set",
                                 "wall_mass=50", "--set", "gamma_w=10000", "--set",
                                 "prepare.max_time=0.05", "--out", str(out)])
    assert code == 3 and not out.exists()
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert "did not converge" in line and "check wall_mass, gamma_w" in line


def _ensembles(tmp_path, p, state, duration):
    q = params.validate({**p, "isotropic.duration": duration, "shear.duration": 10 * duration})
    runs, paths = {}, {}
    for protocol in ("isotropic", "shear"):
        run, _ = run_path(copy.deepcopy(state), q, protocol)
        run = replace(run, attrs={**run.attrs, **q, "seed": 2})
        paths[protocol] = tmp_path / f"{protocol}_{duration}.nc"
        write_netcdf(run, paths[protocol])
        runs[protocol] = run
    return q, runs, Ensembles(stack([paths["isotropic"]]), stack([paths["shear"]]))


def test_too_fast_ramps_are_flagged_as_the_engine_flags_them(tiny, tmp_path):
    p, state = tiny
    q, runs, ensembles = _ensembles(tmp_path, p, state, duration=0.002)  # I ~ 4e-2
    verdicts = quasi_static_verdicts(ensembles, q)
    for protocol in ("isotropic", "shear"):
        assert verdicts[protocol] == runs[protocol].attrs["quasi_static_warning"]
        assert "not quasi-static: peak inertial number" in verdicts[protocol]


def test_slow_ramps_get_the_engines_verdict_too(tiny, tmp_path):
    p, state = tiny
    q, runs, ensembles = _ensembles(tmp_path, p, state, duration=0.2)  # I ~ 4e-4
    verdicts = quasi_static_verdicts(ensembles, q)
    for protocol in ("isotropic", "shear"):
        assert verdicts[protocol] == runs[protocol].attrs["quasi_static_warning"]
        assert "peak inertial number" not in verdicts[protocol]
