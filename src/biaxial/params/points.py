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
      explore: {seeds: 8, wall_mass: [0.002, 0.05]}       # its own seeds (count or list)
      moduli: {protocols: [moduli]}              # protocols beyond the fitted two
      long: {shear.strain: 0.3, fit: {plateau_fraction: 0.6}}   # its own fit options

Each point starts from the config's ``parameters:`` block, then the study's fixed values and
product values (or one explicit point) are applied on top. Values may be written flat
(``shear.duration: 0.8``) or nested (``shear: {duration: 0.8}``). ``seeds`` in a study replaces
the config's ``seeds`` for that study. ``protocols`` lists what the study runs for its points
beyond isotropic compression and pure shear, which every point runs (the fit and the figures
need them): :data:`STUDY_PROTOCOLS`, e.g. ``moduli``, the linear response of each packing
(``biaxial moduli``). ``fit`` holds fit options of the study's own (``biaxial fit``'s, over the
config's ``fit:``), for a window that only its points have, such as a longer plateau.

Besides the point id, three identities follow from a study:

- :func:`preparation_id`: what a packing depends on (``params.preparation_parameters``), so
  points differing only in their protocol share their packings;
- :func:`seed_set_id`: the label of a seed set (``seeds-1-100`` for a range, else a hash), so an
  ensemble of 8 seeds never takes the place of a 100-seed one of the same point; a study with
  fit options of its own gets ``-fit-`` and their hash after it, so that its fit never takes
  the place of another study's fit of the same point and seeds;
- :func:`study_point_names`: a readable name of each point of a study, the parameters in which
  it differs from the study's base (``k=5000``, ``base`` for the base itself).
"""

from __future__ import annotations

import hashlib
import itertools
import json
import math
from collections.abc import Mapping, Sequence
from typing import Any

from biaxial import params
from biaxial.errors import ParameterError
from biaxial.params import limits
from biaxial.params.loading import FIRE_TUNING
from biaxial.vocabulary.protocols import PROTOCOLS  # points.PROTOCOLS is the workflow's list

ID_LENGTH = 12
SEED_HASH_LENGTH = 8
BASE_NAME = "base"
NAME_MAX = 120  # longer names (a point differing in many parameters) fall back to the id
# The protocols a study may add to the fitted two (its ``protocols:``); ``moduli`` is the
# linear response of each packing (``biaxial moduli``), one file of scalars per seed.
MODULI = "moduli"
STUDY_PROTOCOLS = (MODULI,)
# The keys of a study that are not parameters: its seeds, its protocols, its fit options.
STUDY_KEYS = ("seeds", "protocols", "fit")
PATH_PREFIXES = ("reversal.", "cyclic.", "biaxial.", "custom.", "hold.")  # settings of the path protocols


def identity(full: Mapping[str, Any]) -> dict[str, Any]:
    """The part of a validated parameter set that a point's id hashes.

    Methods added after the first results leave the id of a point alone while they reproduce
    those results: ``loading`` is left out when dynamic, the minimiser's ``quasistatic.*``
    settings when nothing minimises (dynamic loading of a wall-prepared packing),
    ``prepare.method`` when it is the walls,
    ``prepare.dt_fraction`` when it equals ``dt_fraction`` (one step for both, as before), and
    the settings of the paths beyond the fitted protocols (``reversal.*``, ``cyclic.*``,
    ``biaxial.*``, ``custom.*``, ``hold.*``: :data:`PATH_PREFIXES`) and FIRE's tuning
    (``params.loading.FIRE_TUNING``) each at its default. Everything else, defaults included, is hashed.
    """
    kept = dict(full)
    defaults = params.defaults()
    for key in [k for k in kept if (k.startswith(PATH_PREFIXES) or k in FIRE_TUNING) and kept[k] == defaults[k]]:
        del kept[key]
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


def point_id(full: Mapping[str, Any]) -> str:
    """Stable id of a validated parameter set (``params.validate``, which completes it with
    the defaults and normalises its numbers, so ``k: 10000``, ``k: 10000.0`` and an omitted
    ``k`` at its default give the same id): the first 12 hex digits of the SHA-256 of the
    canonical JSON of its :func:`identity`. Each point is validated once, where it is made.
    """
    canonical = json.dumps(identity(full), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:ID_LENGTH]


def _short_hash(value: Any, length: int) -> str:
    canonical = json.dumps(value, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(canonical.encode()).hexdigest()[:length]


def preparation_id(full: Mapping[str, Any]) -> str:
    """Stable id of a packing: the first 12 hex digits of the SHA-256 of the canonical JSON of
    :func:`biaxial.params.preparation_parameters` of a validated set.

    Two points with the same preparation id share their packing files; a change of a
    protocol parameter (ramp strain or duration, ``dt_fraction`` of the ramps, ``loading``,
    ``n_samples``, ``quasistatic.*`` of a wall preparation) leaves it alone.
    """
    return _short_hash(params.preparation_parameters(full), ID_LENGTH)


def seed_list(seeds: int | Sequence[int]) -> list[int]:
    """The config's ``seeds``: a count n means seeds 1..n, a list is taken as given (sorted);
    at most ``limits.MAX_SEEDS`` of them (checked before the list is made)."""
    if isinstance(seeds, bool):
        raise ParameterError(f"seeds: expected a count or a list of integers, got {seeds!r}")
    if isinstance(seeds, int):
        if seeds < 1:
            raise ParameterError(f"seeds: a count must be at least 1, got {seeds}")
        limits.check_seed_count(seeds)
        return list(range(1, seeds + 1))
    values = list(seeds)
    limits.check_seed_count(len(values))
    if not values or any(isinstance(s, bool) or not isinstance(s, int) or s < 0 for s in values):
        raise ParameterError(f"seeds: expected non-negative integers, got {values!r}")
    if len(set(values)) != len(values):
        raise ParameterError(f"seeds: duplicate seeds in {values!r}")
    return sorted(values)


def seed_set_id(seeds: int | Sequence[int], fit: Mapping[str, Any] | None = None) -> str:
    """Label of a seed set: ``seeds-<first>-<last>`` when it is a range of consecutive seeds
    (``seeds-1-100`` for a count of 100), else ``seeds-`` and 8 hex digits of the SHA-256 of
    the sorted list; with a study's own fit options ``fit`` (:func:`study_fit`, not empty),
    ``-fit-`` and 8 hex digits of the SHA-256 of their canonical JSON after it. Everything
    made from an ensemble lives under this label."""
    values = seed_list(seeds)
    if values == list(range(values[0], values[-1] + 1)):
        label = f"seeds-{values[0]}-{values[-1]}"
    else:
        label = f"seeds-{_short_hash(values, SEED_HASH_LENGTH)}"
    return f"{label}-fit-{_short_hash(dict(fit), SEED_HASH_LENGTH)}" if fit else label


def study_seeds(study: Mapping[str, Any] | None, default: int | Sequence[int]) -> list[int]:
    """The seeds of a study: its own ``seeds`` (a count or a list) or else ``default``."""
    study = study or {}
    return seed_list(study["seeds"] if "seeds" in study else default)


def study_protocols(study: Mapping[str, Any] | None) -> list[str]:
    """The protocols a study runs beyond the fitted two (its ``protocols``, in the order of
    :data:`STUDY_PROTOCOLS`; none by default). ParameterError naming an unknown one."""
    listed = (study or {}).get("protocols", [])
    for protocol in listed:
        if protocol not in STUDY_PROTOCOLS:
            fitted = " (run for every point)" if protocol in PROTOCOLS else ""
            raise ParameterError(f"protocols: {protocol!r} is not a protocol a study can add{fitted}; "
                                 f"choose from {', '.join(STUDY_PROTOCOLS)}")
    return [protocol for protocol in STUDY_PROTOCOLS if protocol in listed]


def study_fit(study: Mapping[str, Any] | None) -> dict[str, Any]:
    """A study's own fit options (its ``fit:`` mapping of ``biaxial fit`` option names, which
    the workflow checks over the config's ``fit:``); none by default. ParameterError if it is
    not a mapping."""
    fit = (study or {}).get("fit", {})
    if not isinstance(fit, Mapping):
        raise ParameterError(f"fit: a mapping of biaxial fit options, got {fit!r}")
    return dict(fit)


def _split(study: Mapping[str, Any] | None) -> tuple[list[Any] | None, dict[str, Any], dict[str, list[Any]]]:
    """A study's explicit points, fixed values and swept lists (flat keys; ``seeds``,
    ``protocols`` and ``fit`` aside)."""
    study = {key: value for key, value in (study or {}).items() if key not in STUDY_KEYS}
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
    if explicit is not None and swept:
        raise ParameterError(
            f"a study lists explicit 'points' and also sweeps {sorted(swept)}; use one of them")
    return explicit, fixed, swept


def study_points(base: Mapping[str, Any], study: Mapping[str, Any] | None) -> list[dict[str, Any]]:
    """The flat, unvalidated parameter sets of one study (see the module docstring); at most
    ``limits.MAX_STUDY_POINTS`` of them (checked before they are made)."""
    explicit, fixed, swept = _split(study)
    limits.check_study_size(len(explicit) if explicit is not None
                            else math.prod(len(values) for values in swept.values()))
    combos = [dict(zip(swept, values, strict=True)) for values in itertools.product(*swept.values())]
    if explicit is not None:
        combos = [params.flatten(point) for point in explicit]
    return [{**params.flatten(base), **fixed, **combo} for combo in combos]


def _name_value(value: Any) -> str:
    """A parameter value as written in a point name: 5000.0 -> '5000', 2e-05 -> '2e-05'."""
    if isinstance(value, float):
        text = repr(value)
        return text[:-2] if text.endswith(".0") else text
    return str(value)


def point_name(full: Mapping[str, Any], base: Mapping[str, Any]) -> str:
    """The parameters of ``full`` that differ from ``base`` (both complete sets), as
    ``key=value`` joined by commas in schema order; ``base`` when none differs, and the
    point's id when the name would be longer than :data:`NAME_MAX` characters.

    Keys that do not enter the point's id (:func:`identity`) are left out.
    """
    keys = set(identity(full)) | set(identity({**params.defaults(), **base}))
    differ = [key for key in params.defaults() if key in keys and full[key] != base.get(key)]
    name = ",".join(f"{key}={_name_value(full[key])}" for key in differ) or BASE_NAME
    return name if len(name) <= NAME_MAX else point_id(full)


def study_base(base: Mapping[str, Any], study: Mapping[str, Any] | None) -> dict[str, Any]:
    """The complete parameter set a study's points are named against: the config's base with
    the study's fixed values (defaults filled in; validated where it is a valid set itself)."""
    _, fixed, _ = _split(study)
    merged = {**params.flatten(base), **fixed}
    try:
        return params.validate(merged)
    except ParameterError:
        return {**params.defaults(), **merged}


def study_point_names(base: Mapping[str, Any], study: Mapping[str, Any] | None,
                      found: Mapping[str, Mapping[str, Any]], ids: Sequence[str]) -> dict[str, str]:
    """Readable names of a study's points (id -> name, see :func:`point_name`)."""
    reference = study_base(base, study)
    return {pid: point_name(found[pid], reference) for pid in ids}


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


def check_workflow_size(points: Mapping[str, Mapping[str, Any]], members: Mapping[str, Sequence[str]],
                        seeds: Mapping[str, Sequence[int]], paths: Sequence[str] = ()) -> None:
    """Refuse a workflow config that asks for more than the bounds of ``params.limits``: more
    distinct (point, seed) pairs than ``limits.MAX_REALIZATIONS`` (``members``: each study's
    point ids, ``seeds``: each study's seeds), or a point (``points``: by id) whose ``paths``
    beyond the fitted two exceed ``limits.check_path``. ParameterError naming the key."""
    seed_sets = {name: frozenset(seeds[name]) for name in members}
    studies_of: dict[str, list[str]] = {}
    for name, ids in members.items():
        for point in ids:
            studies_of.setdefault(point, []).append(name)
    limits.check_realizations(sum(len(frozenset().union(*(seed_sets[name] for name in names)))
                                  for names in studies_of.values()))
    for point, names in studies_of.items():
        for path in paths:
            try:
                limits.check_path(points[point], path)
            except ParameterError as exc:
                number = list(members[names[0]]).index(point) + 1
                raise ParameterError(f"study {names[0]!r}, point {number}: {exc}") from None
