"""The ``accuracy:`` block of a workflow config: knobs, references, seeds, targets.

The block is checked against ``accuracy.schema.yaml`` (jsonschema), then against the config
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

Each knob's points are the baseline (the config's ``parameters:`` plus ``baseline:``) with
the knob's value and its ``fixed`` parameters; the baseline itself (with ``fixed``) is a
point of every knob unless ``baseline: false``. A rate knob gives peak inertial numbers
I = rate d_mean sqrt(rho/p0); both ramps get the half-cosine duration T = strain (pi/2) /
(I / (d_mean sqrt(rho/p0))) of that I (:func:`ramp_duration`). References: ``quasistatic``
(the converged quasi-static point on the same packings; the rate knob's default),
``smallest`` / ``largest`` value of the parameter, or the ``last`` explicit point (the
default of ``points``).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from functools import cache
from importlib import resources
from typing import Any

from biaxial import params
from biaxial.errors import ParameterError
from biaxial.vocabulary import scales
from biaxial.vocabulary.strain_paths import HalfCosineRamp
from biaxial.vocabulary.yamltext import parse_yaml

QUANTITIES = ("2B", "2G_S0", "s_max", "A_max_over_2B", "beta_A")
QUANTITY_LABELS = {"2B": "2B", "2G_S0": "2G·S0", "s_max": "s_max", "A_max_over_2B": "A_max/2B",
                   "beta_A": "beta_A"}
DEFAULT_TARGETS = {"2B": 0.01, "2G_S0": 0.05, "s_max": 0.05, "A_max_over_2B": 0.10,
                   "beta_A": 0.10}
# The 95 % interval of a deviation should be narrower than this fraction of the target.
DEFAULT_INTERVAL_FRACTION = {"2B": 0.5, "2G_S0": 0.5, "s_max": 0.5, "A_max_over_2B": 1.0,
                             "beta_A": 1.0}
STUDY_PREFIX = "acc_"
BASELINE_STUDY = STUDY_PREFIX + "baseline"
QUASISTATIC_STUDY = STUDY_PREFIX + "quasistatic"
SCHEMA_RESOURCE = "accuracy.schema.yaml"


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


@dataclass(frozen=True)
class StabilitySettings:
    """The stability maps (``biaxial.accuracy.stability``).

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
    n_bootstrap: int = 200
    bootstrap_seed: int = 5
    stability: StabilitySettings = field(default_factory=StabilitySettings)


def _fail(message: str) -> None:
    raise ParameterError(f"accuracy: {message}")


def ramp_duration(inertial_number: float, strain: float, p: Mapping[str, Any]) -> float:
    """Half-cosine ramp duration T (s) whose peak inertial number is ``inertial_number``.

    The peak rate of eps_xx is strain pi/(2T) for both protocols (isotropic: eps_xx = eps_v,
    shear: eps_xx = gamma), and I = rate d_mean sqrt(density/p0), d_mean = r_min + r_max
    (``scales.inertial_number``), so T = strain (pi/2) d_mean sqrt(density/p0) / I.
    """
    scale = scales.mean_diameter(p) * math.sqrt(p["density"] / p["p0"])
    return strain * math.pi / 2.0 * scale / inertial_number


def peak_inertial_numbers(p: Mapping[str, Any]) -> dict[str, float]:
    """Peak inertial number of the isotropic and the shear ramp of a parameter set."""
    return {protocol: scales.inertial_number(
        HalfCosineRamp(p[f"{protocol}.strain"], p[f"{protocol}.duration"]).peak_rate, p)
        for protocol in ("isotropic", "shear")}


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
    for name, spec in block["knobs"].items():
        fixed = _check_parameters(f"knob {name!r}: fixed", spec.get("fixed") or {})
        if "inertial_numbers" in spec:
            kind, values, parameter = "rate", tuple(float(i) for i in spec["inertial_numbers"]), ""
            reference = spec.get("reference", "quasistatic")
        elif "parameter" in spec:
            kind, values, parameter = "parameter", tuple(spec["values"]), spec["parameter"]
            if parameter not in params.defaults():
                _fail(f"knob {name!r}: {parameter!r} is not a run parameter")
            reference = spec.get("reference")
            if reference is None:
                _fail(f"knob {name!r}: say which value is the reference (reference: smallest, "
                      "largest or quasistatic)")
        else:
            kind, parameter = "points", ""
            values = tuple(_check_parameters(f"knob {name!r}: points", p) for p in spec["points"])
            reference = spec.get("reference", "last")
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
                          include_baseline=bool(spec.get("baseline", True))))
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
        n_bootstrap=int(block.get("n_bootstrap", 200)),
        bootstrap_seed=int(block.get("bootstrap_seed", 5)),
        stability=StabilitySettings(**stability),
    )


# --- the knobs' points ----------------------------------------------------------------------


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
        value: Any = (peak_inertial_numbers(full)["shear"] if knob.kind == "rate"
                      else params.validate(fixed_base).get(knob.parameter, -1)
                      if knob.kind == "parameter" else -1)
        made.append(KnobPoint(dict(fixed_base), value, "baseline" + (
            f" ({_label(knob.fixed)})" if knob.fixed else ""), True))
    for index, value in enumerate(knob.values):
        if knob.kind == "rate":
            change = {"isotropic.duration": ramp_duration(value, full["isotropic.strain"], full),
                      "shear.duration": ramp_duration(value, full["shear.strain"], full)}
            label = f"I = {value:g}"
        elif knob.kind == "parameter":
            change, label = {knob.parameter: value}, _label({knob.parameter: value})
        else:
            change, label, value = dict(value), _label(value), index
        made.append(KnobPoint({**fixed_base, **change}, value, label))
    return made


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
            "seeds": list(knob.seeds)}
    return made
