"""Study points: expanding the studies of a workflow config into parameter sets, and their ids.

A *point* is one complete, validated parameter set (defaults included). Its id is a stable
hash of that set, so the same point reached from two studies is simulated once, and changing
any parameter (a default included) gives a new id: results are never reused for other
parameters. A *study* is a named sweep over parameters, written in the workflow config as

    studies:
      paper: {}                                  # the base parameters alone
      stiffness: {k: [5000, 10000, 20000]}       # lists form a Cartesian product
      small_stiff: {n_particles: 250, k: [5000, 20000]}   # scalars are fixed overrides
      picked: {points: [{k: 5000}, {k: 20000, p0: 50}]}   # explicit points

Each point starts from the config's ``parameters:`` block, then the study's fixed values and
product values (or one explicit point) are applied on top.
"""

from __future__ import annotations

import hashlib
import itertools
import json
from collections.abc import Mapping, Sequence
from typing import Any

from biaxial import params
from biaxial.dem.box import PROTOCOLS  # noqa: F401 (points.PROTOCOLS is the workflow's list)
from biaxial.errors import ParameterError

ID_LENGTH = 12


def identity(full: Mapping[str, Any]) -> dict[str, Any]:
    """The part of a validated parameter set that a point's id hashes.

    Methods added after the first results leave the id of a point alone while they reproduce
    those results: ``loading`` is left out when dynamic, the minimiser's ``quasistatic.*``
    settings when nothing minimises (dynamic loading of a wall-prepared packing),
    ``prepare.method`` when it is the walls, and
    ``prepare.dt_fraction`` when it equals ``dt_fraction`` (one step for both, as before).
    Everything else, defaults included, is hashed.
    """
    kept = dict(full)
    if kept["loading"] == "dynamic" and kept["prepare.method"] == "walls":
        for key in [k for k in kept if k.startswith("quasistatic.")]:
            del kept[key]
    if kept["loading"] == "dynamic":
        del kept["loading"]
    if kept["prepare.method"] == "walls":
        del kept["prepare.method"]
    if kept["prepare.dt_fraction"] == kept["dt_fraction"]:
        del kept["prepare.dt_fraction"]
    return kept


def point_id(parameters: Mapping[str, Any]) -> str:
    """Stable id of a parameter set: the first 12 hex digits of the SHA-256 of the canonical
    JSON of its :func:`identity`.

    The set is validated (and completed with defaults) first, so ``k: 10000`` and
    ``k: 10000.0`` and an omitted ``k`` at its default all give the same id.
    """
    full = params.validate(parameters)
    canonical = json.dumps(identity(full), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:ID_LENGTH]


def seed_list(seeds: int | Sequence[int]) -> list[int]:
    """The config's ``seeds``: a count n means seeds 1..n, a list is taken as given (sorted)."""
    if isinstance(seeds, bool):
        raise ParameterError(f"seeds: expected a count or a list of integers, got {seeds!r}")
    if isinstance(seeds, int):
        if seeds < 1:
            raise ParameterError(f"seeds: a count must be at least 1, got {seeds}")
        return list(range(1, seeds + 1))
    values = list(seeds)
    if not values or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in values):
        raise ParameterError(f"seeds: expected non-negative integers, got {values!r}")
    if len(set(values)) != len(values):
        raise ParameterError(f"seeds: duplicate seeds in {values!r}")
    return sorted(values)


def study_points(base: Mapping[str, Any], study: Mapping[str, Any] | None) -> list[dict[str, Any]]:
    """The flat, unvalidated parameter sets of one study (see the module docstring)."""
    study = dict(study or {})
    explicit = study.pop("points", None)
    fixed: dict[str, Any] = {}
    swept: dict[str, list[Any]] = {}
    for key, value in params.flatten(study).items():
        if isinstance(value, list):
            if not value:
                raise ParameterError(f"parameter {key!r}: an empty list sweeps over nothing")
            swept[key] = value
        else:
            fixed[key] = value
    combos = [dict(zip(swept, values, strict=True)) for values in itertools.product(*swept.values())]
    if explicit is not None:
        if swept:
            raise ParameterError(
                f"a study lists explicit 'points' and also sweeps {sorted(swept)}; use one of them"
            )
        combos = [params.flatten(point) for point in explicit]
    return [{**params.flatten(base), **fixed, **combo} for combo in combos]


def expand_studies(
    base: Mapping[str, Any], studies: Mapping[str, Mapping[str, Any] | None]
) -> tuple[dict[str, dict[str, Any]], dict[str, list[str]]]:
    """Validate every point of every study.

    Returns ``(points, members)``: ``points`` maps point id to its full parameter set,
    ``members`` maps study name to its point ids (in sweep order, without repeats). A bad
    parameter raises :class:`ParameterError` naming the study and the key.
    """
    points: dict[str, dict[str, Any]] = {}
    members: dict[str, list[str]] = {}
    for name, study in studies.items():
        ids: list[str] = []
        try:
            candidates = study_points(base, study)
        except ParameterError as exc:
            raise ParameterError(f"study {name!r}: {exc}") from None
        for number, candidate in enumerate(candidates, start=1):
            try:
                full = params.validate(candidate)
            except ParameterError as exc:
                raise ParameterError(f"study {name!r}, point {number}: {exc}") from None
            pid = point_id(full)
            points[pid] = full
            if pid not in ids:
                ids.append(pid)
        members[name] = ids
    return points, members
