"""Synthetic reversal, cyclic and biaxial ensembles, made from a known model variant plus noise.

The layout is the one of ``biaxial gather`` for those protocols (every run variable on
('realization', 'sample'), ``<var>_mean`` and ``<var>_std``, ``seed``, ``time``, attributes
``protocol``, ``p0``, ``n_realizations`` and the run parameters). Reversal and cyclic are
strain controlled (eps_v = 0, gamma prescribed); biaxial has eps_xx prescribed and sigma_yy
held at p0, the model's eps_yy being the response (with noise, as a wall's position would
scatter).
"""

from __future__ import annotations

import numpy as np
import xarray as xr

from biaxial import params as run_params
from biaxial.model.equations import ModelParameters, integrate, integrate_mixed
from synthetic_ensembles import TRUE_PARAMETERS, half_cosine


def reversal_gamma(n_samples: int = 301, amplitude: float = 0.1) -> np.ndarray:
    """gamma from 0 to +amplitude, then back to -amplitude (half-cosine legs, the second twice
    as long and with twice the samples)."""
    first = n_samples // 3 + 1
    out = half_cosine(amplitude, first)
    back = amplitude - half_cosine(2.0 * amplitude, n_samples - first + 1)[1:]
    return np.concatenate([out, back])


def cyclic_gamma(n_cycles: int = 5, amplitude: float = 0.02, samples_per_cycle: int = 80
                 ) -> np.ndarray:
    """gamma = amplitude sin(2 pi t) over ``n_cycles`` cycles."""
    phase = np.linspace(0.0, n_cycles, n_cycles * samples_per_cycle + 1)
    return amplitude * np.sin(2.0 * np.pi * phase)


def path_ensemble(
    protocol: str,
    parameters: ModelParameters = TRUE_PARAMETERS,
    n_realizations: int = 8,
    stress_noise: float = 0.05,
    anisotropy_noise: float = 2e-4,
    strain_noise: float = 1e-6,
    A0: float = 0.0,
    seed: int = 0,
    n_samples: int = 301,
) -> xr.Dataset:
    """An ensemble of ``protocol`` ('reversal', 'cyclic' or 'biaxial') of ``parameters``
    (with its variant switches) plus Gaussian noise: ``stress_noise`` (N/m) on sigma_v and tau,
    ``anisotropy_noise`` on A/2B, ``strain_noise`` on eps_yy (biaxial only); ``n_samples``
    along reversal and biaxial paths, 80 per cycle of the cyclic one."""
    attrs = run_params.defaults()
    p0 = float(attrs["p0"])
    rng = np.random.default_rng(seed)
    if protocol == "biaxial":
        driving = half_cosine(0.1, n_samples)
    else:
        driving = reversal_gamma(n_samples) if protocol == "reversal" else cyclic_gamma()
    shape = (n_realizations, driving.size)

    def noisy(values: np.ndarray, scale: float) -> np.ndarray:
        return values[np.newaxis, :] + scale * rng.standard_normal(shape)

    if protocol == "biaxial":
        curve = integrate_mixed(parameters, driving, p0, p0, A0)
        eps_xx = np.broadcast_to(curve["eps_xx"].values, shape)
        eps_yy = noisy(curve["eps_yy"].values, strain_noise)
        eps_v, gamma = 0.5 * (eps_xx + eps_yy), 0.5 * (eps_xx - eps_yy)
    else:
        curve = integrate(parameters, np.zeros(shape[1]), driving, p0, 0.0, A0)
        eps_v, gamma = np.zeros(shape), np.broadcast_to(driving, shape)
        eps_xx, eps_yy = eps_v + gamma, eps_v - gamma
    sigma_v = noisy(curve["sigma_v"].values, stress_noise)
    tau = noisy(curve["tau"].values, stress_noise)
    anisotropy = noisy(curve["A"].values / (2.0 * parameters.B), anisotropy_noise)
    data = {"eps_xx": eps_xx, "eps_yy": eps_yy, "eps_v": eps_v, "gamma": gamma,
            "sigma_xx": sigma_v + tau, "sigma_yy": sigma_v - tau, "sigma_v": sigma_v, "tau": tau,
            "B": np.full(shape, parameters.B), "G": np.full(shape, parameters.G),
            "A": 2.0 * parameters.B * anisotropy, "anisotropy": anisotropy}
    driving_name = "eps_xx" if protocol == "biaxial" else "gamma"  # a coordinate, as gathered
    variables = {}
    for name, values in data.items():
        values = np.array(values)
        if name == driving_name:
            continue
        variables[name] = (("realization", "sample"), values)
        variables[f"{name}_mean"] = ("sample", values.mean(axis=0))
        variables[f"{name}_std"] = ("sample", values.std(axis=0, ddof=1) if n_realizations > 1
                                    else np.full(shape[1], np.nan))
    attrs.update(protocol=protocol, n_realizations=n_realizations, std_ddof=1)
    return xr.Dataset(variables, coords={
        "seed": ("realization", np.arange(1, n_realizations + 1)),
        "time": ("sample", np.linspace(0.0, 1.0, shape[1])),
        driving_name: ("sample", np.array(data[driving_name])[0])}, attrs=attrs)


def variant_parameters(variant_name: str, base: ModelParameters = TRUE_PARAMETERS
                       ) -> ModelParameters:
    """``base`` with the switches of the named variant of ``biaxial.model.paths``."""
    from biaxial.model.paths import VARIANTS

    variant = next(v for v in VARIANTS if v.name == variant_name)
    return variant.parameters(base)
