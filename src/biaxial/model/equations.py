"""The incremental constitutive model of Magnanimo and Luding (paper eqs. 14, 18-21).

Sign convention of the project: compression positive for stress and strain, so pure shear with
gamma > 0 (x compressed, y extended) gives tau > 0 and A > 0. In this convention

    dsigma_v = 2B deps_v + A S dgamma                          (eq. 18, first row)
    dtau     = A deps_v + 2G S dgamma                          (eq. 18, second row)
    S        = 1 - (tau / sigma_v) sign(dgamma) / s_max        (eq. 19)
    dA       = beta_A Phi (A_max - sign(dgamma) A) dgamma      (eq. 20), Phi = 1 or Phi = S

and, for monotonic loading, A(gamma) = sign(dgamma) A_max (1 - e^{-beta_A|gamma|})
+ A0 e^{-beta_A|gamma|} (eq. 21). All stresses and moduli in N/m (2D), strains dimensionless.

The path (eps_v, gamma) is prescribed on a grid of samples and taken as linear between two
samples, so sign(dgamma) is constant on each segment; each segment is integrated with
``substeps`` classical Runge-Kutta (RK4) steps. Reversals of dgamma happen at samples.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np
import xarray as xr

Phi = Literal["1", "S"]
PHI_CHOICES: tuple[Phi, ...] = ("1", "S")
# Attributes of the variables that ``integrate`` returns.
VARIABLE_ATTRS = {"sigma_v": {"units": "N/m", "long_name": "volumetric stress (model)"},
                  "tau": {"units": "N/m", "long_name": "deviatoric stress (model)"},
                  "A": {"units": "N/m", "long_name": "anisotropy modulus (model)"},
                  "S": {"units": "1", "long_name": "S of eq. 19"}}


@dataclass(frozen=True)
class ModelParameters:
    """Material parameters of the model (Table 2 of the paper).

    B, G, A_max in N/m; s_max (maximum |tau|/sigma_v) and beta_A dimensionless; ``phi``
    selects Phi = 1 (the paper) or Phi = S in the evolution of A (eq. 20).
    """

    B: float
    G: float
    s_max: float
    A_max: float
    beta_A: float
    phi: Phi = "1"

    def __post_init__(self) -> None:
        if self.phi not in PHI_CHOICES:
            raise ValueError(f"phi must be one of {PHI_CHOICES}, got {self.phi!r}")
        if not self.s_max > 0:
            raise ValueError(f"s_max must be positive, got {self.s_max}")


def anisotropy_monotonic(
    gamma: np.ndarray, A0: float, A_max: float, beta_A: float, direction: float = 1.0
) -> np.ndarray:
    """Eq. 21: A(gamma) for monotonic shear from gamma = 0 in ``direction`` = sign(dgamma).

    Units of A follow A0 and A_max (N/m, or dimensionless for A/2B).
    """
    decay = np.exp(-beta_A * np.abs(gamma))
    return direction * A_max * (1.0 - decay) + A0 * decay


def _rates(
    state: tuple[float, float, float], deps_v: float, dgamma: float, direction: float,
    params: ModelParameters,
) -> tuple[float, float, float]:
    """d(sigma_v, tau, A)/ds along a segment with strain increments (deps_v, dgamma) per unit s."""
    sigma_v, tau, anisotropy = state
    stress_ratio_factor = 1.0 - (tau / sigma_v) * direction / params.s_max  # S, eq. 19
    phi = stress_ratio_factor if params.phi == "S" else 1.0
    return (
        2.0 * params.B * deps_v + anisotropy * stress_ratio_factor * dgamma,
        anisotropy * deps_v + 2.0 * params.G * stress_ratio_factor * dgamma,
        params.beta_A * phi * (params.A_max - direction * anisotropy) * dgamma,
    )


def _rk4_step(
    state: tuple[float, float, float], h: float, deps_v: float, dgamma: float, direction: float,
    params: ModelParameters,
) -> tuple[float, float, float]:
    """One classical Runge-Kutta step of length h (in the segment parameter s)."""

    def shifted(rates: tuple[float, float, float], factor: float) -> tuple[float, float, float]:
        return tuple(x + factor * r for x, r in zip(state, rates, strict=True))

    k1 = _rates(state, deps_v, dgamma, direction, params)
    k2 = _rates(shifted(k1, 0.5 * h), deps_v, dgamma, direction, params)
    k3 = _rates(shifted(k2, 0.5 * h), deps_v, dgamma, direction, params)
    k4 = _rates(shifted(k3, h), deps_v, dgamma, direction, params)
    return tuple(
        x + h / 6.0 * (a + 2.0 * b + 2.0 * c + d)
        for x, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
    )


def integrate(
    params: ModelParameters,
    eps_v: np.ndarray,
    gamma: np.ndarray,
    sigma_v0: float,
    tau0: float,
    A0: float,
    substeps: int = 8,
) -> xr.Dataset:
    """Integrate eqs. 18-20 along the prescribed path (eps_v[i], gamma[i]), i = 0..n-1.

    Starts from sigma_v0, tau0 (N/m) and anisotropy A0 (N/m) at sample 0. Returns a Dataset on
    dimension ``sample`` with coordinates ``eps_v`` and ``gamma`` and variables ``sigma_v``,
    ``tau``, ``A`` (N/m) and ``S`` (eq. 19, evaluated with the sign of the increment that
    leads to each sample; 1 at sample 0).
    """
    eps_v = np.asarray(eps_v, dtype=float)
    gamma = np.asarray(gamma, dtype=float)
    if eps_v.shape != gamma.shape or eps_v.ndim != 1:
        raise ValueError("eps_v and gamma must be 1-D arrays of the same length")
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps}")
    n_samples = eps_v.size
    states = np.empty((n_samples, 3))
    states[0] = (sigma_v0, tau0, A0)
    stress_ratio_factor = np.ones(n_samples)
    h = 1.0 / substeps
    for i in range(1, n_samples):
        deps_v = float(eps_v[i] - eps_v[i - 1])
        dgamma = float(gamma[i] - gamma[i - 1])
        direction = float(np.sign(dgamma))
        state = tuple(float(x) for x in states[i - 1])
        for _ in range(substeps):
            state = _rk4_step(state, h, deps_v, dgamma, direction, params)
        states[i] = state
        stress_ratio_factor[i] = 1.0 - state[1] / state[0] * direction / params.s_max
    columns = {"sigma_v": states[:, 0], "tau": states[:, 1], "A": states[:, 2],
               "S": stress_ratio_factor}
    return xr.Dataset(
        {name: ("sample", values, dict(VARIABLE_ATTRS[name])) for name, values in columns.items()},
        coords={"eps_v": ("sample", eps_v), "gamma": ("sample", gamma)},
    )
