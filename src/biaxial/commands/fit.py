"""``biaxial fit``: model parameters with bootstrap intervals from two ensembles."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("fit B, G, s_max, A0, A_max, beta_A (95 percent bootstrap intervals) to an isotropic and a "
        "shear ensemble; writes fit.json and fit.csv beside it")


def add_ensemble_options(parser: argparse.ArgumentParser) -> None:
    """``--isotropic`` and ``--shear`` ensemble files (shared with predict and figures)."""
    parser.add_argument("--isotropic", metavar="ENS_ISO.nc", type=Path, required=True,
                        help="isotropic-compression ensemble (from biaxial gather)")
    parser.add_argument("--shear", metavar="ENS_SHEAR.nc", type=Path, required=True,
                        help="pure-shear ensemble (from biaxial gather)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from biaxial.commands import add_out_option

    add_ensemble_options(parser)
    add_out_option(parser, "fit record (JSON); the CSV is written beside it with suffix .csv")
    defaults = _defaults()
    parser.add_argument("--bulk-window", nargs=2, type=float, metavar=("LOW", "HIGH"),
                        default=list(defaults.bulk_window),
                        help="eps_v range of the 2B line, as fractions of the final eps_v")
    parser.add_argument("--shear-window", type=float, default=defaults.shear_window,
                        help="|gamma| <= this for the initial slope 2G S0")
    parser.add_argument("--shear-slope-degree", type=int, choices=(1, 2),
                        default=defaults.shear_slope_degree,
                        help="polynomial degree fitted to tau(gamma) in the shear window")
    parser.add_argument("--plateau-fraction", type=float, default=defaults.plateau_fraction,
                        help="length of the s_max range, as a fraction of max |gamma|")
    parser.add_argument("--plateau-end", type=float, default=defaults.plateau_end,
                        help="end of the s_max range, as a fraction of max |gamma| (before the "
                        "ramp comes to rest)")
    parser.add_argument("--anisotropy-end", type=float, default=defaults.anisotropy_end,
                        help="end of the eq. 21 fit range, as a fraction of max |gamma|")
    parser.add_argument("--plateau-tolerance", type=float, default=defaults.plateau_tolerance,
                        help="largest change of tau/sigma_v over the plateau range, relative to "
                        "its level")
    parser.add_argument("--n-bootstrap", type=int, default=defaults.n_bootstrap,
                        help="bootstrap resamples of the realizations")
    parser.add_argument("--bootstrap-seed", type=int, default=defaults.bootstrap_seed,
                        help="seed of the bootstrap random generator")


def _defaults():
    from biaxial.fit_settings import FitSettings

    return FitSettings()


def main(args: argparse.Namespace) -> None:
    from biaxial.errors import ParameterError
    from biaxial.fit import fit_ensembles
    from biaxial.fit_settings import FitSettings
    from biaxial.fitfile import write_fit
    from biaxial.inputs import load_ensemble

    if args.n_bootstrap < 1:
        raise ParameterError(f"--n-bootstrap must be >= 1, got {args.n_bootstrap}")
    low, high = args.bulk_window
    if not 0.0 <= low < high <= 1.0:
        raise ParameterError(f"--bulk-window needs 0 <= LOW < HIGH <= 1, got {low} {high}")
    if not 0.0 < args.plateau_fraction <= args.plateau_end <= 1.0:
        raise ParameterError("--plateau-fraction and --plateau-end need 0 < FRACTION <= END <= 1")
    if not 0.0 < args.anisotropy_end <= 1.0:
        raise ParameterError(f"--anisotropy-end must be in (0, 1], got {args.anisotropy_end}")
    if args.shear_window <= 0.0:
        raise ParameterError(f"--shear-window must be positive, got {args.shear_window}")
    settings = FitSettings(
        bulk_window=(low, high), shear_window=args.shear_window,
        shear_slope_degree=args.shear_slope_degree, plateau_fraction=args.plateau_fraction,
        plateau_end=args.plateau_end, anisotropy_end=args.anisotropy_end, plateau_tolerance=args.plateau_tolerance, n_bootstrap=args.n_bootstrap,
        bootstrap_seed=args.bootstrap_seed,
    )
    isotropic = load_ensemble(args.isotropic, "isotropic")
    shear = load_ensemble(args.shear, "shear")
    record = fit_ensembles(isotropic, shear, settings)
    record["settings"]["inputs"] = {"isotropic": args.isotropic.name, "shear": args.shear.name}
    csv_path = write_fit(record, args.out)
    values = record["parameters"]
    print(
        f"biaxial fit: {args.out} and {csv_path.name} ({record['n_realizations']} realizations): "
        f"2B = {2 * values['B']['value']:.4g} N/m, 2G S0 = {2 * values['G']['value']:.4g} N/m, "
        f"s_max = {values['s_max']['value']:.3g}, A_max/2B = "
        f"{values['A_max_over_2B']['value']:.3g}, beta_A = {values['beta_A']['value']:.3g}"
    )
