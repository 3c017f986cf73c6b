"""Plan: the accuracy study from its config block to the points, the study plan, the seeds and
the CPU time it will take (the first of the study's four parts).

**The block.** The ``accuracy:`` block of a workflow config (knobs, references, seeds,
targets) is checked against ``accuracy.schema.yaml`` (jsonschema), then against the config
(parameters that must exist, seeds). Example (see ``config/accuracy.yaml``)::

    accuracy:
      label: full study
      seeds: 8                              # default seeds of every knob study
      quasistatic:                          # the converged quasi-static method: the reference
        parameters: {quasistatic.strain_step: 5.0e-5, quasistatic.force_tol: 1.0e-7}
        seeds: 12
      knobs:
        rate: {inertial_numbers: [1.0e-2, 1.0e-3, 1.0e-4], seeds: 12}   # both ramps at I
        dt_fraction: {parameter: dt_fraction, values: [0.1, 0.01], reference: smallest}
        strain_step: {parameter: quasistatic.strain_step, values: [4.0e-4, 1.0e-4],
                      fixed: {loading: quasistatic}, reference: smallest}
        n_particles: {parameter: n_particles, values: [250, 4000], reference: largest}
        prepare: {points: [{prepare.pressure_tol: 1.0e-2}, {prepare.pressure_tol: 1.0e-4}]}
      targets: {2B: 0.01, 2G_S0: 0.05}      # relative; omitted quantities keep the defaults

**The points.** Each knob's points are the baseline (the config's ``parameters:`` plus
``baseline:``) with the knob's value and its ``fixed`` parameters; the baseline itself (with
``fixed``) is a point of every knob unless ``baseline: false``. A rate knob gives peak
inertial numbers I = rate d_mean sqrt(rho/p0); both ramps get the half-cosine duration of that
I (``vocabulary.strain_paths.duration_at_inertial_number``). References: ``quasistatic`` (the
converged quasi-static point on the same packings; the rate knob's default), ``smallest`` /
``largest`` value of the parameter, or the ``last`` explicit point (the default of
``points``). An explicit point may give ``inertial_number``: both ramps at that peak I (for
joint settings: a rate with a time step, a longer shear at the paper's rate). ``fit:`` gives a
knob's points fit options of their own (the plateau window of a longer shear ramp; a point
is fitted one way only). ``method: linear_response`` evaluates a knob's points by the linear
response of their packings (``biaxial moduli``, 2B and 2G S0 only, against the quasi-static
reference by default): its study runs ``protocols: [moduli]`` and, in the study, no ramps of
its own. Every knob point is an ordinary workflow point (same rules, same ids), in a study
named ``acc_<knob>`` with the knob's seeds (:func:`studies`).

**The study plan** (``results/accuracy/study.yaml``, :func:`build_study_plan`) records all of it:
the baseline and the quasi-static reference, the knobs with their points and references,
every point's parameters, seeds, packing group and its run and packing files, for the later
stages.

**Seeds.** The relative standard error of each quantity is c/sqrt(nN) with
``PILOT_CONSTANTS`` (the full study's, measured at N = 1000), and a
deviation between two points on the same packings (a protocol-only knob) is correlated seed by
seed with ``PILOT_CORRELATION``, from the pairing table of ``config/accuracy-quick.yaml``
(rho = 1 - (paired / unpaired width)^2, medians over its rate and time-step deviations; 2B
capped at 0.99): strong at small strain (2B, 2G S0), weak in the critical state (s_max,
A_max/2B, beta_A). Points loaded by different methods (a dynamic ramp against the
quasi-static reference: the rate knob, every total error) pair much less:
``PILOT_CORRELATION_ACROSS_METHODS``, from a pilot at the paper's N = 1000 (six seeds, the
paper's ramps and I = 1e-3 against the quasi-static reference; negative estimates taken as
0). The 95 % interval of a paired deviation of n seeds of N discs is then

    width = 2 x 1.96 x c sqrt(2 (1 - rho)) / sqrt(n N)

(rho = 0 for points on different packings), so a wanted width w takes
n = (2 x 1.96 x c sqrt(2 (1 - rho)) / w)^2 / N seeds. The analysis measures the paired
spread of every deviation itself and says, where the study's seeds fall short, how many it
would take (``analysis.seeds_needed``).

**The cost model.** Estimates before a run (:func:`estimated_seconds`) count the engine's
time steps per dynamic ramp and, for the quasi-static method, its affine increments (each
sample interval of the half-cosine ramp cut into pieces of at most ``strain_step``, as the
engine cuts it) of ``QUASISTATIC_EVALUATIONS`` force evaluations each, at the
:class:`PlanningRates` of the machine that runs them. The cost of a study
(:func:`study_cost`) counts every job once: one preparation per packing group and seed
(points with the same preparation parameters share packings) and one run per point, protocol
and seed (one linear response per point and seed of a linear-response knob); its wall time
on two cores puts the jobs of each packing, longest first, on the least loaded core
(:func:`wall_seconds`).

**The planning rates** are calibrated where the plan is made (:func:`machine_rates`): a short
engine bench in CPU time (:func:`measure_rates`: ``biaxial.dem.bench`` on a tiled 1000-disc
packing for the time step and the minimiser's force evaluation; a job's fixed cost from the
measurer its caller passes, ``biaxial.commands.accuracy`` running small ``biaxial run``
commands), cached per machine (host, CPU, biaxial and numba versions) in the user's cache
folder. How well they plan is measured, not assumed: :func:`plan_accuracy` compares the plan
with the CPU seconds a study's jobs took.
"""

from __future__ import annotations

import json
import math
import os
import platform
import time
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass, field, fields
from datetime import datetime, timezone
from functools import cache
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from biaxial import params
from biaxial.errors import ParameterError
from biaxial.files import read_yaml_mapping
from biaxial.fit.settings import FitSettings
from biaxial.params import points
from biaxial.params.points import MODULI
from biaxial.vocabulary import scales
from biaxial.vocabulary.protocols import PROTOCOLS
from biaxial.vocabulary.strain_paths import (
    HalfCosineRamp,
    duration_at_inertial_number,
    peak_inertial_number,
)
from biaxial.vocabulary.yamltext import parse_yaml

QUANTITIES = ("2B", "2G_S0", "s_max", "A_max_over_2B", "beta_A")
QUANTITY_LABELS = {"2B": "2B", "2G_S0": "2G·S0", "s_max": "s_max", "A_max_over_2B": "A_max/2B",
                   "beta_A": "beta_A"}
DEFAULT_TARGETS = {"2B": 0.01, "2G_S0": 0.05, "s_max": 0.05, "A_max_over_2B": 0.10,
                   "beta_A": 0.10}
# The 95 % interval of a deviation should be narrower than this fraction of the target.
DEFAULT_INTERVAL_FRACTION = {"2B": 0.5, "2G_S0": 0.5, "s_max": 0.5, "A_max_over_2B": 1.0,
                             "beta_A": 1.0}
# Two-sided 95 % quantile of the normal distribution (scipy.stats.norm.ppf(0.975)), to the
# 7 digits the study's intervals and seed counts use.
Z95 = 1.959964
STUDY_PREFIX = "acc_"
BASELINE_STUDY = STUDY_PREFIX + "baseline"
QUASISTATIC_STUDY = STUDY_PREFIX + "quasistatic"
SCHEMA_RESOURCE = "accuracy.schema.yaml"
# How a knob's points give the quantities: fitted to the isotropic and shear ramps (every
# quantity), or the linear response of each packing (``biaxial moduli``: 2B and 2G S0 only).
RAMPS = "ramps"
LINEAR_RESPONSE = "linear_response"
LINEAR_RESPONSE_QUANTITIES = ("2B", "2G_S0")
# A key of a knob's explicit points: the peak inertial number I of both ramps, made into
# their durations as the rate knob makes them.
INERTIAL_NUMBER = "inertial_number"



@cache
def schema() -> dict[str, Any]:
    """The JSON schema of the ``accuracy:`` block."""
    return parse_yaml(resources.files("biaxial.accuracy").joinpath(SCHEMA_RESOURCE).read_text())



@dataclass(frozen=True)
class Knob:
    """One numerical knob: how its points are made and what they are measured against."""

    name: str
    kind: str  # "rate", "parameter" or "points"
    values: tuple[Any, ...]  # inertial numbers, parameter values, or explicit point mappings
    reference: str  # smallest, largest, last or quasistatic (the schema's enum)
    seeds: tuple[int, ...]
    parameter: str = ""  # the swept parameter ("parameter" kind)
    fixed: dict[str, Any] = field(default_factory=dict)
    include_baseline: bool = True
    method: str = RAMPS  # RAMPS or LINEAR_RESPONSE (the schema's enum)
    fit: dict[str, Any] = field(default_factory=dict)  # fit options of its points



@dataclass(frozen=True)
class StabilitySettings:
    """The stability maps (``biaxial.accuracy.execution``).

    ``dt_fractions``: scan grid of the dynamic method's step; ``refine_steps``: bisections
    between the last stable and the first unstable value; ``tolerance``: relative error that
    still counts as accurate; ``n_particles``/``seed``: the dense packing; ``contact_times``:
    length of the dense probe (an isotropic ramp of ``strain``) in contact times t_c;
    ``dt_max`` and ``strain_steps``: scan grids of the minimiser's largest FIRE step (in t_c)
    and of its strain increment; ``minimiser_strain``: the shear strain of its probes.
    """

    dt_fractions: tuple[float, ...] = (0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6,
                                       0.7, 0.8, 1.0)
    refine_steps: int = 6
    tolerance: float = 0.01
    n_particles: int = 100
    seed: int = 1
    contact_times: float = 60.0
    strain: float = 1e-3
    dt_max: tuple[float, ...] = (0.05, 0.1, 0.2, 0.4, 0.8, 1.6)
    strain_steps: tuple[float, ...] = (2.5e-5, 1e-4, 4e-4, 1.6e-3)
    minimiser_strain: float = 0.05



@dataclass(frozen=True)
class AccuracySettings:
    """The validated ``accuracy:`` block."""

    label: str
    baseline: dict[str, Any]  # flat parameters (config parameters + accuracy.baseline)
    knobs: tuple[Knob, ...]
    quasistatic: dict[str, Any]  # parameters of the converged quasi-static reference
    quasistatic_seeds: tuple[int, ...]
    baseline_seeds: tuple[int, ...]
    realizations: tuple[int, ...]
    targets: dict[str, float]
    interval_fraction: dict[str, float]
    paper_seeds: int = 100
    # the paired bootstrap of the deviations resamples as the fit's bootstrap does by default
    n_bootstrap: int = FitSettings.n_bootstrap
    bootstrap_seed: int = FitSettings.bootstrap_seed
    stability: StabilitySettings = field(default_factory=StabilitySettings)



def _fail(message: str) -> None:
    raise ParameterError(f"accuracy: {message}")



def _seeds(value: Any, default: Sequence[int]) -> tuple[int, ...]:
    from biaxial.params.points import seed_list

    return tuple(default) if value is None else tuple(seed_list(value))



def _validate_schema(block: Any) -> None:
    import jsonschema

    if not isinstance(block, Mapping):
        _fail("the config has no 'accuracy:' block (run with --configfile config/accuracy.yaml)")
    validator = jsonschema.Draft202012Validator(schema())
    errors = sorted(validator.iter_errors(dict(block)), key=lambda e: list(e.absolute_path))
    if errors:
        error = max(errors, key=lambda e: len(e.absolute_path))  # the most specific one
        where = "/".join(str(p) for p in error.absolute_path) or "(block)"
        _fail(f"{where}: {error.message}")



def _check_parameters(what: str, values: Mapping[str, Any]) -> dict[str, Any]:
    flat = params.flatten(values)
    unknown = sorted(set(flat) - set(params.defaults()))
    if unknown:
        _fail(f"{what}: {unknown[0]!r} is not a run parameter")
    return flat



def _point_changes(knob: str, changes: Mapping[str, Any]) -> dict[str, Any]:
    """An explicit point's parameters, checked; ``inertial_number`` (a number in (0, 1])
    kept as it is, made into ramp durations by :func:`knob_points`."""
    rest = {k: v for k, v in changes.items() if k != INERTIAL_NUMBER}
    found = _check_parameters(f"knob {knob!r}: points", rest)
    if INERTIAL_NUMBER in changes:
        value = changes[INERTIAL_NUMBER]
        if isinstance(value, bool) or not isinstance(value, int | float) or not 0 < value <= 1:
            _fail(f"knob {knob!r}: points: {INERTIAL_NUMBER} must be a number in (0, 1], "
                  f"not {value!r}")
        found[INERTIAL_NUMBER] = float(value)
    return found



def from_config(config: Mapping[str, Any]) -> AccuracySettings:
    """The accuracy settings of a workflow config; ParameterError naming the bad key."""
    block = config.get("accuracy")
    _validate_schema(block)
    base = {**params.flatten(config.get("parameters") or {}),
            **_check_parameters("baseline", block.get("baseline") or {})}
    try:
        params.validate(base)
    except ParameterError as exc:
        _fail(f"baseline: {exc}")
    config_seeds = config.get("seeds", 1)
    try:
        default_seeds = _seeds(block.get("seeds"), _seeds(config_seeds, ()))
    except ParameterError as exc:
        _fail(f"seeds: {exc}")
    knobs = []
    fit_options = dict(config.get("fit") or {})
    for name, spec in block["knobs"].items():
        fixed = _check_parameters(f"knob {name!r}: fixed", spec.get("fixed") or {})
        method = spec.get("method", RAMPS)
        knob_fit = dict(spec.get("fit") or {})
        try:
            FitSettings.from_options({**fit_options, **knob_fit})
        except ParameterError as exc:
            _fail(f"knob {name!r}: fit: {exc}")
        if "inertial_numbers" in spec:
            if method == LINEAR_RESPONSE:
                _fail(f"knob {name!r}: the linear response has no ramp rate (method: "
                      f"{LINEAR_RESPONSE} needs parameter values or points)")
            kind, values, parameter = "rate", tuple(float(i) for i in spec["inertial_numbers"]), ""
            reference = spec.get("reference", "quasistatic")
        elif "parameter" in spec:
            kind, values, parameter = "parameter", tuple(spec["values"]), spec["parameter"]
            if parameter not in params.defaults():
                _fail(f"knob {name!r}: {parameter!r} is not a run parameter")
            reference = spec.get("reference", "quasistatic" if method == LINEAR_RESPONSE
                                 else None)
            if reference is None:
                _fail(f"knob {name!r}: say which value is the reference (reference: smallest, "
                      "largest or quasistatic)")
        else:
            kind, parameter = "points", ""
            values = tuple(_point_changes(name, p) for p in spec["points"])
            reference = spec.get("reference", "quasistatic" if method == LINEAR_RESPONSE
                                 else "last")
        if reference == "last" and kind != "points":
            _fail(f"knob {name!r}: reference 'last' needs explicit points")
        if reference in ("smallest", "largest") and kind != "parameter":
            _fail(f"knob {name!r}: reference {reference!r} needs a parameter with values")
        try:
            seeds = _seeds(spec.get("seeds"), default_seeds)
        except ParameterError as exc:
            _fail(f"knob {name!r}: seeds: {exc}")
        knobs.append(Knob(name=name, kind=kind, values=values, reference=reference,
                          seeds=seeds, parameter=parameter, fixed=fixed,
                          include_baseline=bool(spec.get("baseline", True)), method=method,
                          fit=knob_fit))
    quasistatic_block = block.get("quasistatic") or {}
    quasistatic = {**_check_parameters("quasistatic", quasistatic_block.get("parameters") or {}),
                   "loading": "quasistatic"}
    every_seed = tuple(sorted({s for k in knobs for s in k.seeds} or set(default_seeds)))
    quasistatic_seeds = _seeds(quasistatic_block.get("seeds"), every_seed)
    targets = {**DEFAULT_TARGETS, **{k: float(v) for k, v in (block.get("targets") or {}).items()}}
    fraction = {**DEFAULT_INTERVAL_FRACTION, **(block.get("interval_fraction") or {})}
    unknown = sorted(set(fraction) - set(QUANTITIES))
    if unknown:
        _fail(f"interval_fraction: unknown quantity {unknown[0]!r} (known: {', '.join(QUANTITIES)})")
    stability = dict(block.get("stability") or {})
    for key in ("dt_fractions", "dt_max", "strain_steps"):
        if key in stability:
            stability[key] = tuple(sorted(float(x) for x in stability[key]))
    return AccuracySettings(
        label=str(block.get("label", "accuracy study")), baseline=base, knobs=tuple(knobs),
        quasistatic=quasistatic, quasistatic_seeds=quasistatic_seeds,
        baseline_seeds=every_seed,
        realizations=tuple(sorted(block.get("realizations") or (5, 10, 20, 50, 100))),
        targets=targets, interval_fraction={q: float(fraction[q]) for q in QUANTITIES},
        paper_seeds=int(block.get("paper_seeds", 100)),
        n_bootstrap=int(block.get("n_bootstrap", AccuracySettings.n_bootstrap)),
        bootstrap_seed=int(block.get("bootstrap_seed", AccuracySettings.bootstrap_seed)),
        stability=StabilitySettings(**stability),
    )



# --- the knobs' points and the workflow's studies ---------------------------------------


@dataclass(frozen=True)
class KnobPoint:
    """One point of a knob: its flat parameters (unvalidated), its value and label."""

    parameters: dict[str, Any]
    value: Any  # rate: peak shear I; parameter: its value; points: index in the list
    label: str
    is_baseline: bool = False



def _label(changes: Mapping[str, Any]) -> str:
    return ", ".join(f"{k} = {v:g}" if isinstance(v, int | float) else f"{k} = {v}"
                     for k, v in changes.items()) or "baseline"



def knob_points(knob: Knob, baseline: Mapping[str, Any]) -> list[KnobPoint]:
    """The points of a knob, the baseline (with ``fixed``) first if it is included."""
    full = params.validate(dict(baseline))
    fixed_base = {**baseline, **knob.fixed}
    made: list[KnobPoint] = []
    if knob.include_baseline:
        value: Any = (peak_inertial_number("shear", full) if knob.kind == "rate"
                      else params.validate(fixed_base).get(knob.parameter, -1)
                      if knob.kind == "parameter" else -1)
        made.append(KnobPoint(dict(fixed_base), value, "baseline" + (
            f" ({_label(knob.fixed)})" if knob.fixed else ""), True))
    for index, value in enumerate(knob.values):
        if knob.kind == "rate":
            change, label = _at_inertial_number(value, full), f"I = {value:g}"
        elif knob.kind == "parameter":
            change, label = {knob.parameter: value}, _label({knob.parameter: value})
        else:
            change = {k: v for k, v in value.items() if k != INERTIAL_NUMBER}
            label = _label({**({"I": value[INERTIAL_NUMBER]} if INERTIAL_NUMBER in value
                               else {}), **change})
            if INERTIAL_NUMBER in value:
                # the ramps' durations at their own strains (a point may change the strain)
                change = {**change, **_at_inertial_number(
                    value[INERTIAL_NUMBER], params.validate({**fixed_base, **change}))}
            value = index
        made.append(KnobPoint({**fixed_base, **change}, value, label))
    return made



def _at_inertial_number(inertial: float, p: Mapping[str, Any]) -> dict[str, float]:
    """Durations of both ramps of ``p`` at peak inertial number ``inertial``."""
    return {f"{protocol}.duration": duration_at_inertial_number(
        inertial, p[f"{protocol}.strain"], p) for protocol in ("isotropic", "shear")}



def quasistatic_point(settings: AccuracySettings) -> dict[str, Any]:
    """Flat parameters of the converged quasi-static reference (the baseline's packings)."""
    return {**settings.baseline, **settings.quasistatic}



def studies(settings: AccuracySettings) -> dict[str, dict[str, Any]]:
    """The workflow studies of the accuracy study (``acc_<knob>``, ``acc_baseline``,
    ``acc_quasistatic``), each as explicit points (parameters beyond the config's
    ``parameters:``) with its ``seeds``."""
    made = {BASELINE_STUDY: {"points": [dict(settings.baseline)],
                             "seeds": list(settings.baseline_seeds)},
            QUASISTATIC_STUDY: {"points": [quasistatic_point(settings)],
                                "seeds": list(settings.quasistatic_seeds)}}
    for knob in settings.knobs:
        made[STUDY_PREFIX + knob.name] = {
            "points": [dict(p.parameters) for p in knob_points(knob, settings.baseline)],
            "seeds": list(knob.seeds),
            **({"protocols": [MODULI]} if knob.method == LINEAR_RESPONSE else {})}
    return made



# --- the study plan -------------------------------------------------------------------


# (kind: a protocol or "packing", point, its packing group, seed) -> path of that file
FileNamer = Callable[[str, str, str, int], str]
FILE_KINDS = ("isotropic", "shear", "packing", MODULI)



def packing_group(p: Mapping[str, Any]) -> str:
    """Points with the same preparation parameters share packings: the group is the packing id
    of the validated set ``p``."""
    return points.preparation_id(p)



def _reference(rule: str, parameter: str, ids: Sequence[str], full: Mapping[str, Mapping[str, Any]],
               quasistatic: str) -> str:
    if rule == "quasistatic":
        return quasistatic
    if rule == "last":
        return ids[-1]
    def value(pid: str) -> Any:
        return full[pid][parameter]

    return min(ids, key=value) if rule == "smallest" else max(ids, key=value)



def build_study_plan(settings: AccuracySettings, fit_options: Mapping[str, Any],
                   files: FileNamer | None = None) -> dict[str, Any]:
    """The study plan (plain YAML types): baseline and quasi-static reference ids, the
    knobs (method, fit options, points, values, labels, reference), every point's parameters,
    seeds, packing group, the methods it is evaluated with (``methods``: RAMPS,
    LINEAR_RESPONSE), its fit options beyond the study's (``fit``, from its knob) and files
    (``files(kind, point, packing group, seed)`` for the packing, the ramps of a RAMPS point
    and the MODULI file of a LINEAR_RESPONSE one, e.g. :func:`layout_files`; none without
    it). ParameterError where two knobs fit one point with different options."""
    full: dict[str, dict[str, Any]] = {}
    seeds: dict[str, dict[str, set[int]]] = {}
    point_fit: dict[str, tuple[str, dict[str, Any]]] = {}

    def add(p: Mapping[str, Any], study_seeds: Sequence[int], method: str = RAMPS) -> str:
        complete = params.validate(dict(p))
        pid = points.point_id(complete)
        full[pid] = complete
        seeds.setdefault(pid, {}).setdefault(method, set()).update(int(s) for s in study_seeds)
        return pid

    baseline = add(settings.baseline, settings.baseline_seeds)
    quasistatic = add(quasistatic_point(settings), settings.quasistatic_seeds)
    for pid in (baseline, quasistatic):
        point_fit[pid] = ("the study", {})
    knobs = []
    for knob in settings.knobs:
        entries = []
        for made in knob_points(knob, settings.baseline):
            pid = add(made.parameters, knob.seeds, knob.method)
            if knob.method == RAMPS:
                owner, options = point_fit.setdefault(pid, (f"knob {knob.name!r}", knob.fit))
                if options != knob.fit:
                    raise ParameterError(
                        f"accuracy: knob {knob.name!r}: its point {made.label!r} is fitted by "
                        f"{owner} with other fit options ({options or 'none'}); give it "
                        "other parameters or the same fit")
            if any(e["point"] == pid for e in entries):
                continue
            entries.append({"point": pid, "value": made.value, "label": made.label,
                            "baseline": made.is_baseline})
        ids = [e["point"] for e in entries]
        if knob.kind == "parameter" and len({repr(full[i][knob.parameter]) for i in ids}) != len(ids):
            raise ParameterError(f"accuracy: knob {knob.name!r}: its points must differ in "
                                 f"{knob.parameter!r}")
        knobs.append({"name": knob.name, "study": STUDY_PREFIX + knob.name, "kind": knob.kind,
                      "method": knob.method, "fit": dict(knob.fit),
                      "parameter": knob.parameter, "reference_rule": knob.reference,
                      "reference": _reference(knob.reference, knob.parameter, ids, full,
                                              quasistatic),
                      "seeds": list(knob.seeds), "points": entries})
    stability = asdict(settings.stability)
    plan_points = {}
    for pid in full:
        by_method = {m: sorted(seeds[pid][m]) for m in (RAMPS, LINEAR_RESPONSE)
                     if m in seeds[pid]}
        every = sorted(set().union(*seeds[pid].values()))
        entry: dict[str, Any] = {"parameters": full[pid], "seeds": every,
                                 "method_seeds": by_method,
                                 "packing_group": packing_group(full[pid]),
                                 "methods": list(by_method),
                                 "fit": dict(point_fit.get(pid, ("", {}))[1])}
        if files is not None:
            group = entry["packing_group"]
            entry["files"] = {"packing": [files("packing", pid, group, s) for s in every]}
            for method, kinds in ((RAMPS, PROTOCOLS), (LINEAR_RESPONSE, (MODULI,))):
                for kind in kinds if method in by_method else ():
                    entry["files"][kind] = [files(kind, pid, group, s) for s in by_method[method]]
        plan_points[pid] = entry
    return {
        "label": settings.label,
        "baseline": baseline,
        "quasistatic": quasistatic,
        "studies": [BASELINE_STUDY, QUASISTATIC_STUDY, *(k["study"] for k in knobs)],
        "knobs": knobs,
        "realizations": list(settings.realizations),
        "targets": dict(settings.targets),
        "interval_fraction": dict(settings.interval_fraction),
        "paper_seeds": settings.paper_seeds,
        "n_bootstrap": settings.n_bootstrap,
        "bootstrap_seed": settings.bootstrap_seed,
        "stability": {k: list(v) if isinstance(v, tuple) else v for k, v in stability.items()},
        "fit": dict(fit_options),
        "points": plan_points,
    }



def layout_files(packing: str, run: str) -> FileNamer:
    """The files of a results layout: ``packing`` a pattern of ``{prep}`` (the packing group)
    and ``{seed}``, ``run`` one of ``{point}``, ``{protocol}`` and ``{seed}`` (the workflow's
    ``PACKING`` and ``RUN``)."""
    def files(kind: str, point: str, group: str, seed: int) -> str:
        if kind == "packing":
            return packing.format(prep=group, seed=seed)
        return run.format(point=point, protocol=kind, seed=seed)

    return files


def study_files(settings: AccuracySettings, fit_options: Mapping[str, Any], packing: str,
                run: str) -> list[str]:
    """Every file of the study plan in the results layout of ``packing`` and ``run``
    (:func:`layout_files`), sorted: each point's packings, the ramps of the points fitted to
    them and the moduli files of those evaluated by their linear response (what the report
    reads; the workflow builds nothing else for it)."""
    study_plan = build_study_plan(settings, fit_options, layout_files(packing, run))
    return sorted({path for entry in study_plan["points"].values()
                   for paths in entry["files"].values() for path in paths})


def study_plan_text(study_plan: Mapping[str, Any]) -> str:
    """The study plan as YAML with a header line."""
    return ("# accuracy study: knobs, their points and references, every point's seeds and files\n"
            + yaml.safe_dump(dict(study_plan), sort_keys=False))



def read_study_plan(path: str | Path) -> dict[str, Any]:
    """Read ``study.yaml``; InputFileError naming the file and the missing key."""
    return read_yaml_mapping(path, "study plan", (
        "label", "baseline", "quasistatic", "knobs", "realizations", "targets",
        "interval_fraction", "points", "fit", "stability"))



# --- seeds -------------------------------------------------------------------------------


# The statistical constants c (relative spread = c/sqrt(nN)) the full study at N = 1000
# measured, pooled over its settings per method (its report's "Statistical error";
# docs/accuracy.md): the ramps', and the linear response's (2B and 2G S0 only).
PILOT_CONSTANTS = {"2B": 0.97, "2G_S0": 6.4, "s_max": 3.3, "A_max_over_2B": 4.6, "beta_A": 17.0}
LINEAR_RESPONSE_CONSTANTS = {"2B": 0.58, "2G_S0": 7.1}
PILOT_CORRELATION = {"2B": 0.99, "2G_S0": 0.99, "s_max": 0.55, "A_max_over_2B": 0.55,
                     "beta_A": 0.75}
PILOT_CORRELATION_ACROSS_METHODS = {"2B": 0.75, "2G_S0": 0.7, "s_max": 0.0,
                                    "A_max_over_2B": 0.3, "beta_A": 0.6}



def interval_width(q: str, n_seeds: int, n_particles: int, shared_packings: bool,
                   constants: Mapping[str, float] = PILOT_CONSTANTS,
                   correlation: Mapping[str, float] = PILOT_CORRELATION) -> float:
    """Expected width of the 95 % interval of a deviation in ``q`` (relative)."""
    rho = correlation[q] if shared_packings else 0.0
    return 2 * Z95 * constants[q] * math.sqrt(2 * (1 - rho)) / math.sqrt(n_seeds * n_particles)



def seeds_for_width(q: str, wanted: float, n_particles: int, shared_packings: bool,
                    constants: Mapping[str, float] = PILOT_CONSTANTS,
                    correlation: Mapping[str, float] = PILOT_CORRELATION) -> int:
    """Seeds for a 95 % interval of width ``wanted`` in ``q``."""
    one = interval_width(q, 1, n_particles, shared_packings, constants, correlation)
    return max(2, math.ceil((one / wanted) ** 2))



def seeds_table(study_plan: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Per knob and quantity: the seeds planned, the interval width they give (pilot numbers)
    against the width wanted, and the seeds that width would take."""
    entries = study_plan["points"]
    rows = []
    for knob in study_plan["knobs"]:
        reference = entries[knob["reference"]]
        others = [entries[e["point"]] for e in knob["points"] if e["point"] != knob["reference"]]
        shared = all(e["packing_group"] == reference["packing_group"] for e in others)
        across = any(e["parameters"]["loading"] != reference["parameters"]["loading"]
                     for e in others)
        linear = knob.get("method", RAMPS) == LINEAR_RESPONSE
        across = across or (linear and knob["reference"] not in
                            [e["point"] for e in knob["points"]])
        correlation = PILOT_CORRELATION_ACROSS_METHODS if across else PILOT_CORRELATION
        constants = LINEAR_RESPONSE_CONSTANTS if linear else PILOT_CONSTANTS
        n_particles = min(e["parameters"]["n_particles"] for e in [reference, *others])
        n = len(knob["seeds"])
        for q in LINEAR_RESPONSE_QUANTITIES if linear else QUANTITIES:
            wanted = study_plan["interval_fraction"][q] * study_plan["targets"][q]
            width = interval_width(q, n, n_particles, shared, constants, correlation)
            rows.append({"knob": knob["name"], "quantity": q, "seeds": n,
                         "shared_packings": shared, "across_methods": across, "width": width,
                         "width_wanted": wanted,
                         "seeds_needed": seeds_for_width(q, wanted, n_particles, shared,
                                                         constants, correlation)})
    return rows



# --- the cost model ----------------------------------------------------------------------


STAGES = ("prepare", "isotropic", "shear")
LINEAR_RESPONSE_STAGES = ("prepare", MODULI)  # the jobs of a linear-response realization
PLAN_CORES = 2  # the cores the plan's wall time is given for (the development machine's)
PREPARE_STEPS = 60_000  # a wall preparation of 1000 discs to p0 at prepare.dt_fraction 0.02
# The minimiser on 1000-disc packings (docs/quasistatic.md): at its converged defaults
# (strain_step 2e-4, force_tol 1e-5) about 590 force evaluations per increment of the shear
# ramp and 300 of the isotropic ramp, and each tenfold tighter tolerance about 20 % more
# (the full accuracy study's means; docs/accuracy.md, "Budget and seeds").
QUASISTATIC_EVALUATIONS = {"isotropic": 300.0, "shear": 590.0}  # per increment, force_tol 1e-5
# Those counts hold at the defaults' mean increment (default_mean_increment); a larger increment
# takes more evaluations, as its mean strain to the power QUASISTATIC_INCREMENT_EXPONENTS (the
# full study's medians at steps 1e-4 to 2e-3: in shear to 0.3, 484 to 1430 evaluations per
# increment for mean increments of 9e-5 to 1.3e-3; in the isotropic ramp 226 to 326 for 1.7e-5
# to 1e-4).
QUASISTATIC_INCREMENT_EXPONENTS = {"isotropic": 0.2, "shear": 0.4}
# A linear response (``biaxial moduli``: the FIRE relaxation to 1e-8 of the mean contact
# force, 600-900 evaluations at N = 1000-4000, then the sparse factorisation) costs about as
# much as this many minimiser evaluations of every disc (docs/accuracy.md, "Budget").
MODULI_EVALUATIONS = 2000.0



@dataclass(frozen=True)
class PlanningRates:
    """CPU cost of a job on one machine: ``ns_per_particle_step`` (a dynamic time step of one
    disc, ns; preparations and dynamic ramps), ``ns_per_evaluation`` (a force evaluation of
    the minimiser per disc, ns; quasi-static ramps) and ``seconds_per_job`` (the fixed CPU
    seconds of a job: interpreter, imports, cached kernels, files)."""

    ns_per_particle_step: float
    ns_per_evaluation: float
    seconds_per_job: float



def estimated_steps(p: Mapping[str, Any], prepare_steps: float = PREPARE_STEPS
                    ) -> dict[str, float]:
    """Steps (force evaluations) of one realization's jobs: a preparation of
    ``prepare_steps`` steps at N = 1000 (scaled by prepare.dt_fraction) and both ramps, each
    with the engine's time grid (``dem.protocols.RampSchedule``)."""
    found = {"prepare": prepare_steps * 0.02 / p["prepare.dt_fraction"],
             MODULI: MODULI_EVALUATIONS}
    for protocol in PROTOCOLS:
        if p["loading"] == "quasistatic":
            increments = quasistatic_increments(p, protocol)
            mean_increment = abs(p[f"{protocol}.strain"]) / increments
            found[protocol] = (increments * QUASISTATIC_EVALUATIONS[protocol]
                               * (mean_increment / default_mean_increment(protocol))
                               ** QUASISTATIC_INCREMENT_EXPONENTS[protocol]
                               * max(1.0 + 0.2 * math.log10(1e-5 / p["quasistatic.force_tol"]),
                                     0.5))
        else:
            found[protocol] = float(_ramp_schedule(p, protocol).n_steps)
    return found



def _ramp_schedule(p: Mapping[str, Any], protocol: str) -> Any:
    """The engine's time grid of a fitted protocol's ramp (``dem.protocols.RampSchedule``)."""
    from biaxial.dem.protocols import RampSchedule

    return RampSchedule.for_ramp(p[f"{protocol}.duration"], scales.time_step(p), p["n_samples"])


@cache
def default_mean_increment(protocol: str) -> float:
    """The mean affine increment (strain) of the quasi-static ``protocol`` at the default
    parameters: the size at which ``QUASISTATIC_EVALUATIONS`` holds."""
    p = params.validate({"loading": "quasistatic"})
    return abs(p[f"{protocol}.strain"]) / quasistatic_increments(p, protocol)


def quasistatic_increments(p: Mapping[str, Any], protocol: str) -> int:
    """Affine increments of a quasi-static ramp as the engine cuts it: the half-cosine's
    strains at the engine's sample times (``RampSchedule``), every interval between two
    cut into pieces of at most ``quasistatic.strain_step``
    (``dem.protocols.sample_increments``)."""
    from biaxial.dem.protocols import sample_increments

    schedule = _ramp_schedule(p, protocol)
    ramp = HalfCosineRamp(p[f"{protocol}.strain"], p[f"{protocol}.duration"])
    strains = ramp.value(schedule.sample_steps * schedule.dt)
    return int(np.sum(sample_increments([strains], p["quasistatic.strain_step"])))



def estimated_seconds(p: Mapping[str, Any], rates: PlanningRates,
                      stages: Sequence[str] = STAGES,
                      prepare_steps: float = PREPARE_STEPS) -> float:
    """Estimated CPU seconds of the jobs ``stages`` of one realization of ``p`` at ``rates``:
    per job, rate x n_particles x steps (:func:`estimated_steps`) + ``seconds_per_job``."""
    steps = estimated_steps(p, prepare_steps)
    total = 0.0
    for stage in stages:
        rate = (rates.ns_per_evaluation if stage == MODULI or (
            stage != "prepare" and p["loading"] == "quasistatic") else rates.ns_per_particle_step)
        total += rate * 1e-9 * p["n_particles"] * steps[stage] + rates.seconds_per_job
    return total



def study_cost(study_plan: Mapping[str, Any], rates: PlanningRates, cores: int = PLAN_CORES
               ) -> dict[str, Any]:
    """Estimated CPU seconds of the study's jobs at ``rates``, each job counted once (see the
    module docstring): total, per study, the number of jobs, and the wall time on ``cores``
    cores (:func:`wall_seconds`)."""
    prepared: set[tuple[str, int]] = set()
    ran: set[tuple[str, str, int]] = set()
    per_study: dict[str, float] = {}
    realizations: dict[tuple[str, int], float] = {}  # CPU s of each packing's jobs
    total = 0.0
    knob_studies = [(k["study"], [e["point"] for e in k["points"]], k["seeds"],
                     k.get("method", RAMPS)) for k in study_plan["knobs"]]
    entries = study_plan["points"]
    others = [("acc_baseline", [study_plan["baseline"]], entries[study_plan["baseline"]]["seeds"],
               RAMPS),
              ("acc_quasistatic", [study_plan["quasistatic"]],
               entries[study_plan["quasistatic"]]["seeds"], RAMPS)]
    for study, ids, seeds, method in [*others, *knob_studies]:
        spent = 0.0
        stages = ("isotropic", "shear") if method == RAMPS else (MODULI,)
        for pid in ids:
            p, group = entries[pid]["parameters"], entries[pid]["packing_group"]
            for seed in seeds:
                cost = 0.0
                if (group, seed) not in prepared:
                    prepared.add((group, seed))
                    cost += estimated_seconds(p, rates, ("prepare",))
                if (pid, method, seed) not in ran:
                    ran.add((pid, method, seed))
                    cost += estimated_seconds(p, rates, stages)
                realizations[group, seed] = realizations.get((group, seed), 0.0) + cost
                spent += cost
        per_study[study] = spent
        total += spent
    n_moduli = sum(1 for _, method, _ in ran if method == LINEAR_RESPONSE)
    return {"total_s": total, "per_study_s": per_study, "n_preparations": len(prepared),
            "n_runs": 2 * (len(ran) - n_moduli), "n_moduli": n_moduli,
            "wall_s": wall_seconds(list(realizations.values()), cores)}



def wall_seconds(chains: Sequence[float], cores: int) -> float:
    """Wall seconds of independent job chains (a packing and the runs on it, CPU s each) on
    ``cores`` cores: the longest chain first to the least loaded core (LPT scheduling: at most
    4/3 of the optimum, which is at least the total over ``cores`` and the longest chain).
    A chain's runs may run in parallel after its preparation, so this is an upper bound on
    the jobs' wall time without the workflow's own overhead."""
    loads = [0.0] * max(int(cores), 1)
    for chain in sorted(chains, reverse=True):
        loads[loads.index(min(loads))] += chain
    return max(loads)



def cost_text(cost: Mapping[str, Any], cores: int = PLAN_CORES) -> str:
    """The cost of a study (:func:`study_cost`) in one phrase: its jobs, CPU and wall time."""
    return (f"{cost['n_preparations']} preparations, {cost['n_runs']} runs and "
            f"{cost['n_moduli']} linear responses: about {cost['total_s']:.0f} CPU s, "
            f"{cost['wall_s'] / 60:.3g} min of wall time on {cores} cores (the jobs only: "
            "without the report, the stability maps and the workflow's own overhead)")



def plan_accuracy(study_plan: Mapping[str, Any], cost_rows: Sequence[Mapping[str, Any]],
                  rates: PlanningRates) -> dict[str, float] | None:
    """The plan at ``rates`` against the CPU seconds the study's jobs took: over every point of
    ``study_plan`` and stage whose jobs were all measured in ``cost_rows`` (rows of the accuracy
    report's cost table: ``point``, ``n_realizations``, ``<stage>_s`` the mean measured CPU s of
    a job, NaN when not every job was measured), the planned and the measured CPU seconds of
    those jobs (a shared preparation counted with each of its points, in both). None when no
    stage of the study plan's points was measured."""
    planned = measured = 0.0
    n_jobs = 0
    for row in cost_rows:
        entry = study_plan["points"].get(row["point"])
        if entry is None:
            continue
        n = int(row["n_realizations"])
        for stage in (*STAGES, MODULI):
            mean = float(row.get(f"{stage}_s", math.nan))
            if math.isfinite(mean):
                planned += n * estimated_seconds(entry["parameters"], rates, (stage,))
                measured += n * mean
                n_jobs += n
    if not n_jobs:
        return None
    return {"n_jobs": n_jobs, "planned_s": planned, "measured_s": measured,
            "planned_over_measured": planned / measured}



# --- the planning rates ------------------------------------------------------------------


# A job's fixed CPU seconds measured over a number of repeats (``measure_rates``).
JobCost = Callable[[int], float]
BENCH_PARTICLES = 250  # the bench's packing, tiled 2 x 2 to the paper's 1000 discs
BENCH_STEPS = 2000  # time steps per repeat of the dynamic bench
BENCH_INCREMENTS = 4  # quasi-static shear increments of the minimiser bench



def measure_rates(job_seconds: JobCost, repeats: int = 3, seed: int = 1) -> PlanningRates:
    """This machine's planning rates in CPU time, measured now (a few seconds on one core):
    the median thread CPU ns per particle-step of ``repeats`` x ``BENCH_STEPS`` pure-shear
    steps and the ns per disc and force evaluation of ``BENCH_INCREMENTS`` minimised shear
    increments (its wall time times the thread's CPU share over that bench: on a busy
    machine wall time also counts the waits for a core), both at the default parameters on a
    1000-disc packing (``BENCH_PARTICLES`` discs prepared from ``seed``, tiled), and a job's
    fixed cost, ``job_seconds(repeats)`` (its caller's measurer: the CPU seconds of a
    small ``biaxial`` job run as the workflow runs it, ``biaxial.commands.accuracy``)."""
    from biaxial import params
    from biaxial.dem import bench
    from biaxial.dem.protocols import prepare
    from biaxial.dem.state import tile
    from biaxial.params.engine import EngineSettings, strain_path

    p = params.validate({"n_particles": BENCH_PARTICLES})
    settings = EngineSettings.from_parameters(p)
    dynamic = bench.run_benchmark(settings, strain_path("shear", p), seed, (2,), BENCH_STEPS, repeats)[0]
    packing = tile(prepare(settings, seed).state, 2, 2, p["density"])
    wall, cpu = time.perf_counter(), time.thread_time()
    minimiser = bench.time_minimiser(packing, settings, "small strain", BENCH_INCREMENTS)
    share = (time.thread_time() - cpu) / (time.perf_counter() - wall)
    return PlanningRates(ns_per_particle_step=dynamic.cpu_ns_per_particle_step,
                         ns_per_evaluation=minimiser.ns_per_particle_iteration * share,
                         seconds_per_job=job_seconds(repeats))



def machine_key() -> str:
    """What the planning rates depend on: host, CPU model, biaxial and numba versions."""
    from importlib.metadata import version

    from biaxial import __version__

    cpu = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines()
                 if line.startswith("model name")]
        cpu = names[0] if names else cpu
    return f"{platform.node()} | {cpu} | biaxial {__version__} | numba {version('numba')}"



def default_rates_file() -> Path:
    """The per-machine cache of planning rates: ``$XDG_CACHE_HOME/biaxial/planning-rates.json``
    (``~/.cache`` without XDG_CACHE_HOME)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "biaxial" / "planning-rates.json"



def machine_rates(job_seconds: JobCost, path: Path | None = None, recalibrate: bool = False
                  ) -> tuple[PlanningRates, str]:
    """This machine's planning rates and where they come from: the entry of
    :func:`machine_key` in the rates file ``path`` (:func:`default_rates_file` by default),
    or, when it has none (or ``recalibrate``), :func:`measure_rates` with the job-cost
    measurer ``job_seconds``, then written there
    beside the other machines' entries. A file that does not parse as rates is measured anew
    and rewritten, and one that cannot be written leaves the rates measured but not cached
    (it is a cache)."""
    from biaxial.files import write_text

    path = default_rates_file() if path is None else Path(path)
    key = machine_key()
    try:
        table = json.loads(path.read_text())
        table = table if isinstance(table, dict) else {}
    except (OSError, ValueError):
        table = {}
    names = [f.name for f in fields(PlanningRates)]
    entry = table.get(key)
    if not recalibrate and isinstance(entry, dict):
        try:
            rates = PlanningRates(**{name: float(entry[name]) for name in names})
        except (KeyError, TypeError, ValueError):
            rates = None
        if rates is not None and all(math.isfinite(v) and v > 0 for v in asdict(rates).values()):
            return rates, f"{path}, measured {entry.get('measured', 'at an unknown date')}"
    rates = measure_rates(job_seconds)
    measured = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    table[key] = {**asdict(rates), "measured": measured}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(json.dumps(table, indent=1, sort_keys=True) + "\n", path)
    except OSError as exc:
        return rates, f"measured now on this machine, not cached: {exc}"
    return rates, f"measured now on this machine, written to {path}"



def rates_text(rates: PlanningRates) -> str:
    """The rates in one phrase."""
    return (f"{rates.ns_per_particle_step:.3g} ns per particle-step, "
            f"{rates.ns_per_evaluation:.3g} ns per disc and minimiser evaluation, "
            f"{rates.seconds_per_job:.3g} CPU s per job")



def accuracy_text(found: Mapping[str, float] | None) -> str:
    """The plan against the measured jobs (:func:`plan_accuracy`) in one phrase."""
    if found is None:
        return "no measured jobs of this study to compare the plan with"
    return (f"planned {found['planned_s']:.0f} CPU s for the {found['n_jobs']} measured jobs, "
            f"which took {found['measured_s']:.0f} (planned / measured "
            f"{found['planned_over_measured']:.2f})")
