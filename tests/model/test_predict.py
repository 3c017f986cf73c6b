"""Predictions (biaxial.model.predict, biaxial predict) against ensembles made from the model."""

import math

import numpy as np
import pytest
import xarray as xr

from biaxial.errors import InputFileError
from biaxial.files import open_netcdf, write_netcdf
from biaxial.fit.record import read_fit, write_fit
from biaxial.model.predict import error_table, predict
from cli_runner import run_cli
from synthetic_ensembles import fit_record, model_ensemble, unidentify


def noise_free(n_realizations=2):
    return {"isotropic": model_ensemble("isotropic", n_realizations=n_realizations,
                                        stress_noise=0.0, anisotropy_noise=0.0),
            "shear": model_ensemble("shear", n_realizations=n_realizations, stress_noise=0.0,
                                    anisotropy_noise=0.0)}


def test_phi_1_prediction_reproduces_the_generating_model():
    ensembles = noise_free()
    prediction = predict(fit_record(), ensembles)
    for protocol in ("isotropic", "shear"):
        for quantity in ("sigma_v", "tau", "A"):
            predicted = prediction[f"{protocol}_{quantity}"].sel(phi="1").values
            measured = ensembles[protocol][quantity].mean("realization").values
            np.testing.assert_allclose(predicted, measured, rtol=1e-9, atol=1e-9)
    for row in error_table(prediction, ensembles):
        if row["phi"] == "1":
            assert row["rms_deviation"] < 1e-8
            assert math.isnan(row["rms_over_std"])  # the ensemble std is zero


def test_phi_S_differs_only_under_shear():
    prediction = predict(fit_record(), noise_free())
    xr.testing.assert_allclose(prediction["isotropic_sigma_v"].sel(phi="1", drop=True),
                               prediction["isotropic_sigma_v"].sel(phi="S", drop=True))
    a_one = prediction["shear_A"].sel(phi="1").values
    a_s = prediction["shear_A"].sel(phi="S").values
    assert np.all(a_s[1:] < a_one[1:])


def test_prediction_starts_from_the_measured_stresses():
    ensembles = noise_free()
    ensembles["shear"]["sigma_v"] += 7.0  # every realization, every sample
    prediction = predict(fit_record(), ensembles)
    assert prediction["shear_sigma_v"].values[:, 0] == pytest.approx([107.0, 107.0])


def test_error_table_normalises_by_ensemble_std_and_p0():
    ensembles = noise_free()
    shear = ensembles["shear"]
    n_samples = shear.sizes["sample"]
    bump = 0.5 * np.sin(np.linspace(0.0, np.pi, n_samples))  # zero at sample 0
    split = xr.DataArray([0.2, -0.2], dims="realization")
    shear["tau"] = shear["tau"] + xr.DataArray(bump, dims="sample") + split
    prediction = predict(fit_record(), ensembles)
    row = next(r for r in error_table(prediction, ensembles)
               if (r["protocol"], r["phi"], r["quantity"]) == ("shear", "1", "tau"))
    expected_rms = 0.5 * math.sqrt(np.mean(np.sin(np.linspace(0.0, np.pi, n_samples)) ** 2))
    assert row["rms_deviation"] == pytest.approx(expected_rms, rel=1e-6)
    assert row["rms_over_std"] == pytest.approx(expected_rms / 0.2, rel=1e-6)
    assert row["rms_over_p0"] == pytest.approx(expected_rms / 100.0, rel=1e-6)


def test_single_realization_has_no_std_ratio():
    ensembles = {"isotropic": model_ensemble("isotropic", n_realizations=1),
                 "shear": model_ensemble("shear", n_realizations=1)}
    rows = error_table(predict(fit_record(), ensembles), ensembles)
    assert all(math.isnan(r["rms_over_std"]) and r["rms_deviation"] > 0 for r in rows)


def test_predict_command_writes_predictions_and_error_tables(tmp_path, capsys, monkeypatch):
    ensembles = noise_free()
    paths = {p: tmp_path / f"{p}.nc" for p in ensembles}
    for protocol, dataset in ensembles.items():
        write_netcdf(dataset, paths[protocol])
    write_fit(fit_record(), tmp_path / "fit.json")
    out = tmp_path / "point" / "predict.nc"
    code = run_cli(monkeypatch, ["predict", "--fit", str(tmp_path / "fit.json"),
                                 "--isotropic", str(paths["isotropic"]),
                                 "--shear", str(paths["shear"]), "--out", str(out)])
    assert code == 0
    assert "biaxial predict:" in capsys.readouterr().out
    expected = predict(read_fit(tmp_path / "fit.json"), ensembles)
    written = open_netcdf(out, "prediction")  # the phi labels back as the coordinate
    xr.testing.assert_allclose(written.reset_coords(drop=True), expected.reset_coords(drop=True))
    header = (out.parent / "predict_errors.csv").read_text().splitlines()[0]
    assert header == "protocol,phi,quantity,rms_deviation,rms_over_std,rms_over_p0,note"
    assert (out.parent / "predict_errors.md").read_text().count("\n| shear |") == 4


def test_predict_command_refuses_a_broken_fit_file(tmp_path, capsys, monkeypatch):
    (tmp_path / "fit.json").write_text("{not json")
    code = run_cli(monkeypatch, ["predict", "--fit", str(tmp_path / "fit.json"), "--isotropic",
                                 "i.nc", "--shear", "s.nc", "--out", str(tmp_path / "p.nc")])
    assert code == InputFileError.exit_code
    assert "fit.json" in capsys.readouterr().err
    assert not (tmp_path / "p.nc").exists()


def test_unidentified_model_parameter_gives_no_prediction_and_says_why():
    ensembles = noise_free()
    prediction = predict(unidentify(fit_record(), "s_max"), ensembles)
    assert prediction.attrs["missing_parameters"] == "s_max"
    for protocol in ("isotropic", "shear"):
        assert np.isnan(prediction[f"{protocol}_tau"].values).all()
        assert prediction[f"{protocol}_tau"].attrs["units"] == "N/m"
        assert prediction.attrs[f"{protocol}_not_predicted"] == (
            "the model needs s_max (unidentified: no plateau of tau/sigma_v)")
    rows = error_table(prediction, ensembles)
    assert all(math.isnan(r["rms_deviation"]) and "needs s_max" in r["note"] for r in rows)


def test_a_parameter_the_model_does_not_use_may_be_unidentified():
    ensembles = noise_free()
    full = predict(fit_record(), ensembles)
    partial = predict(unidentify(fit_record(), "A_max_over_2B"), ensembles)
    assert "missing_parameters" not in partial.attrs
    np.testing.assert_array_equal(partial["shear_tau"].values, full["shear_tau"].values)


def test_predict_command_warns_about_a_missing_parameter(tmp_path, capsys, monkeypatch):
    ensembles = noise_free()
    for protocol, dataset in ensembles.items():
        write_netcdf(dataset, tmp_path / f"{protocol}.nc")
    write_fit(unidentify(fit_record(), "beta_A", "A_max"), tmp_path / "fit.json")
    out = tmp_path / "predict.nc"
    code = run_cli(monkeypatch, ["predict", "--fit", str(tmp_path / "fit.json"),
                                 "--isotropic", str(tmp_path / "isotropic.nc"),
                                 "--shear", str(tmp_path / "shear.nc"), "--out", str(out)])
    assert code == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("biaxial predict: warning: not predicted: the "
                                               "model needs A_max (unidentified: ")
    assert "; beta_A (unidentified: no plateau" in err[0]
    with xr.open_dataset(out) as written:
        assert written.attrs["missing_parameters"] == "A_max, beta_A"
    assert "needs A_max" in (tmp_path / "predict_errors.md").read_text()
