"""``results/accuracy/REPORT.md`` and the study's tables (Markdown + CSV through
``biaxial.report.tables.write_table``)."""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

from biaxial.accuracy.recommend import CHEAPEST_COLUMNS, PAPER_COLUMNS
from biaxial.accuracy.settings import QUANTITIES, QUANTITY_LABELS
from biaxial.accuracy.statistics import Z95

ACCURACY_COLUMNS = ("knob", "point", "label", "value", "method", "quantity", "reference",
                    "is_reference", "n_seeds", "paired", "deviation", "ci_low", "ci_high",
                    "width", "width_wanted", "interval_ok", "seeds_needed", "width_unpaired",
                    "total", "total_low", "total_high", "target", "meets_target", "cost",
                    "status", "cause")


def _pct(value: float) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{100 * value:+.3g} %"


def _num(value: Any, digits: int = 3) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "n/a"
    return f"{value:.{digits}g}" if isinstance(value, float) else str(value)


def _count(value: Any) -> str:
    """A number of seeds, in full."""
    return "n/a" if value is None or not math.isfinite(value) else f"{int(value):d}"


def _width(value: float) -> str:
    return "n/a" if value is None or not math.isfinite(value) else f"{100 * value:.3g} %"


def _table(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    lines = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines += ["| " + " | ".join(str(cell).replace("|", "\\|") for cell in row) + " |"
              for row in rows]
    return "\n".join(lines) + "\n"


def accuracy_rows(deviations: Sequence[Mapping[str, Any]], totals: Sequence[Mapping[str, Any]]
                  ) -> list[dict[str, Any]]:
    """The rows of the database's ``accuracy`` table (ACCURACY_COLUMNS): every knob point and
    quantity, its deviation from the knob's reference and its total error against the
    quasi-static limit, cost per realization and whether it meets the target."""
    total = {(r["point"], r["quantity"]): r for r in totals}
    rows = []
    for r in deviations:
        t = total.get((r["point"], r["quantity"]), {})
        rows.append({**{k: r.get(k) for k in ACCURACY_COLUMNS}, "value": r["value"],
                     "total": t.get("total", math.nan), "total_low": t.get("total_low", math.nan),
                     "total_high": t.get("total_high", math.nan),
                     "target": t.get("target", math.nan), "meets_target": t.get("meets_target"),
                     "cost": r["cost_s"]})
    return rows


def _deviation_cell(r: Mapping[str, Any]) -> str:
    if r["status"] != "ok":
        return "fit failed"
    if r["is_reference"]:
        return f"ref. {_num(r['fitted'], 4)}"
    cell = f"{_pct(r['deviation'])} [{_pct(r['ci_low'])}, {_pct(r['ci_high'])}]"
    return f"**{cell}**" if r["resolved"] else cell


def knobs_section(results: Any) -> str:
    manifest = results.manifest
    text = ""
    for knob in manifest["knobs"]:
        rows, short = [], []
        for entry in knob["points"]:
            mine = {r["quantity"]: r for r in results.deviations
                    if r["knob"] == knob["name"] and r["point"] == entry["point"]}
            first = mine[QUANTITIES[0]]
            rows.append([entry["label"] + (" (paper)" if entry["point"] == manifest["baseline"]
                                           else ""), first["method"], first["n_seeds"],
                         _num(first["cost_s"]), *(_deviation_cell(mine[q]) for q in QUANTITIES)])
            for q in QUANTITIES:
                r = mine[q]
                if not r["is_reference"] and r["status"] == "ok" and not r["interval_ok"]:
                    short.append((q, r["seeds_needed"], r["width"], r["width_wanted"],
                                  r["width_unpaired"]))
        ref = next(e["label"] for e in knob["points"] if e["point"] == knob["reference"]) \
            if knob["reference"] in [e["point"] for e in knob["points"]] else "quasi-static reference"
        text += (f"\n### {knob['name']} (reference: {ref})\n\n"
                 + _table(["setting", "method", "seeds", "CPU s/real.",
                           *(QUANTITY_LABELS[q] for q in QUANTITIES)], rows))
        if short:
            worst = {}
            for q, need, width, wanted, unpaired in short:
                if q not in worst or (math.isfinite(need) and need > worst[q][0]):
                    worst[q] = (need, width, wanted, unpaired)
            text += ("\nIntervals wider than wanted (interval_fraction x target); the seeds "
                     "that width would take (paired, width ~ 1/sqrt(n)); unpaired width beside "
                     "it:\n\n" + _table(
                         ["quantity", "widest interval", "wanted", "seeds needed",
                          "unpaired width"],
                         [[QUANTITY_LABELS[q], _width(w[1]), _width(w[2]), _count(w[0]),
                           _width(w[3])]
                          for q, w in worst.items()]))
        causes = sorted({r["cause"] for r in results.deviations
                         if r["knob"] == knob["name"] and r["cause"]})
        text += "".join(f"\nFit failure: {cause}\n" for cause in causes)
    return text


def pairing_section(results: Any) -> str:
    rows = []
    for q in QUANTITIES:
        pairs = [(r["width"], r["width_unpaired"]) for r in results.deviations
                 if r["quantity"] == q and not r["is_reference"] and r["paired"]
                 and math.isfinite(r["width"]) and math.isfinite(r["width_unpaired"])
                 and r["width_unpaired"] > 0]
        if pairs:
            ratios = sorted(w / u for w, u in pairs)
            rows.append([QUANTITY_LABELS[q], len(pairs), _num(ratios[len(ratios) // 2], 2),
                         _num(ratios[0], 2), _num(ratios[-1], 2)])
    return ("Width of the paired 95 % interval over the unpaired one (the reference resampled "
            "independently), over the knob deviations; below 1 pairing pays.\n\n"
            + _table(["quantity", "deviations", "median ratio", "smallest", "largest"], rows))


def statistics_section(results: Any) -> str:
    rows = [[QUANTITY_LABELS[q], _num(results.constants[q]),
             f"{100 * results.constants[q] / math.sqrt(100 * 1000):.3g} %",
             math.ceil((Z95 * results.constants[q] / results.manifest["targets"][q]) ** 2
                       / 1000) if math.isfinite(results.constants[q]) else "n/a"]
            for q in QUANTITIES]
    return ("Statistical error: the relative bootstrap standard error of every point's "
            "quantities, pooled as c/sqrt(nN) (the realizations knob is this model).\n\n"
            + _table(["quantity", "c", "at the paper's 100 x 1000",
                      "realizations of 1000 discs for the target (statistics only)"], rows))


def cost_section(results: Any) -> str:
    cal = results.calibration
    rows = [[f"`{r['point']}`", r["n_realizations"], _num(r["prepare_s"]), _num(r["isotropic_s"]),
             _num(r["shear_s"]), _num(r["measured_per_realization_s"]),
             _num(r["model_per_realization_s"])] for r in results.cost]
    return (f"CPU seconds of a job = {cal['ns_per_particle_step']:.3g} ns x particle-steps + "
            f"{cal['seconds_per_job']:.3g} s (least squares over every job, from "
            f"{cal['source']}); a realization is a preparation and two runs.\n\n"
            + _table(["point", "seeds", "prepare CPU s", "isotropic CPU s", "shear CPU s",
                      "measured per realization", "model per realization"], rows))


def stability_section(limits: Sequence[Mapping[str, Any]], minimiser: Sequence[Mapping[str, Any]]
                      ) -> str:
    rows = [[r["system"], r["damping"], _num(r["largest_stable"]), _num(r["smallest_unstable"]),
             _num(r["largest_accurate"]), _num(r["tolerance"]), r["cause"] or "-"]
            for r in [*limits, *minimiser]]
    return ("Largest stable and largest accurate step of each method: the dynamic method's "
            "dt_fraction (dt / t_c; two discs against the analytic spring-dashpot, a dense "
            "packing against the smallest step) and, for the minimiser, its largest FIRE step "
            "dt_max and its strain increment (against the smallest value). The paper uses "
            "dt_fraction 0.02.\n\n"
            + _table(["system", "variant", "largest stable", "smallest unstable",
                      "largest accurate", "tolerance", "first cause of failure"], rows)
            + "\n![stability map](stability_map.png)\n"
            + ("\n![minimiser stability](minimiser_stability.png)\n" if minimiser else ""))


def render(results: Any, cheapest: Sequence[Mapping[str, Any]],
           paper: Sequence[Mapping[str, Any]], thresholds: Mapping[str, float],
           limits: Sequence[Mapping[str, Any]], minimiser: Sequence[Mapping[str, Any]]) -> str:
    """The whole REPORT.md."""
    from biaxial.accuracy.settings import peak_inertial_numbers

    manifest = results.manifest
    base = manifest["points"][manifest["baseline"]]["parameters"]
    inertial = peak_inertial_numbers(base)
    paper_rows = [[r["quantity"], _num(r["paper_settings"], 4), _num(r["quasistatic"], 4),
                   f"{_pct(r['deviation'])} [{_pct(r['ci_low'])}, {_pct(r['ci_high'])}]",
                   f"{100 * r['target']:g} %", "yes" if r["within_target"] else "**no**",
                   "yes" if r["resolved"] else "no", _count(r["seeds_needed_for_interval"])]
                  for r in paper]
    cheap_rows = []
    for r in cheapest:
        if r.get("method"):
            what = (f"I = {r['I_shear']:.2g}" if r["method"] == "dynamic"
                    else f"strain step {r['strain_step']:g}, force_tol {r['force_tol']:g}")
            dt = _num(r["dt_fraction"]) if r["method"] == "dynamic" else "—"
            cheap_rows.append([r["target"], r["goal"], r["method"], what, dt,
                               r["n_particles"], r["seeds"], _num(r["cpu_s"]),
                               f"{r['speed_up']:.3g} x"])
        else:
            cheap_rows.append([r["target"], r["goal"], "none of the tested settings", "", "", "",
                               "", "", ""])
    threshold_rows = [[QUANTITY_LABELS[q], _num(thresholds[q], 2)] for q in QUANTITIES]
    failures = [[r["kind"], f"`{r['point']}`", r["where"], r["cause"]] for r in results.failures]
    knob_rows = [[k["name"], k["kind"], "; ".join(e["label"] for e in k["points"]),
                  len(k["seeds"]), k["reference_rule"]] for k in manifest["knobs"]]
    sections = [
        f"# Speed against accuracy: {manifest['label']}\n",
        "Made by `snakemake accuracy` (workflow/rules/accuracy.smk, `biaxial accuracy report`). "
        "Every deviation is paired seed by seed against its reference on the same packings; "
        "every total error is against the converged quasi-static method (point "
        f"`{manifest['quasistatic']}`). Targets: "
        + ", ".join(f"{QUANTITY_LABELS[q]} {100 * manifest['targets'][q]:g} %" for q in QUANTITIES)
        + ".\n",
        "## Knobs\n",
        _table(["knob", "kind", "settings", "seeds", "reference"], knob_rows),
        "## The paper's settings against the quasi-static limit\n",
        f"Shear ramp at peak I = {inertial['shear']:.2g}, isotropic at "
        f"{inertial['isotropic']:.2g}, dt = t_c/{1 / base['dt_fraction']:.0f}, "
        f"N = {base['n_particles']} (bold: outside the target; the last column: seeds for an "
        "interval narrower than interval_fraction x target).\n\n"
        + _table(["quantity", "paper's settings", "quasi-static", "deviation [95 %]", "target",
                  "within target", "resolved", "seeds for the wanted interval"], paper_rows),
        "## Cheapest settings meeting each target\n",
        "Measured settings only; seeds from u + 1.96 c/sqrt(nN) <= target (u: upper end of the "
        "95 % interval of the total error). Speed-up over the paper's settings with "
        f"{manifest['paper_seeds']} realizations.\n\n"
        + _table(["target", "goal", "method", "rate or step", "dt_fraction", "N", "seeds",
                  "CPU s", "speed-up"], cheap_rows),
        "\n![error vs cost](error_vs_cost.png)\n",
        "## Rate dependence\n",
        "Largest peak shear I at which each quantity (and every slower ramp) is within its "
        "target of the quasi-static value:\n\n"
        + _table(["quantity", "I within target"], threshold_rows)
        + "\n![rate dependence](rate_dependence.png)\n",
        "## Deviations per knob\n",
        "95 % paired bootstrap intervals; **bold** where the interval excludes zero. With "
        "fewer than about ten seeds a percentile bootstrap has few distinct resamples and its "
        "intervals come out too narrow: a 'resolved' deviation there can be chance, and a "
        "protocol change that decorrelates the seeds in the critical state (s_max, beta_A) "
        "pairs little.\n",
        knobs_section(results),
        "## Pairing\n", pairing_section(results),
        "## Statistical error\n", statistics_section(results),
        "## Stability maps\n", stability_section(limits, minimiser),
        "## Where the methods fail\n",
        _table(["kind", "point", "where", "cause"], failures) if failures else "None.\n",
        "## Cost of every point\n", cost_section(results),
    ]
    return "\n".join(sections)


def write_tables(results: Any, cheapest: Sequence[Mapping[str, Any]],
                 paper: Sequence[Mapping[str, Any]], outdir: Path) -> list[Path]:
    """Every table of the study as Markdown + CSV (``biaxial.report.tables.write_table``)."""
    from biaxial.report.tables import write_table

    tables: dict[str, tuple[Sequence[str], Sequence[Mapping[str, Any]]]] = {
        "accuracy": (ACCURACY_COLUMNS, accuracy_rows(results.deviations, results.totals)),
        "cheapest": (CHEAPEST_COLUMNS, cheapest),
        "paper_error": (PAPER_COLUMNS, paper),
    }
    for name in ("deviations", "totals", "cost", "statistics", "realizations", "curves",
                 "failures"):
        rows = getattr(results, name)
        columns = list(rows[0]) if rows else ["kind", "point", "where", "cause"]
        tables[name] = (columns, rows)
    written = []
    for name, (columns, rows) in tables.items():
        written += list(write_table(list(columns), list(rows), outdir / f"{name}.md",
                                    title=f"accuracy study: {name}"))
    return written
