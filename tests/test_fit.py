"""Fits (biaxial.fit, biaxial.fitfile, biaxial fit) on synthetic ensembles from the model."""

import json
import math
from dataclasses import replace

import numpy as np
import pytest

from biaxial.errors import FitError
from biaxial.fit import (
    PARAMETERS,
    FitSettings,
    Realizations,
    anisotropy_evolution,
    bulk_modulus,
    estimate,
    fit_ensembles,
    initial_shear_slope,
    stress_ratio_plateau,
)
from biaxial.fitfile import read_fit
from biaxial.model import anisotropy_monotonic, integrate
from cli_runner import run_cli
from synthetic_ensembles import TRUE_PARAMETERS, half_cosine, model_ensemble, write_pair

FAST = FitSettings(n_bootstrap=40)
TRUTH = {
    "B": TRUE_PARAMETERS.B, "G": TRUE_PARAMETERS.G, "s_max": TRUE_PARAMETERS.s_max, "A0": 0.0,
    "A_max": TRUE_PARAMETERS.A_max, "beta_A": TRUE_PARAMETERS.beta_A,
    "A_max_over_2B": TRUE_PARAMETERS.A_max / (2.0 * TRUE_PARAMETERS.B),
}


def shear_curve(parameters=TRUE_PARAMETERS, strain=0.1, n_samples=201):
    gamma = half_cosine(strain, n_samples)
    return gamma, integrate(parameters, np.zeros_like(gamma), gamma, 100.0, 0.0, 0.0)


def test_fit_recovers_known_parameters_within_their_cis():
    """95 % intervals over 4 independent ensembles x 7 parameters: at most 4 of the 28 may
    miss their true value (binomial probability of 5 or more misses: 1.2 %)."""
    misses = []
    for seed in (3, 5, 7, 9):
        isotropic = model_ensemble("isotropic", n_realizations=12, seed=seed)
        shear = model_ensemble("shear", n_realizations=12, seed=seed + 1)
        record = fit_ensembles(isotropic, shear, FAST)
        assert record["n_realizations"] == 12
        for name in PARAMETERS:
            entry = record["parameters"][name]
            assert entry["ci_low"] <= entry["value"] <= entry["ci_high"], name
            assert entry["spread"] > 0.0, name
            if not entry["ci_low"] <= TRUTH[name] <= entry["ci_high"]:
                misses.append((seed, name))
    assert len(misses) <= 4, misses


def test_spread_of_single_realizations_scales_with_the_noise():
    settings = replace(FAST, n_bootstrap=5)
    quiet = fit_ensembles(model_ensemble("isotropic", stress_noise=0.05, seed=1),
                          model_ensemble("shear", seed=2), settings)
    noisy = fit_ensembles(model_ensemble("isotropic", stress_noise=0.2, seed=1),
                          model_ensemble("shear", seed=2), settings)
    ratio = noisy["parameters"]["B"]["spread"] / quiet["parameters"]["B"]["spread"]
    assert ratio == pytest.approx(4.0, rel=1e-6)  # same random numbers, 4x the amplitude


def test_negative_shear_gives_positive_magnitudes():
    isotropic = model_ensemble("isotropic", n_realizations=4, seed=5)
    shear = model_ensemble("shear", n_realizations=4, strain=-0.1, seed=6)
    record = fit_ensembles(isotropic, shear, replace(FAST, n_bootstrap=10))
    values = {name: entry["value"] for name, entry in record["parameters"].items()}
    assert values["s_max"] == pytest.approx(TRUTH["s_max"], rel=1e-3)
    assert values["A_max"] == pytest.approx(TRUTH["A_max"], rel=1e-2)
    assert values["beta_A"] == pytest.approx(TRUTH["beta_A"], rel=2e-2)
    assert values["G"] == pytest.approx(TRUTH["G"], rel=0.1)


def test_single_realization_has_no_interval_and_says_so():
    record = fit_ensembles(model_ensemble("isotropic", n_realizations=1),
                           model_ensemble("shear", n_realizations=1, seed=1), FAST)
    assert record["n_realizations"] == 1
    for entry in record["parameters"].values():
        assert math.isfinite(entry["value"])
        assert math.isnan(entry["ci_low"]) and math.isnan(entry["ci_high"])
        assert math.isnan(entry["spread"])
    assert any("single realization" in note for note in record["settings"]["notes"])


def test_failed_parameter_leaves_the_others_when_not_strict():
    data = Realizations(model_ensemble("isotropic", n_realizations=2),
                        model_ensemble("shear", n_realizations=2, strain=0.004, seed=1))
    curves = data.everything()
    with pytest.raises(FitError, match="^s_max: no plateau.*; beta_A: beta_A"):
        estimate(curves, FAST)  # one message naming every parameter that failed
    tolerant = estimate(curves, FAST, strict=False)
    assert math.isnan(tolerant["s_max"]) and math.isnan(tolerant["beta_A"])
    assert tolerant["B"] == pytest.approx(TRUTH["B"], rel=1e-3)
    assert tolerant["G"] == pytest.approx(TRUTH["G"], rel=0.1)


def test_plateau_check_off_returns_the_mean_the_check_would_refuse():
    gamma, curve = shear_curve(strain=0.004)
    level = stress_ratio_plateau(gamma, curve["tau"].values, curve["sigma_v"].values, 0.3, 0.8,
                                 0.1, check=False)
    ratio = curve["tau"].values / curve["sigma_v"].values
    in_range = (gamma >= 0.5 * 0.004) & (gamma <= 0.8 * 0.004)
    assert level == pytest.approx(np.mean(ratio[in_range]))


def test_bulk_modulus_is_half_the_slope():
    eps_v = half_cosine(0.01, 101)
    assert bulk_modulus(eps_v, 100.0 + 8000.0 * eps_v, (0.0, 1.0)) == pytest.approx(4000.0)
    # only the window counts: a kink outside it does not change the slope
    kinked = np.where(eps_v < 0.005, 100.0 + 8000.0 * eps_v, 140.0 + 2000.0 * (eps_v - 0.005))
    assert bulk_modulus(eps_v, kinked, (0.0, 0.45)) == pytest.approx(4000.0)


def test_quadratic_initial_slope_removes_the_curvature_bias_of_a_line():
    gamma, curve = shear_curve()
    tau = curve["tau"].values
    two_g = 2.0 * TRUE_PARAMETERS.G
    quadratic = initial_shear_slope(gamma, tau, 2e-3, degree=2)
    line = initial_shear_slope(gamma, tau, 2e-3, degree=1)
    assert quadratic == pytest.approx(two_g, rel=0.01)
    assert line < 0.95 * two_g  # the bias the quadratic removes


def test_too_few_points_in_the_shear_window_is_a_fit_error():
    gamma, curve = shear_curve()
    with pytest.raises(FitError, match=r"^G: only \d+ samples"):
        initial_shear_slope(gamma, curve["tau"].values, 1e-5)


def test_stress_ratio_plateau_recovers_s_max():
    gamma, curve = shear_curve()
    s_max = stress_ratio_plateau(gamma, curve["tau"].values, curve["sigma_v"].values, 0.3, 0.8,
                                 0.1)
    # the model approaches s_max monotonically: the range mean lies between its start and s_max
    ratio = curve["tau"].values / curve["sigma_v"].values
    at_start = ratio[np.argmax(gamma >= 0.05)]
    assert at_start < s_max < TRUE_PARAMETERS.s_max
    assert TRUE_PARAMETERS.s_max - at_start < 1e-3 * TRUE_PARAMETERS.s_max


def test_plateau_not_reached_is_a_fit_error():
    gamma, curve = shear_curve(strain=0.004)
    with pytest.raises(FitError, match="^s_max: no plateau"):
        stress_ratio_plateau(gamma, curve["tau"].values, curve["sigma_v"].values, 0.3, 0.8, 0.1)


def test_anisotropy_fit_recovers_eq21():
    gamma = half_cosine(0.1, 201)
    anisotropy = anisotropy_monotonic(gamma, 0.002, 0.026, 72.4)
    a0, a_max, beta = anisotropy_evolution(gamma, anisotropy)
    assert (a0, a_max, beta) == pytest.approx((0.002, 0.026, 72.4), rel=1e-6)


def test_short_ramp_leaves_beta_unidentified():
    gamma = half_cosine(0.02, 201)  # beta_A * gamma_max = 1.4
    anisotropy = anisotropy_monotonic(gamma, 0.0, 0.026, 72.4)
    with pytest.raises(FitError, match="^beta_A: beta_A"):
        anisotropy_evolution(gamma, anisotropy)


def test_reversing_path_cannot_be_fitted_with_eq21():
    gamma = np.concatenate([np.linspace(0.0, 0.1, 50), np.linspace(0.1, 0.05, 20)[1:]])
    with pytest.raises(FitError, match="monotonic"):
        anisotropy_evolution(gamma, np.zeros_like(gamma))


def test_anisotropy_against_the_shear_direction_is_a_fit_error():
    gamma = half_cosine(0.1, 201)
    with pytest.raises(FitError, match="^A_max"):
        anisotropy_evolution(gamma, anisotropy_monotonic(gamma, 0.0, -0.026, 72.4))


def test_realizations_are_paired_by_seed():
    isotropic = model_ensemble("isotropic", n_realizations=3, seeds=[7, 8, 9])
    shear = model_ensemble("shear", n_realizations=3, seeds=[9, 7, 8], seed=1)
    data = Realizations(isotropic, shear)
    assert data.paired
    np.testing.assert_array_equal(data.tau_shear[0], shear["tau"].values[1])  # seed 7 first
    other = model_ensemble("shear", n_realizations=3, seeds=[1, 2, 3], seed=1)
    assert not Realizations(isotropic, other).paired


def test_window_dependence_includes_the_default_windows():
    record = fit_ensembles(model_ensemble("isotropic", n_realizations=3),
                           model_ensemble("shear", n_realizations=3, seed=1),
                           replace(FAST, n_bootstrap=5))
    rows = record["window_dependence"]
    default_g = [r for r in rows if r["parameter"] == "G" and r["method"].startswith("quadratic")
                 and r["window"] == [0.0, FAST.shear_window]]
    assert default_g[0]["value"] == pytest.approx(record["parameters"]["G"]["value"])
    assert {r["parameter"] for r in rows} == {"B", "G", "s_max", "A_max_over_2B", "beta_A"}
    default_beta = [r for r in rows if r["parameter"] == "beta_A"
                    and r["window"][1] == pytest.approx(FAST.anisotropy_end * 0.1)]
    assert default_beta[0]["value"] == pytest.approx(record["parameters"]["beta_A"]["value"])


def test_fit_command_writes_json_and_csv(tmp_path, capsys, monkeypatch):
    iso, shear = write_pair(tmp_path, n_realizations=1)
    out = tmp_path / "point" / "fit.json"
    code = run_cli(monkeypatch, ["fit", "--isotropic", str(iso), "--shear", str(shear),
                                 "--out", str(out), "--n-bootstrap", "5",
                                 "--shear-window", "0.003", "--bulk-window", "0", "0.5"])
    assert code == 0
    assert "biaxial fit:" in capsys.readouterr().out
    record = json.loads(out.read_text())
    assert set(record) == {"n_realizations", "S0", "settings", "parameters", "window_dependence"}
    assert set(record["parameters"]) == set(PARAMETERS)
    assert record["settings"]["shear_window"] == 0.003
    assert record["settings"]["bulk_window_eps_v"] == pytest.approx([0.0, 0.005])
    assert record["settings"]["inputs"] == {"isotropic": "iso.nc", "shear": "shear.nc"}
    for entry in record["parameters"].values():
        assert set(entry) == {"value", "ci_low", "ci_high", "spread", "unit", "method"}
        assert entry["ci_low"] is None  # NaN written as null
    assert read_fit(out)["parameters"]["B"]["value"] == record["parameters"]["B"]["value"]
    header = (out.with_suffix(".csv")).read_text().splitlines()[0]
    assert header == "parameter,value,ci_low,ci_high,spread,unit,method"


def test_fit_command_reports_a_fit_error(tmp_path, capsys, monkeypatch):
    iso, shear = write_pair(tmp_path, n_realizations=2, strain=0.004)
    out = tmp_path / "fit.json"
    code = run_cli(monkeypatch, ["fit", "--isotropic", str(iso), "--shear", str(shear), "--out", str(out)])
    assert code == FitError.exit_code
    assert "s_max" in capsys.readouterr().err
    assert not out.exists()


def test_fit_command_refuses_a_swapped_or_incomplete_file(tmp_path, capsys, monkeypatch):
    iso, shear = write_pair(tmp_path, n_realizations=2)
    out = tmp_path / "fit.json"
    assert run_cli(monkeypatch, ["fit", "--isotropic", str(shear), "--shear", str(shear), "--out", str(out)]) == 2
    assert "protocol 'shear'" in capsys.readouterr().err
    incomplete = model_ensemble("shear", n_realizations=2).drop_vars("anisotropy")
    incomplete.to_netcdf(tmp_path / "bad.nc")
    assert run_cli(monkeypatch, ["fit", "--isotropic", str(iso), "--shear", str(tmp_path / "bad.nc"),
                     "--out", str(out)]) == 2
    assert "anisotropy" in capsys.readouterr().err
    assert not out.exists()


def test_read_fit_names_a_missing_parameter(tmp_path):
    path = tmp_path / "fit.json"
    path.write_text(json.dumps({"n_realizations": 1, "S0": 1.0, "settings": {},
                                "parameters": {}, "window_dependence": []}))
    with pytest.raises(Exception, match="parameter 'B'"):
        read_fit(path)
