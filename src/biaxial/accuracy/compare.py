"""Errors of one study point against its reference: fitted quantities and stress curves.

Fitted quantities (relative to the reference): 2B, 2G S0, s_max, A_max/2B, beta_A, each from
``biaxial.fit.estimate`` on the ensemble means with the workflow's fit settings. The 95 %
interval of a deviation comes from a bootstrap over realizations; when both points hold the
same seeds the resamples are paired (the same seeds drawn for both), which keeps the
correlation of points that share packings (e.g. two ramp speeds) out of the interval.
A quantity that cannot be identified at a point (e.g. beta_A from too short a shear ramp)
gets no numbers and the point keeps the FitError's cause; the other quantities of the point
are still compared.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, fields
from typing import Any

import numpy as np

from biaxial.accuracy.settings import QUANTITIES
from biaxial.dem.box import DRIVING_STRAIN
from biaxial.errors import FitError, ParameterError
from biaxial.fit import FitSettings, Realizations, estimate

CURVE_QUANTITIES = ("sigma_v", "tau")


def fit_settings(options: Mapping[str, Any]) -> FitSettings:
    """FitSettings from the config's ``fit:`` block (the options of ``biaxial fit``)."""
    known = {f.name for f in fields(FitSettings)}
    unknown = sorted(set(options) - known)
    if unknown:
        raise ParameterError(f"fit: unknown option {unknown[0]!r} (known: {', '.join(sorted(known))})")
    values = dict(options)
    if "bulk_window" in values:
        values["bulk_window"] = tuple(values["bulk_window"])
    return FitSettings(**values)


def quantities(estimates: Mapping[str, float], S0: float = 1.0) -> dict[str, float]:
    """The compared quantities (QUANTITIES) from a fit's parameters: 2B and 2G S0 in N/m."""
    return {"2B": 2.0 * estimates["B"], "2G_S0": 2.0 * estimates["G"] * S0,
            "s_max": estimates["s_max"], "A_max_over_2B": estimates["A_max_over_2B"],
            "beta_A": estimates["beta_A"]}


@dataclass
class Ensembles:
    """The isotropic and shear ensembles of one point, with their curves for fitting."""

    isotropic: Any
    shear: Any

    def __post_init__(self) -> None:
        self.data = Realizations(self.isotropic, self.shear)
        self.seeds = [int(s) for s in self.isotropic["seed"].values]

    @property
    def n_realizations(self) -> int:
        return min(self.data.n_isotropic, self.data.n_shear)

    def parameters(self, settings: FitSettings) -> dict[str, float]:
        """The model parameters (``biaxial.fit.PARAMETERS``) of all realizations; FitError."""
        return estimate(self.data.everything(), settings)

    def fit(self, rows: np.ndarray | None, settings: FitSettings,
            strict: bool = True) -> dict[str, float]:
        """Quantities from the mean over ``rows`` (all realizations if None). With ``strict``
        an unidentifiable parameter raises FitError, otherwise its quantities are NaN."""
        if rows is None:
            curves = self.data.everything()
        else:
            shear_rows = rows if self.data.paired else rows % self.data.n_shear
            curves = self.data.mean(rows % self.data.n_isotropic, shear_rows)
        return quantities(estimate(curves, settings, strict=strict))


def _relative(value: float, reference: float) -> float:
    return (value - reference) / reference if reference != 0.0 else math.nan


def deviation(point: Ensembles, reference: Ensembles, settings: FitSettings,
              n_bootstrap: int, seed: int) -> dict[str, Any]:
    """Relative deviation of each quantity from the reference, with a 95 % bootstrap interval.

    Returns ``{"status": {q: "ok"|"failed"}, "cause": str, "values": {q: value},
    "deviation": {q: (delta, low, high)}, "bootstrap_failures": int}``; deviations are
    (point - ref)/ref, NaN for a failed quantity; ``cause`` names the first FitError of the
    point (or of the reference), "" when both fit completely.
    """
    cause = ""
    for label, ensembles in (("", point), ("reference: ", reference)):
        try:
            ensembles.fit(None, settings)
        except FitError as exc:
            cause = cause or f"{label}{exc}"
    values = point.fit(None, settings, strict=False)
    ref_values = reference.fit(None, settings, strict=False)
    paired = point.seeds == reference.seeds
    rng = np.random.default_rng(seed)
    table = np.full((n_bootstrap, len(QUANTITIES)), np.nan)
    for row in range(n_bootstrap):
        rows = rng.integers(0, point.n_realizations, point.n_realizations)
        ref_rows = rows if paired else rng.integers(0, reference.n_realizations,
                                                    reference.n_realizations)
        a = point.fit(rows, settings, strict=False)
        b = reference.fit(ref_rows, settings, strict=False)
        table[row] = [_relative(a[q], b[q]) for q in QUANTITIES]
    failures = int(np.sum(~np.all(np.isfinite(table), axis=1)))
    result: dict[str, Any] = {"status": {}, "cause": cause, "values": values,
                              "bootstrap_failures": failures, "deviation": {}}
    for i, q in enumerate(QUANTITIES):
        delta = _relative(values[q], ref_values[q])
        column = table[:, i][np.isfinite(table[:, i])]
        low, high = np.percentile(column, [2.5, 97.5]) if column.size else (math.nan, math.nan)
        ok = math.isfinite(delta)
        result["status"][q] = "ok" if ok else "failed"
        result["deviation"][q] = (delta, float(low), float(high)) if ok else (math.nan,) * 3
    return result


def resampled_spread(ensembles: Ensembles, size: int, settings: FitSettings, n_bootstrap: int,
                     seed: int) -> tuple[dict[str, float], int]:
    """Relative standard deviation of each quantity over means of ``size`` realizations
    drawn with replacement (the statistical error of a ``size``-realization ensemble), and
    the number of resamples in which some quantity could not be fitted (each quantity's
    spread uses the resamples that fitted it; NaN when fewer than two did)."""
    full = ensembles.fit(None, settings, strict=False)
    rng = np.random.default_rng(seed)
    table = np.array([[values[q] for q in QUANTITIES] for values in (
        ensembles.fit(rng.integers(0, ensembles.n_realizations, size), settings, strict=False)
        for _ in range(n_bootstrap))])
    failures = int(np.sum(~np.all(np.isfinite(table), axis=1)))
    spread = {}
    for i, q in enumerate(QUANTITIES):
        column = table[:, i][np.isfinite(table[:, i])]
        spread[q] = (float(np.std(column, ddof=1) / abs(full[q]))
                     if column.size >= 2 and math.isfinite(full[q]) else math.nan)
    return spread, failures


def curve_errors(point: Ensembles, reference: Ensembles) -> list[dict[str, Any]]:
    """RMS and largest deviation of the ensemble-mean sigma_v and tau from the reference mean
    along each ramp (on the reference's strain grid), over p0, with the statistical scale:
    the RMS standard error of the difference of the two means, over p0."""
    rows = []
    for protocol in DRIVING_STRAIN:
        ours, ref = getattr(point, protocol), getattr(reference, protocol)
        strain = DRIVING_STRAIN[protocol]
        x_ref, x_ours = ref[strain].values, ours[strain].values
        p0 = float(ref.attrs["p0"])
        for quantity in CURVE_QUANTITIES:
            mean_ref = ref[quantity].mean("realization").values
            mean = np.interp(x_ref, x_ours, ours[quantity].mean("realization").values)
            diff = mean - mean_ref
            variance = np.interp(x_ref, x_ours, _sem2(ours[quantity])) + _sem2(ref[quantity])
            rows.append({"protocol": protocol, "quantity": quantity,
                         "rms_over_p0": float(np.sqrt(np.mean(diff**2)) / p0),
                         "max_over_p0": float(np.max(np.abs(diff)) / p0),
                         "statistical_over_p0": float(np.sqrt(np.mean(variance)) / p0)})
    return rows


def _sem2(values: Any) -> np.ndarray:
    """Squared standard error of the mean over realizations (0 for one realization)."""
    n = values.sizes["realization"]
    if n < 2:
        return np.zeros(values.sizes["sample"])
    return values.var("realization", ddof=1).values / n
