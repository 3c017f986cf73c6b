"""The cheapest setting that meets each accuracy target, and the paper's settings' error.

A setting is a measured point (method, ramp rate or strain step, dt, N, preparation) with a
number of realizations n. Its error in quantity q is bounded by

    u_q + 1.96 c_q / sqrt(n N)

with u_q the upper end of the 95 % interval of its total error against the quasi-static
limit (the systematic part, conservatively including the study's own noise) and c_q the
statistical constant of the c/sqrt(nN) model. The setting meets target t_q when u_q < t_q and
n is at least n_q = (1.96 c_q / (t_q - u_q))^2 / N; its cost is n x its CPU s per realization.
For each target (and for all of them together) the cheapest setting wins; the speed-up is
against the paper's settings with the paper's realizations.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from biaxial.accuracy.settings import QUANTITIES, QUANTITY_LABELS
from biaxial.accuracy.statistics import Z95

CHEAPEST_COLUMNS = ("target", "goal", "point", "method", "I_shear", "I_isotropic", "strain_step",
                    "force_tol", "dt_fraction", "n_particles", "seeds", "systematic_upper",
                    "cpu_s_per_realization", "cpu_s", "paper_cpu_s", "speed_up")
PAPER_COLUMNS = ("quantity", "paper_settings", "quasistatic", "deviation", "ci_low", "ci_high",
                 "target", "within_target", "resolved", "seeds_needed_for_interval")


def realizations_needed(upper: float, target: float, c: float, n_particles: int) -> float:
    """Smallest n with upper + 1.96 c/sqrt(nN) <= target (NaN if upper >= target)."""
    if not (math.isfinite(upper) and math.isfinite(c)) or upper >= target:
        return math.nan
    return float(max(1, math.ceil((Z95 * c / (target - upper)) ** 2 / n_particles)))


def cheapest(totals: Sequence[Mapping[str, Any]], constants: Mapping[str, float],
             targets: Mapping[str, float], paper_point: str, paper_seeds: int
             ) -> list[dict[str, Any]]:
    """Rows of CHEAPEST_COLUMNS: for each quantity's target and for all targets together, the
    cheapest measured setting meeting it (or a row saying none does)."""
    by_point: dict[str, dict[str, Mapping[str, Any]]] = {}
    for row in totals:
        by_point.setdefault(row["point"], {})[row["quantity"]] = row
    paper_cost = by_point[paper_point][QUANTITIES[0]]["cost_s"] * paper_seeds
    goals = [(QUANTITY_LABELS[q], f"{100 * targets[q]:g} %", (q,)) for q in QUANTITIES]
    goals.append(("all", "every target", QUANTITIES))
    found = []
    for label, goal, qs in goals:
        best: dict[str, Any] | None = None
        for pid, rows in by_point.items():
            first = rows[QUANTITIES[0]]
            n_particles = int(first["n_particles"])
            needed = [realizations_needed(rows[q]["upper"], targets[q], constants[q], n_particles)
                      for q in qs]
            if any(not math.isfinite(n) for n in needed):
                continue
            seeds = int(max(needed))
            cost = seeds * first["cost_s"]
            if best is None or cost < best["cpu_s"]:
                best = {"target": label, "goal": goal, "point": pid, "method": first["method"],
                        "I_shear": first["I_shear"], "I_isotropic": first["I_isotropic"],
                        "strain_step": first["strain_step"], "force_tol": first["force_tol"],
                        "dt_fraction": first["dt_fraction"], "n_particles": n_particles,
                        "seeds": seeds,
                        "systematic_upper": max(rows[q]["upper"] for q in qs),
                        "cpu_s_per_realization": first["cost_s"], "cpu_s": cost,
                        "paper_cpu_s": paper_cost, "speed_up": paper_cost / cost}
        found.append(best or {"target": label, "goal": goal, "point": "none of the tested",
                              "method": "", "paper_cpu_s": paper_cost})
    return found


def paper_error(deviations: Sequence[Mapping[str, Any]], paper_point: str, quasistatic: str,
                targets: Mapping[str, float]) -> list[dict[str, Any]]:
    """Rows of PAPER_COLUMNS: the paper's settings against the quasi-static limit, per
    Table 2 quantity (the rate knob's paired comparison)."""
    rows = []
    for q in QUANTITIES:
        found = [r for r in deviations if r["point"] == paper_point and r["quantity"] == q
                 and r["reference"] == quasistatic]
        if not found:
            continue
        r = found[0]
        upper = max(abs(r["ci_low"]), abs(r["ci_high"])) if math.isfinite(r["ci_low"]) else math.nan
        rows.append({"quantity": QUANTITY_LABELS[q], "paper_settings": r["fitted"],
                     "quasistatic": r["reference_value"], "deviation": r["deviation"],
                     "ci_low": r["ci_low"], "ci_high": r["ci_high"], "target": targets[q],
                     "within_target": bool(upper < targets[q]) if math.isfinite(upper) else False,
                     "resolved": r["resolved"], "seeds_needed_for_interval": r["seeds_needed"]})
    return rows
