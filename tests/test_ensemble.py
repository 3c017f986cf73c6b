"""Stacking runs into ensembles (biaxial.ensemble, `biaxial gather`)."""

import numpy as np
import pytest
import xarray as xr

from biaxial import ensemble
from biaxial.cli import main as cli_main
from biaxial.errors import InputFileError
from runfiles import make_run, write_run


@pytest.fixture
def shear_runs(tmp_path):
    return [write_run(tmp_path / f"seed{s}.nc", s, "shear") for s in (5, 2, 9)]


def test_stack_dims_seeds_and_statistics(shear_runs):
    ens = ensemble.stack(shear_runs)
    assert ens.sizes["realization"] == 3 and ens.sizes["sample"] == 11
    assert ens["seed"].values.tolist() == [2, 5, 9]
    assert ens.attrs["n_realizations"] == 3 and ens.attrs["protocol"] == "shear"
    assert ens.attrs["k"] == 10000.0
    for seed_index, seed in enumerate((2, 5, 9)):
        run = make_run(seed, "shear")
        np.testing.assert_array_equal(ens["tau"].isel(realization=seed_index).values, run["tau"].values)
        assert ens["wall_seconds"].values[seed_index] == run.attrs["wall_seconds"]
    runs = [make_run(s, "shear") for s in (2, 5, 9)]
    for name in runs[0].data_vars:
        stacked = np.stack([r[name].values for r in runs])
        np.testing.assert_allclose(ens[f"{name}_mean"].values, stacked.mean(axis=0), rtol=1e-12)
        np.testing.assert_allclose(ens[f"{name}_std"].values, stacked.std(axis=0, ddof=1), rtol=1e-12)
        assert ens[f"{name}_mean"].attrs["units"] == runs[0][name].attrs["units"]
    np.testing.assert_array_equal(ens["gamma"].values, runs[0]["gamma"].values)
    assert ens["eps_v"].dims == ("realization", "sample")  # the non-driving strain is data


def test_one_realization_has_nan_std(tmp_path):
    ens = ensemble.stack([write_run(tmp_path / "a.nc", 1, "isotropic")])
    assert ens.sizes["realization"] == 1
    assert np.isnan(ens["sigma_v_std"].values).all()
    np.testing.assert_array_equal(ens["sigma_v_mean"].values, ens["sigma_v"].values[0])


def test_gather_command_writes_an_ensemble_xarray_can_open(shear_runs, tmp_path, capsys):
    out = tmp_path / "out" / "ensemble_shear.nc"
    assert cli_main(["gather", "--out", str(out), *map(str, shear_runs)]) == 0
    assert "gathered 3 shear runs" in capsys.readouterr().out
    with xr.open_dataset(out) as ens:
        assert set(ens.dims) == {"realization", "sample"}
        assert ens["sigma_xx_mean"].dims == ("sample",)
    assert [p.name for p in out.parent.iterdir()] == ["ensemble_shear.nc"]  # no temp files left


@pytest.mark.parametrize(("odd_kwargs", "message"), [
    ({"protocol": "isotropic"}, "protocol"),
    ({"overrides": {"k": 5000.0}}, "'k'"),
    ({"n_samples": 12}, "samples"),
    ({"overrides": {"shear.duration": 2.0}}, "shear.duration"),
])
def test_mismatched_run_is_named(tmp_path, odd_kwargs, message):
    good = [write_run(tmp_path / f"seed{s}.nc", s, "shear") for s in (1, 2)]
    kwargs = {"protocol": "shear", **odd_kwargs}
    odd = write_run(tmp_path / "odd.nc", 3, kwargs.pop("protocol"), **kwargs)
    with pytest.raises(InputFileError, match=message) as info:
        ensemble.stack([*good, odd])
    assert "odd.nc" in str(info.value)


def test_duplicate_seed_and_bad_files_are_refused(tmp_path, capsys):
    a = write_run(tmp_path / "a.nc", 1, "shear")
    b = write_run(tmp_path / "b.nc", 1, "shear")
    with pytest.raises(InputFileError, match="same seed 1"):
        ensemble.stack([a, b])
    broken = tmp_path / "broken.nc"
    broken.write_bytes(b"not netcdf")
    out = tmp_path / "ens.nc"
    assert cli_main(["gather", "--out", str(out), str(a), str(broken)]) == 2
    assert "broken.nc" in capsys.readouterr().err
    assert not out.exists()


def test_quasi_static_diagnostics_become_coordinates_per_realization(tmp_path):
    paths = []
    for seed in (7, 3):
        run = make_run(seed, "shear")
        run.attrs.update(median_kinetic_to_elastic=1e-4 * seed, n_force_evaluations=500 * seed)
        paths.append(tmp_path / f"seed{seed}.nc")
        run.to_netcdf(paths[-1])
    out = tmp_path / "ensemble.nc"
    ensemble.gather(paths, out)
    with xr.open_dataset(out) as ens:
        assert ens["seed"].values.tolist() == [3, 7]
        for name, expected in (("peak_inertial_number", [6e-4, 1.4e-3]),
                               ("max_kinetic_to_elastic", [3e-3, 7e-3]),
                               ("median_kinetic_to_elastic", [3e-4, 7e-4]),
                               ("n_force_evaluations", [1500, 3500])):
            assert ens[name].dims == ("realization",) and name in ens.coords
            np.testing.assert_allclose(ens[name].values, expected)
        assert ens["quasi_static_warning"].values.tolist() == ["", "not quasi-static: test"]


def test_an_attribute_that_not_every_run_has_is_left_out(tmp_path):
    with_count = make_run(1, "shear")
    with_count.attrs["n_force_evaluations"] = 10
    with_count.to_netcdf(tmp_path / "a.nc")
    write_run(tmp_path / "b.nc", 2, "shear")
    ens = ensemble.stack([tmp_path / "a.nc", tmp_path / "b.nc"])
    assert "n_force_evaluations" not in ens.variables
    assert "peak_inertial_number" in ens.coords
