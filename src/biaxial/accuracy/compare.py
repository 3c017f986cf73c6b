"""Errors of one study point against a reference: fitted quantities and stress curves.

Fitted quantities: 2B, 2G S0, s_max, A_max/2B, beta_A, each from ``biaxial.fit.estimate`` on
the ensemble means with the workflow's fit settings. A deviation is (point - reference) /
reference. Its 95 % interval is a *paired* bootstrap: both ensembles are restricted to the
seeds they share, and ``biaxial.fit.bootstrap`` (the fit's own resampling of realizations)
is run on each with the same bootstrap seed, so every resample draws the same seeds for the
point and for the reference. Points that share packings (a protocol-only knob: ramp rate,
time step, loading method) are strongly correlated seed by seed, and the pairing keeps that
common realization-to-realization scatter out of the interval. Unpaired (``paired=False``),
the reference is resampled independently (another bootstrap seed), as two unrelated
ensembles would have to be.

A quantity that cannot be identified at a point (e.g. beta_A from too short a shear ramp)
gets no numbers and keeps the fit's cause; the other quantities are still compared.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from biaxial.accuracy.settings import QUANTITIES
from biaxial.errors import FitError
from biaxial.fit import estimators as fitting
from biaxial.fit.estimators import FitSettings, Realizations, estimate
from biaxial.vocabulary.protocols import DRIVING_STRAIN

CURVE_QUANTITIES = ("sigma_v", "tau")
_COLUMN = {name: i for i, name in enumerate(fitting.PARAMETERS)}


def quantities(estimates: Mapping[str, float], S0: float = fitting.S0) -> dict[str, float]:
    """The compared quantities (QUANTITIES) from a fit's parameters: 2B and 2G S0 in N/m."""
    return {"2B": 2.0 * estimates["B"], "2G_S0": 2.0 * estimates["G"] * S0,
            "s_max": estimates["s_max"], "A_max_over_2B": estimates["A_max_over_2B"],
            "beta_A": estimates["beta_A"]}


def quantity_table(table: np.ndarray) -> np.ndarray:
    """Rows of ``biaxial.fit.PARAMETERS`` estimates as rows of QUANTITIES."""
    columns = {name: table[:, i] for name, i in _COLUMN.items()}
    return np.column_stack([quantities(columns)[q] for q in QUANTITIES])


@dataclass
class Ensembles:
    """The isotropic and shear ensembles of one point, with their curves for fitting."""

    isotropic: Any
    shear: Any
    name: str = ""  # the point id: what the resamples are cached under

    def __post_init__(self) -> None:
        iso = [int(s) for s in self.isotropic["seed"].values]
        shear = [int(s) for s in self.shear["seed"].values]
        common = sorted(set(iso) & set(shear))
        if common != sorted(iso) or common != sorted(shear):
            self.isotropic = self.isotropic.isel(realization=[iso.index(s) for s in common])
            self.shear = self.shear.isel(realization=[shear.index(s) for s in common])
        elif iso != shear:
            self.shear = self.shear.isel(realization=[shear.index(s) for s in iso])
        self.data = Realizations(self.isotropic, self.shear)
        self.seeds = [int(s) for s in self.isotropic["seed"].values]

    @property
    def n_realizations(self) -> int:
        return len(self.seeds)

    def subset(self, seeds: list[int]) -> Ensembles:
        """The realizations of these seeds, in this order."""
        rows = [self.seeds.index(s) for s in seeds]
        return Ensembles(self.isotropic.isel(realization=rows), self.shear.isel(realization=rows),
                         self.name)

    def parameters(self, settings: FitSettings) -> dict[str, float]:
        """The model parameters (``biaxial.fit.PARAMETERS``) of all realizations; FitError."""
        return estimate(self.data.everything(), settings)

    def fit(self, settings: FitSettings) -> dict[str, float]:
        """Quantities of the mean over all realizations (NaN where a fit fails)."""
        return quantities(estimate(self.data.everything(), settings, strict=False))

    def cause(self, settings: FitSettings) -> str:
        """Why a parameter cannot be fitted ('' when every one can)."""
        try:
            estimate(self.data.everything(), settings)
        except FitError as exc:
            return str(exc)
        return ""

    def bootstrap(self, settings: FitSettings, n_bootstrap: int, seed: int) -> np.ndarray:
        """Quantities (columns QUANTITIES) of ``n_bootstrap`` resamples of the realizations,
        drawn by ``biaxial.fit.bootstrap`` with bootstrap seed ``seed``."""
        resampling = dataclasses.replace(settings, n_bootstrap=n_bootstrap, bootstrap_seed=seed)
        return quantity_table(fitting.bootstrap(self.data, resampling))


def _relative(value: Any, reference: Any) -> Any:
    with np.errstate(divide="ignore", invalid="ignore"):
        return (np.asarray(value) - reference) / reference


@dataclass
class Deviation:
    """Deviation of a point from a reference per quantity, and how it was measured."""

    values: dict[str, float]  # the point's quantities (over the compared seeds)
    reference: dict[str, float]
    deviation: dict[str, tuple[float, float, float]]  # (delta, ci_low, ci_high); NaN: failed
    sd: dict[str, float]  # standard deviation of the resampled deviation
    n_seeds: int
    paired: bool
    cause: str
    bootstrap_failures: int

    def width(self, q: str) -> float:
        _, low, high = self.deviation[q]
        return high - low


def deviation(point: Ensembles, reference: Ensembles, settings: FitSettings, n_bootstrap: int,
              seed: int, paired: bool = True, cache: dict | None = None) -> Deviation:
    """Relative deviation of each quantity from the reference with its 95 % bootstrap interval,
    paired over the shared seeds (see the module docstring); ``cache`` (a dict) keeps the
    resamples of ensembles compared more than once."""
    common = sorted(set(point.seeds) & set(reference.seeds))
    if paired and len(common) >= 2:
        a, b = point.subset(common), reference.subset(common)
        seeds = (seed, seed)
    else:
        a, b, paired = point, reference, False
        seeds = (seed, seed + 1)
    values, ref_values = a.fit(settings), b.fit(settings)
    tables = []
    for ensembles, boot_seed in ((a, seeds[0]), (b, seeds[1])):
        key = (ensembles.name, tuple(ensembles.seeds), boot_seed, n_bootstrap)
        if cache is not None and ensembles.name and key in cache:
            tables.append(cache[key])
            continue
        table = ensembles.bootstrap(settings, n_bootstrap, boot_seed)
        if cache is not None and ensembles.name:
            cache[key] = table
        tables.append(table)
    resampled = _relative(tables[0], tables[1])
    failures = int(np.sum(~np.all(np.isfinite(resampled), axis=1)))
    cause = a.cause(settings) or (f"reference: {c}" if (c := b.cause(settings)) else "")
    result = Deviation(values, ref_values, {}, {}, len(common) if paired else min(
        a.n_realizations, b.n_realizations), paired, cause, failures)
    for i, q in enumerate(QUANTITIES):
        delta = float(_relative(values[q], ref_values[q]))
        column = resampled[:, i][np.isfinite(resampled[:, i])]
        if math.isfinite(delta) and column.size >= 2:
            low, high = np.percentile(column, [2.5, 97.5])
            result.deviation[q] = (delta, float(low), float(high))
            result.sd[q] = float(np.std(column, ddof=1))
        else:
            result.deviation[q] = (math.nan,) * 3 if not math.isfinite(delta) else (
                delta, math.nan, math.nan)
            result.sd[q] = math.nan
    return result


def relative_spread(ensembles: Ensembles, settings: FitSettings, n_bootstrap: int,
                    seed: int) -> dict[str, float]:
    """Relative standard error of each quantity of the ensemble (bootstrap standard deviation
    over the value): c / sqrt(nN) for n realizations of N discs."""
    values = ensembles.fit(settings)
    table = ensembles.bootstrap(settings, n_bootstrap, seed)
    spread = {}
    for i, q in enumerate(QUANTITIES):
        column = table[:, i][np.isfinite(table[:, i])]
        spread[q] = (float(np.std(column, ddof=1) / abs(values[q]))
                     if column.size >= 2 and math.isfinite(values[q]) and values[q] != 0
                     else math.nan)
    return spread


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
