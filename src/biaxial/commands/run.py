"""``biaxial run``: isotropic compression or pure shear of a saved packing."""

from __future__ import annotations

import argparse
from pathlib import Path

from biaxial.commands import add_out_option, add_param_options, load_params

HELP = ("strain-controlled isotropic compression (eps_xx = eps_yy) or pure shear "
        "(eps_xx = -eps_yy, x compressed) of a packing along a half-cosine ramp; writes a run netCDF")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--protocol", required=True, choices=("isotropic", "shear"),
                        help="isotropic: ramp eps_v to isotropic.strain in isotropic.duration s; "
                        "shear: ramp gamma to shear.strain in shear.duration s")
    parser.add_argument("--packing", required=True, type=Path, help="packing netCDF from 'biaxial prepare'")
    add_param_options(parser)
    add_out_option(parser, "run netCDF to write (atomically)")


def main(args: argparse.Namespace) -> None:
    p = load_params(args)

    from biaxial.dem.box import DRIVING_STRAIN
    from biaxial.dem.protocols import run_protocol
    from biaxial.dem.state import load_packing
    from biaxial.files import provenance, write_netcdf

    state, packing_attrs = load_packing(args.packing, p)
    ds, _ = run_protocol(state, p, args.protocol)
    ds.attrs.update({**p, "seed": int(packing_attrs.get("seed", -1)), **provenance(),
                     "packing": args.packing.name})
    write_netcdf(ds, args.out)
    if ds.attrs["quasi_static_warning"]:
        import sys

        print(f"biaxial run: warning: {ds.attrs['quasi_static_warning']}", file=sys.stderr)
    driving = DRIVING_STRAIN[args.protocol]
    print(f"{args.protocol}: {driving} 0 -> {float(ds[driving][-1]):.4g} in {ds.attrs['n_steps']} steps, "
          f"{ds.attrs['wall_seconds']:.1f} s wall ({ds.attrs['ns_per_particle_step']:.1f} ns per particle-step); "
          f"sigma_v {float(ds.sigma_v[0]):.4g} -> {float(ds.sigma_v[-1]):.4g} N/m, "
          f"tau {float(ds.tau[0]):.3g} -> {float(ds.tau[-1]):.3g} N/m -> {args.out}")
