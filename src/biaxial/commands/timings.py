"""``biaxial timings``: where a workflow's time went, from its own benchmark and run files."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("after a workflow: a Markdown table of its jobs per kind (warm-up, prepare, isotropic, "
        "shear, gather, fit, ...) with CPU and wall seconds and each kind's share of the CPU, "
        "from Snakemake's benchmark files (results/benchmarks) and, for long simulations, "
        "their own wall_seconds")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--results", type=Path, default=Path("results"),
                        help="the workflow's results folder")


def main(args: argparse.Namespace) -> None:
    from biaxial.report.timings import read_jobs, timing_rows, timings_markdown

    print(timings_markdown(timing_rows(read_jobs(args.results))), end="")
