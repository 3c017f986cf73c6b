"""Stacking runs into ensembles (biaxial.ensemble, `biaxial gather`)."""

import numpy as np
import pytest
import xarray as xr

from biaxial import ensemble
from biaxial.cli import main as cli_main
from biaxial.errors import InputFileError
from runfiles import make_run, write_moduli_run, write_run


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


def test_moduli_files_stack_on_realization_with_scalar_mean_and_std(tmp_path, capsys):
    seeds = (4, 1, 7)
    paths = [write_moduli_run(tmp_path / f"seed{s}.nc", s) for s in seeds]
    out = tmp_path / "ensemble_moduli.nc"
    assert cli_main(["gather", "--out", str(out), *map(str, paths)]) == 0
    assert "gathered 3 moduli runs (3 files)" in capsys.readouterr().out
    ens = ensemble.load_moduli(out, ["B", "G", "anisotropy"])
    assert ens["seed"].values.tolist() == [1, 4, 7] and "sample" not in ens.dims
    runs = [xr.open_dataset(tmp_path / f"seed{s}.nc") for s in (1, 4, 7)]
    for name in runs[0].data_vars:
        direct = np.array([float(run[name]) for run in runs])
        assert ens[name].dims == ("realization",), name
        np.testing.assert_allclose(ens[name].values, direct, rtol=1e-12)
        assert ens[f"{name}_mean"].dims == () and ens[f"{name}_std"].dims == ()
        assert float(ens[f"{name}_mean"]) == pytest.approx(np.mean(direct), rel=1e-12)
        assert float(ens[f"{name}_std"]) == pytest.approx(np.std(direct, ddof=1), rel=1e-12)
        assert ens[f"{name}_mean"].attrs["units"] == runs[0][name].attrs["units"]
    np.testing.assert_array_equal(ens["n_steps"].values, [101, 104, 107])


def test_a_failed_moduli_seed_is_left_out_and_named(tmp_path):
    from biaxial.failures import Failure, write_record
    from biaxial.params import validate

    paths = [write_moduli_run(tmp_path / f"seed{s}.nc", s) for s in (1, 3)]
    failed = tmp_path / "seed2.nc"
    write_record(failed, Failure("moduli", 2, 3, "the packing is unjammed"), validate({}), "moduli")
    ens = ensemble.stack([paths[0], failed, paths[1]], max_failed_fraction=0.5)
    assert ens["seed"].values.tolist() == [1, 3] and list(ens.attrs["missing_seeds"]) == [2]
    assert "unjammed" in ens.attrs["missing_causes"]


def test_moduli_files_do_not_mix_with_runs_or_sample_dimensions(tmp_path):
    moduli = write_moduli_run(tmp_path / "moduli.nc", 1)
    shear = write_run(tmp_path / "shear.nc", 2, "shear")
    with pytest.raises(InputFileError, match="protocol"):
        ensemble.stack([moduli, shear])
    odd = make_run(3, "shear")
    odd.attrs["protocol"] = "moduli"
    odd.to_netcdf(tmp_path / "odd.nc")
    with pytest.raises(InputFileError, match="odd.nc.*scalars only"):
        ensemble.stack([moduli, tmp_path / "odd.nc"])
    ensemble.gather([shear], tmp_path / "ensemble_shear.nc")
    with pytest.raises(InputFileError, match="ensemble_shear.nc.*not 'moduli'"):
        ensemble.load_moduli(tmp_path / "ensemble_shear.nc", ["B"])
