"""From the accuracy settings to the study's manifest: points, seeds, references, files.

Every knob point is an ordinary workflow point (same rules, same ids), in a study named
``acc_<knob>`` with the knob's seeds. Each knob's reference is a point: the converged
quasi-static method on the same packings (``quasistatic``), the smallest or largest value of
the swept parameter, or the last explicit point. The manifest (``results/accuracy/study.yaml``)
records all of it, with the run, packing and benchmark files of every point and seed, for
``biaxial accuracy report``.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict
from pathlib import Path
from typing import Any

import yaml

from biaxial import params
from biaxial.accuracy.settings import (
    BASELINE_STUDY,
    QUASISTATIC_STUDY,
    STUDY_PREFIX,
    AccuracySettings,
    knob_points,
    peak_inertial_numbers,
    quasistatic_point,
    ramp_duration,
)
from biaxial.errors import ParameterError
from biaxial.files import read_yaml_mapping
from biaxial.params import points

__all__ = ["build_manifest", "manifest_text", "peak_inertial_numbers", "ramp_duration",
           "read_manifest"]
# (what, protocol or None) -> path of that file of (point, seed)
FileNamer = Callable[[str, str, int], str]
FILE_KINDS = ("isotropic", "shear", "packing")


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


def build_manifest(settings: AccuracySettings, fit_options: Mapping[str, Any],
                   files: FileNamer | None = None) -> dict[str, Any]:
    """The accuracy manifest (plain YAML types): baseline and quasi-static reference ids, the
    knobs (points, values, labels, reference), every point's parameters, seeds, packing group
    and files (``files(kind, point, seed)`` for each of ``FILE_KINDS``; none without it)."""
    full: dict[str, dict[str, Any]] = {}
    seeds: dict[str, set[int]] = {}

    def add(p: Mapping[str, Any], study_seeds: Sequence[int]) -> str:
        complete = params.validate(dict(p))
        pid = points.point_id(complete)
        full[pid] = complete
        seeds.setdefault(pid, set()).update(int(s) for s in study_seeds)
        return pid

    baseline = add(settings.baseline, settings.baseline_seeds)
    quasistatic = add(quasistatic_point(settings), settings.quasistatic_seeds)
    knobs = []
    for knob in settings.knobs:
        entries = []
        for made in knob_points(knob, settings.baseline):
            pid = add(made.parameters, knob.seeds)
            if any(e["point"] == pid for e in entries):
                continue
            entries.append({"point": pid, "value": made.value, "label": made.label,
                            "baseline": made.is_baseline})
        ids = [e["point"] for e in entries]
        if knob.kind == "parameter" and len({repr(full[i][knob.parameter]) for i in ids}) != len(ids):
            raise ParameterError(f"accuracy: knob {knob.name!r}: its points must differ in "
                                 f"{knob.parameter!r}")
        knobs.append({"name": knob.name, "study": STUDY_PREFIX + knob.name, "kind": knob.kind,
                      "parameter": knob.parameter, "reference_rule": knob.reference,
                      "reference": _reference(knob.reference, knob.parameter, ids, full,
                                              quasistatic),
                      "seeds": list(knob.seeds), "points": entries})
    stability = asdict(settings.stability)
    manifest_points = {}
    for pid in full:
        entry: dict[str, Any] = {"parameters": full[pid], "seeds": sorted(seeds[pid]),
                                 "packing_group": packing_group(full[pid])}
        if files is not None:
            entry["files"] = {kind: [files(kind, pid, s) for s in sorted(seeds[pid])]
                              for kind in FILE_KINDS}
        manifest_points[pid] = entry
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
        "points": manifest_points,
    }


def manifest_text(manifest: Mapping[str, Any]) -> str:
    """The manifest as YAML with a header line."""
    return ("# accuracy study: knobs, their points and references, every point's seeds and files\n"
            + yaml.safe_dump(dict(manifest), sort_keys=False))


def read_manifest(path: str | Path) -> dict[str, Any]:
    """Read ``study.yaml``; InputFileError naming the file and the missing key."""
    return read_yaml_mapping(path, "accuracy manifest", (
        "label", "baseline", "quasistatic", "knobs", "realizations", "targets",
        "interval_fraction", "points", "fit", "stability"))


