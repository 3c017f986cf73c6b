"""``results/accuracy/REPORT.md``: the study's settings, charts, tables and recommendation."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

from biaxial import params
from biaxial.accuracy.settings import QUANTITIES, QUANTITY_LABELS

PAPER_N = 1000  # discs in the paper


def _pct(value: float) -> str:
    return "n/a" if not math.isfinite(value) else f"{100 * value:+.3g} %"


def _num(value: float, digits: int = 3) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{value:.{digits}g}"


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell) for cell in row) + " |" for row in rows]
    return "\n".join(lines) + "\n"


def settings_section(manifest: Mapping[str, Any]) -> str:
    baseline = manifest["points"][manifest["baseline"]]
    changed = {k: v for k, v in baseline.items() if params.defaults()[k] != v}
    knob_rows = [[k["name"], f"`{k['parameter']}`", k["careful"],
                  ", ".join(f"{e['value']:g}" for e in k["points"]), f"{k['points'][-1]['value']:g}"]
                 for k in manifest["knobs"]]
    text = (f"Baseline point `{manifest['baseline']}`: the paper's parameters (Table 1) except "
            + (", ".join(f"`{k}` = {v:g}" for k, v in changed.items()) or "nothing")
            + f"; {len(manifest['seeds'])} realizations (seeds {manifest['seeds'][0]}.."
            f"{manifest['seeds'][-1]}) per point. Fit settings: "
            + (", ".join(f"`{k}` = {v}" for k, v in manifest["fit"].items()) or "defaults")
            + ".\n\nKnobs, swept one at a time around the baseline; each knob's reference is its "
            "most careful value (the last one listed):\n\n")
    text += _table(["knob", "parameter", "careful end", "values", "reference"], knob_rows)
    text += ("\nRealizations knob: the baseline's realizations resampled (with replacement) to "
             + ", ".join(str(n) for n in manifest["realizations"]) + " realizations.\n")
    return text


def stability_section(limits: Sequence[Mapping[str, Any]]) -> str:
    rows = [[r["system"], r["damping"], _num(r["largest_stable"]), _num(r["smallest_unstable"]),
             _num(r["largest_accurate"]), _num(r["tolerance"]), r["cause"] or "-"]
            for r in limits]
    return ("Largest dt_fraction (dt / t_c, t_c = pi/sqrt(2k/m_min)) that stays stable, and that "
            "stays accurate (collision: contact time and restitution against the analytic "
            "spring-dashpot; packing: final stress of a short isotropic ramp against the smallest "
            "dt_fraction, relative to its stress increment). The paper uses 0.02.\n\n"
            + _table(["system", "damping", "largest stable", "smallest unstable",
                      "largest accurate", "tolerance", "first cause of failure"], rows)
            + "\n![stability map](stability_map.png)\n")


def deviation_section(deviations: Sequence[Mapping[str, Any]], cost: Sequence[Mapping[str, Any]],
                      manifest: Mapping[str, Any]) -> str:
    seconds = {r["point"]: r["per_realization_s"] for r in cost}
    inertial = {r["point"]: r["I_shear"] for r in cost}
    text = ("Relative deviation from the knob's reference, with the 95 % bootstrap interval "
            "(paired over seeds); **bold** where the interval excludes zero (a resolved "
            "systematic error). Cost: CPU s per realization (preparation + both runs; see "
            "the cost table).\n\n![error vs cost](error_vs_cost.png)\n")
    for knob in manifest["knobs"]:
        rows = []
        for entry in knob["points"]:
            mine = {r["quantity"]: r for r in deviations
                    if r["knob"] == knob["name"] and r["point"] == entry["point"]}
            cells = []
            for q in QUANTITIES:
                r = mine[q]
                if r["status"] != "ok":
                    cells.append("fit failed")
                elif r["reference"]:
                    cells.append(f"ref. {_num(r['fitted'], 4)}")
                else:
                    cell = f"{_pct(r['deviation'])} [{_pct(r['ci_low'])}, {_pct(r['ci_high'])}]"
                    cells.append(f"**{cell}**" if r["significant"] else cell)
            rows.append([f"{entry['value']:g}", _num(inertial[entry["point"]], 2),
                         _num(seconds[entry["point"]], 3), *cells])
        text += (f"\n### {knob['name']} (`{knob['parameter']}`)\n\n"
                 + _table([knob["parameter"], "I (shear)", "CPU s/real.",
                           *(QUANTITY_LABELS[q] for q in QUANTITIES)], rows))
        causes = {r["cause"] for r in deviations if r["knob"] == knob["name"] and r["cause"]}
        text += "".join(f"\nFit failure: {cause}\n" for cause in sorted(causes))
    return text


def curves_section(curves: Sequence[Mapping[str, Any]], manifest: Mapping[str, Any]) -> str:
    header = ["knob", "value", "iso sigma_v", "iso tau", "shear sigma_v", "shear tau",
              "max shear tau", "statistical (shear tau)"]
    rows = []
    for knob in manifest["knobs"]:
        for entry in knob["points"][:-1]:
            mine = {(r["protocol"], r["quantity"]): r for r in curves
                    if r["knob"] == knob["name"] and r["point"] == entry["point"]}
            rows.append([knob["name"], f"{entry['value']:g}",
                         *(_num(mine[(p, q)]["rms_over_p0"], 2) for p in ("isotropic", "shear")
                           for q in ("sigma_v", "tau")),
                         _num(mine[("shear", "tau")]["max_over_p0"], 2),
                         _num(mine[("shear", "tau")]["statistical_over_p0"], 2)])
    return ("RMS over the ramp of (mean curve - reference mean curve) / p0, the largest "
            "deviation of the shear stress (overshoot of fast ramps), and the statistical scale "
            "of the comparison (RMS standard error of the difference of the two means).\n\n"
            "![curve errors](curves_rms.png)\n\n" + _table(header, rows))


def statistics_section(results: Any, paper_size: int, baseline_size: int) -> str:
    targets = results.manifest["targets"]
    rows, unresolved = [], []
    for q in QUANTITIES:
        c = results.constants[q]
        # 95 % half-width of the difference of two independent ensembles at the baseline's nN
        resolution = 1.96 * math.sqrt(2.0) * c / math.sqrt(baseline_size)
        if not resolution <= targets[q]:
            unresolved.append(f"{QUANTITY_LABELS[q]} (±{100 * resolution:.2g} % against a "
                              f"{100 * targets[q]:g} % target)")
        needed = math.ceil((c / targets[q]) ** 2 / PAPER_N) if math.isfinite(c) else math.nan
        rows.append([QUANTITY_LABELS[q], _num(c), _num(results.slopes[q]["realizations"], 2),
                     _num(results.slopes[q]["particles"], 2),
                     f"{100 * c / math.sqrt(baseline_size):.3g} %",
                     f"{100 * resolution:.3g} %", f"{100 * c / math.sqrt(paper_size):.3g} %",
                     needed])
    text = ("Statistical error: relative standard deviation of each fitted quantity over "
            "ensembles of n realizations of N discs (the baseline resampled to n; the size "
            "knob's points at their n), fitted as c/sqrt(nN); the measured exponents in n and "
            "in N are -0.5 for pure statistics. Systematic error: the deviations of the dt and "
            "ramp knobs above, resolved where bold.\n\n"
            "![statistical vs systematic](statistical_vs_systematic.png)\n\n"
            + _table(["quantity", "c", "exponent in n", "exponent in N", "at the baseline's nN",
                      "95 % resolution of a deviation", "at the paper's nN (100 x 1000)",
                      f"realizations of {PAPER_N} discs for the target (statistics only)"], rows))
    if unresolved:
        text += ("\n**Resolution.** At this study's size a deviation is resolved only beyond "
                 "the 95 % resolution above, which exceeds the target for "
                 + ", ".join(unresolved) + ": for these the study cannot tell a setting that "
                 "meets the target from one that misses it, and its deviations (and the "
                 "recommendation built on them) are dominated by noise. Percentile-bootstrap "
                 "intervals from a handful of realizations are also too narrow, so a few "
                 "'resolved' deviations are expected by chance.\n")
    return text


def recommendation_section(best: Mapping[str, Any], targets: Mapping[str, float],
                           paper_seconds: float, measured_realizations: int,
                           references: Mapping[str, Any]) -> str:
    verdict = ("meets every target" if best["met"] else
               "**no tested combination meets every target**; this is the closest one "
               f"(worst error/target = {best['worst_over_target']:.2f})")
    rows = [[QUANTITY_LABELS[q], f"{100 * targets[q]:g} %", f"{100 * best['errors'][q]:.2f} %"]
            for q in QUANTITIES]
    choice = ", ".join(f"{k} = {v:g}" for k, v in best["choice"].items())
    careful = [k for k, v in best["choice"].items() if v == references[k]]
    return (f"Cheapest tested combination (one value per knob, n realizations) whose estimated "
            f"error (sum of the knobs' deviations + c/sqrt(nN)) {verdict}:\n\n"
            f"- {choice}, **{best['n_realizations']} realizations**"
            + (f" (more than the {measured_realizations} simulated: their statistical error is "
               "extrapolated with c/sqrt(nN))" if best["n_realizations"] > measured_realizations
               else "") + "\n"
            f"- estimated CPU time {best['cpu_seconds_per_realization']:.3g} s per realization, "
            f"{best['cpu_seconds']:.3g} s in total; the paper's settings (1000 discs, "
            f"dt = t_c/50, its ramps, 100 realizations) need an estimated {paper_seconds:.3g} s: "
            f"**{best['cpu_seconds'] / paper_seconds:.2g} x the paper's cost**\n\n"
            + _table(["quantity", "target", "estimated error"], rows)
            + (f"\nAt their reference (most careful tested value): {', '.join(careful)}. The "
               "reference has no measured error of its own, so for these knobs no cheaper "
               "tested value was shown to be good enough; with deviations dominated by noise "
               "(see Resolution above) this says more about the study's size than about the "
               "knob.\n" if careful else ""))


def phi_section(phi: Sequence[Mapping[str, Any]]) -> str:
    cases = {}
    for r in phi:
        cases.setdefault((r["point"], r["protocol"], r["quantity"]), {})[r["phi"]] = r["rms_over_p0"]
    pairs = [v for v in cases.values() if "1" in v and "S" in v]
    if not pairs:
        return "No point could be fitted: no comparison.\n"
    better = sum(v["S"] < v["1"] for v in pairs)
    rows = []
    for protocol in ("isotropic", "shear"):
        for quantity in ("sigma_v", "tau"):
            sel = [v for (_, p, q), v in cases.items() if p == protocol and q == quantity
                   and "1" in v and "S" in v]
            one = sum(v["1"] for v in sel) / len(sel)
            s = sum(v["S"] for v in sel) / len(sel)
            rows.append([protocol, quantity, _num(one), _num(s), f"{sum(v['S'] < v['1'] for v in sel)}/{len(sel)}"])
    mean_one = sum(v["1"] for v in pairs) / len(pairs)
    mean_s = sum(v["S"] for v in pairs) / len(pairs)
    winner = "Phi = S" if mean_s < mean_one else "Phi = 1"
    return (f"RMS deviation of the model (fitted at each point) from that point's DEM ensemble "
            f"mean, over p0, averaged over the {len(cases) // 4} fitted points "
            f"(`biaxial.predict.error_table`, as in predict_errors.csv). Phi = S is better in "
            f"{better} of {len(pairs)} cases; on average **{winner} predicts better** "
            f"({_num(mean_one)} p0 with Phi = 1, {_num(mean_s)} p0 with Phi = S, a "
            f"{100 * abs(mean_s - mean_one) / mean_one:.2g} % difference).\n\n"
            + _table(["protocol", "quantity", "Phi = 1", "Phi = S", "S better"], rows))


def failures_section(failures: Sequence[Mapping[str, Any]], limits: Sequence[Mapping[str, Any]]) -> str:
    rows = [[r["kind"], f"`{r['point']}`", r["where"], r["cause"]] for r in failures]
    rows += [["unstable time step", "-", f"{r['system']}, {r['damping']}",
              f"above dt_fraction {_num(r['largest_stable'])}: {r['cause']}"] for r in limits if r["cause"]]
    return ("Every failure the study met, with the cause the code gave (a failed fit gives no "
            "numbers; a run flagged not quasi-static keeps its numbers and its "
            "`quasi_static_warning`). A preparation that cannot converge stops the workflow "
            "with the engine's message naming the unmet criteria (tests/test_accuracy_failures.py).\n\n"
            + _table(["kind", "point", "where", "cause"], rows))


def cost_section(cost: Sequence[Mapping[str, Any]]) -> str:
    rows = [[f"`{r['point']}`", r["n_particles"], f"{r['dt_fraction']:g}", _num(r["I_isotropic"], 2),
             _num(r["I_shear"], 2), _num(r["prepare_s"]), _num(r["isotropic_s"]), _num(r["shear_s"]),
             _num(r["per_realization_s"]), _num(r["total_s"]), _num(r["wall_per_realization_s"])]
            for r in cost]
    first = cost[0]
    return (f"CPU seconds of a job = {first['ns_per_particle_step']:.3g} ns x particle-steps + "
            f"{first['seconds_per_job']:.3g} s (least squares over all run and packing files of "
            "the study; the fixed part is loading the compiled kernels and the first "
            "measurement, per process); three jobs per realization. The measured wall seconds "
            "per realization are beside them (on a shared machine they include waiting for a "
            "core).\n\n"
            + _table(["point", "N", "dt_fraction", "I iso", "I shear", "prepare CPU s",
                      "isotropic CPU s", "shear CPU s", "per realization CPU s", "total CPU s",
                      "wall s per realization"], rows))


def render(results: Any, limits: Sequence[Mapping[str, Any]], best: Mapping[str, Any],
           paper_seconds: float) -> str:
    """The whole REPORT.md."""
    manifest = results.manifest
    baseline = manifest["points"][manifest["baseline"]]
    baseline_size = len(manifest["seeds"]) * baseline["n_particles"]
    sections = [
        f"# Speed against accuracy: {manifest['label']}\n",
        "Made by `snakemake accuracy` (workflow/rules/accuracy.smk, `biaxial accuracy report`)."
        " All numbers below come from this study's own runs.\n",
        "## Settings\n", settings_section(manifest),
        "## Stability map\n", stability_section(limits),
        "## Fitted quantities against the reference\n",
        deviation_section(results.deviations, results.cost, manifest),
        "## Stress curves against the reference mean\n", curves_section(results.curves, manifest),
        "## Statistical and systematic error\n",
        statistics_section(results, 100 * PAPER_N, baseline_size),
        "## Recommendation\n",
        recommendation_section(best, manifest["targets"], paper_seconds, len(manifest["seeds"]),
                               {k["name"]: k["points"][-1]["value"] for k in manifest["knobs"]}),
        "## Model choice: Phi = 1 or Phi = S\n", phi_section(results.phi),
        "## Where the methods fail\n", failures_section(results.failures, limits),
        "## Cost of every point\n", cost_section(results.cost),
    ]
    return "\n".join(sections)
