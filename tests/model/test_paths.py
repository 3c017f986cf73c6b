"""The model on reversal, cyclic and biaxial paths (biaxial.model.paths, biaxial paths) against
synthetic ensembles made from a known variant plus noise."""

import math

import numpy as np
import pytest
from matplotlib.image import imread

from biaxial.errors import InputFileError
from biaxial.files import write_netcdf
from biaxial.fit.record import write_fit
from biaxial.model.paths import (
    PATH_QUANTITIES,
    VARIANT_NAMES,
    error_rows,
    least_model,
    phi_verdict,
    predict_path,
)
from cli_runner import run_cli
from path_ensembles import path_ensemble, variant_parameters
from synthetic_ensembles import TRUE_PARAMETERS, fit_record, model_ensemble, unidentify

PATHS = ("reversal", "cyclic", "biaxial")


@pytest.mark.parametrize("protocol", PATHS)
@pytest.mark.parametrize("generating", VARIANT_NAMES)
def test_least_model_is_the_generating_variant(protocol, generating):
    ensemble = path_ensemble(protocol, variant_parameters(generating), n_realizations=16, seed=3)
    rows = error_rows(ensemble, predict_path(fit_record(), ensemble))
    (least,) = least_model(rows)
    assert least["least_model"] == generating
    assert least["max_rms_over_std"] < 1.0
    simpler = VARIANT_NAMES[:VARIANT_NAMES.index(generating)]
    assert all(max(r["rms_over_std"] for r in rows if r["variant"] == name) > 1.0
               for name in simpler)


@pytest.mark.parametrize("protocol", PATHS)
@pytest.mark.parametrize("phi", ["1", "S"])
def test_phi_verdict_picks_the_generating_phi_on_a_large_ensemble(protocol, phi):
    ensemble = path_ensemble(protocol, variant_parameters(f"full_phi_{phi}"), n_realizations=64,
                             seed=5)
    rows = phi_verdict(ensemble, predict_path(fit_record(), ensemble), n_bootstrap=200, seed=0)
    overall = next(row for row in rows if row["quantity"] == "all")
    assert overall["verdict"] == f"Phi = {phi}"
    assert overall["ci_low"] <= overall["difference"] <= overall["ci_high"]
    assert [row["quantity"] for row in rows] == [*PATH_QUANTITIES[protocol], "all"]


def test_phi_verdict_is_undecided_when_phi_1_and_phi_S_coincide():
    """Starting saturated (A0 = A_max) under monotonic biaxial loading, eq. 20 gives dA = 0
    for either Phi: both predictions are the same, so is every resampled difference."""
    A_max = TRUE_PARAMETERS.A_max
    ensemble = path_ensemble("biaxial", n_realizations=32, A0=A_max, seed=2)
    prediction = predict_path(fit_record(A0=A_max), ensemble)
    rows = phi_verdict(ensemble, prediction, n_bootstrap=100, seed=0)
    for row in rows:
        assert row["verdict"] == "undecided"
        assert row["difference"] == row["ci_low"] == row["ci_high"] == 0.0
        assert row["note"] == "Phi = 1 and Phi = S predict the same on this path"


def test_errors_are_in_p0_and_in_the_rms_ensemble_std():
    ensemble = path_ensemble("reversal", variant_parameters("full_phi_1"), n_realizations=2,
                             stress_noise=0.0, anisotropy_noise=0.0)
    n_samples = ensemble.sizes["sample"]
    bump = 0.5 * np.sin(np.linspace(0.0, np.pi, n_samples))  # zero at sample 0
    split = np.array([[0.2], [-0.2]])  # std (ddof = 1) 0.2 sqrt(2) at every sample
    ensemble["tau"] = ensemble["tau"] + bump + split
    rows = error_rows(ensemble, predict_path(fit_record(), ensemble))
    row = next(r for r in rows if (r["variant"], r["quantity"]) == ("full_phi_1", "tau"))
    expected = 0.5 * math.sqrt(np.mean(np.sin(np.linspace(0.0, np.pi, n_samples)) ** 2))
    assert row["rms_error"] == pytest.approx(expected, rel=1e-6)
    assert row["rms_over_p0"] == pytest.approx(expected / 100.0, rel=1e-6)
    assert row["rms_over_std"] == pytest.approx(expected / (0.2 * math.sqrt(2.0)), rel=1e-6)
    sigma = next(r for r in rows if (r["variant"], r["quantity"]) == ("full_phi_1", "sigma_v"))
    assert sigma["rms_error"] < 1e-9


def test_one_realization_has_no_scatter_to_compare_with():
    ensemble = path_ensemble("cyclic", n_realizations=1)
    prediction = predict_path(fit_record(), ensemble)
    (least,) = least_model(error_rows(ensemble, prediction))
    assert least["least_model"] == "" and "one realization" in least["note"]
    verdicts = phi_verdict(ensemble, prediction, n_bootstrap=200, seed=0)
    assert all(row["verdict"] == "undecided" and math.isnan(row["ci_low"]) for row in verdicts)


@pytest.mark.parametrize("ratio", [None, 0.8])
def test_biaxial_prediction_holds_sigma_yy_at_the_target_along_the_mean_eps_xx(ratio):
    """The target is biaxial.stress_ratio p0 (p0 in a file without the ratio)."""
    ensemble = path_ensemble("biaxial", n_realizations=4)
    ensemble.attrs.pop("biaxial.stress_ratio", None)
    if ratio is not None:
        ensemble.attrs["biaxial.stress_ratio"] = ratio
    prediction = predict_path(fit_record(), ensemble)
    held = ensemble.attrs["p0"] * (1.0 if ratio is None else ratio)
    np.testing.assert_allclose(prediction["sigma_yy"].values, held, rtol=1e-12)
    np.testing.assert_allclose(prediction["eps_xx"].values[0],
                               ensemble["eps_xx"].values)  # the driving coordinate
    assert list(prediction["variant"].values) == list(VARIANT_NAMES)


@pytest.fixture(scope="module")
def path_files(tmp_path_factory):
    directory = tmp_path_factory.mktemp("paths")
    files = []
    for protocol in PATHS:
        files.append(directory / f"ensemble_{protocol}.nc")
        write_netcdf(path_ensemble(protocol, variant_parameters("full_phi_S"), n_realizations=6,
                                   n_samples=121), files[-1])
    write_fit(fit_record(), directory / "fit.json")
    return directory, files


def test_paths_command_writes_tables_and_figures(path_files, tmp_path, capsys, monkeypatch):
    directory, files = path_files
    argv = ["paths", "--fit", str(directory / "fit.json"), "--outdir", str(tmp_path / "out"),
            "--n-bootstrap", "20", "--dpi", "50"]
    for path in files:
        argv += ["--ensemble", str(path)]
    assert run_cli(monkeypatch, argv) == 0
    out = capsys.readouterr().out.strip().splitlines()
    assert len(out) == 1 and out[0].startswith("biaxial paths: 12 files")
    errors = (tmp_path / "out" / "paths_error.csv").read_text().splitlines()
    assert errors[0] == ("path,variant,quantity,unit,rms_error,rms_over_p0,rms_over_std,"
                         "n_realizations")
    assert len(errors) == 1 + 5 * (3 + 3 + 2)
    least = (tmp_path / "out" / "least_model.csv").read_text().splitlines()
    assert [line.split(",")[0] for line in least[1:]] == list(PATHS)
    verdict = (tmp_path / "out" / "phi_verdict.csv").read_text().splitlines()
    assert len(verdict) == 1 + 4 + 4 + 3
    for name in ("paths_error", "least_model", "phi_verdict"):
        assert (tmp_path / "out" / f"{name}.md").read_text().count("\n|") > 2
    for protocol in PATHS:
        assert imread(tmp_path / "out" / "figures" / f"paths_{protocol}.png").shape[1] > 100
        assert (tmp_path / "out" / "figures" / f"paths_{protocol}.pdf").stat().st_size > 0


@pytest.mark.parametrize("case", ["shear ensemble", "same protocol twice", "no bootstrap"])
def test_paths_command_refuses_bad_input_with_one_line(case, path_files, tmp_path, capsys,
                                                       monkeypatch):
    directory, files = path_files
    record = fit_record()
    ensembles = [files[0]]
    options = []
    if case == "shear ensemble":
        write_netcdf(model_ensemble("shear", n_realizations=2), tmp_path / "shear.nc")
        ensembles.append(tmp_path / "shear.nc")
        expected = "holds protocol 'shear', one the model is fitted to"
    elif case == "same protocol twice":
        ensembles.append(files[0])
        expected = "hold the same protocol 'reversal'"
    else:
        options = ["--n-bootstrap", "0"]
        expected = "--n-bootstrap must be >= 1, got 0"
    write_fit(record, tmp_path / "fit.json")
    argv = ["paths", "--fit", str(tmp_path / "fit.json"), "--outdir", str(tmp_path / "out"),
            *options]
    for path in ensembles:
        argv += ["--ensemble", str(path)]
    assert run_cli(monkeypatch, argv) == InputFileError.exit_code
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and expected in err[0], err
    assert not (tmp_path / "out").exists()


def test_an_unidentified_fit_gives_the_ensembles_alone_and_says_why(path_files, tmp_path, capsys,
                                                                   monkeypatch):
    """As `biaxial predict`: one point's unfittable parameter stops nothing else."""
    directory, files = path_files
    record = fit_record()
    unidentify(record, "s_max")
    write_fit(record, tmp_path / "fit.json")
    argv = ["paths", "--fit", str(tmp_path / "fit.json"), "--outdir", str(tmp_path / "out"),
            "--dpi", "50"]
    for path in files:
        argv += ["--ensemble", str(path)]
    assert run_cli(monkeypatch, argv) == 0
    err = capsys.readouterr().err.strip().splitlines()
    assert err == ["biaxial paths: warning: not predicted: the model needs s_max "
                   "(unidentified: no plateau of tau/sigma_v)"]
    assert (tmp_path / "out" / "paths_error.csv").read_text().splitlines()[1:] == []
    assert "no prediction: the model needs s_max" in (tmp_path / "out" / "paths_error.md").read_text()
    for protocol in PATHS:
        assert imread(tmp_path / "out" / "figures" / f"paths_{protocol}.png").shape[1] > 100
