"""The incremental constitutive model of Magnanimo and Luding (paper eqs. 14, 18-21).

Sign convention of the project: compression positive for stress and strain, so pure shear with
gamma > 0 (x compressed, y extended) gives tau > 0 and A > 0. In this convention

    dsigma_v = 2B deps_v + A S dgamma                          (eq. 18, first row)
    dtau     = A deps_v + 2G S dgamma                          (eq. 18, second row)
    S        = 1 - (tau / sigma_v) sign(dgamma) / s_max        (eq. 19)
    dA       = beta_A Phi (A_max - sign(dgamma) A) dgamma      (eq. 20), Phi = 1 or Phi = S

and, for monotonic loading, A(gamma) = sign(dgamma) A_max (1 - e^{-beta_A|gamma|})
+ A0 e^{-beta_A|gamma|} (eq. 21). All stresses and moduli in N/m (2D), strains dimensionless.

Strain control (:func:`integrate`): the path (eps_v, gamma) is prescribed on a grid of samples
and taken as linear between two samples, so sign(dgamma) is constant on each segment; each
segment is integrated with ``substeps`` classical Runge-Kutta (RK4) steps. Reversals of dgamma
happen at samples.

Mixed control (:func:`integrate_mixed`, the biaxial test with a lateral wall): eps_xx is
prescribed (linear between samples) and sigma_yy held, dsigma_yy = dsigma_v - dtau = 0. With
deps_v = (deps_xx + deps_yy)/2 and dgamma = (deps_xx - deps_yy)/2, eq. 18 makes this linear in
the unknown deps_yy once sign(dgamma), and so S, is fixed:

    deps_yy = -deps_xx [(2B - A) - (2G - A) S] / [(2B - A) + (2G - A) S]
    dgamma  =  deps_xx (2B - A) / [(2B - A) + (2G - A) S]

S depends on sign(dgamma), which depends on the unknown: at the start of every RK4 sub-step both
signs are tried and the self-consistent one (sign of the resulting dgamma equal to the one
assumed) is kept for the whole sub-step. For 2B > A and (2B - A) + (2G - A) S > 0 (always so
for the paper's moduli, S in [0, 2]) exactly one sign is consistent; if both are, the previous
sub-step's sign is kept, and if neither is, the increment is refused (ValueError).

Reductions of the model (the fields ``anisotropy`` and ``saturation`` of ModelParameters, the
same integrators): ``anisotropy=False`` freezes A at 0 (no eq. 20, A0 ignored);
``saturation=False`` sets S = 1 in eqs. 18 and 20 (no stress-ratio saturation, eq. 19 off; Phi
= S is then Phi = 1).
"""

from __future__ import annotations

from collections.abc import Callable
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
                  "S": {"units": "1", "long_name": "S of eq. 19"},
                  "sigma_xx": {"units": "N/m", "long_name": "normal stress along x (model)"},
                  "sigma_yy": {"units": "N/m", "long_name": "normal stress along y (model)"},
                  "eps_yy": {"units": "1", "long_name": "strain along y (model)"},
                  "eps_v": {"units": "1", "long_name": "volumetric strain (model)"},
                  "gamma": {"units": "1", "long_name": "deviatoric strain (model)"}}
State = tuple[float, ...]


@dataclass(frozen=True)
class ModelParameters:
    """Material parameters of the model (Table 2 of the paper).

    B, G, A_max in N/m; s_max (maximum |tau|/sigma_v) and beta_A dimensionless; ``phi``
    selects Phi = 1 (the paper) or Phi = S in the evolution of A (eq. 20). The reductions:
    ``anisotropy=False`` freezes A at 0 (eq. 20 off), ``saturation=False`` sets S = 1 (eq. 19
    off); both True is the full model.
    """

    B: float
    G: float
    s_max: float
    A_max: float
    beta_A: float
    phi: Phi = "1"
    anisotropy: bool = True
    saturation: bool = True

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


def stress_ratio_factor(params: ModelParameters, sigma_v: float, tau: float,
                        direction: float) -> float:
    """S of eq. 19 for the loading direction sign(dgamma); 1 with ``saturation`` off."""
    if not params.saturation:
        return 1.0
    return 1.0 - (tau / sigma_v) * direction / params.s_max


def _rates(
    state: State, deps_v: float, dgamma: float, direction: float, params: ModelParameters,
) -> State:
    """d(sigma_v, tau, A)/ds along a segment with strain increments (deps_v, dgamma) per unit s."""
    sigma_v, tau, anisotropy = state
    factor = stress_ratio_factor(params, sigma_v, tau, direction)
    phi = factor if params.phi == "S" else 1.0
    growth = (params.beta_A * phi * (params.A_max - direction * anisotropy) * dgamma
              if params.anisotropy else 0.0)
    return (
        2.0 * params.B * deps_v + anisotropy * factor * dgamma,
        anisotropy * deps_v + 2.0 * params.G * factor * dgamma,
        growth,
    )


def _rk4_step(rates: Callable[[State], State], state: State, h: float) -> State:
    """One classical Runge-Kutta step of length h (in the segment parameter s)."""

    def shifted(slope: State, factor: float) -> State:
        return tuple(x + factor * r for x, r in zip(state, slope, strict=True))

    k1 = rates(state)
    k2 = rates(shifted(k1, 0.5 * h))
    k3 = rates(shifted(k2, 0.5 * h))
    k4 = rates(shifted(k3, h))
    return tuple(
        x + h / 6.0 * (a + 2.0 * b + 2.0 * c + d)
        for x, a, b, c, d in zip(state, k1, k2, k3, k4, strict=True)
    )


def _check_substeps(substeps: int) -> None:
    if substeps < 1:
        raise ValueError(f"substeps must be >= 1, got {substeps}")


def _dataset(columns: dict[str, np.ndarray], coords: dict[str, np.ndarray]) -> xr.Dataset:
    return xr.Dataset(
        {name: ("sample", values, dict(VARIABLE_ATTRS[name])) for name, values in columns.items()},
        coords={name: ("sample", values) for name, values in coords.items()},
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

    Starts from sigma_v0, tau0 (N/m) and anisotropy A0 (N/m; 0 if ``params.anisotropy`` is
    off) at sample 0. Returns a Dataset on dimension ``sample`` with coordinates ``eps_v`` and
    ``gamma`` and variables ``sigma_v``, ``tau``, ``A`` (N/m) and ``S`` (eq. 19, evaluated
    with the sign of the increment that leads to each sample; 1 at sample 0).
    """
    eps_v = np.asarray(eps_v, dtype=float)
    gamma = np.asarray(gamma, dtype=float)
    if eps_v.shape != gamma.shape or eps_v.ndim != 1:
        raise ValueError("eps_v and gamma must be 1-D arrays of the same length")
    _check_substeps(substeps)
    n_samples = eps_v.size
    states = np.empty((n_samples, 3))
    states[0] = (sigma_v0, tau0, A0 if params.anisotropy else 0.0)
    factor = np.ones(n_samples)
    h = 1.0 / substeps
    for i in range(1, n_samples):
        deps_v = float(eps_v[i] - eps_v[i - 1])
        dgamma = float(gamma[i] - gamma[i - 1])
        direction = float(np.sign(dgamma))

        def rates(state: State, deps_v: float = deps_v, dgamma: float = dgamma,
                  direction: float = direction) -> State:
            return _rates(state, deps_v, dgamma, direction, params)

        state = tuple(float(x) for x in states[i - 1])
        for _ in range(substeps):
            state = _rk4_step(rates, state, h)
        states[i] = state
        factor[i] = stress_ratio_factor(params, state[0], state[1], direction)
    return _dataset({"sigma_v": states[:, 0], "tau": states[:, 1], "A": states[:, 2], "S": factor},
                    {"eps_v": eps_v, "gamma": gamma})


def lateral_increment(params: ModelParameters, state: State, deps_xx: float, direction: float
                      ) -> tuple[float, float]:
    """(deps_yy, dgamma) that keep dsigma_yy = 0 under deps_xx, for an assumed sign(dgamma)
    ``direction`` (eq. 18 solved for deps_yy; see the module docstring). ``state`` is
    (sigma_v, tau, A) in N/m."""
    sigma_v, tau, anisotropy = state[:3]
    factor = stress_ratio_factor(params, sigma_v, tau, direction)
    bulk = 2.0 * params.B - anisotropy
    shear = (2.0 * params.G - anisotropy) * factor
    return -deps_xx * (bulk - shear) / (bulk + shear), deps_xx * bulk / (bulk + shear)


def consistent_direction(params: ModelParameters, state: State, deps_xx: float,
                         previous: float) -> float:
    """The sign of dgamma under mixed control that reproduces itself: both signs are tried in
    :func:`lateral_increment`; if both are consistent, ``previous`` is kept (+1 at the start).
    0 for deps_xx = 0. ValueError if no sign is consistent."""
    if deps_xx == 0.0:
        return 0.0
    consistent = [sign for sign in (1.0, -1.0)
                  if np.sign(lateral_increment(params, state, deps_xx, sign)[1]) == sign]
    if not consistent:
        raise ValueError(f"no self-consistent sign of dgamma for deps_xx = {deps_xx:.3g} at "
                         f"sigma_v, tau, A = {state[0]:.6g}, {state[1]:.6g}, {state[2]:.6g}")
    if len(consistent) == 2:
        return previous if previous != 0.0 else 1.0
    return consistent[0]


def integrate_mixed(
    params: ModelParameters,
    eps_xx: np.ndarray,
    sigma_xx0: float,
    sigma_yy0: float,
    A0: float,
    eps_yy0: float = 0.0,
    substeps: int = 8,
) -> xr.Dataset:
    """Integrate eqs. 18-20 with eps_xx[i] prescribed and sigma_yy held at ``sigma_yy0``.

    Starts from sigma_xx0, sigma_yy0, A0 (N/m; A0 ignored with ``params.anisotropy`` off) and
    eps_yy0 at sample 0; eps_xx is linear between samples, each segment integrated with
    ``substeps`` RK4 steps of the state (sigma_v, tau, A, eps_yy), sign(dgamma) resolved at the
    start of each sub-step (:func:`consistent_direction`). Returns a Dataset on ``sample``
    with coordinate ``eps_xx`` and variables ``eps_yy``, ``eps_v``, ``gamma`` (1),
    ``sigma_xx``, ``sigma_yy``, ``sigma_v``, ``tau``, ``A`` (N/m) and ``S`` (eq. 19 with the
    last sub-step's sign; 1 at sample 0).
    """
    eps_xx = np.asarray(eps_xx, dtype=float)
    if eps_xx.ndim != 1:
        raise ValueError("eps_xx must be a 1-D array")
    _check_substeps(substeps)
    n_samples = eps_xx.size
    states = np.empty((n_samples, 4))
    states[0] = (0.5 * (sigma_xx0 + sigma_yy0), 0.5 * (sigma_xx0 - sigma_yy0),
                 A0 if params.anisotropy else 0.0, eps_yy0)
    factor = np.ones(n_samples)
    h = 1.0 / substeps
    direction = 0.0
    for i in range(1, n_samples):
        deps_xx = float(eps_xx[i] - eps_xx[i - 1])
        state = tuple(float(x) for x in states[i - 1])
        for _ in range(substeps):
            direction = consistent_direction(params, state, deps_xx, direction)

            def rates(state: State, deps_xx: float = deps_xx, direction: float = direction
                      ) -> State:
                deps_yy, dgamma = lateral_increment(params, state, deps_xx, direction)
                return (*_rates(state[:3], 0.5 * (deps_xx + deps_yy), dgamma, direction, params),
                        deps_yy)

            state = _rk4_step(rates, state, h)
        states[i] = state
        factor[i] = stress_ratio_factor(params, state[0], state[1], direction)
    sigma_v, tau, eps_yy = states[:, 0], states[:, 1], states[:, 3]
    return _dataset({"eps_yy": eps_yy, "eps_v": 0.5 * (eps_xx + eps_yy),
                     "gamma": 0.5 * (eps_xx - eps_yy), "sigma_xx": sigma_v + tau,
                     "sigma_yy": sigma_v - tau, "sigma_v": sigma_v, "tau": tau, "A": states[:, 2],
                     "S": factor}, {"eps_xx": eps_xx})
