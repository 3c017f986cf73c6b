"""Engine benchmark: ns per particle-step of pure shear on a jammed, pre-sheared packing.

A packing of ``n_particles`` is prepared (eqs. 7-8) and pre-sheared to gamma = 0.02, so the
benchmark sees the contact network of the critical-state regime, not a fresh packing. Larger
systems are periodic tilings of it (N x 4, N x 16: still jammed and pre-sheared). Each repeat
times ``steps`` steps of pure shear at the protocol's peak rate, with a measurement every
``sample_every`` steps as in a protocol run (sampling amortised); the median is reported.
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from biaxial import params as parameters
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


def presheared_packing(p: dict[str, Any], seed: int) -> State:
    """A prepared packing sheared to gamma = 0.02 at the protocol's rate."""
    state = prepare(p, seed).state
    q = dict(p)
    q["shear.duration"] = p["shear.duration"] * 0.02 / p["shear.strain"]
    q["shear.strain"] = 0.02
    q["n_samples"] = 2
    _, sim = run_protocol(state, q, "shear")
    return sim.state


def time_shear(state: State, p: dict[str, Any], steps: int, repeats: int, sample_every: int) -> BenchResult:
    """Time ``repeats`` x ``steps`` steps of pure shear at the peak rate of the shear ramp."""
    rate = math.pi * p["shear.strain"] / (2.0 * p["shear.duration"])  # peak d gamma/dt, 1/s
    dt = parameters.time_step(p)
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


def run_benchmark(p: dict[str, Any], seed: int, tilings: tuple[int, ...], steps: int,
                  repeats: int) -> list[BenchResult]:
    """Benchmark N = n_particles * t^2 for each tiling factor t."""
    base = presheared_packing(p, seed)
    schedule = RampSchedule.for_ramp(p["shear.duration"], parameters.time_step(p), p["n_samples"])
    sample_every = max(1, schedule.n_steps // (p["n_samples"] - 1))
    results = []
    for factor in tilings:
        state = tile(base, factor, factor, p["density"])
        q = {**p, "n_particles": state.n}
        results.append(time_shear(state, q, steps, repeats, sample_every))
    return results
