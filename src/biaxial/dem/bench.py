"""Engine benchmarks: the dynamic method's ns per particle-step, the minimiser's ns per
particle-iteration and iterations per strain increment.

Dynamic: a packing of ``n_particles`` is prepared (eqs. 7-8) and pre-sheared to gamma = 0.02,
so the benchmark sees the contact network of the critical-state regime, not a fresh packing.
Larger systems are periodic tilings of it (N x 4, N x 16: still jammed and pre-sheared). Each
repeat times ``steps`` steps of pure shear at the protocol's peak rate, with a measurement
every ``sample_every`` steps as in a protocol run (sampling amortised); the median is reported.

Minimiser: quasi-static pure-shear increments of ``quasistatic.strain_step``, each minimised to
``quasistatic.force_tol``, at small strain (from the fresh packing) and in the critical state
(after a dynamic pre-shear to ``shear.strain``).
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from biaxial.dem import scales
from biaxial.dem.protocols import RampSchedule, prepare, run_protocol
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import State, make_state, tile


@dataclass(frozen=True)
class BenchResult:
    n_particles: int
    steps: int
    seconds: tuple[float, ...]  # wall time of each repeat

    @property
    def ns_per_particle_step(self) -> tuple[float, float, float]:
        """(min, median, max) ns per particle-step over the repeats."""
        values = [s * 1e9 / (self.steps * self.n_particles) for s in self.seconds]
        return min(values), statistics.median(values), max(values)

    @property
    def particle_steps_per_second(self) -> float:
        return 1e9 / self.ns_per_particle_step[1]


def time_shear(state: State, p: dict[str, Any], steps: int, repeats: int, sample_every: int) -> BenchResult:
    """Time ``repeats`` x ``steps`` steps of pure shear at the peak rate of the shear ramp."""
    rate = math.pi * p["shear.strain"] / (2.0 * p["shear.duration"])  # peak d gamma/dt, 1/s
    dt = scales.time_step(p)
    seconds = []
    for _ in range(repeats):
        fresh = make_state(state.x, state.y, state.vx, state.vy, state.r, state.Lx, state.Ly, p["density"])
        sim = Simulation(fresh, p)
        t = np.arange(steps + 1) * dt
        Lx = fresh.Lx * np.exp(-rate * t)
        Ly = fresh.Ly * np.exp(rate * t)
        started = time.perf_counter()
        for first in range(0, steps, sample_every):
            last = min(first + sample_every, steps)
            sim.follow_path(Lx[first:last + 1], Ly[first:last + 1])
            sim.measure()
        seconds.append(time.perf_counter() - started)
    return BenchResult(state.n, steps, tuple(seconds))


@dataclass(frozen=True)
class MinimiserBench:
    regime: str
    n_particles: int
    iterations: tuple[int, ...]  # FIRE iterations of each increment
    evaluations: int  # force evaluations of all increments
    seconds: float  # wall time of all increments

    @property
    def ns_per_particle_iteration(self) -> float:
        """Wall time per force evaluation and disc, ns."""
        return self.seconds * 1e9 / (self.evaluations * self.n_particles)


def sheared_packing(p: dict[str, Any], seed: int, strain: float) -> State:
    """A prepared packing sheared dynamically to ``strain`` at the protocol's rate."""
    q = {**p, "shear.duration": p["shear.duration"] * strain / p["shear.strain"],
         "shear.strain": strain, "n_samples": 2, "loading": "dynamic"}
    _, sim = run_protocol(prepare(p, seed).state, q, "shear")
    return sim.state


def time_minimiser(state: State, p: dict[str, Any], regime: str, increments: int) -> MinimiserBench:
    """``increments`` pure-shear increments of quasistatic.strain_step from ``state``, each minimised."""
    sim = Simulation(make_state(state.x, state.y, state.vx, state.vy, state.r, state.Lx, state.Ly,
                                p["density"]), p)
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    force_tol, max_iterations = p["quasistatic.force_tol"], p["quasistatic.max_iterations"]
    sim.minimise(force_tol, max_iterations, dt_max, f"the {regime} start")
    Lx0, Ly0 = state.Lx, state.Ly
    iterations, evaluations = [], 0
    started = time.perf_counter()
    for k in range(1, increments + 1):
        gamma = k * p["quasistatic.strain_step"]
        sim.deform_affinely(Lx0 * math.exp(-gamma), Ly0 * math.exp(gamma))
        its, evals, _ = sim.minimise(force_tol, max_iterations, dt_max, f"{regime} increment {k}")
        iterations.append(its)
        evaluations += evals
    return MinimiserBench(regime, state.n, tuple(iterations), evaluations, time.perf_counter() - started)


def run_minimiser_benchmark(p: dict[str, Any], seed: int, increments: int) -> list[MinimiserBench]:
    """The minimiser at small strain and in the critical state (after gamma = shear.strain)."""
    fresh = prepare(p, seed).state
    critical = sheared_packing(p, seed, p["shear.strain"])
    return [time_minimiser(fresh, p, "small strain", increments),
            time_minimiser(critical, p, "critical state", increments)]


def run_benchmark(p: dict[str, Any], seed: int, tilings: tuple[int, ...], steps: int,
                  repeats: int) -> list[BenchResult]:
    """Benchmark N = n_particles * t^2 for each tiling factor t."""
    base = sheared_packing(p, seed, 0.02)
    schedule = RampSchedule.for_ramp(p["shear.duration"], scales.time_step(p), p["n_samples"])
    sample_every = max(1, schedule.n_steps // (p["n_samples"] - 1))
    results = []
    for factor in tilings:
        state = tile(base, factor, factor, p["density"])
        q = {**p, "n_particles": state.n}
        results.append(time_shear(state, q, steps, repeats, sample_every))
    return results
