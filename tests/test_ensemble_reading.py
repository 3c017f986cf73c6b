"""Reading and checking ensemble files for the analysis (biaxial.ensemble)."""

import numpy as np
import pytest

from biaxial.ensemble import load_ensemble, strain_path
from biaxial.errors import InputFileError
from biaxial.files import write_netcdf
from synthetic_ensembles import model_ensemble


def test_load_ensemble_accepts_a_gathered_file(tmp_path):
    write_netcdf(model_ensemble("shear", n_realizations=2), tmp_path / "shear.nc")
    dataset = load_ensemble(tmp_path / "shear.nc", "shear")
    assert dataset.sizes["realization"] == 2


@pytest.mark.parametrize(("change", "message"), [
    (lambda ds: ds.assign(tau=ds["tau"].where(ds["tau"] < 5.0)), "'tau' has non-finite"),
    (lambda ds: ds.assign(sigma_v=ds["sigma_v_mean"]), "'sigma_v' has dimensions"),
    (lambda ds: ds.drop_vars("seed"), "'seed'"),
    (lambda ds: ds.drop_vars("anisotropy"), "lacks anisotropy"),
    (lambda ds: ds.reset_coords("gamma"), "'gamma' must be a coordinate"),
])
def test_load_ensemble_names_what_is_wrong(tmp_path, change, message):
    path = tmp_path / "shear.nc"
    write_netcdf(change(model_ensemble("shear", n_realizations=2)), path)
    with pytest.raises(InputFileError, match=message):
        load_ensemble(path, "shear")


def test_load_ensemble_refuses_a_missing_file(tmp_path):
    with pytest.raises(InputFileError, match="does not exist"):
        load_ensemble(tmp_path / "nothing.nc", "isotropic")


def test_strain_path_uses_the_coordinate_and_the_mean_of_the_other_strain():
    dataset = model_ensemble("shear", n_realizations=3)
    dataset["eps_v"] = dataset["eps_v"] + np.array([[1e-4], [2e-4], [3e-4]])
    eps_v, gamma = strain_path(dataset)
    np.testing.assert_array_equal(gamma, dataset["gamma"].values)
    np.testing.assert_allclose(eps_v, 2e-4)
