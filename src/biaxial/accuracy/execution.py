"""Run: what the workflow's accuracy rules call beside the ordinary point rules (the second
of the study's four parts, after ``plan``, whose study plan it reads): the stability maps and
the report (``analysis`` then ``presentation``).

The knob points themselves are workflow points, run by the ordinary rules. What the study
runs on its own are its stability maps, probes of the time step of the dynamic method and of
the minimiser's settings.

**The stability map of the time step**: where velocity Verlet with eq. 5 stays stable and accurate.

Two systems, each with and without damping, probed over a grid of ``dt_fraction`` (dt in
units of the contact time t_c of the smallest pair, eq. 6):

- *two discs*: a head-on collision of two smallest discs, compared with the analytic linear
  spring-dashpot (contact time pi/omega, restitution exp(-eta pi/omega)). "Damped" means the
  contact damping gamma_p of the parameters; background damping is off for this system (it
  acts during the free flight, outside the analytic solution).
- *dense packing*: a jammed packing at p0 compressed isotropically by ``strain`` over
  ``contact_times`` t_c; its final sigma_v and tau are compared with the run at the smallest
  dt_fraction of the grid, relative to the stress increment of that run. "Damped" means
  gamma_p and gamma_b of the parameters, "undamped" both zero.

A probe is unstable when the engine refuses it (:class:`SimulationError`, whose cause is
kept), or when the motion is amplified instead of damped: for the collision a restitution
above ``AMPLIFIED_RESTITUTION`` (the contact oscillation grows while the discs touch: omega dt
beyond the scheme's limit, 2 for undamped velocity Verlet, i.e. dt_fraction > 2/pi), or discs
that never separate; for the packing a kinetic energy above the elastic energy at the end.
Between the largest stable and the smallest unstable value of the grid (and likewise for
accurate), the limit is refined by bisection in log dt_fraction.

**The minimiser's map**: the same limits for the largest FIRE step ``quasistatic.dt_max``
(in t_c) and the strain increment ``quasistatic.strain_step``, each probe a quasi-static shear
of the dense packing compared with the run at the smallest value of its grid
(:func:`minimiser_map`).
"""

from __future__ import annotations

import copy
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

from biaxial import params
from biaxial.accuracy.plan import Z95, StabilitySettings
from biaxial.dem.collision import analytic_collision, collide
from biaxial.errors import SimulationError
from biaxial.params.engine import EngineSettings, strain_path
from biaxial.vocabulary import scales

SYSTEMS = ("two discs", "dense packing")
DAMPING = ("damped", "undamped")
PROBE_COLUMNS = ("system", "damping", "dt_fraction", "stable", "error", "cause")
AMPLIFIED_RESTITUTION = 1.1
AMPLIFIED_KINETIC_TO_ELASTIC = 1.0
LIMIT_COLUMNS = ("system", "damping", "largest_stable", "smallest_unstable", "largest_accurate",
                 "smallest_inaccurate", "tolerance", "cause")


@dataclass(frozen=True)
class Probe:
    """One run at one dt_fraction: stable or not (with the cause), and its relative error."""

    system: str
    damping: str
    dt_fraction: float
    stable: bool
    error: float  # relative error against the reference, NaN when unstable
    cause: str  # why it is unstable, or ""
    cost: float = math.nan  # force evaluations of the run (the minimiser's probes)


def two_disc_probe(p: Mapping[str, Any], dt_fraction: float, damping: str) -> Probe:
    """The collision at ``dt_fraction``; error = max relative error of contact time and e."""
    q = params.validate({**p, "dt_fraction": dt_fraction, "gamma_b": 0.0,
                         "gamma_p": p["gamma_p"] if damping == "damped" else 0.0})
    settings = EngineSettings.from_parameters(q)
    exact_time, exact_e = analytic_collision(settings)
    try:
        duration, restitution = collide(settings)
    except SimulationError as exc:
        return Probe("two discs", damping, dt_fraction, False, math.nan, str(exc))
    if not restitution <= AMPLIFIED_RESTITUTION:
        return Probe("two discs", damping, dt_fraction, False, math.nan,
                     f"the collision amplifies the motion: restitution {restitution:.4g} > "
                     f"{AMPLIFIED_RESTITUTION} (dt_fraction = {dt_fraction:.4g})")
    error = max(abs(duration / exact_time - 1.0), abs(restitution / exact_e - 1.0))
    return Probe("two discs", damping, dt_fraction, True, error, "")


def dense_stress(state: Any, p: Mapping[str, Any], settings: StabilitySettings
                 ) -> tuple[float, float, float, float]:
    """(sigma_v at start, sigma_v at end, tau at end) in N/m of the dense probe ramp, and its
    final kinetic over elastic energy."""
    from biaxial.dem.protocols import run_protocol

    t_c = scales.time_step({**p, "dt_fraction": 1.0})
    q = params.validate({**p, "n_samples": 2, "isotropic.strain": settings.strain,
                         "isotropic.duration": settings.contact_times * t_c})
    run, _ = run_protocol(copy.deepcopy(state), EngineSettings.from_parameters(q), "isotropic",
                          strain_path("isotropic", q))
    ratio = float(run["kinetic_energy"][-1]) / max(float(run["elastic_energy"][-1]), 1e-300)
    return float(run["sigma_v"][0]), float(run["sigma_v"][-1]), float(run["tau"][-1]), ratio


def dense_prober(state: Any, p: Mapping[str, Any], settings: StabilitySettings, damping: str,
                 reference_fraction: float) -> Callable[[float], Probe]:
    """A function dt_fraction -> Probe of the dense packing, against ``reference_fraction``."""
    gammas = ({} if damping == "damped" else {"gamma_p": 0.0, "gamma_b": 0.0})
    base = {**p, **gammas}
    start, end, tau, _ = dense_stress(state, {**base, "dt_fraction": reference_fraction},
                                      settings)
    increment = abs(end - start)

    def probe(dt_fraction: float) -> Probe:
        try:
            _, end_f, tau_f, ratio = dense_stress(state, {**base, "dt_fraction": dt_fraction},
                                                  settings)
        except SimulationError as exc:
            return Probe("dense packing", damping, dt_fraction, False, math.nan, str(exc))
        if not ratio <= AMPLIFIED_KINETIC_TO_ELASTIC:
            return Probe("dense packing", damping, dt_fraction, False, math.nan,
                         f"the packing heats up: kinetic/elastic energy {ratio:.3g} > "
                         f"{AMPLIFIED_KINETIC_TO_ELASTIC:g} at the end (dt_fraction = {dt_fraction:.4g})")
        error = max(abs(end_f - end), abs(tau_f - tau)) / increment
        return Probe("dense packing", damping, dt_fraction, True, error, "")

    return probe


def _bisect(probe: Callable[[float], Probe], good: float, bad: float, steps: int,
            ok: Callable[[Probe], bool], probes: list[Probe]) -> tuple[float, float]:
    """Narrow [good, bad] (ok at good, not at bad) in log dt_fraction; probes are collected."""
    for _ in range(steps):
        middle = math.sqrt(good * bad)
        result = probe(middle)
        probes.append(result)
        good, bad = (middle, bad) if ok(result) else (good, middle)
    return good, bad


def _stable(probe: Probe) -> bool:
    return probe.stable


def limits(probe: Callable[[float], Probe], grid: Sequence[float], tolerance: float,
           refine_steps: int) -> tuple[dict[str, Any], list[Probe]]:
    """Scan ``grid`` (ascending), then bisect the stable and the accurate limits.

    Returns the limits row (LIMIT_COLUMNS without system/damping) and every probe made.
    A limit beyond the grid is NaN on its open side.
    """
    probes = [probe(f) for f in grid]

    def accurate(result: Probe) -> bool:
        return result.stable and result.error <= tolerance

    row: dict[str, Any] = {"tolerance": tolerance, "cause": ""}
    for name, ok in (("stable", _stable), ("accurate", accurate)):
        passing = [p.dt_fraction for p in probes[:len(grid)] if ok(p)]
        failing = [p.dt_fraction for p in probes[:len(grid)] if not ok(p)]
        good = max((f for f in passing if not failing or f < min(failing)), default=math.nan)
        bad = min(failing, default=math.nan)
        if math.isfinite(good) and math.isfinite(bad):
            good, bad = _bisect(probe, good, bad, refine_steps, ok, probes)
        largest = "largest_stable" if name == "stable" else "largest_accurate"
        smallest = "smallest_unstable" if name == "stable" else "smallest_inaccurate"
        row[largest], row[smallest] = good, bad
    unstable = [p for p in probes if not p.stable]
    if unstable:
        row["cause"] = min(unstable, key=lambda p: p.dt_fraction).cause
    return row, probes


def stability_map(p: Mapping[str, Any], settings: StabilitySettings
                  ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Limits (rows of LIMIT_COLUMNS) and all probes (rows of PROBE_COLUMNS) for both systems
    with and without damping."""
    from biaxial.dem.protocols import prepare

    grid = sorted(settings.dt_fractions)
    packing_params = params.validate({**p, "n_particles": settings.n_particles})
    state = prepare(EngineSettings.from_parameters(packing_params), settings.seed).state
    limit_rows, probe_rows = [], []
    for system in SYSTEMS:
        for damping in DAMPING:
            if system == "two discs":
                def probe(f: float, d: str = damping) -> Probe:
                    return two_disc_probe(p, f, d)
            else:
                probe = dense_prober(state, packing_params, settings, damping, grid[0])
            row, probes = limits(probe, grid, settings.tolerance, settings.refine_steps)
            limit_rows.append({"system": system, "damping": damping, **row})
            unique = {result.dt_fraction: result for result in probes}
            probe_rows.extend(asdict(unique[f]) for f in sorted(unique))
    return limit_rows, probe_rows


# --- the minimiser's map ----------------------------------------------------------------------

MINIMISER_SYSTEMS = {"minimiser dt_max": "quasistatic.dt_max",
                     "minimiser strain step": "quasistatic.strain_step"}
MINIMISER_COLUMNS = ("system", "damping", "value", "stable", "error", "cause", "cost")


def quasistatic_stress(state: Any, p: Mapping[str, Any], strain: float
                       ) -> tuple[float, float, float]:
    """(sigma_v, tau) in N/m at the end of a quasi-static pure shear to ``strain``, and the
    force evaluations it took."""
    from biaxial.dem.protocols import run_protocol

    q = params.validate({**p, "loading": "quasistatic", "n_samples": 2, "shear.strain": strain})
    run, _ = run_protocol(copy.deepcopy(state), EngineSettings.from_parameters(q), "shear",
                          strain_path("shear", q))
    return float(run["sigma_v"][-1]), float(run["tau"][-1]), float(run.attrs.get("n_steps", math.nan))


def minimiser_prober(state: Any, p: Mapping[str, Any], key: str, reference_value: float,
                     strain: float, system: str) -> Callable[[float], Probe]:
    """A function value -> Probe of the minimiser with ``key`` at that value; the error is the
    final shear stress against the run at ``reference_value``, relative to its change."""
    _, tau_ref, _ = quasistatic_stress(state, {**p, key: reference_value}, strain)
    scale = max(abs(tau_ref), 1e-300)  # the packing starts isotropic: tau = 0

    def probe(value: float) -> Probe:
        try:
            sigma, tau, evaluations = quasistatic_stress(state, {**p, key: value}, strain)
        except SimulationError as exc:
            return Probe(system, key.split(".")[1], value, False, math.nan, str(exc))
        if not (math.isfinite(sigma) and math.isfinite(tau)):
            return Probe(system, key.split(".")[1], value, False, math.nan,
                         f"non-finite stress ({key} = {value:g})")
        return Probe(system, key.split(".")[1], value, True, abs(tau - tau_ref) / scale, "",
                     evaluations)

    return probe


def minimiser_map(p: Mapping[str, Any], settings: StabilitySettings
                  ) -> tuple[list[dict[str, Any]], list[dict[str, Any]]]:
    """Limits (rows of LIMIT_COLUMNS) and probes (rows of MINIMISER_COLUMNS) of the minimiser:
    its largest FIRE step dt_max and its strain increment, each scanned at the other's value
    in ``p``, on a dense packing sheared quasi-statically to ``minimiser_strain`` (past the
    elastic range, where the path matters). Without a quasi-static method in the engine: one
    row per system naming the cause."""
    from biaxial.dem.protocols import prepare

    packing_params = params.validate({**p, "n_particles": settings.n_particles,
                                      "prepare.method": "walls"})
    state = prepare(EngineSettings.from_parameters(packing_params), settings.seed).state
    strain = max(settings.minimiser_strain, 4.0 * max(settings.strain_steps))
    grids = {"minimiser dt_max": sorted(settings.dt_max),
             "minimiser strain step": sorted(settings.strain_steps)}
    limit_rows, probe_rows = [], []
    for system, key in MINIMISER_SYSTEMS.items():
        grid = grids[system]
        try:
            probe = minimiser_prober(state, packing_params, key, grid[0], strain, system)
        except Exception as exc:  # noqa: BLE001 (an engine without the method says so)
            limit_rows.append({"system": system, "damping": key.split(".")[1],
                               "largest_stable": math.nan, "smallest_unstable": math.nan,
                               "largest_accurate": math.nan, "smallest_inaccurate": math.nan,
                               "tolerance": settings.tolerance,
                               "cause": f"no quasi-static run: {type(exc).__name__}: {exc}"})
            continue
        row, probes = limits(probe, grid, settings.tolerance, settings.refine_steps)
        limit_rows.append({"system": system, "damping": key.split(".")[1], **row})
        unique = {result.dt_fraction: result for result in probes}
        for value in sorted(unique):
            found = asdict(unique[value])
            found["value"] = found.pop("dt_fraction")
            probe_rows.append(found)
    return limit_rows, probe_rows


# --- the rules' entry points ------------------------------------------------------------------


def limits_path(probes: Path, suffix: str = "") -> Path:
    """The limits table beside a probes table: ``<stem><suffix>_limits.csv``."""
    return probes.with_name(f"{probes.stem}{suffix}_limits.csv")


def minimiser_path(probes: Path) -> Path:
    """The minimiser's probes beside the time step's: ``<stem>_minimiser.csv``."""
    return probes.with_name(f"{probes.stem}_minimiser.csv")


def write_stability_maps(study_plan: Mapping[str, Any], out: Path) -> str:
    """Both maps of a study plan's settings (the dynamic method at the baseline point, the
    minimiser at the quasi-static reference): the probes to ``out``, the limits beside it
    (:func:`limits_path`), the minimiser's as :func:`minimiser_path` and its limits; returns
    the limits in one line."""
    from biaxial.report.tables import write_csv

    stability = {k: tuple(v) if isinstance(v, list) else v
                 for k, v in study_plan["stability"].items()}
    settings = StabilitySettings(**stability)
    p = study_plan["points"][study_plan["baseline"]]["parameters"]
    limit_rows, probes = stability_map(p, settings)
    write_csv(PROBE_COLUMNS, probes, out)
    write_csv(LIMIT_COLUMNS, limit_rows, limits_path(out))
    qs = study_plan["points"][study_plan["quasistatic"]]["parameters"]
    m_limits, m_probes = minimiser_map(qs, settings)
    write_csv(MINIMISER_COLUMNS, m_probes, minimiser_path(out))
    write_csv(LIMIT_COLUMNS, m_limits, limits_path(out, "_minimiser"))
    summary = "; ".join(f"{r['system']} {r['damping']}: stable <= {r['largest_stable']:.3g}, "
                        f"accurate <= {r['largest_accurate']:.3g}"
                        for r in [*limit_rows, *m_limits])
    return f"{out} ({len(probes) + len(m_probes)} probes): {summary}"


def write_report(study_plan: Mapping[str, Any], stability: Path, outdir: Path) -> tuple[Any, str]:
    """The analysis of a study plan's study (``analysis.analyse``) and everything the
    presentation makes of it under ``outdir``: the tables, the charts (with the stability
    maps of ``stability``, the probes table of :func:`write_stability_maps`) and REPORT.md.
    Returns the analysis and the verdict in one line."""
    from biaxial.accuracy import analysis, presentation
    from biaxial.files import write_text

    probes = presentation.read_rows(stability, ("system", "damping", "dt_fraction", "stable",
                                                "error"))
    limit_rows = presentation.read_rows(limits_path(stability),
                                        ("system", "damping", "largest_stable"))
    m_probes = (presentation.read_rows(minimiser_path(stability))
                if minimiser_path(stability).is_file() else [])
    m_limits = (presentation.read_rows(limits_path(stability, "_minimiser"))
                if limits_path(stability, "_minimiser").is_file() else [])
    results = analysis.analyse(study_plan)
    baseline, quasistatic = study_plan["baseline"], study_plan["quasistatic"]
    cheapest = analysis.cheapest(results.totals, results.constants, study_plan["targets"],
                                 baseline, int(study_plan["paper_seeds"]))
    paper = analysis.paper_error(results.deviations, baseline, quasistatic, study_plan["targets"])
    rate = [k for k in study_plan["knobs"] if k["kind"] == "rate"]
    rate_points = [e["point"] for k in rate for e in k["points"]]
    thresholds = analysis.rate_thresholds(results.totals, rate_points)
    presentation.write_tables(results, cheapest, paper, outdir)
    presentation.error_vs_cost(results.totals, study_plan["targets"], outdir)
    qs_half = {r["quantity"]: Z95 * r["relative_spread"] for r in results.statistics
               if r["point"] == quasistatic}
    presentation.rate_dependence(results.deviations, results.totals, rate_points, quasistatic,
                                 qs_half, thresholds, study_plan["targets"], outdir)
    presentation.stability_chart(probes, limit_rows, outdir)
    presentation.stability_chart(m_probes, m_limits, outdir, "minimiser_stability", "value",
                                 "minimiser setting (dt_max in t_c, strain step)")
    write_text(presentation.render(results, cheapest, paper, thresholds, limit_rows, m_limits),
               outdir / "REPORT.md")
    overall = cheapest[-1]
    verdict = (f"cheapest setting meeting every target: {overall['method']} at point "
               f"{overall['point']}, {overall['seeds']} seeds, {overall['speed_up']:.3g} x "
               "faster than the paper's" if overall.get("method")
               else "no tested setting meets every target")
    return results, verdict
