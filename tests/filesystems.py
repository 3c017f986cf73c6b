"""Small real file systems for tests of output failures: a full tmpfs and a read-only one.

Mounting needs root and a working ``mount``; where either is missing the tests skip.
"""

import contextlib
import os
import shutil
import subprocess
from pathlib import Path

import pytest


@contextlib.contextmanager
def mounted_tmpfs(directory: Path, options: str):
    """A small tmpfs at ``directory`` (needs root and a working ``mount``; skips otherwise)."""
    directory.mkdir()
    if os.geteuid() != 0 or shutil.which("mount") is None:
        pytest.skip("mounting a tmpfs needs root and mount(8)")
    result = subprocess.run(["mount", "-t", "tmpfs", "-o", options, "tmpfs", str(directory)],
                            capture_output=True, text=True)
    if result.returncode != 0:
        pytest.skip(f"cannot mount a tmpfs here: {result.stderr.strip()}")
    try:
        yield directory
    finally:  # lazily: after a failed write the HDF5 library may keep its (deleted) file open
        subprocess.run(["umount", "-l", str(directory)], capture_output=True)


FULL = "size=16k"  # options of a file system that a few kB fill
READ_ONLY = "ro,size=16k"
