"""The accuracy study from its files: every table the charts and the report are made of.

Reads the manifest (``study.yaml``), the ensembles and packings of every point under
``points_dir/<id>/``, and returns plain rows (lists of dicts, CSV-ready):

- ``deviations``: per knob point and quantity, the relative deviation from the knob's
  reference with its 95 % bootstrap interval (or the fit's failure cause);
- ``curves``: RMS and largest deviation of the mean stress curves from the reference mean;
- ``cost``: measured CPU s per realization and in total, inertial numbers, quasi-static flags;
- ``statistics``: statistical error against realizations x N (baseline resampled, size knob);
- ``phi``: model error with Phi = 1 and Phi = S against each point's own ensembles;
- ``failures``: every fit that failed and every run flagged as not quasi-static.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from biaxial.accuracy import compare, statistics, study
from biaxial.accuracy.settings import QUANTITIES
from biaxial.errors import FitError
from biaxial.fit import FitSettings


@dataclass
class StudyResults:
    """All tables of the study (see the module docstring) and the numbers derived from them."""

    manifest: dict[str, Any]
    deviations: list[dict[str, Any]] = field(default_factory=list)
    curves: list[dict[str, Any]] = field(default_factory=list)
    cost: list[dict[str, Any]] = field(default_factory=list)
    statistics: list[dict[str, Any]] = field(default_factory=list)
    phi: list[dict[str, Any]] = field(default_factory=list)
    failures: list[dict[str, Any]] = field(default_factory=list)
    constants: dict[str, float] = field(default_factory=dict)
    slopes: dict[str, dict[str, float]] = field(default_factory=dict)


def load_point(points_dir: Path, point: str, seeds: list[int]) -> tuple[compare.Ensembles, list[Path]]:
    """The ensembles of a point and its packing files."""
    from biaxial.inputs import load_ensemble

    base = points_dir / point
    ensembles = compare.Ensembles(load_ensemble(base / "ensemble_isotropic.nc", "isotropic"),
                                  load_ensemble(base / "ensemble_shear.nc", "shear"))
    return ensembles, [base / "packings" / f"seed{seed}.nc" for seed in seeds]


def quasi_static_warnings(ensembles: compare.Ensembles, p: Mapping[str, Any]) -> dict[str, str]:
    """The engine's quasi-static verdict per protocol ('' when quasi-static), from the peak
    inertial number and the largest over realizations of the median kinetic/elastic energy."""
    from biaxial.dem.protocols import quasi_static_warning

    inertial = study.peak_inertial_numbers(p)
    verdicts = {}
    for protocol in ("isotropic", "shear"):
        ensemble = getattr(ensembles, protocol)
        ratio = ensemble["kinetic_energy"].values / np.maximum(
            ensemble["elastic_energy"].values, 1e-300)
        verdicts[protocol] = quasi_static_warning(inertial[protocol],
                                                  float(np.median(ratio, axis=1).max()))
    return verdicts


def phi_errors(ensembles: compare.Ensembles, parameters: Mapping[str, float]) -> list[dict[str, Any]]:
    """``biaxial.predict.error_table`` of the model with these parameters, Phi = 1 and S."""
    from biaxial.predict import error_table, predict

    record = {"S0": 1.0, "parameters": {name: {"value": value} for name, value in parameters.items()}}
    data = {"isotropic": ensembles.isotropic, "shear": ensembles.shear}
    return error_table(predict(record, data), data)


def analyse(manifest: Mapping[str, Any], points_dir: str | Path) -> StudyResults:
    """Every table of the study (see the module docstring)."""
    from biaxial.accuracy.costs import calibrate, job_samples, point_cost

    points_dir = Path(points_dir)
    results = StudyResults(manifest=dict(manifest))
    settings = compare.fit_settings(manifest.get("fit") or {})
    seeds = [int(s) for s in manifest["seeds"]]
    n_boot, boot_seed = int(manifest["n_bootstrap"]), int(manifest["bootstrap_seed"])
    loaded = {pid: load_point(points_dir, pid, seeds) for pid in manifest["points"]}
    work, seconds = [], []
    for ensembles, packings in loaded.values():
        more_work, more_seconds, _ = job_samples(ensembles.isotropic, ensembles.shear, packings)
        work += more_work
        seconds += more_seconds
    rate, per_job = calibrate(work, seconds)
    fitted: dict[str, dict[str, float] | None] = {}
    for pid, (ensembles, packings) in loaded.items():
        p = manifest["points"][pid]
        cost = point_cost(ensembles.isotropic, ensembles.shear, packings, rate, per_job)
        inertial = study.peak_inertial_numbers(p)
        verdicts = quasi_static_warnings(ensembles, p)
        results.cost.append({"point": pid, "n_particles": p["n_particles"],
                             "dt_fraction": p["dt_fraction"], "I_isotropic": inertial["isotropic"],
                             "I_shear": inertial["shear"], "n_realizations": ensembles.n_realizations,
                             **cost, "quasi_static_isotropic": verdicts["isotropic"],
                             "quasi_static_shear": verdicts["shear"]})
        for protocol, verdict in verdicts.items():
            if verdict:
                results.failures.append({"kind": "not quasi-static", "point": pid,
                                         "where": protocol, "cause": verdict})
        try:
            fitted[pid] = ensembles.parameters(settings)
        except FitError as exc:
            fitted[pid] = None
            results.failures.append({"kind": "fit failed", "point": pid, "where": "fit",
                                     "cause": str(exc)})
    for pid, parameters in fitted.items():
        if parameters is None:
            continue
        for row in phi_errors(loaded[pid][0], parameters):
            results.phi.append({"point": pid, **row})
    for knob in manifest["knobs"]:
        reference = loaded[knob["reference"]][0]
        for entry in knob["points"]:
            pid = entry["point"]
            ensembles = loaded[pid][0]
            x = study.knob_x(knob["parameter"], manifest["points"][pid])
            common = {"knob": knob["name"], "point": pid, "value": entry["value"], "x": x,
                      "reference": pid == knob["reference"]}
            result = compare.deviation(ensembles, reference, settings, n_boot, boot_seed)
            for q in QUANTITIES:
                delta, low, high = result["deviation"][q]
                results.deviations.append({
                    **common, "quantity": q, "status": result["status"][q],
                    "cause": result["cause"],
                    "fitted": result["values"].get(q, math.nan), "deviation": delta,
                    "ci_low": low, "ci_high": high,
                    "significant": bool(low > 0 or high < 0) if math.isfinite(low) else False,
                    "bootstrap_failures": result["bootstrap_failures"]})
            for row in compare.curve_errors(ensembles, reference):
                results.curves.append({**common, **row})
    _statistics(results, loaded, settings, n_boot, boot_seed)
    return results


def _statistics(results: StudyResults, loaded: Mapping[str, Any], settings: FitSettings, n_boot: int,
                seed: int) -> None:
    """Statistical error rows: the baseline resampled to each size, and every other size-knob
    point at its full size; then c_q (all rows) and the measured exponents in n (baseline
    resampled) and in N (size knob and the baseline at its full size) per quantity."""
    manifest = results.manifest
    baseline = manifest["baseline"]
    sources = [("baseline resampled", baseline, n) for n in manifest["realizations"]]
    for knob in manifest["knobs"]:
        if knob["parameter"] == "n_particles":
            sources += [("size knob", entry["point"], loaded[entry["point"]][0].n_realizations)
                        for entry in knob["points"] if entry["point"] != baseline]
    for source, pid, n in sources:
        spread, failures = compare.resampled_spread(loaded[pid][0], n, settings, n_boot, seed)
        n_particles = manifest["points"][pid]["n_particles"]
        for q in QUANTITIES:
            results.statistics.append({"source": source, "point": pid, "n_realizations": n,
                                       "n_particles": n_particles,
                                       "size": n * n_particles, "quantity": q,
                                       "relative_spread": spread[q], "failures": failures})
    full = len(manifest["seeds"])
    for q in QUANTITIES:
        rows = [r for r in results.statistics if r["quantity"] == q]
        results.constants[q] = statistics.fit_constant([r["size"] for r in rows],
                                                       [r["relative_spread"] for r in rows])
        in_n = [r for r in rows if r["source"] == "baseline resampled"]
        in_N = [r for r in rows if r["source"] == "size knob"
                or (r["source"] == "baseline resampled" and r["n_realizations"] == full)]
        results.slopes[q] = {
            "realizations": statistics.slope([r["size"] for r in in_n],
                                             [r["relative_spread"] for r in in_n]),
            "particles": statistics.slope([r["size"] for r in in_N],
                                          [r["relative_spread"] for r in in_N])}
