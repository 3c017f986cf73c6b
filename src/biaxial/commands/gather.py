"""``biaxial gather``: stack the runs of one study point and protocol into an ensemble file."""

from __future__ import annotations

import argparse
from pathlib import Path

from biaxial.commands import add_out_option

HELP = "stack run files (one per seed, same point and protocol) into an ensemble netCDF"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out_option(parser, "ensemble netCDF to write (atomically)")
    parser.add_argument("runs", metavar="RUN.nc", nargs="+", type=Path, help="per-run netCDF files")
    parser.add_argument("--config", metavar="FILE", default=None,
                        help="the point's parameters (a YAML file as for --config of 'biaxial "
                        "run'): every run must have been made with them")
    parser.add_argument("--max-failed-fraction", type=float, default=None, metavar="F",
                        help="largest fraction of the files that may be failure records "
                        "(the failed seeds are named in the ensemble); default "
                        "biaxial.failures.MAX_FAILED_FRACTION")


def main(args: argparse.Namespace) -> None:
    from biaxial import ensemble, params
    from biaxial.errors import ParameterError
    from biaxial.failures import MAX_FAILED_FRACTION

    fraction = MAX_FAILED_FRACTION if args.max_failed_fraction is None else args.max_failed_fraction
    if not 0.0 <= fraction <= 1.0:
        raise ParameterError(f"--max-failed-fraction must be in [0, 1], got {fraction:g}")
    expected = params.load(args.config, []) if args.config is not None else None
    result = ensemble.gather(args.runs, args.out, expected, fraction)
    missing = result.attrs["missing_seeds"]
    samples = f"{result.sizes['sample']} samples, " if "sample" in result.sizes else ""
    print(
        f"gathered {result.attrs['n_realizations']} {result.attrs['protocol']} runs "
        f"({samples}{len(args.runs)} files) into {args.out}"
        + (f"; failed seeds left out: {', '.join(map(str, missing))}" if len(missing) else "")
    )
