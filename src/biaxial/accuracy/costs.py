"""Cost of a study point (CPU seconds per realization from its files) and cost estimates.

Measured: the ``wall_seconds`` and ``n_steps`` of each run (coordinates on ``realization`` of
the ensembles) and of each preparation (packing attributes). On a machine shared with other
jobs wall seconds are not CPU seconds (a run waiting for a core still counts), so the CPU
cost is taken as particle-steps x the point's fastest measured ns per particle-step (its
least disturbed file), and the wall seconds are kept beside it. Process start-up and file I/O
are not included.

Estimated: CPU s = (s per particle-step) x N x steps x realizations, with steps = the ramp
steps of both protocols (duration/dt) + the preparation's simulated time / dt.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from biaxial import params


def point_cost(isotropic: Any, shear: Any, packings: Sequence[str | Path]) -> dict[str, float]:
    """CPU seconds per realization (preparation, isotropic and shear run, their sum and the
    total over realizations), the measured wall seconds per realization, the point's fastest
    ns per particle-step, and the preparations' median simulated time (s)."""
    from biaxial.files import open_netcdf

    n_particles = int(isotropic.attrs["n_particles"])
    prep_steps, prep_seconds, prep_times, rates = [], [], [], []
    for path in packings:
        attrs = open_netcdf(path, "packing").attrs
        prep_steps.append(float(attrs["n_steps"]))
        prep_seconds.append(float(attrs["wall_seconds"]))
        prep_times.append(float(attrs["time"]))
        rates.append(float(attrs["ns_per_particle_step"]))
    rates += [*isotropic["ns_per_particle_step"].values, *shear["ns_per_particle_step"].values]
    rate = float(min(rates))
    steps = {"prepare": float(np.mean(prep_steps)),
             "isotropic": float(np.mean(isotropic["n_steps"].values)),
             "shear": float(np.mean(shear["n_steps"].values))}
    cost = {f"{stage}_s": rate * 1e-9 * n_particles * count for stage, count in steps.items()}
    cost["per_realization_s"] = sum(cost.values())
    cost["total_s"] = cost["per_realization_s"] * int(isotropic.sizes["realization"])
    cost["wall_per_realization_s"] = float(np.mean(prep_seconds) + np.mean(
        isotropic["wall_seconds"].values) + np.mean(shear["wall_seconds"].values))
    cost["ns_per_particle_step"] = rate
    cost["prepare_time_s"] = float(np.median(prep_times))
    return cost


def estimated_steps(p: Mapping[str, Any], prepare_time: float) -> float:
    """Time steps of one realization: both ramps and a preparation of ``prepare_time`` s."""
    dt = params.time_step(p)
    ramps = sum(math.ceil(p[f"{protocol}.duration"] / dt - 1e-9)
                for protocol in ("isotropic", "shear"))
    return ramps + prepare_time / dt


def estimated_seconds(p: Mapping[str, Any], realizations: int, ns_per_particle_step: float,
                      prepare_time: float) -> float:
    """Estimated CPU seconds of ``realizations`` realizations of the parameter set ``p``."""
    steps = estimated_steps(p, prepare_time)
    return ns_per_particle_step * 1e-9 * p["n_particles"] * steps * realizations
