"""``biaxial figures``: the paper's Figs. 3-7 and Tables 1-2 for one study point."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("draw Figs. 3-7 (PNG and PDF, in OUTDIR/figures/) and write Tables 1-2 (Markdown and "
        "CSV, in OUTDIR/) from the ensembles, the fit and the predictions of one study point")
PREDICTION_VARIABLES = ("shear_sigma_v", "shear_tau", "shear_gamma")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from biaxial.commands.fit import add_ensemble_options

    add_ensemble_options(parser)
    parser.add_argument("--fit", metavar="FIT.json", type=Path, required=True,
                        help="fit record from biaxial fit")
    parser.add_argument("--predict", metavar="PREDICT.nc", type=Path, required=True,
                        help="predictions from biaxial predict")
    parser.add_argument("--outdir", metavar="DIR", type=Path, required=True,
                        help="study-point directory, e.g. results/points/<id>")
    parser.add_argument("--dpi", type=int, default=300, help="resolution of the PNG files")


def both_directions_text(record: dict) -> str:
    """', each sheared both ways' for a fit that pools both shear directions, else ''."""
    return ", each sheared both ways" if record["settings"].get("shear_directions") == 2 else ""


def main(args: argparse.Namespace) -> None:
    from biaxial.ensemble import load_ensemble
    from biaxial.files import open_netcdf
    from biaxial.fit.estimators import run_parameters
    from biaxial.fit.record import read_fit
    from biaxial.report.figures import draw_all
    from biaxial.report.tables import (
        TABLE1_COLUMNS,
        TABLE2_COLUMNS,
        missing_text,
        table1,
        table2,
        window_table,
        write_table,
    )

    ensembles = {"isotropic": load_ensemble(args.isotropic, "isotropic"),
                 "shear": load_ensemble(args.shear, "shear")}
    record = read_fit(args.fit)
    prediction = open_netcdf(args.predict, "prediction", required=PREDICTION_VARIABLES)
    paths = draw_all(ensembles, record, prediction, args.outdir / "figures", args.dpi)
    parameters = run_parameters(ensembles["isotropic"], ensembles["shear"])
    paths += write_table(TABLE1_COLUMNS, table1(parameters), args.outdir / "table1.md",
                         title="Table 1: simulation parameters")
    paths += write_table(TABLE2_COLUMNS, table2(record), args.outdir / "table2.md",
                         title=f"Table 2: model parameters (S0 = {record['S0']}; 95 % bootstrap "
                         f"intervals over {record['n_realizations']} realizations"
                         f"{both_directions_text(record)}; paper values by magnitude)",
                         appendix="\n".join(filter(None, (missing_text(record),
                                                           window_table(record)))))
    print(f"biaxial figures: {len(paths)} files in {args.outdir} (Figs. 3-7, Tables 1-2)")
