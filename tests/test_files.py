"""Atomic writes: all or nothing, with the usual file mode; output failures named in one line;
netCDF attributes encoded for CF 1.8 and decoded back to the dotted parameter names."""

import errno
import json
import os
import stat
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from biaxial import cli, files
from biaxial.errors import InputFileError, OutputFileError
from filesystems import FULL, READ_ONLY, mounted_tmpfs
from netcdf_layouts import netcdf_layout
from runfiles import write_run


def test_atomic_write_leaves_nothing_on_failure(tmp_path):
    target = tmp_path / "out.txt"
    with pytest.raises(RuntimeError), files.atomic_path(target) as tmp:
        tmp.write_text("half")
        raise RuntimeError("killed")
    assert not target.exists()
    assert list(tmp_path.iterdir()) == []


def test_atomic_write_gives_the_umask_mode(tmp_path):
    old = os.umask(0o022)
    try:
        files.write_text("done", tmp_path / "out.txt")
    finally:
        os.umask(old)
    assert (tmp_path / "out.txt").read_text() == "done"
    assert stat.S_IMODE((tmp_path / "out.txt").stat().st_mode) == 0o644


def test_yaml_mapping_reader_names_the_file_and_the_missing_key(tmp_path):
    good = tmp_path / "good.yaml"
    good.write_text("a: 1\nb: 2\n")
    assert files.read_yaml_mapping(good, "thing", ("a", "b")) == {"a": 1, "b": 2}
    with pytest.raises(InputFileError, match=r"thing .*good.yaml' lacks 'c'"):
        files.read_yaml_mapping(good, "thing", ("a", "c"))
    broken = tmp_path / "broken.yaml"
    broken.write_text("a: 1\nb: [1\n")
    with pytest.raises(InputFileError, match=r"^thing '.*broken.yaml' is not valid YAML: line 3, column 1: "):
        files.read_yaml_mapping(broken, "thing")
    with pytest.raises(InputFileError, match=r"^cannot read thing '.*none.yaml': No such file"):
        files.read_yaml_mapping(tmp_path / "none.yaml", "thing")
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n")
    with pytest.raises(InputFileError, match="does not hold a mapping"):
        files.read_yaml_mapping(listed, "thing")


def test_config_files_name_the_file_and_the_line_of_a_duplicate_key_or_a_syntax_error(tmp_path):
    from biaxial import params
    from biaxial.errors import ParameterError

    twice = tmp_path / "twice.yaml"
    twice.write_text("n_particles: 100\nk: 5000\nn_particles: 200\n")
    with pytest.raises(ParameterError, match=r"^config file '.*twice.yaml' is not valid YAML: line 3, "
                                             r"column 1: duplicate key 'n_particles' \(first given on line 1\)$"):
        params.read_config(twice)
    broken = tmp_path / "broken.yaml"
    broken.write_text("k: 5000\nshear:\n  strain: 0.1\n strain: 0.2\n")
    with pytest.raises(ParameterError, match=r"^config file '.*broken.yaml' is not valid YAML: line 4, column 2: "):
        params.read_config(broken)


def test_an_existing_folder_as_the_output_is_refused_before_any_work(tmp_path):
    (tmp_path / "existdir").mkdir()
    with pytest.raises(OutputFileError, match=r"^cannot write '.*existdir': it is a folder$"):
        files.check_writable(tmp_path / "existdir")
    files.check_writable(tmp_path / "new" / "file.nc")
    assert list((tmp_path / "new").iterdir()) == []


@pytest.mark.parametrize(("path", "kind"), [
    ("folder", "is a folder, not a file"),
    ("/dev/null", "is not a regular file"),
    ("none.nc", "does not exist"),
])
def test_an_input_that_is_not_a_file_is_named_for_what_it_is(tmp_path, path, kind):
    (tmp_path / "folder").mkdir()
    with pytest.raises(InputFileError, match=f"^packing file '.*{path}' {kind}"):
        files.read_netcdf(tmp_path / path, "packing", ("x",))


def test_an_unreadable_run_is_one_line_without_the_reader_backends_advice(tmp_path):
    (tmp_path / "garbage.nc").write_bytes(b"\x89HDF but not really" * 10)
    with pytest.raises(InputFileError) as caught:
        files.open_netcdf(tmp_path / "garbage.nc", "run")
    message = str(caught.value)
    assert "\n" not in message and "engine" not in message and "https" not in message
    assert message.startswith(f"run file {str(tmp_path / 'garbage.nc')!r} is not a readable netCDF file (")


# --- output failures: a full disk, an unwritable folder, a read-only file system -------------


@pytest.fixture
def full_disk(tmp_path):
    with mounted_tmpfs(tmp_path / "full", FULL) as directory:
        yield directory


@pytest.fixture
def read_only(tmp_path):
    with mounted_tmpfs(tmp_path / "ro", READ_ONLY) as directory:
        yield directory


def big_dataset():
    return xr.Dataset({"x": ("n", np.arange(200_000, dtype=float))})


def test_full_disk_gives_an_output_error_naming_the_file_and_leaves_nothing(full_disk):
    target = full_disk / "big.nc"
    with pytest.raises(OutputFileError, match=r"cannot write '.*big.nc': NetCDF: .*no space left"):
        files.write_netcdf(big_dataset(), target)
    with pytest.raises(OutputFileError, match=r"cannot write '.*big.txt': No space left on device"):
        files.write_text("x" * 100_000, full_disk / "big.txt")
    assert list(full_disk.iterdir()) == []


def test_read_only_file_system_gives_an_output_error(read_only):
    for write in (lambda: files.write_text("x", read_only / "a.txt"),
                  lambda: files.write_netcdf(big_dataset(), read_only / "a.nc"),
                  lambda: files.write_text("x", read_only / "sub" / "a.txt")):
        with pytest.raises(OutputFileError, match=r"cannot write '.*a\.(txt|nc)': Read-only file system"):
            write()
    with pytest.raises(OutputFileError, match="Read-only file system"):
        files.check_writable(read_only / "later.nc")


def test_netcdf_error_and_enospc_are_output_errors_without_leftovers(tmp_path, monkeypatch):
    def hdf_error(self, path, *args, **kwargs):
        Path(path).write_bytes(b"partial")
        raise RuntimeError("NetCDF: HDF error")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", hdf_error)
    with pytest.raises(OutputFileError, match=r"cannot write '.*out.nc': NetCDF: HDF error"):
        files.write_netcdf(big_dataset(), tmp_path / "out.nc")

    def no_space(self, text, *args, **kwargs):
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(Path, "write_text", no_space)
    with pytest.raises(OutputFileError, match=r"cannot write '.*out.txt': No space left on device"):
        files.write_text("text", tmp_path / "out.txt")
    assert list(tmp_path.iterdir()) == []


def test_other_runtime_errors_of_a_writer_are_not_taken_for_output_errors(tmp_path, monkeypatch):
    def bug(self, path, *args, **kwargs):
        raise RuntimeError("something else")

    monkeypatch.setattr(xr.Dataset, "to_netcdf", bug)
    with pytest.raises(RuntimeError, match="something else"):
        files.write_netcdf(big_dataset(), tmp_path / "out.nc")
    assert list(tmp_path.iterdir()) == []


def test_files_that_belong_together_are_written_all_or_none(tmp_path, monkeypatch):
    real = Path.write_text

    def fail_on_csv(self, text, *args, **kwargs):
        if ".csv." in self.name:
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))
        return real(self, text, *args, **kwargs)

    monkeypatch.setattr(Path, "write_text", fail_on_csv)
    with pytest.raises(OutputFileError, match="t.csv"):
        files.write_texts({tmp_path / "t.md": "md", tmp_path / "t.csv": "csv"})
    assert list(tmp_path.iterdir()) == []
    files.write_texts({tmp_path / "u.md": "md", tmp_path / "u.txt": "txt"})
    assert sorted(p.name for p in tmp_path.iterdir()) == ["u.md", "u.txt"]


def test_command_line_reports_a_full_disk_in_one_line_with_exit_code_5(tmp_path, full_disk,
                                                                       capsys):
    runs = [write_run(tmp_path / f"seed{s}.nc", s, "shear", n_samples=400) for s in (1, 2, 3)]
    out = full_disk / "ensemble_shear.nc"
    assert cli.main(["gather", "--out", str(out), *map(str, runs)]) == OutputFileError.exit_code == 5
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"biaxial gather: error: cannot write {str(out)!r}: ")
    assert "no space left" in err[0].lower()
    assert list(full_disk.iterdir()) == []


def test_prepare_into_a_read_only_folder_stops_before_the_simulation(read_only, capsys,
                                                                      monkeypatch):
    from biaxial.dem import protocols

    def not_reached(*args, **kwargs):
        raise AssertionError("the preparation ran although its output cannot be written")

    monkeypatch.setattr(protocols, "prepare", not_reached)
    out = read_only / "packings" / "seed1.nc"
    assert cli.main(["prepare", "--seed", "1", "--out", str(out)]) == 5
    err = capsys.readouterr().err.strip().splitlines()
    assert err == [f"biaxial prepare: error: cannot write {str(out)!r}: Read-only file system"]


def test_a_file_in_the_way_of_the_output_folder_is_named(tmp_path):
    (tmp_path / "results").write_text("not a folder")
    target = tmp_path / "results" / "points" / "fit.json"
    with pytest.raises(OutputFileError, match=r"'.*results' is a file, not a folder"):
        files.write_text("{}", target)
    with pytest.raises(OutputFileError, match="is a file, not a folder"):
        files.check_writable(target)


def dotted_dataset():
    attrs = {"k": 5000.0, "shear.duration": 0.8, "prepare.method": "minimise", "seed": 3,
             "n_steps": np.int64(120000), "big": 2**40, "protocol": "shear"}
    return xr.Dataset({"n_contacts": ("sample", np.array([3, 4, 5], dtype=np.int64)),
                       "wide": ("sample", np.array([0, 1, 2**40], dtype=np.int64))},
                      coords={"sample": np.arange(3)}, attrs=attrs)


def test_netcdf_attributes_are_cf_names_with_the_dotted_ones_in_parameters(tmp_path):
    original = dotted_dataset()
    files.write_netcdf(original, tmp_path / "a.nc", title="a test file")
    assert original.attrs["shear.duration"] == 0.8 and "Conventions" not in original.attrs
    with xr.open_dataset(tmp_path / "a.nc") as raw:
        attrs = dict(raw.attrs)
        dtypes = {name: raw[name].dtype for name in ("n_contacts", "wide", "sample")}
    assert [name for name in attrs if not files.cf_name(name)] == []
    assert (attrs["Conventions"], attrs["title"]) == ("CF-1.8", "a test file")
    assert attrs["source"].startswith("biaxial ") and attrs["history"]
    assert json.loads(attrs["parameters"]) == {"k": 5000.0, "shear.duration": 0.8,
                                               "prepare.method": "minimise"}
    assert attrs["k"] == 5000.0 and "shear.duration" not in attrs
    assert isinstance(attrs["seed"], np.int32) and isinstance(attrs["n_steps"], np.int32)
    assert isinstance(attrs["big"], np.int64)  # does not fit 32 bits: kept
    assert dtypes == {"n_contacts": np.int32, "wide": np.int64, "sample": np.int32}


def test_open_netcdf_and_file_parameters_decode_old_and_new_files_alike(tmp_path):
    files.write_netcdf(dotted_dataset(), tmp_path / "new.nc")
    dotted_dataset().to_netcdf(tmp_path / "old.nc")  # dotted names as plain attributes
    new = files.open_netcdf(tmp_path / "new.nc", "run")
    old = files.open_netcdf(tmp_path / "old.nc", "run")
    assert new.attrs["shear.duration"] == old.attrs["shear.duration"] == 0.8
    assert new.attrs["prepare.method"] == old.attrs["prepare.method"] == "minimise"
    assert "parameters" not in new.attrs
    with xr.open_dataset(tmp_path / "new.nc") as raw:
        parameters = files.file_parameters(raw.attrs)
    assert parameters == files.file_parameters(old.attrs) == {
        "k": 5000.0, "shear.duration": 0.8, "prepare.method": "minimise"}


def test_rewriting_a_file_appends_to_its_history_and_keeps_its_title(tmp_path):
    files.write_netcdf(dotted_dataset(), tmp_path / "a.nc", title="first")
    again = files.open_netcdf(tmp_path / "a.nc", "run")
    files.write_netcdf(again, tmp_path / "b.nc")
    with xr.open_dataset(tmp_path / "b.nc") as raw:
        assert raw.attrs["title"] == "first"
        assert len(raw.attrs["history"].splitlines()) == 2
        assert json.loads(raw.attrs["parameters"])["shear.duration"] == 0.8


def test_string_labels_of_a_dimension_are_an_auxiliary_coordinate_and_come_back(tmp_path):
    ds = xr.Dataset({"a": (("phi", "s"), np.ones((2, 3)))}, coords={"phi": ["1", "S"]})
    files.write_netcdf(ds, tmp_path / "p.nc")
    with xr.open_dataset(tmp_path / "p.nc") as raw:
        assert "phi" not in raw.variables and list(raw.phi_label.values) == ["1", "S"]
    back = files.open_netcdf(tmp_path / "p.nc", "prediction")
    assert back.a.sel(phi="S").shape == (3,)


READERS = {"xarray": lambda path, required: files.open_netcdf(path, "run", required=required),
           "netCDF4": lambda path, required: files.read_netcdf(path, "run", required=required)}


@pytest.mark.parametrize("reader", READERS)
def test_a_malformed_parameters_attribute_is_named(tmp_path, reader):
    xr.Dataset(attrs={"parameters": "{k: 1"}).to_netcdf(tmp_path / "bad.nc")
    with pytest.raises(InputFileError, match=r"run file .*bad.nc.*'parameters' is not a JSON mapping"):
        READERS[reader](tmp_path / "bad.nc", ())


@pytest.mark.parametrize("reader", READERS)
def test_both_netcdf_readers_name_a_missing_unreadable_or_incomplete_file(tmp_path, reader):
    read = READERS[reader]
    with pytest.raises(InputFileError, match=r"^run file '.*none.nc' does not exist$"):
        read(tmp_path / "none.nc", ())
    (tmp_path / "text.nc").write_text("not netCDF")
    with pytest.raises(InputFileError, match=r"^run file '.*text.nc' is not a readable netCDF file \("):
        read(tmp_path / "text.nc", ())
    files.write_netcdf(dotted_dataset(), tmp_path / "run.nc")
    with pytest.raises(InputFileError, match=r"^run file '.*run.nc' lacks sigma_v, strain$"):
        read(tmp_path / "run.nc", ("k", "sigma_v", "n_contacts", "strain"))
    assert read(tmp_path / "run.nc", ("k",)) is not None


def synthetic_columns(layout: str) -> files.Columns:
    """Columns on ``sample`` (5 long): float and integer data variables (one too wide for 32
    bits), with auxiliary coordinates (``aux``: a float time and an integer index, as a run),
    a dimension coordinate (``dim``: as a packing) or both."""
    rng = np.random.default_rng(7)
    coords = {}
    if layout in ("dim", "both"):
        coords["sample"] = (np.arange(5, dtype=np.int32), {"units": "1", "long_name": "label"})
    if layout in ("aux", "both"):
        coords["time"] = (np.linspace(0.0, 0.4, 5), {"units": "s", "long_name": "time"})
        coords["segment"] = (np.array([0, 0, 1, 1, 1], dtype=np.int32), {"units": "1", "long_name": "index"})
    variables = {"stress": (rng.normal(size=5), {"units": "N/m", "long_name": "a stress"}),
                 "count": (rng.integers(0, 100, 5), {"units": "1", "long_name": "a count"}),
                 "wide": (np.array([0, 1, 2, 3, 2**40]), {"units": "1", "long_name": "beyond 32 bits"})}
    attrs = {"k": 5000.0, "shear.duration": 0.8, "seed": 3, "protocol": "shear", "big": 2**40}
    return files.Columns(dim="sample", coords=coords, variables=variables, attrs=attrs)


@pytest.mark.parametrize("layout", ["aux", "dim", "both"])
def test_columns_are_written_as_xarray_writes_their_dataset(tmp_path, layout):
    """netCDF4 alone writes what xarray writes of ``to_dataset()`` through ``cf_dataset``: the
    same variables in the same order, dtypes, storage, attributes (``_FillValue`` on float
    data variables only, the sorted auxiliary coordinates in ``coordinates``), values, global
    attributes; xarray reads both back alike."""
    content = synthetic_columns(layout)
    files.write_netcdf(content, tmp_path / "columns.nc", title="columns")
    files.write_netcdf(content.to_dataset(), tmp_path / "xarray.nc", title="columns")
    written = netcdf_layout(tmp_path / "columns.nc")
    assert written == netcdf_layout(tmp_path / "xarray.nc")
    names = [variable[0] for variable in written["variables"]]
    coordinates = {variable[0]: dict(variable[5]).get("coordinates") for variable in written["variables"]}
    if layout == "aux":
        assert names == ["stress", "count", "wide", "time", "segment"]
        assert coordinates["stress"] == coordinates["wide"] == "'segment time'"
    if layout == "dim":
        assert names == ["sample", "stress", "count", "wide"] and set(coordinates.values()) == {None}
    with xr.open_dataset(tmp_path / "columns.nc") as a, xr.open_dataset(tmp_path / "xarray.nc") as b:
        assert set(a.coords) == set(content.coords)
        xr.testing.assert_identical(a.drop_attrs(deep=False), b.drop_attrs(deep=False))
    content.to_dataset().to_netcdf(tmp_path / "plain.nc")  # xarray without the CF encoding
    assert netcdf_layout(tmp_path / "plain.nc")["variables"] != written["variables"]


def test_columns_give_their_values_by_name_and_refuse_ragged_or_doubled_names():
    content = synthetic_columns("both")
    assert len(content) == 5 and content.auxiliary == ["segment", "time"]
    assert content["time"] is content.coords["time"][0]
    assert content["stress"] is content.variables["stress"][0]
    with pytest.raises(ValueError, match="1-D of one length"):
        files.Columns(dim="s", coords={"t": (np.arange(4.0), {})},
                      variables={"a": (np.ones(5), {})})
    with pytest.raises(ValueError, match="both a coordinate and a data variable"):
        files.Columns(dim="s", coords={"a": (np.arange(5.0), {})},
                      variables={"a": (np.ones(5), {})})


def test_a_config_file_with_a_key_given_twice_is_refused_in_json_and_in_yaml(tmp_path):
    from biaxial.files import read_config_file

    good = tmp_path / "good.json"
    good.write_text('{"seeds": 3, "studies": {"a": {}}}')
    assert read_config_file(good) == {"seeds": 3, "studies": {"a": {}}}
    twice = tmp_path / "twice.json"
    twice.write_text('{"seeds": 3, "studies": {"a": {}, "a": {"k": 1}}}')
    with pytest.raises(InputFileError, match=r"twice.json': duplicate key 'a'$"):
        read_config_file(twice)
    yaml_twice = tmp_path / "twice.yaml"
    yaml_twice.write_text("seeds: 3\nseeds: 4\n")
    with pytest.raises(InputFileError, match=r"line 2, column 1: duplicate key 'seeds' \(first given on line 1\)$"):
        read_config_file(yaml_twice)
