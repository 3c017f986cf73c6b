"""Charts of the accuracy study (PNG and PDF under results/accuracy/), object-oriented
matplotlib throughout.

- ``error_vs_cost``: |total error| against the quasi-static limit over CPU s per realization,
  one panel per quantity, both methods, 95 % error bars on every point, the Pareto front
  through the settings that meet the target (upper end of the interval below it), the target,
  the paper's settings marked and the statistical floor c/sqrt(nN) as a band;
- ``rate_dependence``: each quantity against the peak inertial number I of the dynamic ramps,
  the quasi-static value and its interval as a band (with the target around it), and the I
  below which the quantity is within target;
- ``stability_map``: error against dt_fraction of the dynamic method for both systems with and
  without damping; ``minimiser_stability``: the minimiser's error against its largest step
  dt_max and its strain increment.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from biaxial.accuracy.pareto import pareto_front
from biaxial.accuracy.settings import QUANTITIES, QUANTITY_LABELS

METHOD_STYLE = {"dynamic": ("o", "C0"), "quasistatic": ("s", "C3")}
FLOOR = 1e-5  # smallest |error| drawn on the log axes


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


def _legend_below(fig: Any, axes: Sequence[Any]) -> None:
    """One legend for every panel, below them (no panel's data is hidden by it)."""
    handles, labels = [], []
    for ax in axes:
        for h, label in zip(*ax.get_legend_handles_labels(), strict=True):
            if label not in labels:
                handles.append(h)
                labels.append(label)
    if handles:
        fig.legend(handles, labels, loc="lower center", ncol=min(len(labels), 7), fontsize=7,
                   frameon=False)


def _save(fig: Any, outdir: Path, name: str) -> list[Path]:
    from biaxial.files import atomic_path

    fig.tight_layout(rect=(0, 0.1 if fig.legends else 0, 1, 1))
    paths = []
    for ext in ("png", "pdf"):
        path = outdir / f"{name}.{ext}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=ext, dpi=150)
        paths.append(path)
    return paths


def _abs_interval(delta: float, low: float, high: float) -> tuple[float, float, float]:
    """|delta| and the interval of |deviation| (lower end 0 when the interval holds 0)."""
    upper = max(abs(low), abs(high))
    lower = 0.0 if low <= 0.0 <= high else min(abs(low), abs(high))
    return abs(delta), lower, upper


def error_vs_cost(totals: Sequence[Mapping[str, Any]], constants: Mapping[str, float],
                  targets: Mapping[str, float], seeds: tuple[int, int], n_particles: int,
                  outdir: Path) -> list[Path]:
    """One panel per quantity: |total error| vs CPU s per realization (see the module doc);
    the floor band is c/sqrt(nN) for n from ``seeds[0]`` to ``seeds[1]`` at ``n_particles``."""
    fig, axes = _figure(len(QUANTITIES), height=3.3)
    for ax, q in zip(axes, QUANTITIES, strict=True):
        rows = [r for r in totals if r["quantity"] == q and not r["is_quasistatic"]
                and math.isfinite(r["total"]) and math.isfinite(r["total_low"])]
        for name, (marker, colour) in METHOD_STYLE.items():
            mine = [r for r in rows if r["method"] == name]
            if not mine:
                continue
            cost = np.array([r["cost_s"] for r in mine])
            values = np.array([_abs_interval(r["total"], r["total_low"], r["total_high"])
                               for r in mine])
            y = np.maximum(values[:, 0], FLOOR)
            below = y - np.maximum(values[:, 1], FLOOR)
            above = np.maximum(values[:, 2], FLOOR) - y
            ax.errorbar(cost, y, yerr=[np.maximum(below, 0), np.maximum(above, 0)], fmt=marker,
                        color=colour, ms=4, lw=0.8, capsize=2, label=name)
        meets = [r for r in rows if r["meets_target"]]
        if meets:
            c = np.array([r["cost_s"] for r in meets])
            e = np.array([r["upper"] for r in meets])
            front = pareto_front(c, e)
            order = np.argsort(c[front])
            ax.step(c[front][order], np.maximum(e[front][order], FLOOR), where="post",
                    color="k", lw=1.0, label="Pareto front (meets target)")
        paper = [r for r in rows if r["is_paper"]]
        for r in paper:
            ax.plot(r["cost_s"], max(abs(r["total"]), FLOOR), "*", color="gold", ms=12,
                    mec="k", mew=0.6, zorder=5, label="paper's settings")
        ax.axhline(targets[q], color="C2", ls="--", lw=1.0, label="target")
        c_q = constants.get(q, math.nan)
        if math.isfinite(c_q):
            high, low = (c_q / math.sqrt(n * n_particles) for n in seeds)
            ax.axhspan(low, high, color="grey", alpha=0.2,
                       label=f"statistical floor c/sqrt(nN), N = {n_particles}, "
                             f"n = {seeds[0]}…{seeds[1]}")
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.margins(x=0.1)
        ax.autoscale_view()
        _log_ticks(ax.xaxis, *_limits(ax, "x"), numticks=4)
        _log_ticks(ax.yaxis, *_limits(ax, "y"), numticks=5)
        ax.set_title(QUANTITY_LABELS[q])
        ax.set_xlabel("CPU s per realization")
    axes[0].set_ylabel("|error| against the quasi-static limit")
    _legend_below(fig, axes)
    return _save(fig, outdir, "error_vs_cost")


def rate_dependence(deviations: Sequence[Mapping[str, Any]], totals: Sequence[Mapping[str, Any]],
                    rate_points: Sequence[str], quasistatic: str, qs_half: Mapping[str, float],
                    thresholds: Mapping[str, float], targets: Mapping[str, float],
                    outdir: Path) -> list[Path]:
    """One panel per quantity: fitted value against peak shear I (dynamic ramps, 95 %
    intervals from the paired deviation), the quasi-static value with its interval (band) and
    the target around it, and the I below which the quantity is within target; ``qs_half``:
    the relative 95 % half-width of each quasi-static value."""
    fig, axes = _figure(len(QUANTITIES), height=3.3)
    for ax, q in zip(axes, QUANTITIES, strict=True):
        qs = [r for r in deviations if r["reference"] == quasistatic and r["quantity"] == q]
        ref_value = qs[0]["reference_value"] if qs else math.nan
        rows = {r["point"]: r for r in totals if r["quantity"] == q and r["point"] in rate_points
                and r["method"] == "dynamic"}
        dev = {r["point"]: r for r in deviations if r["quantity"] == q
               and r["point"] in rows and r["reference"] == quasistatic}
        sel = sorted((p for p in rows if p in dev), key=lambda p: rows[p]["I_shear"])
        if sel and math.isfinite(ref_value):
            x = np.array([rows[p]["I_shear"] for p in sel])
            y = np.array([dev[p]["fitted"] for p in sel])
            low = np.array([ref_value * (1 + dev[p]["ci_low"]) for p in sel])
            high = np.array([ref_value * (1 + dev[p]["ci_high"]) for p in sel])
            ok = np.isfinite(y)
            ax.errorbar(x[ok], y[ok], yerr=[np.maximum(y - low, 0)[ok],
                                            np.maximum(high - y, 0)[ok]],
                        fmt="o-", color="C0", ms=4, lw=0.8, capsize=2, label="dynamic")
            paper = [i for i, p in enumerate(sel) if rows[p]["is_paper"]]
            for i in paper:
                ax.plot(x[i], y[i], "*", color="gold", ms=12, mec="k", mew=0.6, zorder=5,
                        label="paper's settings")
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
        ax.set_xlabel("peak inertial number I (shear)")
        ax.set_title(QUANTITY_LABELS[q])
    axes[0].set_ylabel("fitted value")
    _legend_below(fig, axes)
    return _save(fig, outdir, "rate_dependence")


def stability_map(probes: Sequence[Mapping[str, Any]], limits: Sequence[Mapping[str, Any]],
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
