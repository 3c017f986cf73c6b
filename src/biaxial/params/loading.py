"""Run parameters: defaults, loading, overriding and validation.

All parameters live in one flat, dotted namespace (``k``, ``isotropic.strain``, ...). Their
types, ranges, units and defaults are defined once, in ``params.schema.yaml`` (beside this
module, read by ``biaxial.vocabulary.parameters``); config files may write them flat
(``isotropic.strain: 0.01``) or nested (``isotropic: {strain: 0.01}``).
Everything is validated before any expensive work starts; errors name the offending key.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from pathlib import Path
from typing import Any

import yaml

from biaxial.errors import InputFileError, ParameterError
from biaxial.vocabulary.parameters import defaults, schema
from biaxial.vocabulary.yamltext import parse_yaml, yaml_error


def flatten(mapping: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Flatten nested mappings to dotted keys: ``{"shear": {"strain": 1}} -> {"shear.strain": 1}``."""
    flat: dict[str, Any] = {}
    for key, value in mapping.items():
        dotted = f"{prefix}{key}"
        if isinstance(value, Mapping):
            flat.update(flatten(value, prefix=f"{dotted}."))
        else:
            flat[dotted] = value
    return flat


def validate(params: Mapping[str, Any]) -> dict[str, Any]:
    """Check a flat parameter mapping against the schema and cross-field rules.

    Returns a complete parameter set (defaults filled in, integers as ``int``). Raises
    :class:`ParameterError` naming the first offending key.
    """
    import jsonschema

    flat = flatten(params)
    props = schema()["properties"]
    unknown = sorted(set(flat) - set(props))
    if unknown:
        raise ParameterError(f"unknown parameter {unknown[0]!r}")
    full = defaults()
    full.update(flat)
    full["custom.segments"] = canonical_segments(full["custom.segments"])
    for key, value in full.items():
        if isinstance(value, str):  # YAML 1.1 reads 2e4 (no dot) as a string
            try:
                full[key] = value = float(value)
            except ValueError:
                pass
        if isinstance(value, bool):
            raise ParameterError(f"parameter {key!r}: expected a number, got {value!r}")
        if isinstance(value, float) and not math.isfinite(value):
            raise ParameterError(f"parameter {key!r}: {value!r} is not finite")
        if props[key]["type"] == "integer" and isinstance(value, float) and value.is_integer():
            full[key] = int(value)
    validator = jsonschema.Draft202012Validator(schema())
    for error in sorted(validator.iter_errors(full), key=lambda e: list(e.path)):
        key = error.path[0] if error.path else "?"
        raise ParameterError(f"parameter {key!r}: {error.message}")
    for key in props:
        if props[key]["type"] == "number":
            full[key] = float(full[key])
    if full["r_min"] >= full["r_max"]:
        raise ParameterError(
            f"parameters 'r_min' and 'r_max': r_min = {full['r_min']} must be below r_max = {full['r_max']}"
        )
    check_paths(full)
    from biaxial.params.limits import check_parameter_set

    check_parameter_set(full)
    return full


def canonical_segments(spec: Any) -> str:
    """``custom.segments`` as canonical JSON (sorted keys, no spaces; "" for none), from a list
    of mappings or its YAML/JSON text, so that a point's id does not depend on its spelling."""
    import json

    if isinstance(spec, str):
        try:
            spec = parse_yaml(spec) if spec.strip() else []
        except yaml.YAMLError as exc:
            raise ParameterError(f"parameter 'custom.segments': not valid YAML ({yaml_error(exc)})") from None
    if not isinstance(spec, list) or not all(isinstance(item, Mapping) for item in spec):
        raise ParameterError(f"parameter 'custom.segments': expected a list of segment mappings, got {spec!r}")
    return json.dumps(spec, sort_keys=True, separators=(",", ":")) if spec else ""


def check_paths(full: Mapping[str, Any]) -> None:
    """Every path protocol's path can be followed (``vocabulary.strain_paths.preset_path``: positive
    durations, no stress hold on both axes, positive stress targets); the custom path when
    ``custom.segments`` lists any. ParameterError naming the key otherwise."""
    from biaxial.vocabulary.protocols import PATH_PROTOCOLS
    from biaxial.vocabulary.strain_paths import preset_path

    protocols = [*PATH_PROTOCOLS, *(["custom"] if full["custom.segments"] else [])]
    for protocol in protocols:
        try:
            preset_path(protocol, full)
        except ValueError as exc:
            key = "custom.segments" if protocol == "custom" else f"{protocol}.*"
            raise ParameterError(f"parameter {key!r}: {exc}") from None


# FIRE's constants that are parameters (quasistatic.*), by default Guenole et al.'s published ones
FIRE_TUNING = ("quasistatic.fire_alpha0", "quasistatic.fire_delay")
# What `biaxial prepare` reads, whatever the method; the method adds its own settings.
_PREPARATION_COMMON = ("n_particles", "r_min", "r_max", "density", "k", "p0", "verlet_skin",
                       "prepare.method", "prepare.packing_fraction", "prepare.pressure_tol",
                       "prepare.shear_tol")
_PREPARATION_METHOD = {
    "walls": ("gamma_p", "gamma_b", "gamma_w", "wall_mass", "prepare.dt_fraction",
              "prepare.kinetic_tol", "prepare.check_interval", "prepare.max_time"),
    "minimise": ("quasistatic.force_tol", "quasistatic.max_iterations", "quasistatic.dt_max")
    + FIRE_TUNING,
}


def preparation_parameters(full: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters a packing depends on (a validated set in, a subset out); FIRE's tuning
    (:data:`FIRE_TUNING`) only where it is not at its default, so that the packings
    minimised before it was a parameter keep their ids.

    Points that agree on these share their packings: a protocol-only change (ramp duration,
    ramp time step, loading method, n_samples) never prepares again.
    """
    keys = _PREPARATION_COMMON + _PREPARATION_METHOD[full["prepare.method"]]
    default = defaults()
    return {key: full[key] for key in keys if key not in FIRE_TUNING or full[key] != default[key]}


def parse_value(text: str) -> Any:
    """Parse the VALUE of ``--set KEY=VALUE``: a Python number (``2e4`` too), else YAML."""
    for convert in (int, float):
        try:
            return convert(text)
        except ValueError:
            pass
    try:
        return parse_yaml(text)
    except yaml.YAMLError as exc:
        raise ParameterError(f"cannot parse value {text!r}: {yaml_error(exc)}") from None


def parse_overrides(items: Iterable[str]) -> dict[str, Any]:
    """Turn ``["k=5000", "shear.strain=0.05"]`` into a flat mapping."""
    overrides: dict[str, Any] = {}
    for item in items:
        key, sep, value = item.partition("=")
        if not sep or not key.strip():
            raise ParameterError(f"--set expects KEY=VALUE, got {item!r}")
        overrides[key.strip()] = parse_value(value.strip())
    return overrides


def read_config(path: str | Path) -> dict[str, Any]:
    """Read a YAML parameter file (flat or nested); its ``parameters:`` block if it has one.

    A workflow config (``config/config.yaml``) keeps run parameters under ``parameters:``
    beside ``seeds`` and ``studies``; a plain parameter file holds them at top level.
    """
    path = Path(path)
    try:
        content = parse_yaml(path.read_text())
    except OSError as exc:
        raise ParameterError(f"cannot read config file {str(path)!r}: {exc.strerror}") from None
    except yaml.YAMLError as exc:
        raise ParameterError(f"config file {str(path)!r} is not valid YAML: {yaml_error(exc)}") from None
    if content is None:
        return {}
    if not isinstance(content, Mapping):
        raise ParameterError(f"config file {str(path)!r} must hold a mapping of parameters")
    if "parameters" in content:
        content = content["parameters"] or {}
    return flatten(content)


def load(config: str | Path | None = None, overrides: Iterable[str] = ()) -> dict[str, Any]:
    """Defaults, then the config file, then ``--set`` overrides; validated."""
    params: dict[str, Any] = {}
    if config is not None:
        params.update(read_config(config))
    params.update(parse_overrides(overrides))
    return validate(params)


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, float) and isinstance(b, float):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    return a == b


def inherited_parameters(attrs: Mapping[str, Any], config: str | Path | None,
                         overrides: Iterable[str], packing: str | Path) -> dict[str, Any]:
    """The validated parameters of a run or a linear response of the packing whose decoded
    attributes are ``attrs`` (file ``packing``): its preparation parameters (those of
    :func:`preparation_parameters` that it records), then ``config`` and ``overrides`` on
    top, the defaults for everything else. Repeating a preparation parameter with the
    packing's value is fine; a different value is a ParameterError naming the key and both
    values; a packing recording invalid parameters, an InputFileError."""
    from biaxial.files import file_parameters

    recorded = file_parameters(attrs)
    try:
        as_prepared = validate(recorded)
    except ParameterError as exc:
        raise InputFileError(f"packing file {str(packing)!r} records invalid parameters "
                             f"({exc})") from None
    prepared = {key: as_prepared[key] for key in preparation_parameters(as_prepared)
                if key in recorded}
    explicit = read_config(config) if config is not None else {}
    explicit.update(parse_overrides(overrides))
    full = validate({**prepared, **explicit})
    for key, value in prepared.items():
        if key in explicit and not _same(full[key], value):
            raise ParameterError(
                f"parameter {key!r} = {full[key]!r} contradicts the packing {str(packing)!r}, "
                f"prepared with {key} = {value!r} (leave it out to take the packing's value)")
    return full
