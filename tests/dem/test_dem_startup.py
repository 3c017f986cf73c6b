"""Start-up of the engine's commands: what a `biaxial prepare` or `biaxial run` process imports,
cached kernels loaded with numba's runtime only, and numba's BLAS check without scipy.linalg."""

import copy
import subprocess
import sys
from dataclasses import replace

import pytest
import xarray as xr

from biaxial import params
from biaxial.dem.box import RUN_DRIVING_STRAIN
from biaxial.dem.state import make_state, packing_dataset
from biaxial.files import write_netcdf
from engine_settings import engine, run_path
from netcdf_layouts import netcdf_layout

HEAVY = ("scipy.linalg", "scipy.optimize", "scipy.stats", "matplotlib")


def loaded_modules(argv: list[str], cwd) -> set[str]:
    """The modules a whole `biaxial` process loaded, from `python -X importtime`."""
    done = subprocess.run([sys.executable, "-X", "importtime", "-m", "biaxial.cli", *argv],
                          capture_output=True, text=True, cwd=cwd)
    assert done.returncode == 0, done.stderr
    lines = [line.split("|")[-1] for line in done.stderr.splitlines() if line.startswith("import time:")]
    return {line.strip() for line in lines[1:]}


@pytest.fixture(scope="module")
def packing_file(tmp_path_factory, small_packing, small_params):
    path = tmp_path_factory.mktemp("startup") / "packing.nc"
    write_netcdf(packing_dataset(small_packing.state, {**small_params, "seed": 11}), path)
    return path


def test_prepare_imports_neither_xarray_nor_scipy_linalg_nor_matplotlib(tmp_path):
    loaded = loaded_modules(["prepare", "--seed", "3", "--set", "n_particles=60",
                             "--set", "prepare.max_time=0.3", "--set", "prepare.pressure_tol=0.5",
                             "--set", "prepare.shear_tol=0.9", "--set", "prepare.kinetic_tol=1e3",
                             "--out", "p.nc"], tmp_path)
    assert "numba" in loaded and "netCDF4" in loaded  # the probe sees what a run needs
    for heavy in (*HEAVY, "xarray", "pandas"):
        assert heavy not in loaded, heavy


RUNS = {  # a tiny run of each kind: dynamic, quasi-static, a path with segments, a held stress
    "isotropic": ["--set", "isotropic.duration=0.01"],
    "reversal": ["--set", "loading=quasistatic", "--set", "reversal.strain=0.0004"],
    "biaxial": ["--set", "biaxial.duration=0.01", "--set", "biaxial.strain=0.001"],
}


@pytest.mark.parametrize("protocol", RUNS)
def test_run_imports_neither_xarray_nor_scipy_linalg_nor_matplotlib(tmp_path, packing_file, protocol):
    loaded = loaded_modules(["run", "--protocol", protocol, "--packing", str(packing_file),
                             *RUNS[protocol], "--set", "n_samples=3", "--out", "r.nc"], tmp_path)
    assert "numba" in loaded and "netCDF4" in loaded
    assert (tmp_path / "r.nc").is_file()
    for heavy in (*HEAVY, "xarray", "pandas"):
        assert heavy not in loaded, heavy


def test_numba_target_starts_without_scipy_linalg_and_leaves_it_importable():
    code = ("import sys, numpy as np\n"
            "from biaxial.dem.neighbours import wrap_positions\n"
            "x, y = np.array([1.25, -0.25]), np.array([0.5, 2.75])\n"
            "wrap_positions(x, y, 1.0, 2.0)\n"
            "print('scipy.linalg' in sys.modules, x.tolist(), y.tolist())\n"
            "import scipy.linalg\n"
            "print(float(scipy.linalg.norm([3.0, 4.0])))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True).stdout.split("\n")
    assert out[0] == "False [0.25, 0.75] [0.5, 0.75]"
    assert out[1] == "5.0"


# modules that only the full refresh of numba's CPU target imports: its compiler registries
REFRESH_ONLY = ("numba.cpython.cmathimpl", "numba.np.npyimpl", "numba.misc.cffiimpl")


def test_cached_kernels_load_without_the_compiler_registries_and_compiling_still_works():
    """A process that loads cached kernels does not refresh numba's target; a function
    compiled after them in the same process refreshes it and computes what numpy does."""
    code = ("import cmath, sys, numpy as np\n"
            "from numba import njit\n"
            "from biaxial.dem.neighbours import wrap_positions\n"
            f"refresh_only = {REFRESH_ONLY!r}\n"
            "x, y = np.array([1.25, -0.25]), np.array([0.5, 2.75])\n"
            "wrap_positions(x, y, 1.0, 2.0)\n"
            "print(sum(name in sys.modules for name in refresh_only), x.tolist(), y.tolist())\n"
            "@njit\n"
            "def compiled_here(a):\n"
            "    return np.sum(np.abs(a)) + cmath.sqrt(-4.0 * a[1]).imag\n"
            "a = np.array([-1.5, 4.0, 0.25])\n"
            "print(compiled_here(a) == np.sum(np.abs(a)) + cmath.sqrt(-16.0).imag,\n"
            "      all(name in sys.modules for name in refresh_only))\n")
    for _ in range(2):  # the first process may compile wrap_positions into the cache
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                             check=True).stdout.split("\n")
    assert out[0] == "0 [0.25, 0.75] [0.5, 0.75]"
    assert out[1] == "True True"


def test_a_packing_file_round_trips_without_xarray(tmp_path, small_packing, small_params):
    from biaxial.dem.state import packing_state
    from biaxial.files import read_packing_file

    path = tmp_path / "p.nc"
    write_netcdf(packing_dataset(small_packing.state, {**small_params, "seed": 11}), path)
    packing = read_packing_file(path)
    state, attrs = packing_state(packing, engine(small_params).discs), packing.attrs
    original = small_packing.state.in_label_order()
    again = state.in_label_order()
    for name in ("x", "y", "vx", "vy", "r"):
        assert (again[name] == original[name]).all(), name
    assert (state.Lx, state.Ly) == (small_packing.state.Lx, small_packing.state.Ly)
    assert attrs["seed"] == 11 and attrs["shear.duration"] == small_params["shear.duration"]
    copy = make_state(state.x, state.y, state.vx, state.vy, state.r, state.Lx, state.Ly,
                      small_params["density"])
    assert (copy.inv_mass == state.inv_mass).all()


@pytest.mark.parametrize("protocol,loading", [("isotropic", "dynamic"), ("shear", "quasistatic"),
                                              ("reversal", "dynamic"), ("biaxial", "quasistatic")])
def test_a_run_file_is_what_xarray_writes_of_the_run(tmp_path, small_packing, small_params,
                                                     protocol, loading):
    """A run's columns, written with netCDF4 alone, and their xarray Dataset written by xarray
    through ``files.cf_dataset`` are the same file but for the history: variables and their
    order, dtypes, attributes (``_FillValue``, ``coordinates``), values, global attributes."""
    q = params.validate({**small_params, "loading": loading, "n_samples": 5,
                         f"{protocol}.duration": 0.01, f"{protocol}.strain": 4e-4})
    run, _ = run_path(copy.deepcopy(small_packing.state), q, protocol)
    run = replace(run, attrs={**run.attrs, **q, "seed": 11})
    write_netcdf(run, tmp_path / "columns.nc", title="a run")
    write_netcdf(run.to_dataset(), tmp_path / "xarray.nc", title="a run")
    assert netcdf_layout(tmp_path / "columns.nc") == netcdf_layout(tmp_path / "xarray.nc")
    expected = {"time", RUN_DRIVING_STRAIN[protocol]} | ({"segment"} if protocol in ("reversal", "biaxial") else set())
    with xr.open_dataset(tmp_path / "columns.nc") as ds:
        assert set(ds.coords) == expected and ds.sizes == {"sample": len(run)}
        assert ds.sigma_v.encoding["coordinates"] == " ".join(sorted(expected))


def test_numba_keeps_its_cache_loader_where_it_reads_otherwise_than_the_known_one(monkeypatch):
    """Only a ``Cache.load_overload`` of the known shape is replaced; a changed one stays numba's."""
    from numba.core.caching import Cache

    from biaxial.dem import numba_start

    def as_numba_has_it(self, sig, target_context):
        target_context.refresh()
        with self._guard_against_spurious_io_errors():
            return self._load_overload(sig, target_context)

    def changed(self, sig, target_context):
        target_context.refresh()
        with self._guard_against_spurious_io_errors():
            return self._load_overload_from(sig, target_context, self._index)

    assert numba_start.is_known_load_overload(as_numba_has_it)
    assert not numba_start.is_known_load_overload(changed)
    assert not numba_start.is_known_load_overload(numba_start._load_overload_with_runtime_only)
    monkeypatch.setattr(Cache, "load_overload", changed)
    numba_start.initialise_target()
    assert Cache.load_overload is changed
    monkeypatch.setattr(Cache, "load_overload", as_numba_has_it)
    numba_start.initialise_target()
    assert Cache.load_overload is numba_start._load_overload_with_runtime_only
