"""File handling shared by all stages: atomic writes, checked reads, provenance attributes.

Every writer goes through :func:`atomic_path` (``write_netcdf``, ``write_text``,
``write_texts``, the figures, the database), so every output failure is reported the same
way: :class:`~biaxial.errors.OutputFileError` (exit code 5), one line naming the file and the
cause, and neither the file nor a temporary one left behind.

netCDF files follow the CF conventions 1.8 (:func:`cf_dataset`): global ``Conventions``,
``title``, ``history`` and ``source``; attribute names of letters, digits and underscores, so
the parameters with dotted names (``shear.duration``) are kept, with every other parameter, in
one JSON attribute ``parameters``, and the undotted ones are plain attributes too; 32-bit
integers. :func:`decode_attrs` turns a file's attributes back into the flat dotted mapping
(:func:`open_netcdf` applies it), :func:`file_parameters` gives the parameters alone.
"""

from __future__ import annotations

import contextlib
import csv
import datetime as dt
import io
import json
import math
import os
import re
import shlex
import subprocess
import sys
import tempfile
import threading
from collections.abc import Iterator, Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from biaxial import __version__
from biaxial.errors import InputFileError, OutputFileError
from biaxial.vocabulary import parameters
from biaxial.vocabulary.yamltext import parse_yaml, yaml_error

NEARLY_FULL_BYTES = 64 * 1024  # less free space than this counts as a full file system
CONVENTIONS = "CF-1.8"
PARAMETERS_ATTR = "parameters"  # JSON mapping of the parameters by their flat dotted names
_CF_NAME = re.compile(r"[A-Za-z][A-Za-z0-9_]*\Z")  # CF 1.8, section 2.3
_INT32 = np.iinfo(np.int32)
LABEL_SUFFIX = "_label"  # string labels of a dimension: an auxiliary coordinate <dim>_label
# netCDF4 releases the GIL around the netCDF and HDF5 libraries, which are not thread-safe:
# every netCDF read and write of a process holds this lock (simulations in threads of one
# process, biaxial.commands.inprocess).
NETCDF_LOCK = threading.RLock()


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    A failed writer leaves no file at ``path`` and no temporary file (a killed one may leave a
    hidden ``.tmp`` file that the next successful write of the same target does not depend
    on). An OSError while creating the folder or the temporary file, inside the ``with``
    block (the writer's own), or while renaming becomes :class:`OutputFileError` naming
    ``path`` and the cause (no space left, permission denied, read-only file system).
    """
    path = Path(path)
    tmp_path = _temporary(path)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp_path, path)
    except OSError as exc:
        raise OutputFileError(output_failure(path, exc)) from None
    finally:
        with contextlib.suppress(OSError):
            tmp_path.unlink(missing_ok=True)


def _temporary(path: Path) -> Path:
    """A new empty hidden temporary file beside ``path`` (its folder created if need be)."""
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
        os.close(fd)
    except OSError as exc:
        blocker = next((folder for folder in path.parents if folder.exists()), None)
        if blocker is not None and not blocker.is_dir():
            raise OutputFileError(f"cannot write {str(path)!r}: {str(blocker)!r} is a file, "
                                  "not a folder") from None
        raise OutputFileError(output_failure(path, exc)) from None
    return Path(tmp)


def output_failure(path: Path, cause: BaseException | str) -> str:
    """'cannot write <path>: <cause>', with what the file system says about the folder when
    that explains it (no space left, read-only)."""
    if isinstance(cause, OSError):
        text = cause.strerror or str(cause)
    else:
        text = str(cause)
    state = _folder_state(path.parent)
    if state and state not in text.lower():
        text += f" ({state})"
    return f"cannot write {str(path)!r}: {text}"


def _folder_state(folder: Path) -> str:
    """'no space left on device', 'read-only file system' or '' for the nearest existing
    folder of ``folder``."""
    while not folder.exists() and folder != folder.parent:
        folder = folder.parent
    try:
        status = os.statvfs(folder)
    except OSError:
        return ""
    if status.f_flag & os.ST_RDONLY:
        return "read-only file system"
    if status.f_bavail * status.f_frsize < NEARLY_FULL_BYTES:
        return "no space left on device"
    return ""


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def check_writable(path: str | Path) -> None:
    """Make sure ``path`` can be written before expensive work starts: its folder exists (is
    created), ``path`` itself is not a folder, and a temporary file can be made in it;
    OutputFileError otherwise."""
    path = Path(path)
    if path.is_dir():
        raise OutputFileError(f"cannot write {str(path)!r}: it is a folder")
    with contextlib.suppress(OSError):
        _temporary(path).unlink()


@dataclass(frozen=True)
class Columns:
    """The content of a netCDF file of one dimension, written by :func:`write_netcdf` with
    netCDF4 alone (no xarray import: the engine's start-up), laid out as xarray writes it.

    ``coords`` and ``variables`` map each coordinate's and data variable's name to its values
    on ``dim`` and its attributes. A coordinate named ``dim`` is the dimension coordinate; the
    others are auxiliary coordinates, listed (sorted) in every data variable's
    ``coordinates`` attribute. ``attrs`` are the global attributes (flat, dotted names
    allowed: :func:`encode_attrs` encodes them). :meth:`to_dataset` gives the equivalent
    xarray Dataset.
    """

    dim: str
    coords: Mapping[str, tuple[np.ndarray, Mapping[str, str]]]
    variables: Mapping[str, tuple[np.ndarray, Mapping[str, str]]]
    attrs: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        shapes = {name: np.shape(values) for name, (values, _) in self.in_file_order()}
        if len(set(shapes.values())) != 1 or len(next(iter(shapes.values()))) != 1:
            raise ValueError(f"the columns on {self.dim!r} must be 1-D of one length: {shapes}")
        if set(self.coords) & set(self.variables):
            raise ValueError("names both a coordinate and a data variable: "
                             f"{sorted(set(self.coords) & set(self.variables))}")

    def __getitem__(self, name: str) -> np.ndarray:
        """The values of the coordinate or data variable ``name``."""
        if name in self.coords:
            return self.coords[name][0]
        return self.variables[name][0]

    def __len__(self) -> int:
        """The length of ``dim``."""
        return len(next(self.in_file_order())[1][0])

    @property
    def auxiliary(self) -> list[str]:
        """The auxiliary coordinates' names, sorted (a data variable's ``coordinates``)."""
        return sorted(name for name in self.coords if name != self.dim)

    def in_file_order(self) -> Iterator[tuple[str, tuple[np.ndarray, Mapping[str, str]]]]:
        """Every column in file order: the dimension coordinate, the data variables, the
        auxiliary coordinates."""
        if self.dim in self.coords:
            yield self.dim, self.coords[self.dim]
        yield from self.variables.items()
        yield from ((name, column) for name, column in self.coords.items() if name != self.dim)

    def to_dataset(self) -> Any:
        """The equivalent xarray Dataset: the same variables in the same order, their values
        and attributes as held, the global attributes not encoded."""
        import xarray as xr

        dataset = xr.Dataset(attrs=dict(self.attrs))
        for name, (values, variable_attrs) in self.in_file_order():
            variable = xr.Variable(self.dim, values, dict(variable_attrs))
            if name in self.coords:
                dataset = dataset.assign_coords({name: variable})
            else:
                dataset[name] = variable
        return dataset


def write_netcdf(dataset: Any, path: str | Path, title: str | None = None) -> None:
    """Write an xarray Dataset or :class:`Columns` to netCDF atomically (temporary file, then
    rename), as CF-1.8 (:func:`cf_dataset`, :func:`encode_attrs`; ``title`` is the file's
    title, by default the dataset's own or the file name).

    The netCDF library reports a full disk or a failed write as ``RuntimeError: NetCDF: ...``;
    that too becomes :class:`OutputFileError` naming the file.
    """
    path = Path(path)
    title = title or dataset.attrs.get("title") or f"biaxial {path.stem}"
    if not isinstance(dataset, Columns):
        dataset = cf_dataset(dataset, title)
    with atomic_path(path) as tmp, NETCDF_LOCK:
        try:
            if isinstance(dataset, Columns):
                _write_columns(dataset, encode_attrs(dataset.attrs, title), tmp)
            else:
                dataset.to_netcdf(tmp)
        except RuntimeError as exc:
            if not str(exc).startswith("NetCDF:"):
                raise
            raise OutputFileError(output_failure(path, exc)) from None


def _write_columns(content: Columns, attrs: Mapping[str, Any], path: Path) -> None:
    """``content`` as a netCDF4 file, as xarray through :func:`cf_dataset` writes it:
    coordinates without ``_FillValue``, float data variables with a NaN ``_FillValue``, the
    auxiliary coordinates in each data variable's ``coordinates`` attribute, integers as
    32-bit where they fit."""
    import netCDF4

    def narrow(values: np.ndarray) -> np.ndarray:
        values = np.asarray(values)
        if values.dtype.kind in "iu" and values.dtype.itemsize == 8 and _fits_int32(values):
            return values.astype(np.int32)
        return values

    auxiliary = " ".join(content.auxiliary)
    with netCDF4.Dataset(path, "w", format="NETCDF4") as nc:
        nc.createDimension(content.dim, len(content))
        for name, (values, variable_attrs) in content.in_file_order():
            values = narrow(values)
            data = name in content.variables
            fill = np.nan if values.dtype.kind == "f" and data else None
            variable = nc.createVariable(name, values.dtype, (content.dim,), fill_value=fill)
            variable.setncatts({**variable_attrs, **({"coordinates": auxiliary} if data and auxiliary else {})})
            variable[:] = values
        nc.setncatts(dict(attrs))


def cf_name(name: str) -> bool:
    """Whether ``name`` is a valid CF attribute or variable name."""
    return bool(_CF_NAME.match(name))


def cf_dataset(dataset: Any, title: str) -> Any:
    """A copy of ``dataset`` ready for a CF-1.8 file: its attributes encoded
    (:func:`encode_attrs`), 64-bit integer variables that fit as 32-bit ``int``, no
    ``_FillValue`` on coordinates, and string labels of a dimension (CF coordinate variables
    are numeric) as the auxiliary coordinate ``<dim>_label`` (:func:`open_netcdf` makes them
    the dimension's coordinate again)."""
    out = dataset.copy()
    for name in dataset.dims:
        if name in dataset.coords and dataset[name].dtype.kind in "OUS":
            out = out.rename_vars({name: f"{name}{LABEL_SUFFIX}"})
    for name, variable in dataset.variables.items():
        if variable.dtype.kind in "iu" and variable.dtype.itemsize == 8 and _fits_int32(variable.values):
            narrow = variable.astype(np.int32)
            if name in dataset.coords:
                out = out.assign_coords({name: narrow})
            else:
                out[name] = narrow
    for name in out.coords:
        if out.variables[name].dtype.kind == "f":
            out.variables[name].encoding["_FillValue"] = None
    out.attrs = encode_attrs(dataset.attrs, title)
    return out


def encode_attrs(attrs: Mapping[str, Any], title: str) -> dict[str, Any]:
    """CF-1.8 global attributes for ``attrs`` (flat, dotted parameter names allowed):
    ``Conventions``, ``title``, ``history`` (appended to the one ``attrs`` hold), ``source``,
    every attribute with a CF name as it is (integers as 32-bit where they fit), and
    ``parameters``: the JSON mapping of every parameter (``biaxial.vocabulary.parameters``)
    and of every attribute whose name CF does not allow."""
    flat = decode_attrs(attrs)
    known = parameters.defaults()
    command = shlex.join([Path(sys.argv[0]).name, *sys.argv[1:]]) if sys.argv else "python"
    stamp = dt.datetime.now(dt.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ")
    history = "\n".join(filter(None, [str(flat.pop("history", "")), f"{stamp} {command}"]))
    encoded: dict[str, Any] = {"Conventions": CONVENTIONS, "title": title, "history": history,
                               "source": str(flat.pop("source", "")) or _source()}
    for key in ("Conventions", "title"):
        flat.pop(key, None)
    listed = {key: _plain(value) for key, value in flat.items() if key in known or not cf_name(key)}
    for key, value in flat.items():
        if cf_name(key):
            encoded[key] = _int32(value)
    encoded[PARAMETERS_ATTR] = json.dumps(listed, sort_keys=True)
    return encoded


def decode_attrs(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """A file's attributes with its ``parameters`` JSON expanded into the flat dotted names
    (a file without it, whose dotted names are plain attributes, reads the same).
    InputFileError if ``parameters`` is not a JSON mapping."""
    flat = {key: value for key, value in attrs.items() if key != PARAMETERS_ATTR}
    raw = attrs.get(PARAMETERS_ATTR)
    if raw is None:
        return flat
    try:
        listed = json.loads(raw) if isinstance(raw, str) else None
    except ValueError:
        listed = None
    if not isinstance(listed, dict):
        raise InputFileError(f"attribute {PARAMETERS_ATTR!r} is not a JSON mapping: {str(raw)[:80]!r}")
    flat.update(listed)
    return flat


def file_parameters(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters (``biaxial.vocabulary.parameters`` names) a file's attributes record,
    decoded by :func:`decode_attrs`, as plain Python values."""
    flat = decode_attrs(attrs)
    return {key: _plain(flat[key]) for key in parameters.defaults() if key in flat}


def _plain(value: Any) -> Any:
    """numpy scalars and arrays as plain Python values (JSON-ready)."""
    return value.tolist() if hasattr(value, "tolist") else value


def _fits_int32(values: Any) -> bool:
    values = np.asarray(values)
    return values.size == 0 or (_INT32.min <= values.min() and values.max() <= _INT32.max)


def _int32(value: Any) -> Any:
    """An integer attribute as a 32-bit integer where it fits (CF 1.8's ``int``)."""
    if isinstance(value, bool | np.bool_):
        return value
    if isinstance(value, int | np.integer) and _INT32.min <= value <= _INT32.max:
        return np.int32(value)
    if isinstance(value, np.ndarray) and value.dtype.kind in "iu" and _fits_int32(value):
        return value.astype(np.int32)
    return value


def _source() -> str:
    """``biaxial <version>+<commit> (numba <version>)``."""
    from importlib.metadata import PackageNotFoundError, version

    try:
        numba = version("numba")
    except PackageNotFoundError:
        numba = "unknown"
    return f"biaxial {__version__}+{git_commit()} (numba {numba})"


def write_text(text: str, path: str | Path) -> None:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def csv_text(columns: Sequence[str], rows: Sequence[Mapping[str, Any]]) -> str:
    """CSV text of ``rows`` (mappings of column -> value) under a header of ``columns``: full
    precision, NaN/None as empty fields (tables, fit.csv)."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(columns)
    for row in rows:
        values = [row.get(c) for c in columns]
        writer.writerow(["" if v is None or (isinstance(v, float) and math.isnan(v)) else v
                         for v in values])
    return buffer.getvalue()


def write_texts(texts: Mapping[str | Path, str]) -> None:
    """Write several text files that belong together (a table's .md and .csv): all temporary
    files first, then the renames, so a failure before the renames leaves none of them."""
    with contextlib.ExitStack() as stack:
        temporaries = {Path(path): stack.enter_context(atomic_path(path)) for path in texts}
        for path, text in texts.items():
            temporaries[Path(path)].write_text(text)


@contextlib.contextmanager
def _reading_netcdf(path: Path, what: str) -> Iterator[None]:
    """Around a netCDF reader: the file must exist, and any failure of the reader becomes an
    :class:`InputFileError` naming the file and the cause."""
    check_input_file(path, what)
    try:
        yield
    except Exception as exc:  # netCDF4/h5 raise many types for a malformed file
        cause = (exc.strerror or str(exc)) if isinstance(exc, OSError) else str(exc)
        cause = " ".join(cause.split())
        raise InputFileError(f"{what} file {str(path)!r} is not a readable netCDF file ({cause})") from None


def check_input_file(path: Path, what: str) -> None:
    """``path`` is a regular file; InputFileError saying what it is otherwise (missing, a
    folder, a device such as /dev/null)."""
    if path.is_file():
        return
    if not path.exists():
        kind = "does not exist"
    elif path.is_dir():
        kind = "is a folder, not a file"
    else:
        kind = "is not a regular file (a device, a pipe or a socket)"
    raise InputFileError(f"{what} file {str(path)!r} {kind}")


def _decoded_netcdf_attrs(attrs: dict[str, Any], path: Path, what: str) -> dict[str, Any]:
    """:func:`decode_attrs` of a netCDF file's global attributes, its errors naming the file."""
    try:
        return decode_attrs(attrs)
    except InputFileError as exc:
        raise InputFileError(f"{what} file {str(path)!r}: {exc}") from None


def check_holds(names: Sequence[str], held: Any, path: str | Path, what: str) -> None:
    """InputFileError naming the ``what`` file ``path`` and each of ``names`` that ``held``
    (the names of its variables and attributes) lacks."""
    missing = [name for name in dict.fromkeys(names) if name not in held]
    if missing:
        raise InputFileError(f"{what} file {str(path)!r} lacks {', '.join(missing)}")


def open_netcdf(path: str | Path, what: str, required: tuple[str, ...] = ()) -> Any:
    """Load a netCDF file fully into memory, its attributes decoded (:func:`decode_attrs`:
    dotted parameter names as attributes), checking that it holds ``required`` variables or
    attributes.

    Raises :class:`InputFileError` naming the file and the cause.
    """
    import xarray as xr

    path = Path(path)
    with _reading_netcdf(path, what), NETCDF_LOCK, xr.open_dataset(path, engine="netcdf4") as ds:
        dataset = ds.load()
    dataset.attrs = _decoded_netcdf_attrs(dataset.attrs, path, what)
    for dim in list(dataset.dims):
        label = f"{dim}{LABEL_SUFFIX}"
        if dim not in dataset.variables and label in dataset.coords and dataset[label].dims == (dim,):
            dataset = dataset.rename_vars({label: dim})
            if dim not in dataset.indexes:
                dataset = dataset.set_xindex(dim)
    check_holds(required, {*dataset.variables, *dataset.attrs}, path, what)
    return dataset


def read_netcdf(path: str | Path, what: str, variables: tuple[str, ...] = (),
                required: tuple[str, ...] = (), variables_required: bool = True
                ) -> tuple[dict[str, np.ndarray], dict[str, Any]]:
    """The ``variables`` (arrays) and the decoded global attributes (:func:`decode_attrs`) of
    a netCDF file, read with netCDF4 alone: no xarray import, for the engine's start-up (a
    packing's particles, a run's ``wall_seconds``). Every name of ``required`` (and of
    ``variables``, unless not ``variables_required``: then the arrays hold those the file
    has) must be a variable or an attribute of the file.

    Raises :class:`InputFileError` naming the file and the cause.
    """
    import netCDF4

    path = Path(path)
    with _reading_netcdf(path, what), NETCDF_LOCK, netCDF4.Dataset(path) as nc:
        nc.set_auto_mask(False)
        attrs = {name: nc.getncattr(name) for name in nc.ncattrs()}
        names = set(nc.variables)
        arrays = {name: np.asarray(nc.variables[name][...]) for name in variables if name in names}
    attrs = _decoded_netcdf_attrs(attrs, path, what)
    wanted = (*variables, *required) if variables_required else required
    check_holds(wanted, {*names, *attrs}, path, what)
    return arrays, attrs


# A packing file's per-particle variables: name -> (units, long_name).
PACKING_VARIABLES = {
    "x": ("m", "x position"),
    "y": ("m", "y position"),
    "r": ("m", "radius"),
    "vx": ("m/s", "x peculiar velocity"),
    "vy": ("m/s", "y peculiar velocity"),
}


@dataclass(frozen=True)
class PackingFile:
    """A packing file as read once (:func:`read_packing_file`): its per-particle arrays (none
    for a failure record) and its decoded attributes."""

    path: Path
    arrays: dict[str, np.ndarray]
    attrs: dict[str, Any]


def read_packing_file(path: str | Path) -> PackingFile:
    """A packing file's ``PACKING_VARIABLES`` and attributes, in one reading; InputFileError
    for a file netCDF cannot read. What the arrays must hold is checked where they become a
    state (``biaxial.dem.state.packing_state``), so that a failure record reads too."""
    arrays, attrs = read_netcdf(path, "packing", variables=tuple(PACKING_VARIABLES),
                                variables_required=False)
    return PackingFile(Path(path), arrays, attrs)


def read_yaml_mapping(path: str | Path, what: str, required: tuple[str, ...] = ()) -> dict[str, Any]:
    """A YAML file holding a mapping with the ``required`` keys; InputFileError naming the
    file and the cause (for invalid YAML or a duplicate key: the line) otherwise."""
    import yaml

    path = Path(path)
    try:
        content = parse_yaml(path.read_text())
    except OSError as exc:
        raise InputFileError(f"cannot read {what} {str(path)!r}: {exc.strerror or exc}") from None
    except yaml.YAMLError as exc:
        raise InputFileError(f"{what} {str(path)!r} is not valid YAML: {yaml_error(exc)}") from None
    if not isinstance(content, dict):
        raise InputFileError(f"{what} {str(path)!r} does not hold a mapping")
    missing = [key for key in required if key not in content]
    if missing:
        raise InputFileError(f"{what} {str(path)!r} lacks {', '.join(repr(k) for k in missing)}")
    return content


def _unique_keys(pairs: list[tuple[str, Any]]) -> dict[str, Any]:
    """A JSON object's pairs as a dict; ValueError naming a key given twice."""
    keys = [key for key, _ in pairs]
    twice = sorted({key for key in keys if keys.count(key) > 1})
    if twice:
        raise ValueError(f"duplicate key {twice[0]!r}")
    return dict(pairs)


def read_config_file(path: str | Path) -> dict[str, Any]:
    """A workflow config file read as Snakemake reads it (JSON, else YAML), by loaders that
    refuse a key given twice in a mapping (Snakemake's keep the last one silently);
    InputFileError naming the file, the key and, in YAML, the line."""
    path = Path(path)
    try:
        return json.loads(path.read_text(), object_pairs_hook=_unique_keys)
    except json.JSONDecodeError:
        pass  # not JSON: YAML
    except OSError as exc:
        raise InputFileError(f"cannot read config file {str(path)!r}: {exc.strerror or exc}") from None
    except ValueError as exc:
        raise InputFileError(f"config file {str(path)!r}: {exc}") from None
    return read_yaml_mapping(path, "config file")


@cache
def git_commit() -> str:
    """Commit of the source tree the package runs from, or 'unknown'."""
    here = Path(__file__).resolve().parent
    try:
        out = subprocess.run(
            ["git", "rev-parse", "--short=12", "HEAD"], cwd=here, capture_output=True,
            text=True, timeout=5, check=True,
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--untracked-files=no"], cwd=here,
            capture_output=True, text=True, timeout=5, check=True,
        )
    except (OSError, subprocess.SubprocessError):
        return "unknown"
    return out.stdout.strip() + ("-dirty" if dirty.stdout.strip() else "")


def provenance() -> dict[str, str]:
    """``biaxial_version`` (package version + git commit) and ``numba_version`` attributes."""
    import numba

    return {"biaxial_version": f"{__version__}+{git_commit()}", "numba_version": numba.__version__}
