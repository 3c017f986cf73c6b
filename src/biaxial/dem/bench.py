"""Engine benchmarks: the dynamic method's ns per particle-step, the minimiser's ns per
particle-iteration and iterations per strain increment.

Dynamic: a packing of ``n_particles`` is prepared (eqs. 7-8) and pre-sheared to gamma = 0.02,
so the benchmark sees the contact network of the critical-state regime, not a fresh packing.
Larger systems are periodic tilings of it (N x 4, N x 16: still jammed and pre-sheared). Each
repeat times ``steps`` steps of pure shear at the protocol's peak rate, with a measurement
every ``sample_every`` steps as in a protocol run (sampling amortised); the median is reported.

Each repeat also times its measurements apart: their share of the stepping's time.

Start-up: ``biaxial prepare`` and ``biaxial run`` of a few hundred particle-steps as whole
processes, alternated with ``python -c pass``; the start-up is a process's wall time beyond
that and beyond its simulation's own ``wall_seconds`` (medians).

Minimiser: quasi-static pure-shear increments of ``quasistatic.strain_step``, each minimised to
``quasistatic.force_tol``, at small strain (from the fresh packing) and in the critical state
(after a dynamic pre-shear to ``shear.strain``).

Workflow: the Snakemake workflow on a copy of a config with fewer seeds, in a temporary
folder; its wall time and the CPU time of its whole process tree (``resource.getrusage`` of
the children), to set against its particle-steps at the engine's own speed (the overhead
ratio, ``biaxial.report.timings.overhead_ratio``).
"""

from __future__ import annotations

import math
import statistics
import time
from dataclasses import dataclass, replace
from typing import TYPE_CHECKING, Any

import numpy as np

from biaxial.dem.box import StrainPath, protocol_path
from biaxial.dem.protocols import RampSchedule, prepare, run_protocol
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import State, make_state, tile

if TYPE_CHECKING:
    from biaxial.params.engine import EngineSettings


@dataclass(frozen=True)
class BenchResult:
    n_particles: int
    steps: int
    seconds: tuple[float, ...]  # wall time of each repeat
    measure_seconds: tuple[float, ...]  # of which in the measurements
    cpu_seconds: tuple[float, ...] = ()  # CPU time of the benchmark's thread in each repeat

    @property
    def ns_per_particle_step(self) -> tuple[float, float, float]:
        """(min, median, max) ns per particle-step over the repeats."""
        values = [s * 1e9 / (self.steps * self.n_particles) for s in self.seconds]
        return min(values), statistics.median(values), max(values)

    @property
    def cpu_ns_per_particle_step(self) -> float:
        """Median over the repeats of the thread's CPU ns per particle-step (on a busy
        machine the wall time also counts the waits for a core)."""
        return statistics.median(s * 1e9 / (self.steps * self.n_particles) for s in self.cpu_seconds)

    @property
    def measurement_share(self) -> float:
        """Median over the repeats of the measurements' time over the stepping's time."""
        return statistics.median(m / (s - m) for s, m in zip(self.seconds, self.measure_seconds, strict=True))

    @property
    def particle_steps_per_second(self) -> float:
        return 1e9 / self.ns_per_particle_step[1]


def time_shear(state: State, settings: EngineSettings, shear: StrainPath, steps: int, repeats: int,
               sample_every: int) -> BenchResult:
    """Time ``repeats`` x ``steps`` steps of pure shear at the peak rate of the shear
    protocol's path ``shear``, at the ramps' time step of ``settings``."""
    rate = shear.peak_rate  # peak d gamma/dt, 1/s
    dt = settings.steps.ramp
    seconds, measuring, cpu = [], [], []
    for _ in range(repeats):
        fresh = make_state(state.x, state.y, state.vx, state.vy, state.r, state.Lx, state.Ly,
                           settings.discs.density)
        sim = Simulation(fresh, settings)
        t = np.arange(steps + 1) * dt
        Lx = fresh.Lx * np.exp(-rate * t)
        Ly = fresh.Ly * np.exp(rate * t)
        measured = 0.0
        started, cpu_started = time.perf_counter(), time.thread_time()
        for first in range(0, steps, sample_every):
            last = min(first + sample_every, steps)
            sim.follow_path(Lx[first:last + 1], Ly[first:last + 1])
            before = time.perf_counter()
            sim.measure()
            measured += time.perf_counter() - before
        seconds.append(time.perf_counter() - started)
        cpu.append(time.thread_time() - cpu_started)
        measuring.append(measured)
    return BenchResult(state.n, steps, tuple(seconds), tuple(measuring), tuple(cpu))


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


def sheared_packing(settings: EngineSettings, shear: StrainPath, seed: int, strain: float) -> State:
    """A packing prepared with ``settings`` and sheared dynamically to ``strain`` at the peak
    rate of the shear protocol's path ``shear`` (one segment)."""
    ramp = shear.segments[0]
    path = protocol_path("shear", strain, ramp.duration * strain / ramp.d_eps_xx)
    dynamic = replace(settings, loading=replace(settings.loading, method="dynamic", n_samples=2))
    _, sim = run_protocol(prepare(settings, seed).state, dynamic, "shear", path)
    return sim.state


def time_minimiser(state: State, settings: EngineSettings, regime: str, increments: int) -> MinimiserBench:
    """``increments`` pure-shear increments of quasistatic.strain_step from ``state``, each minimised."""
    sim = Simulation(make_state(state.x, state.y, state.vx, state.vy, state.r, state.Lx, state.Ly,
                                settings.discs.density), settings)
    minimiser = settings.quasistatic.minimiser
    force_tol, max_iterations, dt_max = minimiser.force_tol, minimiser.max_iterations, minimiser.dt_max
    sim.minimise(force_tol, max_iterations, dt_max, f"the {regime} start")
    Lx0, Ly0 = state.Lx, state.Ly
    iterations, evaluations = [], 0
    started = time.perf_counter()
    for k in range(1, increments + 1):
        gamma = k * settings.quasistatic.strain_step
        sim.deform_affinely(Lx0 * math.exp(-gamma), Ly0 * math.exp(gamma))
        its, evals, _ = sim.minimise(force_tol, max_iterations, dt_max, f"{regime} increment {k}")
        iterations.append(its)
        evaluations += evals
    return MinimiserBench(regime, state.n, tuple(iterations), evaluations, time.perf_counter() - started)


def run_minimiser_benchmark(settings: EngineSettings, shear: StrainPath, seed: int,
                            increments: int) -> list[MinimiserBench]:
    """The minimiser at small strain and in the critical state (after the shear protocol's
    path ``shear``, gamma = shear.strain)."""
    fresh = prepare(settings, seed).state
    critical = sheared_packing(settings, shear, seed, shear.segments[0].d_eps_xx)
    return [time_minimiser(fresh, settings, "small strain", increments),
            time_minimiser(critical, settings, "critical state", increments)]


@dataclass(frozen=True)
class StartupBench:
    """Whole-process wall times (s) of each repeat, alternated: ``python -c pass`` and, per
    command, the process and the simulation's own ``wall_seconds`` inside it."""

    bare: tuple[float, ...]
    commands: dict[str, tuple[tuple[float, float], ...]]  # command: ((process, simulation), ...)

    def startup(self, command: str) -> float:
        """Median over the repeats of the process's wall time beyond ``python -c pass`` and
        beyond its simulation, s."""
        bare = statistics.median(self.bare)
        return statistics.median(total - inside - bare for total, inside in self.commands[command])


# A preparation that stops at its second check (a few thousand steps of 60 discs) and a
# ramp of 770 steps: their processes are start-up and writing, almost nothing else.
STARTUP_PREPARE = ("--seed", "3", "--set", "n_particles=60", "--set", "prepare.max_time=0.3",
                   "--set", "prepare.pressure_tol=0.5", "--set", "prepare.shear_tol=0.9",
                   "--set", "prepare.kinetic_tol=1000")
STARTUP_RUN = ("--protocol", "isotropic", "--set", "isotropic.duration=0.01", "--set", "n_samples=3")


def time_startup(repeats: int) -> StartupBench:
    """Start-up of ``biaxial prepare`` and ``biaxial run`` as whole processes (``python -m
    biaxial.cli``, kernels cached), alternated with ``python -c pass``, in a temporary folder."""
    import subprocess
    import sys
    import tempfile
    from pathlib import Path

    from biaxial.files import read_netcdf

    cli = [sys.executable, "-m", "biaxial.cli"]
    with tempfile.TemporaryDirectory(prefix="biaxial-bench-") as folder:
        packing, ramp = Path(folder) / "packing.nc", Path(folder) / "run.nc"
        commands = {"prepare": [*cli, "prepare", *STARTUP_PREPARE, "--out", str(packing)],
                    "run": [*cli, "run", *STARTUP_RUN, "--packing", str(packing), "--out", str(ramp)]}
        outputs = {"prepare": packing, "run": ramp}

        def wall(argv: list[str]) -> float:
            started = time.perf_counter()
            subprocess.run(argv, check=True, capture_output=True)
            return time.perf_counter() - started

        for argv in commands.values():  # the first ones load (or compile) what is not cached yet
            wall(argv)
        bare: list[float] = []
        timed: dict[str, list[tuple[float, float]]] = {name: [] for name in commands}
        for _ in range(repeats):
            bare.append(wall([sys.executable, "-c", "pass"]))
            for name, argv in commands.items():
                total = wall(argv)
                inside = float(read_netcdf(outputs[name], name, required=("wall_seconds",))[1]["wall_seconds"])
                timed[name].append((total, inside))
    return StartupBench(tuple(bare), {name: tuple(values) for name, values in timed.items()})


def run_benchmark(settings: EngineSettings, shear: StrainPath, seed: int, tilings: tuple[int, ...],
                  steps: int, repeats: int) -> list[BenchResult]:
    """Benchmark N = n_particles * t^2 for each tiling factor t, sheared at the peak rate of
    the shear protocol's path ``shear`` (one segment) and sampled as its run would be."""
    base = sheared_packing(settings, shear, seed, 0.02)
    n_samples = settings.loading.n_samples
    schedule = RampSchedule.for_ramp(shear.segments[0].duration, settings.steps.ramp, n_samples)
    sample_every = max(1, schedule.n_steps // (n_samples - 1))
    results = []
    for factor in tilings:
        state = tile(base, factor, factor, settings.discs.density)
        results.append(time_shear(state, settings, shear, steps, repeats, sample_every))
    return results


@dataclass(frozen=True)
class WorkflowBench:
    """One workflow run: its wall and CPU seconds (Snakemake and every process it started)
    and the results folder it made."""

    wall_seconds: float
    cpu_seconds: float
    results: Any  # pathlib.Path


def default_snakefile() -> Any:
    """The Snakefile of the source checkout the package runs from (src layout)."""
    from pathlib import Path

    return Path(__file__).resolve().parents[3] / "Snakefile"


def small_config(config: dict[str, Any], seeds: int) -> dict[str, Any]:
    """``config`` with ``seeds`` seeds for every study (the studies' own seeds dropped)."""
    studies = {name: {key: value for key, value in (study or {}).items() if key != "seeds"}
               for name, study in config["studies"].items()}
    return {**config, "seeds": seeds, "studies": studies}


def time_workflow(snakefile: Any, config: dict[str, Any], workdir: Any, cores: int) -> WorkflowBench:
    """``snakemake --cores cores`` of ``snakefile`` with ``config`` (written to
    ``workdir/config.yaml``) in ``workdir``; SimulationError naming the log when it fails."""
    import resource
    import subprocess
    import sys

    import yaml

    from biaxial.errors import SimulationError
    from biaxial.files import write_text

    configfile, log = workdir / "config.yaml", workdir / "snakemake.log"
    write_text(yaml.safe_dump(config, sort_keys=False), configfile)
    cmd = [sys.executable, "-m", "snakemake", "--cores", str(cores), "-s", str(snakefile),
           "-d", str(workdir), "--configfile", str(configfile)]
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    started = time.perf_counter()
    with log.open("w") as out:
        done = subprocess.run(cmd, cwd=workdir, stdout=out, stderr=subprocess.STDOUT)
    wall = time.perf_counter() - started
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if done.returncode:
        raise SimulationError(f"the workflow failed (snakemake exit {done.returncode}); log: {log}")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return WorkflowBench(wall_seconds=wall, cpu_seconds=cpu, results=workdir / "results")
