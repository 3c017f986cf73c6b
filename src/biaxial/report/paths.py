"""Figures of the model on the reversal, cyclic and biaxial paths (PNG and PDF, one column).

As Figs. 3-7 (``biaxial.report.figures``): one realization red, the ensemble mean thick black,
mean +- std thin black; the model variants of ``biaxial.model.paths`` drawn over them (full
model green, Phi = 1 solid and Phi = S dashed; the reductions thinner). Compression positive.

- ``paths_reversal``, ``paths_cyclic``: the stress path tau against sigma_v, tau against gamma
  and A/2B (eq. 24) against gamma.
- ``paths_biaxial``: sigma_xx - sigma_yy and eps_v against eps_xx (sigma_yy held).
"""

from __future__ import annotations

from collections.abc import Mapping
from pathlib import Path

import numpy as np
import xarray as xr
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from biaxial.model.paths import STRAIN_CONTROLLED, PathAnalysis, realizations
from biaxial.report.figures import (
    EPS_V,
    GAMMA,
    LEGEND,
    MODEL_LINE,
    SIGMA_V,
    STYLE,
    TAU,
    column_figure,
    ensemble_band,
    save,
)

VARIANT_LINES = {
    "full_phi_1": {**MODEL_LINE, "label": r"full, $\Phi$ = 1"},
    "full_phi_S": {**MODEL_LINE, "linestyle": "--", "label": r"full, $\Phi$ = S"},
    "no_saturation": {"color": "tab:orange", "linewidth": 0.8, "linestyle": "-.",
                      "label": "S = 1"},
    "no_anisotropy": {"color": "tab:blue", "linewidth": 0.8, "linestyle": ":", "label": "A = 0"},
    "elastic": {"color": "0.45", "linewidth": 0.8, "linestyle": ":", "label": "A = 0, S = 1"},
}


def figure_name(protocol: str) -> str:
    return f"paths_{protocol}"


def _band(ax: Axes, x: np.ndarray, ensemble: xr.Dataset, quantity: str) -> None:
    ensemble_band(ax, x, xr.DataArray(realizations(ensemble, quantity),
                                      dims=("realization", "sample")))


def _model(ax: Axes, prediction: xr.Dataset | None, x: str, y: str) -> None:
    """Every variant's y against x; the axes limited to the data and the full model (with a
    margin of a tenth), so that a reduction far off the data leaves its panel instead of
    squeezing the data. Nothing without a prediction (a fit that leaves the model's
    parameters unidentified)."""
    if prediction is None:
        return
    framed = [line.get_xydata() for line in ax.get_lines()]
    for variant in prediction["variant"].values:
        run = prediction.sel(variant=variant)
        ax.plot(run[x].values, run[y].values, **VARIANT_LINES[str(variant)])
        if str(variant).startswith("full"):
            framed.append(np.column_stack([run[x].values, run[y].values]))
    points = np.concatenate(framed)
    low, high = points.min(axis=0), points.max(axis=0)
    margin = 0.1 * np.where(high > low, high - low, np.maximum(np.abs(high), 1e-12))
    ax.set_xlim(low[0] - margin[0], high[0] + margin[0])
    ax.set_ylim(low[1] - margin[1], high[1] + margin[1])


def strain_controlled_figure(ensemble: xr.Dataset, prediction: xr.Dataset | None) -> Figure:
    """Reversal or cyclic path: tau vs sigma_v, tau vs gamma, A/2B vs gamma."""
    figure, (stress, shear, anisotropy) = column_figure(3, 5.6, sharex=False)
    sigma_v = realizations(ensemble, "sigma_v")
    tau = realizations(ensemble, "tau")
    stress.plot(sigma_v[0], tau[0], color="tab:red", linewidth=0.6, label="one realization")
    stress.plot(sigma_v.mean(axis=0), tau.mean(axis=0), color="k", linewidth=1.6, label="mean")
    spread = tau.std(axis=0, ddof=1) if tau.shape[0] > 1 else np.zeros(tau.shape[1])
    for sign in (1.0, -1.0):
        stress.plot(sigma_v.mean(axis=0), tau.mean(axis=0) + sign * spread, color="k",
                    linewidth=0.5, label=r"mean $\pm$ std of $\tau$" if sign > 0 else None)
    _model(stress, prediction, "sigma_v", "tau")
    stress.set_xlabel(SIGMA_V)
    stress.set_ylabel(TAU)
    gamma = realizations(ensemble, "gamma").mean(axis=0)
    _band(shear, gamma, ensemble, "tau")
    _model(shear, prediction, "gamma", "tau")
    shear.set_ylabel(TAU)
    _band(anisotropy, gamma, ensemble, "anisotropy")
    _model(anisotropy, prediction, "gamma", "anisotropy")
    anisotropy.set_ylabel(r"anisotropy $A/2B$")
    for ax in (shear, anisotropy):
        ax.set_xlabel(GAMMA)
    shear.legend(**LEGEND, ncol=2)
    return figure


def biaxial_figure(ensemble: xr.Dataset, prediction: xr.Dataset | None) -> Figure:
    """Biaxial path: sigma_xx - sigma_yy and eps_v against eps_xx."""
    figure, (deviator, volume) = column_figure(2, 3.6)
    eps_xx = realizations(ensemble, "eps_xx").mean(axis=0)
    _band(deviator, eps_xx, ensemble, "deviator")
    _model(deviator, prediction, "eps_xx", "deviator")
    _band(volume, eps_xx, ensemble, "eps_v")
    _model(volume, prediction, "eps_xx", "eps_v")
    deviator.set_ylabel(r"$\sigma_{xx} - \sigma_{yy}$ (N/m)")
    volume.set_ylabel(EPS_V)
    volume.set_xlabel(r"axial strain $\varepsilon_{xx}$")
    deviator.legend(**LEGEND, ncol=2)
    return figure


def draw_paths(ensembles: Mapping[str, xr.Dataset], predictions: Mapping[str, xr.Dataset]
               ) -> dict[str, Figure]:
    """The figure of each path, by file stem (``figure_name``); a path without a prediction
    shows the DEM ensemble alone."""
    import matplotlib

    figures = {}
    with matplotlib.rc_context(STYLE):
        for protocol, ensemble in ensembles.items():
            draw = strain_controlled_figure if protocol in STRAIN_CONTROLLED else biaxial_figure
            figures[figure_name(protocol)] = draw(ensemble, predictions.get(protocol))
    return figures


def save_all(figures: Mapping[str, Figure], directory: Path, dpi: int = 300) -> list[Path]:
    """Write each figure as ``directory``/<name>.png and .pdf (atomically); returns the paths."""
    return [path for name, figure in figures.items() for path in save(figure, directory / name, dpi)]



def write_path_tables(analysis: PathAnalysis, fitted: str, seed: int, outdir: Path) -> list[Path]:
    """The tables of a path analysis under ``outdir`` (Markdown and CSV each): the model
    variants' errors (``paths_error``), the least model per path (``least_model``) and the
    Phi verdicts (``phi_verdict``, bootstrap ``seed``), titled with ``fitted`` (what the
    model was fitted on, or why there is no prediction). Returns the files written."""
    from biaxial.model.paths import ERROR_COLUMNS, LEAST_COLUMNS, VERDICT_COLUMNS
    from biaxial.report.tables import write_table

    paths = list(write_table(ERROR_COLUMNS, analysis.errors, outdir / "paths_error.md",
                             title="RMS error of the model variants from the ensemble mean on "
                             f"paths the model was not fitted to: in the quantity's unit, in p0 "
                             f"(stresses) and over the RMS ensemble std; {fitted}"))
    paths += write_table(LEAST_COLUMNS, analysis.least, outdir / "least_model.md",
                         title="The least model per path: the simplest variant (elastic < "
                         "no_anisotropy < no_saturation < full_phi_1 < full_phi_S) with RMS "
                         f"error below one RMS ensemble std for every quantity; {fitted}")
    paths += write_table(VERDICT_COLUMNS, analysis.verdicts, outdir / "phi_verdict.md",
                         title="Phi = 1 or Phi = S: RMS error of the full model with Phi = S "
                         "minus that with Phi = 1 (> 0: Phi = 1 is closer), 95 % bootstrap "
                         f"interval over realizations (seed {seed}); 'all': "
                         "RMS over the quantities of the error in ensemble stds")
    return paths
