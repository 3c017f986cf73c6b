"""``biaxial prepare``: a static isotropic packing at p0 from stress-controlled walls."""

from __future__ import annotations

import argparse

from biaxial.commands import (
    add_failure_option,
    add_out_option,
    add_param_options,
    load_params,
    simulate_or_record,
)

HELP = ("prepare a jammed packing: random dilute discs compressed by stress-controlled walls "
        "(paper eqs. 7-8) until static at p0; writes a packing netCDF")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=int, required=True, help="random seed of radii and positions (>= 0)")
    add_param_options(parser)
    add_out_option(parser, "packing netCDF to write (atomically)")
    add_failure_option(parser)


def main(args: argparse.Namespace) -> None:
    from biaxial.errors import ParameterError

    p = load_params(args)
    if args.seed < 0:
        raise ParameterError(f"--seed must be >= 0, got {args.seed}")

    from biaxial.dem import protocols
    from biaxial.dem.state import packing_dataset
    from biaxial.failures import note_success
    from biaxial.files import check_writable, provenance, write_netcdf
    from biaxial.params.engine import EngineSettings

    settings = EngineSettings.from_parameters(p)
    check_writable(args.out)  # before the simulation, not after it
    prep = simulate_or_record(args, lambda: protocols.prepare(settings, args.seed), "prepare",
                              args.seed, p)
    if prep is None:
        return
    m = prep.measurement
    attrs = {**p, "seed": args.seed, **provenance(), "n_steps": prep.n_steps,
             "time": prep.time, "wall_seconds": prep.wall_seconds, "cpu_seconds": prep.cpu_seconds,
             "ns_per_particle_step": prep.wall_seconds * 1e9 / (prep.n_steps * prep.state.n),
             "pressure": prep.pressure, "tau": prep.tau,
             "coordination": m["coordination"],
             "coordination_nonrattler": m["coordination_nonrattler"],
             "rattler_fraction": m["rattler_fraction"]}
    write_netcdf(packing_dataset(prep.state, attrs), args.out,
                 title=f"biaxial packing of {prep.state.n} discs at p0 = {p['p0']:g} N/m, seed {args.seed}")
    note_success(args.out)
    how = (f"{prep.n_steps} force evaluations of energy minimisation" if p["prepare.method"] == "minimise"
           else f"{prep.n_steps} steps ({prep.time:.3g} s simulated)")
    print(f"prepared {prep.state.n} discs (seed {args.seed}) in {how}, {prep.wall_seconds:.1f} s wall: "
          f"p = {prep.pressure:.4g} N/m, "
          f"tau/p = {prep.tau / prep.pressure:.2e}, Z = {m['coordination_nonrattler']:.3f} "
          f"without {m['rattler_fraction']:.1%} rattlers -> {args.out}")
