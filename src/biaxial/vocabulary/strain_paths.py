"""Strain paths: half-cosine ramps, segments with mixed strain/stress control, and the presets.

Modelled on ``hoomd.variant``: a ramp is an object giving a value and its rate at time t. A
:class:`Segment` ramps each box axis's true strain (eps_xx, eps_yy; compression positive,
L = L0 exp(-eps)) by an increment over its duration with the half-cosine profile, or lets
that axis's wall (eqs. 7-8) hold a target stress instead. A :class:`StrainPath` is a
sequence of segments, each starting where the previous one ended and from rest (a half-cosine
starts and ends at zero rate). The presets are the two fitted protocols (:data:`PROTOCOLS`,
one segment each), the shear's mirror image (:data:`MIRRORED_SHEAR`) and the paths beyond
them (:data:`PATH_PROTOCOLS`), named in
:mod:`biaxial.vocabulary.protocols`.

Two segments compose: segments (d1, T1) and (d2, T2) of the same direction and the same peak
rate |d| pi/(2 T) visit exactly the box states of the single segment (d1 + d2, T1 + T2) at
that peak rate, in the same order; they differ only in time (the two-segment path comes to
rest at the junction). That is what "the same rate profile" means here.

A ramp's peak inertial number (:func:`peak_inertial_number`) and its inverse, the duration
that gives a ramp a wanted peak inertial number (:func:`duration_at_inertial_number`), join
the peak rate to ``scales.inertial_number``.
"""

from __future__ import annotations

import json
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from biaxial.vocabulary import scales
from biaxial.vocabulary.protocols import MIRRORED_SHEAR, PROTOCOLS, RUN_PROTOCOLS


@dataclass(frozen=True)
class HalfCosineRamp:
    """eps(t) = amplitude (1 - cos(pi t/duration))/2 for 0 <= t <= duration (held after).

    Starts and ends at rest: rate(0) = rate(duration) = 0, peak rate
    amplitude pi/(2 duration) at t = duration/2. ``amplitude`` is dimensionless, times in s.
    """

    amplitude: float
    duration: float

    def value(self, t: np.ndarray | float) -> np.ndarray | float:
        phase = np.clip(np.asarray(t, dtype=float) / self.duration, 0.0, 1.0)
        return self.amplitude * 0.5 * (1.0 - np.cos(np.pi * phase))

    def rate(self, t: np.ndarray | float) -> np.ndarray | float:
        """d eps/dt, 1/s."""
        t = np.asarray(t, dtype=float)
        inside = (t >= 0) & (t <= self.duration)
        return np.where(inside, self.amplitude * 0.5 * np.pi / self.duration
                        * np.sin(np.pi * t / self.duration), 0.0)

    @property
    def peak_rate(self) -> float:
        return abs(self.amplitude) * math.pi / (2.0 * self.duration)


AXES = ("xx", "yy")


@dataclass(frozen=True)
class Segment:
    """One segment of a strain path, ``duration`` s long.

    Axis xx (yy) ramps its strain by ``d_eps_xx`` (``d_eps_yy``, dimensionless, compression
    positive) along a half-cosine in the segment's own time, unless ``hold_xx`` (``hold_yy``)
    is set: then that axis's wall of eqs. 7-8 holds sigma_xx (sigma_yy) at that target, N/m,
    and its strain follows. One axis at least is strain-driven (see :func:`check_segment`).
    """

    duration: float
    d_eps_xx: float = 0.0
    d_eps_yy: float = 0.0
    hold_xx: float | None = None
    hold_yy: float | None = None

    def ramp(self, axis: str) -> HalfCosineRamp | None:
        """The half-cosine ramp of ``axis`` ("xx" or "yy"), None when that axis holds a stress."""
        if getattr(self, f"hold_{axis}") is not None:
            return None
        return HalfCosineRamp(getattr(self, f"d_eps_{axis}"), self.duration)

    @property
    def peak_rate(self) -> float:
        """Largest peak strain rate of the strain-driven axes, 1/s."""
        return max(ramp.peak_rate for ramp in (self.ramp(axis) for axis in AXES) if ramp is not None)


def check_segment(segment: Segment, where: str) -> None:
    """Raise ValueError (one line naming ``where``) for a segment no simulation can follow:
    a duration not positive and finite, a stress hold on both axes (nothing drives the
    strain), an axis that both ramps and holds, or a held stress target of 0 or below."""
    if not (math.isfinite(segment.duration) and segment.duration > 0.0):
        raise ValueError(f"{where}: duration {segment.duration!r} s must be positive")
    if segment.hold_xx is not None and segment.hold_yy is not None:
        raise ValueError(f"{where}: holds a stress on both axes; one axis at least must be "
                         "strain-driven")
    for axis in AXES:
        target = getattr(segment, f"hold_{axis}")
        if target is None:
            continue
        if not (math.isfinite(target) and target > 0.0):
            raise ValueError(f"{where}: stress target sigma_{axis} = {target!r} N/m must be positive")
        if getattr(segment, f"d_eps_{axis}") != 0.0:
            raise ValueError(f"{where}: axis {axis} both ramps eps_{axis} and holds sigma_{axis}")


@dataclass(frozen=True)
class StrainPath:
    """A sequence of segments (at least one), each starting where the last one ended."""

    segments: tuple[Segment, ...]

    def __post_init__(self) -> None:
        if not self.segments:
            raise ValueError("a strain path needs one segment at least")
        for number, segment in enumerate(self.segments):
            check_segment(segment, f"segment {number}")

    @property
    def start_times(self) -> np.ndarray:
        """Time at which each segment starts, s (the first at 0)."""
        return np.concatenate([[0.0], np.cumsum([s.duration for s in self.segments])[:-1]])

    @property
    def peak_rate(self) -> float:
        """Largest peak strain rate of any strain-driven axis of any segment, 1/s."""
        return max(segment.peak_rate for segment in self.segments)

    @property
    def holds_stress(self) -> bool:
        return any(s.hold_xx is not None or s.hold_yy is not None for s in self.segments)

    def strains(self, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Prescribed (eps_xx, eps_yy) at times ``t`` (s): the sum of the segments' ramps,
        each held at its end value after it. Only for paths that hold no stress."""
        if self.holds_stress:
            raise ValueError("the strains of a stress-holding path follow from the simulation")
        totals = []
        for axis in AXES:
            total = None
            for start, segment in zip(self.start_times, self.segments, strict=True):
                value = segment.ramp(axis).value(t - start)
                total = value if total is None else total + value
            totals.append(total)
        return totals[0], totals[1]

    def box_lengths(self, Lx0: float, Ly0: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Box lengths (m) at times ``t`` (s) for initial lengths Lx0, Ly0 (paths that hold
        no stress)."""
        eps_xx, eps_yy = self.strains(t)
        return Lx0 * np.exp(-eps_xx), Ly0 * np.exp(-eps_yy)


def segment_samples(durations: Sequence[float], n_samples: int) -> list[int]:
    """The samples of each segment of a path whose segments last ``durations`` (s), both
    ends included: every segment sampled as densely in time as the shortest, which has
    ``n_samples``, so segment k has round((n_samples - 1) T_k / T_min) + 1; successive
    segments share their junction sample, so the path records their sum less the
    junctions."""
    shortest = min(durations)
    return [round((n_samples - 1) * duration / shortest) + 1 for duration in durations]


def protocol_path(protocol: str, strain: float, duration: float) -> StrainPath:
    """Isotropic compression (eps_xx = eps_yy = eps_v) or pure shear (eps_xx = -eps_yy = gamma),
    one segment. ``strain`` is the final eps_v (isotropic) or gamma (shear)."""
    if protocol == "isotropic":
        return StrainPath((Segment(duration, strain, strain),))
    if protocol == "shear":
        return StrainPath((Segment(duration, strain, -strain),))
    raise ValueError(f"unknown protocol {protocol!r}")


def shear_segments(gammas: Sequence[float], peak_rate: float) -> tuple[Segment, ...]:
    """Pure-shear segments through the gamma values ``gammas`` (from 0), each at the same
    peak rate ``peak_rate`` (1/s): a change dg takes |dg| pi/(2 peak_rate) s."""
    segments = []
    previous = 0.0
    for gamma in gammas:
        change = gamma - previous
        segments.append(Segment(abs(change) * math.pi / (2.0 * peak_rate), change, -change))
        previous = gamma
    return tuple(segments)


def preset_path(protocol: str, p: Mapping[str, Any]) -> StrainPath:
    """The strain path of a ``biaxial run`` protocol at the validated parameters ``p``.

    - ``isotropic``, ``shear``: :func:`protocol_path` of ``<protocol>.strain/.duration``.
    - ``mirrored_shear``: the shear's mirror image, y compressed and x extended: gamma to
      -shear.strain in shear.duration s (the same sample strains with the opposite sign).
    - ``reversal``: pure shear to gamma = +reversal.strain in reversal.duration s, then back
      through 0 to -reversal.strain at the same peak rate (twice the duration).
    - ``cyclic``: cyclic.cycles pure-shear cycles 0 -> +a -> 0 -> -a -> 0 of amplitude
      a = cyclic.amplitude, each cyclic.duration s (a quarter cycle per half-cosine from
      0 to +-a, half a cycle from +-a to -+a).
    - ``biaxial``: eps_xx ramped to biaxial.strain in biaxial.duration s while the y wall
      holds sigma_yy at biaxial.stress_ratio p0.
    - ``custom``: :func:`custom_path` of custom.segments (canonical JSON text).

    Raises ValueError (one line) for an unknown protocol or a path no simulation can follow.
    """
    if protocol in PROTOCOLS:
        return protocol_path(protocol, p[f"{protocol}.strain"], p[f"{protocol}.duration"])
    if protocol == MIRRORED_SHEAR:
        return protocol_path("shear", -p["shear.strain"], p["shear.duration"])
    if protocol == "reversal":
        strain = p["reversal.strain"]
        return StrainPath(shear_segments([strain, -strain], HalfCosineRamp(strain, p["reversal.duration"]).peak_rate))
    if protocol == "cyclic":
        amplitude, cycles = p["cyclic.amplitude"], p["cyclic.cycles"]
        rate = HalfCosineRamp(amplitude, 0.25 * p["cyclic.duration"]).peak_rate
        turns = [amplitude * (-1.0) ** n for n in range(2 * cycles)] + [0.0]
        return StrainPath(shear_segments(turns, rate))
    if protocol == "biaxial":
        return StrainPath((Segment(p["biaxial.duration"], d_eps_xx=p["biaxial.strain"],
                                   hold_yy=p["biaxial.stress_ratio"] * p["p0"]),))
    if protocol == "custom":
        return custom_path(json.loads(p["custom.segments"] or "[]"))
    raise ValueError(f"unknown protocol {protocol!r} (choose from {', '.join(RUN_PROTOCOLS)})")


def peak_inertial_number(protocol: str, p: Mapping[str, Any]) -> float:
    """Peak inertial number of the ``protocol`` path at the validated parameters ``p``
    (dimensionless): its largest peak strain rate (:attr:`StrainPath.peak_rate`, 1/s) times
    d_mean sqrt(density/p0) (``scales.inertial_number``), as the engine records it."""
    return scales.inertial_number(preset_path(protocol, p).peak_rate, p)


def duration_at_inertial_number(inertial_number: float, strain: float,
                                p: Mapping[str, Any]) -> float:
    """Duration T (s) of a half-cosine ramp of amplitude ``strain`` whose peak inertial number
    is ``inertial_number``: the peak rate strain pi/(2T) (:attr:`HalfCosineRamp.peak_rate`)
    and I = rate d_mean sqrt(density/p0), d_mean = r_min + r_max, give
    T = strain (pi/2) d_mean sqrt(density/p0) / I."""
    scale = scales.mean_diameter(p) * math.sqrt(p["density"] / p["p0"])
    return strain * math.pi / 2.0 * scale / inertial_number


def custom_path(spec: Sequence[Mapping[str, float]]) -> StrainPath:
    """The path of ``custom.segments``: mappings with ``duration`` (s), the strain increments
    ``eps_xx``, ``eps_yy`` (default 0) and optionally ``sigma_xx`` or ``sigma_yy`` (N/m, that
    axis holds the stress). ValueError (one line naming the segment) for a bad one."""
    if not spec:
        raise ValueError("the custom protocol needs one segment at least in custom.segments")
    segments = []
    for number, item in enumerate(spec):
        unknown = sorted(set(item) - {"duration", "eps_xx", "eps_yy", "sigma_xx", "sigma_yy"})
        if unknown or "duration" not in item:
            raise ValueError(f"segment {number}: " + (f"unknown key {unknown[0]!r}" if unknown else "no duration"))
        values = {key: item[key] for key in item if item[key] is not None}
        if any(isinstance(v, bool) or not isinstance(v, int | float) for v in values.values()):
            raise ValueError(f"segment {number}: values must be numbers, got {dict(item)!r}")
        segments.append(Segment(float(values["duration"]), float(values.get("eps_xx", 0.0)),
                                float(values.get("eps_yy", 0.0)),
                                *(float(values[f"sigma_{axis}"]) if f"sigma_{axis}" in values else None
                                  for axis in AXES)))
    return StrainPath(tuple(segments))
