"""``biaxial bench``: engine speed in ns per particle-step for N, 4N and 16N discs."""

from __future__ import annotations

import argparse

from biaxial.commands import add_param_options, load_params

HELP = ("benchmark the engine: pure shear of a jammed, pre-sheared packing (and its 2x2 and 4x4 "
        "periodic tilings), ns per particle-step, particle-steps per second and the measurements' "
        "share of the stepping (medians); the start-up of biaxial prepare and run as whole "
        "processes; then the minimiser: iterations per quasi-static strain increment and ns per "
        "particle-iteration")


def add_arguments(parser: argparse.ArgumentParser) -> None:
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


def main(args: argparse.Namespace) -> None:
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

    results = run_benchmark(p, args.seed, tuple(args.tilings), args.steps, args.repeats)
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
        for res in run_minimiser_benchmark(p, args.seed, args.increments):
            print(f"{res.regime:>15} {statistics.median(res.iterations):>16.0f} {max(res.iterations):>17d} "
                  f"{res.ns_per_particle_iteration:>22.1f}")
    print(f"whole benchmark {time.perf_counter() - started:.1f} s")
