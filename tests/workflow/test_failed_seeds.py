"""The workflow after a failure: one failed realization costs that realization only, a rerun
retries exactly it, and a file removed after a failure is made again by the same command.

Every run happens in a temporary working directory (``snakemake -s <repo>/Snakefile -d TMP``).
"""

from __future__ import annotations

import json
import sqlite3
from pathlib import Path

import netCDF4
import numpy as np
import pytest
import xarray as xr
import yaml

from biaxial import failures
from biaxial.params import points
from workflow_runs import SMOKE, job_counts, snakemake


@pytest.fixture(scope="module")
def study(tmp_path_factory):
    """A small study run to completion: (workdir, config, point dir, seed-set dir, packings)."""
    workdir = tmp_path_factory.mktemp("failed_seeds")
    config = yaml.safe_load(SMOKE.read_text())
    config["parameters"]["n_particles"] = 100
    config["max_failed_fraction"] = 0.5
    path = workdir / "config.yaml"
    path.write_text(yaml.safe_dump(config))
    result = snakemake(workdir, "--cores", "2", configfile=path)
    assert result.returncode == 0, result.stderr[-3000:]
    found, _ = points.expand_studies(config["parameters"], config["studies"])
    (pid,) = found
    point = workdir / "results" / "points" / pid
    seedset = point / points.seed_set_id(points.seed_list(config["seeds"]))
    packings = workdir / "results" / "packings" / points.preparation_id(found[pid])
    return workdir, path, point, seedset, packings


def make_violent(packing: Path) -> None:
    """Velocities that move discs by more than r_min/4 in one step: every run of this packing
    is an unstable simulation (exit 3), caught by the engine's own check."""
    with netCDF4.Dataset(packing, "a") as nc:
        nc["vx"][:] = np.random.default_rng(0).normal(0.0, 300.0, len(nc["vx"][:]))


@pytest.mark.slow
def test_a_removed_file_of_each_kind_is_made_again_by_the_same_command(study):
    workdir, config, point, seedset, packings = study
    removed = {"prepare": packings / "seed1.nc", "run": point / "runs" / "shear" / "seed2.nc",
               "gather": seedset / "ensemble_isotropic.nc", "fit": seedset / "fit.json"}
    for rule, path in removed.items():
        kept = path.with_name(path.name + ".kept")
        path.rename(kept)
        try:
            planned = job_counts(snakemake(workdir, "-n", configfile=config).stdout)
        finally:
            kept.rename(path)
        assert planned.get(rule) == 1, (rule, planned)  # the file's own job, however far downstream
    assert job_counts(snakemake(workdir, "-n", configfile=config).stdout) == {}
    removed["gather"].unlink()
    result = snakemake(workdir, "--cores", "2", configfile=config)
    assert result.returncode == 0, result.stderr[-2000:]
    assert removed["gather"].is_file() and job_counts(snakemake(workdir, "-n", configfile=config).stdout) == {}


@pytest.mark.slow
def test_a_failed_seed_costs_that_seed_and_a_rerun_retries_only_it(study):
    workdir, config, point, seedset, packings = study
    make_violent(packings / "seed2.nc")
    result = snakemake(workdir, "--cores", "2", configfile=config)
    assert result.returncode == 0, result.stderr[-3000:]
    runs = [point / "runs" / protocol / "seed2.nc" for protocol in ("isotropic", "shear")]
    for run in runs:
        failure = failures.read_record(run)
        assert failure is not None and failure.seed == 2 and "unstable simulation" in failure.message
        assert f"{run.relative_to(workdir)}: {failure.stage} failed (exit 3)" in result.stderr
    assert "retry exactly these" in result.stderr

    for protocol in ("isotropic", "shear"):
        ensemble = xr.open_dataset(seedset / f"ensemble_{protocol}.nc")
        assert list(ensemble.seed.values) == [1, 3]
        assert list(np.atleast_1d(ensemble.attrs["missing_seeds"])) == [2]
    fit = json.loads((seedset / "fit.json").read_text())
    assert set(fit["missing_seeds"]["shear"]) == {"2"} and fit["n_realizations"] == 2
    assert "- shear, seed 2: run shear failed (exit 3)" in (seedset / "table2.md").read_text()
    index = (workdir / "results" / "studies" / "smoke" / "index.md").read_text()
    assert "isotropic 2; shear 2" in index
    with sqlite3.connect(workdir / "results" / "experiments.sqlite") as db:
        rows = db.execute("SELECT protocol, seed, status, failure FROM runs ORDER BY protocol, seed").fetchall()
    assert [(p, s, st) for p, s, st, _ in rows] == [
        ("isotropic", 1, "ok"), ("isotropic", 2, "failed"), ("isotropic", 3, "ok"),
        ("shear", 1, "ok"), ("shear", 2, "failed"), ("shear", 3, "ok")]
    assert all("unstable simulation" in f for _, _, st, f in rows if st == "failed")

    # a rerun retries the two failed runs, and what depends on them, nothing else
    planned = job_counts(snakemake(workdir, "-n", configfile=config).stdout)
    assert planned.get("run") == 2 and "prepare" not in planned
    # more failures than the config allows stop the point, naming the seeds
    strict = yaml.safe_load(config.read_text())
    strict["max_failed_fraction"] = 0.1
    strict_path = config.with_name("strict.yaml")
    strict_path.write_text(yaml.safe_dump(strict))
    database = workdir / "results" / "experiments.sqlite"
    before = database.read_bytes()
    result = snakemake(workdir, "--cores", "2", configfile=strict_path)
    assert result.returncode != 0
    assert "1 of 3 realizations failed (seeds 2), more than max_failed_fraction = 0.1" in result.stderr
    assert database.read_bytes() == before  # the database was not touched

    # the cause removed, the same command makes the realization
    (packings / "seed2.nc").unlink()
    result = snakemake(workdir, "--cores", "2", configfile=config)
    assert result.returncode == 0, result.stderr[-3000:]
    assert all(failures.read_record(run) is None for run in runs)
    assert "failure records" not in result.stderr
    ensemble = xr.open_dataset(seedset / "ensemble_shear.nc")
    assert list(ensemble.seed.values) == [1, 2, 3] and len(np.atleast_1d(ensemble.attrs["missing_seeds"])) == 0


@pytest.mark.slow
def test_a_failed_database_rebuild_keeps_the_database(study, tmp_path):
    workdir, config, point, seedset, packings = study
    database = workdir / "results" / "experiments.sqlite"
    fit = seedset / "fit.json"
    good = fit.read_text()
    before = database.read_bytes()
    try:
        fit.write_text("{ not json")
        result = snakemake(workdir, "--cores", "1", "--forcerun", "database",
                           str(database.relative_to(workdir)), configfile=config)
        assert result.returncode != 0 and "database failed" in result.stderr
        assert database.read_bytes() == before
    finally:
        fit.write_text(good)
