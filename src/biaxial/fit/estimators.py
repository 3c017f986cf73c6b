"""Model parameters from the DEM ensembles (paper sec. 4), with bootstrap confidence intervals.

Estimators, each applied to ensemble-mean curves (the project's convention, compression positive):

- B (eq. 14): half the slope of a straight line sigma_v = c + 2B eps_v fitted over the
  isotropic ramp (window as fractions of the final eps_v).
- G: the initial slope 2G S0 of tau(gamma) (S0 = 1, the sample starts isotropic), taken as the
  linear coefficient of a least-squares polynomial of degree ``shear_slope_degree`` over
  |gamma| <= ``shear_window``. A straight line (degree 1) is biased low by the curvature of
  tau(gamma) by about window/(2 gamma_c), gamma_c = s_max p0 / 2G ~ 0.007; degree 2 removes
  that first-order bias. ``window_dependence`` lists both over several windows.
- s_max (eq. 19): mean of tau/sigma_v over |gamma| in [plateau_end - plateau_fraction,
  plateau_end] x |gamma_max|, accepted as a plateau only if a straight line through
  tau/sigma_v changes by less than ``plateau_tolerance`` times its level over that range. The
  default range [0.5, 0.8] lies past the onset of the critical state and before the
  half-cosine ramp slows below 80 % of its peak rate: the DEM stress ratio relaxes as the ramp
  comes to rest, which the rate-independent model does not describe.
- A0, A_max, beta_A (eq. 21): least-squares fit (scipy curve_fit) of eq. 21 to the normalised
  anisotropy a = A/2B of eq. 24 (from the stiffness tensor), as the paper's Fig. 6, over
  |gamma| <= anisotropy_end x |gamma_max| (default 0.8: the same end as the s_max range, since
  A/2B also relaxes as the ramp comes to rest); A0 = a0 * 2B and A_max = a_max * 2B with B from the isotropic fit (the model's
  B), and A_max_over_2B = a_max. beta_A is identifiable only if beta_A |gamma_max| >= 3.

Uncertainty: the 95 % interval is the 2.5-97.5 percentile range over ``n_bootstrap`` resamples
of the realizations (with replacement; the mean curves are refitted), with a fixed seed;
``spread`` is the standard deviation of fits to single realizations. Realizations of the two
protocols are resampled jointly when both files hold the same seeds (same packings). With the
fit option ``shear_directions`` 2 the shear ensemble is pooled with the mirrored shear of the
same packings (protocol ``mirrored_shear``, sign-flipped): a realization is then a packing
with both its shears (:class:`Realizations`).

Linear response (``linear_response``, with a moduli ensemble of ``biaxial gather``): 2B, 2G S0,
A and A/2B at the start of the ramps from the rate-free response of each packing (eqs. 15-17,
24 of its stiffness tensor), each the mean over the realizations, with the 95 % percentile
interval of that mean over ``n_bootstrap`` resamples of the realizations and, as ``spread``,
the standard deviation of the single realizations.

Unidentified parameters: an estimator that fails on the ensemble means (too few samples in a
window, no plateau, a degenerate eq. 21 fit) leaves its parameters unidentified, with the
estimator's message as their ``reason``; the record keeps them with NaN value, interval and
spread, and every other parameter is still fitted. Only a fit that identifies nothing fails.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Callable, Collection
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np
from scipy.optimize import OptimizeWarning, curve_fit

from biaxial import params as run_params
from biaxial.errors import FitError, ParameterError
from biaxial.failures import missing_from_attrs
from biaxial.fit.settings import FitSettings
from biaxial.model.equations import anisotropy_monotonic
from biaxial.params.points import MODULI
from biaxial.vocabulary.protocols import MIRRORED_SHEAR

S0 = 1.0
__all__ = ["LINEAR_RESPONSE", "PARAMETERS", "Curves", "FitSettings", "Realizations", "estimate",
           "fit_ensembles", "identify", "linear_response", "matched_directions"]
PARAMETERS = ("B", "G", "s_max", "A0", "A_max", "beta_A", "A_max_over_2B")
UNITS = {"B": "N/m", "G": "N/m", "s_max": "1", "A0": "N/m", "A_max": "N/m", "beta_A": "1",
         "A_max_over_2B": "1"}
# The entries from the linear response: name -> (variable of the moduli ensemble, unit). B and
# G as the fit's (2B = d sigma_v/d eps_v, 2G S0 = d tau/d gamma at the start, S0 = 1), A0 the
# initial anisotropy A = d tau/d eps_v (eq. 16), A0_over_2B its normalised value (eq. 24).
LINEAR_RESPONSE = {"B": ("B", "N/m"), "G": ("G", "N/m"), "A0": ("A", "N/m"),
                   "A0_over_2B": ("anisotropy", "1")}
LINEAR_RESPONSE_METHOD = "linear_response"
SHEAR_WINDOWS = (2.5e-4, 5e-4, 1e-3, 2e-3, 4e-3, 8e-3)
BULK_WINDOWS = ((0.0, 0.25), (0.0, 0.5), (0.5, 1.0), (0.0, 1.0))
ANISOTROPY_ENDS = (0.6, 0.8, 0.9, 1.0)
PLATEAU_RANGES = ((0.3, 0.6), (0.5, 0.8), (0.6, 0.9), (0.7, 1.0), (0.8, 1.0), (0.9, 1.0))


@dataclass(frozen=True)
class Curves:
    """Curves one fit uses: isotropic sigma_v(eps_v); shear sigma_v, tau, a = A/2B vs gamma."""

    eps_v: np.ndarray
    sigma_v_iso: np.ndarray
    gamma: np.ndarray
    sigma_v_shear: np.ndarray
    tau_shear: np.ndarray
    anisotropy: np.ndarray


def _window(x: np.ndarray, low: float, high: float, parameter: str, what: str,
            min_points: int) -> np.ndarray:
    """Boolean mask of low <= x <= high; FitError naming ``parameter`` if too few points."""
    mask = (x >= low) & (x <= high)
    count = int(mask.sum())
    if count < min_points:
        raise FitError(
            f"{parameter}: only {count} samples with {what} in [{low:.4g}, {high:.4g}] "
            f"(need {min_points})"
        )
    return mask


def bulk_modulus(eps_v: np.ndarray, sigma_v: np.ndarray, window: tuple[float, float],
                 min_points: int = 5) -> float:
    """B (N/m): half the least-squares slope of sigma_v vs eps_v; window in fractions of eps_v[-1]."""
    eps_end = eps_v[-1]
    mask = _window(eps_v, window[0] * eps_end, window[1] * eps_end, "B", "eps_v", min_points)
    slope = np.polyfit(eps_v[mask], sigma_v[mask], 1)[0]
    return 0.5 * float(slope)


def initial_shear_slope(gamma: np.ndarray, tau: np.ndarray, gamma_window: float,
                        degree: int = 2, min_points: int = 5) -> float:
    """2G S0 (N/m): linear coefficient of a degree-``degree`` polynomial tau(gamma) near 0."""
    mask = _window(np.abs(gamma), 0.0, gamma_window, "G", "|gamma|", max(min_points, degree + 2))
    coefficients = np.polynomial.polynomial.polyfit(gamma[mask], tau[mask], degree)
    return float(coefficients[1])


def plateau_range(gamma: np.ndarray, fraction: float, end: float) -> tuple[float, float]:
    """|gamma| range [end - fraction, end] x max|gamma| of the s_max plateau."""
    gamma_max = float(np.abs(gamma).max())
    return (end - fraction) * gamma_max, end * gamma_max


def stress_ratio_plateau(gamma: np.ndarray, tau: np.ndarray, sigma_v: np.ndarray,
                         fraction: float, end: float, tolerance: float,
                         min_points: int = 5, check: bool = True) -> float:
    """s_max (1): plateau of sign(gamma) tau/sigma_v over ``plateau_range``.

    With ``check``, FitError unless the level is positive and flat within ``tolerance``.
    """
    magnitude = np.abs(gamma)
    low, high = plateau_range(gamma, fraction, end)
    mask = _window(magnitude, low, high, "s_max", "|gamma|", min_points)
    ratio = np.sign(gamma[-1]) * tau[mask] / sigma_v[mask]
    level = float(np.mean(ratio))
    if not check:
        return level
    slope = np.polyfit(magnitude[mask], ratio, 1)[0]
    change = abs(slope) * (high - low)
    if level <= 0.0:
        raise FitError(f"s_max: tau/sigma_v over |gamma| in [{low:.4g}, {high:.4g}] is "
                       f"{level:.3g}, not positive")
    if change > tolerance * level:
        raise FitError(
            f"s_max: no plateau of tau/sigma_v over |gamma| in [{low:.4g}, {high:.4g}]: "
            f"it changes by {change:.3g} there, more than {tolerance:g} x its level {level:.3g}"
        )
    return level


def anisotropy_evolution(gamma: np.ndarray, anisotropy: np.ndarray, min_beta_gamma: float = 3.0,
                         min_points: int = 5) -> tuple[float, float, float]:
    """(a0, a_max, beta_A) from a least-squares fit of eq. 21 to a(gamma) (monotonic shear).

    FitError if the path reverses, the fit fails, beta_A <= 0, a_max <= 0, or beta_A |gamma_max| <
    ``min_beta_gamma`` (A_max and beta_A then trade off and are not separately identified).
    """
    direction = float(np.sign(gamma[-1] - gamma[0]))
    if direction == 0.0 or np.any(np.diff(gamma) * direction < 0.0):
        raise FitError("A_max, beta_A: eq. 21 needs a monotonic shear path; gamma reverses")
    if gamma.size < max(min_points, 4):
        raise FitError(f"A_max, beta_A: only {gamma.size} samples along the shear ramp")
    gamma_max = float(np.abs(gamma).max())
    span = anisotropy[-max(1, gamma.size // 10):].mean() - anisotropy[0]
    rise = (anisotropy - anisotropy[0]) / span if span != 0.0 else np.zeros_like(anisotropy)
    half = np.abs(gamma[np.argmax(rise >= 0.5)]) if np.any(rise >= 0.5) else gamma_max / 10.0
    guess = (anisotropy[0], direction * (anisotropy[0] + span), math.log(2.0) / max(half, 1e-12))

    def eq21(g: np.ndarray, a0: float, a_max: float, beta: float) -> np.ndarray:
        return anisotropy_monotonic(g, a0, a_max, beta, direction)

    def eq21_jacobian(g: np.ndarray, a0: float, a_max: float, beta: float) -> np.ndarray:
        decay = np.exp(-beta * np.abs(g))
        return np.column_stack([decay, direction * (1.0 - decay),
                                -np.abs(g) * decay * (a0 - direction * a_max)])

    with warnings.catch_warnings():
        warnings.simplefilter("error", OptimizeWarning)
        try:
            (a0, a_max, beta), covariance = curve_fit(
                eq21, gamma, anisotropy, p0=guess, jac=eq21_jacobian, maxfev=5000,
            )
        except (RuntimeError, OptimizeWarning, ValueError) as exc:
            raise FitError(f"A_max, beta_A: the least-squares fit of eq. 21 failed ({exc})") from None
    if not np.all(np.isfinite(covariance)):
        raise FitError("A_max, beta_A: eq. 21 parameters are not identifiable (singular fit)")
    if beta <= 0.0:
        raise FitError(f"beta_A: the fit of eq. 21 gives beta_A = {beta:.3g} <= 0 (no saturation)")
    if a_max <= 0.0:
        raise FitError(f"A_max: anisotropy saturates against the shear direction (a_max = {a_max:.3g})")
    if beta * gamma_max < min_beta_gamma:
        raise FitError(
            f"beta_A: beta_A*|gamma_max| = {beta * gamma_max:.2f} < {min_beta_gamma:g}; the shear "
            f"ramp (|gamma_max| = {gamma_max:.3g}) is too short to separate A_max from beta_A"
        )
    return float(a0), float(a_max), float(beta)


def anisotropy_mask(gamma: np.ndarray, end: float) -> np.ndarray:
    """Samples with |gamma| <= end x max|gamma|, the range of the eq. 21 fit."""
    magnitude = np.abs(gamma)
    return magnitude <= end * magnitude.max() * (1.0 + 1e-12)


def identify(curves: Curves, settings: FitSettings, checks: bool = True
             ) -> tuple[dict[str, float], dict[str, str], list[str]]:
    """Every model parameter that one set of curves identifies, and why the others are not.

    Returns ``(values, reasons, causes)``: ``values`` has every key of ``PARAMETERS`` (NaN
    where unidentified), ``reasons`` maps each unidentified parameter to its cause, and
    ``causes`` lists the failed estimators' messages once each, in the order B, G, s_max,
    eq. 21. A failed eq. 21 fit leaves A0, A_max, beta_A and A_max_over_2B unidentified; a
    failed B leaves A0 = 2B a0 and A_max = 2B a_max unidentified too. ``checks``: see
    :func:`estimate`.
    """
    reasons: dict[str, str] = {}
    causes: list[str] = []

    def attempt(names: tuple[str, ...], function: Callable[[], Any], size: int = 1) -> Any:
        value, cause = _try(function, size)
        if cause is not None:
            causes.append(cause)
            reasons.update(dict.fromkeys(names, cause))
        return value

    bulk = attempt(("B",), lambda: bulk_modulus(curves.eps_v, curves.sigma_v_iso,
                                                settings.bulk_window, settings.min_points))
    slope = attempt(("G",), lambda: initial_shear_slope(
        curves.gamma, curves.tau_shear, settings.shear_window, settings.shear_slope_degree,
        settings.min_points))
    s_max = attempt(("s_max",), lambda: stress_ratio_plateau(
        curves.gamma, curves.tau_shear, curves.sigma_v_shear, settings.plateau_fraction,
        settings.plateau_end, settings.plateau_tolerance, settings.min_points, checks))
    in_range = anisotropy_mask(curves.gamma, settings.anisotropy_end)
    a0, a_max, beta = attempt(("A0", "A_max", "beta_A", "A_max_over_2B"), lambda: anisotropy_evolution(
        curves.gamma[in_range], curves.anisotropy[in_range], settings.min_beta_gamma,
        settings.min_points), size=3)
    if "B" in reasons:
        for name in ("A0", "A_max"):
            reasons.setdefault(name, f"{name} is 2B times the eq. 21 fit, and B is unidentified "
                                     f"({reasons['B']})")
    values = {"B": bulk, "G": slope / (2.0 * S0), "s_max": s_max, "A0": a0 * 2.0 * bulk,
              "A_max": a_max * 2.0 * bulk, "beta_A": beta, "A_max_over_2B": a_max}
    return values, reasons, causes


def estimate(curves: Curves, settings: FitSettings, strict: bool = True,
             checks: bool = True) -> dict[str, float]:
    """All model parameters (keys of ``PARAMETERS``) from one set of curves.

    With ``strict`` any parameter that cannot be identified raises one :class:`FitError`
    naming each of them and why; otherwise it (and what derives from it) is NaN and the others
    are still estimated (:func:`identify` also gives the reasons). Without ``checks`` the
    plateau-flatness test of s_max is skipped: it judges the shape of the ensemble-mean curve,
    while single realizations fluctuate too much in the critical state to pass it, and cutting
    them out would bias the bootstrap and the spread. Degenerate eq. 21 fits (a_max <= 0,
    beta_A |gamma_max| too small) are refused in every case.
    """
    values, _, causes = identify(curves, settings, checks)
    if strict and causes:
        raise FitError("; ".join(causes))
    return values


class Realizations:
    """Per-realization curves of both ensembles; ``mean(iso_rows, shear_rows)`` gives Curves.

    With a ``mirrored`` shear ensemble (protocol ``mirrored_shear``: the same packings sheared
    with y compressed), a realization's shear is its packing's pair of runs: the shear's rows
    and the mirror's with gamma, tau and the anisotropy sign-flipped (sigma_v as it is), which
    every mean, resample and single realization takes together. ``unmatched``: the seeds that
    only one of the two ensembles holds (a failed run), left out of both.
    """

    def __init__(self, isotropic: Any, shear: Any, mirrored: Any = None) -> None:
        self.unmatched: list[int] = []
        if mirrored is not None:
            shear, mirrored, self.unmatched = matched_directions(shear, mirrored)
        iso_seeds = [int(s) for s in isotropic["seed"].values]
        shear_seeds = [int(s) for s in shear["seed"].values]
        self.paired = sorted(iso_seeds) == sorted(shear_seeds) and len(set(iso_seeds)) == len(
            iso_seeds)
        if self.paired:  # same packings: align the shear rows on the isotropic seed order
            order = [shear_seeds.index(s) for s in iso_seeds]
            shear = shear.isel(realization=order)
            mirrored = None if mirrored is None else mirrored.isel(realization=order)
        self.eps_v = isotropic["eps_v"].values
        self.gamma = shear["gamma"].values
        self.sigma_v_iso = isotropic["sigma_v"].values
        self.sigma_v_shear = shear["sigma_v"].values
        self.tau_shear = shear["tau"].values
        self.anisotropy = shear["anisotropy"].values
        self.n_isotropic = self.sigma_v_iso.shape[0]
        self.n_shear = self.tau_shear.shape[0]
        self.directions = 1 if mirrored is None else 2
        if mirrored is not None:
            self.sigma_v_shear = np.concatenate([self.sigma_v_shear, mirrored["sigma_v"].values])
            self.tau_shear = np.concatenate([self.tau_shear, -mirrored["tau"].values])
            self.anisotropy = np.concatenate([self.anisotropy, -mirrored["anisotropy"].values])

    def mean(self, iso_rows: np.ndarray, shear_rows: np.ndarray) -> Curves:
        if self.directions == 2:  # each packing's mirrored run beside its shear
            shear_rows = np.concatenate([shear_rows, shear_rows + self.n_shear])
        return Curves(
            eps_v=self.eps_v,
            sigma_v_iso=self.sigma_v_iso[iso_rows].mean(axis=0),
            gamma=self.gamma,
            sigma_v_shear=self.sigma_v_shear[shear_rows].mean(axis=0),
            tau_shear=self.tau_shear[shear_rows].mean(axis=0),
            anisotropy=self.anisotropy[shear_rows].mean(axis=0),
        )

    def everything(self) -> Curves:
        return self.mean(np.arange(self.n_isotropic), np.arange(self.n_shear))


def matched_directions(shear: Any, mirrored: Any) -> tuple[Any, Any, list[int]]:
    """The shear and mirrored-shear ensembles on their common seeds, in the shear's order,
    and the seeds only one holds. FitError if they share no seed, were run with other
    parameters, or the mirror's gamma is not the shear's with the opposite sign."""
    from biaxial.files import file_parameters

    shear_seeds = [int(s) for s in shear["seed"].values]
    mirrored_seeds = [int(s) for s in mirrored["seed"].values]
    common = [seed for seed in shear_seeds if seed in mirrored_seeds]
    if not common:
        raise FitError("the shear and mirrored shear ensembles share no seed (no packing ran both)")
    recorded = file_parameters(shear.attrs), file_parameters(mirrored.attrs)
    differ = [key for key in run_params.defaults() if recorded[0].get(key) != recorded[1].get(key)]
    if differ:
        raise FitError(f"the mirrored shear ensemble was run with other parameters than the "
                       f"shear ensemble ({differ[0]!r}: {recorded[1].get(differ[0])!r} against "
                       f"{recorded[0].get(differ[0])!r})")
    if not np.allclose(-mirrored["gamma"].values, shear["gamma"].values, rtol=1e-9, atol=1e-15):
        raise FitError("the mirrored shear ensemble's gamma is not the shear's with the opposite "
                       "sign")
    unmatched = sorted(set(shear_seeds) ^ set(mirrored_seeds))
    return (shear.isel(realization=[shear_seeds.index(s) for s in common]),
            mirrored.isel(realization=[mirrored_seeds.index(s) for s in common]), unmatched)


def _collect(curve_sets: list[Curves], settings: FitSettings) -> np.ndarray:
    """Estimates for each set (rows, columns ``PARAMETERS``; NaN where a fit failed), without
    the plateau test (see ``estimate``)."""
    return np.array([[estimate(curves, settings, strict=False, checks=False)[name]
                      for name in PARAMETERS] for curves in curve_sets])


def bootstrap(data: Realizations, settings: FitSettings) -> np.ndarray:
    """Estimates for ``n_bootstrap`` resamples of the realizations (rows; NaN: failed)."""
    rng = np.random.default_rng(settings.bootstrap_seed)
    curve_sets = []
    for _ in range(settings.n_bootstrap):
        iso_rows = rng.integers(0, data.n_isotropic, data.n_isotropic)
        shear_rows = iso_rows if data.paired else rng.integers(0, data.n_shear, data.n_shear)
        curve_sets.append(data.mean(iso_rows, shear_rows))
    return _collect(curve_sets, settings)


def per_realization(data: Realizations, settings: FitSettings) -> np.ndarray:
    """Estimates from single realizations, isotropic i with shear i (rows; NaN: failed)."""
    count = min(data.n_isotropic, data.n_shear)
    return _collect([data.mean(np.array([i]), np.array([i])) for i in range(count)], settings)


def _try(function: Callable[[], Any], size: int = 1) -> tuple[Any, str | None]:
    """``(function(), None)``, or NaN (``size`` of them) and the FitError's message."""
    try:
        return function(), None
    except FitError as exc:
        return (math.nan if size == 1 else (math.nan,) * size), str(exc)


def window_dependence(curves: Curves, settings: FitSettings) -> list[dict[str, Any]]:
    """Estimates of B, G (2G S0 / 2), s_max, A_max/2B and beta_A over several windows (the
    defaults included)."""
    rows = []

    def add(parameter: str, method: str, window: list[float], count: int,
            function: Callable[[], float]) -> None:
        value, note = _try(function)
        row = {"parameter": parameter, "method": method, "window": [float(x) for x in window],
               "n_points": count, "value": value}
        if note:
            row["note"] = note
        rows.append(row)

    eps_end = curves.eps_v[-1]
    for low, high in BULK_WINDOWS:
        count = int(np.sum((curves.eps_v >= low * eps_end) & (curves.eps_v <= high * eps_end)))
        add("B", "line sigma_v(eps_v)", [low * eps_end, high * eps_end], count,
            lambda lo=low, hi=high: bulk_modulus(curves.eps_v, curves.sigma_v_iso, (lo, hi),
                                                 settings.min_points))
    for degree, label in ((1, "line tau(gamma)"), (2, "quadratic tau(gamma)")):
        for width in SHEAR_WINDOWS:
            count = int(np.sum(np.abs(curves.gamma) <= width))
            add("G", label, [0.0, width], count,
                lambda w=width, d=degree: initial_shear_slope(
                    curves.gamma, curves.tau_shear, w, d, settings.min_points) / (2.0 * S0))
    for start, end in PLATEAU_RANGES:
        low, high = plateau_range(curves.gamma, end - start, end)
        count = int(np.sum((np.abs(curves.gamma) >= low) & (np.abs(curves.gamma) <= high)))
        add("s_max", "mean tau/sigma_v", [low, high], count,
            lambda f=end - start, e=end: stress_ratio_plateau(
                curves.gamma, curves.tau_shear, curves.sigma_v_shear, f, e,
                settings.plateau_tolerance, settings.min_points))
    gamma_max = float(np.abs(curves.gamma).max())
    for end in ANISOTROPY_ENDS:
        mask = anisotropy_mask(curves.gamma, end)
        fitted, note = _try(lambda m=mask: anisotropy_evolution(
            curves.gamma[m], curves.anisotropy[m], settings.min_beta_gamma, settings.min_points),
            size=3)
        for name, value in (("A_max_over_2B", fitted[1]), ("beta_A", fitted[2])):
            row = {"parameter": name, "method": "eq. 21 fit to A/2B",
                   "window": [0.0, end * gamma_max], "n_points": int(mask.sum()), "value": value}
            if note:
                row["note"] = note
            rows.append(row)
    return rows


METHODS = {
    "B": "half the slope of a least-squares line sigma_v(eps_v), isotropic ensemble mean, "
         "eps_v in bulk_window_eps_v",
    "G": "2G S0 / 2 with S0 = 1: linear coefficient of a least-squares polynomial "
         "(degree shear_slope_degree) tau(gamma), shear ensemble mean, |gamma| <= shear_window",
    "s_max": "mean of tau/sigma_v of the shear ensemble means over plateau_range_gamma "
             "(a plateau: its change there < plateau_tolerance x its level)",
    "A0": "2B x a0, a0 from a least-squares fit of eq. 21 to A/2B (eq. 24), shear ensemble "
          "mean, |gamma| in anisotropy_range_gamma",
    "A_max": "2B x a_max, a_max from a least-squares fit of eq. 21 to A/2B (eq. 24), "
             "shear ensemble mean, |gamma| in anisotropy_range_gamma",
    "beta_A": "least-squares fit of eq. 21 to A/2B (eq. 24), shear ensemble mean, |gamma| in "
              "anisotropy_range_gamma",
    "A_max_over_2B": "a_max of the least-squares fit of eq. 21 to A/2B (eq. 24), |gamma| in "
                     "anisotropy_range_gamma",
}


def run_parameters(isotropic: Any, shear: Any) -> dict[str, Any]:
    """Run parameters of the study point from the ensemble attributes (isotropic.* from its
    file), decoded by :func:`biaxial.files.file_parameters`."""
    from biaxial.files import file_parameters

    recorded = {"isotropic": file_parameters(isotropic.attrs), "shear": file_parameters(shear.attrs)}
    found = {}
    for key in run_params.defaults():
        source = recorded["isotropic" if key.startswith("isotropic.") else "shear"]
        value = source.get(key, recorded["isotropic"].get(key))
        if value is not None:
            found[key] = value
    return found


def _failures(values: np.ndarray, notes: list[str], what: str, used_for: str,
              skip: Collection[str] = ()) -> dict[str, int]:
    """Count NaN estimates per parameter; add a note for each parameter that had some
    (except those in ``skip``: unidentified from the ensemble means, they get no interval)."""
    counts = {name: int(np.sum(~np.isfinite(values[:, i]))) for i, name in enumerate(PARAMETERS)}
    for name, count in counts.items():
        if count and name not in skip:
            notes.append(f"{name}: {count} of {len(values)} {what} could not be fitted; "
                         f"the {used_for} uses the others")
    return counts


def _nan_percentiles(values: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """2.5 and 97.5 percentiles per column over finite entries (NaN if none)."""
    low, high = np.full(values.shape[1], np.nan), np.full(values.shape[1], np.nan)
    for column in range(values.shape[1]):
        finite = values[np.isfinite(values[:, column]), column]
        if finite.size:
            low[column], high[column] = np.percentile(finite, [2.5, 97.5])
    return low, high


def _nan_std(values: np.ndarray) -> np.ndarray:
    """Sample standard deviation per column over finite entries (NaN if fewer than two)."""
    return np.array([np.std(c[np.isfinite(c)], ddof=1) if np.sum(np.isfinite(c)) > 1
                     else np.nan for c in values.T])


def linear_response(moduli: Any, settings: FitSettings) -> dict[str, Any]:
    """The ``linear_response`` block of fit.json from a moduli ensemble Dataset (variables on
    ``realization``): per entry of :data:`LINEAR_RESPONSE` the mean over the realizations,
    the 2.5-97.5 percentile interval of the mean over ``settings.n_bootstrap`` resamples of
    the realizations (with replacement, ``settings.bootstrap_seed``) and the sample standard
    deviation (ddof=1) of the realizations as ``spread``; NaN interval and spread for one
    realization."""
    values = np.column_stack([np.asarray(moduli[variable].values, dtype=float)
                              for variable, _ in LINEAR_RESPONSE.values()])
    count = values.shape[0]
    notes = []
    low = high = spread = np.full(len(LINEAR_RESPONSE), np.nan)
    if count > 1:
        rows = np.random.default_rng(settings.bootstrap_seed).integers(
            0, count, (settings.n_bootstrap, count))
        low, high = _nan_percentiles(values[rows].mean(axis=1))
        spread = values.std(axis=0, ddof=1)
    else:
        notes.append("single realization: no bootstrap interval and no spread (NaN)")
    mean = values.mean(axis=0)
    parameters = {
        name: {"value": float(mean[i]), "ci_low": float(low[i]), "ci_high": float(high[i]),
               "spread": float(spread[i]), "unit": unit, "method": LINEAR_RESPONSE_METHOD,
               "reason": None}
        for i, (name, (_, unit)) in enumerate(LINEAR_RESPONSE.items())}
    return {"method": LINEAR_RESPONSE_METHOD, "n_realizations": count, "confidence_level": 0.95,
            "n_bootstrap": settings.n_bootstrap, "bootstrap_seed": settings.bootstrap_seed,
            "variables": {name: variable for name, (variable, _) in LINEAR_RESPONSE.items()},
            "notes": notes, "parameters": parameters}


def fit_ensembles(isotropic: Any, shear: Any, settings: FitSettings | None = None,
                  moduli: Any = None, mirrored: Any = None) -> dict[str, Any]:
    """The fit record (the layout of fit.json) for an isotropic and a shear ensemble Dataset,
    and with a moduli ensemble Dataset (``moduli``) its :func:`linear_response` block. With
    ``settings.shear_directions`` 2, the mirrored shear ensemble Dataset (``mirrored``) is
    pooled with the shear (:class:`Realizations`); ParameterError if it is given with 1 or
    missing with 2.

    A parameter that the ensemble means do not identify is recorded as unidentified: value,
    interval and spread NaN, and its ``reason`` (None for identified parameters); the others
    are fitted as usual. Raises :class:`FitError` only if no parameter can be identified.
    """
    settings = settings or FitSettings()
    if (settings.shear_directions == 2) != (mirrored is not None):
        raise ParameterError(
            "fit option 'shear_directions' (--shear-directions) 2 needs the mirrored shear "
            "ensemble (--mirrored-shear), and 1 takes none"
            if mirrored is None else
            "a mirrored shear ensemble (--mirrored-shear) is pooled only with the fit option "
            "'shear_directions' (--shear-directions) 2")
    data = Realizations(isotropic, shear, mirrored)
    curves = data.everything()
    best, reasons, causes = identify(curves, settings)
    if len(reasons) == len(PARAMETERS):
        raise FitError("no model parameter can be identified: " + "; ".join(causes))
    notes = []
    if data.unmatched:
        notes.append(f"seeds {', '.join(map(str, data.unmatched))}: one of the two shear "
                     "directions did not run; left out of the shear fits")
    n_realizations = min(data.n_isotropic, data.n_shear)
    nan = np.full(len(PARAMETERS), np.nan)
    low = high = spread = nan
    bootstrap_failures: dict[str, int] = {}
    if max(data.n_isotropic, data.n_shear) > 1:
        resampled = bootstrap(data, settings)
        bootstrap_failures = _failures(resampled, notes, "bootstrap resamples", "interval",
                                       reasons)
        low, high = _nan_percentiles(resampled)
    else:
        notes.append("single realization: no bootstrap interval and no spread (NaN)")
    if n_realizations > 1:
        singles = per_realization(data, settings)
        _failures(singles, notes, "single realizations", "spread", reasons)
        spread = _nan_std(singles)
    eps_end = float(curves.eps_v[-1])
    gamma_max = float(np.abs(curves.gamma).max())
    record_settings = {
        **{key: value for key, value in asdict(settings).items() if key != "bulk_window"},
        "bulk_window_fraction": list(settings.bulk_window),
        "bulk_window_eps_v": [settings.bulk_window[0] * eps_end, settings.bulk_window[1] * eps_end],
        "plateau_range_gamma": list(plateau_range(curves.gamma, settings.plateau_fraction,
                                                  settings.plateau_end)),
        "anisotropy_range_gamma": [0.0, settings.anisotropy_end * gamma_max],
        "n_realizations_isotropic": data.n_isotropic,
        "n_realizations_shear": data.n_shear,
        "paired_realizations": data.paired,
        "bootstrap_failures": bootstrap_failures,
        "confidence_level": 0.95,
        "notes": notes,
        "run_parameters": run_parameters(isotropic, shear),
    }
    parameters = {}
    for i, name in enumerate(PARAMETERS):
        known = name not in reasons
        parameters[name] = {
            "value": best[name], "ci_low": float(low[i]) if known else math.nan,
            "ci_high": float(high[i]) if known else math.nan,
            "spread": float(spread[i]) if known else math.nan, "unit": UNITS[name],
            "method": METHODS[name], "reason": reasons.get(name),
        }
    ensembles = {"isotropic": isotropic, "shear": shear}
    if mirrored is not None:
        ensembles[MIRRORED_SHEAR] = mirrored
    if moduli is not None:
        ensembles[MODULI] = moduli
    missing = {protocol: {str(seed): cause for seed, cause in missing_from_attrs(ds.attrs).items()}
               for protocol, ds in ensembles.items()}
    record = {"n_realizations": n_realizations, "S0": S0, "settings": record_settings,
              "parameters": parameters, "window_dependence": window_dependence(curves, settings),
              "missing_seeds": missing}
    if moduli is not None:
        record[LINEAR_RESPONSE_METHOD] = linear_response(moduli, settings)
    return record
