"""The paper's Figs. 3-7 for one study point (PNG and PDF, about 8 cm wide).

Each figure shows one realization (red), the ensemble mean (thick black) and mean +- std (thin
black), in the project's convention (compression positive: tau > 0 and A > 0 under gamma > 0,
where the paper plots negative values). Fitted lines are magenta (dashed), fits and model
predictions green. Figures are drawn with matplotlib's object API (Agg canvas, no display).
A line that needs an unidentified parameter (or a prediction that was not made) is left out,
and a grey note on its panel names what is missing.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from biaxial.files import atomic_path
from biaxial.model.equations import anisotropy_monotonic

WIDTH = 8.0 / 2.54  # inches: one column of the paper
STYLE = {"font.size": 7, "axes.labelsize": 7, "legend.fontsize": 6, "xtick.labelsize": 6,
         "ytick.labelsize": 6, "lines.linewidth": 0.8, "axes.linewidth": 0.6}
SIGMA_V = r"$\sigma_v$ (N/m)"
TAU = r"$\tau$ (N/m)"
EPS_V = r"volumetric strain $\varepsilon_v$"
GAMMA = r"deviatoric strain $\gamma$"
FIT_LINE = {"color": "m", "linestyle": "--", "linewidth": 1.0}
MODEL_LINE = {"color": "tab:green", "linewidth": 1.2}
LEGEND = {"loc": "best", "framealpha": 0.8, "edgecolor": "none", "borderaxespad": 0.3}
FIGURE_NAMES = ("fig3_isotropic", "fig4_shear", "fig5_shear_zoom", "fig6_anisotropy",
                "fig7_model")


def column_figure(rows: int, height: float, sharex: bool = True) -> tuple[Figure, list[Axes]]:
    """A figure one paper column wide of ``rows`` panels, ``height`` inches (draw inside
    ``matplotlib.rc_context(STYLE)``); panels that do not share x get room for their labels.

    Fixed margins (in inches) instead of a layout engine: the size is fixed, and the layout
    engines double the drawing time.
    """
    figure = Figure(figsize=(WIDTH, height))
    figure.subplots_adjust(left=0.6 / WIDTH, right=1.0 - 0.08 / WIDTH, bottom=0.42 / height,
                           top=1.0 - 0.08 / height, hspace=0.1 if sharex else 0.45)
    return figure, list(figure.subplots(rows, 1, sharex=sharex, squeeze=False)[:, 0])


def ensemble_band(ax: Axes, strain: np.ndarray, values: Any, limit: slice = slice(None)) -> None:
    """Realization 0 (red), ensemble mean (thick black) and mean +- std (thin black)."""
    mean = values.mean("realization").values[limit]
    std = values.std("realization").values[limit]
    x = strain[limit]
    ax.plot(x, values.isel(realization=0).values[limit], color="tab:red", linewidth=0.6,
            label="one realization")
    ax.plot(x, mean, color="k", linewidth=1.6, label="mean")
    ax.plot(x, mean + std, color="k", linewidth=0.5, label=r"mean $\pm$ std")
    ax.plot(x, mean - std, color="k", linewidth=0.5)


def _parameter(fit_record: Mapping[str, Any], name: str) -> float:
    """The value of a fitted parameter; NaN if it is unidentified."""
    value = fit_record["parameters"][name]["value"]
    return math.nan if value is None else float(value)


def _identified(ax: Axes, fit_record: Mapping[str, Any], *names: str) -> bool:
    """True if every parameter of ``names`` has a value; otherwise note on ``ax`` which are
    unidentified (the line they define is not drawn) and return False."""
    missing = [name for name in names if not math.isfinite(_parameter(fit_record, name))]
    if missing:
        _note(ax, f"not drawn: {', '.join(missing)} unidentified")
    return not missing


def _note(ax: Axes, text: str) -> None:
    """A grey note in the lower right corner of ``ax`` (stacked if there are several)."""
    count = sum(1 for t in ax.texts if t.get_gid() == "note")
    ax.text(0.98, 0.04 + 0.08 * count, text, transform=ax.transAxes, ha="right", va="bottom",
            fontsize=5, color="0.35", gid="note")


def figure3(isotropic: Any, fit_record: Mapping[str, Any]) -> Figure:
    """Fig. 3: sigma_v and tau vs eps_v under isotropic compression, with the 2B line."""
    eps_v = isotropic["eps_v"].values
    figure, (top, bottom) = column_figure(2, 3.6)
    ensemble_band(top, eps_v, isotropic["sigma_v"])
    ensemble_band(bottom, eps_v, isotropic["tau"])
    if _identified(top, fit_record, "B"):
        two_b = 2.0 * _parameter(fit_record, "B")
        low, high = fit_record["settings"]["bulk_window_eps_v"]
        window = (eps_v >= low) & (eps_v <= high)
        mean = isotropic["sigma_v"].mean("realization").values
        intercept = float(np.mean(mean[window] - two_b * eps_v[window]))
        line = np.array([low, high])
        top.plot(line, intercept + two_b * line, **FIT_LINE, label=f"2B = {two_b:.0f} N/m")
    top.set_ylabel(SIGMA_V)
    bottom.set_ylabel(TAU)
    bottom.set_xlabel(EPS_V)
    top.legend(**LEGEND)
    return figure


def _two_g_line(ax: Axes, shear: Any, fit_record: Mapping[str, Any], gamma_end: float) -> None:
    if not _identified(ax, fit_record, "G"):
        return
    two_g = 2.0 * _parameter(fit_record, "G") * fit_record["S0"]
    tau0 = float(shear["tau"].isel(sample=0).mean("realization"))
    gamma = np.array([0.0, gamma_end]) * np.sign(shear["gamma"].values[-1])
    ax.plot(gamma, tau0 + two_g * gamma, **FIT_LINE, label=rf"$2GS_0$ = {two_g:.0f} N/m")


def _shear_panels(shear: Any, fit_record: Mapping[str, Any], limit: slice = slice(None)
                  ) -> tuple[Figure, Axes, Axes]:
    gamma = shear["gamma"].values
    figure, (top, bottom) = column_figure(2, 3.6)
    ensemble_band(top, gamma, shear["sigma_v"], limit)
    ensemble_band(bottom, gamma, shear["tau"], limit)
    top.set_ylabel(SIGMA_V)
    bottom.set_ylabel(TAU)
    bottom.set_xlabel(GAMMA)
    return figure, top, bottom


def figure4(shear: Any, fit_record: Mapping[str, Any]) -> Figure:
    """Fig. 4: sigma_v and tau vs gamma under pure shear, with the 2G S0 line and s_max."""
    figure, _, bottom = _shear_panels(shear, fit_record)
    tau_mean = shear["tau"].mean("realization").values
    gamma_max = np.abs(shear["gamma"].values).max()
    two_g = 2.0 * _parameter(fit_record, "G")
    _two_g_line(bottom, shear, fit_record, min(gamma_max, 1.2 * np.abs(tau_mean).max() / two_g)
                if np.isfinite(two_g) and two_g > 0 else gamma_max)
    if _identified(bottom, fit_record, "s_max"):
        low, high = fit_record["settings"]["plateau_range_gamma"]
        sigma_mean = shear["sigma_v"].mean("realization").values
        in_range = (np.abs(shear["gamma"].values) >= low)
        level = _parameter(fit_record, "s_max") * np.sign(shear["gamma"].values[-1])
        bottom.plot(shear["gamma"].values[in_range], level * sigma_mean[in_range], color="m",
                    linestyle=":", linewidth=1.0, label=rf"$s_{{max}}\sigma_v$, $s_{{max}}$ = "
                    f"{abs(level):.3f}")
    bottom.legend(**LEGEND)
    return figure


def figure5(shear: Any, fit_record: Mapping[str, Any], zoom: float | None = None) -> Figure:
    """Fig. 5: zoom of Fig. 4 at small |gamma| with the initial slopes A0 S0 and 2G S0."""
    window = float(fit_record["settings"]["shear_window"])
    zoom = zoom or 4.0 * window
    gamma = shear["gamma"].values
    count = int(np.searchsorted(np.abs(gamma), zoom, side="right"))
    figure, top, bottom = _shear_panels(shear, fit_record, slice(0, max(count, 2)))
    if _identified(top, fit_record, "A0"):
        sigma_v0 = float(shear["sigma_v"].isel(sample=0).mean("realization"))
        a0 = _parameter(fit_record, "A0") * fit_record["S0"]
        ends = np.array([0.0, zoom]) * np.sign(gamma[-1])
        top.plot(ends, sigma_v0 + a0 * ends, **FIT_LINE, label=rf"$A_0S_0$ = {a0:.1f} N/m")
    _two_g_line(bottom, shear, fit_record, zoom)
    for ax in (top, bottom):
        ax.axvline(window * np.sign(gamma[-1]), color="0.6", linewidth=0.5, linestyle=":")
    bottom.annotate("fit window", (window * np.sign(gamma[-1]), 0.05), xycoords=("data",
                    "axes fraction"), fontsize=6, color="0.4", ha="left")
    top.legend(**LEGEND)
    bottom.legend(**LEGEND)
    return figure


def figure6(shear: Any, fit_record: Mapping[str, Any]) -> Figure:
    """Fig. 6: A/2B (eq. 24) vs gamma with the eq. 21 fit (green; dotted beyond its range), its
    initial slope and its saturation level (magenta dashed)."""
    gamma = shear["gamma"].values
    direction = float(np.sign(gamma[-1]))
    figure, (ax,) = column_figure(1, 2.3)
    ensemble_band(ax, gamma, shear["anisotropy"])
    ax.set_xlabel(GAMMA)
    ax.set_ylabel(r"anisotropy $A/2B$")
    if not _identified(ax, fit_record, "B", "A0", "A_max_over_2B", "beta_A"):
        ax.legend(**LEGEND)
        return figure
    bulk2 = 2.0 * _parameter(fit_record, "B")
    a0 = _parameter(fit_record, "A0") / bulk2
    a_max = _parameter(fit_record, "A_max_over_2B")
    beta = _parameter(fit_record, "beta_A")
    fitted = np.abs(gamma) <= fit_record["settings"]["anisotropy_range_gamma"][1] * (1 + 1e-12)
    curve = anisotropy_monotonic(gamma, a0, a_max, beta, direction)
    ax.plot(gamma[fitted], curve[fitted], **MODEL_LINE,
            label=rf"eq. 21: $A_{{max}}/2B$ = {a_max:.4f}, $\beta_A$ = {beta:.1f}")
    ax.plot(gamma[~fitted], curve[~fitted], **{**MODEL_LINE, "linestyle": ":"})
    slope = beta * (direction * a_max - a0)  # d(A/2B)/d|gamma| at gamma = 0
    corner = (direction * a_max - a0) / slope if slope else 0.0
    magnitude = np.array([0.0, corner, np.abs(gamma).max()])
    ax.plot(direction * magnitude, [a0, direction * a_max, direction * a_max], **FIT_LINE,
            label=rf"initial slope {direction * slope:.2f}, saturation {direction * a_max:.4f}")
    ax.legend(**LEGEND)
    return figure


def figure7(shear: Any, fit_record: Mapping[str, Any], prediction: Any) -> Figure:
    """Fig. 7: Fig. 4 with the model predictions (green; Phi = 1 solid, Phi = S dashed); a
    prediction that could not be made (``shear_not_predicted``) is noted instead, naming the
    ``missing_parameters``."""
    figure, top, bottom = _shear_panels(shear, fit_record)
    gamma = prediction["shear_gamma"].values
    if prediction.attrs.get("shear_not_predicted"):
        missing = prediction.attrs.get("missing_parameters", "a parameter")
        _note(bottom, f"model not drawn: it needs {missing}, unidentified")
        bottom.legend(**LEGEND)
        return figure
    for phi, style in (("1", "-"), ("S", "--")):
        label = rf"model, $\Phi$ = {phi}"
        top.plot(gamma, prediction["shear_sigma_v"].sel(phi=phi).values, **MODEL_LINE,
                 linestyle=style, label=label)
        bottom.plot(gamma, prediction["shear_tau"].sel(phi=phi).values, **MODEL_LINE,
                    linestyle=style, label=label)
    bottom.legend(**LEGEND)
    return figure


def save(figure: Figure, stem: Path, dpi: int = 300) -> list[Path]:
    """Write ``stem``.png (``dpi`` dots per inch) and ``stem``.pdf atomically."""
    paths = []
    for extension in ("png", "pdf"):
        path = stem.with_name(f"{stem.name}.{extension}")
        with atomic_path(path) as tmp:
            figure.savefig(tmp, format=extension, dpi=dpi)
        paths.append(path)
    return paths


def draw_all(ensembles: Mapping[str, Any], fit_record: Mapping[str, Any], prediction: Any,
             directory: Path, dpi: int = 300) -> list[Path]:
    """Figs. 3-7 into ``directory`` (``FIGURE_NAMES``, PNG and PDF); returns the paths."""
    import matplotlib

    shear = ensembles["shear"]
    with matplotlib.rc_context(STYLE):
        figures = {
            "fig3_isotropic": figure3(ensembles["isotropic"], fit_record),
            "fig4_shear": figure4(shear, fit_record),
            "fig5_shear_zoom": figure5(shear, fit_record),
            "fig6_anisotropy": figure6(shear, fit_record),
            "fig7_model": figure7(shear, fit_record, prediction),
        }
        return [path for name in FIGURE_NAMES for path in save(figures[name], directory / name, dpi)]
