"""Fits (biaxial.fit, biaxial.fit.record, biaxial fit) on synthetic ensembles from the model."""

import csv
import json
import math
from dataclasses import replace

import numpy as np
import pytest

from biaxial.errors import FitError
from biaxial.fit.estimators import (
    PARAMETERS,
    FitSettings,
    Realizations,
    anisotropy_evolution,
    bulk_modulus,
    estimate,
    fit_ensembles,
    identify,
    initial_shear_slope,
    stress_ratio_plateau,
)
from biaxial.fit.record import read_fit
from biaxial.model.equations import anisotropy_monotonic, integrate
from cli_runner import run_cli
from synthetic_ensembles import (
    NO_PLATEAU,
    TRUE_PARAMETERS,
    half_cosine,
    model_ensemble,
    write_pair,
)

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
    assert set(record) == {"n_realizations", "S0", "settings", "parameters", "window_dependence",
                           "missing_seeds"}
    assert record["missing_seeds"] == {"isotropic": {}, "shear": {}}  # every realization ran
    assert set(record["parameters"]) == set(PARAMETERS)
    assert record["settings"]["shear_window"] == 0.003
    assert record["settings"]["bulk_window_eps_v"] == pytest.approx([0.0, 0.005])
    assert record["settings"]["inputs"] == {"isotropic": "iso.nc", "shear": "shear.nc"}
    for entry in record["parameters"].values():
        assert set(entry) == {"value", "ci_low", "ci_high", "spread", "unit", "method", "reason"}
        assert entry["ci_low"] is None  # NaN written as null
        assert entry["reason"] is None and entry["value"] is not None
    assert read_fit(out)["parameters"]["B"]["value"] == record["parameters"]["B"]["value"]
    header = (out.with_suffix(".csv")).read_text().splitlines()[0]
    assert header == "parameter,value,ci_low,ci_high,spread,unit,method,reason"


def no_plateau_pair(n_realizations=4):
    return (model_ensemble("isotropic", n_realizations=n_realizations, seed=1),
            model_ensemble("shear", parameters=NO_PLATEAU, n_realizations=n_realizations, seed=2))


def test_no_plateau_leaves_s_max_unidentified_and_fits_the_others():
    record = fit_ensembles(*no_plateau_pair(), replace(FAST, n_bootstrap=20))
    s_max = record["parameters"]["s_max"]
    assert math.isnan(s_max["value"]) and math.isnan(s_max["ci_low"])
    assert math.isnan(s_max["ci_high"]) and math.isnan(s_max["spread"])
    assert s_max["reason"].startswith("s_max: no plateau of tau/sigma_v")
    fitted = {name: entry for name, entry in record["parameters"].items() if name != "s_max"}
    for name, entry in fitted.items():
        assert entry["reason"] is None, name
        assert entry["ci_low"] <= entry["value"] <= entry["ci_high"], name
    assert fitted["B"]["value"] == pytest.approx(NO_PLATEAU.B, rel=1e-3)
    assert fitted["G"]["value"] == pytest.approx(NO_PLATEAU.G, rel=0.15)
    assert fitted["beta_A"]["value"] == pytest.approx(NO_PLATEAU.beta_A, rel=0.02)
    # the bootstrap does not test the plateau, but an unidentified s_max gets no interval note
    assert not any(note.startswith("s_max") for note in record["settings"]["notes"])


def test_unidentified_bulk_modulus_takes_the_anisotropy_moduli_with_it():
    data = Realizations(model_ensemble("isotropic", n_realizations=2),
                        model_ensemble("shear", n_realizations=2, seed=1))
    values, reasons, causes = identify(data.everything(), replace(FAST, bulk_window=(0.495, 0.5)))
    assert set(reasons) == {"B", "A0", "A_max"}
    assert reasons["B"] == causes[0] and reasons["B"].startswith("B: only")
    assert "B is unidentified" in reasons["A_max"] and reasons["B"] in reasons["A_max"]
    assert math.isnan(values["A_max"]) and math.isfinite(values["A_max_over_2B"])


def test_fit_identifying_nothing_is_a_fit_error():
    isotropic, shear = no_plateau_pair(2)
    nothing = replace(FAST, bulk_window=(0.495, 0.5), shear_window=1e-6, anisotropy_end=0.01)
    with pytest.raises(FitError, match="^no model parameter can be identified: B: only"):
        fit_ensembles(isotropic, shear, nothing)


def test_fit_command_writes_unidentified_parameters_and_warns(tmp_path, capsys, monkeypatch):
    iso, shear = write_pair(tmp_path, n_realizations=3, shear_parameters=NO_PLATEAU)
    out = tmp_path / "fit.json"
    code = run_cli(monkeypatch, ["fit", "--isotropic", str(iso), "--shear", str(shear),
                                 "--out", str(out), "--n-bootstrap", "10"])
    assert code == 0
    captured = capsys.readouterr()
    warnings = captured.err.strip().splitlines()
    assert len(warnings) == 1
    assert warnings[0].startswith("biaxial fit: warning: s_max unidentified: no plateau")
    assert "s_max = unidentified" in captured.out
    entry = json.loads(out.read_text())["parameters"]["s_max"]
    assert entry["value"] is None and entry["ci_low"] is None and entry["spread"] is None
    assert entry["reason"].startswith("s_max: no plateau")
    with out.with_suffix(".csv").open() as handle:
        rows = {row["parameter"]: row for row in csv.DictReader(handle)}
    assert [rows["s_max"][key] for key in ("value", "ci_low", "ci_high", "spread")] == [""] * 4
    assert rows["s_max"]["reason"] == entry["reason"]
    assert rows["B"]["reason"] == "" and float(rows["B"]["value"]) > 0
    assert read_fit(out)["parameters"]["s_max"]["reason"] == entry["reason"]
    assert math.isfinite(read_fit(out)["parameters"]["B"]["value"])


def test_fit_command_fails_when_nothing_is_identified(tmp_path, capsys, monkeypatch):
    iso, shear = write_pair(tmp_path, n_realizations=2, strain=0.004)
    out = tmp_path / "fit.json"
    code = run_cli(monkeypatch, ["fit", "--isotropic", str(iso), "--shear", str(shear),
                                 "--out", str(out), "--bulk-window", "0.495", "0.5",
                                 "--shear-window", "1e-6"])
    assert code == FitError.exit_code
    err = capsys.readouterr().err
    assert "no model parameter can be identified" in err and "s_max" in err
    assert len(err.strip().splitlines()) == 1
    assert not out.exists() and not out.with_suffix(".csv").exists()


@pytest.mark.parametrize(("options", "message"), [
    (["--n-bootstrap", "0"], "'n_bootstrap' (--n-bootstrap) must be >= 1"),
    (["--bulk-window", "0.5", "0.2"], "LOW < HIGH"),
    (["--plateau-fraction", "0.5", "--plateau-end", "0.4"], "plateau_fraction"),
    (["--anisotropy-end", "1.5"], "'anisotropy_end' (--anisotropy-end) must be <= 1"),
    (["--shear-window", "0"], "must be > 0"),
])
def test_fit_command_refuses_an_option_out_of_range(tmp_path, capsys, monkeypatch, options,
                                                    message):
    out = tmp_path / "fit.json"
    code = run_cli(monkeypatch, ["fit", "--isotropic", "i.nc", "--shear", "s.nc",
                                 "--out", str(out), *options])
    assert code == 2
    assert message in capsys.readouterr().err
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


def test_read_fit_refuses_a_parameter_without_value_or_reason(tmp_path):
    isotropic, shear = no_plateau_pair(2)
    record = fit_ensembles(isotropic, shear, replace(FAST, n_bootstrap=5))
    path = tmp_path / "fit.json"
    from biaxial.fit.record import write_fit

    write_fit(record, path)
    assert math.isnan(read_fit(path)["parameters"]["s_max"]["value"])
    broken = json.loads(path.read_text())
    broken["parameters"]["s_max"]["reason"] = None
    path.write_text(json.dumps(broken))
    with pytest.raises(Exception, match="parameter 's_max' has neither a value nor a reason"):
        read_fit(path)
    broken["parameters"]["s_max"]["value"] = "0.08"
    path.write_text(json.dumps(broken))
    with pytest.raises(Exception, match=r"s_max.value is not a number"):
        read_fit(path)


def test_read_fit_names_a_missing_parameter(tmp_path):
    path = tmp_path / "fit.json"
    path.write_text(json.dumps({"n_realizations": 1, "S0": 1.0, "settings": {},
                                "parameters": {}, "window_dependence": []}))
    with pytest.raises(Exception, match="parameter 'B'"):
        read_fit(path)
