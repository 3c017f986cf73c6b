"""The engine's command line: prepare and run end to end, and bad input caught early."""

import pytest
import xarray as xr
from helpers import cli_packing, run_biaxial

from biaxial.dem.measure import VARIABLES
from biaxial.files import decode_attrs

SMALL = ["--set", "n_particles=64", "--set", "shear.duration=0.02", "--set", "isotropic.duration=0.02",
         "--set", "n_samples=5"]


def opened(path):
    """The file in xarray, its dotted parameter names decoded from the `parameters` attribute
    (CF attribute names have no dots)."""
    ds = xr.open_dataset(path)
    assert not [name for name in ds.attrs if "." in name]
    ds.attrs = decode_attrs(ds.attrs)
    return ds


@pytest.fixture(scope="module")
def packing(tmp_path_factory):
    out, result = cli_packing(tmp_path_factory.mktemp("cli"), 7, SMALL)
    assert "prepared 64 discs (seed 7)" in result.stdout
    return out


def test_prepare_writes_a_packing_with_everything_a_run_needs(packing):
    ds = opened(packing)
    for name in ("x", "y", "r", "vx", "vy"):
        assert ds[name].dims == ("particle",) and ds[name].size == 64
    for attr in ("Lx", "Ly", "seed", "k", "shear.strain", "biaxial_version", "numba_version", "n_steps"):
        assert attr in ds.attrs
    assert ds.attrs["seed"] == 7


@pytest.mark.parametrize("protocol,driving", [("shear", "gamma"), ("isotropic", "eps_v")])
def test_run_writes_the_per_run_file_format(packing, tmp_path, protocol, driving):
    out = tmp_path / f"{protocol}.nc"
    result = run_biaxial("run", "--protocol", protocol, "--packing", packing, *SMALL, "--out", out)
    assert result.returncode == 0, result.stderr
    ds = opened(out)
    assert set(ds.coords) == {"time", driving}
    assert ds[driving].dims == ("sample",) and ds.sizes["sample"] == 5
    for name, (unit, _) in VARIABLES.items():
        assert name in ds.variables and ds[name].attrs["units"] == unit
        assert ds[name].attrs["long_name"]
    for attr in ("seed", "protocol", "biaxial_version", "numba_version", "n_steps", "wall_seconds",
                 "ns_per_particle_step", "k", "gamma_p", "isotropic.strain", "dt_fraction"):
        assert attr in ds.attrs, attr
    assert ds.attrs["protocol"] == protocol and ds.attrs["seed"] == 7
    assert ds.attrs["ns_per_particle_step"] > 0


def test_run_takes_the_preparation_parameters_from_the_packing(packing, tmp_path):
    out = tmp_path / "shear.nc"
    protocol_only = ["--set", "shear.duration=0.02", "--set", "n_samples=5"]
    result = run_biaxial("run", "--protocol", "shear", "--packing", packing, *protocol_only,
                     "--out", out)
    assert result.returncode == 0, result.stderr
    ds = opened(out)
    assert ds.attrs["n_particles"] == 64 and ds.sizes["sample"] == 5
    assert ds.attrs["shear.duration"] == 0.02


def test_help_explains_every_option():
    for command in ("prepare", "run", "bench"):
        result = run_biaxial(command, "--help")
        assert result.returncode == 0
        assert "--out" in result.stdout or command == "bench"
        assert "--set" in result.stdout
    main = run_biaxial("--help")
    assert all(name in main.stdout for name in ("prepare", "run", "gather", "fit", "db", "bench"))


def bad_inputs(tmp_path, packing):
    unreadable = tmp_path / "missing.yaml"
    malformed_yaml = tmp_path / "bad.yaml"
    malformed_yaml.write_text("k: [1, 2\n")
    not_netcdf = tmp_path / "junk.nc"
    not_netcdf.write_text("not a netCDF file")
    return [
        (["prepare", "--seed", 1, "--set", "kk=1"], "unknown parameter 'kk'"),
        (["prepare", "--seed", 1, "--set", "k=-5"], "parameter 'k'"),
        (["prepare", "--seed", 1, "--set", "n_particles=abc"], "parameter 'n_particles'"),
        (["prepare", "--seed", 1, "--set", "r_min=0.01"], "r_min"),
        (["prepare", "--seed", 1, "--set", "dt_fraction=0"], "dt_fraction"),
        (["prepare", "--seed", 1, "--set", "k"], "KEY=VALUE"),
        (["prepare", "--seed", -1], "--seed"),
        (["prepare", "--seed", 1, "--config", unreadable], "cannot read config file"),
        (["prepare", "--seed", 1, "--config", malformed_yaml], "not valid YAML"),
        (["run", "--protocol", "shear", "--packing", tmp_path / "none.nc"], "does not exist"),
        (["run", "--protocol", "shear", "--packing", not_netcdf], "not a readable netCDF"),
        (["run", "--protocol", "shear", "--packing", packing, "--set", "n_particles=65"], "n_particles"),
        (["run", "--protocol", "shear", "--packing", packing, "--set", "n_particles=64",
          "--set", "density=30"], "density"),
        (["run", "--protocol", "shear", "--packing", packing, "--set", "k=5000"],
         "parameter 'k' = 5000.0 contradicts the packing"),
    ]


def test_bad_input_gives_one_line_naming_the_cause_and_no_output(tmp_path, packing):
    for args, expected in bad_inputs(tmp_path, packing):
        out = tmp_path / "out.nc"
        result = run_biaxial(*args, "--out", out)
        assert result.returncode == 2, (args, result.stderr)
        assert expected in result.stderr, (args, result.stderr)
        assert "Traceback" not in result.stderr
        assert len(result.stderr.strip().splitlines()) == 1, result.stderr
        assert not out.exists()
        assert not list(tmp_path.glob(".out.nc.*"))


def test_unknown_protocol_is_refused(packing, tmp_path):
    result = run_biaxial("run", "--protocol", "simple", "--packing", packing, "--out", tmp_path / "o.nc")
    assert result.returncode == 2 and "invalid choice" in result.stderr


def test_unstable_run_exits_3_with_the_cause_and_writes_nothing(packing, tmp_path):
    out = tmp_path / "unstable.nc"
    result = run_biaxial("run", "--protocol", "shear", "--packing", packing, *SMALL,
                     "--set", "dt_fraction=0.9", "--out", out)
    assert result.returncode == 3
    assert "unstable simulation" in result.stderr and "dt_fraction = 0.9" in result.stderr
    assert not out.exists()
