"""Charts of the accuracy study (PNG and PDF under results/accuracy/).

- ``error_vs_cost``: |deviation| against CPU s per realization, log-log, one panel per fitted
  quantity, one marker per knob (open: not significant at 95 %), the Pareto front and target;
- ``curves_rms``: RMS deviation of the mean stress curves from the reference mean (over p0)
  against each knob's value, with the statistical scale of the comparison dashed;
- ``statistical_vs_systematic``: statistical error against realizations x N with c/sqrt(nN),
  beside the systematic deviations of the dt and ramp knobs with the 95 % half-width of
  their comparison (dotted);
- ``stability_map``: error against dt_fraction for both systems with and without damping,
  unstable probes marked, limits drawn.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from biaxial.accuracy.pareto import pareto_front
from biaxial.accuracy.settings import QUANTITIES, QUANTITY_LABELS

MARKERS = "osD^v<>"


def _figure(n_panels: int, width: float = 3.2, height: float = 2.8) -> tuple[Any, Any]:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, n_panels, figsize=(width * n_panels, height), squeeze=False)
    return fig, axes[0]


def _log_axes(ax: Any) -> None:
    """Log-log axes if the panel holds positive data, else a note that it has none."""
    xs, ys = [], []
    for line in ax.get_lines():
        if line.get_transform() is not ax.transData:  # axhline/axvline: axes coordinates
            continue
        xs.append(np.asarray(line.get_xdata(), float))
        ys.append(np.asarray(line.get_ydata(), float))
    x = np.concatenate(xs) if xs else np.array([])
    y = np.concatenate(ys) if ys else np.array([])
    ok = np.isfinite(x) & np.isfinite(y) & (x > 0) & (y > 0)
    if ok.any():
        ax.set_xscale("log")
        ax.set_yscale("log")
    else:
        ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", va="center")


def _save(fig: Any, outdir: Path, name: str) -> list[Path]:
    import matplotlib.pyplot as plt

    from biaxial.files import atomic_path

    fig.tight_layout()
    paths = []
    for ext in ("png", "pdf"):
        path = outdir / f"{name}.{ext}"
        with atomic_path(path) as tmp:
            fig.savefig(tmp, format=ext, dpi=150)
        paths.append(path)
    plt.close(fig)
    return paths


def error_vs_cost(deviations: Sequence[dict], cost: Sequence[dict], targets: dict[str, float],
                  outdir: Path) -> list[Path]:
    """One panel per quantity: |deviation| vs measured CPU s per realization."""
    seconds = {row["point"]: row["per_realization_s"] for row in cost}
    knobs = list(dict.fromkeys(row["knob"] for row in deviations))
    fig, axes = _figure(len(QUANTITIES))
    for ax, q in zip(axes, QUANTITIES, strict=True):
        rows = [r for r in deviations if r["quantity"] == q and not r["reference"]
                and r["status"] == "ok" and abs(r["deviation"]) > 0]
        for k, knob in enumerate(knobs):
            mine = [r for r in rows if r["knob"] == knob]
            labelled = False
            for significant in (True, False):
                sel = [r for r in mine if r["significant"] == significant]
                if not sel:
                    continue
                ax.plot([seconds[r["point"]] for r in sel], [abs(r["deviation"]) for r in sel],
                        MARKERS[k % len(MARKERS)], color=f"C{k}",
                        mfc=f"C{k}" if significant else "none",
                        label=None if labelled else knob)
                labelled = True
        c = np.array([seconds[r["point"]] for r in rows])
        e = np.array([abs(r["deviation"]) for r in rows])
        if rows:
            front = pareto_front(c, e)
            order = np.argsort(c[front])
            ax.step(c[front][order], e[front][order], where="post", color="k", lw=0.8,
                    label="Pareto front")
        ax.axhline(targets[q], color="grey", ls=":", lw=0.8, label="target")
        _log_axes(ax)
        ax.set_title(QUANTITY_LABELS[q])
        ax.set_xlabel("CPU s per realization")
    axes[0].set_ylabel("|relative deviation| from reference")
    axes[0].legend(fontsize=6, framealpha=0.6)
    return _save(fig, outdir, "error_vs_cost")


def curves_rms(curves: Sequence[dict], axis_labels: dict[str, str], outdir: Path) -> list[Path]:
    """One panel per knob: RMS curve deviation (over p0) vs the knob's value."""
    knobs = list(dict.fromkeys(row["knob"] for row in curves))
    fig, axes = _figure(len(knobs))
    for ax, knob in zip(axes, knobs, strict=True):
        rows = [r for r in curves if r["knob"] == knob and not r["reference"]]
        for i, (protocol, quantity) in enumerate(
                (p, q) for p in ("isotropic", "shear") for q in ("sigma_v", "tau")):
            sel = sorted((r for r in rows if r["protocol"] == protocol and r["quantity"] == quantity),
                         key=lambda r: r["x"])
            x = [r["x"] for r in sel]
            ax.plot(x, [r["rms_over_p0"] for r in sel], "o-", color=f"C{i}", ms=3,
                    label=f"{quantity} {protocol}")
            ax.plot(x, [r["statistical_over_p0"] for r in sel], ":", color=f"C{i}", lw=0.8)
        _log_axes(ax)
        ax.set_xlabel(axis_labels[knob])
        ax.set_title(knob)
    axes[0].set_ylabel("RMS deviation of the mean / p0")
    axes[0].legend(fontsize=6, framealpha=0.6, title="dotted: statistical", title_fontsize=6)
    return _save(fig, outdir, "curves_rms")


def statistical_vs_systematic(statistics: Sequence[dict], constants: dict[str, float],
                              deviations: Sequence[dict], systematic_knobs: Sequence[str],
                              axis_labels: dict[str, str], outdir: Path) -> list[Path]:
    """Statistical error vs realizations x N (panel 1); systematic knobs' |deviation| with the
    95 % half-width of the comparison (shaded) against their values (other panels)."""
    fig, axes = _figure(1 + len(systematic_knobs))
    ax = axes[0]
    for i, q in enumerate(QUANTITIES):
        rows = [r for r in statistics if r["quantity"] == q]
        for source, marker in (("baseline resampled", "o"), ("size knob", "s")):
            sel = [r for r in rows if r["source"] == source]
            ax.plot([r["size"] for r in sel], [r["relative_spread"] for r in sel], marker,
                    color=f"C{i}", ms=3, mfc="none" if source == "size knob" else f"C{i}")
        sizes = np.array(sorted({r["size"] for r in rows})) if rows else np.array([])
        if sizes.size and math.isfinite(constants.get(q, math.nan)):
            ax.plot(sizes, constants[q] / np.sqrt(sizes), "-", color=f"C{i}", lw=0.8,
                    label=f"{QUANTITY_LABELS[q]}: {constants[q]:.3g}/sqrt(nN)")
    _log_axes(ax)
    ax.set_xlabel("realizations x N")
    ax.set_ylabel("relative error")
    ax.set_title("statistical (o resampled, □ size knob)", fontsize=8)
    ax.legend(fontsize=5, framealpha=0.6)
    for ax, knob in zip(axes[1:], systematic_knobs, strict=True):
        for i, q in enumerate(QUANTITIES):
            sel = sorted((r for r in deviations if r["knob"] == knob and r["quantity"] == q
                          and not r["reference"] and r["status"] == "ok"), key=lambda r: r["x"])
            x = [r["x"] for r in sel]
            ax.plot(x, [abs(r["deviation"]) for r in sel], "o-", color=f"C{i}", ms=3,
                    label=QUANTITY_LABELS[q])
            ax.plot(x, [(r["ci_high"] - r["ci_low"]) / 2 for r in sel], ":", color=f"C{i}",
                    lw=0.8)
        _log_axes(ax)
        ax.set_xlabel(axis_labels[knob])
        ax.set_title(f"systematic: {knob} (dotted: 95 % half-width)", fontsize=8)
    if len(axes) > 1:
        axes[1].legend(fontsize=6, framealpha=0.6)
    return _save(fig, outdir, "statistical_vs_systematic")


def stability_map(probes: Sequence[dict], limits: Sequence[dict], outdir: Path) -> list[Path]:
    """One panel per system: relative error vs dt_fraction, damped and undamped."""
    systems = list(dict.fromkeys(row["system"] for row in limits))
    fig, axes = _figure(len(systems), width=3.8)
    for ax, system in zip(axes, systems, strict=True):
        mine = [r for r in limits if r["system"] == system]
        for i, limit in enumerate(mine):
            damping = limit["damping"]
            sel = [r for r in probes if r["system"] == system and r["damping"] == damping]
            stable = [r for r in sel if r["stable"] and r["error"] > 0]
            ax.plot([r["dt_fraction"] for r in stable], [r["error"] for r in stable], "o-",
                    color=f"C{i}", ms=3, label=damping)
            bad = [r["dt_fraction"] for r in sel if not r["stable"]]
            ax.plot(bad, [1.0] * len(bad), "x", color=f"C{i}")
            ax.axvline(limit["largest_stable"], color=f"C{i}", ls="--", lw=0.8)
            tolerance = limit["tolerance"]
        ax.axhline(tolerance, color="grey", ls=":", lw=0.8, label="accuracy tolerance")
        _log_axes(ax)
        ax.set_xlabel("dt_fraction (dt / t_c)")
        ax.set_title(f"{system} (x: unstable, dashed: limit)", fontsize=8)
    axes[0].set_ylabel("relative error")
    axes[0].legend(fontsize=6, framealpha=0.6)
    return _save(fig, outdir, "stability_map")
