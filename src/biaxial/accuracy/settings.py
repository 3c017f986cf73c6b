"""The ``accuracy:`` block of a workflow config: which studies are the knobs, the targets.

Example (see ``config/accuracy.yaml``)::

    accuracy:
      label: full study
      baseline_study: acc_baseline        # the settings costs and errors are quoted around
      knobs:
        dt_fraction: {study: acc_dt, parameter: dt_fraction, careful: smallest}
        ramp: {study: acc_ramp, parameter: shear.duration, careful: largest}
      realizations: [5, 10, 20, 50, 100]  # resampled from the baseline's realizations
      candidate_realizations: [5, 10, 20, 50, 100, 200]  # for the recommendation (default:
                                                     # realizations); beyond the seeds it
                                                     # extrapolates c/sqrt(nN)
      targets: {2B: 0.01, 2G_S0: 0.05}   # relative; omitted quantities keep the defaults
      stability: {dt_fractions: [0.01, 0.1, 1.0]}

Every study named here must exist under ``studies:``; the most careful point of a knob (the
``careful`` end of ``parameter``) is that knob's reference.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

from biaxial import params
from biaxial.errors import ParameterError

QUANTITIES = ("2B", "2G_S0", "s_max", "A_max_over_2B", "beta_A")
QUANTITY_LABELS = {"2B": "2B", "2G_S0": "2G·S0", "s_max": "s_max", "A_max_over_2B": "A_max/2B",
                   "beta_A": "beta_A"}
DEFAULT_TARGETS = {"2B": 0.01, "2G_S0": 0.05, "s_max": 0.05, "A_max_over_2B": 0.10,
                   "beta_A": 0.10}
CAREFUL = ("smallest", "largest")


@dataclass(frozen=True)
class Knob:
    """One numerical knob: the study sweeping it, the parameter ordering its points."""

    name: str
    study: str
    parameter: str
    careful: str  # "smallest" or "largest": which end of ``parameter`` is the most careful


@dataclass(frozen=True)
class StabilitySettings:
    """The stability map (``biaxial.accuracy.stability``).

    ``dt_fractions``: scan grid; ``refine_steps``: bisections between the last stable and the
    first unstable value; ``tolerance``: relative error that still counts as accurate;
    ``n_particles``/``seed``: the dense packing; ``contact_times``: length of the dense probe
    (an isotropic ramp of ``strain``) in contact times t_c.
    """

    dt_fractions: tuple[float, ...] = (0.005, 0.01, 0.02, 0.05, 0.1, 0.2, 0.3, 0.4, 0.5, 0.6,
                                       0.7, 0.8, 1.0)
    refine_steps: int = 6
    tolerance: float = 0.01
    n_particles: int = 100
    seed: int = 1
    contact_times: float = 60.0
    strain: float = 1e-3


@dataclass(frozen=True)
class AccuracySettings:
    """The validated ``accuracy:`` block."""

    label: str
    baseline_study: str
    knobs: tuple[Knob, ...]
    realizations: tuple[int, ...]
    targets: dict[str, float]
    candidate_realizations: tuple[int, ...] = ()
    paper_seeds: int = 100
    n_bootstrap: int = 200
    bootstrap_seed: int = 5
    stability: StabilitySettings = field(default_factory=StabilitySettings)


def _fail(message: str) -> None:
    raise ParameterError(f"accuracy: {message}")


def _stability(block: Mapping[str, Any]) -> StabilitySettings:
    known = set(StabilitySettings.__dataclass_fields__)
    unknown = sorted(set(block) - known)
    if unknown:
        _fail(f"stability: unknown key {unknown[0]!r} (known: {', '.join(sorted(known))})")
    values = dict(block)
    if "dt_fractions" in values:
        grid = sorted(float(x) for x in values["dt_fractions"])
        if len(grid) < 2 or grid[0] <= 0 or grid[-1] > 2:
            _fail("stability: dt_fractions needs at least two values in (0, 2]")
        values["dt_fractions"] = tuple(grid)
    settings = StabilitySettings(**values)
    if settings.tolerance <= 0 or settings.n_particles < 10 or settings.contact_times <= 0:
        _fail("stability: tolerance and contact_times must be positive, n_particles >= 10")
    return settings


def from_config(config: Mapping[str, Any]) -> AccuracySettings:
    """The accuracy settings of a workflow config; ParameterError naming the bad key."""
    block = config.get("accuracy")
    if not isinstance(block, Mapping):
        _fail("the config has no 'accuracy:' block (run with --configfile config/accuracy.yaml)")
    known = {"label", "baseline_study", "knobs", "realizations", "candidate_realizations",
             "targets", "paper_seeds",
             "n_bootstrap", "bootstrap_seed", "stability"}
    unknown = sorted(set(block) - known)
    if unknown:
        _fail(f"unknown key {unknown[0]!r} (known: {', '.join(sorted(known))})")
    studies = config.get("studies") or {}
    baseline = block.get("baseline_study")
    if baseline not in studies:
        _fail(f"baseline_study {baseline!r} is not a study of the config")
    knobs = []
    for name, spec in (block.get("knobs") or {}).items():
        spec = dict(spec or {})
        if spec.get("study") not in studies:
            _fail(f"knob {name!r}: study {spec.get('study')!r} is not a study of the config")
        if spec.get("parameter") not in params.defaults():
            _fail(f"knob {name!r}: {spec.get('parameter')!r} is not a run parameter")
        if spec.get("careful") not in CAREFUL:
            _fail(f"knob {name!r}: careful must be one of {CAREFUL}, got {spec.get('careful')!r}")
        knobs.append(Knob(name, spec["study"], spec["parameter"], spec["careful"]))
    if not knobs:
        _fail("knobs: at least one knob is needed")
    targets = dict(DEFAULT_TARGETS)
    for key, value in (block.get("targets") or {}).items():
        if key not in DEFAULT_TARGETS:
            _fail(f"targets: unknown quantity {key!r} (known: {', '.join(QUANTITIES)})")
        if not isinstance(value, int | float) or value <= 0:
            _fail(f"targets: {key} must be a positive relative error, got {value!r}")
        targets[key] = float(value)
    realizations = tuple(sorted(int(n) for n in block.get("realizations") or ()))
    if not realizations or realizations[0] < 2:
        _fail("realizations: a list of ensemble sizes >= 2 is needed")
    n_seeds = _seed_count(config.get("seeds"))
    if realizations[-1] > n_seeds:
        _fail(f"realizations: {realizations[-1]} is more than the {n_seeds} seeds of the config")
    candidates = tuple(sorted(int(n) for n in block.get("candidate_realizations") or realizations))
    if candidates[0] < 1:
        _fail("candidate_realizations: realization counts must be >= 1")
    return AccuracySettings(
        label=str(block.get("label", "accuracy study")), baseline_study=baseline,
        knobs=tuple(knobs), realizations=realizations, targets=targets,
        candidate_realizations=candidates,
        paper_seeds=int(block.get("paper_seeds", 100)),
        n_bootstrap=int(block.get("n_bootstrap", 200)),
        bootstrap_seed=int(block.get("bootstrap_seed", 5)),
        stability=_stability(block.get("stability") or {}),
    )


def _seed_count(seeds: Any) -> int:
    from biaxial.points import seed_list

    return len(seed_list(seeds if seeds is not None else 1))
