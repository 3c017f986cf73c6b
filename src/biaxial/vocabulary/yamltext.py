"""YAML text as Python objects, the one parser of the project's YAML (the parameter schema,
config files, ``--set`` values), and its errors worded as one line."""

from __future__ import annotations

from functools import cache
from typing import Any


def parse_yaml(text: str) -> Any:
    """YAML text as Python objects, by PyYAML's safe loader on libyaml where PyYAML has it: the
    same objects as ``yaml.safe_load``, parsed in C (every job reads the parameter schema; the
    time it saves is measured in docs/performance.md), except that a key given twice in one
    mapping is an error instead of the last value silently winning. Raises ``yaml.YAMLError`` on invalid
    YAML and on a duplicate key (:func:`yaml_error` words it as one line)."""
    import yaml

    return yaml.load(text, Loader=_yaml_loader())


@cache
def _yaml_loader() -> type:
    """PyYAML's safe loader (libyaml's where PyYAML has it) refusing duplicate mapping keys."""
    import yaml

    base = getattr(yaml, "CSafeLoader", yaml.SafeLoader)

    class UniqueKeyLoader(base):  # type: ignore[misc, valid-type]
        def construct_mapping(self, node: Any, deep: bool = False) -> dict[Any, Any]:
            first: dict[Any, Any] = {}
            for key_node, _ in node.value:
                if key_node.tag == "tag:yaml.org,2002:merge":
                    continue  # '<<' merges another mapping; its keys may be overridden
                key = self.construct_object(key_node, deep=True)
                try:
                    earlier = first.setdefault(key, key_node.start_mark)
                except TypeError:  # an unhashable key: the base constructor reports it
                    continue
                if earlier is not key_node.start_mark:
                    raise yaml.constructor.ConstructorError(
                        None, None, f"duplicate key {key!r} (first given on line {earlier.line + 1})",
                        key_node.start_mark)
            return super().construct_mapping(node, deep=deep)

    return UniqueKeyLoader


def yaml_error(exc: Exception) -> str:
    """A ``yaml.YAMLError`` as one line: 'line L, column C: problem' where PyYAML marks the
    place, else its message on one line."""
    mark = getattr(exc, "problem_mark", None)
    problem = getattr(exc, "problem", None)
    if mark is None or problem is None:
        return " ".join(str(exc).split())
    context = getattr(exc, "context", None)
    where = f"line {mark.line + 1}, column {mark.column + 1}"
    return f"{where}: {problem}" + (f" ({context})" if context else "")
