"""``biaxial timings``: where a workflow's time went, from its own output and benchmark files."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("after a workflow: a Markdown table of its jobs per kind (warm-up, prepare, isotropic, "
        "shear, gather, fit, ...) with CPU and wall seconds and each kind's share of the CPU, "
        "from the simulations' own output files (their cpu_seconds) and Snakemake's benchmark "
        "files of the other jobs (results/benchmarks); with --bench-ns, the overhead ratio")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--results", type=Path, default=Path("results"),
                        help="the workflow's results folder")
    parser.add_argument("--bench-ns", type=float, default=None, metavar="NS",
                        help="the engine's ns per particle-step (biaxial bench, N = the study's "
                        "n_particles, on the same machine): print the overhead ratio, the "
                        "workflow's CPU over its particle-steps at that speed")
    parser.add_argument("--workflow-cpu", type=float, default=None, metavar="SECONDS",
                        help="the workflow's whole CPU time (e.g. user + sys of /usr/bin/time "
                        "snakemake ...) for the overhead ratio; default: the table's total, "
                        "which leaves out Snakemake's own work and each simulation job's "
                        "reading and writing")


def main(args: argparse.Namespace) -> None:
    from biaxial.errors import ParameterError
    from biaxial.report.timings import overhead_ratio, read_jobs, timing_rows, timings_markdown

    if args.workflow_cpu is not None and args.bench_ns is None:
        raise ParameterError("--workflow-cpu needs --bench-ns (the overhead ratio's denominator)")
    jobs = read_jobs(args.results)
    print(timings_markdown(timing_rows(jobs)), end="")
    if args.bench_ns is not None:
        overhead = overhead_ratio(jobs, args.bench_ns, args.workflow_cpu)
        what = "the workflow's" if args.workflow_cpu is not None else "the jobs'"
        print(f"\noverhead ratio: {what} {overhead.cpu_seconds:.1f} CPU s / ({overhead.particle_steps:.4g} "
              f"particle-steps x {overhead.bench_ns:g} ns = {overhead.physics_seconds:.1f} s) = "
              f"{overhead.ratio:.3f}")
