"""Cost of a study point (CPU seconds per realization from its files) and cost estimates.

Every run and preparation file holds its ``n_steps`` and ``wall_seconds`` (runs: coordinates
on ``realization`` of the ensembles; packings: attributes). Each file is one process, and its
wall seconds include a fixed part (loading the cached numba kernels, the first measurement)
beside the stepping itself, so the study calibrates

    seconds of one job = a x particle-steps + b

by least squares over all its files (a: s per particle-step, b: s per job, b >= 0), and a
realization (preparation + isotropic + shear run) costs a N (steps) + 3 b. On a machine shared
with other jobs wall seconds exceed CPU seconds; the calibration then over-estimates the cost
of every point by about the same factor, which cancels in the cost ratios. Process start-up
(Python imports) and file I/O are not included.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from biaxial import params

JOBS_PER_REALIZATION = 3  # preparation, isotropic run, shear run


def job_samples(isotropic: Any, shear: Any, packings: Sequence[str | Path]
                ) -> tuple[list[float], list[float], list[float]]:
    """(particle-steps, wall seconds, simulated preparation times) of a point's files."""
    from biaxial.files import open_netcdf

    n_particles = int(isotropic.attrs["n_particles"])
    work, seconds, prep_times = [], [], []
    for path in packings:
        attrs = open_netcdf(path, "packing").attrs
        work.append(float(attrs["n_steps"]) * n_particles)
        seconds.append(float(attrs["wall_seconds"]))
        prep_times.append(float(attrs["time"]))
    for ensemble in (isotropic, shear):
        work += [float(n) * n_particles for n in ensemble["n_steps"].values]
        seconds += [float(t) for t in ensemble["wall_seconds"].values]
    return work, seconds, prep_times


def calibrate(work: Sequence[float], seconds: Sequence[float]) -> tuple[float, float]:
    """(ns per particle-step, s per job) of seconds = a work + b, least squares with b >= 0."""
    x, y = np.asarray(work, dtype=float), np.asarray(seconds, dtype=float)
    if np.unique(x).size >= 2:
        a, b = np.polyfit(x, y, 1)
        if a > 0 and b >= 0:
            return float(a * 1e9), float(b)
    return float(np.sum(x * y) / np.sum(x * x) * 1e9), 0.0


def point_cost(isotropic: Any, shear: Any, packings: Sequence[str | Path],
               ns_per_particle_step: float, seconds_per_job: float) -> dict[str, float]:
    """CPU seconds per realization (preparation, isotropic, shear, their sum and the total
    over realizations) with the study's calibration, the measured wall seconds per
    realization, and the preparations' median simulated time (s)."""
    work, seconds, prep_times = job_samples(isotropic, shear, packings)
    n_prep, n_iso = len(packings), int(isotropic.sizes["realization"])
    parts = {"prepare": work[:n_prep], "isotropic": work[n_prep:n_prep + n_iso],
             "shear": work[n_prep + n_iso:]}
    cost = {f"{stage}_s": ns_per_particle_step * 1e-9 * float(np.mean(values)) + seconds_per_job
            for stage, values in parts.items()}
    cost["per_realization_s"] = sum(cost.values())
    cost["total_s"] = cost["per_realization_s"] * n_iso
    cost["wall_per_realization_s"] = float(
        np.mean(seconds[:n_prep]) + np.mean(seconds[n_prep:n_prep + n_iso])
        + np.mean(seconds[n_prep + n_iso:]))
    cost["ns_per_particle_step"] = ns_per_particle_step
    cost["seconds_per_job"] = seconds_per_job
    cost["prepare_time_s"] = float(np.median(prep_times))
    return cost


def estimated_steps(p: Mapping[str, Any], prepare_time: float) -> float:
    """Time steps of one realization: both ramps and a preparation of ``prepare_time`` s."""
    dt = params.time_step(p)
    ramps = sum(math.ceil(p[f"{protocol}.duration"] / dt - 1e-9)
                for protocol in ("isotropic", "shear"))
    return ramps + prepare_time / dt


def estimated_seconds(p: Mapping[str, Any], realizations: int, ns_per_particle_step: float,
                      prepare_time: float, seconds_per_job: float = 0.0) -> float:
    """Estimated CPU seconds of ``realizations`` realizations of the parameter set ``p``."""
    steps = estimated_steps(p, prepare_time)
    per_realization = (ns_per_particle_step * 1e-9 * p["n_particles"] * steps
                       + JOBS_PER_REALIZATION * seconds_per_job)
    return per_realization * realizations
