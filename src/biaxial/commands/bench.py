"""``biaxial bench``: engine speed in ns per particle-step for N, 4N and 16N discs;
``biaxial bench workflow``: the overhead ratio of the Snakemake workflow on a small study."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import TYPE_CHECKING

from biaxial.commands import add_param_options, load_params

if TYPE_CHECKING:
    from biaxial.params.engine import EngineSettings
    from biaxial.vocabulary.strain_paths import StrainPath

HELP = ("benchmark the engine: pure shear of a jammed, pre-sheared packing (and its 2x2 and 4x4 "
        "periodic tilings), ns per particle-step, particle-steps per second and the measurements' "
        "share of the stepping (medians); the start-up of biaxial prepare and run as whole "
        "processes; then the minimiser: iterations per quasi-static strain increment and ns per "
        "particle-iteration. 'biaxial bench workflow': the workflow on a copy of a config with "
        "fewer seeds in a temporary folder, its wall and CPU time (the whole process tree), its "
        "timings table, then the engine at the config's N and the overhead ratio")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("what", nargs="?", choices=("engine", "workflow"), default="engine",
                        help="the engine alone, or the workflow on a small study and then the engine")
    parser.add_argument("--seed", type=int, default=1, help="seed of the benchmark packing")
    parser.add_argument("--tilings", type=int, nargs="+", default=[1, 2, 4],
                        help="tiling factors t: benchmark N = n_particles * t^2")
    parser.add_argument("--steps", type=int, default=5000, help="time steps per repeat")
    parser.add_argument("--repeats", type=int, default=5, help="repeats per size (median reported)")
    parser.add_argument("--startup", type=int, default=5, metavar="REPEATS",
                        help="whole-process start-up of biaxial prepare and run, repeats (0: skip it)")
    parser.add_argument("--increments", type=int, default=50,
                        help="quasi-static strain increments per regime of the minimiser benchmark (0: skip it)")
    add_param_options(parser)
    workflow = parser.add_argument_group("workflow", "options of 'biaxial bench workflow'")
    workflow.add_argument("--configfile", type=Path, default=None,
                          help="the workflow config to copy (default: the checkout's config/config.yaml, the paper)")
    workflow.add_argument("--seeds", type=int, default=16, help="seeds of every study of the copy")
    workflow.add_argument("--cores", type=int, default=2, help="snakemake --cores")
    workflow.add_argument("--snakefile", type=Path, default=None,
                          help="the workflow (default: the Snakefile of the checkout the package runs from)")
    workflow.add_argument("--workdir", type=Path, default=None,
                          help="where the workflow runs and its results stay (default: a temporary folder, removed)")


def main(args: argparse.Namespace) -> None:
    if args.what == "workflow":
        bench_workflow(args)
        return
    import statistics
    import time

    started = time.perf_counter()
    p = load_params(args)
    from biaxial.errors import ParameterError

    if (args.steps < 1 or args.repeats < 1 or min(args.tilings) < 1 or args.increments < 0
            or args.startup < 0):
        raise ParameterError("--steps, --repeats and --tilings must be positive, --increments "
                             "and --startup not negative")
    from biaxial.dem.bench import run_benchmark, run_minimiser_benchmark, time_startup
    from biaxial.params.engine import EngineSettings, strain_path

    settings, shear = EngineSettings.from_parameters(p), strain_path("shear", p)
    results = run_benchmark(settings, shear, args.seed, tuple(args.tilings), args.steps, args.repeats)
    print(f"{'N':>7} {'ns/particle-step (min median max)':>36} {'particle-steps/s':>17} {'measuring':>10}")
    for res in results:
        low, median, high = res.ns_per_particle_step
        print(f"{res.n_particles:>7} {low:>11.1f} {median:>11.1f} {high:>11.1f} "
              f"{res.particle_steps_per_second:>17.3e} {res.measurement_share:>10.1%}")
    base = results[0].ns_per_particle_step[1]
    growth = ", ".join(f"{r.n_particles}: {r.ns_per_particle_step[1] / base:.2f}" for r in results[1:])
    print(f"cost per particle-step relative to N = {results[0].n_particles}: {growth or '-'}")
    if args.startup:
        startup = time_startup(args.startup)
        print(f"start-up, whole processes (medians of {args.startup}, alternated): python -c pass "
              f"{statistics.median(startup.bare):.3f} s; beyond it and the simulation: " + ", ".join(
                  f"biaxial {name} {startup.startup(name):.3f} s" for name in startup.commands))
    if args.increments:
        print(f"minimiser, {args.increments} increments of gamma {p['quasistatic.strain_step']:g} "
              f"to force_tol {p['quasistatic.force_tol']:g}, N = {p['n_particles']}:")
        print(f"{'regime':>15} {'iterations/increment (median max)':>34} {'ns/particle-iteration':>22}")
        for res in run_minimiser_benchmark(settings, shear, args.seed, args.increments):
            print(f"{res.regime:>15} {statistics.median(res.iterations):>16.0f} {max(res.iterations):>17d} "
                  f"{res.ns_per_particle_iteration:>22.1f}")
    print(f"whole benchmark {time.perf_counter() - started:.1f} s")


def bench_workflow(args: argparse.Namespace) -> None:
    """The workflow on a copy of the config with ``--seeds`` seeds, then the engine at the
    config's parameters (1 tiling), and the overhead ratio of the workflow's whole CPU."""
    import tempfile

    from biaxial import params
    from biaxial.dem.bench import default_snakefile, run_benchmark, small_config, time_workflow
    from biaxial.errors import ParameterError
    from biaxial.files import read_yaml_mapping
    from biaxial.report.timings import overhead_ratio, read_jobs, timing_rows, timings_markdown

    snakefile = args.snakefile or default_snakefile()
    configfile = args.configfile or snakefile.parent / "config" / "config.yaml"
    if not snakefile.is_file():
        raise ParameterError(f"--snakefile: no workflow at {str(snakefile)!r} (give the checkout's Snakefile)")
    if args.seeds < 1 or args.cores < 1 or args.steps < 1 or args.repeats < 1:
        raise ParameterError("--seeds, --cores, --steps and --repeats must be positive")
    config = small_config(read_yaml_mapping(configfile, "workflow config", required=("parameters", "studies")),
                          args.seeds)
    p = params.validate(params.flatten(config["parameters"] or {}))
    with tempfile.TemporaryDirectory(prefix="biaxial-bench-workflow-") as scratch:
        workdir = args.workdir or Path(scratch)
        workdir.mkdir(parents=True, exist_ok=True)
        run = time_workflow(snakefile.resolve(), config, workdir.resolve(), args.cores)
        jobs = read_jobs(run.results)
        print(f"workflow: {configfile.name} with {args.seeds} seeds, snakemake --cores {args.cores}: "
              f"{run.wall_seconds:.1f} s wall, {run.cpu_seconds:.1f} CPU s (the process tree)")
        print(timings_markdown(timing_rows(jobs)), end="")
    from biaxial.params.engine import EngineSettings, strain_path

    settings, shear = EngineSettings.from_parameters(p), strain_path("shear", p)
    (engine,) = run_benchmark(settings, shear, args.seed, (1,), args.steps, args.repeats)
    ns = engine.cpu_ns_per_particle_step  # CPU, as the workflow's time is
    overhead = overhead_ratio(jobs, ns, run.cpu_seconds)
    print(f"engine: N = {engine.n_particles}, {ns:.1f} CPU ns per particle-step (median of {args.repeats}; "
          f"wall {engine.ns_per_particle_step[1]:.1f} ns)")
    print(f"overhead ratio: {overhead.cpu_seconds:.1f} CPU s / ({overhead.particle_steps:.4g} particle-steps "
          f"x {ns:.1f} ns = {overhead.physics_seconds:.1f} s) = {overhead.ratio:.3f}")
    if args.cores > 1:
        busy = concurrent_cpu_ns(settings, shear, args.seed, args.steps, args.repeats, args.cores)
        beside = overhead_ratio(jobs, busy, run.cpu_seconds)
        print(f"engine on {args.cores} threads at once (as the workflow runs its simulations): "
              f"{busy:.1f} CPU ns per particle-step, {busy / ns:.2f} times one alone; the overhead "
              f"ratio against it: {beside.ratio:.3f}")


def concurrent_cpu_ns(settings: EngineSettings, shear: StrainPath, seed: int, steps: int,
                      repeats: int, threads: int) -> float:
    """The engine bench (N = n_particles, the shear protocol's path ``shear``) run in
    ``threads`` threads at once, as the workflow's simulation jobs run side by side: the
    median of the threads' CPU ns per particle-step (the kernels release the GIL, so the
    threads run on as many cores)."""
    import statistics
    from concurrent.futures import ThreadPoolExecutor

    from biaxial.dem.bench import run_benchmark

    with ThreadPoolExecutor(max_workers=threads) as pool:
        runs = [pool.submit(run_benchmark, settings, shear, seed, (1,), steps, repeats)
                for _ in range(threads)]
        return statistics.median(run.result()[0].cpu_ns_per_particle_step for run in runs)
