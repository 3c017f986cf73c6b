"""``biaxial tables``: one table of the fitted parameters over the points of a sweep, and a
workflow study's sweep table and index."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("combine the fit records of several study points into one table (the run parameters "
        "that differ between points, then each fitted value with its 95 percent interval); "
        "writes OUT (Markdown) and the CSV beside it; with --study, a workflow study's table "
        "(points by name) and its index.md")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from biaxial.commands import add_out_option

    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--fits", metavar="FIT.json", type=Path, nargs="+",
                        help="fit records; each point is named by its directory")
    source.add_argument("--study", metavar="STUDY.yaml", type=Path,
                        help="a workflow study's record (results/studies/<study>/study.yaml): "
                        "its points by name, their fit records and parameters from --results")
    parser.add_argument("--results", metavar="DIR", type=Path, default=Path("results"),
                        help="with --study: the workflow's results folder")
    parser.add_argument("--index", metavar="INDEX.md", type=Path, default=None,
                        help="with --study: also write the study's index (points, ids, seed "
                        "set, varied parameters, Table 2 values)")
    add_out_option(parser, "sweep table (Markdown); the .csv is written beside it")


def main(args: argparse.Namespace) -> None:
    from biaxial.fit.record import read_fit
    from biaxial.report.tables import sweep_markdown, sweep_table, write_table

    if args.study is not None:
        write_study(args)
        return
    points = [(path.resolve().parent.name, read_fit(path)) for path in args.fits]
    columns, rows = sweep_table(points)
    write_table(columns, rows, args.out, body=sweep_markdown(columns, rows))
    varied = columns[1:columns.index("n_realizations")]  # between 'point' and the fits
    print(f"biaxial tables: {args.out} and {args.out.with_suffix('.csv').name}: "
          f"{len(rows)} points, varied: {', '.join(varied) or 'nothing'}")


def write_study(args: argparse.Namespace) -> None:
    """The sweep table (Markdown, CSV beside it) and, with --index, index.md of --study."""
    from biaxial.errors import ParameterError
    from biaxial.files import read_yaml_mapping
    from biaxial.report.studies import study_entries, write_study_tables

    if args.index is None:
        raise ParameterError("--study needs --index (the study's index.md)")
    record = read_yaml_mapping(args.study, "study record", ("study", "seed_set", "points"))
    entries, fits = study_entries(record, args.results)
    write_study_tables(record["study"], entries, fits, args.out, args.out.with_suffix(".csv"),
                       args.index)
    print(f"biaxial tables: study {record['study']}: {args.out}, "
          f"{args.out.with_suffix('.csv').name} and {args.index}: {len(fits)} points")
