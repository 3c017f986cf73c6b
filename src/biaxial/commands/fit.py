"""``biaxial fit``: model parameters with bootstrap intervals from two ensembles."""

from __future__ import annotations

import argparse
import math
from pathlib import Path

HELP = ("fit B, G, s_max, A0, A_max, beta_A (95 percent bootstrap intervals) to an isotropic and a "
        "shear ensemble, and with --moduli the linear-response entries of 2B, 2G S0, A0 and A0/2B; "
        "writes fit.json and fit.csv beside it. A parameter the ensembles do "
        "not identify is written as unidentified with its reason, and named in a warning on "
        "stderr (exit 0); so is a fit of a single realization, which has values but no "
        "intervals; exit 4 only if no parameter is identified")
MIN_REALIZATIONS = 2  # fewer: values without bootstrap intervals or spread, and a warning


def add_ensemble_options(parser: argparse.ArgumentParser) -> None:
    """``--isotropic`` and ``--shear`` ensemble files (shared with predict and figures)."""
    parser.add_argument("--isotropic", metavar="ENS_ISO.nc", type=Path, required=True,
                        help="isotropic-compression ensemble (from biaxial gather)")
    parser.add_argument("--shear", metavar="ENS_SHEAR.nc", type=Path, required=True,
                        help="pure-shear ensemble (from biaxial gather)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The ensembles, ``--out``, and one option per field of ``FitSettings`` (its name with
    dashes, its default, its help; its range is checked when the settings are made)."""
    from dataclasses import fields

    from biaxial.commands import add_out_option
    from biaxial.fit.settings import FitSettings, flag, valid_range

    add_ensemble_options(parser)
    parser.add_argument("--moduli", metavar="ENS_MODULI.nc", type=Path, default=None,
                        help="moduli ensemble (biaxial gather of biaxial moduli files): adds "
                        "the block 'linear_response' (mean over the realizations, 95 percent "
                        "bootstrap interval) to fit.json")
    parser.add_argument("--mirrored-shear", metavar="ENS_MIRRORED.nc", type=Path, default=None,
                        help="mirrored pure-shear ensemble (biaxial gather of mirrored_shear "
                        "runs of the same packings), pooled with --shear; needs "
                        "--shear-directions 2")
    add_out_option(parser, "fit record (JSON); the CSV is written beside it with suffix .csv")
    for spec in fields(FitSettings):
        meta, default = spec.metadata, spec.default
        kind = float if isinstance(default, tuple) else type(default)
        extra: dict = {"nargs": len(default), "metavar": meta["metavar"]} if isinstance(
            default, tuple) else {}
        if meta["choices"] is not None:
            extra["choices"] = meta["choices"]
        parser.add_argument(flag(spec.name), dest=spec.name, type=kind,
                            default=list(default) if isinstance(default, tuple) else default,
                            help=f"{meta['help']}; valid: {valid_range(spec.name)}", **extra)


def _shown(value: float, digits: int) -> str:
    return f"{value:.{digits}g}" if math.isfinite(value) else "unidentified"


def _linear_response_text(record: dict) -> str:
    from biaxial.fit.estimators import LINEAR_RESPONSE_METHOD

    block = record[LINEAR_RESPONSE_METHOD]
    value = {name: entry["value"] for name, entry in block["parameters"].items()}
    return (f"; linear response ({block['n_realizations']} packings): 2B = "
            f"{_shown(2 * value['B'], 4)} N/m, 2G S0 = {_shown(2 * value['G'], 4)} N/m, "
            f"A0/2B = {_shown(value['A0_over_2B'], 3)}")


def main(args: argparse.Namespace) -> None:
    import sys

    from biaxial.ensemble import load_ensemble, load_moduli
    from biaxial.fit.estimators import LINEAR_RESPONSE, fit_ensembles
    from biaxial.fit.record import unidentified, unidentified_text, write_fit
    from biaxial.fit.settings import FitSettings, option_names
    from biaxial.vocabulary.protocols import MIRRORED_SHEAR

    settings = FitSettings(**{name: getattr(args, name) for name in option_names()})
    isotropic = load_ensemble(args.isotropic, "isotropic")
    shear = load_ensemble(args.shear, "shear")
    moduli = None
    if args.moduli is not None:
        moduli = load_moduli(args.moduli, [variable for variable, _ in LINEAR_RESPONSE.values()])
    mirrored = None if args.mirrored_shear is None else load_ensemble(args.mirrored_shear,
                                                                      MIRRORED_SHEAR)
    record = fit_ensembles(isotropic, shear, settings, moduli, mirrored)
    record["settings"]["inputs"] = {"isotropic": args.isotropic.name, "shear": args.shear.name}
    if mirrored is not None:
        record["settings"]["inputs"][MIRRORED_SHEAR] = args.mirrored_shear.name
    if moduli is not None:
        record["settings"]["inputs"]["moduli"] = args.moduli.name
    csv_path = write_fit(record, args.out)
    values = {name: entry["value"] for name, entry in record["parameters"].items()}
    print(
        f"biaxial fit: {args.out} and {csv_path.name} ({record['n_realizations']} realizations): "
        f"2B = {_shown(2 * values['B'], 4)} N/m, 2G S0 = {_shown(2 * values['G'], 4)} N/m, "
        f"s_max = {_shown(values['s_max'], 3)}, A_max/2B = "
        f"{_shown(values['A_max_over_2B'], 3)}, beta_A = {_shown(values['beta_A'], 3)}"
        + (_linear_response_text(record) if moduli is not None else "")
    )
    if record["n_realizations"] < MIN_REALIZATIONS:
        print(f"biaxial fit: warning: {record['n_realizations']} realization: the values have no "
              "bootstrap interval and no spread (null); an interval needs two realizations at "
              "least", file=sys.stderr)
    for name, reason in unidentified(record).items():
        print(f"biaxial fit: warning: {unidentified_text(name, reason)}", file=sys.stderr)
