"""Synthetic ensembles in the format of ``biaxial gather``, made from the model plus noise.

The curves of each realization are the model's along a half-cosine ramp plus independent
Gaussian noise per sample; the stiffness tensor is built so that eqs. 15-17 give the model's
B, G and A (so A/2B of eq. 24 follows eq. 21 exactly before noise).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from biaxial import params as run_params
from biaxial.files import write_netcdf
from biaxial.model.equations import ModelParameters, integrate

TRUE_PARAMETERS = ModelParameters(B=5210.0, G=597.0, s_max=0.08, A_max=271.0, beta_A=72.4)
# Ten times softer in shear: tau/sigma_v is still rising over the default s_max range
# (gamma_c = s_max p0 / 2G = 0.067), so s_max has no plateau while eq. 21 is still identified.
NO_PLATEAU = ModelParameters(B=5210.0, G=60.0, s_max=0.08, A_max=271.0, beta_A=72.4)


def half_cosine(final: float, n_samples: int) -> np.ndarray:
    """Strain along a half-cosine ramp sampled equally in time, 0 to ``final``."""
    return final * 0.5 * (1.0 - np.cos(np.pi * np.linspace(0.0, 1.0, n_samples)))


def model_ensemble(
    protocol: str,
    parameters: ModelParameters = TRUE_PARAMETERS,
    n_realizations: int = 8,
    n_samples: int = 201,
    strain: float | None = None,
    stress_noise: float = 0.05,
    anisotropy_noise: float = 2e-4,
    A0: float = 0.0,
    seed: int = 0,
    seeds: list[int] | None = None,
) -> xr.Dataset:
    """An ensemble Dataset of ``protocol`` ('isotropic' or 'shear'); noise in N/m and 1."""
    attrs = run_params.defaults()
    p0 = attrs["p0"]
    if protocol == "isotropic":
        strain = attrs["isotropic.strain"] if strain is None else strain
        attrs["isotropic.strain"] = strain
        eps_v, gamma = half_cosine(strain, n_samples), np.zeros(n_samples)
        duration = attrs["isotropic.duration"]
    else:
        strain = attrs["shear.strain"] if strain is None else strain
        attrs["shear.strain"] = strain
        eps_v, gamma = np.zeros(n_samples), half_cosine(strain, n_samples)
        duration = attrs["shear.duration"]
    curve = integrate(parameters, eps_v, gamma, sigma_v0=p0, tau0=0.0, A0=A0)
    rng = np.random.default_rng(seed)
    shape = (n_realizations, n_samples)

    def noisy(values: np.ndarray, scale: float) -> np.ndarray:
        return values[np.newaxis, :] + scale * rng.standard_normal(shape)

    sigma_v = noisy(curve["sigma_v"].values, stress_noise)
    tau = noisy(curve["tau"].values, stress_noise)
    anisotropy = noisy(curve["A"].values / (2.0 * parameters.B), anisotropy_noise)
    bulk = np.full(shape, parameters.B)
    shear = np.full(shape, parameters.G)
    aniso_modulus = 2.0 * parameters.B * anisotropy
    eps_v2, gamma2 = np.broadcast_to(eps_v, shape), np.broadcast_to(gamma, shape)
    data = {
        "Lx": np.exp(-(eps_v2 + gamma2)),
        "Ly": np.exp(-(eps_v2 - gamma2)),
        "eps_xx": eps_v2 + gamma2,
        "eps_yy": eps_v2 - gamma2,
        "sigma_xx": sigma_v + tau,
        "sigma_yy": sigma_v - tau,
        "sigma_xy": np.zeros(shape),
        "sigma_v": sigma_v,
        "tau": tau,
        "C1111": bulk + shear + aniso_modulus,
        "C2222": bulk + shear - aniso_modulus,
        "C1122": bulk - shear,
        "C1212": bulk - shear,
        "B": bulk,
        "G": shear,
        "A": aniso_modulus,
        "anisotropy": anisotropy,
    }
    driving = "eps_v" if protocol == "isotropic" else "gamma"
    other = "gamma" if protocol == "isotropic" else "eps_v"
    data[other] = eps_v2 if other == "eps_v" else gamma2
    variables = {name: (("realization", "sample"), np.array(values)) for name, values in data.items()}
    for name, values in data.items():
        variables[f"{name}_mean"] = ("sample", np.mean(values, axis=0))
        variables[f"{name}_std"] = ("sample", np.std(values, axis=0))
    attrs.update(protocol=protocol, n_realizations=n_realizations)
    return xr.Dataset(
        variables,
        coords={
            "seed": ("realization", np.array(seeds or list(range(n_realizations)))),
            "time": ("sample", np.linspace(0.0, duration, n_samples)),
            driving: ("sample", eps_v if driving == "eps_v" else gamma),
        },
        attrs=attrs,
    )


def write_pair(directory: Path, seed: int = 0, shear_parameters: ModelParameters | None = None,
               **kwargs) -> tuple[Path, Path]:
    """Write an isotropic and a shear ensemble into ``directory``; return their paths.

    ``shear_parameters`` (default: those of ``kwargs`` or the true ones) make the shear one.
    """
    iso, shear = directory / "iso.nc", directory / "shear.nc"
    write_netcdf(model_ensemble("isotropic", seed=seed, **kwargs), iso)
    if shear_parameters is not None:
        kwargs = {**kwargs, "parameters": shear_parameters}
    write_netcdf(model_ensemble("shear", seed=seed + 1, **kwargs), shear)
    return iso, shear


def fit_record(parameters: ModelParameters = TRUE_PARAMETERS, A0: float = 0.0,
               n_realizations: int = 8) -> dict:
    """A fit record (fit.json layout) holding known parameters, intervals +-1 %."""
    values = {"B": parameters.B, "G": parameters.G, "s_max": parameters.s_max, "A0": A0,
              "A_max": parameters.A_max, "beta_A": parameters.beta_A,
              "A_max_over_2B": parameters.A_max / (2.0 * parameters.B)}
    units = {"B": "N/m", "G": "N/m", "A0": "N/m", "A_max": "N/m"}
    settings = {"bulk_window_eps_v": [0.0, 0.01], "shear_window": 2e-3,
                "plateau_range_gamma": [0.05, 0.08], "anisotropy_range_gamma": [0.0, 0.08],
                "run_parameters": run_params.defaults()}
    return {
        "n_realizations": n_realizations, "S0": 1.0, "settings": settings,
        "parameters": {
            name: {"value": value, "ci_low": value - 0.01 * abs(value),
                   "ci_high": value + 0.01 * abs(value), "spread": 0.05 * abs(value),
                   "unit": units.get(name, "1"), "method": "known", "reason": None}
            for name, value in values.items()
        },
        "window_dependence": [],
    }


def unidentify(record: dict, *names: str, reason: str = "no plateau of tau/sigma_v") -> dict:
    """``record`` (changed in place) with ``names`` unidentified as fit_ensembles leaves them."""
    for name in names:
        record["parameters"][name].update(value=float("nan"), ci_low=float("nan"),
                                          ci_high=float("nan"), spread=float("nan"),
                                          reason=f"{name}: {reason}")
    return record
