"""``biaxial gather``: stack the runs of one study point and protocol into an ensemble file."""

from __future__ import annotations

import argparse
from pathlib import Path

from biaxial.commands import add_out_option

HELP = "stack run files (one per seed, same point and protocol) into an ensemble netCDF"


def add_arguments(parser: argparse.ArgumentParser) -> None:
    add_out_option(parser, "ensemble netCDF to write (atomically)")
    parser.add_argument("runs", metavar="RUN.nc", nargs="+", type=Path, help="per-run netCDF files")


def main(args: argparse.Namespace) -> None:
    from biaxial import ensemble

    result = ensemble.gather(args.runs, args.out)
    print(
        f"gathered {result.attrs['n_realizations']} {result.attrs['protocol']} runs "
        f"({result.sizes['sample']} samples, {len(args.runs)} files) into {args.out}"
    )
