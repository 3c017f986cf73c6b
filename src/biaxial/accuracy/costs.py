"""Cost of a study point (CPU seconds per realization from its files) and cost estimates.

Measured: the ``wall_seconds`` of each run (a coordinate on ``realization`` of the ensembles)
and of each preparation (packing attribute); the engine is single-threaded, so wall seconds
of a run are its CPU seconds. Process start-up and file I/O are not included.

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
    """Mean CPU seconds per realization of preparation, isotropic and shear runs, their sum,
    the median ns per particle-step and the preparations' median simulated time (s)."""
    from biaxial.files import open_netcdf

    prep_seconds, prep_times, prep_rates = [], [], []
    for path in packings:
        attrs = open_netcdf(path, "packing").attrs
        prep_seconds.append(float(attrs["wall_seconds"]))
        prep_times.append(float(attrs["time"]))
        prep_rates.append(float(attrs["ns_per_particle_step"]))
    run_rates = [*isotropic["ns_per_particle_step"].values, *shear["ns_per_particle_step"].values]
    cost = {
        "prepare_s": float(np.mean(prep_seconds)),
        "isotropic_s": float(np.mean(isotropic["wall_seconds"].values)),
        "shear_s": float(np.mean(shear["wall_seconds"].values)),
        "ns_per_particle_step": float(np.median(run_rates + prep_rates)),
        "prepare_time_s": float(np.median(prep_times)),
    }
    cost["per_realization_s"] = cost["prepare_s"] + cost["isotropic_s"] + cost["shear_s"]
    cost["total_s"] = cost["per_realization_s"] * int(isotropic.sizes["realization"])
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
