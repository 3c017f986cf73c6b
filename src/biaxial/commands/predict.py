"""``biaxial predict``: the fitted model along the DEM strain paths, and its error table."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("run the model with the fitted parameters along the ensemble-mean strain paths of both "
        "protocols (Phi = 1 and Phi = S); writes the predictions (netCDF) and an error table "
        "<stem>_errors.csv/.md beside them. If the fit left a model parameter unidentified, "
        "the files say so (NaN predictions) and a warning names it (exit 0)")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from biaxial.commands import add_out_option
    from biaxial.commands.fit import add_ensemble_options

    parser.add_argument("--fit", metavar="FIT.json", type=Path, required=True,
                        help="fit record from biaxial fit")
    add_ensemble_options(parser)
    add_out_option(parser, "predictions (netCDF)")
    parser.add_argument("--substeps", type=int, default=8,
                        help="RK4 steps between two samples of the strain path")


def main(args: argparse.Namespace) -> None:
    from biaxial import __version__
    from biaxial.ensemble import load_ensemble
    from biaxial.errors import ParameterError
    from biaxial.files import git_commit, write_netcdf
    from biaxial.fit.record import read_fit
    from biaxial.model.predict import ERROR_COLUMNS, error_table, predict
    from biaxial.report.tables import write_table

    if args.substeps < 1:
        raise ParameterError(f"--substeps must be >= 1, got {args.substeps}")
    record = read_fit(args.fit)
    ensembles = {"isotropic": load_ensemble(args.isotropic, "isotropic"),
                 "shear": load_ensemble(args.shear, "shear")}
    prediction = predict(record, ensembles, args.substeps)
    prediction.attrs.update(biaxial_version=f"{__version__}+{git_commit()}", fit_file=args.fit.name,
                            isotropic_file=args.isotropic.name, shear_file=args.shear.name)
    rows = error_table(prediction, ensembles)
    write_netcdf(prediction, args.out, title="biaxial model prediction along the ensemble-mean "
                 "strain paths (Magnanimo-Luding model, fitted parameters)")
    errors_md = args.out.with_name(f"{args.out.stem}_errors.md")
    write_table(ERROR_COLUMNS, rows, errors_md,
                title="RMS deviation of the model from the DEM ensemble mean (N/m), relative "
                "to the RMS ensemble std and to p0")
    if "missing_parameters" in prediction.attrs:
        import sys

        print(f"biaxial predict: {args.out}, {errors_md.stem}.csv/.md: no prediction")
        print(f"biaxial predict: warning: not predicted: "
              f"{prediction.attrs['shear_not_predicted']}", file=sys.stderr)
        return
    worst = max((row for row in rows if row["phi"] == "1"), key=lambda row: row["rms_over_p0"])
    print(f"biaxial predict: {args.out}, {errors_md.stem}.csv/.md; largest RMS deviation "
          f"(Phi = 1): {worst['quantity']} {worst['protocol']} "
          f"{worst['rms_deviation']:.3g} N/m = {worst['rms_over_p0']:.3g} p0")
