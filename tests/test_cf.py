"""Every netCDF file the project writes (packing, run, ensemble, moduli ensemble, prediction) passes the CF 1.8
checker (compliance-checker, ``--test=cf:1.8``) without errors or warnings, and still reads
back with its dotted parameter names."""

from __future__ import annotations

import io
import json
import warnings
from contextlib import redirect_stderr, redirect_stdout
from pathlib import Path

import numpy as np
import pytest
import xarray as xr
from compliance_checker.runner import CheckSuite, ComplianceChecker

from biaxial import cli
from biaxial.files import open_netcdf

SMALL = ["--set", "n_particles=40", "--set", "n_samples=11", "--set", "isotropic.duration=0.02",
         "--set", "shear.duration=0.02", "--set", "shear.strain=0.02"]
SEEDS = (1, 2)


def biaxial(*args) -> None:
    assert cli.main([str(a) for a in args]) == 0, args


@pytest.fixture(scope="module")
def written(tmp_path_factory) -> dict[str, Path]:
    """A packing, a run of each protocol, both ensembles, the moduli ensemble and a
    prediction, each written by its `biaxial` command."""
    folder = tmp_path_factory.mktemp("cf")
    files: dict[str, Path] = {}
    for seed in SEEDS:
        packing = folder / f"packing{seed}.nc"
        biaxial("prepare", "--seed", seed, *SMALL, "--out", packing)
        for protocol in ("isotropic", "shear"):
            biaxial("run", "--protocol", protocol, "--packing", packing, *SMALL,
                    "--out", folder / f"{protocol}{seed}.nc")
        biaxial("moduli", "--packing", packing, *SMALL, "--out", folder / f"moduli{seed}.nc")
    for protocol in ("isotropic", "shear", "moduli"):
        biaxial("gather", "--out", folder / f"ensemble_{protocol}.nc",
                *(folder / f"{protocol}{seed}.nc" for seed in SEEDS))
    ensembles = ["--isotropic", folder / "ensemble_isotropic.nc",
                 "--shear", folder / "ensemble_shear.nc"]
    with redirect_stderr(io.StringIO()):  # the tiny ensembles leave parameters unidentified
        biaxial("fit", *ensembles, "--out", folder / "fit.json")
        biaxial("predict", "--fit", folder / "fit.json", *ensembles, "--out", folder / "predict.nc")
    files.update(packing=folder / "packing1.nc", run_isotropic=folder / "isotropic1.nc",
                 run_shear=folder / "shear1.nc", ensemble=folder / "ensemble_shear.nc",
                 moduli_ensemble=folder / "ensemble_moduli.nc", prediction=folder / "predict.nc")
    return files


def cf_findings(path: Path, tmp_path: Path) -> list[str]:
    """Every finding of the CF 1.8 checker on ``path`` (errors, warnings, information) and any
    exception the checker met, as '<priority>: <section>: <message>'."""
    report = tmp_path / f"{path.stem}.json"
    err = io.StringIO()
    with redirect_stdout(io.StringIO()), redirect_stderr(err), warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the checker's deprecation notes of other checkers
        CheckSuite.load_all_available_checkers()
        ComplianceChecker.run_checker(str(path), ["cf:1.8"], 0, "normal",
                                      output_filename=str(report), output_format="json")
    result = json.loads(report.read_text())["cf:1.8"]
    findings = [f"{priority}: {item['name']}: {message}"
                for priority in ("high_priorities", "medium_priorities", "low_priorities")
                for item in result[priority] for message in item["msgs"]]
    if "exceptions occurred" in err.getvalue():
        findings.append(f"checker exception: {err.getvalue().strip()}")
    return findings


@pytest.mark.parametrize("kind", ["packing", "run_isotropic", "run_shear", "ensemble",
                                  "moduli_ensemble", "prediction"])
def test_every_written_file_passes_the_cf_checker(written, kind, tmp_path):
    assert cf_findings(written[kind], tmp_path) == []


@pytest.mark.parametrize("kind", ["packing", "run_shear", "ensemble", "moduli_ensemble", "prediction"])
def test_global_attributes_and_integer_types(written, kind):
    with xr.open_dataset(written[kind]) as ds:
        assert ds.attrs["Conventions"] == "CF-1.8"
        for name in ("title", "history", "source"):
            assert isinstance(ds.attrs[name], str) and ds.attrs[name], name
        assert ds.attrs["source"].startswith("biaxial ")
        assert not [name for name in ds.attrs if "." in name]
        parameters = json.loads(ds.attrs["parameters"])
        if kind != "prediction":
            assert parameters["shear.duration"] == 0.02 and parameters["n_particles"] == 40
            assert ds.attrs["n_particles"] == 40  # undotted parameters stay plain attributes
        for name, variable in ds.variables.items():
            assert variable.dtype not in (np.int64, np.uint64), name
        for name, value in ds.attrs.items():
            assert not isinstance(value, np.int64), name


def test_integer_variables_and_counts_are_32_bit(written):
    with xr.open_dataset(written["ensemble"]) as ens:
        assert ens.seed.dtype == np.int32 and list(ens.seed.values) == list(SEEDS)
        assert ens.n_steps.dtype == np.int32
    with xr.open_dataset(written["run_shear"]) as run:
        assert isinstance(run.attrs["seed"], np.int32) and isinstance(run.attrs["n_steps"], np.int32)


def test_the_package_reads_the_dotted_names_back(written):
    run = open_netcdf(written["run_shear"], "run")
    assert run.attrs["shear.duration"] == 0.02 and run.attrs["prepare.method"] == "walls"
    assert "parameters" not in run.attrs
    prediction = open_netcdf(written["prediction"], "prediction")
    assert list(prediction.phi.values) == ["1", "S"]
    assert prediction.shear_tau.sel(phi="S").dims == ("shear_sample",)


def test_the_checker_finds_what_plain_xarray_writes(written, tmp_path):
    """A run written without the CF encoding (dotted attribute names, no Conventions, title or
    history) fails the check: the test above can fail."""
    plain = tmp_path / "plain.nc"
    with xr.open_dataset(written["run_shear"]) as ds:
        run = ds.load()
    run.attrs = open_netcdf(written["run_shear"], "run").attrs
    for name in ("Conventions", "title", "history"):
        del run.attrs[name]
    run.to_netcdf(plain)
    findings = cf_findings(plain, tmp_path)
    assert any("shear.duration should begin with a letter" in f for f in findings), findings
    assert any("Conventions" in f for f in findings) and any("history" in f for f in findings)
