"""Failure records: a failed realization leaves a record in place of its file, costs only
itself, and is named downstream (ensemble, fit record, tables, database)."""

from __future__ import annotations

import netCDF4
import numpy as np
import pytest
import xarray as xr

from biaxial import ensemble, failures
from biaxial.errors import InputFileError, SimulationError
from cli_runner import run_cli
from runfiles import write_run

SMALL = ["--set", "n_particles=64", "--set", "n_samples=5", "--set", "shear.duration=0.01"]


@pytest.fixture(scope="module")
def violent_packing(tmp_path_factory):
    """A packing whose discs move by more than r_min/4 in the first step: every run of it is
    an unstable simulation (exit 3), a real failure of the engine's own check."""
    from biaxial import cli

    folder = tmp_path_factory.mktemp("violent")
    packing = folder / "packing.nc"
    assert cli.main(["prepare", "--seed", "4", "--set", "n_particles=64", "--out", str(packing)]) == 0
    with netCDF4.Dataset(packing, "a") as nc:
        nc["vx"][:] = np.random.default_rng(0).normal(0.0, 300.0, len(nc["vx"][:]))
    return packing


def test_a_failed_run_leaves_a_record_only_with_the_option(monkeypatch, tmp_path, violent_packing, capsys):
    plain = tmp_path / "plain.nc"
    code = run_cli(monkeypatch, ["run", "--protocol", "shear", "--packing", str(violent_packing),
                                 *SMALL, "--out", str(plain)])
    assert code == SimulationError.exit_code and not plain.exists()
    capsys.readouterr()

    out = tmp_path / "shear.nc"
    code = run_cli(monkeypatch, ["run", "--protocol", "shear", "--packing", str(violent_packing),
                                 *SMALL, "--out", str(out), "--failure-record"])
    assert code == 0
    err = capsys.readouterr().err
    assert err.count("\n") == 1 and "unstable simulation" in err
    failure = failures.read_record(out)
    assert failure is not None and failure.stage == "run shear" and failure.seed == 4
    assert failure.exit_code == SimulationError.exit_code and "unstable" in failure.message
    record = xr.open_dataset(out)
    assert record.attrs["status"] == "failed" and record.attrs["protocol"] == "shear"
    assert not record.data_vars  # no data: nothing can be taken for a run
    assert failures.failed_attempts(out) == 1 and failures.last_attempt_failed(out)
    assert "run shear failed (exit 3)" in failures.last_failure_text(out)


def test_a_run_of_a_failed_packing_inherits_its_failure(monkeypatch, tmp_path, capsys):
    packing = tmp_path / "packing.nc"
    failure = failures.Failure("prepare", 9, 3, "energy minimisation failed at box update 51")
    failures.write_record(packing, failure, {"n_particles": 64})
    assert failures.read_record(packing) == failure

    out = tmp_path / "iso.nc"
    code = run_cli(monkeypatch, ["run", "--protocol", "isotropic", "--packing", str(packing),
                                 "--out", str(out)])
    assert code == InputFileError.exit_code and not out.exists()
    assert "is a failure record: seed 9: prepare failed" in capsys.readouterr().err

    code = run_cli(monkeypatch, ["run", "--protocol", "isotropic", "--packing", str(packing),
                                 "--out", str(out), "--failure-record"])
    assert code == 0 and failures.read_record(out) == failure


def test_attempts_count_failures_and_a_success_ends_them(tmp_path):
    path = tmp_path / "seed1.nc"
    assert failures.failed_attempts(path) == 0 and not failures.last_attempt_failed(path)
    failures.note_success(path)  # a file that never failed gets no log
    assert not failures.attempts_path(path).exists()
    for attempt in (1, 2):
        failures.write_record(path, failures.Failure("run shear", 1, 3, f"try {attempt}"), {})
        assert failures.failed_attempts(path) == attempt and failures.last_attempt_failed(path)
    assert failures.last_failure_text(path).endswith("try 2")
    failures.note_success(path)
    assert failures.failed_attempts(path) == 2 and not failures.last_attempt_failed(path)


def _runs(tmp_path, seeds, failed):
    paths = []
    for seed in seeds:
        path = tmp_path / f"seed{seed}.nc"
        if seed in failed:
            failures.write_record(path, failures.Failure("prepare", seed, 3, f"no minimum {seed}"),
                                  {}, "shear")
        else:
            write_run(path, seed, "shear")
        paths.append(path)
    return paths


def test_gather_stacks_the_seeds_that_succeeded_and_names_the_others(tmp_path):
    paths = _runs(tmp_path, range(1, 11), failed={4})
    out = tmp_path / "ensemble.nc"
    stacked = ensemble.gather(paths, out)
    assert list(stacked.seed.values) == [1, 2, 3, 5, 6, 7, 8, 9, 10]
    written = xr.open_dataset(out)
    assert written.attrs["n_realizations"] == 9
    assert list(np.atleast_1d(written.attrs["missing_seeds"])) == [4]
    assert failures.missing_from_attrs(written.attrs) == {
        4: {"stage": "prepare", "exit_code": 3, "message": "no minimum 4"}}


def test_gather_refuses_more_failures_than_the_fraction_naming_them(tmp_path):
    paths = _runs(tmp_path, range(1, 11), failed={2, 7})
    with pytest.raises(SimulationError, match=r"2 of 10 realizations failed \(seeds 2, 7\)"):
        ensemble.stack(paths)  # 20 % > the default 10 %
    assert ensemble.stack(paths, max_failed_fraction=0.2).attrs["n_realizations"] == 8
    with pytest.raises(SimulationError, match="every realization failed"):
        ensemble.stack(paths[1:2] + paths[6:7], max_failed_fraction=1.0)


def test_gather_refuses_runs_made_with_other_parameters_than_the_points(tmp_path):
    from biaxial import params

    paths = [write_run(tmp_path / f"seed{seed}.nc", seed, "shear", overrides={"k": 5000.0})
             for seed in (1, 2)]
    with pytest.raises(InputFileError, match=r"parameter 'k' = 5000.0, but the point's parameters have 10000.0"):
        ensemble.stack(paths, expected=params.validate({"n_samples": 11}))
    assert ensemble.stack(paths, expected=params.validate({"n_samples": 11, "k": 5000.0})).sizes["realization"] == 2


def test_fit_record_and_table_name_the_missing_seeds(tmp_path):
    from biaxial.report.tables import missing_text

    record = {"missing_seeds": {"isotropic": {}, "shear": {"4": {"stage": "prepare", "exit_code": 3,
                                                                 "message": "no minimum"}}}}
    text = missing_text(record)
    assert "- shear, seed 4: prepare failed (exit 3): no minimum" in text
    assert missing_text({"missing_seeds": {"isotropic": {}, "shear": {}}}) == ""
