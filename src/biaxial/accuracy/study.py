"""From the workflow's study points to the accuracy study: knob values, references, manifest.

The knobs are swept one at a time around a baseline (``baseline_study``), each in its own
study of the workflow config, so every point is an ordinary workflow point (same rules, same
ids). Each knob's reference is its most careful point (smallest dt, slowest ramp, largest N,
tightest preparation tolerances); the realizations knob is studied by resampling the
baseline's realizations. The manifest (``results/accuracy/study.yaml``) records all of it for
``biaxial accuracy report``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import yaml

from biaxial import params
from biaxial.accuracy.settings import AccuracySettings
from biaxial.errors import ParameterError
from biaxial.files import read_yaml_mapping


def ramp_duration(inertial_number: float, strain: float, p: Mapping[str, Any]) -> float:
    """Half-cosine ramp duration T (s) whose peak inertial number is ``inertial_number``.

    The peak rate of eps_xx is strain pi/(2T) for both protocols (isotropic: eps_xx = eps_v,
    shear: eps_xx = gamma), and I = rate d_mean sqrt(density/p0) (``params.inertial_number``).
    """
    scale = params.mean_diameter(p) * math.sqrt(p["density"] / p["p0"])
    return strain * math.pi / 2.0 * scale / inertial_number


def peak_inertial_numbers(p: Mapping[str, Any]) -> dict[str, float]:
    """Peak inertial number of the isotropic and the shear ramp of a parameter set."""
    return {protocol: params.inertial_number(
        p[f"{protocol}.strain"] * math.pi / (2.0 * p[f"{protocol}.duration"]), p)
        for protocol in ("isotropic", "shear")}


def changed_parameters(p: Mapping[str, Any], baseline: Mapping[str, Any]) -> dict[str, Any]:
    """The parameters in which ``p`` differs from ``baseline``."""
    return {key: value for key, value in p.items() if baseline.get(key) != value}


def knob_points(parameter: str, careful: str, ids: Sequence[str],
                points: Mapping[str, Mapping[str, Any]]) -> list[str]:
    """Point ids ordered from the least to the most careful value of ``parameter``.

    Raises ParameterError when two points of the study share the value (the knob would not
    order them).
    """
    values = [points[pid][parameter] for pid in ids]
    if len(set(values)) != len(values):
        raise ParameterError(
            f"accuracy: the points of a knob study must differ in {parameter!r}, got {values}")
    order = sorted(ids, key=lambda pid: points[pid][parameter])
    return order if careful == "largest" else order[::-1]


def build_manifest(settings: AccuracySettings, points: Mapping[str, Mapping[str, Any]],
                   studies: Mapping[str, Sequence[str]], seeds: Sequence[int],
                   fit_options: Mapping[str, Any]) -> dict[str, Any]:
    """The accuracy manifest: baseline, knobs (points least to most careful, reference last),
    every point's parameters, seeds, targets and settings (plain YAML types)."""
    (baseline,) = studies[settings.baseline_study][:1] or [None]
    if baseline is None or len(studies[settings.baseline_study]) != 1:
        raise ParameterError(f"accuracy: baseline_study {settings.baseline_study!r} must hold "
                             "exactly one point")
    used = {baseline}
    knobs = []
    for knob in settings.knobs:
        ids = knob_points(knob.parameter, knob.careful, studies[knob.study], points)
        used.update(ids)
        knobs.append({
            "name": knob.name, "study": knob.study, "parameter": knob.parameter,
            "careful": knob.careful, "reference": ids[-1],
            "points": [{"point": pid, "value": points[pid][knob.parameter],
                        "changed": changed_parameters(points[pid], points[baseline])}
                       for pid in ids],
        })
    raw = asdict(settings)
    return {
        "label": settings.label,
        "seeds": [int(s) for s in seeds],
        "baseline": baseline,
        "knobs": knobs,
        "realizations": list(settings.realizations),
        "candidate_realizations": list(settings.candidate_realizations),
        "targets": dict(settings.targets),
        "paper": {"parameters": params.defaults(), "seeds": settings.paper_seeds},
        "n_bootstrap": settings.n_bootstrap,
        "bootstrap_seed": settings.bootstrap_seed,
        "stability": {**raw["stability"], "dt_fractions": list(settings.stability.dt_fractions)},
        "fit": dict(fit_options),
        "points": {pid: dict(points[pid]) for pid in sorted(used)},
    }


def manifest_text(manifest: Mapping[str, Any]) -> str:
    """The manifest as YAML with a header line."""
    return ("# accuracy study: knobs, their points (least to most careful) and references\n"
            + yaml.safe_dump(dict(manifest), sort_keys=False))


def read_manifest(path: str | Path) -> dict[str, Any]:
    """Read ``study.yaml``; InputFileError naming the file and the missing key."""
    return read_yaml_mapping(path, "accuracy manifest", (
        "label", "seeds", "baseline", "knobs", "realizations", "candidate_realizations",
        "targets", "paper", "points", "fit", "stability"))


def knob_axis(parameter: str) -> tuple[str, str]:
    """(axis label, how to read the x value of a point) of a knob: ramp durations are shown as
    the shear ramp's peak inertial number, everything else as the parameter itself."""
    if parameter.endswith(".duration"):
        return "peak inertial number I", "inertial_number"
    return parameter, "parameter"


def knob_x(parameter: str, p: Mapping[str, Any]) -> float:
    """The x value of a point on its knob's axis (see :func:`knob_axis`)."""
    if knob_axis(parameter)[1] == "inertial_number":
        return peak_inertial_numbers(p)[parameter.split(".")[0]]
    return float(p[parameter])
