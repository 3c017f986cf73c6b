"""Options of the fits (``biaxial fit``), in a module light enough for the command line.

Every field of :class:`FitSettings` carries its help text and its valid values in its
metadata. That is the one definition: ``biaxial fit`` builds its options from the fields
(``--shear-window`` for ``shear_window``, same defaults and help), ``FitSettings`` checks
every value on construction (:class:`ParameterError` naming the option), and
:func:`json_schema` gives the same names and ranges as a JSON schema for configuration
files (the workflow's ``fit:`` block).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field, fields
from typing import Any

from biaxial.errors import ParameterError


def _option(default: Any, help: str, *, minimum: float | None = None,
            maximum: float | None = None, exclusive_minimum: float | None = None,
            choices: tuple[int, ...] | None = None, metavar: tuple[str, ...] | None = None
            ) -> Any:
    metadata = {"help": help, "minimum": minimum, "maximum": maximum,
                "exclusive_minimum": exclusive_minimum, "choices": choices, "metavar": metavar}
    return field(default=default, metadata=metadata)


@dataclass(frozen=True)
class FitSettings:
    """Fit windows and bootstrap options (their meaning: ``biaxial.fit``).

    Fractions are of the final eps_v (``bulk_window``) or of max |gamma| (``plateau_*``,
    ``anisotropy_end``); ``shear_window`` is an absolute |gamma|.
    """

    bulk_window: tuple[float, float] = _option(
        (0.0, 1.0), "eps_v range of the 2B line, as fractions of the final eps_v",
        minimum=0.0, maximum=1.0, metavar=("LOW", "HIGH"))
    shear_window: float = _option(2e-3, "|gamma| <= this for the initial slope 2G S0",
                                  exclusive_minimum=0.0)
    shear_slope_degree: int = _option(2, "polynomial degree fitted to tau(gamma) in the shear "
                                      "window", choices=(1, 2))
    plateau_fraction: float = _option(0.3, "length of the s_max range, as a fraction of max "
                                      "|gamma|", exclusive_minimum=0.0, maximum=1.0)
    plateau_end: float = _option(0.8, "end of the s_max range, as a fraction of max |gamma| "
                                 "(before the ramp comes to rest)", exclusive_minimum=0.0,
                                 maximum=1.0)
    anisotropy_end: float = _option(0.8, "end of the eq. 21 fit range, as a fraction of max "
                                    "|gamma|", exclusive_minimum=0.0, maximum=1.0)
    plateau_tolerance: float = _option(0.1, "largest change of tau/sigma_v over the plateau "
                                       "range, relative to its level", exclusive_minimum=0.0)
    min_points: int = _option(5, "fewest samples a fit window must hold", minimum=2)
    min_beta_gamma: float = _option(3.0, "smallest beta_A |gamma_max| at which A_max and "
                                    "beta_A count as separately identified",
                                    exclusive_minimum=0.0)
    shear_directions: int = _option(
        1, "pure-shear runs of each packing the shear fits pool: 1, the shear (x compressed); "
        "2, also its mirror image (protocol mirrored_shear, y compressed), its gamma, tau and "
        "anisotropy sign-flipped, a packing's two resampled together", choices=(1, 2))
    n_bootstrap: int = _option(200, "bootstrap resamples of the realizations", minimum=1)
    bootstrap_seed: int = _option(20240611, "seed of the bootstrap random generator",
                                  minimum=0)

    def __post_init__(self) -> None:
        for spec in fields(self):
            object.__setattr__(self, spec.name, _checked(spec, getattr(self, spec.name)))
        low, high = self.bulk_window
        if not low < high:
            raise ParameterError(f"fit option 'bulk_window' (--bulk-window) needs LOW < HIGH, "
                                 f"got {low:g} {high:g}")
        if self.plateau_fraction > self.plateau_end:
            raise ParameterError(
                f"fit options 'plateau_fraction' = {self.plateau_fraction:g} and 'plateau_end' "
                f"= {self.plateau_end:g}: the s_max range must start at or after gamma = 0 "
                "(fraction <= end)")

    @classmethod
    def from_options(cls, options: Mapping[str, Any]) -> FitSettings:
        """Settings from a mapping of option names (a config's ``fit:`` block); an unknown
        name is a :class:`ParameterError` listing the known ones."""
        known = option_names()
        unknown = sorted(set(options) - set(known))
        if unknown:
            raise ParameterError(f"fit: unknown option {unknown[0]!r} "
                                 f"(known: {', '.join(known)})")
        values = dict(options)
        if "bulk_window" in values:  # a YAML list
            values["bulk_window"] = tuple(values["bulk_window"])
        return cls(**values)


def option_names() -> tuple[str, ...]:
    """The field names of :class:`FitSettings`, in their order."""
    return tuple(spec.name for spec in fields(FitSettings))


def flag(name: str) -> str:
    """The command-line option of a field: ``shear_window`` -> ``--shear-window``."""
    return "--" + name.replace("_", "-")


def valid_range(name: str) -> str:
    """The valid values of a field in words, e.g. '> 0 and <= 1' ('' if unrestricted)."""
    meta = next(spec.metadata for spec in fields(FitSettings) if spec.name == name)
    if meta["choices"] is not None:
        return "one of " + ", ".join(map(str, meta["choices"]))
    bounds = [f"{word} {meta[key]:g}" for key, word in (
        ("minimum", ">="), ("exclusive_minimum", ">"), ("maximum", "<=")) if meta[key] is not None]
    return " and ".join(bounds)


def _checked(spec: Any, value: Any) -> Any:
    """``value`` of field ``spec`` in its type (tuple, int or float), or ParameterError."""
    name = f"fit option {spec.name!r} ({flag(spec.name)})"
    meta = spec.metadata
    default = spec.default
    if isinstance(default, tuple):
        if isinstance(value, str | bytes) or not hasattr(value, "__len__") or len(value) != len(default):
            raise ParameterError(f"{name} needs {len(default)} numbers, got {value!r}")
        return tuple(_number(name, item, float, meta) for item in value)
    return _number(name, value, type(default), meta)


def _number(name: str, value: Any, kind: type, meta: Mapping[str, Any]) -> Any:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise ParameterError(f"{name} must be a number, got {value!r}")
    if kind is int:
        if not float(value).is_integer():
            raise ParameterError(f"{name} must be an integer, got {value!r}")
        value = int(value)
    else:
        value = float(value)
        if not math.isfinite(value):
            raise ParameterError(f"{name} must be finite, got {value!r}")
    if meta["choices"] is not None and value not in meta["choices"]:
        raise ParameterError(f"{name} must be one of {', '.join(map(str, meta['choices']))}, "
                             f"got {value!r}")
    if meta["minimum"] is not None and value < meta["minimum"]:
        raise ParameterError(f"{name} must be >= {meta['minimum']:g}, got {value!r}")
    if meta["exclusive_minimum"] is not None and value <= meta["exclusive_minimum"]:
        raise ParameterError(f"{name} must be > {meta['exclusive_minimum']:g}, got {value!r}")
    if meta["maximum"] is not None and value > meta["maximum"]:
        raise ParameterError(f"{name} must be <= {meta['maximum']:g}, got {value!r}")
    return value


def json_schema() -> dict[str, Any]:
    """A JSON schema (draft 2020-12) of a mapping of fit options: the field names, their
    types and ranges, descriptions from the help; no other keys. The cross-option rules
    (LOW < HIGH, plateau_fraction <= plateau_end) are checked by ``FitSettings`` itself."""
    properties: dict[str, Any] = {}
    for spec in fields(FitSettings):
        meta = spec.metadata
        number: dict[str, Any] = {"type": "integer" if type(spec.default) is int else "number"}
        for key, word in (("minimum", "minimum"), ("maximum", "maximum"),
                          ("exclusive_minimum", "exclusiveMinimum")):
            if meta[key] is not None:
                number[word] = meta[key]
        if meta["choices"] is not None:
            number = {"enum": list(meta["choices"])}
        if isinstance(spec.default, tuple):
            entry = {"type": "array", "items": number, "minItems": len(spec.default),
                     "maxItems": len(spec.default)}
        else:
            entry = number
        properties[spec.name] = {"description": meta["help"], **entry,
                                 "default": list(spec.default) if isinstance(spec.default, tuple)
                                 else spec.default}
    return {"type": "object", "additionalProperties": False, "properties": properties}
