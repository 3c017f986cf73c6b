"""Run `snakemake --lint` on the workflow and fail on any lint.

    python tools/lint_workflow.py [--configfile FILE]

Prints every lint with the file (and rule) it is about, and a count per file.
"""

from __future__ import annotations

import argparse
import re
import subprocess
import sys
from collections import Counter
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
HEADER = re.compile(r"^Lints for (?:snakefile (?P<file>.+)|rule (?P<rule>\S+) \(line \d+, (?P<rule_file>.+)\)):$")


def lints(output: str) -> list[tuple[str, str]]:
    """(file relative to the repository, lint title) of every lint in `snakemake --lint` text."""
    found, current = [], None
    for line in output.splitlines():
        header = HEADER.match(line)
        if header:
            path = Path(header["file"] or header["rule_file"])
            current = str(path.relative_to(REPO)) if path.is_absolute() and path.is_relative_to(REPO) else str(path)
            if header["rule"]:
                current += f" (rule {header['rule']})"
        elif line.startswith("    * ") and current is not None:
            found.append((current, line[6:].rstrip(":")))
    return found


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--configfile", default=None)
    args = parser.parse_args()
    cmd = [sys.executable, "-m", "snakemake", "--lint", "--cores", "1"]
    if args.configfile:
        cmd += ["--configfile", args.configfile]
    result = subprocess.run(cmd, cwd=REPO, capture_output=True, text=True)
    found = lints(result.stdout + result.stderr)
    if result.returncode != 0 and not found:
        print(result.stdout + result.stderr, file=sys.stderr)
        print("snakemake --lint failed without reporting a lint", file=sys.stderr)
        return 1
    for where, title in found:
        print(f"{where}: {title}")
    counts = Counter(where.split(" (rule ")[0] for where, _ in found)
    print(f"snakemake --lint: {len(found)} lints"
          + "".join(f"; {path}: {n}" for path, n in sorted(counts.items())))
    return 1 if found else 0


if __name__ == "__main__":
    sys.exit(main())
