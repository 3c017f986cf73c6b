"""Paired deviations from a reference, curve errors, statistical spread, Pareto fronts and the
cheapest-setting search, on synthetic ensembles of known parameters and correlation."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from biaxial.accuracy import analysis
from biaxial.accuracy.analysis import (
    cheapest,
    compose,
    fit_constant,
    pareto_front,
    realizations_needed,
    seeds_needed,
    slope,
)
from biaxial.accuracy.plan import QUANTITIES, Z95
from biaxial.fit.settings import FitSettings
from synthetic_ensembles import TRUE_PARAMETERS, model_ensemble

SETTINGS = FitSettings.from_options({})


def ensembles(parameters=TRUE_PARAMETERS, seed=0, name="", **kwargs) -> analysis.Ensembles:
    return analysis.Ensembles(model_ensemble("isotropic", parameters, seed=seed, **kwargs),
                             model_ensemble("shear", parameters, seed=seed + 1, **kwargs), name)


def correlated_pair(rho: float, n: int = 16, stiffer: float = 1.02, noise: float = 1.0,
                    seed: int = 0) -> tuple[analysis.Ensembles, analysis.Ensembles]:
    """Two ensembles on 'shared packings': the reference's noise is common to both, scaled by
    sqrt(rho); the point adds its own noise of the rest of the variance and a 2B larger by
    ``stiffer``. The seed-by-seed correlation of their curves is rho."""
    rng = np.random.default_rng(seed + 100)
    reference, point = {}, {}
    for k, protocol in enumerate(("isotropic", "shear")):
        ds = model_ensemble(protocol, n_realizations=n, stress_noise=noise * math.sqrt(rho),
                            anisotropy_noise=2e-3 * math.sqrt(rho), seed=seed + k)
        other = ds.copy(deep=True)
        for variable, scale in (("sigma_v", noise), ("tau", noise), ("anisotropy", 2e-3)):
            own = scale * math.sqrt(1 - rho) * rng.standard_normal(other[variable].shape)
            factor = stiffer if (variable == "sigma_v" and protocol == "isotropic") else 1.0
            other[variable] = (other[variable] - other[variable].values.mean(0)) + factor * \
                other[variable].values.mean(0) + own
        reference[protocol], point[protocol] = ds, other
    return (analysis.Ensembles(point["isotropic"], point["shear"], "point"),
            analysis.Ensembles(reference["isotropic"], reference["shear"], "reference"))


def test_pairing_on_shared_packings_narrows_the_interval():
    point, reference = correlated_pair(rho=0.95)
    paired = analysis.deviation(point, reference, SETTINGS, 120, 1, paired=True)
    unpaired = analysis.deviation(point, reference, SETTINGS, 120, 1, paired=False)
    assert paired.paired and not unpaired.paired and paired.n_seeds == 16
    for q in ("2B", "s_max", "A_max_over_2B", "beta_A"):
        # width ratio sqrt(1 - rho) = 0.22 expected
        assert paired.width(q) < 0.45 * unpaired.width(q), q
    delta, low, high = paired.deviation["2B"]
    assert delta == pytest.approx(0.02, abs=2e-3) and low > 0 and low <= delta <= high
    # uncorrelated ensembles gain nothing from pairing
    point, reference = correlated_pair(rho=0.0, seed=5)
    paired = analysis.deviation(point, reference, SETTINGS, 120, 1, paired=True)
    unpaired = analysis.deviation(point, reference, SETTINGS, 120, 1, paired=False)
    assert paired.width("s_max") == pytest.approx(unpaired.width("s_max"), rel=0.35)


def test_a_point_against_itself_has_zero_deviation_and_width():
    reference = ensembles(name="ref")
    result = analysis.deviation(reference, reference, SETTINGS, n_bootstrap=20, seed=1)
    for q in QUANTITIES:
        assert result.deviation[q] == (0.0, 0.0, 0.0)  # the same seeds drawn for both


def test_pairing_uses_the_shared_seeds_only():
    reference = ensembles(n_realizations=8, seeds=list(range(1, 9)), name="ref")
    point = ensembles(n_realizations=5, seeds=[1, 2, 3, 4, 5], seed=3, name="p")
    result = analysis.deviation(point, reference, SETTINGS, 20, 1)
    assert result.paired and result.n_seeds == 5
    same = analysis.deviation(reference.subset([1, 2, 3, 4, 5]), reference, SETTINGS, 20, 1)
    assert same.deviation["2B"] == (0.0, 0.0, 0.0)


def test_a_stiffer_point_deviates_in_2B_only():
    reference = ensembles()
    stiffer = ensembles(dataclasses.replace(TRUE_PARAMETERS, B=1.05 * TRUE_PARAMETERS.B), seed=10)
    result = analysis.deviation(stiffer, reference, SETTINGS, n_bootstrap=40, seed=1)
    assert result.cause == ""
    delta, low, high = result.deviation["2B"]
    assert delta == pytest.approx(0.05, abs=0.005)
    assert low > 0.0 and low <= delta <= high
    for q in ("2G_S0", "s_max"):
        assert abs(result.deviation[q][0]) < 0.02


def test_short_shear_ramp_is_reported_as_a_failed_fit_with_its_cause():
    reference = ensembles()
    short = ensembles(strain=0.02, seed=20)  # beta_A * gamma_max = 1.4 < 3
    short = analysis.Ensembles(reference.isotropic, short.shear)
    result = analysis.deviation(short, reference, SETTINGS, n_bootstrap=5, seed=1)
    assert "beta_A" in result.cause and "too short" in result.cause
    for q in ("beta_A", "A_max_over_2B"):
        assert all(math.isnan(x) for x in result.deviation[q])
    assert result.deviation["2B"] == (0.0, 0.0, 0.0)  # the isotropic ramp is the reference's


def test_relative_spread_shrinks_as_one_over_sqrt_realizations():
    small = ensembles(n_realizations=4, stress_noise=2.0, anisotropy_noise=2e-3, seed=3)
    large = ensembles(n_realizations=36, stress_noise=2.0, anisotropy_noise=2e-3, seed=3)
    a = analysis.relative_spread(small, SETTINGS, 200, 4)
    b = analysis.relative_spread(large, SETTINGS, 200, 4)
    for q in ("2B", "2G_S0"):
        assert a[q] / b[q] == pytest.approx(3.0, rel=0.35)


def test_curve_errors_see_an_offset_of_the_shear_stress():
    reference = ensembles(stress_noise=0.0)
    shear = reference.shear.copy(deep=True)
    shear["tau"] = shear["tau"] + 1.0  # N/m, p0 = 100 N/m
    rows = analysis.curve_errors(analysis.Ensembles(reference.isotropic, shear), reference)
    found = {(r["protocol"], r["quantity"]): r for r in rows}
    assert found[("shear", "tau")]["rms_over_p0"] == pytest.approx(0.01, rel=1e-9)
    assert found[("shear", "sigma_v")]["rms_over_p0"] == pytest.approx(0.0, abs=1e-12)


def test_pareto_front():
    cost = np.array([1.0, 2.0, 3.0, 4.0, 2.5, np.nan])
    error = np.array([0.5, 0.2, 0.3, 0.1, 0.2, 0.01])
    assert pareto_front(cost, error).tolist() == [True, True, False, True, False, False]


def test_statistical_constant_and_exponent():
    sizes = np.array([100.0, 400.0, 1600.0])
    assert fit_constant(sizes, 3.0 / np.sqrt(sizes)) == pytest.approx(3.0)
    assert slope(sizes, 3.0 / np.sqrt(sizes)) == pytest.approx(-0.5)
    assert math.isnan(fit_constant(sizes, [np.nan] * 3))


def test_z95_is_the_normal_two_sided_95_percent_quantile():
    from scipy.stats import norm

    assert Z95 == pytest.approx(norm.ppf(0.975), abs=5e-7)  # to its 7 digits


def test_composed_errors_add_with_half_widths_in_quadrature():
    delta, low, high = compose((0.03, 0.0, 0.06), (0.01, -0.03, 0.05))
    assert delta == pytest.approx(0.04)
    assert delta - low == pytest.approx(0.05) and high - delta == pytest.approx(0.05)


def test_seeds_needed_scale_with_the_squared_width():
    assert seeds_needed(10, 0.04, 0.02) == 40
    assert seeds_needed(10, 0.01, 0.02) == 3
    assert math.isnan(seeds_needed(10, math.nan, 0.02))


def _total(point, q, upper, cost, method="dynamic", n_particles=1000):
    return {"point": point, "quantity": q, "upper": upper, "cost_s": cost, "method": method,
            "n_particles": n_particles, "I_shear": 1e-3, "I_isotropic": 1e-3,
            "strain_step": math.nan, "force_tol": math.nan, "dt_fraction": 0.02}


def test_cheapest_setting_per_target_counts_the_realizations_it_needs():
    targets = dict.fromkeys(QUANTITIES, 0.05)
    constants = dict.fromkeys(QUANTITIES, 1.0)  # 1.96/sqrt(1000 n) <= 0.05 - u
    totals = [_total("paper", q, 0.001, 10.0) for q in QUANTITIES]
    totals += [_total("fast", q, 0.04, 1.0) for q in QUANTITIES]      # little room: many seeds
    totals += [_total("wrong", q, 0.2, 0.1) for q in QUANTITIES]      # never meets it
    assert realizations_needed(0.04, 0.05, 1.0, 1000) == 39
    assert realizations_needed(0.001, 0.05, 1.0, 1000) == 2
    rows = cheapest(totals, constants, targets, "paper", 100)
    assert len(rows) == len(QUANTITIES) + 1
    best = rows[-1]
    assert best["point"] == "paper" and best["seeds"] == 2  # 20 CPU s against fast's 39
    assert best["speed_up"] == pytest.approx(1000.0 / 20.0)
    strict = cheapest(totals, constants, dict.fromkeys(QUANTITIES, 1e-4), "paper", 100)
    assert strict[-1]["point"] == "none of the tested"


def test_the_linear_response_of_the_same_point_competes_for_2b_and_2g_only():
    targets = dict.fromkeys(QUANTITIES, 0.05)
    constants = dict.fromkeys(QUANTITIES, 1.0)
    totals = [_total("paper", q, 0.01, 10.0) for q in QUANTITIES]
    # the paper's packings' linear response: cheaper and as close, but no critical state
    totals += [{**_total("paper", q, 0.01 if q in ("2B", "2G_S0") else math.nan, 1.0,
                         method=analysis.LINEAR_RESPONSE), "c": 1.0} for q in QUANTITIES]
    rows = {r["target"]: r for r in cheapest(totals, constants, targets, "paper", 100)}
    for label in ("2B", "2G·S0"):
        assert rows[label]["method"] == analysis.LINEAR_RESPONSE
        assert rows[label]["cpu_s"] == realizations_needed(0.01, 0.05, 1.0, 1000) * 1.0
    for label in ("s_max", "A_max/2B", "beta_A", "all"):
        assert rows[label]["method"] == "dynamic"
    assert rows["all"]["paper_cpu_s"] == 1000.0  # the paper's ramps, not its linear response
    # a row's own constant counts: a noisier linear response needs more packings
    noisy = [{**r, "c": 3.0} if r["method"] == analysis.LINEAR_RESPONSE else r for r in totals]
    found = {r["target"]: r for r in cheapest(noisy, constants, targets, "paper", 100)}
    assert found["2B"]["seeds"] == realizations_needed(0.01, 0.05, 3.0, 1000)


def _moduli(B, G, seeds):
    import xarray as xr

    return xr.Dataset({"B": ("realization", np.asarray(B, dtype=float)),
                       "G": ("realization", np.asarray(G, dtype=float))},
                      coords={"seed": ("realization", np.asarray(seeds))})


def test_the_linear_response_gives_2b_and_2g_of_the_mean_packing_and_nothing_critical():
    rng = np.random.default_rng(3)
    B, G = 4800 + 80 * rng.standard_normal(12), 640 + 100 * rng.standard_normal(12)
    response = analysis.LinearResponse(_moduli(B, G, range(1, 13)), "lr")
    values = response.fit(SETTINGS)
    assert values["2B"] == pytest.approx(2 * B.mean()) and values["2G_S0"] == pytest.approx(2 * G.mean())
    assert all(math.isnan(values[q]) for q in ("s_max", "A_max_over_2B", "beta_A"))
    itself = analysis.deviation(response, response, SETTINGS, 40, 1)
    assert itself.deviation["2B"] == (0.0, 0.0, 0.0) and itself.paired
    # a response stiffer by 2 % on the same packings: exactly 2 % in every resample
    stiffer = analysis.LinearResponse(_moduli(1.02 * B, G, range(1, 13)), "stiffer")
    found = analysis.deviation(stiffer, response, SETTINGS, 40, 1)
    assert found.deviation["2B"] == pytest.approx((0.02, 0.02, 0.02))
    assert found.deviation["2G_S0"] == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    assert math.isnan(found.deviation["s_max"][0])
    # the bootstrap's interval of the mean against the spread of the packings
    spread = analysis.relative_spread(response, SETTINGS, 400, 2)
    assert spread["2G_S0"] == pytest.approx(G.std(ddof=1) / math.sqrt(12) / G.mean(), rel=0.2)


def test_the_linear_response_draws_the_seeds_the_fits_bootstrap_draws(monkeypatch):
    """Paired with a fitted ensemble of the same seeds, every resample holds the same seeds."""
    from biaxial.fit import estimators

    drawn = []

    class Recorder:
        n_isotropic = n_shear = 7
        paired = True

        def mean(self, iso_rows, shear_rows):
            drawn.append(np.array(iso_rows))
            return None

    monkeypatch.setattr(estimators, "_collect", lambda curve_sets, settings: curve_sets)
    estimators.bootstrap(Recorder(), dataclasses.replace(SETTINGS, n_bootstrap=25,
                                                         bootstrap_seed=9))
    ours = analysis.resampled_rows(7, 25, 9)
    assert len(drawn) == len(ours) == 25
    for theirs, mine in zip(drawn, ours, strict=True):
        np.testing.assert_array_equal(theirs, mine)


def test_the_papers_error_is_its_ramps_not_its_packings_linear_response():
    def row(how, delta):
        return {"point": "paper", "quantity": "2B", "reference": "qs", "method": how,
                "fitted": 1.0 + delta, "reference_value": 1.0, "deviation": delta,
                "ci_low": delta - 0.001, "ci_high": delta + 0.001, "resolved": True,
                "seeds_needed": 2}

    deviations = [row(analysis.LINEAR_RESPONSE, -0.009), row("dynamic", 0.005)]
    (found,) = analysis.paper_error(deviations, "paper", "qs", dict.fromkeys(QUANTITIES, 0.01))
    assert found["deviation"] == 0.005 and found["within_target"] is True


def test_a_quasi_static_setting_sheared_further_defines_its_knobs_quantities():
    def entry(loading, strain, group="g", fit=None):
        return {"parameters": {"loading": loading, "shear.strain": strain},
                "packing_group": group, "fit": fit or {}}

    entries = {"qs": entry("quasistatic", 0.1), "qs_far": entry("quasistatic", 0.3),
               "qs_windows": entry("quasistatic", 0.1, fit={"plateau_end": 0.9}),
               "qs_elsewhere": entry("quasistatic", 0.3, group="other"),
               "qs_step": entry("quasistatic", 0.1), "ramp_far": entry("dynamic", 0.3)}
    ramps = analysis.RAMPS

    def defines(ref, point):
        return analysis.defines_quantities(entries, "qs", (ref, ramps), (point, ramps))

    assert defines("qs_far", "ramp_far") and defines("qs_windows", "ramp_far")
    assert not defines("qs", "ramp_far")            # the study's own reference
    assert not defines("qs_step", "ramp_far")       # another step, the same quantities
    assert not defines("ramp_far", "ramp_far")      # a dynamic reference defines nothing
    assert not defines("qs_elsewhere", "ramp_far")  # not on the point's packings
    assert not analysis.defines_quantities(entries, "qs", ("qs_far", analysis.LINEAR_RESPONSE),
                                           ("ramp_far", ramps))


def test_the_reference_is_bounded_only_by_settings_paired_against_it():
    def row(point, upper):
        return {"point": point, "method": "quasistatic", "quantity": "s_max", "upper": upper,
                "target": 0.05, "how": ""}

    # "far" defines its knob's quantities: it is paired against itself, and bounds nothing
    paired_with = {("qs", "quasistatic"): "qs", ("half_step", "quasistatic"): "qs",
                   ("far", "quasistatic"): "far"}
    totals = [row("qs", 0.0), row("half_step", 0.03), row("far", 0.0)]
    analysis._bound_references(totals, {"qs", "far"}, paired_with)
    assert totals[0]["upper"] == 0.03 and totals[0]["meets_target"]
    assert math.isnan(totals[2]["upper"]) and not totals[2]["meets_target"]
    alone = [row("qs", 0.0), row("far", 0.0)]
    analysis._bound_references(alone, {"qs"}, paired_with)
    assert math.isnan(alone[0]["upper"]) and not alone[0]["meets_target"]


def test_a_setting_is_priced_by_its_own_spread_where_enough_realizations_measure_it():
    enough = analysis.OWN_SPREAD_REALIZATIONS
    assert analysis.statistical_constant({"n_realizations": enough, "c": 1.7}, 3.3) == 1.7
    assert analysis.statistical_constant({"n_realizations": enough - 1, "c": 1.7}, 3.3) == 3.3
    assert analysis.statistical_constant({"n_realizations": 40, "c": math.nan}, 3.3) == 3.3
    assert analysis.statistical_constant(None, 3.3) == 3.3


def test_a_method_is_pooled_apart_from_the_others_and_from_its_small_sets():
    enough = analysis.OWN_SPREAD_REALIZATIONS

    def row(how: str, n: int, c: float) -> dict:
        size = n * 1000
        return {"method": how, "quantity": QUANTITIES[0], "n_realizations": n, "size": size,
                "relative_spread": c / math.sqrt(size)}

    statistics = [row("dynamic", 24, 2.0), row("dynamic", 24, 8.0),
                  row("quasistatic", 8, 5.0), row("quasistatic", enough, 11.0),
                  row("quasistatic", 36, 11.0), row(analysis.LINEAR_RESPONSE, 40, 1.0),
                  row("slow", 8, 3.0), row("slow", 8, 12.0)]
    pooled = analysis.method_constants(statistics)
    assert set(pooled) == {"dynamic", "quasistatic", "slow"}  # the linear response has its own
    assert pooled["dynamic"][QUANTITIES[0]] == pytest.approx(4.0)  # geometric mean of 2 and 8
    # the 8-realization set is left out where sets with enough realizations exist ...
    assert pooled["quasistatic"][QUANTITIES[0]] == pytest.approx(11.0)
    # ... and pooled where none has as many
    assert pooled["slow"][QUANTITIES[0]] == pytest.approx(6.0)
    assert math.isnan(pooled["dynamic"][QUANTITIES[1]])  # no rows of that quantity
