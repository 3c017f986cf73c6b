"""``biaxial moduli``: the rate-free small-strain moduli of a saved packing by linear response."""

from __future__ import annotations

import argparse
from pathlib import Path

from biaxial.commands import (
    add_failure_option,
    add_out_option,
    add_param_options,
    packing_failed,
    read_packing,
    simulate_or_record,
)

HELP = ("linear response of a packing: relax it to force balance at fixed box (minimiser, then "
        "Newton steps), then solve the Hessian for the non-affine response to the box strains; "
        "writes a netCDF of the affine (eq. 23) and relaxed stiffness tensors and 2B = "
        "dsigma_v/deps_v, 2G = dtau/dgamma, A, A/2B under true strain. The parameters the "
        "packing was prepared with are taken from it; --config and --set may repeat them but "
        "not contradict them")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--packing", required=True, type=Path, help="packing netCDF from 'biaxial prepare'")
    add_param_options(parser)
    add_out_option(parser, "moduli netCDF to write (atomically)")
    add_failure_option(parser)


def main(args: argparse.Namespace) -> None:
    from biaxial.failures import note_success
    from biaxial.params.points import MODULI

    packing, p = read_packing(args)
    if packing_failed(args, packing, p, MODULI):
        return

    from biaxial.dem.linear_response import linear_response, write_moduli
    from biaxial.dem.state import packing_state
    from biaxial.files import check_writable, provenance
    from biaxial.params.engine import EngineSettings

    settings = EngineSettings.from_parameters(p)
    state = packing_state(packing, settings.discs)
    packing_attrs = packing.attrs
    check_writable(args.out)  # before the calculation, not after it
    seed = int(packing_attrs.get("seed", -1))
    result = simulate_or_record(args, lambda: linear_response(state, settings), MODULI, seed, p, MODULI)
    if result is None:
        return
    attrs = {"protocol": MODULI, **p, "seed": seed, **provenance(), "packing": args.packing.name}
    write_moduli(result, attrs, args.out,
                 title=f"biaxial linear response of {state.n} discs, seed {seed}")
    note_success(args.out)
    print(f"moduli of {state.n} discs (seed {seed}, {result['n_rattlers']} rattlers): "
          f"2B = {2 * result['B']:.5g} N/m, 2G = {2 * result['G']:.4g} N/m, "
          f"A/2B = {result['anisotropy']:.3g} (affine 2B = {2 * result['B_affine']:.5g}, "
          f"2G = {2 * result['G_affine']:.4g}); residual force {result['residual_force']:.1e}, "
          f"{result['cpu_seconds']:.2f} s CPU -> {args.out}")
