"""The cheapest setting that meets the accuracy targets.

Model of the error of a combined setting (one tested value per knob, n realizations):

    error_q = sum over knobs of |deviation_q| of the chosen value (0 at the knob's reference)
              + c_q / sqrt(n N)

with c_q the statistical constant measured by resampling (``statistics.fit_constant``). The
knob deviations are measured one knob at a time, so the sum is an upper estimate that ignores
cancellation between knobs; a measured deviation also contains the noise of its comparison,
which makes the estimate conservative. A knob value whose fit failed is not eligible.

Cost of a setting: ``costs.estimated_seconds`` with the combined parameters and the study's
cost calibration (s per particle-step, s per job); the preparation's simulated time scales with each chosen value's measured
preparation time relative to the baseline's.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping, Sequence
from typing import Any

from biaxial import params
from biaxial.accuracy.costs import estimated_seconds
from biaxial.accuracy.settings import QUANTITIES


def predicted_errors(options: Sequence[Mapping[str, Any]], n_realizations: int,
                     n_particles: int, constants: Mapping[str, float]) -> dict[str, float]:
    """error_q of a combination (one option per knob; each option has ``error``: {q: |dev|})."""
    return {q: sum(option["error"][q] for option in options)
            + constants[q] / math.sqrt(n_realizations * n_particles) for q in QUANTITIES}


def combined_parameters(baseline: Mapping[str, Any],
                        options: Sequence[Mapping[str, Any]]) -> dict[str, Any]:
    """The baseline with the changed parameters of every chosen option (validated)."""
    merged = dict(baseline)
    for option in options:
        merged.update(option["changed"])
    return params.validate(merged)


def recommend(knobs: Mapping[str, Sequence[Mapping[str, Any]]], baseline: Mapping[str, Any],
              realizations: Sequence[int], constants: Mapping[str, float],
              targets: Mapping[str, float], ns_per_particle_step: float,
              prepare_time: float, seconds_per_job: float = 0.0) -> dict[str, Any]:
    """Search every combination of tested knob values and realization counts.

    ``knobs`` maps knob name to its options: dicts with ``value``, ``changed`` (parameters),
    ``error`` ({q: |deviation|}, or None when the fit failed) and ``prepare_ratio``
    (preparation time over the baseline's). Returns the cheapest combination meeting every
    target (``met`` True), or, when none does, the one with the smallest worst error/target
    (``met`` False); with its errors, parameters and estimated CPU seconds.
    """
    names = list(knobs)
    eligible = [[o for o in knobs[name] if o["error"] is not None] for name in names]
    best: dict[str, Any] | None = None
    for choice in itertools.product(*eligible, sorted(realizations)):
        *options, n = choice
        p = combined_parameters(baseline, options)
        errors = predicted_errors(options, n, p["n_particles"], constants)
        if any(not math.isfinite(errors[q]) for q in QUANTITIES):
            continue
        worst = max(errors[q] / targets[q] for q in QUANTITIES)
        prep = prepare_time * math.prod(o["prepare_ratio"] for o in options)
        seconds = estimated_seconds(p, n, ns_per_particle_step, prep, seconds_per_job)
        candidate = {"choice": dict(zip(names, (o["value"] for o in options), strict=True)),
                     "points": [o["point"] for o in options], "n_realizations": n,
                     "parameters": p, "errors": errors, "worst_over_target": worst,
                     "met": worst <= 1.0, "cpu_seconds": seconds,
                     "cpu_seconds_per_realization": seconds / n}
        if best is None or _better(candidate, best):
            best = candidate
    if best is None:
        raise ValueError("no knob value has a successful fit: nothing to recommend")
    return best


def _better(a: Mapping[str, Any], b: Mapping[str, Any]) -> bool:
    if a["met"] != b["met"]:
        return a["met"]
    if a["met"]:
        return a["cpu_seconds"] < b["cpu_seconds"]
    return (a["worst_over_target"], a["cpu_seconds"]) < (b["worst_over_target"], b["cpu_seconds"])


def knob_options(deviations: Sequence[Mapping[str, Any]], cost: Sequence[Mapping[str, Any]],
                 manifest: Mapping[str, Any]) -> dict[str, list[dict[str, Any]]]:
    """The options of :func:`recommend` from the study's deviation and cost tables."""
    prepare_time = {row["point"]: row["prepare_time_s"] for row in cost}
    baseline_time = prepare_time[manifest["baseline"]]
    options: dict[str, list[dict[str, Any]]] = {}
    for knob in manifest["knobs"]:
        options[knob["name"]] = []
        for entry in knob["points"]:
            rows = [r for r in deviations if r["knob"] == knob["name"] and r["point"] == entry["point"]]
            failed = any(r["status"] != "ok" for r in rows)
            options[knob["name"]].append({
                "point": entry["point"], "value": entry["value"], "changed": entry["changed"],
                "prepare_ratio": prepare_time[entry["point"]] / baseline_time,
                "error": None if failed else {r["quantity"]: abs(r["deviation"]) for r in rows}})
    return options
