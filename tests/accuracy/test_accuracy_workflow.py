"""`snakemake accuracy` builds the study from the ordinary point rules (dry runs)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml

from biaxial.accuracy import plan

REPO = Path(__file__).resolve().parents[2]


def dry_run(workdir: Path, configfile: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "accuracy", "-n", "--cores", "1", "-s",
           str(REPO / "Snakefile"), "-d", str(workdir), "--configfile", str(configfile)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=300, cwd=workdir)


def job_counts(stdout: str) -> dict[str, int]:
    stats = stdout[stdout.index("Job stats:"):].splitlines()[3:]
    return {line.split()[0]: int(line.split()[1]) for line in stats
            if len(line.split()) == 2 and line.split()[1].isdigit()}


def test_full_accuracy_target_runs_each_job_once_on_shared_packings(tmp_path):
    config = yaml.safe_load((REPO / "config" / "accuracy.yaml").read_text())
    study_plan = plan.build_study_plan(plan.from_config(config), {})
    result = dry_run(tmp_path, REPO / "config" / "accuracy.yaml")
    assert result.returncode == 0, result.stderr[-2000:]
    counts = job_counts(result.stdout)
    runs = sum(len(e["method_seeds"].get(plan.RAMPS, [])) for e in study_plan["points"].values())
    moduli = sum(len(e["method_seeds"].get(plan.LINEAR_RESPONSE, []))
                 for e in study_plan["points"].values())
    packings = {(plan.packing_group(e["parameters"]), s)
                for e in study_plan["points"].values() for s in e["seeds"]}
    assert counts["run"] == 2 * runs
    assert moduli > 0 and counts["moduli"] == moduli  # the linear response: no ramps of its own
    assert counts["prepare"] == len(packings)  # protocol knobs never prepare again
    assert counts["point_params"] == len(study_plan["points"])
    for rule in ("accuracy_study_plan", "accuracy_stability", "accuracy_report", "accuracy"):
        assert counts[rule] == 1
    assert "fit" not in counts and "gather" not in counts  # the report stacks and refits


def test_bad_accuracy_block_stops_before_any_job(tmp_path):
    config = (REPO / "config" / "accuracy-quick.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(config.replace("reference: smallest}", "reference: tiniest}", 1))
    result = dry_run(tmp_path, bad)
    assert result.returncode != 0
    output = result.stdout + result.stderr
    assert "accuracy: knobs/dt_fraction/reference" in output and "tiniest" in output
    assert "Job stats" not in output
