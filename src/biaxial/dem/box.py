"""Strain ramps and the prescribed box path they define (the strain-controlled protocols).

Modelled on ``hoomd.variant``: a ramp is an object giving a value and its rate at time t; a
strain path pairs two ramps (eps_xx, eps_yy) and turns them into box lengths
L(t) = L0 exp(-eps(t)) (true strain, compression positive, the project's convention).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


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


@dataclass(frozen=True)
class StrainPath:
    """A homogeneous biaxial strain path: eps_xx(t) and eps_yy(t) (compression positive)."""

    eps_xx: HalfCosineRamp
    eps_yy: HalfCosineRamp

    def box_lengths(self, Lx0: float, Ly0: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Box lengths (m) at times ``t`` (s) for initial lengths Lx0, Ly0."""
        return Lx0 * np.exp(-self.eps_xx.value(t)), Ly0 * np.exp(-self.eps_yy.value(t))


PROTOCOLS = ("isotropic", "shear")
DRIVING_STRAIN = {"isotropic": "eps_v", "shear": "gamma"}  # the strain each protocol ramps


def protocol_path(protocol: str, strain: float, duration: float) -> StrainPath:
    """Isotropic compression (eps_xx = eps_yy = eps_v) or pure shear (eps_xx = -eps_yy = gamma).

    ``strain`` is the final eps_v (isotropic) or gamma (shear).
    """
    ramp = HalfCosineRamp(strain, duration)
    if protocol == "isotropic":
        return StrainPath(ramp, ramp)
    if protocol == "shear":
        return StrainPath(ramp, HalfCosineRamp(-strain, duration))
    raise ValueError(f"unknown protocol {protocol!r}")
