"""The workflow as a test runs it: ``snakemake -s <repo>/Snakefile -d TMP`` in a temporary
working directory, never in the repository's results/, and the jobs a (dry) run plans."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import yaml

REPO = Path(__file__).resolve().parents[1]
SMOKE = REPO / "config" / "smoke.yaml"


def snakemake(workdir: Path, *args: str, configfile: Path = SMOKE, timeout: float = 600
              ) -> subprocess.CompletedProcess:
    """``snakemake ARGS`` on the repository's Snakefile in ``workdir`` with ``configfile``."""
    cmd = [sys.executable, "-m", "snakemake", *args, "-s", str(REPO / "Snakefile"), "-d",
           str(workdir), "--configfile", str(configfile)]
    return subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, cwd=workdir)


def smoke_study(study: dict) -> dict:
    """The smoke config at 100 discs, its one study ``smoke`` with the keys ``study``."""
    content = yaml.safe_load(SMOKE.read_text())
    content["parameters"]["n_particles"] = 100
    content["studies"] = {"smoke": study}
    return content


def snakemake_with(workdir: Path, content: dict, *args: str) -> subprocess.CompletedProcess:
    """The workflow with ``content`` as its config file (``config.yaml`` in ``workdir``)."""
    path = workdir / "config.yaml"
    path.write_text(yaml.safe_dump(content))
    return snakemake(workdir, *args, configfile=path)


def job_counts(output: str) -> dict[str, int]:
    """The 'Job stats' table of a (dry) run's output as {rule: count}; {} when there is none
    (nothing to be done)."""
    if "Job stats:" not in output:
        return {}
    counts = {}
    for line in output[output.index("Job stats:"):].splitlines()[3:]:
        name, _, count = line.partition(" ")
        if name == "total" or not count.strip().isdigit():
            break
        counts[name] = int(count)
    return counts
