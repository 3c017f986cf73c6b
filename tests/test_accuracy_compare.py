"""Deviations from a reference with bootstrap intervals, curve errors, statistical spread,
Pareto fronts and the recommendation search, on synthetic ensembles of known parameters."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from biaxial.accuracy import compare
from biaxial.accuracy.pareto import pareto_front
from biaxial.accuracy.recommend import recommend
from biaxial.accuracy.settings import QUANTITIES
from biaxial.accuracy.statistics import fit_constant, slope
from biaxial.errors import ParameterError
from synthetic_ensembles import TRUE_PARAMETERS, model_ensemble

SETTINGS = compare.fit_settings({"n_bootstrap": 10})


def ensembles(parameters=TRUE_PARAMETERS, seed=0, **kwargs) -> compare.Ensembles:
    return compare.Ensembles(model_ensemble("isotropic", parameters, seed=seed, **kwargs),
                             model_ensemble("shear", parameters, seed=seed + 1, **kwargs))


def test_fit_settings_take_the_config_fit_block():
    settings = compare.fit_settings({"bulk_window": [0.0, 0.5], "plateau_tolerance": 0.5})
    assert settings.bulk_window == (0.0, 0.5) and settings.plateau_tolerance == 0.5
    with pytest.raises(ParameterError, match="fit: unknown option 'plateau_width'"):
        compare.fit_settings({"plateau_width": 0.2})


def test_a_stiffer_point_deviates_in_2B_only():
    reference = ensembles()
    stiffer = ensembles(dataclasses.replace(TRUE_PARAMETERS, B=1.05 * TRUE_PARAMETERS.B), seed=10)
    result = compare.deviation(stiffer, reference, SETTINGS, n_bootstrap=40, seed=1)
    assert set(result["status"].values()) == {"ok"} and result["cause"] == ""
    delta, low, high = result["deviation"]["2B"]
    assert delta == pytest.approx(0.05, abs=0.005)
    assert low > 0.0 and low <= delta <= high
    for q in ("2G_S0", "s_max"):
        delta, low, high = result["deviation"][q]
        assert abs(delta) < 0.02


def test_a_point_against_itself_has_zero_deviation():
    reference = ensembles()
    result = compare.deviation(reference, reference, SETTINGS, n_bootstrap=20, seed=1)
    for q in QUANTITIES:
        assert result["deviation"][q] == (0.0, 0.0, 0.0)  # paired resamples: identical fits


def test_short_shear_ramp_is_reported_as_a_failed_fit_with_its_cause():
    reference = ensembles()
    short = ensembles(strain=0.02, seed=20)  # beta_A * gamma_max = 1.4 < 3
    short = compare.Ensembles(reference.isotropic, short.shear)
    result = compare.deviation(short, reference, SETTINGS, n_bootstrap=5, seed=1)
    assert "beta_A" in result["cause"] and "too short" in result["cause"]
    for q in ("beta_A", "A_max_over_2B"):  # no number for what cannot be identified
        assert result["status"][q] == "failed"
        assert all(math.isnan(x) for x in result["deviation"][q])
    assert result["status"]["2B"] == "ok"  # the isotropic ramp is the reference's own
    assert result["deviation"]["2B"] == (0.0, 0.0, 0.0)


def test_statistical_spread_shrinks_as_one_over_sqrt_realizations():
    data = ensembles(n_realizations=16, stress_noise=2.0, anisotropy_noise=2e-3, seed=3)
    small, _ = compare.resampled_spread(data, 2, SETTINGS, n_bootstrap=150, seed=4)
    large, _ = compare.resampled_spread(data, 16, SETTINGS, n_bootstrap=150, seed=4)
    for q in ("2B", "2G_S0"):
        assert small[q] / large[q] == pytest.approx(math.sqrt(8), rel=0.3)


def test_curve_errors_see_an_offset_of_the_shear_stress():
    reference = ensembles(stress_noise=0.0)
    shear = reference.shear.copy(deep=True)
    shear["tau"] = shear["tau"] + 1.0  # N/m, p0 = 100 N/m
    rows = compare.curve_errors(compare.Ensembles(reference.isotropic, shear), reference)
    found = {(r["protocol"], r["quantity"]): r for r in rows}
    assert found[("shear", "tau")]["rms_over_p0"] == pytest.approx(0.01, rel=1e-9)
    assert found[("shear", "tau")]["max_over_p0"] == pytest.approx(0.01, rel=1e-9)
    assert found[("shear", "sigma_v")]["rms_over_p0"] == pytest.approx(0.0, abs=1e-12)
    assert found[("isotropic", "sigma_v")]["statistical_over_p0"] == pytest.approx(0.0, abs=1e-12)


def test_pareto_front():
    cost = np.array([1.0, 2.0, 3.0, 4.0, 2.5, np.nan])
    error = np.array([0.5, 0.2, 0.3, 0.1, 0.2, 0.01])
    assert pareto_front(cost, error).tolist() == [True, True, False, True, False, False]


def test_statistical_constant_and_exponent():
    sizes = np.array([100.0, 400.0, 1600.0])
    assert fit_constant(sizes, 3.0 / np.sqrt(sizes)) == pytest.approx(3.0)
    assert slope(sizes, 3.0 / np.sqrt(sizes)) == pytest.approx(-0.5)
    assert math.isnan(fit_constant(sizes, [np.nan] * 3))


def _option(value, error, changed, point="p"):
    return {"point": point, "value": value, "changed": changed, "prepare_ratio": 1.0,
            "error": None if error is None else dict.fromkeys(QUANTITIES, error)}


def test_recommendation_is_the_cheapest_combination_meeting_the_targets():
    from biaxial import params

    baseline = params.validate({"n_particles": 100})
    knobs = {
        "dt_fraction": [_option(0.1, 0.5, {"dt_fraction": 0.1}),      # too wrong
                        _option(0.04, 0.002, {"dt_fraction": 0.04}),  # cheap enough, accurate
                        _option(0.01, 0.0, {"dt_fraction": 0.01})],   # reference, 4x dearer
        "n_particles": [_option(50, None, {"n_particles": 50}),       # fit failed
                        _option(100, 0.0, {})],
    }
    targets = dict.fromkeys(QUANTITIES, 0.01)
    constants = dict.fromkeys(QUANTITIES, 0.05)  # needs n N >= (0.05 / 0.008)^2 = 39
    best = recommend(knobs, baseline, [1, 2, 5], constants, targets, 100.0, 0.5)
    assert best["met"] and best["choice"] == {"dt_fraction": 0.04, "n_particles": 100}
    assert best["n_realizations"] == 1  # 0.002 + 0.05/sqrt(100) = 0.007 <= 0.01
    assert best["errors"]["2B"] == pytest.approx(0.007)
    strict = recommend(knobs, baseline, [1, 2, 5], constants, dict.fromkeys(QUANTITIES, 1e-4),
                       100.0, 0.5)
    assert not strict["met"] and strict["choice"]["dt_fraction"] == 0.01
    assert strict["n_realizations"] == 5
