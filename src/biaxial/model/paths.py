"""The fitted model on paths it was not fitted to: reversal, cyclic and biaxial ensembles.

The parameters come from the fit on isotropic compression and monotonic pure shear
(``fit.json``) and are not refitted: every variant below runs with the same fitted B, G,
s_max, A0, A_max, beta_A, and the reductions only switch terms of eqs. 18-20 off.

Variants, in the order of simplicity used for the least model (``VARIANTS``):

    elastic        A = 0 and S = 1: linear isotropic elasticity, dsigma_v = 2B deps_v, dtau = 2G dgamma
    no_anisotropy  A frozen at 0 (no eq. 20), S of eq. 19
    no_saturation  S = 1 (no eq. 19), A by eq. 20 (Phi = S is then Phi = 1)
    full_phi_1     eqs. 18-20 with Phi = 1 (the paper)
    full_phi_S     eqs. 18-20 with Phi = S

Predictions: reversal and cyclic ensembles are strain controlled, so the model runs along the
ensemble-mean (eps_v, gamma) from the ensemble-mean sigma_v, tau of sample 0 and the fitted A0
(as ``biaxial predict`` does). The biaxial ensemble is under mixed control: the model gets the
ensemble-mean eps_xx, starts from the mean sigma_xx and eps_yy of sample 0, and holds
sigma_yy at the ensemble's target, ``biaxial.stress_ratio`` times p0
(:func:`held_stress`; eq. 18 solved for deps_yy, :func:`biaxial.model.equations.integrate_mixed`).

Errors (one row per path, variant and quantity): tau, sigma_v and A/2B (eq. 24; the model's
A over its 2B) on reversal and cyclic paths; sigma_xx - sigma_yy and eps_v on the biaxial
path. ``rms_error`` = RMS over all samples of (prediction - ensemble mean), in N/m or 1;
``rms_over_p0`` the stresses' in units of p0; ``rms_over_std`` = rms_error / RMS over samples
of the ensemble std (ddof = 1): below 1 the prediction is within the realization-to-realization
scatter. (RMS error over RMS std rather than the RMS of error/std: the std is near 0 at the
start, where every prediction starts on the mean.)

Least model of a path: the first variant in ``VARIANTS`` whose ``rms_over_std`` is below 1 for
every quantity of the path.

Phi verdict of a path where Phi = 1 and Phi = S differ: the difference of the full model's
errors, Phi = S minus Phi = 1 (positive: Phi = 1 is closer), per quantity (rms_over_p0 for
stresses, rms_error for the dimensionless ones) and for the path as a whole ("all": the RMS
over the quantities of rms_over_std), with a 95 % percentile bootstrap interval over
realizations (resampled with replacement, fixed seed; the ensemble mean and std recomputed,
the predictions held: they depend on the realizations only through the mean start). Verdict
"Phi = 1" if the interval lies above 0, "Phi = S" below 0, "undecided" if it holds 0 (or
cannot be made: one realization).
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from biaxial.ensemble import load_ensemble, strain_path
from biaxial.errors import InputFileError
from biaxial.model.equations import ModelParameters, Phi, integrate, integrate_mixed
from biaxial.model.predict import missing_parameters, model_parameters
from biaxial.vocabulary.protocols import PATH_PROTOCOLS, PROTOCOLS

STRAIN_CONTROLLED = ("reversal", "cyclic")
# What each protocol's ensemble must hold (on ('realization', 'sample'), or on 'sample' for a
# coordinate such as the driving strain).
PATH_VARIABLES = ("eps_xx", "eps_yy", "eps_v", "gamma", "sigma_xx", "sigma_yy", "sigma_v", "tau",
                  "anisotropy")


@dataclass(frozen=True)
class Variant:
    """A reduction of the model: which terms of eqs. 18-20 are on, and Phi of eq. 20."""

    name: str
    description: str
    anisotropy: bool
    saturation: bool
    phi: Phi

    def parameters(self, fitted: ModelParameters) -> ModelParameters:
        """The fitted parameters with this variant's switches."""
        return replace(fitted, anisotropy=self.anisotropy, saturation=self.saturation, phi=self.phi)


VARIANTS = (
    Variant("elastic", "A = 0, S = 1: linear isotropic elasticity (2B, 2G)", False, False, "1"),
    Variant("no_anisotropy", "A = 0: A frozen at 0, S of eq. 19", False, True, "1"),
    Variant("no_saturation", "S = 1: no stress-ratio saturation, A of eq. 20", True, False, "1"),
    Variant("full_phi_1", "full model, Phi = 1 (the paper)", True, True, "1"),
    Variant("full_phi_S", "full model, Phi = S", True, True, "S"),
)
VARIANT_NAMES = tuple(variant.name for variant in VARIANTS)
PHI_VARIANTS = {"1": "full_phi_1", "S": "full_phi_S"}


# The compared quantities and their units; the stresses are also compared in units of p0.
QUANTITY_UNITS = {"tau": "N/m", "sigma_v": "N/m", "anisotropy": "1", "deviator": "N/m",
                  "eps_v": "1"}
STRESSES = ("tau", "sigma_v", "deviator")
PATH_QUANTITIES = {"reversal": ("tau", "sigma_v", "anisotropy"),
                   "cyclic": ("tau", "sigma_v", "anisotropy"),
                   "biaxial": ("deviator", "eps_v")}
ERROR_COLUMNS = ("path", "variant", "quantity", "unit", "rms_error", "rms_over_p0", "rms_over_std",
                 "n_realizations")
LEAST_COLUMNS = ("path", "least_model", "description", "simplicity", "max_rms_over_std",
                 "closest_variant", "closest_max_rms_over_std", "note")
VERDICT_COLUMNS = ("path", "quantity", "unit", "difference", "ci_low", "ci_high", "verdict",
                   "n_bootstrap", "note")
CONFIDENCE = 0.95


def load_path_ensemble(path: str | Path) -> xr.Dataset:
    """Open a reversal, cyclic or biaxial ensemble file and check what the analysis reads.

    InputFileError, one line naming the file and the cause: an ensemble of a protocol the
    model was fitted to (isotropic, shear) or of an unknown one, a missing, misshaped or
    non-finite variable, fewer than 2 samples.
    """
    dataset = load_ensemble(path, variables=PATH_VARIABLES)
    protocol, name = dataset.attrs["protocol"], repr(str(path))
    if protocol in PROTOCOLS:
        raise InputFileError(f"path ensemble file {name} holds protocol {protocol!r}, one the "
                             f"model is fitted to; give a {', '.join(PATH_PROTOCOLS)} ensemble")
    if protocol not in PATH_PROTOCOLS:
        raise InputFileError(f"path ensemble file {name} holds protocol {protocol!r}, not one "
                             f"of {', '.join(PATH_PROTOCOLS)}")
    return dataset


def realizations(ensemble: xr.Dataset, quantity: str) -> np.ndarray:
    """Values of ``quantity`` per realization and sample (a coordinate on 'sample' repeated)."""
    if quantity == "deviator":
        return realizations(ensemble, "sigma_xx") - realizations(ensemble, "sigma_yy")
    values = ensemble[quantity]
    if values.dims == ("sample",):
        return np.broadcast_to(values.values, (ensemble.sizes["realization"], values.size))
    return values.transpose("realization", "sample").values


def held_stress(ensemble: xr.Dataset) -> float:
    """The sigma_yy that the biaxial path's wall holds, N/m: ``biaxial.stress_ratio`` times
    p0 (the ratio 1 when the file does not record it)."""
    return float(ensemble.attrs.get("biaxial.stress_ratio", 1.0)) * float(ensemble.attrs["p0"])


def _start(ensemble: xr.Dataset, quantity: str) -> float:
    return float(realizations(ensemble, quantity)[:, 0].mean())


def predict_path(fit_record: Mapping[str, Any], ensemble: xr.Dataset,
                 variants: Sequence[Variant] = VARIANTS, substeps: int = 8) -> xr.Dataset:
    """Each variant's prediction along the ensemble's path (see the module docstring).

    Returns variables ``eps_xx``, ``eps_yy``, ``eps_v``, ``gamma`` (1), ``sigma_xx``,
    ``sigma_yy``, ``sigma_v``, ``tau``, ``deviator`` = sigma_xx - sigma_yy, ``A`` (N/m), ``S``
    and ``anisotropy`` = A/2B (1) on (``variant``, ``sample``). The fit record must identify
    every model parameter (``biaxial.model.predict.missing_parameters`` is empty).
    """
    protocol = ensemble.attrs["protocol"]
    A0 = float(fit_record["parameters"]["A0"]["value"])
    fitted = model_parameters(fit_record, "1")
    runs = []
    for variant in variants:
        params = variant.parameters(fitted)
        if protocol in STRAIN_CONTROLLED:
            eps_v, gamma = strain_path(ensemble)
            run = integrate(params, eps_v, gamma, _start(ensemble, "sigma_v"),
                            _start(ensemble, "tau"), A0, substeps).reset_coords()
            run = run.assign(sigma_xx=run.sigma_v + run.tau, sigma_yy=run.sigma_v - run.tau,
                             eps_xx=run.eps_v + run.gamma, eps_yy=run.eps_v - run.gamma)
        else:
            eps_xx = realizations(ensemble, "eps_xx").mean(axis=0)
            run = integrate_mixed(params, eps_xx, _start(ensemble, "sigma_xx"),
                                  held_stress(ensemble), A0, _start(ensemble, "eps_yy"),
                                  substeps).reset_coords()
        run = run.assign(deviator=run.sigma_xx - run.sigma_yy,
                         anisotropy=run.A / (2.0 * fitted.B))
        runs.append(run)
    prediction = xr.concat(runs, dim="variant")
    prediction = prediction.assign_coords(variant=[variant.name for variant in variants])
    prediction.attrs.update(protocol=protocol, substeps=substeps,
                            note="fitted on isotropic compression and monotonic pure shear; "
                            "the variants switch terms off and are not refitted")
    return prediction


def _rms(values: np.ndarray, axis: int = -1) -> np.ndarray:
    return np.sqrt(np.mean(np.square(values), axis=axis))


def _errors(values: np.ndarray, predicted: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """RMS over samples of (prediction - mean) and of the std, for realizations ``values``
    (..., realization, sample) against ``predicted`` (sample); the std NaN for one
    realization."""
    mean = values.mean(axis=-2)
    n_realizations = values.shape[-2]
    spread = (values.std(axis=-2, ddof=1) if n_realizations > 1
              else np.full(mean.shape, np.nan))
    return _rms(predicted - mean), _rms(spread)


def _scale(quantity: str, p0: float) -> float:
    """What a quantity's error is divided by in the verdict: p0 for stresses, 1 otherwise."""
    return p0 if quantity in STRESSES else 1.0


def error_rows(ensemble: xr.Dataset, prediction: xr.Dataset) -> list[dict[str, Any]]:
    """The error table of one path: one row per variant and quantity (``ERROR_COLUMNS``)."""
    protocol = ensemble.attrs["protocol"]
    p0 = float(ensemble.attrs["p0"])
    rows = []
    for variant in prediction["variant"].values:
        for quantity in PATH_QUANTITIES[protocol]:
            error, spread = _errors(realizations(ensemble, quantity),
                                    prediction[quantity].sel(variant=variant).values)
            rows.append({"path": protocol, "variant": str(variant), "quantity": quantity,
                         "unit": QUANTITY_UNITS[quantity], "rms_error": float(error),
                         "rms_over_p0": float(error) / p0 if quantity in STRESSES else math.nan,
                         "rms_over_std": float(error / spread) if spread > 0 else math.nan,
                         "n_realizations": ensemble.sizes["realization"]})
    return rows


def least_model(rows: Sequence[Mapping[str, Any]]) -> list[dict[str, Any]]:
    """Per path of the error ``rows``: the simplest variant (order of ``VARIANTS``) with
    rms_over_std < 1 for every quantity, and the closest variant (smallest worst ratio)."""
    result = []
    for path in dict.fromkeys(row["path"] for row in rows):
        worst = {}
        for variant in VARIANTS:
            ratios = [row["rms_over_std"] for row in rows
                      if row["path"] == path and row["variant"] == variant.name]
            if ratios:
                worst[variant.name] = max(ratios) if all(map(math.isfinite, ratios)) else math.nan
        within = [name for name, ratio in worst.items() if ratio < 1.0]
        finite = {name: ratio for name, ratio in worst.items() if math.isfinite(ratio)}
        closest = min(finite, key=finite.get) if finite else None
        least = within[0] if within else None
        if not finite:
            note = "no ensemble std (one realization): no comparison with the scatter"
        elif least is None:
            note = "no variant within the ensemble scatter"
        else:
            note = ""
        variant = VARIANTS[VARIANT_NAMES.index(least)] if least else None
        result.append({"path": path, "least_model": least or "",
                       "description": variant.description if variant else "",
                       "simplicity": VARIANT_NAMES.index(least) + 1 if least else math.nan,
                       "max_rms_over_std": worst[least] if least else math.nan,
                       "closest_variant": closest or "",
                       "closest_max_rms_over_std": finite[closest] if closest else math.nan,
                       "note": note})
    return result


def _phi_scores(values: Mapping[str, np.ndarray], prediction: xr.Dataset, quantities: Sequence[str],
                p0: float) -> dict[str, np.ndarray]:
    """Phi = S minus Phi = 1 differences of the errors per quantity and 'all', for the
    realization values (realization, sample) of each quantity."""
    differences: dict[str, np.ndarray] = {}
    normalised = {"1": [], "S": []}
    for quantity in quantities:
        error = {}
        for phi, name in PHI_VARIANTS.items():
            rms, spread = _errors(values[quantity], prediction[quantity].sel(variant=name).values)
            error[phi] = rms / _scale(quantity, p0)
            with np.errstate(divide="ignore", invalid="ignore"):
                normalised[phi].append(rms / spread)
        differences[quantity] = error["S"] - error["1"]
    differences["all"] = _rms(np.stack(normalised["S"]), axis=0) - _rms(np.stack(normalised["1"]),
                                                                        axis=0)
    return differences


def phi_verdict(ensemble: xr.Dataset, prediction: xr.Dataset, n_bootstrap: int,
                seed: int) -> list[dict[str, Any]]:
    """Phi = 1 or Phi = S on one path (``VERDICT_COLUMNS``; see the module docstring)."""
    protocol = ensemble.attrs["protocol"]
    quantities = PATH_QUANTITIES[protocol]
    p0 = float(ensemble.attrs["p0"])
    values = {quantity: realizations(ensemble, quantity) for quantity in quantities}
    n_realizations = ensemble.sizes["realization"]
    observed = _phi_scores(values, prediction, quantities, p0)
    same = all(np.array_equal(prediction[q].sel(variant=PHI_VARIANTS["1"]).values,
                              prediction[q].sel(variant=PHI_VARIANTS["S"]).values)
               for q in quantities)
    if n_realizations > 1:
        rng = np.random.default_rng(seed)
        draws_by_resample = []
        for _ in range(n_bootstrap):  # one resample at a time: memory of one ensemble
            picks = rng.integers(0, n_realizations, n_realizations)
            draws_by_resample.append(_phi_scores({q: v[picks] for q, v in values.items()},
                                                 prediction, quantities, p0))
        resampled = {key: np.array([draw[key] for draw in draws_by_resample])
                     for key in (*quantities, "all")}
    rows = []
    tail = 50.0 * (1.0 - CONFIDENCE)
    for quantity in (*quantities, "all"):
        if n_realizations > 1:
            draws = resampled[quantity][np.isfinite(resampled[quantity])]
            low, high = (np.percentile(draws, [tail, 100.0 - tail]) if draws.size
                         else (math.nan, math.nan))
        else:
            low = high = math.nan
        if low > 0:
            verdict = "Phi = 1"
        elif high < 0:
            verdict = "Phi = S"
        else:
            verdict = "undecided"
        if same:
            note = "Phi = 1 and Phi = S predict the same on this path"
        elif n_realizations == 1:
            note = "one realization: no interval"
        else:
            note = ""
        unit = "std" if quantity == "all" else "p0" if quantity in STRESSES else "1"
        rows.append({"path": protocol, "quantity": quantity, "unit": unit,
                     "difference": float(observed[quantity]), "ci_low": float(low),
                     "ci_high": float(high), "verdict": verdict,
                     "n_bootstrap": n_bootstrap if n_realizations > 1 else 0, "note": note})
    return rows


@dataclass(frozen=True)
class PathAnalysis:
    """The model on the paths of a set of ensembles (:func:`analyse_paths`): the model
    parameters the fit leaves unidentified (name -> reason; then there are no predictions),
    the predictions, the error rows (``ERROR_COLUMNS``), the least model per path
    (``LEAST_COLUMNS``) and the Phi verdicts (``VERDICT_COLUMNS``)."""

    missing: dict[str, str]
    predictions: dict[str, xr.Dataset]
    errors: list[dict[str, Any]]
    least: list[dict[str, Any]]
    verdicts: list[dict[str, Any]]


def analyse_paths(fit_record: Mapping[str, Any], ensembles: Mapping[str, xr.Dataset],
                  substeps: int, n_bootstrap: int, seed: int) -> PathAnalysis:
    """The model of ``fit_record`` on each path ensemble (protocol -> ensemble): its
    predictions (``substeps`` RK4 steps between samples), their errors, the least model
    and the Phi verdicts (``n_bootstrap`` resamples from ``seed``); no predictions, and so
    no rows, when the fit leaves a model parameter unidentified."""
    missing = missing_parameters(fit_record)
    predictions = {} if missing else {
        protocol: predict_path(fit_record, ensemble, substeps=substeps)
        for protocol, ensemble in ensembles.items()}
    errors = [row for protocol, prediction in predictions.items()
              for row in error_rows(ensembles[protocol], prediction)]
    verdicts = [row for protocol, prediction in predictions.items()
                for row in phi_verdict(ensembles[protocol], prediction, n_bootstrap, seed)]
    return PathAnalysis(missing, predictions, errors, least_model(errors), verdicts)
