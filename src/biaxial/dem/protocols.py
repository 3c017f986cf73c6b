"""The protocols: stress-controlled preparation (Sec. 2.5), the paper's strain-controlled
isotropic compression and pure shear (Sec. 2.3) and the strain paths beyond them (reversal,
cycles, mixed strain/stress control; ``box.preset_path``), each producing a file-ready result.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from biaxial.dem.box import AXES, RAMP_PROTOCOLS, RUN_DRIVING_STRAIN, Segment, StrainPath
from biaxial.dem.integrator import UNSTABLE_OVERLAP
from biaxial.dem.measure import VARIABLES
from biaxial.dem.minimise import NOT_CONVERGED, STALLED
from biaxial.dem.simulation import MinimisationError, Simulation
from biaxial.dem.state import State, random_state
from biaxial.errors import ParameterError, SimulationError
from biaxial.files import Columns
from biaxial.vocabulary.strain_paths import segment_samples

if TYPE_CHECKING:
    from biaxial.params.engine import EngineSettings

CONSECUTIVE_CHECKS = 2  # the stop criteria must hold at this many successive checks
# Beyond these a ramp is flagged as not quasi-static (attribute ``quasi_static_warning``):
QUASI_STATIC_INERTIAL_NUMBER = 1e-3  # peak I = rate d_mean sqrt(density/p0)
QUASI_STATIC_KINETIC_RATIO = 1e-2  # median over the samples of kinetic / elastic energy


@dataclass
class Preparation:
    """A packing made by :func:`prepare`, with how it was reached."""

    state: State
    time: float  # simulated s (0 for the minimising preparation)
    n_steps: int  # time steps, or force evaluations of the minimiser
    wall_seconds: float
    cpu_seconds: float  # of the calling thread (time.thread_time)
    pressure: float  # N/m
    tau: float  # N/m
    measurement: dict[str, float]


def prepare(settings: EngineSettings, seed: int) -> Preparation:
    """A static isotropic packing at p0 from the random dilute state of ``seed``, by the
    method of ``settings.preparation`` (prepare.method): the paper's walls
    (:func:`prepare_with_walls`) or energy minimisations with box updates
    (:func:`prepare_by_minimisation`)."""
    if settings.preparation.method == "minimise":
        return prepare_by_minimisation(settings, seed)
    return prepare_with_walls(settings, seed)


def _random_start(settings: EngineSettings, seed: int) -> State:
    """The random dilute state of ``seed`` a preparation starts from."""
    return random_state(settings.discs, settings.preparation.packing_fraction, seed)


def prepare_with_walls(settings: EngineSettings, seed: int) -> Preparation:
    """Random dilute discs compressed by stress-controlled walls (eqs. 7-8) to a static p0.

    Stops when, at ``CONSECUTIVE_CHECKS`` successive checks ``prepare.check_interval`` s
    apart, |p - p0|/p0 < prepare.pressure_tol, |tau|/p < prepare.shear_tol and the kinetic
    energy per particle < prepare.kinetic_tol * p0 r_mean^2. Raises SimulationError when
    this is not reached within prepare.max_time s.
    """
    started, cpu_started = time.perf_counter(), time.thread_time()
    walls = settings.preparation
    sim = Simulation(_random_start(settings, seed), settings, dt=settings.steps.preparation)
    p0 = walls.p0
    r_mean = 0.5 * settings.discs.mean_diameter
    energy_scale = p0 * r_mean**2
    check_steps = max(1, round(walls.check_interval / sim.dt))
    max_steps = math.ceil(walls.max_time / sim.dt)
    passed = 0
    while True:
        sim.run_walls(check_steps, walls.wall_mass, walls.gamma_w, p0)
        sigma_xx, sigma_yy, _ = sim.stress
        pressure = 0.5 * (sigma_xx + sigma_yy)
        tau = 0.5 * (sigma_xx - sigma_yy)
        kinetic = sim.kinetic_energy / sim.state.n
        met = (
            abs(pressure - p0) / p0 < walls.pressure_tol
            and abs(tau) < walls.shear_tol * abs(pressure)
            and kinetic < walls.kinetic_tol * energy_scale
        )
        passed = passed + 1 if met else 0
        if passed >= CONSECUTIVE_CHECKS:
            break
        if sim.n_steps >= max_steps:
            raise SimulationError(
                f"preparation (seed {seed}) did not converge within prepare.max_time = "
                f"{walls.max_time} s: |p - p0|/p0 = {abs(pressure - p0) / p0:.3g} "
                f"(tol {walls.pressure_tol}), |tau|/p = {abs(tau) / max(pressure, 1e-300):.3g} "
                f"(tol {walls.shear_tol}), kinetic energy per particle / (p0 r_mean^2) = "
                f"{kinetic / energy_scale:.3g} (tol {walls.kinetic_tol}); "
                "check wall_mass, gamma_w and the tolerances"
            )
    sim.stop_walls()
    return Preparation(
        state=sim.state, time=sim.time, n_steps=sim.n_steps,
        wall_seconds=time.perf_counter() - started,
        cpu_seconds=time.thread_time() - cpu_started, pressure=pressure, tau=tau,
        measurement=sim.measure(),
    )


COMPRESSION_STEP = 0.01  # largest change of eps_v or gamma per box update of the minimising preparation
MAX_BOX_UPDATES = 2000


def prepare_by_minimisation(settings: EngineSettings, seed: int) -> Preparation:
    """The random dilute state of ``seed`` brought to p0 by minimising the enthalpy
    H = U + p0 Lx Ly over positions and box, in alternation (athermal, no dynamics).

    At fixed box the discs go to the nearest minimum of U (FIRE, ``quasistatic.*``); then
    the box strains change toward the stress that makes dH = 0, p = p0 and tau = 0: by
    Newton steps d eps_v = (p0 - p)/K_v and d gamma = -tau/K_g, with K_v ~ 2B and K_g ~ 2G the
    secant stiffnesses of the last update (the affine eq. 15/17 moduli before there is one,
    and a cap of ``COMPRESSION_STEP`` per update: unjammed, p = 0, the box shrinks by that).
    Near the jamming point a relaxation at fixed box can be too slow to finish (the unjamming
    of a packing just below it, or the vanishing stiffness just above it: critical slowing
    down, docs/quasistatic.md): a minimisation that stalls or exhausts
    ``quasistatic.max_iterations`` at a pressure from which the Newton step is the full
    ``COMPRESSION_STEP`` anyway (p < p0 - COMPRESSION_STEP 2B) has no minimum at p0 to find at
    this box, and the box update goes on from where it stopped.
    Stops when |p - p0|/p0 < prepare.pressure_tol and |tau|/p < prepare.shear_tol at a
    converged force balance; raises SimulationError after ``MAX_BOX_UPDATES``, or saying that
    no packing at p0 exists when an overlap exceeds half the sum of two radii before p0.
    """
    started, cpu_started = time.perf_counter(), time.thread_time()
    sim = Simulation(_random_start(settings, seed), settings)
    target = settings.preparation
    p0 = target.p0
    minimiser = settings.quasistatic.minimiser
    Lx0, Ly0 = sim.state.Lx, sim.state.Ly
    eps_v = gamma = 0.0
    previous = None  # (eps_v, gamma, p, tau) of the last update
    for update in range(MAX_BOX_UPDATES):
        try:
            sim.minimise(minimiser.force_tol, minimiser.max_iterations, minimiser.dt_max,
                         f"box update {update} of the minimising preparation (seed {seed})")
        except MinimisationError as exc:
            if exc.status == UNSTABLE_OVERLAP and previous is not None:
                raise SimulationError(
                    f"minimising preparation (seed {seed}): no packing at p0 = {p0:g} N/m exists "
                    f"within the contact law: at box update {update}, compressed from p = "
                    f"{previous[2]:.4g} N/m, an overlap exceeded half the sum of the two radii "
                    f"(p0/k = {p0 / sim.k:.3g}; Table 1: 0.01)") from None
            sigma_xx, sigma_yy, _ = sim.stress
            if (exc.status not in (STALLED, NOT_CONVERGED)
                    or 0.5 * (sigma_xx + sigma_yy) > p0 - COMPRESSION_STEP * 2.0 * sim.measure()["B"]):
                raise
            # at the jamming point of this box: the relaxation is too slow to finish, and the
            # box update below is the full compression step from any pressure this low
        sigma_xx, sigma_yy, _ = sim.stress
        pressure, tau = 0.5 * (sigma_xx + sigma_yy), 0.5 * (sigma_xx - sigma_yy)
        if (abs(pressure - p0) / p0 < target.pressure_tol
                and abs(tau) < target.shear_tol * pressure):
            return Preparation(state=sim.state, time=0.0, n_steps=sim.n_steps,
                               wall_seconds=time.perf_counter() - started,
                               cpu_seconds=time.thread_time() - cpu_started, pressure=pressure,
                               tau=tau, measurement=sim.measure())
        moduli = sim.measure()
        stiff_v = _secant(previous, 0, 2, eps_v, pressure, 2.0 * moduli["B"])
        stiff_g = _secant(previous, 1, 3, gamma, tau, 2.0 * moduli["G"])
        d_eps_v = COMPRESSION_STEP if stiff_v <= 0.0 else (p0 - pressure) / stiff_v
        d_gamma = 0.0 if stiff_g <= 0.0 else -tau / stiff_g
        previous = (eps_v, gamma, pressure, tau)
        eps_v += float(np.clip(d_eps_v, -COMPRESSION_STEP, COMPRESSION_STEP))
        gamma += float(np.clip(d_gamma, -COMPRESSION_STEP, COMPRESSION_STEP))
        sim.deform_affinely(Lx0 * np.exp(-(eps_v + gamma)), Ly0 * np.exp(-(eps_v - gamma)))
    raise SimulationError(
        f"minimising preparation (seed {seed}) did not reach p0 within {MAX_BOX_UPDATES} box "
        f"updates: |p - p0|/p0 = {abs(pressure - p0) / p0:.3g}, |tau|/p = "
        f"{abs(tau) / max(pressure, 1e-300):.3g}; check the tolerances"
    )


def _secant(previous: tuple[float, float, float, float] | None, strain_slot: int, stress_slot: int,
            strain: float, stress: float, affine: float) -> float:
    """Secant stiffness d stress / d strain of the last box update, kept within
    [0.02, 1] x the affine one (plastic events make single secants unreliable); the affine
    one when there is no previous update or the strain did not change."""
    if previous is None or affine <= 0.0 or previous[strain_slot] == strain:
        return affine
    secant = (stress - previous[stress_slot]) / (strain - previous[strain_slot])
    return float(np.clip(secant, 0.02 * affine, affine))


@dataclass
class RampSchedule:
    """Time grid of a ramp: ``n_steps`` steps of ``dt`` s, samples at ``sample_steps``."""

    dt: float
    n_steps: int
    sample_steps: np.ndarray

    @classmethod
    def for_ramp(cls, duration: float, dt_max: float, n_samples: int) -> RampSchedule:
        """The largest dt <= dt_max that divides ``duration`` evenly; samples equally spaced."""
        n_steps = math.ceil(duration / dt_max - 1e-9)
        if n_samples > n_steps + 1:
            raise ParameterError(
                f"parameter 'n_samples': {n_samples} samples need at least {n_samples - 1} time "
                f"steps but the ramp has {n_steps}"
            )
        sample_steps = np.rint(np.linspace(0, n_steps, n_samples)).astype(np.int64)
        return cls(dt=duration / n_steps, n_steps=n_steps, sample_steps=sample_steps)


@dataclass
class PathSchedule:
    """Time grids of the segments of a path, one :class:`RampSchedule` each.

    Sample grid: segment k is sampled at equally spaced times, both ends included, as densely
    in time as the shortest segment (``strain_paths.segment_samples``), so a one-segment path
    has ``n_samples`` samples; successive segments share their junction sample.
    """

    ramps: list[RampSchedule]
    starts: np.ndarray  # start time of each segment, s

    @classmethod
    def for_path(cls, path: StrainPath, dt_max: float, n_samples: int) -> PathSchedule:
        counts = segment_samples([segment.duration for segment in path.segments], n_samples)
        ramps = [RampSchedule.for_ramp(segment.duration, dt_max, count)
                 for segment, count in zip(path.segments, counts, strict=True)]
        return cls(ramps=ramps, starts=path.start_times)

    @property
    def sample_times(self) -> np.ndarray:
        """Time of every sample since the start of the path, s."""
        return np.concatenate([start + ramp.sample_steps[(k > 0):] * ramp.dt
                               for k, (start, ramp) in enumerate(zip(self.starts, self.ramps, strict=True))])

    @property
    def sample_segments(self) -> np.ndarray:
        """Index of the segment each sample ends (0 for the first sample)."""
        return np.concatenate([np.full(ramp.sample_steps.size - (k > 0), k, dtype=np.int32)
                               for k, ramp in enumerate(self.ramps)])


def run_protocol(state: State, settings: EngineSettings, protocol: str,
                 path: StrainPath) -> tuple[Columns, Simulation]:
    """The strain path ``path`` of the run protocol ``protocol`` (``params.engine.strain_path``)
    applied to ``state``, by the method of ``settings.loading`` (loading).

    ``dynamic``: the half-cosine ramps in time (eq. 2 with the box on the prescribed path,
    a stress-holding axis on its wall). ``quasistatic``: the same sample strains, reached by
    affine increments each followed by an energy minimisation (:func:`quasistatic_samples`).
    Returns the run file's content as :class:`~biaxial.files.Columns` (docs/formats.md: dim
    ``sample``, auxiliary coordinates ``time`` and the driving strain
    ``box.RUN_DRIVING_STRAIN[protocol]``, the paths beyond the fitted protocols add
    ``segment``; ``to_dataset()`` gives it as an xarray Dataset) with the run's attributes
    but not the file's (parameters, provenance), and the finished simulation.
    """
    loading = settings.loading
    schedule = PathSchedule.for_path(path, settings.steps.ramp, loading.n_samples)
    Lx0, Ly0 = state.Lx, state.Ly
    started, cpu_started = time.perf_counter(), time.thread_time()
    samples = quasistatic_samples if loading.method == "quasistatic" else dynamic_samples
    sim, records, extra, attrs = samples(state, settings, schedule, path)
    wall_seconds, cpu_seconds = time.perf_counter() - started, time.thread_time() - cpu_started

    columns = {name: np.array([rec[name] for rec in records]) for name in records[0]}
    columns["eps_xx"] = -np.log(columns["Lx"] / Lx0)
    columns["eps_yy"] = -np.log(columns["Ly"] / Ly0)
    columns["eps_v"] = 0.5 * (columns["eps_xx"] + columns["eps_yy"])
    columns["gamma"] = 0.5 * (columns["eps_xx"] - columns["eps_yy"])
    driving = RUN_DRIVING_STRAIN[protocol]
    time_meaning = ("time since the start of the ramp" if loading.method == "dynamic" else
                    "time at which the dynamic ramp passes this strain (the quasistatic method has no time)")
    coords = {
        "time": (schedule.sample_times, {"units": "s", "long_name": time_meaning}),
        driving: (columns[driving], {"units": VARIABLES[driving][0], "long_name": VARIABLES[driving][1]}),
    }
    if protocol not in RAMP_PROTOCOLS:
        coords["segment"] = (schedule.sample_segments,
                             {"units": "1", "long_name": "index of the path segment the sample ends (from 0)"})
        attrs["n_segments"] = len(path.segments)
    variables = {name: (columns[name], {"units": unit, "long_name": long})
                 for name, (unit, long) in VARIABLES.items() if name != driving}
    variables.update({name: (values, {"units": MINIMISER_VARIABLES[name][0],
                                      "long_name": MINIMISER_VARIABLES[name][1]})
                      for name, values in extra.items()})
    if path.holds_stress:
        attrs["max_held_stress_error"] = max_held_stress_error(path, schedule.sample_segments, columns)
    run_attrs = {
        "protocol": protocol,
        "loading": loading.method,
        **attrs,
        "n_steps": sim.n_steps,
        "n_neighbour_builds": sim.neighbours.n_builds,
        "wall_seconds": wall_seconds,
        "cpu_seconds": cpu_seconds,
        "ns_per_particle_step": wall_seconds * 1e9 / (sim.n_steps * state.n),
    }
    return Columns(dim="sample", coords=coords, variables=variables, attrs=run_attrs), sim


def max_held_stress_error(path: StrainPath, sample_segments: np.ndarray,
                          columns: dict[str, np.ndarray]) -> float:
    """The largest |sigma - target|/target of a held axis over the samples its segment ends
    (the first sample, the packing before any hold, excluded)."""
    errors = [0.0]
    for k, segment in enumerate(path.segments):
        at = np.flatnonzero(sample_segments == k)
        at = at[at > 0]
        for axis in AXES:
            target = getattr(segment, f"hold_{axis}")
            if target is not None and at.size:
                errors.append(float(np.max(np.abs(columns[f"sigma_{axis}"][at] - target)) / target))
    return max(errors)


Samples = tuple[Simulation, list[dict[str, float]], dict[str, np.ndarray], dict[str, Any]]


def _segment_strains(segment: Segment, state: State, L0: tuple[float, float],
                     times: np.ndarray) -> dict[str, np.ndarray]:
    """True strain -ln(L/L0) of each strain-driven axis of ``segment`` at ``times`` since its
    start (its ramp added to the axis's strain at the segment's start); held axes absent."""
    strains = {}
    for axis, L_start, L_ref in zip(AXES, (state.Lx, state.Ly), L0, strict=True):
        ramp = segment.ramp(axis)
        if ramp is not None:
            strains[axis] = -np.log(L_start / L_ref) + ramp.value(times)
    return strains


def _segment_targets(segment: Segment) -> tuple[float, float]:
    """(sigma_xx, sigma_yy) targets of the walls of a segment, 0 for a strain-driven axis."""
    return (segment.hold_xx or 0.0, segment.hold_yy or 0.0)


def dynamic_samples(state: State, settings: EngineSettings, schedule: PathSchedule,
                    path: StrainPath) -> Samples:
    """Velocity-Verlet steps segment by segment: each strain-driven axis on its half-cosine
    from the box at the segment's start, each stress-holding axis on its wall of eqs. 7-8
    (``hold.wall_mass``, ``hold.gamma_w``); a measurement at every sample step.

    Returns the simulation, the measurements, no extra variables, and the run attributes
    (time step, the largest of the segments', and the quasi-static diagnostics).
    """
    L0 = (state.Lx, state.Ly)
    sim = Simulation(state, settings, dt=schedule.ramps[0].dt)
    hold = settings.hold
    records = [sim.measure()]
    for segment, ramp in zip(path.segments, schedule.ramps, strict=True):
        sim.dt = ramp.dt
        strains = _segment_strains(segment, sim.state, L0, np.arange(ramp.n_steps + 1) * ramp.dt)
        box_paths = [L_ref * np.exp(-strains[axis]) if axis in strains else None
                     for axis, L_ref in zip(AXES, L0, strict=True)]
        for first, last in zip(ramp.sample_steps[:-1], ramp.sample_steps[1:], strict=True):
            sim.follow_mixed_path(*(None if b is None else b[first:last + 1] for b in box_paths),
                                  hold.wall_mass, hold.gamma_w, _segment_targets(segment))
            records.append(sim.measure())
    peak_inertial = settings.inertial_number(path.peak_rate)
    kinetic_ratio = (np.array([rec["kinetic_energy"] for rec in records])
                     / np.maximum([rec["elastic_energy"] for rec in records], 1e-300))
    attrs = {
        "dt": max(ramp.dt for ramp in schedule.ramps),
        "peak_inertial_number": peak_inertial,
        "max_kinetic_to_elastic": float(kinetic_ratio.max()),
        "median_kinetic_to_elastic": float(np.median(kinetic_ratio)),
        "quasi_static_warning": quasi_static_warning(peak_inertial, float(np.median(kinetic_ratio))),
    }
    return sim, records, {}, attrs


# name: (units, long_name) of the per-sample variables that only quasistatic runs hold
MINIMISER_VARIABLES = {
    "minimiser_iterations": ("1", "FIRE iterations since the previous sample (all increments; at the first sample: the relaxation of the packing)"),
    "residual_force": ("1", "largest net force on a non-rattler disc over the mean contact force, at the sample"),
}


def sample_increments(strain_samples: Sequence[np.ndarray], strain_step: float) -> np.ndarray:
    """Number of affine increments between successive samples: ceil(largest |d eps| of the
    strain-driven axes / strain_step), at least 1 (equal increments, each at most
    ``strain_step`` on every axis). ``strain_samples``: the sample strains of each driven axis."""
    spacing = np.max([np.abs(np.diff(eps)) for eps in strain_samples], axis=0)
    return np.maximum(1, np.ceil(spacing / strain_step - 1e-9)).astype(np.int64)


def quasistatic_samples(state: State, settings: EngineSettings, schedule: PathSchedule,
                        path: StrainPath) -> Samples:
    """Athermal quasi-static loading through the sample strains of the dynamic path.

    The packing is first relaxed to its nearest energy minimum (the first sample). Between
    two samples the strain-driven axes go in equal affine increments of at most
    ``quasistatic.strain_step``, each followed by a FIRE minimisation at fixed box
    (``Simulation.minimise``): to ``quasistatic.force_tol`` where the increment ends at a
    sample (a measured state), to ``quasistatic.between_samples_factor`` times that where it
    ends between two; a stress-holding axis then follows by :func:`hold_stress` (the enthalpy minimum of
    that axis, to ``quasistatic.force_tol``). Where every sample interval is smaller than the step,
    each interval is one increment; the attribute ``quasistatic_increments`` says which.
    Returns the simulation, the measurements, the per-sample minimiser variables and the run
    attributes.
    """
    method = settings.quasistatic
    strain_step = method.strain_step
    minimiser = method.minimiser
    force_tol, max_iterations, dt_max = minimiser.force_tol, minimiser.max_iterations, minimiser.dt_max
    between_tol = method.between_samples_factor * force_tol
    L0 = (state.Lx, state.Ly)
    sim = Simulation(state, settings)
    iterations, _, residual = sim.minimise(force_tol, max_iterations, dt_max,
                                           "the relaxation of the packing (path start)")
    records = [sim.measure()]
    sample_iterations = [iterations]
    residuals = [residual]
    per_increment = []
    increment = 0
    most = 0  # the largest number of increments of a sample interval
    for segment, ramp in zip(path.segments, schedule.ramps, strict=True):
        sample_times = ramp.sample_steps * ramp.dt
        targets = _segment_strains(segment, sim.state, L0, sample_times)  # the driven axes
        held = [(axis, getattr(segment, f"hold_{axis}")) for axis in AXES if axis not in targets]
        counts = sample_increments(list(targets.values()), strain_step)
        most = max(most, int(counts.max()))
        for k in range(1, sample_times.size):
            done = 0
            for fraction in np.arange(1, counts[k - 1] + 1) / counts[k - 1]:
                increment += 1
                lengths = [sim.state.Lx, sim.state.Ly]
                for slot, axis in enumerate(AXES):
                    if axis in targets:
                        eps = targets[axis][k - 1] + fraction * (targets[axis][k] - targets[axis][k - 1])
                        lengths[slot] = L0[slot] * np.exp(-eps)
                sim.deform_affinely(lengths[0], lengths[1])
                where = (f"increment {increment} (eps_xx = {-np.log(lengths[0] / L0[0]):.6g}, "
                         f"eps_yy = {-np.log(lengths[1] / L0[1]):.6g})")
                tol = force_tol if fraction == 1.0 else between_tol  # a sample's state is measured
                its, _, residual = sim.minimise(tol, max_iterations, dt_max, where)
                for axis, target in held:
                    more, residual = hold_stress(sim, axis, target, settings, where)
                    its += more
                per_increment.append(its)
                done += its
            records.append(sim.measure())
            sample_iterations.append(done)
            residuals.append(residual)
    extra = {"minimiser_iterations": np.array(sample_iterations, dtype=np.int32),
             "residual_force": np.array(residuals)}
    attrs = {
        "strain_step": strain_step,
        "force_tol": force_tol,
        "between_samples_tol": between_tol,
        "n_increments": increment,
        "quasistatic_increments": (
            "one per sample interval: every sample interval is smaller than quasistatic.strain_step"
            if most == 1 else f"up to {most} per sample interval, each at most quasistatic.strain_step"),
        "n_force_evaluations": sim.n_steps,
        "median_iterations_per_increment": float(np.median(per_increment)),
        "max_iterations_per_increment": int(np.max(per_increment)),
        "n_minimiser_restarts": sim.n_restarts,
        "peak_inertial_number": 0.0,
        "max_kinetic_to_elastic": 0.0,
        "median_kinetic_to_elastic": 0.0,
        "quasi_static_warning": "",
    }
    return sim, records, extra, attrs


def hold_stress(sim: Simulation, axis: str, target: float, settings: EngineSettings,
                where: str) -> tuple[int, float]:
    """Bring sigma_<axis> of a minimised state to ``target`` (N/m) by moving that box axis
    alone: the minimum of the enthalpy H = U + target L_x L_y at the other axis's fixed
    length (dH/dL_axis = 0 is sigma_axis = target).

    Newton steps on the axis's strain, d eps = (target - sigma)/K, with K the secant stiffness
    d sigma/d eps of the last update (:func:`_secant`; the fabric stiffness C1111 or C2222 of
    eq. 23 before there is one), each at most ``quasistatic.strain_step`` and followed by a
    FIRE minimisation; done when |sigma - target|/target < ``settings.hold.tolerance``
    (prepare.pressure_tol). Returns (FIRE
    iterations, residual force of the last minimisation); SimulationError after
    ``MAX_BOX_UPDATES`` updates.
    """
    slot = AXES.index(axis)
    step = settings.quasistatic.strain_step
    minimiser = settings.quasistatic.minimiser
    tolerance = settings.hold.tolerance
    force_tol, max_iterations, dt_max = minimiser.force_tol, minimiser.max_iterations, minimiser.dt_max
    lengths = [sim.state.Lx, sim.state.Ly]
    start = lengths[slot]
    strain = 0.0  # the axis's strain change in this hold
    previous = None  # (strain, sigma) of the last update
    iterations, residual = 0, 0.0
    for _ in range(MAX_BOX_UPDATES):
        sigma = sim.stress[slot]
        if abs(sigma - target) / target < tolerance:
            return iterations, residual
        affine = sim.measure()["C1111" if slot == 0 else "C2222"]
        stiffness = _secant(previous, 0, 1, strain, sigma, affine)
        change = step if stiffness <= 0.0 else (target - sigma) / stiffness
        previous = (strain, sigma)
        strain += float(np.clip(change, -step, step))
        lengths[slot] = start * np.exp(-strain)
        sim.deform_affinely(lengths[0], lengths[1])
        its, _, residual = sim.minimise(force_tol, max_iterations, dt_max, f"{where}, holding sigma_{axis}")
        iterations += its
    raise SimulationError(
        f"holding sigma_{axis} at {target:g} N/m failed at {where}: |sigma - target|/target = "
        f"{abs(sim.stress[slot] - target) / target:.3g} after {MAX_BOX_UPDATES} box updates; "
        "try a smaller quasistatic.strain_step")


def quasi_static_warning(peak_inertial: float, median_kinetic_ratio: float) -> str:
    """Empty when the ramp is quasi-static, else a message naming what is exceeded."""
    reasons = []
    if peak_inertial > QUASI_STATIC_INERTIAL_NUMBER:
        reasons.append(f"peak inertial number {peak_inertial:.3g} > {QUASI_STATIC_INERTIAL_NUMBER:g}")
    if median_kinetic_ratio > QUASI_STATIC_KINETIC_RATIO:
        reasons.append(f"median kinetic/elastic energy {median_kinetic_ratio:.3g} > {QUASI_STATIC_KINETIC_RATIO:g}")
    if not reasons:
        return ""
    return "not quasi-static: " + "; ".join(reasons) + " (lengthen the ramp duration)"
