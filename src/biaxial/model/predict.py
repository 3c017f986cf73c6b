"""Model predictions along the DEM strain paths, and their deviation from the DEM ensembles.

The model (eqs. 18-20, ``biaxial.model.equations``) runs with the fitted B, G, s_max, A_max, beta_A
along the ensemble-mean strain path (eps_v, gamma) of each protocol, from the measured
ensemble-mean sigma_v and tau of sample 0 and the fitted A0, once with Phi = 1 (the paper)
and once with Phi = S.

The model is one set of equations in which every one of B, G, s_max, A0, A_max and beta_A
enters both paths (a DEM isotropic path carries small gamma increments too). So if any of them
is unidentified, nothing is predicted: the prediction file keeps its layout with NaN values,
and its attributes ``missing_parameters`` and ``<protocol>_not_predicted`` say what the
prediction needed; the error table has NaN deviations and the same note.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import xarray as xr

from biaxial.ensemble import strain_path
from biaxial.model.equations import PHI_CHOICES, VARIABLE_ATTRS, ModelParameters, integrate
from biaxial.vocabulary.protocols import PROTOCOLS

PREDICTED = ("sigma_v", "tau", "A", "S")
ERROR_COLUMNS = ("protocol", "phi", "quantity", "rms_deviation", "rms_over_std", "rms_over_p0",
                 "note")
MODEL_INPUTS = ("B", "G", "s_max", "A0", "A_max", "beta_A")


def _value(fit_record: Mapping[str, Any], name: str) -> float:
    value = fit_record["parameters"][name]["value"]
    return math.nan if value is None else float(value)


def missing_parameters(fit_record: Mapping[str, Any]) -> dict[str, str]:
    """The model's parameters that the fit record leaves unidentified, with their reasons."""
    return {name: fit_record["parameters"][name].get("reason") or "no value"
            for name in MODEL_INPUTS if not math.isfinite(_value(fit_record, name))}


def model_parameters(fit_record: Mapping[str, Any], phi: str) -> ModelParameters:
    """ModelParameters from a fit record (fit.json layout)."""
    return ModelParameters(B=_value(fit_record, "B"), G=_value(fit_record, "G"),
                           s_max=_value(fit_record, "s_max"), A_max=_value(fit_record, "A_max"),
                           beta_A=_value(fit_record, "beta_A"), phi=phi)


def predict(fit_record: Mapping[str, Any], ensembles: Mapping[str, Any],
            substeps: int = 8) -> xr.Dataset:
    """Predicted sigma_v, tau, A, S for each protocol ('isotropic', 'shear') and Phi.

    Variables ``<protocol>_<quantity>`` on dimensions (``phi``, ``<protocol>_sample``), with
    the strain path as coordinates ``<protocol>_eps_v``, ``<protocol>_gamma`` and the time
    ``<protocol>_time`` (s). Stresses and A in N/m. With an unidentified model parameter the
    values are NaN and the attributes say why (see the module docstring).
    """
    A0 = _value(fit_record, "A0")
    missing = missing_parameters(fit_record)
    variables: dict[str, Any] = {}
    coords: dict[str, Any] = {"phi": ("phi", list(PHI_CHOICES),
                                      {"long_name": "Phi in dA/dgamma (eq. 20): '1' or 'S'"})}
    attrs: dict[str, Any] = {}
    for protocol in PROTOCOLS:
        ensemble = ensembles[protocol]
        eps_v, gamma = strain_path(ensemble)
        sigma_v0 = float(ensemble["sigma_v"].isel(sample=0).mean("realization"))
        tau0 = float(ensemble["tau"].isel(sample=0).mean("realization"))
        dim = f"{protocol}_sample"
        if missing:
            attrs[f"{protocol}_not_predicted"] = not_predicted(missing)
            blank = np.full((len(PHI_CHOICES), eps_v.size), np.nan)
            for quantity in PREDICTED:
                variables[f"{protocol}_{quantity}"] = (("phi", dim), blank.copy(),
                                                       dict(VARIABLE_ATTRS[quantity]))
        else:
            runs = [integrate(model_parameters(fit_record, phi), eps_v, gamma, sigma_v0, tau0,
                              A0, substeps) for phi in PHI_CHOICES]
            for quantity in PREDICTED:
                stacked = np.stack([run[quantity].values for run in runs])
                variables[f"{protocol}_{quantity}"] = (("phi", dim), stacked,
                                                       dict(runs[0][quantity].attrs))
        coords[f"{protocol}_eps_v"] = (dim, eps_v, {"units": "1", "long_name": "eps_v"})
        coords[f"{protocol}_gamma"] = (dim, gamma, {"units": "1", "long_name": "gamma"})
        coords[f"{protocol}_time"] = (dim, ensemble["time"].values, {"units": "s", "long_name": "time"})
    attrs.update({f"fit_{name}": _value(fit_record, name) for name in fit_record["parameters"]})
    if missing:
        attrs["missing_parameters"] = ", ".join(missing)
    attrs.update(S0=fit_record["S0"], substeps=substeps,
                 phi_note="Phi = '1' (the paper) or 'S' in dA/dgamma (eq. 20)")
    return xr.Dataset(variables, coords=coords, attrs=attrs)


def not_predicted(missing: Mapping[str, str]) -> str:
    """Why there is no prediction: the unidentified parameters the model needs."""
    return "the model needs " + "; ".join(
        f"{name} (unidentified: {reason.removeprefix(f'{name}: ')})"
        for name, reason in missing.items())


def _rms(values: np.ndarray) -> float:
    return float(np.sqrt(np.mean(np.square(values))))


def error_table(prediction: xr.Dataset, ensembles: Mapping[str, Any]) -> list[dict[str, Any]]:
    """RMS deviation of predicted sigma_v and tau from the ensemble mean (N/m), relative to the
    RMS ensemble std along the path and to p0. NaN relative to std for one realization; NaN
    throughout, with the reason as ``note``, for a protocol that was not predicted."""
    rows = []
    for protocol in PROTOCOLS:
        ensemble = ensembles[protocol]
        p0 = float(ensemble.attrs["p0"])
        note = str(prediction.attrs.get(f"{protocol}_not_predicted", ""))
        for phi in PHI_CHOICES:
            for quantity in ("sigma_v", "tau"):
                mean = ensemble[quantity].mean("realization").values
                spread = ensemble[quantity].std("realization").values
                predicted = prediction[f"{protocol}_{quantity}"].sel(phi=phi).values
                rms = _rms(predicted - mean)
                scale = _rms(spread) if ensemble.sizes["realization"] > 1 else math.nan
                rows.append({"protocol": protocol, "phi": phi, "quantity": quantity,
                             "rms_deviation": rms,
                             "rms_over_std": rms / scale if scale > 0 else math.nan,
                             "rms_over_p0": rms / p0, "note": note})
    return rows
