"""The workflow's `moduli` protocol: a study with `protocols: [moduli]` makes the linear
response of each of its packings, gathers them, adds the linear-response entries to fit.json,
Table 2 and the database, and costs one realization per failed seed; a config without
`protocols` plans no moduli job.

Every run happens in a temporary working directory (``snakemake -s <repo>/Snakefile -d TMP``).
"""

from __future__ import annotations

import csv
import json
import os
import sqlite3
import subprocess
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr

from biaxial import failures
from biaxial.params import points
from workflow_runs import job_counts, smoke_study
from workflow_runs import snakemake_with as snakemake

LINEAR_RESPONSE = ("B_linear_response", "G_linear_response", "A0_linear_response",
                   "A0_over_2B_linear_response")


def config(protocols: list[str] | None) -> dict:
    """The smoke config at 100 discs, its study with the given protocols (None: no key)."""
    content = smoke_study({} if protocols is None else {"protocols": protocols})
    content["max_failed_fraction"] = 0.5
    return content


def jobs(result: subprocess.CompletedProcess) -> dict[str, int]:
    return job_counts(result.stdout)


def test_a_config_without_protocols_plans_no_moduli_job(tmp_path):
    plain, with_moduli = tmp_path / "plain", tmp_path / "moduli"
    plain.mkdir()
    with_moduli.mkdir()
    planned = snakemake(plain, config(None), "-n", "-p")
    assert planned.returncode == 0, planned.stderr[-2000:]
    assert "moduli" not in planned.stdout  # no job, no file, no option of the fit
    more = jobs(snakemake(with_moduli, config(["moduli"]), "-n"))
    fewer = jobs(planned)
    assert {rule: more[rule] - fewer.get(rule, 0) for rule in more
            if more[rule] != fewer.get(rule, 0)} == {"moduli": 3, "gather": 1}


def test_an_unknown_protocol_stops_the_workflow_in_one_line(tmp_path):
    result = snakemake(tmp_path, config(["moduli", "modulus"]), "-n")
    assert result.returncode != 0
    assert ("config: study 'smoke': protocols: 'modulus' is not a protocol a study can add; "
            "choose from moduli") in result.stdout + result.stderr


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """The moduli study run to completion: (workdir, point dir, seed-set dir, packings)."""
    workdir = tmp_path_factory.mktemp("moduli_workflow")
    content = config(["moduli"])
    result = snakemake(workdir, content, "--cores", "2")
    assert result.returncode == 0, result.stderr[-3000:]
    found, _ = points.expand_studies(content["parameters"], content["studies"])
    (pid,) = found
    point = workdir / "results" / "points" / pid
    packings = workdir / "results" / "packings" / points.preparation_id(found[pid])
    return workdir, point, point / "seeds-1-3", packings


@pytest.mark.slow
def test_the_workflow_makes_moduli_files_ensemble_fit_table_and_database_rows(study):
    workdir, point, seedset, _ = study
    files = [point / "runs" / "moduli" / f"seed{seed}.nc" for seed in (1, 2, 3)]
    bulk = []
    for seed, path in enumerate(files, start=1):
        with xr.open_dataset(path) as run:
            assert run.attrs["protocol"] == "moduli" and run.attrs["seed"] == seed
            bulk.append(float(run["B"]))
    with xr.open_dataset(seedset / "ensemble_moduli.nc") as ens:
        assert ens["seed"].values.tolist() == [1, 2, 3]
        assert float(ens["B_mean"]) == pytest.approx(np.mean(bulk), rel=1e-12)
    fit = json.loads((seedset / "fit.json").read_text())
    entry = fit["linear_response"]["parameters"]["B"]
    assert entry["value"] == pytest.approx(np.mean(bulk), rel=1e-12)
    assert entry["ci_low"] <= entry["value"] <= entry["ci_high"]
    assert entry["method"] == "linear_response" and fit["settings"]["inputs"]["moduli"] == "ensemble_moduli.nc"
    with (seedset / "table2.csv").open() as handle:
        rows = {row["parameter"]: row for row in csv.DictReader(handle)}
    assert set(LINEAR_RESPONSE) <= set(rows) and "B" in rows
    assert float(rows["B_linear_response"]["value"]) == pytest.approx(entry["value"])
    assert "| B_linear_response |" in (seedset / "table2.md").read_text()
    with sqlite3.connect(workdir / "results" / "experiments.sqlite") as db:
        assert db.execute("SELECT seed, status FROM runs WHERE protocol = 'moduli' ORDER BY seed"
                          ).fetchall() == [(1, "ok"), (2, "ok"), (3, "ok")]
        assert db.execute("SELECT n_realizations FROM ensembles WHERE protocol = 'moduli'"
                          ).fetchall() == [(3,)]
        found = dict(db.execute("SELECT parameter, value FROM fits WHERE method = 'linear_response'"
                                ).fetchall())
        assert sorted(found) == sorted(LINEAR_RESPONSE)
        assert found["B_linear_response"] == pytest.approx(entry["value"])
        assert db.execute("SELECT COUNT(*) FROM fits WHERE parameter = 'B'").fetchone() == (1,)
    assert jobs(snakemake(workdir, config(["moduli"]), "-n")) == {}


def loosen(packing: Path) -> None:
    """The packing expanded by 3 % in place (it unjams when relaxed), its times kept: only
    the jobs asked for again see it."""
    times = packing.stat()
    with netCDF4.Dataset(packing, "a") as nc:
        for name in ("x", "y"):
            nc[name][:] = nc[name][:] * 1.03
        for name in ("Lx", "Ly"):
            nc.setncattr(name, nc.getncattr(name) * 1.03)
    os.utime(packing, ns=(times.st_atime_ns, times.st_mtime_ns))


@pytest.mark.slow
def test_a_failed_moduli_seed_costs_that_seed_and_a_rerun_retries_it(study):
    workdir, point, seedset, packings = study
    loosen(packings / "seed2.nc")
    failed = point / "runs" / "moduli" / "seed2.nc"
    result = snakemake(workdir, config(["moduli"]), "--cores", "2", "--forcerun",
                       str(failed.relative_to(workdir)))
    assert result.returncode == 0, result.stderr[-3000:]
    failure = failures.read_record(failed)
    assert failure is not None and failure.stage == "moduli" and "unjammed" in failure.message
    assert f"{failed.relative_to(workdir)}: moduli failed (exit 3)" in result.stderr
    with xr.open_dataset(seedset / "ensemble_moduli.nc") as ens:
        assert ens["seed"].values.tolist() == [1, 3]
        assert list(np.atleast_1d(ens.attrs["missing_seeds"])) == [2]
    fit = json.loads((seedset / "fit.json").read_text())
    assert set(fit["missing_seeds"]["moduli"]) == {"2"} and fit["linear_response"]["n_realizations"] == 2
    assert "- moduli, seed 2: moduli failed (exit 3)" in (seedset / "table2.md").read_text()
    with sqlite3.connect(workdir / "results" / "experiments.sqlite") as db:
        assert db.execute("SELECT status FROM runs WHERE protocol = 'moduli' AND seed = 2"
                          ).fetchone() == ("failed",)
    planned = jobs(snakemake(workdir, config(["moduli"]), "-n"))
    assert planned.get("moduli") == 1 and "run" not in planned and "prepare" not in planned
