"""File handling shared by all stages: atomic writes, checked reads, provenance attributes.

Every writer goes through :func:`atomic_path` (``write_netcdf``, ``write_text``,
``write_texts``, the figures, the database), so every output failure is reported the same
way: :class:`~biaxial.errors.OutputFileError` (exit code 5), one line naming the file and the
cause, and neither the file nor a temporary one left behind.
"""

from __future__ import annotations

import contextlib
import os
import subprocess
import tempfile
from collections.abc import Iterator, Mapping
from functools import cache
from pathlib import Path
from typing import Any

from biaxial import __version__
from biaxial.errors import InputFileError, OutputFileError

NEARLY_FULL_BYTES = 64 * 1024  # less free space than this counts as a full file system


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
    created) and a temporary file can be made in it; OutputFileError otherwise."""
    with contextlib.suppress(OSError):
        _temporary(Path(path)).unlink()


def write_netcdf(dataset: Any, path: str | Path) -> None:
    """Write an xarray Dataset to netCDF atomically (temporary file, then rename).

    The netCDF library reports a full disk or a failed write as ``RuntimeError: NetCDF: ...``;
    that too becomes :class:`OutputFileError` naming the file.
    """
    path = Path(path)
    with atomic_path(path) as tmp:
        try:
            dataset.to_netcdf(tmp)
        except RuntimeError as exc:
            if not str(exc).startswith("NetCDF:"):
                raise
            raise OutputFileError(output_failure(path, exc)) from None


def write_text(text: str, path: str | Path) -> None:
    """Write a text file atomically."""
    with atomic_path(path) as tmp:
        tmp.write_text(text)


def write_texts(texts: Mapping[str | Path, str]) -> None:
    """Write several text files that belong together (a table's .md and .csv): all temporary
    files first, then the renames, so a failure before the renames leaves none of them."""
    with contextlib.ExitStack() as stack:
        temporaries = {Path(path): stack.enter_context(atomic_path(path)) for path in texts}
        for path, text in texts.items():
            temporaries[Path(path)].write_text(text)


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
