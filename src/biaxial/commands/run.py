"""``biaxial run``: a strain path (isotropic compression, pure shear, or a path beyond them) of a
saved packing."""

from __future__ import annotations

import argparse
from dataclasses import replace
from pathlib import Path

from biaxial.commands import (
    add_failure_option,
    add_out_option,
    add_param_options,
    packing_failed,
    read_packing,
    simulate_or_record,
)
from biaxial.vocabulary.protocols import RUN_DRIVING_STRAIN, RUN_PROTOCOLS

HELP = ("strain-controlled isotropic compression (eps_xx = eps_yy) or pure shear "
        "(eps_xx = -eps_yy, x compressed, or y compressed: mirrored_shear) of a packing along "
        "a half-cosine ramp, or a path of several such segments, an axis possibly holding a "
        "stress; writes a run netCDF. The parameters the packing was prepared with "
        "(n_particles, k, p0, ...) are taken from it; --config and --set give the protocol "
        "settings, and may repeat the packing's values but not contradict them")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--protocol", required=True, metavar="|".join(RUN_PROTOCOLS),
                        help="isotropic: ramp eps_v to isotropic.strain in isotropic.duration s; "
                        "shear: ramp gamma to shear.strain in shear.duration s; mirrored_shear: "
                        "its mirror image, gamma to -shear.strain (y compressed); reversal: shear to "
                        "+reversal.strain and back to -reversal.strain; cyclic: cyclic.cycles "
                        "shear cycles of amplitude cyclic.amplitude; biaxial: eps_xx to "
                        "biaxial.strain with sigma_yy held at biaxial.stress_ratio p0; custom: the "
                        "segments of custom.segments")
    parser.add_argument("--packing", required=True, type=Path, help="packing netCDF from 'biaxial prepare'")
    add_param_options(parser)
    add_out_option(parser, "run netCDF to write (atomically)")
    add_failure_option(parser)


def main(args: argparse.Namespace) -> None:
    from biaxial.errors import ParameterError
    from biaxial.failures import note_success

    if args.protocol not in RUN_PROTOCOLS:
        raise ParameterError(f"argument --protocol: invalid choice {args.protocol!r} (choose from "
                             f"{', '.join(RUN_PROTOCOLS)})")
    packing, p = read_packing(args)
    if args.protocol == "custom" and not p["custom.segments"]:
        raise ParameterError("parameter 'custom.segments': the custom protocol needs one segment at least")
    from biaxial.params.limits import check_path

    check_path(p, args.protocol)  # steps, increments and memory of this path (the fitted two: in validate)

    if packing_failed(args, packing, p, args.protocol):
        return

    from biaxial.dem.protocols import run_protocol
    from biaxial.dem.state import packing_state
    from biaxial.files import check_writable, provenance, write_netcdf
    from biaxial.params.engine import EngineSettings, strain_path

    settings = EngineSettings.from_parameters(p)
    path = strain_path(args.protocol, p)
    state = packing_state(packing, settings.discs)
    packing_attrs = packing.attrs
    check_writable(args.out)  # before the simulation, not after it
    simulated = simulate_or_record(args, lambda: run_protocol(state, settings, args.protocol, path),
                                   f"run {args.protocol}", int(packing_attrs.get("seed", -1)), p,
                                   args.protocol)
    if simulated is None:
        return
    run = simulated[0]
    attrs = {**run.attrs, **p, "seed": int(packing_attrs.get("seed", -1)), **provenance(),
             "packing": args.packing.name}
    run = replace(run, attrs=attrs)
    write_netcdf(run, args.out, title=f"biaxial {args.protocol} run of {state.n} discs, seed "
                 f"{attrs['seed']} ({p['loading']} loading)")
    note_success(args.out)
    if attrs["quasi_static_warning"]:
        import sys

        print(f"biaxial run: warning: {attrs['quasi_static_warning']}", file=sys.stderr)
    driving = RUN_DRIVING_STRAIN[args.protocol]
    sigma_v, tau = run["sigma_v"], run["tau"]
    print(f"{args.protocol}: {driving} 0 -> {float(run[driving][-1]):.4g} in {attrs['n_steps']} steps, "
          f"{attrs['wall_seconds']:.1f} s wall ({attrs['ns_per_particle_step']:.1f} ns per particle-step); "
          f"sigma_v {float(sigma_v[0]):.4g} -> {float(sigma_v[-1]):.4g} N/m, "
          f"tau {float(tau[0]):.3g} -> {float(tau[-1]):.3g} N/m -> {args.out}")
