"""CPU cost of the study's points, measured and modelled, and cost estimates of a config.

Every job of a point (the preparation of a seed, its isotropic and its shear run) runs in a
thread of the workflow's Snakemake process, and its output records ``cpu_seconds`` (the CPU
time of its simulation's thread) and ``n_steps`` (time steps; for the quasi-static method its
force evaluations). The study calibrates

    CPU seconds of one job = a x particle-steps + b

by least squares over the per-point means of its jobs of a kind (a: s per particle-step, b: a
job's fixed cost inside its simulation: setting up, measuring the first sample), the kinds
being preparations, dynamic runs and quasi-static runs (a force evaluation of the minimiser
costs less than a time step); a kind with too few jobs takes the calibration of all jobs.
Files written before ``cpu_seconds`` was recorded take the engine's own ``wall_seconds``
instead. A realization (preparation + isotropic + shear) costs its three jobs: a point's
cost per realization is the mean measured CPU time of its jobs when all were measured, the
calibrated model otherwise. Points that share packings share the preparations in the
workflow, but each point's cost per realization counts one (what a user of that setting pays).

Estimates before a run (:func:`estimated_seconds`) count ``ceil(T/dt)`` steps per dynamic
ramp and, for the quasi-static method, its affine increments (each sample interval of the
half-cosine ramp cut into pieces of at most ``strain_step``) of ``QUASISTATIC_EVALUATIONS``
force evaluations each, at the :class:`PlanningRates` of the machine that runs them
(``biaxial.accuracy.plan.machine_rates`` measures them there).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from biaxial.vocabulary import scales

STAGES = ("prepare", "isotropic", "shear")
PREPARE_STEPS = 60_000  # a wall preparation of 1000 discs to p0 at prepare.dt_fraction 0.02
# The minimiser on 1000-disc packings (docs/quasistatic.md): at its converged defaults
# (strain_step 2e-4, force_tol 1e-5) about 590 force evaluations per increment of the shear
# ramp and 300 of the isotropic ramp, and each tenfold tighter tolerance about 20 % more
# (the full accuracy study's means; docs/accuracy.md, "Budget and seeds").
QUASISTATIC_EVALUATIONS = {"isotropic": 300.0, "shear": 590.0}  # per increment, force_tol 1e-5


def calibrate(work: Sequence[float], seconds: Sequence[float]) -> tuple[float, float]:
    """(ns per particle-step, s per job) of seconds = a work + b, least squares with b >= 0."""
    x, y = np.asarray(work, dtype=float), np.asarray(seconds, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if np.unique(x).size >= 2:
        a, b = np.polyfit(x, y, 1)
        if a > 0 and b >= 0:
            return float(a * 1e9), float(b)
    return float(np.sum(x * y) / np.sum(x * x) * 1e9), 0.0


def jobs(entries: Mapping[str, Mapping[str, Any]], loaded: Mapping[str, Any]
         ) -> list[dict[str, Any]]:
    """One row per job of every point: point, seed, stage, particle-steps, the engine's
    wall seconds and its CPU seconds (``cpu_seconds`` of the packing and run files; NaN for a
    file written before they were recorded)."""
    from biaxial.files import open_netcdf, read_netcdf

    rows = []
    for pid, entry in entries.items():
        n = int(entry["parameters"]["n_particles"])
        files = entry["files"]
        ensembles = loaded[pid]
        for i, seed in enumerate(entry["seeds"]):
            if seed not in ensembles.seeds:  # a failed realization: no cost to measure
                continue
            attrs = open_netcdf(files["packing"][i], "packing").attrs
            steps = {"prepare": float(attrs["n_steps"])}
            wall = {"prepare": float(attrs.get("wall_seconds", math.nan))}
            cpu = {"prepare": float(attrs.get("cpu_seconds", math.nan))}
            for protocol in ("isotropic", "shear"):
                ensemble = getattr(ensembles, protocol)
                row = list(ensemble["seed"].values).index(seed)
                steps[protocol] = float(ensemble["n_steps"].values[row])
                wall[protocol] = (float(ensemble["wall_seconds"].values[row])
                                  if "wall_seconds" in ensemble.coords else math.nan)
                run = read_netcdf(files[protocol][i], f"{protocol} run")[1]
                cpu[protocol] = float(run.get("cpu_seconds", math.nan))
            for stage in STAGES:
                rows.append({"point": pid, "seed": seed, "stage": stage,
                             "particle_steps": steps[stage] * n, "wall_s": wall[stage],
                             "cpu_s": cpu[stage]})
    return rows


def _point_means(rows: Sequence[Mapping[str, Any]], key: str) -> list[dict[str, Any]]:
    """The jobs of each point and stage as one row: mean particle-steps and mean ``key``.

    The calibration fits these means: a job's CPU time is sampled in steps of Snakemake's
    sampling interval (``biaxial.report.timings.SAMPLING_S``), and
    within one point the steps of its seeds vary while their sampled times barely do, which
    would flatten the slope of a fit over single jobs (and push its job cost below 0)."""
    groups: dict[tuple[str, str], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["point"], row["stage"]), []).append(row)
    return [{"point": point, "stage": stage, "kind": group[0]["kind"],
             "particle_steps": float(np.mean([r["particle_steps"] for r in group])),
             key: float(np.mean([r[key] for r in group]))}
            for (point, stage), group in groups.items()]


def study_costs(entries: Mapping[str, Mapping[str, Any]], loaded: Mapping[str, Any]
                ) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """Cost rows per point (CPU s per stage and per realization, measured and modelled) and
    the calibration (``ns_per_particle_step``, ``seconds_per_job``, ``source``)."""
    rows = jobs(entries, loaded)
    for row in rows:
        quasistatic = entries[row["point"]]["parameters"]["loading"] == "quasistatic"
        row["kind"] = ("prepare" if row["stage"] == "prepare"
                       else "quasistatic" if quasistatic else "dynamic")
    measured = [r for r in rows if math.isfinite(r["cpu_s"]) and r["cpu_s"] > 0]
    key, used = ("cpu_s", measured) if len(measured) >= 2 else ("wall_s", rows)
    used = _point_means(used, key)
    source = "engine cpu_seconds" if key == "cpu_s" else "engine wall_seconds"
    rate, per_job = calibrate([r["particle_steps"] for r in used], [r[key] for r in used])
    by_kind = {}
    for kind in ("prepare", "dynamic", "quasistatic"):
        mine = [r for r in used if r["kind"] == kind]
        by_kind[kind] = (calibrate([r["particle_steps"] for r in mine], [r[key] for r in mine])
                         if len({r["particle_steps"] for r in mine}) >= 2 else (rate, per_job))
    table = []
    for pid, entry in entries.items():
        mine = [r for r in rows if r["point"] == pid]
        row: dict[str, Any] = {"point": pid, "n_realizations": len(entry["seeds"])}
        complete = True
        for stage in STAGES:
            stage_rows = [r for r in mine if r["stage"] == stage]
            steps = float(np.mean([r["particle_steps"] for r in stage_rows]))
            a, b = by_kind[stage_rows[0]["kind"]]
            row[f"{stage}_model_s"] = a * 1e-9 * steps + b
            cpu = [r["cpu_s"] for r in stage_rows]
            row[f"{stage}_s"] = float(np.mean(cpu)) if all(math.isfinite(c) for c in cpu) \
                else math.nan
            complete &= math.isfinite(row[f"{stage}_s"])
            row[f"{stage}_particle_steps"] = steps
        row["model_per_realization_s"] = sum(row[f"{s}_model_s"] for s in STAGES)
        row["measured_per_realization_s"] = (sum(row[f"{s}_s"] for s in STAGES) if complete
                                             else math.nan)
        row["per_realization_s"] = (row["measured_per_realization_s"] if complete
                                    else row["model_per_realization_s"])
        row["ns_per_particle_step"], row["seconds_per_job"] = rate, per_job
        table.append(row)
    calibration = {"ns_per_particle_step": rate, "seconds_per_job": per_job, "source": source}
    for kind, (a, b) in by_kind.items():
        calibration[f"{kind}_ns_per_particle_step"], calibration[f"{kind}_seconds_per_job"] = a, b
    return table, calibration


def estimated_steps(p: Mapping[str, Any], prepare_steps: float = PREPARE_STEPS
                    ) -> dict[str, float]:
    """Steps (force evaluations) of one realization's jobs: a preparation of
    ``prepare_steps`` steps at N = 1000 (scaled by prepare.dt_fraction) and both ramps."""
    found = {"prepare": prepare_steps * 0.02 / p["prepare.dt_fraction"]}
    for protocol in ("isotropic", "shear"):
        if p["loading"] == "quasistatic":
            found[protocol] = (quasistatic_increments(p, protocol)
                               * QUASISTATIC_EVALUATIONS[protocol]
                               * max(1.0 + 0.2 * math.log10(1e-5 / p["quasistatic.force_tol"]),
                                     0.5))
        else:
            found[protocol] = float(math.ceil(p[f"{protocol}.duration"] / scales.time_step(p)
                                              - 1e-9))
    return found


def quasistatic_increments(p: Mapping[str, Any], protocol: str) -> int:
    """Affine increments of a quasi-static ramp: every interval between two sample strains
    of the half-cosine ramp cut into pieces of at most ``quasistatic.strain_step``."""
    samples = p[f"{protocol}.strain"] * 0.5 * (1 - np.cos(np.pi * np.linspace(0, 1, p["n_samples"])))
    return int(np.sum(np.ceil(np.diff(samples) / p["quasistatic.strain_step"] - 1e-9)))


@dataclass(frozen=True)
class PlanningRates:
    """CPU cost of a job on one machine: ``ns_per_particle_step`` (a dynamic time step of one
    disc, ns; preparations and dynamic ramps), ``ns_per_evaluation`` (a force evaluation of
    the minimiser per disc, ns; quasi-static ramps) and ``seconds_per_job`` (the fixed CPU
    seconds of a job: interpreter, imports, cached kernels, files)."""

    ns_per_particle_step: float
    ns_per_evaluation: float
    seconds_per_job: float


def estimated_seconds(p: Mapping[str, Any], rates: PlanningRates,
                      stages: Sequence[str] = STAGES,
                      prepare_steps: float = PREPARE_STEPS) -> float:
    """Estimated CPU seconds of the jobs ``stages`` of one realization of ``p`` at ``rates``:
    per job, rate x n_particles x steps (:func:`estimated_steps`) + ``seconds_per_job``."""
    steps = estimated_steps(p, prepare_steps)
    total = 0.0
    for stage in stages:
        rate = (rates.ns_per_evaluation if stage != "prepare"
                and p["loading"] == "quasistatic" else rates.ns_per_particle_step)
        total += rate * 1e-9 * p["n_particles"] * steps[stage] + rates.seconds_per_job
    return total
