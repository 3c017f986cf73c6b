"""Atomic writes: all or nothing, with the usual file mode."""

import os
import stat

import pytest

from biaxial import files
from biaxial.errors import InputFileError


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
    broken.write_text("a: [1\n")
    with pytest.raises(InputFileError, match="cannot read thing"):
        files.read_yaml_mapping(broken, "thing")
    listed = tmp_path / "list.yaml"
    listed.write_text("- 1\n")
    with pytest.raises(InputFileError, match="does not hold a mapping"):
        files.read_yaml_mapping(listed, "thing")
