"""The workflow's `paths:`: the paths beyond the fitted two run for every study point, are
gathered, predicted by the model fitted on isotropic compression and pure shear, and listed in
the database; without `paths:` none of it is in the DAG."""

from __future__ import annotations

import json
import sqlite3
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

REPO = Path(__file__).resolve().parents[2]
PATHS = ("reversal", "cyclic", "biaxial")
MODEL_PARAMETERS = ("B", "G", "s_max", "A0", "A_max", "beta_A")
TINY = {  # about a minute on two cores: short ramps of 100 discs, two cycles
    "parameters": {"n_particles": 100, "n_samples": 41, "isotropic.duration": 0.05,
                   "shear.duration": 0.4, "reversal.duration": 0.4, "cyclic.duration": 0.32,
                   "cyclic.cycles": 2, "biaxial.duration": 0.4},
    "seeds": 3,
    "studies": {"tiny": {}},
    "fit": {"plateau_tolerance": 0.5, "n_bootstrap": 50},
}


def snakemake(workdir: Path, config: dict, *args: str) -> subprocess.CompletedProcess:
    path = workdir / "config.yaml"
    path.write_text(yaml.safe_dump(config))
    cmd = [sys.executable, "-m", "snakemake", *args, "--cores", "2", "-s",
           str(REPO / "Snakefile"), "-d", str(workdir), "--configfile", str(path)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=workdir)


@pytest.fixture(scope="module")
def workdir(tmp_path_factory) -> Path:
    workdir = tmp_path_factory.mktemp("paths")
    result = snakemake(workdir, {**TINY, "paths": list(PATHS)})
    assert result.returncode == 0, result.stderr[-3000:]
    return workdir


def test_the_paths_are_run_gathered_and_predicted(workdir):
    (seed_set,) = (workdir / "results" / "points").glob("*/seeds-1-3")
    for path in PATHS:
        assert (seed_set / f"ensemble_{path}.nc").is_file()
        assert (seed_set / "paths" / "figures" / f"paths_{path}.png").stat().st_size > 10_000
    errors = (seed_set / "paths" / "paths_error.csv").read_text().splitlines()
    fit = json.loads((seed_set / "fit.json").read_text())
    if all(fit["parameters"][name]["value"] is not None for name in MODEL_PARAMETERS):
        assert {line.split(",")[0] for line in errors[1:]} == set(PATHS)
    else:  # 100 discs may leave a parameter unidentified: the tables say so
        assert errors[1:] == []
        assert "no prediction" in (seed_set / "paths" / "paths_error.md").read_text()


def test_the_database_lists_the_path_runs_and_ensembles(workdir):
    with sqlite3.connect(workdir / "results" / "experiments.sqlite") as con:
        runs = dict(con.execute("SELECT protocol, COUNT(*) FROM runs GROUP BY protocol"))
        ensembles = {row[0] for row in con.execute("SELECT protocol FROM ensembles")}
    assert runs == {protocol: 3 for protocol in ("isotropic", "shear", *PATHS)}
    assert ensembles == {"isotropic", "shear", *PATHS}


def test_without_paths_nothing_of_them_is_in_the_dag(tmp_path):
    result = snakemake(tmp_path, TINY, "-n")
    assert result.returncode == 0, result.stderr[-2000:]
    assert "rule paths:" not in result.stdout
    assert not any(f"protocol={path}" in result.stdout for path in PATHS)
