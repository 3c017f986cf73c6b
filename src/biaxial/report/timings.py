"""Where a workflow's time went: jobs, CPU and wall seconds per kind of job.

The simulations (preparations, runs) run in threads of the Snakemake process and record
their own ``cpu_seconds`` (the CPU time of their thread), ``wall_seconds``, ``n_steps`` and
``n_particles`` in their output files: ``packings/<prep>/seed<n>.nc`` (prepare) and
``points/<point>/runs/<protocol>/seed<n>.nc`` (the protocol). Every other rule leaves a
Snakemake benchmark file under ``results/benchmarks/`` (``s``: wall seconds, ``cpu_time``:
CPU seconds of the whole job) whose path names the kind of job (:func:`job_kind`):
``warmup.tsv``, ``<point>/<seed set>/gather/<protocol>.tsv`` (gather),
``<point>/<seed set>/fit.tsv`` and the like (the file's stem), ``accuracy/<stem>.tsv``.

Snakemake samples ``cpu_time`` every 0.5 s during a job's first 30 s and every 30 s after
that, so a long job's CPU time misses its end (:func:`measured_cpu`
counts it only up to ``RELIABLE_BENCHMARK_S`` of wall): such a job keeps its sampled CPU
time, a lower bound.

The overhead ratio (:func:`overhead_ratio`) compares a workflow's CPU with its physics: the
particle-steps of its simulations at the engine's own speed (``biaxial bench``'s ns per
particle-step).
"""

from __future__ import annotations

import csv
import math
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from biaxial.errors import InputFileError
from biaxial.files import read_netcdf

BENCHMARKS = "benchmarks"  # under the results folder
# Order of the rows: the workflow's stages; other kinds follow alphabetically.
KIND_ORDER = ("warmup", "prepare", "isotropic", "shear", "gather", "fit", "predict",
              "figures", "study_tables", "database")
COLUMNS = ("job kind", "jobs", "CPU s", "wall s", "CPU share", "CPU from output files",
           "particle-steps", "ns per particle-step")
_SEED = re.compile(r"seed\d+\Z")
# under results: the warm-up's (its kernels' compilation; no particle-steps of a study),
# the packings, the runs
SIMULATION_OUTPUTS = ("warmup/*.nc", "packings/*/seed*.nc", "points/*/runs/*/seed*.nc")


RELIABLE_BENCHMARK_S = 14.5
# Snakemake's sampling interval of a job's first seconds (snakemake.benchmark's
# BENCHMARK_INTERVAL_SHORT): ``cpu_time`` is that of the last sample, so a job's CPU time lies
# between it and it plus one interval's worth.
SAMPLING_S = 0.5


def read_benchmark(path: str | Path) -> dict[str, float] | None:
    """``s`` (wall) and ``cpu_time`` of a Snakemake benchmark file; None if it is absent."""
    path = Path(path)
    if not path.is_file():
        return None
    with path.open() as handle:
        rows = list(csv.DictReader(handle, delimiter="\t"))
    if not rows:
        return None

    def number(key: str) -> float:
        try:
            return float(rows[-1].get(key, "nan"))
        except ValueError:
            return math.nan

    return {"s": number("s"), "cpu_time": number("cpu_time")}


def measured_cpu(bench: Mapping[str, float] | None) -> float:
    """The CPU seconds of a benchmark record: its last sample plus half a sampling interval
    (the middle of the interval [cpu_time, cpu_time + SAMPLING_S] the job's CPU time lies in,
    unbiased for a job that ends anywhere between two samples; a one-second job's cpu_time
    alone is half a second short of it at worst). NaN when absent or when the job ran longer
    than ``RELIABLE_BENCHMARK_S`` (Snakemake's sampling then misses the end of it)."""
    if bench is None or not bench["s"] <= RELIABLE_BENCHMARK_S:
        return math.nan
    return bench["cpu_time"] + 0.5 * SAMPLING_S


@dataclass(frozen=True)
class Job:
    """One job: its kind, CPU and wall seconds, and for a simulation its particle-steps."""

    kind: str
    cpu_seconds: float
    wall_seconds: float
    particle_steps: float = 0.0  # n_steps x particles of a simulation, else 0
    from_output: bool = False  # CPU seconds from the simulation's output file


def job_kind(relative: Path) -> str:
    """The kind of job a benchmark file (path relative to ``results/benchmarks``) records."""
    parts = relative.with_suffix("").parts
    stem = parts[-1]
    if parts[0] == "accuracy":
        return f"accuracy {stem}"
    if len(parts) >= 2 and parts[-2] == "gather":
        return "gather"
    return stem


def read_benchmark_job(results: Path, path: Path) -> Job | None:
    """The job of one benchmark file (None when the file holds no record); a job longer than
    Snakemake samples fully keeps its sampled CPU time."""
    bench = read_benchmark(path)
    if bench is None:
        return None
    cpu = measured_cpu(bench)
    return Job(kind=job_kind(path.relative_to(results / BENCHMARKS)),
               cpu_seconds=bench["cpu_time"] if math.isnan(cpu) else cpu, wall_seconds=bench["s"])


def read_simulation_job(results: Path, path: Path) -> Job | None:
    """The simulation that wrote a warm-up, packing or run file: its ``cpu_seconds`` (a file
    written before they were recorded: its ``wall_seconds``, a single-threaded simulation
    being CPU-bound), ``wall_seconds`` and particle-steps (none for the warm-up's); None for
    an unreadable file or one without them (a failure record)."""
    relative = path.relative_to(results).parts
    kind = {"warmup": "warmup", "packings": "prepare"}.get(relative[0], relative[-2])
    try:
        _, attrs = read_netcdf(path, "simulation output", required=("wall_seconds", "n_steps", "n_particles"))
    except InputFileError:
        return None
    wall = float(attrs["wall_seconds"])
    return Job(kind=kind, cpu_seconds=float(attrs.get("cpu_seconds", wall)), wall_seconds=wall,
               particle_steps=0.0 if kind == "warmup" else float(attrs["n_steps"]) * float(attrs["n_particles"]),
               from_output=True)


def read_jobs(results: str | Path) -> list[Job]:
    """Every simulation with an output file and every job with a benchmark file under
    ``results`` (a simulation's benchmark file, left by a workflow that benchmarked them, is
    not counted twice); InputFileError when there is neither."""
    results = Path(results)
    outputs = sorted(path for pattern in SIMULATION_OUTPUTS for path in results.glob(pattern))
    jobs = [job for job in (read_simulation_job(results, path) for path in outputs) if job is not None]
    folder = results / BENCHMARKS
    for path in sorted(folder.rglob("*.tsv")) if folder.is_dir() else []:
        if not _SEED.match(path.stem):
            job = read_benchmark_job(results, path)
            if job is not None:
                jobs.append(job)
    if not jobs:
        raise InputFileError(f"no simulation output or Snakemake benchmark files under "
                             f"{str(results)!r} (run the workflow first)")
    return jobs


@dataclass(frozen=True)
class Overhead:
    """A workflow's CPU against its physics: ``particle_steps`` at ``bench_ns`` ns each."""

    cpu_seconds: float
    particle_steps: float
    bench_ns: float

    @property
    def physics_seconds(self) -> float:
        return self.particle_steps * self.bench_ns * 1e-9

    @property
    def ratio(self) -> float:
        return self.cpu_seconds / self.physics_seconds


def overhead_ratio(jobs: Sequence[Job], bench_ns: float, workflow_cpu: float | None = None) -> Overhead:
    """The overhead of a workflow: its CPU seconds (``workflow_cpu``, e.g. the whole process
    tree's from ``/usr/bin/time``; else the sum over ``jobs``) over its simulations'
    particle-steps at ``bench_ns`` ns per particle-step."""
    from biaxial.errors import ParameterError

    steps = sum(job.particle_steps for job in jobs)
    if not bench_ns > 0 or steps <= 0:
        raise ParameterError("the overhead ratio needs --bench-ns > 0 and at least one simulation "
                             "output with its n_steps")
    cpu = sum(job.cpu_seconds for job in jobs) if workflow_cpu is None else workflow_cpu
    return Overhead(cpu_seconds=cpu, particle_steps=steps, bench_ns=bench_ns)


def _order(kind: str) -> tuple[int, str]:
    return (KIND_ORDER.index(kind), "") if kind in KIND_ORDER else (len(KIND_ORDER), kind)


def timing_rows(jobs: Sequence[Job]) -> list[dict[str, Any]]:
    """One row per job kind (``COLUMNS``) and a total row: jobs, CPU s, wall s (sums over
    the jobs), share of the total CPU, how many CPU times come from the output files, the
    simulations' steps (particle-steps) and their ns per particle-step (their CPU seconds
    over their particle-steps)."""
    total_cpu = sum(job.cpu_seconds for job in jobs)
    groups: dict[str, list[Job]] = {}
    for job in jobs:
        groups.setdefault(job.kind, []).append(job)
    rows = [_row(kind, groups[kind], total_cpu) for kind in sorted(groups, key=_order)]
    rows.append(_row("total", list(jobs), total_cpu))
    return rows


def _row(kind: str, jobs: Sequence[Job], total_cpu: float) -> dict[str, Any]:
    cpu = sum(job.cpu_seconds for job in jobs)
    particle_steps = sum(job.particle_steps for job in jobs)
    inside = sum(job.cpu_seconds for job in jobs if job.particle_steps)
    return {
        "job kind": kind,
        "jobs": len(jobs),
        "CPU s": cpu,
        "wall s": sum(job.wall_seconds for job in jobs),
        "CPU share": f"{cpu / total_cpu:.1%}" if total_cpu > 0 else "—",
        "CPU from output files": sum(job.from_output for job in jobs),
        "particle-steps": particle_steps if particle_steps else None,
        "ns per particle-step": inside * 1e9 / particle_steps if particle_steps else None,
    }


def timings_markdown(rows: Sequence[Mapping[str, Any]]) -> str:
    """The rows as a Markdown table (``biaxial.report.tables.markdown``)."""
    from biaxial.report.tables import markdown

    return markdown(COLUMNS, rows)
