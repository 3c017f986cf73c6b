"""``biaxial db``: build and query the experiment database (``results/experiments.sqlite``)."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = "build the experiment database from result files, or query it (runs, fits, sql)"

RUNS_SHOWN = ("study", "seed_set", "point_id", "protocol", "seed", "status", "loading",
              "n_particles", "n_steps", "wall_seconds", "ns_per_particle_step")
FITS_SHOWN = ("study", "seed_set", "point_id", "parameter", "value", "ci_low", "ci_high", "unit",
              "n_realizations", "method", "reason")
# SQLite's result codes of a database that cannot be written (a full disk, an I/O error, a
# read-only or unopenable file): `db build` reports them as an output failure (exit code 5).
WRITE_FAILURES = frozenset({"SQLITE_FULL", "SQLITE_IOERR", "SQLITE_IOERR_WRITE", "SQLITE_IOERR_FSYNC",
                            "SQLITE_IOERR_TRUNCATE", "SQLITE_IOERR_SHORT_READ", "SQLITE_READONLY",
                            "SQLITE_CANTOPEN"})
WRITE_FAILURE_MESSAGES = ("database or disk is full", "disk I/O error", "attempt to write a readonly",
                          "unable to open database file")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from biaxial.db import DEFAULT_PATH

    common = argparse.ArgumentParser(add_help=False)
    common.add_argument("--db", metavar="PATH", type=Path, default=DEFAULT_PATH,
                        help="database file (default: %(default)s)")
    common.add_argument("--csv", action="store_true", help="print CSV instead of an aligned table")
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")

    build = actions.add_parser("build", help="rebuild the database from the files (the workflow's database rule)")
    build.add_argument("--manifest", metavar="FILE", type=Path, required=True,
                       help="studies.yaml written by the workflow (protocols, seed sets, studies); "
                       "point directories are looked up under its directory's points/")
    build.add_argument("--out", metavar="PATH", type=Path, required=True, help="database to write")

    for name, what in (("runs", "one row per run"), ("fits", "one row per fitted model parameter")):
        sub = actions.add_parser(name, parents=[common], help=f"list {name}: {what}")
        sub.add_argument("--study", metavar="S", default=None, help="only this study")
        sub.add_argument("--where", metavar="KEY=VALUE", action="append", default=[],
                         help="only rows whose column or run parameter KEY equals VALUE, "
                         "e.g. --where protocol=shear --where k=5000 (repeatable)")
    sql = actions.add_parser("sql", parents=[common], help="run one SQL query that only reads (the "
                             "database opened read-only; writes, ATTACH, VACUUM, pragmas that set "
                             "a value and extensions are refused)")
    sql.add_argument("statement", metavar="SQL", help='e.g. "SELECT * FROM fits WHERE parameter = \'B\'"')


def format_table(names: list[str], rows: list[tuple], csv: bool = False) -> str:
    """Rows as an aligned text table (or CSV); floats with 6 significant digits."""
    def cell(value: object) -> str:
        if value is None:
            return ""
        if isinstance(value, float):
            return f"{value:.6g}"
        return str(value)

    cells = [[cell(v) for v in row] for row in rows]
    if csv:
        import csv as csv_module
        import io

        buffer = io.StringIO()
        writer = csv_module.writer(buffer, lineterminator="\n")
        writer.writerow(names)
        writer.writerows(cells)
        return buffer.getvalue().rstrip("\n")
    widths = [max([len(n)] + [len(r[i]) for r in cells]) for i, n in enumerate(names)]
    lines = ["  ".join(n.ljust(w) for n, w in zip(names, widths, strict=True)).rstrip()]
    lines += ["  ".join(c.ljust(w) for c, w in zip(r, widths, strict=True)).rstrip() for r in cells]
    return "\n".join(lines)


def main(args: argparse.Namespace) -> None:
    from biaxial import db

    if args.action == "build":
        import sqlite3

        from biaxial.errors import OutputFileError
        from biaxial.files import output_failure

        try:
            counts = db.build(args.manifest, args.out)
        except sqlite3.OperationalError as exc:  # SQLite's own write failures; the others are bugs
            if getattr(exc, "sqlite_errorname", None) not in WRITE_FAILURES \
                    and not str(exc).startswith(WRITE_FAILURE_MESSAGES):  # Python 3.10: no errorname
                raise
            raise OutputFileError(output_failure(args.out, exc)) from None
        summary = ", ".join(f"{n} {table}" for table, n in counts.items())
        print(f"built {args.out}: {summary}")
        return
    if args.action == "sql":
        names, rows = db.query(args.db, args.statement)
    else:
        table, shown, order = {
            "runs": ("runs", RUNS_SHOWN, "study, point_id, protocol, seed"),
            "fits": ("fits", FITS_SHOWN, "study, point_id, parameter"),
        }[args.action]
        columns = db.RUN_COLUMNS if table == "runs" else db.FIT_COLUMNS
        where, values = db.filters(args.study, args.where, columns)
        names, rows = db.query(
            args.db, f"SELECT {', '.join(shown)} FROM {table}{where} ORDER BY {order}", values)
    print(format_table(names, rows, csv=args.csv))
