"""The package's layers: every import between its top-level modules and packages (at module
level and inside functions) runs down ``biaxial.LAYERS``; the exceptions still to remove are
listed below, each with its reason, so that a new upward import or circle fails."""

from __future__ import annotations

import ast
import itertools
from pathlib import Path

import pytest

import biaxial
from biaxial import LAYERS

# (importing module, imported module) -> why the arrow still runs up.
KNOWN_UPWARD = {
}


def module_name(path: Path, root: Path, package: str) -> str:
    """Dotted name of the module at ``path`` in the package whose folder is ``root``."""
    parts = [package, *path.relative_to(root).with_suffix("").parts]
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports(root: Path, package: str) -> set[tuple[str, str, int]]:
    """(importing module, imported module, line) of every import of ``package`` in the
    modules under ``root``, wherever it stands in the module; ``from package.x import y``
    names ``package.x.y`` when that is a module, else ``package.x``."""
    modules = {module_name(path, root, package) for path in root.rglob("*.py")}
    found = set()
    for path in sorted(root.rglob("*.py")):
        name = module_name(path, root, package)
        here = name if path.name == "__init__.py" else name.rpartition(".")[0]
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [alias.name for alias in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:
                    anchor = here.split(".")[: len(here.split(".")) - node.level + 1]
                    base = ".".join([*anchor, *([node.module] if node.module else [])])
                targets = [f"{base}.{alias.name}" if f"{base}.{alias.name}" in modules else base
                           for alias in node.names]
            else:
                continue
            found |= {(name, target, node.lineno) for target in targets
                      if target == package or target.startswith(package + ".")}
    return found


def unit(module: str) -> str | None:
    """The top-level module or package of a dotted name (None: the root package)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def upward(found: set[tuple[str, str, int]], layers: tuple[str, ...]) -> set[tuple[str, str]]:
    """(importing, imported module) of the imports between two units that do not run down
    ``layers``; an import from or of a unit that ``layers`` does not place counts as upward."""
    rank = {name: index for index, name in enumerate(layers)}
    wrong = set()
    for source, target, _ in found:
        low, high = unit(target), unit(source)
        if low is None or low == high:
            continue
        if high is None or rank.get(low, len(layers)) >= rank.get(high, -1):
            wrong.add((source, target))
    return wrong


ROOT = Path(biaxial.__file__).parent
FOUND = imports(ROOT, "biaxial")


def test_every_top_level_module_and_package_has_its_layer():
    units = {path.stem for path in ROOT.glob("*.py") if path.stem != "__init__"}
    units |= {path.name for path in ROOT.iterdir() if (path / "__init__.py").is_file()}
    assert sorted(units - set(LAYERS)) == []
    assert sorted(set(LAYERS) - units) == []
    assert len(set(LAYERS)) == len(LAYERS)


def test_imports_run_down_the_layers_but_for_the_listed_exceptions():
    assert sorted(upward(FOUND, LAYERS) - set(KNOWN_UPWARD)) == []


def test_every_listed_exception_still_exists():
    assert sorted(set(KNOWN_UPWARD) - upward(FOUND, LAYERS)) == []


def test_the_circles_are_those_of_the_listed_exceptions():
    arrows = {(unit(source), unit(target)) for source, target, _ in FOUND
              if unit(target) and unit(target) != unit(source)}
    circles = {frozenset(pair) for pair in itertools.permutations(LAYERS, 2)
               if pair in arrows and pair[::-1] in arrows}
    excepted = {frozenset((unit(source), unit(target))) for source, target in KNOWN_UPWARD}
    assert sorted(map(sorted, circles - excepted)) == []


@pytest.fixture
def toy(tmp_path: Path) -> Path:
    """A package ``toy`` with layers (base, top): top imports base; base imports top inside a
    function, by a relative import."""
    root = tmp_path / "toy"
    (root / "top").mkdir(parents=True)
    (root / "__init__.py").write_text("")
    (root / "base.py").write_text("def late():\n    from .top import things\n    return things\n")
    (root / "top" / "__init__.py").write_text("from toy import base\n")
    (root / "top" / "things.py").write_text("import toy.base\nfrom toy.top import other\n")  # not a module
    return root


def test_the_walk_finds_function_level_and_relative_imports(toy):
    found = imports(toy, "toy")
    assert {(source, target) for source, target, _ in found} == {
        ("toy.base", "toy.top.things"), ("toy.top", "toy.base"),
        ("toy.top.things", "toy.base"), ("toy.top.things", "toy.top")}
    assert upward(found, ("base", "top")) == {("toy.base", "toy.top.things")}
    assert upward(found, ("top", "base")) == {("toy.top", "toy.base"), ("toy.top.things", "toy.base")}
    assert upward(found, ("base",)) == upward(found, ("base", "top")) | upward(found, ("top", "base"))
