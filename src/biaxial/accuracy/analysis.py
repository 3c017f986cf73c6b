"""The accuracy study from its files: every table the charts and the report are made of.

Reads the manifest (``study.yaml``: points, seeds, files, knobs and references), stacks the
run files of every point (``biaxial.ensemble.stack``) and returns plain rows (CSV-ready):

- ``deviations``: per knob point and quantity, the deviation from the knob's reference (paired
  bootstrap over the shared seeds), the width of its 95 % interval beside the width wanted
  (``interval_fraction`` x target), the seeds that width would take, and the unpaired width;
- ``totals``: per point and quantity, the total error against the quasi-static limit (the
  converged quasi-static point): measured directly (paired) for points on its packings,
  composed otherwise (deviation from the knob's reference + the reference's own total, the
  95 % half-widths added in quadrature);
- ``cost``: CPU s per realization of every point, measured (benchmark files) and modelled;
- ``statistics``: relative standard error of each point's quantities and c = spread sqrt(nN);
- ``realizations``: the c/sqrt(nN) model at each realization count (the realizations knob);
- ``curves``: RMS deviation of the mean stress curves from the knob reference's;
- ``failures``: every fit that failed and every run flagged as not quasi-static.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from biaxial.accuracy import compare, costs, statistics
from biaxial.accuracy.settings import QUANTITIES, peak_inertial_numbers
from biaxial.fit.settings import FitSettings

PAPER_N = 1000


@dataclass
class StudyResults:
    """All tables of the study (see the module docstring) and numbers derived from them."""

    manifest: dict[str, Any]
    deviations: list[dict[str, Any]] = field(default_factory=list)
    totals: list[dict[str, Any]] = field(default_factory=list)
    cost: list[dict[str, Any]] = field(default_factory=list)
    statistics: list[dict[str, Any]] = field(default_factory=list)
    realizations: list[dict[str, Any]] = field(default_factory=list)
    curves: list[dict[str, Any]] = field(default_factory=list)
    failures: list[dict[str, Any]] = field(default_factory=list)
    constants: dict[str, float] = field(default_factory=dict)
    calibration: dict[str, float] = field(default_factory=dict)


def load_point(entry: Mapping[str, Any], name: str) -> compare.Ensembles:
    """The ensembles of a point from its run files (manifest ``files``)."""
    from biaxial.ensemble import stack

    return compare.Ensembles(stack(entry["files"]["isotropic"]), stack(entry["files"]["shear"]),
                             name)


def method(p: Mapping[str, Any]) -> str:
    return "quasistatic" if p.get("loading") == "quasistatic" else "dynamic"


def quasi_static_verdicts(ensembles: compare.Ensembles, p: Mapping[str, Any]) -> dict[str, str]:
    """The engine's quasi-static verdict per protocol of a dynamic point ('' when
    quasi-static): peak inertial number and the largest median kinetic/elastic energy."""
    from biaxial.dem.protocols import quasi_static_warning

    if method(p) == "quasistatic":
        return {"isotropic": "", "shear": ""}
    inertial = peak_inertial_numbers(p)
    verdicts = {}
    for protocol in ("isotropic", "shear"):
        ensemble = getattr(ensembles, protocol)
        if "kinetic_energy" not in ensemble or "elastic_energy" not in ensemble:
            verdicts[protocol] = ""
            continue
        ratio = ensemble["kinetic_energy"].values / np.maximum(
            ensemble["elastic_energy"].values, 1e-300)
        verdicts[protocol] = quasi_static_warning(inertial[protocol],
                                                  float(np.median(ratio, axis=1).max()))
    return verdicts


def seeds_needed(n_seeds: int, width: float, wanted: float) -> float:
    """Seeds for a 95 % interval of width ``wanted``, from ``width`` at ``n_seeds`` (the
    width shrinks as 1/sqrt(n))."""
    if not (math.isfinite(width) and width > 0 and wanted > 0):
        return math.nan
    return float(max(2, math.ceil(n_seeds * (width / wanted) ** 2)))


def _upper(low: float, high: float) -> float:
    """Upper end of the 95 % interval of |deviation|."""
    return max(abs(low), abs(high))


def compose(first: tuple[float, float, float], second: tuple[float, float, float]
            ) -> tuple[float, float, float]:
    """Sum of two independent deviations with their 95 % intervals (half-widths in quadrature)."""
    delta = first[0] + second[0]
    low = math.hypot(first[0] - first[1], second[0] - second[1])
    high = math.hypot(first[2] - first[0], second[2] - second[0])
    return delta, delta - low, delta + high


def analyse(manifest: Mapping[str, Any], n_bootstrap: int | None = None) -> StudyResults:
    """Every table of the study (see the module docstring)."""
    results = StudyResults(manifest=dict(manifest))
    settings = FitSettings.from_options(manifest.get("fit") or {})
    n_boot = int(n_bootstrap or manifest["n_bootstrap"])
    boot_seed = int(manifest["bootstrap_seed"])
    targets, fraction = manifest["targets"], manifest["interval_fraction"]
    entries = manifest["points"]
    loaded = {pid: load_point(entry, pid) for pid, entry in entries.items()}
    cache: dict = {}

    results.cost, results.calibration = costs.study_costs(entries, loaded)
    cost = {row["point"]: row for row in results.cost}
    for pid, ensembles in loaded.items():
        p = entries[pid]["parameters"]
        for protocol, verdict in quasi_static_verdicts(ensembles, p).items():
            if verdict:
                results.failures.append({"kind": "not quasi-static", "point": pid,
                                         "where": protocol, "cause": verdict})
        cause = ensembles.cause(settings)
        if cause:
            results.failures.append({"kind": "fit failed", "point": pid, "where": "fit",
                                     "cause": cause})
        spread = compare.relative_spread(ensembles, settings, n_boot, boot_seed)
        size = ensembles.n_realizations * p["n_particles"]
        for q in QUANTITIES:
            results.statistics.append({
                "point": pid, "n_realizations": ensembles.n_realizations,
                "n_particles": p["n_particles"], "size": size, "quantity": q,
                "relative_spread": spread[q], "c": spread[q] * math.sqrt(size)})
    for q in QUANTITIES:
        rows = [r for r in results.statistics if r["quantity"] == q]
        results.constants[q] = statistics.fit_constant([r["size"] for r in rows],
                                                       [r["relative_spread"] for r in rows])
    for n in manifest["realizations"]:
        for q in QUANTITIES:
            error = statistics.Z95 * results.constants[q] / math.sqrt(n * PAPER_N)
            results.realizations.append({
                "n_realizations": n, "n_particles": PAPER_N, "quantity": q,
                "statistical_95": error, "target": targets[q],
                "meets_target": bool(error < targets[q])})

    def measure(pid: str, ref: str) -> compare.Deviation:
        return compare.deviation(loaded[pid], loaded[ref], settings, n_boot, boot_seed,
                                 cache=cache)

    quasistatic = manifest["quasistatic"]
    qs_group = entries[quasistatic]["packing_group"]
    direct: dict[str, compare.Deviation] = {}
    for pid in entries:
        if entries[pid]["packing_group"] == qs_group:
            direct[pid] = measure(pid, quasistatic)

    def total(pid: str, knob: Mapping[str, Any] | None) -> tuple[dict[str, tuple], str]:
        if pid in direct:
            return direct[pid].deviation, "paired against the quasi-static reference"
        ref = knob["reference"] if knob else manifest["baseline"]
        via = ref if ref in direct else manifest["baseline"]
        own = measure(pid, ref).deviation
        return ({q: compose(own[q], direct[via].deviation[q]) for q in QUANTITIES},
                f"composed: against {ref} + {via} against the quasi-static reference")

    done_totals: set[str] = set()
    for knob in manifest["knobs"]:
        ref = knob["reference"]
        for entry in knob["points"]:
            pid = entry["point"]
            p = entries[pid]["parameters"]
            found = measure(pid, ref)
            unpaired = compare.deviation(loaded[pid], loaded[ref], settings, n_boot, boot_seed,
                                         paired=False, cache=cache)
            x = (peak_inertial_numbers(p)["shear"] if knob["kind"] == "rate"
                 and method(p) == "dynamic" else entry["value"])
            common = {"knob": knob["name"], "point": pid, "label": entry["label"],
                      "value": entry["value"], "x": x, "method": method(p),
                      "reference": ref, "is_reference": pid == ref,
                      "baseline": entry["baseline"], "n_seeds": found.n_seeds,
                      "paired": found.paired, "cause": found.cause,
                      "cost_s": cost[pid]["per_realization_s"]}
            for q in QUANTITIES:
                delta, low, high = found.deviation[q]
                wanted = fraction[q] * targets[q]
                width = found.width(q)
                results.deviations.append({
                    **common, "quantity": q,
                    "status": "ok" if math.isfinite(delta) else "failed",
                    "fitted": found.values[q], "reference_value": found.reference[q],
                    "deviation": delta, "ci_low": low, "ci_high": high, "sd": found.sd[q],
                    "width": width, "width_wanted": wanted,
                    "interval_ok": bool(width < wanted) if math.isfinite(width) else False,
                    "seeds_needed": seeds_needed(found.n_seeds, width, wanted),
                    "width_unpaired": unpaired.width(q),
                    "resolved": bool(low > 0 or high < 0) if math.isfinite(low) else False})
            for row in compare.curve_errors(loaded[pid], loaded[ref]):
                results.curves.append({**{k: common[k] for k in ("knob", "point", "label", "x",
                                                                  "is_reference")}, **row})
    for knob in [*manifest["knobs"], None]:
        for pid in ([e["point"] for e in knob["points"]] if knob else list(entries)):
            if pid in done_totals:
                continue
            done_totals.add(pid)
            p = entries[pid]["parameters"]
            errors, how = total(pid, knob)
            for q in QUANTITIES:
                delta, low, high = errors[q]
                upper = _upper(low, high) if math.isfinite(low) else math.nan
                results.totals.append({
                    "point": pid, "method": method(p), "n_particles": p["n_particles"],
                    "dt_fraction": p["dt_fraction"],
                    "I_shear": peak_inertial_numbers(p)["shear"] if method(p) == "dynamic"
                    else math.nan,
                    "I_isotropic": peak_inertial_numbers(p)["isotropic"]
                    if method(p) == "dynamic" else math.nan,
                    "strain_step": p["quasistatic.strain_step"] if method(p) == "quasistatic"
                    else math.nan,
                    "force_tol": p["quasistatic.force_tol"] if method(p) == "quasistatic"
                    else math.nan,
                    "is_paper": pid == manifest["baseline"], "is_quasistatic": pid == quasistatic,
                    "quantity": q, "total": delta, "total_low": low, "total_high": high,
                    "upper": upper, "target": targets[q],
                    "meets_target": bool(upper < targets[q]) if math.isfinite(upper) else False,
                    "how": how, "cost_s": cost[pid]["per_realization_s"]})
    _bound_reference(results.totals, quasistatic, entries)
    return results


def _bound_reference(totals: list[dict[str, Any]], quasistatic: str,
                     entries: Mapping[str, Mapping[str, Any]]) -> None:
    """The quasi-static reference's total error is zero by definition; its own distance from
    the rate-free limit is taken as its deviation from the nearest other quasi-static setting
    on its packings (a half step or a tenth of the tolerance: a converged reference moves
    by no more than that): its ``upper`` becomes the smallest such upper end, NaN (never
    meets a target) without another quasi-static setting."""
    group = entries[quasistatic]["packing_group"]
    for row in totals:
        if row["point"] != quasistatic:
            continue
        coarser = [r["upper"] for r in totals if r["quantity"] == row["quantity"]
                   and r["method"] == "quasistatic" and r["point"] != quasistatic
                   and entries[r["point"]]["packing_group"] == group
                   and math.isfinite(r["upper"])]
        row["upper"] = min(coarser) if coarser else math.nan
        row["meets_target"] = bool(row["upper"] < row["target"]) if coarser else False
        row["how"] = "the reference: bounded by its nearest other quasi-static setting"


def rate_thresholds(totals: Sequence[Mapping[str, Any]], point_ids: Sequence[str]
                    ) -> dict[str, float]:
    """Per quantity, the largest peak shear I among the dynamic points ``point_ids`` such that
    it and every slower one are within target (upper end of the 95 % interval of the total
    error against the quasi-static limit); NaN if none is."""
    found = {}
    for q in QUANTITIES:
        rows = sorted((r for r in totals if r["point"] in point_ids and r["quantity"] == q
                       and r["method"] == "dynamic"), key=lambda r: r["I_shear"])
        best = math.nan
        for row in rows:
            if not row["meets_target"]:
                break
            best = row["I_shear"]
        found[q] = best
    return found
