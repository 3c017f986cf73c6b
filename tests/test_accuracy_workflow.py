"""`snakemake accuracy` builds the study from the ordinary point rules (dry run)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def dry_run(workdir: Path, configfile: Path) -> subprocess.CompletedProcess:
    cmd = [sys.executable, "-m", "snakemake", "accuracy", "-n", "--cores", "1", "-s",
           str(REPO / "Snakefile"), "-d", str(workdir), "--configfile", str(configfile)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=workdir)


def test_quick_accuracy_target_runs_every_knob_point_through_the_point_rules(tmp_path):
    result = dry_run(tmp_path, REPO / "config" / "accuracy-quick.yaml")
    assert result.returncode == 0, result.stderr[-2000:]
    stats = result.stdout[result.stdout.index("Job stats:"):].splitlines()[3:]
    counts = {line.split()[0]: int(line.split()[1]) for line in stats
              if len(line.split()) == 2 and line.split()[1].isdigit()}
    # 12 distinct points (the baseline is shared by the four knob studies) x 5 seeds
    assert counts["point_params"] == 12
    assert counts["prepare"] == 12 * 5 and counts["run"] == 12 * 5 * 2
    assert counts["gather"] == 12 * 2
    for rule in ("accuracy_manifest", "accuracy_stability", "accuracy_report", "accuracy"):
        assert counts[rule] == 1
    assert "fit" not in counts  # the report refits: a failed fit is a result, not a job error


def test_bad_accuracy_block_stops_before_any_job(tmp_path):
    config = (REPO / "config" / "accuracy-quick.yaml").read_text()
    bad = tmp_path / "bad.yaml"
    bad.write_text(config.replace("study: acc_dt,", "study: acc_nope,"))
    result = dry_run(tmp_path, bad)
    assert result.returncode != 0
    output = result.stdout + result.stderr
    assert "knob 'dt_fraction': study 'acc_nope' is not a study of the config" in output
    assert "Job stats" not in output
