"""Figures of the model on reversal, cyclic and biaxial paths (biaxial.report.paths)."""

import numpy as np
import pytest

from biaxial.model.paths import predict_path
from biaxial.report.paths import VARIANT_LINES, draw_paths
from path_ensembles import path_ensemble
from synthetic_ensembles import fit_record


@pytest.fixture(scope="module")
def drawn():
    ensembles = {protocol: path_ensemble(protocol, n_realizations=4, n_samples=121)
                 for protocol in ("reversal", "biaxial")}
    predictions = {protocol: predict_path(fit_record(), ensemble)
                   for protocol, ensemble in ensembles.items()}
    return ensembles, predictions, draw_paths(ensembles, predictions)


def lines(ax):
    return {line.get_label(): line for line in ax.get_lines()}


def test_reversal_figure_draws_the_ensemble_and_every_variant(drawn):
    ensembles, predictions, figures = drawn
    stress, shear, anisotropy = figures["paths_reversal"].axes
    mean_tau = ensembles["reversal"]["tau"].mean("realization").values
    for ax, quantity in ((shear, "tau"), (anisotropy, "anisotropy")):
        drawn_lines = lines(ax)
        mean = ensembles["reversal"][quantity].mean("realization").values
        np.testing.assert_allclose(drawn_lines["mean"].get_ydata(), mean)
        for variant, style in VARIANT_LINES.items():
            np.testing.assert_allclose(drawn_lines[style["label"]].get_ydata(),
                                       predictions["reversal"][quantity].sel(variant=variant))
    np.testing.assert_allclose(lines(stress)["mean"].get_ydata(), mean_tau)
    assert stress.get_xlabel().startswith(r"$\sigma_v$")


def test_panels_are_framed_on_the_data_not_on_a_reduction_far_off(drawn):
    ensembles, predictions, figures = drawn
    shear = figures["paths_reversal"].axes[1]
    low, high = shear.get_ylim()
    mean = ensembles["reversal"]["tau"].mean("realization").values
    assert low < mean.min() and mean.max() < high
    no_saturation = predictions["reversal"]["tau"].sel(variant="no_saturation").values
    assert no_saturation.max() > high  # tau = 2G gamma leaves the panel


def test_biaxial_figure_plots_deviator_and_eps_v_against_eps_xx(drawn):
    ensembles, predictions, figures = drawn
    deviator, volume = figures["paths_biaxial"].axes
    ensemble = ensembles["biaxial"]
    expected = (ensemble["sigma_xx"] - ensemble["sigma_yy"]).mean("realization").values
    np.testing.assert_allclose(lines(deviator)["mean"].get_ydata(), expected)
    np.testing.assert_allclose(lines(volume)["mean"].get_xdata(),
                               ensemble["eps_xx"].values)  # the driving coordinate
    full = lines(volume)[VARIANT_LINES["full_phi_S"]["label"]]
    np.testing.assert_allclose(full.get_ydata(),
                               predictions["biaxial"]["eps_v"].sel(variant="full_phi_S"))
