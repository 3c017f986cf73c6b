"""The run parameters' names, types, ranges, units and defaults: the parameter schema
``params.schema.yaml`` (in the ``biaxial.params`` folder), read here once."""

from __future__ import annotations

from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

from biaxial.vocabulary.yamltext import parse_yaml

SCHEMA_RESOURCE = "params.schema.yaml"


def _resource() -> Any:
    """The schema file as a package resource (without importing ``biaxial.params``)."""
    return resources.files("biaxial") / "params" / SCHEMA_RESOURCE


@cache
def schema() -> dict[str, Any]:
    """The JSON schema of the run parameters (``params.schema.yaml``)."""
    return parse_yaml(_resource().read_text())


def schema_path() -> Path:
    """Filesystem path of the parameter schema (for ``$ref`` from the workflow schema)."""
    return Path(str(_resource()))


def defaults() -> dict[str, Any]:
    """All parameters at their default values (the paper's Table 1 and documented choices)."""
    return {key: spec["default"] for key, spec in schema()["properties"].items()}


def describe(key: str) -> str:
    """One-line description (with unit) of a parameter."""
    return schema()["properties"][key]["description"]
