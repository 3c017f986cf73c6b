"""Analyse: the accuracy study from its files (the third of its four parts, after ``plan`` and
``execution``): errors against the references with their intervals, the statistical error, the
measured cost, thresholds, Pareto fronts and the cheapest settings, every table the
presentation is made of.

Reads the study plan (``study.yaml``: points, seeds, files, knobs and references), stacks the
run files of every point (``biaxial.ensemble.stack``) and returns plain rows (CSV-ready,
:func:`analyse`):

- ``deviations``: per knob point and quantity, the deviation from the knob's reference (paired
  bootstrap over the shared seeds), the width of its 95 % interval beside the width wanted
  (``interval_fraction`` x target), the seeds that width would take, and the unpaired width;
- ``totals``: per point and quantity, the total error against the quasi-static limit (the
  converged quasi-static point): measured directly (paired) for points on its packings,
  composed otherwise (deviation from the knob's reference + the reference's own total, the
  95 % half-widths added in quadrature); a knob whose reference is a quasi-static setting
  sheared further or fitted over other windows defines its own quantities (the critical state
  over a longer window), and its points are measured against that setting instead;
- ``cost``: CPU s per realization of every point, measured and modelled;
- ``statistics``: relative standard error of each point's quantities and c = spread sqrt(nN);
- ``realizations``: the c/sqrt(nN) model at each realization count (the realizations knob);
- ``curves``: RMS deviation of the mean stress curves from the knob reference's;
- ``failures``: every fit that failed and every run flagged as not quasi-static.

**Errors against a reference.** Fitted quantities: 2B, 2G S0, s_max, A_max/2B, beta_A, each
from ``biaxial.fit.estimate`` on the ensemble means with the workflow's fit settings. A
deviation is (point - reference) / reference. Its 95 % interval is a *paired* bootstrap: both
ensembles are restricted to the seeds they share, and ``biaxial.fit.bootstrap`` (the fit's
own resampling of realizations) is run on each with the same bootstrap seed, so every
resample draws the same seeds for the point and for the reference. Points that share packings
(a protocol-only knob: ramp rate, time step, loading method) are strongly correlated seed by
seed, and the pairing keeps that common realization-to-realization scatter out of the
interval. Unpaired (``paired=False``), the reference is resampled independently (another
bootstrap seed), as two unrelated ensembles would have to be. A quantity that cannot be
identified at a point (e.g. beta_A from too short a shear ramp) gets no numbers and keeps the
fit's cause; the other quantities are still compared.

**Statistical error** against ensemble size: relative spread ~ c / sqrt(realizations N).

**Cost, measured.** Every job of a point (the preparation of a seed, its isotropic and its
shear run) runs in a thread of the workflow's Snakemake process, and its output records
``cpu_seconds`` (the CPU time of its simulation's thread) and ``n_steps`` (time steps; for the
quasi-static method its force evaluations). The study calibrates

    CPU seconds of one job = a x particle-steps + b

by least squares over the per-point means of its jobs of a kind (a: s per particle-step, b: a
job's fixed cost inside its simulation: setting up, measuring the first sample), the kinds
being preparations, dynamic runs, quasi-static runs (a force evaluation of the minimiser
costs less than a time step) and linear responses (``biaxial moduli``; its ``n_steps`` are
its minimiser's force evaluations); a kind with too few jobs takes the calibration of all
jobs. Files written before ``cpu_seconds`` was recorded take the engine's own
``wall_seconds`` instead. A realization (preparation + isotropic + shear, or preparation +
linear response) costs its jobs: a setting's
cost per realization is the mean measured CPU time of its jobs when all were measured, the
calibrated model otherwise. Points that share packings share the preparations in the
workflow, but each point's cost per realization counts one (what a user of that setting pays).

**The linear response** of a knob with ``method: linear_response`` (``LinearResponse``):
2B and 2G S0 (S0 = 1) of each packing from its ``biaxial moduli`` file, a set's quantities
the means, resampled as the fit's bootstrap resamples (:func:`resampled_rows`), so that it
pairs seed by seed with the ramps' ensembles; it gives no critical-state quantity. A point
evaluated both ways is two settings (the tables' ``point`` and ``method``). Its total error
is measured against the quasi-static reference directly, paired on the seeds they share on
any packings (on other packings the pairing neither gains nor loses: the resamples are
independent). Its statistical constant is its own (``linear_constants``).

**The cheapest setting** that meets each target. A setting is a measured point (method, ramp
rate or strain step, dt, N, preparation, shear strain) with a number of realizations n. Its error in
quantity q is bounded by

    u_q + 1.96 c_q / sqrt(n N)

with u_q the upper end of the 95 % interval of its total error against the quasi-static
limit (the systematic part, conservatively including the study's own noise) and c_q the
statistical constant of the c/sqrt(nN) model: the setting's own, measured on its
realizations, where it has at least ``OWN_SPREAD_REALIZATIONS`` of them (a longer window
averages the critical state over more strain: its c is smaller), else its method's, pooled
over the study's settings of that method with as many realizations
(:func:`method_constants`, :func:`statistical_constant`). The setting meets target t_q when u_q < t_q and
n is at least n_q = (1.96 c_q / (t_q - u_q))^2 / N; its cost is n x its CPU s per realization.
For each target (and for all of them together) the cheapest setting wins; the speed-up is
against the paper's settings with the paper's realizations.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from biaxial.accuracy.plan import (
    LINEAR_RESPONSE,
    LINEAR_RESPONSE_QUANTITIES,
    LINEAR_RESPONSE_STAGES,
    QUANTITIES,
    QUANTITY_LABELS,
    RAMPS,
    STAGES,
    Z95,
)
from biaxial.errors import FitError
from biaxial.fit import estimators as fitting
from biaxial.fit.estimators import FitSettings, Realizations, estimate
from biaxial.params.points import MODULI
from biaxial.vocabulary.protocols import DRIVING_STRAIN
from biaxial.vocabulary.strain_paths import peak_inertial_number

CURVE_QUANTITIES = ("sigma_v", "tau")
NOT_GIVEN = "not given by the method"  # status of the linear response's critical-state rows
_COLUMN = {name: i for i, name in enumerate(fitting.PARAMETERS)}
PAPER_N = 1000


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
    own_settings: FitSettings | None = None  # fit options of this point (its knob's), if any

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
                         self.name, self.own_settings)

    def _settings(self, settings: FitSettings) -> FitSettings:
        """The study's fit ``settings``, or this point's own where it has them."""
        return self.own_settings or settings

    def parameters(self, settings: FitSettings) -> dict[str, float]:
        """The model parameters (``biaxial.fit.PARAMETERS``) of all realizations; FitError."""
        return estimate(self.data.everything(), self._settings(settings))

    def fit(self, settings: FitSettings) -> dict[str, float]:
        """Quantities of the mean over all realizations (NaN where a fit fails)."""
        return quantities(estimate(self.data.everything(), self._settings(settings),
                                   strict=False))

    def cause(self, settings: FitSettings) -> str:
        """Why a parameter cannot be fitted ('' when every one can)."""
        try:
            estimate(self.data.everything(), self._settings(settings))
        except FitError as exc:
            return str(exc)
        return ""

    def bootstrap(self, settings: FitSettings, n_bootstrap: int, seed: int) -> np.ndarray:
        """Quantities (columns QUANTITIES) of ``n_bootstrap`` resamples of the realizations,
        drawn by ``biaxial.fit.bootstrap`` with bootstrap seed ``seed``."""
        resampling = dataclasses.replace(self._settings(settings), n_bootstrap=n_bootstrap,
                                         bootstrap_seed=seed)
        return quantity_table(fitting.bootstrap(self.data, resampling))


def resampled_rows(n_realizations: int, n_bootstrap: int, seed: int) -> list[np.ndarray]:
    """The realizations each resample of ``biaxial.fit.bootstrap`` draws (``n_bootstrap``
    draws of ``n_realizations`` rows with replacement from bootstrap seed ``seed``), so that a
    linear response resampled with them pairs with a fitted ensemble of the same seeds."""
    rng = np.random.default_rng(seed)
    return [rng.integers(0, n_realizations, n_realizations) for _ in range(n_bootstrap)]


@dataclass
class LinearResponse:
    """The linear response of a point's packings (``biaxial moduli`` files): 2B and 2G S0 of
    each packing (S0 = 1), the quantities of a set of packings their means; the quantities of
    the critical state (s_max, A_max/2B, beta_A) are not given by it (NaN). The same interface
    as :class:`Ensembles`, so :func:`deviation` compares either with either."""

    moduli: Any  # the stacked moduli files: B, G on realization, coordinate seed
    name: str = ""

    def __post_init__(self) -> None:
        self.seeds = [int(s) for s in self.moduli["seed"].values]
        own = {"2B": 2.0 * np.asarray(self.moduli["B"].values, dtype=float),
               "2G_S0": 2.0 * np.asarray(self.moduli["G"].values, dtype=float) * fitting.S0}
        self.values = np.column_stack([own[q] if q in own else np.full(len(self.seeds), np.nan)
                                       for q in QUANTITIES])

    @property
    def n_realizations(self) -> int:
        return len(self.seeds)

    def subset(self, seeds: list[int]) -> LinearResponse:
        """The packings of these seeds, in this order."""
        return LinearResponse(self.moduli.isel(realization=[self.seeds.index(s) for s in seeds]),
                              self.name)

    def fit(self, settings: FitSettings) -> dict[str, float]:
        """Quantities of the packings' mean (NaN: not given by the linear response)."""
        return dict(zip(QUANTITIES, (float(v) for v in self.values.mean(axis=0)), strict=True))

    def cause(self, settings: FitSettings) -> str:
        """Nothing is fitted: '' always."""
        return ""

    def bootstrap(self, settings: FitSettings, n_bootstrap: int, seed: int) -> np.ndarray:
        """Quantities of resamples drawn as ``biaxial.fit.bootstrap`` draws them
        (:func:`resampled_rows`)."""
        rows = resampled_rows(self.n_realizations, n_bootstrap, seed)
        return np.array([self.values[r].mean(axis=0) for r in rows])


def load_point(entry: Mapping[str, Any], name: str, fit_options: Mapping[str, Any] | None = None
               ) -> Ensembles:
    """The ensembles of a point from its run files (study_plan ``files``), fitted with the
    study's ``fit_options`` and the point's own (study_plan ``fit``)."""
    from biaxial.ensemble import stack

    own = entry.get("fit") or {}
    settings = FitSettings.from_options({**(fit_options or {}), **own}) if own else None
    return Ensembles(stack(entry["files"]["isotropic"]), stack(entry["files"]["shear"]),
                     name, settings)


def load_linear_response(entry: Mapping[str, Any], name: str) -> LinearResponse:
    """The linear response of a point's packings from its moduli files (study_plan ``files``)."""
    from biaxial.ensemble import stack

    return LinearResponse(stack(entry["files"][MODULI]), name)


def method(p: Mapping[str, Any], how: str = RAMPS) -> str:
    """The method of a setting: ``dynamic`` or ``quasistatic`` ramps (by the point's
    loading), or ``linear_response``."""
    if how == LINEAR_RESPONSE:
        return LINEAR_RESPONSE
    return "quasistatic" if p.get("loading") == "quasistatic" else "dynamic"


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


def bootstrap_table(ensembles: Ensembles | LinearResponse, settings: FitSettings,
                    n_bootstrap: int, seed: int, cache: dict | None = None) -> np.ndarray:
    """``ensembles.bootstrap(settings, n_bootstrap, seed)``, kept in ``cache`` (a dict) under
    the ensembles' name, seeds, bootstrap seed and resample count, so that ensembles
    resampled more than once (a reference, or a point's spread and its deviation) are
    resampled once; nameless ensembles are not cached."""
    key = (ensembles.name, tuple(ensembles.seeds), seed, n_bootstrap)
    if cache is not None and ensembles.name and key in cache:
        return cache[key]
    table = ensembles.bootstrap(settings, n_bootstrap, seed)
    if cache is not None and ensembles.name:
        cache[key] = table
    return table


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
    tables = [bootstrap_table(ensembles, settings, n_bootstrap, boot_seed, cache)
              for ensembles, boot_seed in ((a, seeds[0]), (b, seeds[1]))]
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


def relative_spread(ensembles: Ensembles | LinearResponse, settings: FitSettings,
                    n_bootstrap: int, seed: int, cache: dict | None = None) -> dict[str, float]:
    """Relative standard error of each quantity of the ensemble (bootstrap standard deviation
    over the value): c / sqrt(nN) for n realizations of N discs; ``cache`` as for
    :func:`bootstrap_table`."""
    values = ensembles.fit(settings)
    table = bootstrap_table(ensembles, settings, n_bootstrap, seed, cache)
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


# --- intervals ---------------------------------------------------------------------------


def interval_upper(low: float, high: float) -> float:
    """Upper end of the 95 % interval of |deviation|."""
    return max(abs(low), abs(high))


def compose(first: tuple[float, float, float], second: tuple[float, float, float]
            ) -> tuple[float, float, float]:
    """Sum of two independent deviations with their 95 % intervals (half-widths in quadrature)."""
    delta = first[0] + second[0]
    low = math.hypot(first[0] - first[1], second[0] - second[1])
    high = math.hypot(first[2] - first[0], second[2] - second[0])
    return delta, delta - low, delta + high


def seeds_needed(n_seeds: int, width: float, wanted: float) -> float:
    """Seeds for a 95 % interval of width ``wanted``, from ``width`` at ``n_seeds`` (the
    width shrinks as 1/sqrt(n))."""
    if not (math.isfinite(width) and width > 0 and wanted > 0):
        return math.nan
    return float(max(2, math.ceil(n_seeds * (width / wanted) ** 2)))


# --- statistical error against ensemble size: relative spread ~ c / sqrt(realizations N) ---


def fit_constant(sizes: Sequence[float], spreads: Sequence[float]) -> float:
    """c of spread = c / sqrt(size) (size = realizations x N), least squares in log space
    (the geometric mean of spread x sqrt(size)); NaN without finite positive data."""
    sizes, spreads = np.asarray(sizes, dtype=float), np.asarray(spreads, dtype=float)
    ok = np.isfinite(spreads) & (spreads > 0) & (sizes > 0)
    if not ok.any():
        return math.nan
    return float(np.exp(np.mean(np.log(spreads[ok] * np.sqrt(sizes[ok])))))


def slope(sizes: Sequence[float], spreads: Sequence[float]) -> float:
    """Measured exponent of spread ~ size^slope (-1/2 for independent statistical noise)."""
    sizes, spreads = np.asarray(sizes, dtype=float), np.asarray(spreads, dtype=float)
    ok = np.isfinite(spreads) & (spreads > 0) & (sizes > 0)
    if ok.sum() < 2 or np.unique(sizes[ok]).size < 2:
        return math.nan
    return float(np.polyfit(np.log(sizes[ok]), np.log(spreads[ok]), 1)[0])


# --- cost, measured -----------------------------------------------------------------------


def calibrate(work: Sequence[float], seconds: Sequence[float]) -> tuple[float, float]:
    """(ns per particle-step, s per job) of seconds = a work + b, least squares with b >= 0."""
    x, y = np.asarray(work, dtype=float), np.asarray(seconds, dtype=float)
    ok = np.isfinite(x) & np.isfinite(y)
    x, y = x[ok], y[ok]
    if np.unique(x).size >= 2:
        a, b = np.polyfit(x, y, 1)
        if a > 0 and b >= 0:
            return float(a * 1e9), float(b)
    return float(np.sum(x * y) / np.sum(x * x) * 1e9), 0.0


def method_seeds(entry: Mapping[str, Any], how: str) -> list[int]:
    """The seeds a study plan point is evaluated on by ``how`` (all its seeds in a study plan
    that does not say)."""
    return list((entry.get("method_seeds") or {}).get(how, entry["seeds"]))


def setting_stages(how: str) -> tuple[str, ...]:
    """The jobs of one realization of a setting evaluated by ``how`` (RAMPS or
    LINEAR_RESPONSE)."""
    return STAGES if how == RAMPS else LINEAR_RESPONSE_STAGES


def jobs(entries: Mapping[str, Mapping[str, Any]], loaded: Mapping[tuple[str, str], Any]
         ) -> list[dict[str, Any]]:
    """One row per job of every setting ``(point, how)`` of ``loaded``: point, method, seed,
    stage, particle-steps (force evaluations for the quasi-static runs and the linear
    response), the engine's wall seconds and its CPU seconds (``n_steps``, ``wall_seconds``,
    ``cpu_seconds`` of the packing, run and moduli files; NaN for a file written before they
    were recorded)."""
    from biaxial.files import read_netcdf

    rows = []
    for (pid, how), found in loaded.items():
        entry = entries[pid]
        n = int(entry["parameters"]["n_particles"])
        files = entry["files"]
        for stage in setting_stages(how):
            seeds = entry["seeds"] if stage == "prepare" else method_seeds(entry, how)
            for path, seed in zip(files[stage if stage != "prepare" else "packing"], seeds,
                                  strict=True):
                if seed not in found.seeds:  # a failed realization: no cost to measure
                    continue
                attrs = read_netcdf(path, stage)[1]
                rows.append({"point": pid, "method": method(entry["parameters"], how),
                             "seed": seed, "stage": stage,
                             "particle_steps": float(attrs["n_steps"]) * n,
                             "wall_s": float(attrs.get("wall_seconds", math.nan)),
                             "cpu_s": float(attrs.get("cpu_seconds", math.nan))})
    return rows


def _point_means(rows: Sequence[Mapping[str, Any]], key: str) -> list[dict[str, Any]]:
    """The jobs of each point, method and stage as one row: mean particle-steps and mean
    ``key``.

    The calibration fits these means: a job's CPU time is sampled in steps of Snakemake's
    sampling interval (``biaxial.report.timings.SAMPLING_S``), and
    within one point the steps of its seeds vary while their sampled times barely do, which
    would flatten the slope of a fit over single jobs (and push its job cost below 0)."""
    groups: dict[tuple[str, str, str], list[Mapping[str, Any]]] = {}
    for row in rows:
        groups.setdefault((row["point"], row["method"], row["stage"]), []).append(row)
    return [{"point": point, "method": how, "stage": stage, "kind": group[0]["kind"],
             "particle_steps": float(np.mean([r["particle_steps"] for r in group])),
             key: float(np.mean([r[key] for r in group]))}
            for (point, how, stage), group in groups.items()]


COST_KINDS = ("prepare", "dynamic", "quasistatic", LINEAR_RESPONSE)


def study_costs(entries: Mapping[str, Mapping[str, Any]], loaded: Mapping[tuple[str, str], Any]
                ) -> tuple[list[dict[str, Any]], dict[str, float]]:
    """Cost rows per setting ``(point, how)`` of ``loaded`` (CPU s per stage and per
    realization, measured and modelled; NaN for the stages it has not) and the calibration
    (``ns_per_particle_step``, ``seconds_per_job``, ``source``, and per kind of job)."""
    rows = jobs(entries, loaded)
    for row in rows:
        row["kind"] = "prepare" if row["stage"] == "prepare" else row["method"]
    measured = [r for r in rows if math.isfinite(r["cpu_s"]) and r["cpu_s"] > 0]
    key, used = ("cpu_s", measured) if len(measured) >= 2 else ("wall_s", rows)
    used = _point_means(used, key)
    source = "engine cpu_seconds" if key == "cpu_s" else "engine wall_seconds"
    rate, per_job = calibrate([r["particle_steps"] for r in used], [r[key] for r in used])
    by_kind = {}
    for kind in COST_KINDS:
        mine = [r for r in used if r["kind"] == kind]
        by_kind[kind] = (calibrate([r["particle_steps"] for r in mine], [r[key] for r in mine])
                         if len({r["particle_steps"] for r in mine}) >= 2 else (rate, per_job))
    table = []
    for (pid, how), found in loaded.items():
        p = entries[pid]["parameters"]
        mine = [r for r in rows if r["point"] == pid and r["method"] == method(p, how)]
        row: dict[str, Any] = {"point": pid, "method": method(p, how),
                               "n_realizations": found.n_realizations}
        complete = True
        stages = setting_stages(how)
        for stage in (*STAGES, MODULI):
            stage_rows = [r for r in mine if r["stage"] == stage]
            if stage not in stages or not stage_rows:
                row[f"{stage}_model_s"] = row[f"{stage}_s"] = math.nan
                row[f"{stage}_particle_steps"] = math.nan
                complete &= stage not in stages
                continue
            steps = float(np.mean([r["particle_steps"] for r in stage_rows]))
            a, b = by_kind[stage_rows[0]["kind"]]
            row[f"{stage}_model_s"] = a * 1e-9 * steps + b
            cpu = [r["cpu_s"] for r in stage_rows]
            row[f"{stage}_s"] = float(np.mean(cpu)) if all(math.isfinite(c) for c in cpu) \
                else math.nan
            complete &= math.isfinite(row[f"{stage}_s"])
            row[f"{stage}_particle_steps"] = steps
        row["model_per_realization_s"] = sum(row[f"{s}_model_s"] for s in stages)
        row["measured_per_realization_s"] = (sum(row[f"{s}_s"] for s in stages) if complete
                                             else math.nan)
        row["per_realization_s"] = (row["measured_per_realization_s"] if complete
                                    else row["model_per_realization_s"])
        row["ns_per_particle_step"], row["seconds_per_job"] = rate, per_job
        table.append(row)
    calibration = {"ns_per_particle_step": rate, "seconds_per_job": per_job, "source": source}
    for kind, (a, b) in by_kind.items():
        calibration[f"{kind}_ns_per_particle_step"], calibration[f"{kind}_seconds_per_job"] = a, b
    return table, calibration


# --- the whole study ----------------------------------------------------------------------


def quasi_static_verdicts(ensembles: Ensembles, p: Mapping[str, Any]) -> dict[str, str]:
    """The engine's quasi-static verdict per protocol of a dynamic point ('' when
    quasi-static): peak inertial number and the largest median kinetic/elastic energy."""
    from biaxial.dem.protocols import quasi_static_warning

    if method(p) == "quasistatic":
        return {"isotropic": "", "shear": ""}
    verdicts = {}
    for protocol in ("isotropic", "shear"):
        ensemble = getattr(ensembles, protocol)
        if "kinetic_energy" not in ensemble or "elastic_energy" not in ensemble:
            verdicts[protocol] = ""
            continue
        ratio = ensemble["kinetic_energy"].values / np.maximum(
            ensemble["elastic_energy"].values, 1e-300)
        verdicts[protocol] = quasi_static_warning(peak_inertial_number(protocol, p),
                                                  float(np.median(ratio, axis=1).max()))
    return verdicts


@dataclass
class StudyResults:
    """All tables of the study (see the module docstring) and numbers derived from them."""

    study_plan: dict[str, Any]
    deviations: list[dict[str, Any]] = field(default_factory=list)
    totals: list[dict[str, Any]] = field(default_factory=list)
    cost: list[dict[str, Any]] = field(default_factory=list)
    statistics: list[dict[str, Any]] = field(default_factory=list)
    realizations: list[dict[str, Any]] = field(default_factory=list)
    curves: list[dict[str, Any]] = field(default_factory=list)
    failures: list[dict[str, Any]] = field(default_factory=list)
    constants: dict[str, float] = field(default_factory=dict)  # c of the ramps' settings
    linear_constants: dict[str, float] = field(default_factory=dict)  # of the linear response
    # c of each method of ramps (dynamic, quasistatic), pooled over its settings: what a
    # setting without enough realizations of its own is priced by
    method_constants: dict[str, dict[str, float]] = field(default_factory=dict)
    calibration: dict[str, float] = field(default_factory=dict)


def defines_quantities(entries: Mapping[str, Mapping[str, Any]], quasistatic: str,
                       ref: tuple[str, str], key: tuple[str, str]) -> bool:
    """Whether the setting ``ref`` (point, how) is a quasi-static setting on the packings of
    ``key`` that defines quantities of its own: sheared to another strain or fitted over other
    windows than the study's quasi-static reference ``quasistatic`` (e.g. the critical state
    over a longer window). The points of its knob are measured against it, not the study's."""
    if ref == (quasistatic, RAMPS) or ref[1] != RAMPS:
        return False
    p, study = entries[ref[0]]["parameters"], entries[quasistatic]
    return (method(p) == "quasistatic"
            and entries[ref[0]]["packing_group"] == entries[key[0]]["packing_group"]
            and (p["shear.strain"] != study["parameters"]["shear.strain"]
                 or (entries[ref[0]].get("fit") or {}) != (study.get("fit") or {})))


def analyse(study_plan: Mapping[str, Any], n_bootstrap: int | None = None) -> StudyResults:
    """Every table of the study (see the module docstring). A setting is a point and how it
    is evaluated (its ramps fitted, or its packings' linear response); the tables' ``point``
    and ``method`` columns name it."""
    results = StudyResults(study_plan=dict(study_plan))
    fit_options = study_plan.get("fit") or {}
    settings = FitSettings.from_options(fit_options)
    n_boot = int(n_bootstrap or study_plan["n_bootstrap"])
    boot_seed = int(study_plan["bootstrap_seed"])
    targets, fraction = study_plan["targets"], study_plan["interval_fraction"]
    entries = study_plan["points"]
    loaded: dict[tuple[str, str], Any] = {}
    for pid, entry in entries.items():
        hows = entry.get("methods", [RAMPS])
        if RAMPS in hows:
            loaded[pid, RAMPS] = load_point(entry, pid, fit_options)
        if LINEAR_RESPONSE in hows:
            loaded[pid, LINEAR_RESPONSE] = load_linear_response(
                entry, f"{pid}/{LINEAR_RESPONSE}")
    cache: dict = {}

    results.cost, results.calibration = study_costs(entries, loaded)
    cost = {(row["point"], row["method"]): row for row in results.cost}

    def name(key: tuple[str, str]) -> tuple[str, str]:
        """(point, method column) of a setting."""
        return key[0], method(entries[key[0]]["parameters"], key[1])

    for key, found in loaded.items():
        pid, how = key
        p = entries[pid]["parameters"]
        if how == RAMPS:
            for protocol, verdict in quasi_static_verdicts(found, p).items():
                if verdict:
                    results.failures.append({"kind": "not quasi-static", "point": pid,
                                             "where": protocol, "cause": verdict})
            cause = found.cause(settings)
            if cause:
                results.failures.append({"kind": "fit failed", "point": pid, "where": "fit",
                                         "cause": cause})
        spread = relative_spread(found, settings, n_boot, boot_seed, cache)
        size = found.n_realizations * p["n_particles"]
        for q in QUANTITIES if how == RAMPS else LINEAR_RESPONSE_QUANTITIES:
            results.statistics.append({
                "point": pid, "method": name(key)[1], "n_realizations": found.n_realizations,
                "n_particles": p["n_particles"], "size": size, "quantity": q,
                "relative_spread": spread[q], "c": spread[q] * math.sqrt(size)})
    for family, constants in ((RAMPS, results.constants),
                              (LINEAR_RESPONSE, results.linear_constants)):
        for q in QUANTITIES:
            rows = [r for r in results.statistics if r["quantity"] == q
                    and (r["method"] == LINEAR_RESPONSE) == (family == LINEAR_RESPONSE)]
            constants[q] = fit_constant([r["size"] for r in rows],
                                        [r["relative_spread"] for r in rows])
    results.method_constants = method_constants(results.statistics)
    for n in study_plan["realizations"]:
        for q in QUANTITIES:
            error = Z95 * results.constants[q] / math.sqrt(n * PAPER_N)
            results.realizations.append({
                "n_realizations": n, "n_particles": PAPER_N, "quantity": q,
                "statistical_95": error, "target": targets[q],
                "meets_target": bool(error < targets[q])})

    def measure(key: tuple[str, str], ref: tuple[str, str]) -> Deviation:
        return deviation(loaded[key], loaded[ref], settings, n_boot, boot_seed, cache=cache)

    quasistatic = study_plan["quasistatic"]
    qs_key = (quasistatic, RAMPS)
    qs_group = entries[quasistatic]["packing_group"]
    direct: dict[tuple[str, str], Deviation] = {}
    for key in loaded:
        # the linear response is measured against the reference on every packing: it
        # pairs on the seeds they share, and gains or loses nothing on other packings
        if key[1] == LINEAR_RESPONSE or entries[key[0]]["packing_group"] == qs_group:
            direct[key] = measure(key, qs_key)

    def total(key: tuple[str, str], ref: tuple[str, str] | None
              ) -> tuple[dict[str, tuple], str, str | None]:
        """The total error of a setting, how it is measured, and the quasi-static
        reference point it is paired against directly (None where composed)."""
        if ref is not None and defines_quantities(entries, quasistatic, ref, key):
            return (measure(key, ref).deviation,
                    f"paired against the quasi-static setting {ref[0]}, which defines its "
                    "knob's quantities (its strain and fit windows)", ref[0])
        if key in direct:
            return direct[key].deviation, "paired against the quasi-static reference", quasistatic
        ref = ref or (study_plan["baseline"], RAMPS)
        via = ref if ref in direct else (study_plan["baseline"], RAMPS)
        own = measure(key, ref).deviation
        return ({q: compose(own[q], direct[via].deviation[q]) for q in QUANTITIES},
                f"composed: against {ref[0]} + {via[0]} against the quasi-static reference", None)

    knob_reference: dict[tuple[str, str], tuple[str, str]] = {}
    for knob in study_plan["knobs"]:
        how = knob.get("method", RAMPS)
        ref = ((knob["reference"], RAMPS) if knob["reference_rule"] == "quasistatic"
               else (knob["reference"], how))
        for entry in knob["points"]:
            pid = entry["point"]
            key = (pid, how)
            knob_reference.setdefault(key, ref)
            p = entries[pid]["parameters"]
            found = measure(key, ref)
            unpaired = deviation(loaded[key], loaded[ref], settings, n_boot, boot_seed,
                                 paired=False, cache=cache)
            x = (peak_inertial_number("shear", p) if knob["kind"] == "rate"
                 and method(p) == "dynamic" else entry["value"])
            common = {"knob": knob["name"], "point": pid, "label": entry["label"],
                      "value": entry["value"], "x": x, "method": method(p, how),
                      "reference": ref[0], "is_reference": key == ref,
                      "baseline": entry["baseline"], "n_seeds": found.n_seeds,
                      "paired": found.paired, "cause": found.cause,
                      "cost_s": cost[name(key)]["per_realization_s"]}
            for q in QUANTITIES:
                delta, low, high = found.deviation[q]
                wanted = fraction[q] * targets[q]
                width = found.width(q)
                given = how == RAMPS or q in LINEAR_RESPONSE_QUANTITIES
                results.deviations.append({
                    **common, "quantity": q,
                    "status": ("ok" if math.isfinite(delta) else "failed") if given
                    else NOT_GIVEN,
                    "fitted": found.values[q], "reference_value": found.reference[q],
                    "deviation": delta, "ci_low": low, "ci_high": high, "sd": found.sd[q],
                    "width": width, "width_wanted": wanted,
                    "interval_ok": bool(width < wanted) if math.isfinite(width) else False,
                    "seeds_needed": seeds_needed(found.n_seeds, width, wanted),
                    "width_unpaired": unpaired.width(q),
                    "resolved": bool(low > 0 or high < 0) if math.isfinite(low) else False})
            if how == RAMPS:
                for row in curve_errors(loaded[key], loaded[ref]):
                    results.curves.append({**{k: common[k] for k in (
                        "knob", "point", "label", "x", "is_reference")}, **row})
    own_spread = {(r["point"], r["method"], r["quantity"]): r for r in results.statistics}
    references = {quasistatic} | {ref[0] for ref in knob_reference.values()
                                  if defines_quantities(entries, quasistatic, ref, ref)}
    paired_with: dict[tuple[str, str], str | None] = {}  # (point, method) -> its reference
    for key in loaded:
        pid, how = key
        p = entries[pid]["parameters"]
        errors, how_measured, paired_with[name(key)] = total(key, knob_reference.get(key))
        ramps_of = method(p, how) if how == RAMPS else ""
        pooled = (results.method_constants[method(p, how)] if how == RAMPS
                  else results.linear_constants)
        c = {q: statistical_constant(own_spread.get((*name(key), q)), pooled[q])
             for q in QUANTITIES}
        for q in QUANTITIES:
            delta, low, high = errors[q]
            upper = interval_upper(low, high) if math.isfinite(low) else math.nan
            per_realization = cost[name(key)]["per_realization_s"]
            results.totals.append({
                "point": pid, "method": method(p, how), "n_particles": p["n_particles"],
                "dt_fraction": p["dt_fraction"] if ramps_of == "dynamic" else math.nan,
                "I_shear": peak_inertial_number("shear", p) if ramps_of == "dynamic"
                else math.nan,
                "I_isotropic": peak_inertial_number("isotropic", p)
                if ramps_of == "dynamic" else math.nan,
                "strain_step": p["quasistatic.strain_step"] if ramps_of == "quasistatic"
                else math.nan,
                "force_tol": p["quasistatic.force_tol"] if ramps_of == "quasistatic"
                else math.nan,
                "shear_strain": p["shear.strain"] if how == RAMPS else math.nan,
                "is_paper": key == (study_plan["baseline"], RAMPS), "is_quasistatic": key == qs_key,
                "quantity": q, "total": delta, "total_low": low, "total_high": high,
                "upper": upper, "target": targets[q],
                "meets_target": bool(upper < targets[q]) if math.isfinite(upper) else False,
                "how": how_measured, "cost_s": per_realization, "c": c[q]})
    _bound_references(results.totals, references, paired_with)
    for row in results.totals:
        n = realizations_needed(row["upper"], row["target"], row["c"], int(row["n_particles"]))
        row["realizations_to_target"] = n
        row["cpu_to_target_s"] = n * row["cost_s"]
    return results


def _bound_references(totals: list[dict[str, Any]], references: set[str],
                      paired_with: Mapping[tuple[str, str], str | None]) -> None:
    """A quasi-static reference's total error is zero by definition (the study's, and a
    knob's that defines its own quantities, ``references``); its own distance from the
    rate-free limit is taken as its deviation from the nearest other quasi-static setting
    paired against it (``paired_with``: (point, method) -> the reference a total is paired
    against; a half step or a tenth of the tolerance: a converged reference moves by no more
    than that): its ``upper`` becomes the smallest such upper end, NaN (never meets a target)
    without another quasi-static setting."""
    for row in totals:
        if row["point"] not in references or row["method"] != "quasistatic":
            continue
        coarser = [r["upper"] for r in totals if r["quantity"] == row["quantity"]
                   and r["method"] == "quasistatic" and r["point"] != row["point"]
                   and paired_with[r["point"], r["method"]] == row["point"]
                   and math.isfinite(r["upper"])]
        row["upper"] = min(coarser) if coarser else math.nan
        row["meets_target"] = bool(row["upper"] < row["target"]) if coarser else False
        row["how"] = ("the reference: bounded by its nearest other quasi-static setting"
                      if coarser else "the reference: no other quasi-static setting paired "
                      "against it bounds it")


# --- thresholds ---------------------------------------------------------------------------


def rate_thresholds(totals: Sequence[Mapping[str, Any]], point_ids: Sequence[str]
                    ) -> dict[str, float]:
    """Per quantity, the largest peak shear I among the dynamic points ``point_ids`` such that
    it and every slower one are within target (upper end of the 95 % interval of the total
    error against the quasi-static limit); NaN if none is."""
    found = {}
    for q in QUANTITIES:
        rows = sorted((r for r in totals if r["point"] in point_ids and r["quantity"] == q
                       and r["method"] == "dynamic"), key=lambda r: r["I_shear"])
        best = math.nan
        for row in rows:
            if not row["meets_target"]:
                break
            best = row["I_shear"]
        found[q] = best
    return found


# --- Pareto fronts and the cheapest settings -----------------------------------------------


def pareto_front(cost: np.ndarray, error: np.ndarray) -> np.ndarray:
    """Boolean mask of the points no other point beats in both cost and error.

    A point is dominated when another is at most as costly and at most as wrong, and strictly
    better in one of the two. NaN errors are never on the front.
    """
    cost, error = np.asarray(cost, dtype=float), np.asarray(error, dtype=float)
    valid = np.isfinite(cost) & np.isfinite(error)
    front = valid.copy()
    for i in np.flatnonzero(valid):
        others = valid & (cost <= cost[i]) & (error <= error[i]) & (
            (cost < cost[i]) | (error < error[i]))
        front[i] = not others.any()
    return front


CHEAPEST_COLUMNS = ("target", "goal", "point", "method", "I_shear", "I_isotropic", "strain_step",
                    "force_tol", "dt_fraction", "shear_strain", "n_particles", "seeds",
                    "systematic_upper",
                    "cpu_s_per_realization", "cpu_s", "paper_cpu_s", "speed_up")
PAPER_COLUMNS = ("quantity", "paper_settings", "quasistatic", "deviation", "ci_low", "ci_high",
                 "target", "within_target", "resolved", "seeds_needed_for_interval")


OWN_SPREAD_REALIZATIONS = 16  # fewest realizations whose own spread a setting is priced by


def method_constants(statistics: Sequence[Mapping[str, Any]]) -> dict[str, dict[str, float]]:
    """c of each method of ramps (the ``statistics`` rows' ``method``, the linear response
    aside) and quantity, pooled (:func:`fit_constant`) over its settings with at least
    ``OWN_SPREAD_REALIZATIONS`` realizations, or over all of them where none has as many: a
    bootstrap over a few realizations understates the spread of a heavy-tailed quantity,
    and the methods' spreads differ (docs/accuracy.md, "How errors are measured")."""
    found: dict[str, dict[str, float]] = {}
    for how in sorted({r["method"] for r in statistics} - {LINEAR_RESPONSE}):
        for q in QUANTITIES:
            rows = [r for r in statistics if r["method"] == how and r["quantity"] == q]
            enough = [r for r in rows if r["n_realizations"] >= OWN_SPREAD_REALIZATIONS]
            found.setdefault(how, {})[q] = fit_constant(
                [r["size"] for r in enough or rows], [r["relative_spread"] for r in enough or rows])
    return found


def statistical_constant(own: Mapping[str, Any] | None, pooled: float) -> float:
    """The statistical constant c of a setting's quantity: its own (``own``, a ``statistics``
    row) where it is finite and measured on at least ``OWN_SPREAD_REALIZATIONS``
    realizations, else ``pooled`` (its method's, over the study)."""
    if own is not None and own["n_realizations"] >= OWN_SPREAD_REALIZATIONS \
            and math.isfinite(own["c"]):
        return float(own["c"])
    return pooled


def realizations_needed(upper: float, target: float, c: float, n_particles: int) -> float:
    """Smallest n with upper + 1.96 c/sqrt(nN) <= target (NaN if upper >= target)."""
    if not (math.isfinite(upper) and math.isfinite(c)) or upper >= target:
        return math.nan
    return float(max(1, math.ceil((Z95 * c / (target - upper)) ** 2 / n_particles)))


def cheapest(totals: Sequence[Mapping[str, Any]], constants: Mapping[str, float],
             targets: Mapping[str, float], paper_point: str, paper_seeds: int
             ) -> list[dict[str, Any]]:
    """Rows of CHEAPEST_COLUMNS: for each quantity's target and for all targets together, the
    cheapest measured setting (point and method) meeting it (or a row saying none does); a
    row's statistical constant is its own ``c`` where it has one (its method's), else
    ``constants``. A linear response, NaN in the critical state, competes for 2B and 2G S0
    only."""
    by_point: dict[tuple[str, str], dict[str, Mapping[str, Any]]] = {}
    for row in totals:
        by_point.setdefault((row["point"], row["method"]), {})[row["quantity"]] = row
    paper = next(rows for (pid, how), rows in by_point.items()
                 if pid == paper_point and how != LINEAR_RESPONSE)
    paper_cost = paper[QUANTITIES[0]]["cost_s"] * paper_seeds
    goals = [(QUANTITY_LABELS[q], f"{100 * targets[q]:g} %", (q,)) for q in QUANTITIES]
    goals.append(("all", "every target", QUANTITIES))
    found = []
    for label, goal, qs in goals:
        best: dict[str, Any] | None = None
        for (pid, _), rows in by_point.items():
            first = rows[QUANTITIES[0]]
            n_particles = int(first["n_particles"])
            needed = [realizations_needed(rows[q]["upper"], targets[q],
                                          rows[q].get("c", constants[q]), n_particles)
                      for q in qs]
            if any(not math.isfinite(n) for n in needed):
                continue
            seeds = int(max(needed))
            cost = seeds * first["cost_s"]
            if best is None or cost < best["cpu_s"]:
                best = {"target": label, "goal": goal, "point": pid, "method": first["method"],
                        "I_shear": first["I_shear"], "I_isotropic": first["I_isotropic"],
                        "strain_step": first["strain_step"], "force_tol": first["force_tol"],
                        "dt_fraction": first["dt_fraction"],
                        "shear_strain": first.get("shear_strain", math.nan),
                        "n_particles": n_particles,
                        "seeds": seeds,
                        "systematic_upper": max(rows[q]["upper"] for q in qs),
                        "cpu_s_per_realization": first["cost_s"], "cpu_s": cost,
                        "paper_cpu_s": paper_cost, "speed_up": paper_cost / cost}
        found.append(best or {"target": label, "goal": goal, "point": "none of the tested",
                              "method": "", "paper_cpu_s": paper_cost})
    return found


def paper_error(deviations: Sequence[Mapping[str, Any]], paper_point: str, quasistatic: str,
                targets: Mapping[str, float]) -> list[dict[str, Any]]:
    """Rows of PAPER_COLUMNS: the paper's settings against the quasi-static limit, per
    Table 2 quantity (the rate knob's paired comparison)."""
    rows = []
    for q in QUANTITIES:
        found = [r for r in deviations if r["point"] == paper_point and r["quantity"] == q
                 and r["reference"] == quasistatic and r["method"] != LINEAR_RESPONSE]
        if not found:
            continue
        r = found[0]
        upper = max(abs(r["ci_low"]), abs(r["ci_high"])) if math.isfinite(r["ci_low"]) else math.nan
        rows.append({"quantity": QUANTITY_LABELS[q], "paper_settings": r["fitted"],
                     "quasistatic": r["reference_value"], "deviation": r["deviation"],
                     "ci_low": r["ci_low"], "ci_high": r["ci_high"], "target": targets[q],
                     "within_target": bool(upper < targets[q]) if math.isfinite(upper) else False,
                     "resolved": r["resolved"], "seeds_needed_for_interval": r["seeds_needed"]})
    return rows
