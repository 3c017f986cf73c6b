"""Physical scales of a parameter set: disc mass, contact time and time step (eq. 6), mean
diameter and the inertial number. Plain functions of the flat parameter mapping (SI units)."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any


def mass(radius: Any, density: float) -> Any:
    """Disc mass density*pi*r^2, kg (2D: density in kg/m^2)."""
    return density * math.pi * radius**2


def contact_time(k: float, m_min: float) -> float:
    """Undamped contact half-period t_c = pi/sqrt(2k/m_min) of the smallest pair, s (eq. 6).

    The reduced mass of two smallest discs is m_min/2.
    """
    return math.pi / math.sqrt(2.0 * k / m_min)


def time_step(params: Mapping[str, Any], fraction_key: str = "dt_fraction") -> float:
    """dt = fraction * t_c, s (eq. 6: t_c/50 ~ 1.3e-5 s for Table 1).

    ``fraction_key`` names the fraction: ``dt_fraction`` (ramps), ``prepare.dt_fraction``
    (wall preparation) or ``quasistatic.dt_max`` (the minimiser's largest step).
    """
    m_min = mass(params["r_min"], params["density"])
    return params[fraction_key] * contact_time(params["k"], m_min)


def mean_diameter(params: Mapping[str, Any]) -> float:
    """Mean disc diameter for radii uniform in [r_min, r_max], m."""
    return params["r_min"] + params["r_max"]


def inertial_number(strain_rate: float, params: Mapping[str, Any]) -> float:
    """I = rate * d_mean * sqrt(density/p0), dimensionless."""
    return strain_rate * mean_diameter(params) * math.sqrt(params["density"] / params["p0"])
