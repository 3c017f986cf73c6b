"""Fits pooling both shear directions of each packing (fit option shear_directions 2): the
mirrored shear's sign-flipped curves beside the shear's, a packing's two taken together."""

import importlib.util
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import pytest

from biaxial.errors import FitError, ParameterError
from biaxial.files import write_netcdf
from biaxial.fit.estimators import PARAMETERS, FitSettings, Realizations, fit_ensembles
from biaxial.vocabulary.protocols import MIRRORED_SHEAR
from cli_runner import run_cli
from synthetic_ensembles import model_ensemble

FAST = FitSettings(n_bootstrap=40)
BOTH = replace(FAST, shear_directions=2)
SIGNED = ("gamma", "tau", "anisotropy")  # the variables the mirror image negates


def mirrored(shear):
    """The mirror image of a shear ensemble as the mirrored_shear protocol records it: gamma,
    tau and the anisotropy negated (their per-realization values), the parameters as they are."""
    image = shear.copy(deep=True)
    for name in SIGNED:
        image[name] = -image[name]
    image.attrs["protocol"] = MIRRORED_SHEAR
    return image


def mirrored_ensemble(seed, **options):
    """A mirrored shear ensemble with its own noise: the model sheared to -shear.strain."""
    image = model_ensemble("shear", strain=-0.1, seed=seed, **options)
    image.attrs.update({"protocol": MIRRORED_SHEAR, "shear.strain": 0.1})
    return image


def values(record, field="value"):
    return np.array([record["parameters"][name][field] for name in PARAMETERS])


def test_the_mirror_image_of_the_shear_itself_changes_no_estimate():
    isotropic = model_ensemble("isotropic", n_realizations=6, seed=1)
    shear = model_ensemble("shear", n_realizations=6, seed=2)
    alone = fit_ensembles(isotropic, shear, FAST)
    pooled = fit_ensembles(isotropic, shear, BOTH, mirrored=mirrored(shear))
    assert pooled["n_realizations"] == alone["n_realizations"] == 6
    for field in ("value", "ci_low", "ci_high", "spread"):
        np.testing.assert_allclose(values(pooled, field), values(alone, field), rtol=1e-9)
    assert pooled["settings"]["shear_directions"] == 2
    assert set(pooled["missing_seeds"]) == {"isotropic", "shear", MIRRORED_SHEAR}


def test_independent_mirrored_noise_divides_the_spread_of_a_packing_by_sqrt_2():
    """A packing's spread (the fits of single realizations) with its two directions' noise
    independent: 1/sqrt(2) of one direction's, to the sampling error of 40 spreads (about
    11 %: bounds at about 2.5 of it)."""
    settings = replace(FAST, n_bootstrap=5)
    isotropic = model_ensemble("isotropic", n_realizations=40, seed=1)
    shear = model_ensemble("shear", n_realizations=40, stress_noise=0.2, seed=2)
    image = mirrored_ensemble(3, n_realizations=40, stress_noise=0.2)
    one = fit_ensembles(isotropic, shear, settings)["parameters"]["G"]["spread"]
    two = fit_ensembles(isotropic, shear, replace(settings, shear_directions=2),
                        mirrored=image)["parameters"]["G"]["spread"]
    assert 0.5 < two / one < 0.9


def test_the_pooled_fit_recovers_the_model_within_its_intervals():
    isotropic = model_ensemble("isotropic", n_realizations=12, seed=4)
    record = fit_ensembles(isotropic, model_ensemble("shear", n_realizations=12, seed=5), BOTH,
                           mirrored=mirrored_ensemble(6, n_realizations=12))
    for name, truth in (("G", 597.0), ("s_max", 0.08), ("beta_A", 72.4)):
        entry = record["parameters"][name]
        assert entry["ci_low"] <= truth <= entry["ci_high"], name


def test_a_seed_with_one_direction_only_is_left_out_of_both_and_named():
    isotropic = model_ensemble("isotropic", n_realizations=4, seeds=[1, 2, 3, 4], seed=1)
    shear = model_ensemble("shear", n_realizations=4, seeds=[1, 2, 3, 4], seed=2)
    image = mirrored(shear).isel(realization=[0, 1, 3])  # seed 3's mirrored run failed
    data = Realizations(isotropic, shear, image)
    assert data.unmatched == [3] and data.n_shear == 3 and data.directions == 2
    assert data.tau_shear.shape[0] == 6
    record = fit_ensembles(isotropic, shear, BOTH, mirrored=image)
    assert record["n_realizations"] == 3
    assert any(note.startswith("seeds 3: one of the two shear directions") for note in
               record["settings"]["notes"])


def test_the_option_and_the_mirrored_ensemble_go_together():
    isotropic = model_ensemble("isotropic", n_realizations=3)
    shear = model_ensemble("shear", n_realizations=3, seed=1)
    with pytest.raises(ParameterError, match="shear_directions.*2 needs the mirrored shear"):
        fit_ensembles(isotropic, shear, BOTH)
    with pytest.raises(ParameterError, match="pooled only with the fit option"):
        fit_ensembles(isotropic, shear, FAST, mirrored=mirrored(shear))


@pytest.mark.parametrize("change, message", [
    (lambda image: image.attrs.update({"k": 5000.0}), "other parameters.*'k'"),
    (lambda image: image.update({"gamma": -image["gamma"]}), "not the shear's with the opposite"),
    (lambda image: image.update({"seed": ("realization", image["seed"].values + 10)}),
     "share no seed"),
])
def test_a_mirrored_ensemble_of_other_runs_is_refused(change, message):
    isotropic = model_ensemble("isotropic", n_realizations=3)
    shear = model_ensemble("shear", n_realizations=3, seed=1)
    image = mirrored(shear)
    change(image)
    with pytest.raises(FitError, match=message):
        fit_ensembles(isotropic, shear, BOTH, mirrored=image)


def shear_directions_tool():
    path = Path(__file__).resolve().parents[2] / "tools" / "shear_directions.py"
    spec = importlib.util.spec_from_file_location("shear_directions", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module
    spec.loader.exec_module(module)
    return module


def seed_set_directory(directory, shear, image, monkeypatch):
    """A seed set's ensembles and its pooled fit.json, as the workflow leaves them."""
    directory.mkdir()
    for protocol, dataset in (("isotropic", model_ensemble("isotropic", n_realizations=12)),
                              ("shear", shear), (MIRRORED_SHEAR, image)):
        write_netcdf(dataset, directory / f"ensemble_{protocol}.nc", title=protocol)
    assert run_cli(monkeypatch, [
        "fit", "--isotropic", str(directory / "ensemble_isotropic.nc"), "--shear",
        str(directory / "ensemble_shear.nc"), "--mirrored-shear",
        str(directory / f"ensemble_{MIRRORED_SHEAR}.nc"), "--shear-directions", "2",
        "--n-bootstrap", "40", "--out", str(directory / "fit.json")]) == 0
    return directory


def test_fit_command_pools_the_mirrored_ensemble(tmp_path, capsys, monkeypatch):
    shear = model_ensemble("shear", n_realizations=12, seed=1)
    directory = seed_set_directory(tmp_path / "set", shear, mirrored(shear), monkeypatch)
    record = json.loads((directory / "fit.json").read_text())
    assert record["settings"]["inputs"][MIRRORED_SHEAR] == f"ensemble_{MIRRORED_SHEAR}.nc"
    assert record["settings"]["shear_directions"] == 2
    capsys.readouterr()
    assert run_cli(monkeypatch, [
        "fit", "--isotropic", str(directory / "ensemble_isotropic.nc"), "--shear",
        str(directory / "ensemble_shear.nc"), "--out", str(tmp_path / "fit.json"),
        "--shear-directions", "2"]) != 0
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "--mirrored-shear" in error[0]


def tool_rows(capsys, *directories):
    capsys.readouterr()
    shear_directions_tool().main([str(d) for d in directories])
    lines = capsys.readouterr().out.splitlines()
    return {line.split(" | ")[0].strip("| "): line.split(" | ") for line in lines
            if line.startswith("| ") and not line.startswith(("| quantity", "| ---"))}


def test_the_tool_finds_a_mirror_image_worth_nothing_and_independent_noise_worth_more(
        tmp_path, capsys, monkeypatch):
    shear = model_ensemble("shear", n_realizations=12, stress_noise=0.2, seed=1)
    copy = tool_rows(capsys, seed_set_directory(tmp_path / "copy", shear, mirrored(shear),
                                                monkeypatch))
    assert copy["2G·S0"][5] == "1.00" and copy["2G·S0"][6] == "1.00"  # worth, correlation
    assert copy["2G·S0"][7].startswith("+0 ± 0")
    other = tool_rows(capsys, seed_set_directory(
        tmp_path / "other", shear, mirrored_ensemble(2, n_realizations=12, stress_noise=0.2),
        monkeypatch))
    assert float(other["2G·S0"][5]) > 1.3
    assert set(other) == {"2G·S0", "s_max", "A_max/2B", "beta_A"}
