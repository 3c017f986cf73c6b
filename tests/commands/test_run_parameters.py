"""`biaxial run` takes the preparation parameters from its packing (params.inherited_parameters;
no simulation here)."""

import pytest

from biaxial import params
from biaxial.errors import ParameterError
from biaxial.files import read_packing_file, write_netcdf
from cli_runner import run_cli
from engine_settings import random_start
from filesystems import READ_ONLY, mounted_tmpfs


def run_parameters(packing, config, overrides):
    """The parameters `biaxial run` takes from the packing file and its options."""
    return params.inherited_parameters(read_packing_file(packing).attrs, config, overrides, packing)


@pytest.fixture
def packing(tmp_path):
    """A packing file as `biaxial prepare` writes it, prepared with 200 discs and k = 5000 (its
    discs the preparation's random start, which does not overlap)."""
    from biaxial.dem.state import packing_dataset

    prepared = params.validate({"n_particles": 200, "k": 5000.0, "shear.duration": 3.0})
    state = random_start(prepared, 0)
    path = tmp_path / "packing.nc"
    write_netcdf(packing_dataset(state, {**prepared, "seed": 4, "pressure": 100.0}), path)
    return path


def test_preparation_parameters_come_from_the_packing_and_protocol_settings_from_the_options(
        packing, tmp_path):
    p = run_parameters(packing, None, ["shear.strain=0.05"])
    assert p["n_particles"] == 200 and p["k"] == 5000.0
    assert p["shear.strain"] == 0.05
    # protocol settings the packing happens to record are not imposed on the run
    assert p["shear.duration"] == params.defaults()["shear.duration"]
    config = tmp_path / "point.yaml"
    config.write_text("n_particles: 200\nk: 5000\nshear.duration: 0.5\n")  # a full-set style file
    assert run_parameters(packing, str(config), [])["shear.duration"] == 0.5


def test_a_contradicting_preparation_parameter_names_the_key_and_both_values(packing, tmp_path):
    with pytest.raises(ParameterError, match=r"^parameter 'k' = 10000.0 contradicts the packing "
                                             r"'.*packing.nc', prepared with k = 5000.0"):
        run_parameters(packing, None, ["k=1e4"])
    config = tmp_path / "other.yaml"
    config.write_text("n_particles: 1000\n")
    with pytest.raises(ParameterError, match="'n_particles' = 1000 .* n_particles = 200"):
        run_parameters(packing, str(config), [])


def test_run_command_refuses_a_contradiction_in_one_line_and_writes_nothing(
        packing, tmp_path, capsys, monkeypatch):
    from biaxial.dem import protocols

    def not_reached(*args, **kwargs):
        raise AssertionError("the run started despite the contradiction")

    monkeypatch.setattr(protocols, "run_protocol", not_reached)
    out = tmp_path / "run.nc"
    code = run_cli(monkeypatch, ["run", "--protocol", "shear", "--packing", str(packing),
                                 "--set", "k=5000.0", "--set", "p0=50", "--out", str(out)])
    assert code == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "parameter 'p0' = 50.0 contradicts the packing" in err[0]
    assert "prepared with p0 = 100.0" in err[0]
    assert not out.exists() and list(tmp_path.glob(".run.nc.*")) == []


def test_run_into_a_read_only_folder_stops_before_the_ramp(packing, tmp_path, capsys,
                                                           monkeypatch):
    from biaxial.dem import protocols

    def not_reached(*args, **kwargs):
        raise AssertionError("the ramp ran although its output cannot be written")

    monkeypatch.setattr(protocols, "run_protocol", not_reached)
    with mounted_tmpfs(tmp_path / "ro", READ_ONLY) as read_only:
        out = read_only / "runs" / "shear" / "seed4.nc"
        code = run_cli(monkeypatch, ["run", "--protocol", "shear", "--packing", str(packing),
                                     "--out", str(out)])
        assert code == 5
        err = capsys.readouterr().err.strip().splitlines()
        assert err == [f"biaxial run: error: cannot write {str(out)!r}: Read-only file system"]
        assert list(read_only.iterdir()) == []
