"""``biaxial paths``: the fitted model and its reductions on reversal, cyclic and biaxial paths."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("predict reversal, cyclic and biaxial ensembles with the model fitted on isotropic "
        "compression and monotonic shear (the full model with Phi = 1 and Phi = S, and its "
        "reductions A = 0 and S = 1, not refitted); writes paths_error, least_model and "
        "phi_verdict (.csv/.md) and the figures paths_<protocol> (.png/.pdf) into OUTDIR")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    from biaxial.fit.settings import FitSettings

    parser.add_argument("--fit", metavar="FIT.json", type=Path, required=True,
                        help="fit record from biaxial fit; if it leaves a model parameter "
                        "unidentified, the figures show the ensembles alone and the tables say why")
    parser.add_argument("--ensemble", metavar="ENSEMBLE.nc", type=Path, action="append",
                        required=True, dest="ensembles",
                        help="an ensemble of protocol reversal, cyclic or biaxial from biaxial "
                        "gather (repeatable, one per protocol)")
    parser.add_argument("--outdir", metavar="DIR", type=Path, required=True,
                        help="directory of the tables; the figures go to DIR/figures")
    fit_defaults = FitSettings()
    parser.add_argument("--n-bootstrap", type=int, default=fit_defaults.n_bootstrap,
                        help="resamples of the realizations for the Phi verdict's interval "
                        "(the fit's default)")
    parser.add_argument("--bootstrap-seed", type=int, default=fit_defaults.bootstrap_seed,
                        help="seed of the bootstrap resampling (the fit's default)")
    parser.add_argument("--substeps", type=int, default=8,
                        help="RK4 steps between two samples of the path")
    parser.add_argument("--dpi", type=int, default=300, help="resolution of the PNG files")


def main(args: argparse.Namespace) -> None:
    from biaxial.errors import InputFileError, ParameterError

    for option in ("n_bootstrap", "substeps", "dpi"):
        if getattr(args, option) < 1:
            raise ParameterError(f"--{option.replace('_', '-')} must be >= 1, "
                                 f"got {getattr(args, option)}")

    from biaxial.fit.record import read_fit
    from biaxial.model.paths import analyse_paths, load_path_ensemble
    from biaxial.model.predict import not_predicted
    from biaxial.report.paths import draw_paths, save_all, write_path_tables

    record = read_fit(args.fit)
    ensembles, sources = {}, {}
    for path in args.ensembles:
        ensemble = load_path_ensemble(path)
        protocol = ensemble.attrs["protocol"]
        if protocol in ensembles:
            raise InputFileError(f"ensemble files {str(sources[protocol])!r} and {str(path)!r} "
                                 f"hold the same protocol {protocol!r}")
        ensembles[protocol], sources[protocol] = ensemble, path
    analysis = analyse_paths(record, ensembles, args.substeps, args.n_bootstrap,
                             args.bootstrap_seed)
    figures = draw_paths(ensembles, analysis.predictions)
    fitted = ("model fitted on isotropic compression and monotonic pure shear "
              f"({args.fit.name}); the reductions switch terms off and are not refitted")
    if analysis.missing:
        fitted = f"no prediction: {not_predicted(analysis.missing)}"
    paths = write_path_tables(analysis, fitted, args.bootstrap_seed, args.outdir)
    paths += save_all(figures, args.outdir / "figures", args.dpi)
    if analysis.missing:
        import sys

        print(f"biaxial paths: {len(paths)} files in {args.outdir}: no prediction")
        print(f"biaxial paths: warning: not predicted: {not_predicted(analysis.missing)}", file=sys.stderr)
        return
    summary = "; ".join(
        f"{row['path']}: least model {row['least_model'] or 'none'}, "
        + next(v["verdict"] for v in analysis.verdicts
               if v["path"] == row["path"] and v["quantity"] == "all")
        for row in analysis.least)
    print(f"biaxial paths: {len(paths)} files in {args.outdir}; {summary}")
