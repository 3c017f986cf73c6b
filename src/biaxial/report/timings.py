"""Where a workflow's time went: jobs, CPU and wall seconds per kind of job.

Every rule of the workflow leaves a Snakemake benchmark file under ``results/benchmarks/``
(``s``: wall seconds, ``cpu_time``: CPU seconds of the whole job). Its path names the kind of
job (:func:`job_kind`): ``warmup.tsv``, ``packings/<prep>/seed<n>.tsv`` (prepare),
``<point>/run/<protocol>/seed<n>.tsv`` (isotropic, shear), ``<point>/<seed set>/gather/<protocol>.tsv``
(gather), ``<point>/<seed set>/fit.tsv`` and the like (the file's stem), ``accuracy/<stem>.tsv``.

Snakemake samples ``cpu_time`` every 0.5 s during a job's first 30 s and every 30 s after
that, so a long job's CPU time misses its end (``biaxial.accuracy.costs.measured_cpu``
counts it only up to ``RELIABLE_BENCHMARK_S`` of wall). The preparations and runs record
their own exact ``wall_seconds`` of simulation (single-threaded, so CPU-bound) and
``n_steps`` in their output files; a long one's CPU time is its ``wall_seconds`` plus the
start-up its kind's fully sampled jobs measure (:func:`estimate_long_jobs`), and the row
counts it as taken from the output files.
"""

from __future__ import annotations

import math
import re
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

from biaxial.accuracy.costs import measured_cpu, read_benchmark
from biaxial.errors import InputFileError
from biaxial.files import read_netcdf

BENCHMARKS = "benchmarks"  # under the results folder
# Order of the rows: the workflow's stages; other kinds follow alphabetically.
KIND_ORDER = ("warmup", "params", "prepare", "isotropic", "shear", "gather", "fit", "predict",
              "figures", "study_tables", "database")
COLUMNS = ("job kind", "jobs", "CPU s", "wall s", "CPU share", "CPU from output files",
           "particle-steps", "ns per particle-step")
_SEED = re.compile(r"seed\d+\Z")


@dataclass(frozen=True)
class Job:
    """One benchmarked job: its kind, CPU and wall seconds, and for a simulation its steps."""

    kind: str
    cpu_seconds: float  # NaN until estimated, for a job longer than Snakemake samples fully
    sampled_cpu_seconds: float  # the benchmark's cpu_time, whatever the job's length
    wall_seconds: float
    particle_steps: float  # n_steps x particles of a simulation, else 0
    simulation_seconds: float  # the simulation's own wall_seconds, else 0
    from_output: bool = False  # CPU seconds estimated from the output file's wall_seconds


def job_kind(relative: Path) -> str:
    """The kind of job a benchmark file (path relative to ``results/benchmarks``) records."""
    parts = relative.with_suffix("").parts
    stem = parts[-1]
    if parts[0] == "accuracy":
        return f"accuracy {stem}"
    if _SEED.match(stem) and len(parts) >= 2:
        return "prepare" if parts[0] == "packings" else parts[-2]
    if len(parts) >= 2 and parts[-2] == "gather":
        return "gather"
    if stem == "manifest":
        return "params"
    return stem


def output_file(results: Path, relative: Path) -> Path | None:
    """The packing or run file a preparation's or run's benchmark belongs to; None for
    other jobs."""
    parts = relative.with_suffix("").parts
    if not _SEED.match(parts[-1]):
        return None
    if parts[0] == "packings" and len(parts) == 3:
        return results / "packings" / parts[1] / f"{parts[2]}.nc"
    if len(parts) == 4 and parts[1] == "run":
        return results / "points" / parts[0] / "runs" / parts[2] / f"{parts[3]}.nc"
    return None


def read_job(results: Path, path: Path) -> Job | None:
    """The job of one benchmark file (None when the file holds no record)."""
    bench = read_benchmark(path)
    if bench is None:
        return None
    relative = path.relative_to(results / BENCHMARKS)
    kind = job_kind(relative)
    cpu, wall = measured_cpu(bench), bench["s"]
    output = output_file(results, relative)
    simulation = {}
    if output is not None and output.is_file():
        try:
            _, attrs = read_netcdf(output, "simulation output", required=("wall_seconds", "n_steps"))
        except InputFileError:
            attrs = {}
        if "wall_seconds" in attrs and "n_steps" in attrs:
            simulation = attrs
    particles = float(simulation.get("n_particles", 0)) if simulation else 0.0
    return Job(kind=kind, cpu_seconds=cpu, sampled_cpu_seconds=bench["cpu_time"], wall_seconds=wall,
               particle_steps=float(simulation.get("n_steps", 0)) * particles,
               simulation_seconds=float(simulation.get("wall_seconds", 0.0)))


def estimate_long_jobs(jobs: Sequence[Job]) -> list[Job]:
    """``jobs`` with the CPU time of each long one estimated: a simulation's own
    ``wall_seconds`` plus the start-up of its kind (the median, over the kind's fully sampled
    jobs, of their CPU time beyond their simulation; without one, the job's own wall time
    beyond its simulation); other long jobs keep their sampled CPU time, a lower bound."""
    startup: dict[str, list[float]] = {}
    for job in jobs:
        if not math.isnan(job.cpu_seconds) and job.simulation_seconds > 0:
            startup.setdefault(job.kind, []).append(job.cpu_seconds - job.simulation_seconds)
    estimated = []
    for job in jobs:
        if not math.isnan(job.cpu_seconds):
            estimated.append(job)
        elif job.simulation_seconds > 0:
            outside = (statistics.median(startup[job.kind]) if job.kind in startup
                       else max(0.0, job.wall_seconds - job.simulation_seconds))
            estimated.append(replace(job, cpu_seconds=job.simulation_seconds + outside, from_output=True))
        else:
            estimated.append(replace(job, cpu_seconds=job.sampled_cpu_seconds))
    return estimated


def read_jobs(results: str | Path) -> list[Job]:
    """Every job with a benchmark file under ``results/benchmarks``, long ones estimated
    (:func:`estimate_long_jobs`); InputFileError when there is none."""
    results = Path(results)
    folder = results / BENCHMARKS
    paths = sorted(folder.rglob("*.tsv")) if folder.is_dir() else []
    jobs = [job for job in (read_job(results, path) for path in paths) if job is not None]
    if not jobs:
        raise InputFileError(f"no Snakemake benchmark files under {str(folder)!r} "
                             "(run the workflow first)")
    return estimate_long_jobs(jobs)


def _order(kind: str) -> tuple[int, str]:
    return (KIND_ORDER.index(kind), "") if kind in KIND_ORDER else (len(KIND_ORDER), kind)


def timing_rows(jobs: Sequence[Job]) -> list[dict[str, Any]]:
    """One row per job kind (``COLUMNS``) and a total row: jobs, CPU s, wall s (sums over
    the jobs), share of the total CPU, how many CPU times come from the output files, the
    simulations' steps (particle-steps) and their ns per particle-step (their own
    wall_seconds over their particle-steps)."""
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
    inside = sum(job.simulation_seconds for job in jobs)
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
