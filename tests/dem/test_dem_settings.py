"""The engine takes typed settings (``biaxial.params.engine``), numbers and arrays: no module
of ``biaxial.dem`` reads the flat parameter mapping by its keys, nor hands it to the
vocabulary's functions that read it."""

from __future__ import annotations

import ast
from pathlib import Path

import biaxial.dem
from biaxial.vocabulary.parameters import schema

# the vocabulary's functions that take the flat parameter mapping
MAPPING_FUNCTIONS = {"time_step", "mean_diameter", "inertial_number", "preset_path",
                     "peak_inertial_number", "duration_at_inertial_number"}


def _is_parameter_key(node: ast.expr, keys: set[str]) -> bool:
    """A string constant naming a parameter (or any dotted key), or an f-string building a
    dotted key."""
    if isinstance(node, ast.Constant) and isinstance(node.value, str):
        return node.value in keys or "." in node.value
    if isinstance(node, ast.JoinedStr):
        return any(isinstance(part, ast.Constant) and "." in part.value for part in node.values)
    return False


def parameter_reads(source: str, keys: set[str]) -> list[tuple[int, str]]:
    """(line, what) of each read of the parameter mapping in ``source``: a subscript or
    ``.get`` by a parameter's key, or a call of a function of ``MAPPING_FUNCTIONS`` (by
    name or as ``scales.<name>``)."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Subscript) and _is_parameter_key(node.slice, keys):
            found.append((node.lineno, ast.unparse(node)))
        elif isinstance(node, ast.Call):
            func = node.func
            if (isinstance(func, ast.Attribute) and func.attr == "get" and node.args
                    and _is_parameter_key(node.args[0], keys)):
                found.append((node.lineno, ast.unparse(node)))
            name = (func.id if isinstance(func, ast.Name) else func.attr
                    if isinstance(func, ast.Attribute) and isinstance(func.value, ast.Name)
                    and func.value.id == "scales" else None)
            if name in MAPPING_FUNCTIONS:
                found.append((node.lineno, ast.unparse(node)))
    return found


def test_the_detector_finds_every_form_of_a_parameter_read():
    keys = set(schema()["properties"])
    source = ('a = p["k"]\nb = p.get("shear.duration")\nc = q[f"{protocol}.strain"]\n'
              'd = scales.time_step(p)\ne = preset_path("shear", p)\n'
              'f = measured["sigma_v"]\ng = settings.inertial_number(1.0)\nh = values.get("x")\n')
    assert [line for line, _ in parameter_reads(source, keys)] == [1, 2, 3, 4, 5]


def test_no_engine_module_reads_the_parameter_mapping():
    keys = set(schema()["properties"])
    root = Path(biaxial.dem.__file__).parent
    modules = sorted(root.glob("*.py"))
    assert {"protocols.py", "simulation.py", "state.py", "bench.py"} <= {m.name for m in modules}
    reads = [f"{path.name}:{line}: {what}" for path in modules
             for line, what in parameter_reads(path.read_text(), keys)]
    assert reads == []
