"""``biaxial tables``: one table of the fitted parameters over the points of a sweep."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("combine the fit records of several study points into one table (the run parameters "
        "that differ between points, then each fitted value with its 95 percent interval); "
        "writes OUT (Markdown) and the CSV beside it")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from biaxial.commands import add_out_option

    parser.add_argument("--fits", metavar="FIT.json", type=Path, nargs="+", required=True,
                        help="fit records; each point is named by its directory")
    add_out_option(parser, "sweep table (Markdown); the .csv is written beside it")


def main(args: argparse.Namespace) -> None:
    from biaxial.fit.record import read_fit
    from biaxial.report.tables import sweep_markdown, sweep_table, write_table

    points = [(path.resolve().parent.name, read_fit(path)) for path in args.fits]
    columns, rows = sweep_table(points)
    write_table(columns, rows, args.out, body=sweep_markdown(columns, rows))
    varied = columns[1:columns.index("n_realizations")]  # between 'point' and the fits
    print(f"biaxial tables: {args.out} and {args.out.with_suffix('.csv').name}: "
          f"{len(rows)} points, varied: {', '.join(varied) or 'nothing'}")
