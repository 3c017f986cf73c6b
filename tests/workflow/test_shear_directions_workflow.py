"""A study whose fits pool both shear directions (`fit: {shear_directions: 2}`) runs the
mirrored shear of each of its packings, gathers it and hands it to the fit; the database lists
its runs. Every run happens in a temporary working directory."""

from __future__ import annotations

import json
import sqlite3

import pytest

from biaxial.params import points
from biaxial.vocabulary.protocols import MIRRORED_SHEAR
from workflow_runs import job_counts, smoke_study
from workflow_runs import snakemake_with as snakemake


def config(fit: dict | None) -> dict:
    """The smoke config at 100 discs, its study with the given fit options (None: no key)."""
    return smoke_study({} if fit is None else {"fit": fit})


def test_both_directions_add_the_mirrored_runs_and_their_ensemble(tmp_path):
    one, two = tmp_path / "one", tmp_path / "two"
    one.mkdir()
    two.mkdir()
    plain = snakemake(one, config(None), "-n")
    pooled = snakemake(two, config({"shear_directions": 2}), "-n", "-p")
    assert plain.returncode == 0 and pooled.returncode == 0, pooled.stderr[-2000:]
    fewer, more = job_counts(plain.stdout), job_counts(pooled.stdout)
    assert {rule: more[rule] - fewer.get(rule, 0) for rule in more
            if more[rule] != fewer.get(rule, 0)} == {"run": 3, "gather": 1}
    assert MIRRORED_SHEAR not in plain.stdout
    fit_command = next(line for line in pooled.stdout.splitlines()
                       if line.startswith("Shell command: biaxial fit "))
    content = config(None)
    (pid,) = points.expand_studies(content["parameters"], content["studies"])[0]
    assert "--shear-directions 2" in fit_command
    assert f"--mirrored-shear results/points/{pid}/" in fit_command


@pytest.mark.slow
def test_the_pooled_study_runs_to_its_fit_and_database(tmp_path):
    content = config({"shear_directions": 2})
    result = snakemake(tmp_path, content, "--cores", "2")
    assert result.returncode == 0, result.stderr[-3000:]
    found, _ = points.expand_studies(content["parameters"], content["studies"])
    (pid,) = found
    (seedset,) = [path for path in (tmp_path / "results" / "points" / pid).glob("seeds-*")]
    record = json.loads((seedset / "fit.json").read_text())
    assert record["settings"]["shear_directions"] == 2
    assert record["settings"]["inputs"][MIRRORED_SHEAR] == f"ensemble_{MIRRORED_SHEAR}.nc"
    title = (seedset / "table2.md").read_text().splitlines()[0]
    assert "over 3 realizations, each sheared both ways" in title
    with sqlite3.connect(tmp_path / "results" / "experiments.sqlite") as con:
        rows = con.execute("SELECT protocol, COUNT(*) FROM runs GROUP BY protocol").fetchall()
    assert dict(rows) == {"isotropic": 3, "shear": 3, MIRRORED_SHEAR: 3}
