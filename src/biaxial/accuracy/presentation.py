"""Present: the analysed study as tables, charts and ``results/accuracy/REPORT.md`` (the last
of the study's four parts, after ``analysis``).

**Tables**: every table of the analysis as Markdown + CSV (:func:`write_tables`, through
``biaxial.report.tables.write_table``), read back with their types by :func:`read_rows`.
The experiment database's ``accuracy`` table (one row per knob point and fitted quantity) is
``accuracy.csv``: :func:`database_rows` returns its columns and row tuples (NaN and empty cells
as None), ready for ``executemany(INSERT INTO accuracy ...)``, and ``DATABASE_CREATE`` is the
table's definition; no report yet, no rows.

**Charts** (PNG and PDF under results/accuracy/), object-oriented matplotlib throughout:

- :func:`error_vs_cost`: the signed total error against the quasi-static limit (linear axis,
  95 % intervals) over the CPU seconds each setting needs to reach the target (its
  realizations included, as ``analysis.cheapest`` counts them), one panel per quantity, every
  method, the target band, the settings that meet it and their cheapest-first frontier;
- :func:`rate_dependence`: each quantity against the peak inertial number I of the dynamic
  ramps, the quasi-static value and its interval as a band (with the target around it), and
  the I below which the quantity is within target;
- :func:`stability_chart`: error against dt_fraction of the dynamic method for both systems
  with and without damping (``stability_map``), or the minimiser's error against its largest
  step dt_max and its strain increment (``minimiser_stability``).

**The report** (:func:`render`): the knobs, the paper's settings against the quasi-static
limit, the cheapest settings per target, the rate dependence, the deviations per knob, the
pairing, the statistical error, the stability maps, where the methods fail, and the cost of
every point.
"""

from __future__ import annotations

import csv
import io
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from biaxial import params
from biaxial.accuracy.plan import LINEAR_RESPONSE, QUANTITIES, QUANTITY_LABELS, Z95
from biaxial.errors import InputFileError
from biaxial.vocabulary.protocols import PROTOCOLS
from biaxial.vocabulary.strain_paths import peak_inertial_number

ACCURACY_COLUMNS = ("knob", "point", "label", "value", "method", "n_particles", "I_shear",
                    "dt_fraction", "strain_step", "force_tol", "shear_strain", "quantity",
                    "reference", "is_reference", "n_seeds", "paired", "deviation", "ci_low",
                    "ci_high", "width", "width_wanted", "interval_ok", "seeds_needed",
                    "width_unpaired", "total", "total_low", "total_high", "target",
                    "meets_target", "cost", "realizations_to_target", "cpu_to_target",
                    "status", "cause")
# The setting's parameters in the database's rows, from its totals row (NaN where they do not
# apply: the ramp rate and time step of a dynamic setting, the minimiser's step and tolerance).
SETTING_COLUMNS = ("n_particles", "I_shear", "dt_fraction", "strain_step", "force_tol",
                   "shear_strain")


def accuracy_rows(deviations: Sequence[Mapping[str, Any]], totals: Sequence[Mapping[str, Any]]
                  ) -> list[dict[str, Any]]:
    """The rows of the database's ``accuracy`` table (ACCURACY_COLUMNS): every knob setting
    (point and method) and quantity, the setting's parameters (N, rate, time step, the
    minimiser's step and tolerance, the shear strain), its deviation from the knob's
    reference and its total error against the quasi-static limit, cost per realization,
    whether it meets the target, and the realizations and CPU seconds reaching it takes."""
    total = {(r["point"], r["method"], r["quantity"]): r for r in totals}
    rows = []
    for r in deviations:
        t = total.get((r["point"], r["method"], r["quantity"]), {})
        rows.append({**{k: r.get(k) for k in ACCURACY_COLUMNS}, "value": r["value"],
                     **{k: t.get(k, math.nan) for k in SETTING_COLUMNS},
                     "total": t.get("total", math.nan), "total_low": t.get("total_low", math.nan),
                     "total_high": t.get("total_high", math.nan),
                     "target": t.get("target", math.nan), "meets_target": t.get("meets_target"),
                     "cost": r["cost_s"],
                     "realizations_to_target": t.get("realizations_to_target", math.nan),
                     "cpu_to_target": t.get("cpu_to_target_s", math.nan)})
    return rows


def write_tables(results: Any, cheapest: Sequence[Mapping[str, Any]],
                 paper: Sequence[Mapping[str, Any]], outdir: Path) -> list[Path]:
    """Every table of the study as Markdown + CSV (``biaxial.report.tables.write_table``)."""
    from biaxial.accuracy.analysis import CHEAPEST_COLUMNS, PAPER_COLUMNS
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


# --- the tables read back ------------------------------------------------------------------


TEXT_COLUMNS = frozenset({"cause", "point", "reference", "label", "knob", "method", "quantity",
                          "status", "how", "system", "damping", "kind", "where", "target",
                          "goal"})


def _typed(text: str) -> Any:
    if text == "":
        return math.nan
    if text in ("True", "False"):
        return text == "True"
    try:
        return int(text)
    except ValueError:
        pass
    try:
        return float(text)
    except ValueError:
        return text


def read_rows(path: str | Path, required: Sequence[str] = ()) -> list[dict[str, Any]]:
    """Rows of a CSV written by ``biaxial.report.tables.write_csv`` or ``write_table`` (numbers,
    booleans and NaN restored), except the text columns (TEXT_COLUMNS: ids, names, causes)."""
    path = Path(path)
    try:
        text = path.read_text()
    except OSError as exc:
        raise InputFileError(f"table {str(path)!r} cannot be read: {exc.strerror}") from None
    reader = csv.DictReader(io.StringIO(text))
    missing = [c for c in required if c not in (reader.fieldnames or [])]
    if missing:
        raise InputFileError(f"table {str(path)!r} lacks the column {missing[0]!r}")
    return [{k: (v if k in TEXT_COLUMNS else _typed(v)) for k, v in row.items()} for row in reader]


# --- the experiment database's accuracy table ---------------------------------------------


DATABASE_TYPES = {"value": "REAL", "n_seeds": "INTEGER", "paired": "INTEGER", "deviation": "REAL",
         "ci_low": "REAL", "ci_high": "REAL", "width": "REAL", "width_wanted": "REAL",
         "interval_ok": "INTEGER", "seeds_needed": "REAL", "width_unpaired": "REAL",
         "total": "REAL", "total_low": "REAL", "total_high": "REAL", "target": "REAL",
         "meets_target": "INTEGER", "cost": "REAL", "is_reference": "INTEGER",
         "n_particles": "INTEGER", "I_shear": "REAL", "dt_fraction": "REAL",
         "strain_step": "REAL", "force_tol": "REAL", "shear_strain": "REAL",
         "realizations_to_target": "REAL", "cpu_to_target": "REAL"}
DATABASE_CREATE = ("CREATE TABLE accuracy ("
          + ", ".join(f'"{c}" {DATABASE_TYPES.get(c, "TEXT")}' for c in ACCURACY_COLUMNS) + ")")


def _plain(value: Any) -> Any:
    if isinstance(value, float) and math.isnan(value):
        return None
    if isinstance(value, bool):
        return int(value)
    return value


def database_rows(accuracy_dir: str | Path) -> tuple[list[str], list[tuple[Any, ...]]]:
    """(columns, rows) of the ``accuracy`` table from ``<accuracy_dir>/accuracy.csv``."""
    path = Path(accuracy_dir) / "accuracy.csv"
    if not path.is_file():
        return list(ACCURACY_COLUMNS), []
    found = read_rows(path, ACCURACY_COLUMNS)
    return list(ACCURACY_COLUMNS), [tuple(_plain(r.get(c)) for c in ACCURACY_COLUMNS)
                                    for r in found]


# --- charts --------------------------------------------------------------------------------


METHOD_STYLE = {"dynamic": ("o", "C0"), "quasistatic": ("s", "C3"),
                LINEAR_RESPONSE: ("D", "C4")}


def _figure(n_panels: int, width: float = 3.3, height: float = 3.0) -> tuple[Any, Any]:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width * n_panels, height))
    axes = fig.subplots(1, n_panels, squeeze=False)[0]
    return fig, axes


def _short_number(value: float) -> str:
    """A tick value in at most four characters where possible: 0.05, 2, 3e-4, 1.5e-3."""
    if value == 0 or 1e-2 <= abs(value) < 1e4:
        return f"{value:.3g}"
    mantissa, exponent = f"{value:.1e}".split("e")
    return f"{mantissa.rstrip('0').rstrip('.')}e{int(exponent)}"


def _log_ticks(axis: Any, low: float, high: float, numticks: int = 4) -> None:
    """Labelled ticks of a log axis spanning [low, high] that cannot overlap on a narrow
    panel: decades (at most ``numticks``) when it spans two decades or more, 1-3 mantissas
    from one decade, 1-2-5 from 0.7 decades, 1-2-3-5-7 from 0.3, else 1..9; short labels (3e-4);
    no minor labels."""
    from matplotlib.ticker import (
        FuncFormatter,
        LogFormatterSciNotation,
        LogLocator,
        NullFormatter,
    )

    span = math.log10(high / low) if low > 0 and high > low else 0.0
    if span >= 2.0:
        axis.set_major_locator(LogLocator(base=10.0, numticks=numticks))
        axis.set_major_formatter(LogFormatterSciNotation(base=10.0))
    else:
        subs = ((1.0, 3.0) if span >= 1.0 else (1.0, 2.0, 5.0) if span >= 0.7
                else (1.0, 2.0, 3.0, 5.0, 7.0) if span >= 0.3
                else (1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0))
        axis.set_major_locator(LogLocator(base=10.0, subs=subs, numticks=12))
        axis.set_major_formatter(FuncFormatter(lambda v, _: _short_number(v)))
    axis.set_minor_locator(LogLocator(base=10.0, subs=np.arange(2, 10) * 0.1, numticks=12))
    axis.set_minor_formatter(NullFormatter())


def _limits(ax: Any, which: str) -> tuple[float, float]:
    low, high = ax.get_xlim() if which == "x" else ax.get_ylim()
    return float(low), float(high)


def _legend_cell(cell: Any, axes: Sequence[Any]) -> None:
    """One legend for every panel of ``axes`` (each label once), in the empty ``cell``."""
    handles, labels = [], []
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    cell.axis("off")
    if handles:
        cell.legend(handles, labels, loc="center", fontsize=7, frameon=False)


def _save(fig: Any, outdir: Path, name: str) -> list[Path]:
    from biaxial.files import atomic_path

    fig.tight_layout()
    paths = []
    for ext in ("png", "pdf"):
        path = outdir / f"{name}.{ext}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=ext, dpi=150)
        paths.append(path)
    return paths


METHOD_NAMES = {"dynamic": "dynamic ramps", "quasistatic": "quasi-static ramps",
                LINEAR_RESPONSE: "linear response"}
ERROR_RANGE = 3.0  # the error axis spans ± this many targets; larger errors sit at its edge


def _quantity_panels() -> tuple[Any, list[Any]]:
    """A figure of the README's width (7 in) with a panel per quantity in two rows of three,
    the sixth cell for the legend."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=(7.0, 5.0))
    return fig, list(fig.subplots(2, 3, squeeze=False).flat)


def cost_frontier(cost: Sequence[float], upper: Sequence[float]) -> list[int]:
    """Indices of the cheapest-first frontier: from the cheapest setting on, each next one
    that is more accurate (smaller upper end of |total error|) than every cheaper one."""
    order = sorted((i for i, c in enumerate(cost) if math.isfinite(c) and math.isfinite(upper[i])),
                   key=lambda i: (cost[i], upper[i]))
    found, best = [], math.inf
    for i in order:
        if upper[i] < best:
            found.append(i)
            best = upper[i]
    return found


def error_vs_cost(totals: Sequence[Mapping[str, Any]], targets: Mapping[str, float],
                  outdir: Path) -> list[Path]:
    """One panel per quantity: the signed total error against the quasi-static limit (%, 95 %
    interval) of every setting against the CPU seconds it needs to reach the target (its
    ``cpu_to_target_s``: CPU per realization x the realizations the statistical part takes
    to fit inside the target beside the systematic one). Settings that meet the target are
    filled, on that cost, and the cheapest-first frontier joins them; the others are hollow,
    at the CPU their realizations would take with no systematic error (a lower bound of what
    they cannot reach). The target band is shaded; errors beyond ``ERROR_RANGE`` targets sit
    at the axis edge as triangles. The quasi-static reference is drawn at zero with its bound
    (the nearest other quasi-static setting)."""
    from matplotlib.lines import Line2D

    from biaxial.accuracy.analysis import realizations_needed

    fig, axes = _quantity_panels()
    for ax, q in zip(axes, QUANTITIES, strict=False):
        target = 100 * targets[q]
        limit = ERROR_RANGE * target
        rows = [r for r in totals if r["quantity"] == q and math.isfinite(r["total"])
                and math.isfinite(r["cost_s"])]
        meets = [r for r in rows if r["meets_target"] and math.isfinite(r["cpu_to_target_s"])]
        ax.axhspan(-target, target, color="C2", alpha=0.15, lw=0)
        ax.axhline(0.0, color="grey", lw=0.6)
        for r in rows:
            marker, colour = METHOD_STYLE[r["method"]]
            meeting = r in meets
            if meeting:
                x = r["cpu_to_target_s"]
            else:
                n = realizations_needed(0.0, targets[q], r["c"], int(r["n_particles"]))
                x = n * r["cost_s"]
            if not math.isfinite(x):
                continue
            y = 100 * r["total"]
            if r["is_quasistatic"]:
                bound = 100 * r["upper"]
                low = high = bound if math.isfinite(bound) else 0.0
            else:
                low = y - 100 * r["total_low"] if math.isfinite(r["total_low"]) else 0.0
                high = 100 * r["total_high"] - y if math.isfinite(r["total_high"]) else 0.0
            face = colour if meeting else "white"
            if abs(y) > limit:
                ax.plot(x, math.copysign(limit, y), "^" if y > 0 else "v", color=colour,
                        mfc=face, ms=5, clip_on=False, zorder=4)
                continue
            ax.errorbar(x, y, yerr=[[max(low, 0.0)], [max(high, 0.0)]], fmt=marker,
                        color=colour, mfc=face, ms=4, lw=0.7, capsize=1.5, zorder=3)
            if r["is_paper"]:
                ax.plot(x, y, "*", color="gold", ms=10, mec="k", mew=0.5, zorder=5)
        front = cost_frontier([r["cpu_to_target_s"] for r in meets], [r["upper"] for r in meets])
        if front:
            xs = [meets[i]["cpu_to_target_s"] for i in front]
            ys = [float(np.clip(100 * meets[i]["total"], -limit, limit)) for i in front]
            ax.plot(xs, ys, "--", color="k", lw=0.9, zorder=6)
            ax.plot(xs, ys, "o", ms=8, mfc="none", mec="k", mew=0.9, zorder=6)
            cheapest = meets[front[0]]
            text = f"cheapest: {xs[0]:.3g} CPU s\n{METHOD_NAMES[cheapest['method']]}"
        else:
            text = "no setting meets it"
        ax.text(0.03, 0.97, text, transform=ax.transAxes, fontsize=7, va="top", ha="left",
                bbox={"boxstyle": "round,pad=0.2", "fc": "white", "ec": "none", "alpha": 0.85},
                zorder=7)
        ax.set_ylim(-limit, limit)
        ax.set_xscale("log")
        ax.margins(x=0.15)
        ax.autoscale_view(scaley=False)
        _log_ticks(ax.xaxis, *_limits(ax, "x"), numticks=4)
        ax.set_title(f"{QUANTITY_LABELS[q]}: target ±{target:g} %", fontsize=8)
        ax.set_xlabel("CPU s to reach the target", fontsize=7)
        ax.tick_params(labelsize=7)
    for ax in (axes[0], axes[3]):
        ax.set_ylabel("total error (%)", fontsize=7)
    legend = axes[-1]
    legend.axis("off")
    handles = [Line2D([], [], ls="", marker=METHOD_STYLE[m][0], color=METHOD_STYLE[m][1],
                      label=METHOD_NAMES[m]) for m in METHOD_NAMES]
    handles += [
        Line2D([], [], ls="", marker="o", color="k", label="meets the target (filled)"),
        Line2D([], [], ls="", marker="o", color="k", mfc="white",
               label="misses it: CPU without\nits systematic error"),
        Line2D([], [], ls="--", marker="o", ms=8, mfc="none", mec="k", color="k", lw=0.9,
               label="cheapest-first frontier"),
        Line2D([], [], ls="", marker="*", color="gold", mec="k", ms=10,
               label="paper's settings"),
        Line2D([], [], ls="", marker="s", color="C2", alpha=0.3, ms=8, label="target band"),
        Line2D([], [], ls="", marker="^", color="grey", label="beyond the axis"),
    ]
    legend.legend(handles=handles, loc="center", fontsize=7, frameon=False)
    return _save(fig, outdir, "error_vs_cost")


def rate_dependence(deviations: Sequence[Mapping[str, Any]], totals: Sequence[Mapping[str, Any]],
                    rate_points: Sequence[str], quasistatic: str, qs_half: Mapping[str, float],
                    thresholds: Mapping[str, float], targets: Mapping[str, float],
                    outdir: Path) -> list[Path]:
    """One panel per quantity: fitted value against peak shear I (dynamic ramps, 95 %
    intervals from the paired deviation), the quasi-static value with its interval (band) and
    the target around it, and the I below which the quantity is within target; ``qs_half``:
    the relative 95 % half-width of each quasi-static value."""
    fig, axes = _quantity_panels()
    for ax, q in zip(axes, QUANTITIES, strict=False):
        qs = [r for r in deviations if r["reference"] == quasistatic and r["quantity"] == q]
        ref_value = qs[0]["reference_value"] if qs else math.nan
        rows = {r["point"]: r for r in totals if r["quantity"] == q and r["point"] in rate_points
                and r["method"] == "dynamic"}
        dev = {r["point"]: r for r in deviations if r["quantity"] == q
               and r["point"] in rows and r["reference"] == quasistatic
               and r["method"] == "dynamic"}
        sizes = sorted({int(rows[p]["n_particles"]) for p in rows if p in dev})
        for k, size in enumerate(sizes if math.isfinite(ref_value) else []):
            sel = sorted((p for p in rows if p in dev and rows[p]["n_particles"] == size),
                         key=lambda p: rows[p]["I_shear"])
            x = np.array([rows[p]["I_shear"] for p in sel])
            y = np.array([dev[p]["fitted"] for p in sel])
            low = np.array([ref_value * (1 + dev[p]["ci_low"]) for p in sel])
            high = np.array([ref_value * (1 + dev[p]["ci_high"]) for p in sel])
            ok = np.isfinite(y)
            ax.errorbar(x[ok], y[ok], yerr=[np.maximum(y - low, 0)[ok],
                                            np.maximum(high - y, 0)[ok]],
                        fmt="o^sD"[k % 4] + "-", color=f"C{(0, 1, 4, 5)[k % 4]}", ms=4, lw=0.8,
                        capsize=2, label=f"dynamic, N = {size}")
            paper = [i for i, p in enumerate(sel) if rows[p]["is_paper"]]
            for i in paper:
                ax.plot(x[i], y[i], "*", color="gold", ms=12, mec="k", mew=0.6, zorder=5,
                        label="paper's settings")
        if sizes and math.isfinite(ref_value):
            half = qs_half.get(q, math.nan)
            ax.axhline(ref_value, color="C3", lw=1.0, label="quasi-static")
            if math.isfinite(half):
                ax.axhspan(ref_value * (1 - half), ref_value * (1 + half), color="C3", alpha=0.2,
                           label="quasi-static 95 % interval")
            ax.axhspan(ref_value * (1 - targets[q]), ref_value * (1 + targets[q]), fill=False,
                       ls=":", ec="C2", lw=1.0, label="within target")
        threshold = thresholds.get(q, math.nan)
        if math.isfinite(threshold):
            ax.axvline(threshold, color="C2", ls="--", lw=1.0)
            ax.annotate(f"within target for I ≤ {threshold:.2g}", (threshold, 0.97),
                        xycoords=("data", "axes fraction"), xytext=(3, 0),
                        textcoords="offset points", fontsize=7, color="C2", ha="left",
                        va="top")
        ax.set_xscale("log")
        ax.margins(x=0.1)
        ax.autoscale_view()
        _log_ticks(ax.xaxis, *_limits(ax, "x"), numticks=4)
        ax.set_xlabel("peak inertial number I (shear)", fontsize=7)
        ax.set_title(QUANTITY_LABELS[q], fontsize=8)
        ax.tick_params(labelsize=7)
    for ax in (axes[0], axes[3]):
        ax.set_ylabel("fitted value", fontsize=7)
    _legend_cell(axes[-1], axes[:-1])
    return _save(fig, outdir, "rate_dependence")


def stability_chart(probes: Sequence[Mapping[str, Any]], limits: Sequence[Mapping[str, Any]],
                  outdir: Path, name: str = "stability_map", parameter: str = "dt_fraction",
                  xlabel: str = "dt_fraction (dt / t_c)") -> list[Path]:
    """One panel per system: relative error vs ``parameter``, per damping (or variant),
    unstable probes marked (x), the largest stable value dashed."""
    systems = list(dict.fromkeys(row["system"] for row in limits)) or ["none"]
    fig, axes = _figure(len(systems), width=3.8)
    for ax, system in zip(axes, systems, strict=True):
        mine = [r for r in limits if r["system"] == system]
        tolerance = mine[0]["tolerance"] if mine else math.nan
        for i, limit in enumerate(mine):
            damping = limit["damping"]
            sel = [r for r in probes if r["system"] == system and r["damping"] == damping]
            stable = [r for r in sel if r["stable"] and r["error"] > 0]
            ax.plot([r[parameter] for r in stable], [r["error"] for r in stable], "o-",
                    color=f"C{i}", ms=3, label=damping)
            bad = [r[parameter] for r in sel if not r["stable"]]
            ax.plot(bad, [1.0] * len(bad), "x", color=f"C{i}")
            if math.isfinite(limit["largest_stable"]):
                ax.axvline(limit["largest_stable"], color=f"C{i}", ls="--", lw=0.8)
        if math.isfinite(tolerance):
            ax.axhline(tolerance, color="grey", ls=":", lw=0.8, label="accuracy tolerance")
        if any(line.get_xdata().size for line in ax.get_lines()):
            ax.set_xscale("log")
            ax.set_yscale("log")
            _log_ticks(ax.xaxis, *_limits(ax, "x"), numticks=5)
            _log_ticks(ax.yaxis, *_limits(ax, "y"), numticks=5)
        else:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")
        ax.set_xlabel(xlabel)
        ax.set_title(f"{system} (x: unstable, dashed: limit)", fontsize=8)
    axes[0].set_ylabel("relative error")
    if axes[0].get_legend_handles_labels()[0]:
        axes[0].legend(fontsize=6, framealpha=0.7)
    return _save(fig, outdir, name)


# --- REPORT.md -----------------------------------------------------------------------------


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


def _deviation_cell(r: Mapping[str, Any]) -> str:
    from biaxial.accuracy.analysis import NOT_GIVEN

    if r["status"] == NOT_GIVEN:
        return "—"
    if r["status"] != "ok":
        return "fit failed"
    if r["is_reference"]:
        return f"ref. {_num(r['fitted'], 4)}"
    cell = f"{_pct(r['deviation'])} [{_pct(r['ci_low'])}, {_pct(r['ci_high'])}]"
    return f"**{cell}**" if r["resolved"] else cell


def knobs_section(results: Any) -> str:
    study_plan = results.study_plan
    text = ""
    for knob in study_plan["knobs"]:
        rows, short = [], []
        for entry in knob["points"]:
            mine = {r["quantity"]: r for r in results.deviations
                    if r["knob"] == knob["name"] and r["point"] == entry["point"]}
            first = mine[QUANTITIES[0]]
            rows.append([entry["label"] + (" (paper)" if entry["point"] == study_plan["baseline"]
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
    rows = []
    for name, constants in (("ramps", results.constants),
                            ("linear response", results.linear_constants)):
        rows += [[QUANTITY_LABELS[q], name, _num(constants[q]),
                  f"{100 * constants[q] / math.sqrt(100 * 1000):.3g} %",
                  math.ceil((Z95 * constants[q] / results.study_plan["targets"][q]) ** 2 / 1000)]
                 for q in QUANTITIES if math.isfinite(constants.get(q, math.nan))]
    return ("Statistical error: the relative bootstrap standard error of every setting's "
            "quantities, pooled as c/sqrt(nN) per method (the realizations knob is the ramps' "
            "model).\n\n"
            + _table(["quantity", "method", "c", "at the paper's 100 x 1000",
                      "realizations of 1000 discs for the target (statistics only)"], rows))


def cost_section(results: Any) -> str:
    cal = results.calibration
    rows = [[f"`{r['point']}`", r["method"], r["n_realizations"], _num(r["prepare_s"]),
             _num(r["isotropic_s"]), _num(r["shear_s"]), _num(r["moduli_s"]),
             _num(r["measured_per_realization_s"]), _num(r["model_per_realization_s"])]
            for r in results.cost]
    return (f"CPU seconds of a job = {cal['ns_per_particle_step']:.3g} ns x particle-steps + "
            f"{cal['seconds_per_job']:.3g} s (least squares over every job, from "
            f"{cal['source']}); a realization is a preparation and two runs, or a preparation "
            "and its linear response.\n\n"
            + _table(["point", "method", "seeds", "prepare CPU s", "isotropic CPU s",
                      "shear CPU s", "moduli CPU s", "measured per realization",
                      "model per realization"], rows))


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


def setting_text(r: Mapping[str, Any]) -> str:
    """A setting's method-specific knobs in a few words (a row of the cheapest or totals
    table): the ramp rate or the minimiser's step and tolerance, and a longer shear."""
    if r["method"] == LINEAR_RESPONSE:
        return "linear response of each packing"
    what = (f"I = {r['I_shear']:.2g}" if r["method"] == "dynamic"
            else f"strain step {r['strain_step']:g}, force_tol {r['force_tol']:g}")
    strain = r.get("shear_strain", math.nan)
    longer = math.isfinite(strain) and strain != params.defaults()["shear.strain"]
    return what + (f", shear to {strain:g}" if longer else "")


def render(results: Any, cheapest: Sequence[Mapping[str, Any]],
           paper: Sequence[Mapping[str, Any]], thresholds: Mapping[str, float],
           limits: Sequence[Mapping[str, Any]], minimiser: Sequence[Mapping[str, Any]]) -> str:
    """The whole REPORT.md."""
    study_plan = results.study_plan
    base = study_plan["points"][study_plan["baseline"]]["parameters"]
    inertial = {protocol: peak_inertial_number(protocol, base) for protocol in PROTOCOLS}
    paper_rows = [[r["quantity"], _num(r["paper_settings"], 4), _num(r["quasistatic"], 4),
                   f"{_pct(r['deviation'])} [{_pct(r['ci_low'])}, {_pct(r['ci_high'])}]",
                   f"{100 * r['target']:g} %", "yes" if r["within_target"] else "**no**",
                   "yes" if r["resolved"] else "no", _count(r["seeds_needed_for_interval"])]
                  for r in paper]
    cheap_rows = []
    for r in cheapest:
        if r.get("method"):
            what = setting_text(r)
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
                  len(k["seeds"]), k["reference_rule"]] for k in study_plan["knobs"]]
    sections = [
        f"# Speed against accuracy: {study_plan['label']}\n",
        "Made by `snakemake accuracy` (workflow/rules/accuracy.smk, `biaxial accuracy report`). "
        "Every deviation is paired seed by seed against its reference on the same packings; "
        "every total error is against the converged quasi-static method (point "
        f"`{study_plan['quasistatic']}`). Targets: "
        + ", ".join(f"{QUANTITY_LABELS[q]} {100 * study_plan['targets'][q]:g} %" for q in QUANTITIES)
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
        f"{study_plan['paper_seeds']} realizations.\n\n"
        + _table(["target", "goal", "method", "setting", "dt_fraction", "N", "seeds",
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
