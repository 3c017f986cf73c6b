"""File handling shared by all stages: atomic writes, checked reads, provenance attributes."""

from __future__ import annotations

import contextlib
import os
import subprocess
import tempfile
from collections.abc import Iterator
from functools import cache
from pathlib import Path
from typing import Any

from biaxial import __version__
from biaxial.errors import InputFileError


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it onto ``path`` only on success.

    A failed or killed writer leaves no file at ``path`` (at most a hidden ``.tmp`` file that
    the next successful write of the same target does not depend on).
    """
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    os.close(fd)
    tmp_path = Path(tmp)
    try:
        yield tmp_path
        os.chmod(tmp_path, 0o666 & ~_umask())  # mkstemp makes 0600; give the usual mode
        os.replace(tmp_path, path)
    finally:
        tmp_path.unlink(missing_ok=True)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def write_netcdf(dataset: Any, path: str | Path) -> None:
    """Write an xarray Dataset to netCDF atomically (temporary file, then rename)."""
    with atomic_path(path) as tmp:
        dataset.to_netcdf(tmp)


def write_text(text: str, path: str | Path) -> None:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def open_netcdf(path: str | Path, what: str, required: tuple[str, ...] = ()) -> Any:
    """Load a netCDF file fully into memory, checking that it holds ``required`` variables.

    Raises :class:`InputFileError` naming the file and the cause.
    """
    import xarray as xr

    path = Path(path)
    if not path.is_file():
        raise InputFileError(f"{what} file {str(path)!r} does not exist")
    try:
        with xr.open_dataset(path) as ds:
            dataset = ds.load()
    except Exception as exc:  # netCDF4/h5 raise many types for a malformed file
        raise InputFileError(f"{what} file {str(path)!r} is not a readable netCDF file ({exc})") from None
    missing = [name for name in required if name not in dataset.variables and name not in dataset.attrs]
    if missing:
        raise InputFileError(f"{what} file {str(path)!r} lacks {', '.join(missing)}")
    return dataset


def read_yaml_mapping(path: str | Path, what: str, required: tuple[str, ...] = ()) -> dict[str, Any]:
    """A YAML file holding a mapping with the ``required`` keys; InputFileError naming the
    file and the cause otherwise."""
    import yaml

    path = Path(path)
    try:
        content = yaml.safe_load(path.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise InputFileError(f"cannot read {what} {str(path)!r}: {exc}") from None
    if not isinstance(content, dict):
        raise InputFileError(f"{what} {str(path)!r} does not hold a mapping")
    missing = [key for key in required if key not in content]
    if missing:
        raise InputFileError(f"{what} {str(path)!r} lacks {', '.join(repr(k) for k in missing)}")
    return content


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
