"""The linear-response entries of a fit (``biaxial fit --moduli``): means over the packings
with bootstrap intervals, in fit.json, fit.csv and on reading back."""

import csv
import json
import math

import numpy as np
import pytest
import xarray as xr
from scipy import stats

from biaxial import ensemble
from biaxial.errors import InputFileError
from biaxial.fit.estimators import LINEAR_RESPONSE, FitSettings, fit_ensembles, linear_response
from biaxial.fit.record import entries, read_fit, write_fit
from cli_runner import run_cli
from runfiles import write_moduli_run
from synthetic_ensembles import model_ensemble, write_pair


def moduli_ensemble(n_realizations: int, seed: int = 0) -> xr.Dataset:
    """Moduli of ``n_realizations`` packings, normal around the paper's values."""
    rng = np.random.default_rng(seed)
    centres = {"B": (4800.0, 50.0), "G": (660.0, 110.0), "A": (10.0, 80.0),
               "anisotropy": (0.001, 0.008)}
    data = {name: ("realization", rng.normal(mean, sd, n_realizations))
            for name, (mean, sd) in centres.items()}
    return xr.Dataset(data, coords={"seed": ("realization", np.arange(1, n_realizations + 1))},
                      attrs={"protocol": "moduli", "missing_seeds": [], "missing_causes": "{}"})


def test_entries_are_means_with_the_bootstrap_interval_of_the_mean():
    moduli = moduli_ensemble(400)
    settings = FitSettings(n_bootstrap=2000)
    block = linear_response(moduli, settings)
    assert block["n_realizations"] == 400 and block["method"] == "linear_response"
    for name, (variable, unit) in LINEAR_RESPONSE.items():
        values = moduli[variable].values
        entry = block["parameters"][name]
        assert entry["unit"] == unit and entry["method"] == "linear_response"
        assert entry["value"] == pytest.approx(np.mean(values), rel=1e-12)
        assert entry["spread"] == pytest.approx(np.std(values, ddof=1), rel=1e-12)
        # scipy's own percentile bootstrap of the mean: the same interval up to the Monte
        # Carlo error of 2000 resamples (about 3 % of its half-width)
        reference = stats.bootstrap((values,), np.mean, n_resamples=2000, method="percentile",
                                    confidence_level=0.95, random_state=1).confidence_interval
        half = 0.5 * (reference.high - reference.low)
        assert entry["ci_low"] == pytest.approx(reference.low, abs=0.15 * half), name
        assert entry["ci_high"] == pytest.approx(reference.high, abs=0.15 * half), name
        assert half == pytest.approx(1.96 * np.std(values, ddof=1) / math.sqrt(400), rel=0.15)


def test_one_packing_has_a_value_without_interval_or_spread():
    block = linear_response(moduli_ensemble(1), FitSettings(n_bootstrap=10))
    entry = block["parameters"]["B"]
    assert math.isfinite(entry["value"])
    assert math.isnan(entry["ci_low"]) and math.isnan(entry["spread"])
    assert "single realization" in block["notes"][0]


def test_fit_record_carries_the_block_and_reads_back(tmp_path):
    moduli = moduli_ensemble(6)
    moduli.attrs.update(missing_seeds=[7], missing_causes=json.dumps(
        {"7": {"stage": "moduli", "exit_code": 3, "message": "unjammed"}}))
    settings = FitSettings(n_bootstrap=20)
    record = fit_ensembles(model_ensemble("isotropic", seed=1), model_ensemble("shear", seed=2),
                           settings, moduli)
    assert record["missing_seeds"]["moduli"] == {"7": {"stage": "moduli", "exit_code": 3,
                                                       "message": "unjammed"}}
    assert "linear_response" not in fit_ensembles(model_ensemble("isotropic", seed=1),
                                                  model_ensemble("shear", seed=2), settings)
    out = tmp_path / "fit.json"
    write_fit(record, out)
    again = read_fit(out)
    assert again["linear_response"]["parameters"]["G"]["value"] == pytest.approx(
        float(moduli["G"].mean()), rel=1e-12)
    named = entries(again)
    assert list(named)[-len(LINEAR_RESPONSE):] == [f"{name}_linear_response" for name in LINEAR_RESPONSE]
    assert named["B"] is again["parameters"]["B"]  # the dynamic B keeps its name
    with out.with_suffix(".csv").open() as handle:
        rows = {row["parameter"]: row for row in csv.DictReader(handle)}
    assert rows["B_linear_response"]["method"] == "linear_response"
    assert float(rows["B_linear_response"]["value"]) == pytest.approx(float(moduli["B"].mean()))
    broken = json.loads(out.read_text())
    del broken["linear_response"]["parameters"]["A0"]
    out.write_text(json.dumps(broken))
    with pytest.raises(InputFileError, match="'A0_linear_response' is missing"):
        read_fit(out)


def test_fit_command_with_a_moduli_ensemble(tmp_path, capsys, monkeypatch):
    iso, shear = write_pair(tmp_path)
    paths = [write_moduli_run(tmp_path / f"moduli{s}.nc", s) for s in (1, 2, 3)]
    moduli = ensemble.gather(paths, tmp_path / "ensemble_moduli.nc")
    out = tmp_path / "fit.json"
    assert run_cli(monkeypatch, ["fit", "--isotropic", str(iso), "--shear", str(shear),
                                 "--moduli", str(tmp_path / "ensemble_moduli.nc"), "--n-bootstrap",
                                 "20", "--out", str(out)]) == 0
    assert "linear response (3 packings): 2B = " in capsys.readouterr().out
    record = read_fit(out)
    assert record["settings"]["inputs"]["moduli"] == "ensemble_moduli.nc"
    assert record["linear_response"]["parameters"]["B"]["value"] == pytest.approx(
        float(moduli["B_mean"]), rel=1e-12)
    # an ensemble of another protocol is refused in one line, before any fit is written
    out.unlink()
    assert run_cli(monkeypatch, ["fit", "--isotropic", str(iso), "--shear", str(shear),
                                 "--moduli", str(shear), "--out", str(out)]) == 2
    error = capsys.readouterr().err.strip()
    assert "\n" not in error and "shear.nc" in error and not out.exists()
