"""The step-convergence table of docs/quasistatic.md from the studies of
config/step-convergence.yaml: each study's Table 2 quantities against a reference study on the
same packings (ensemble means over the seeds both hold, fitted with the config's fit options),
with 95 % bootstrap intervals over the seeds resampled jointly (paired), and u, the upper end
of the interval of |deviation| (as in the accuracy report).

    snakemake --cores 2 --configfile config/step-convergence.yaml
    python tools/step_convergence.py --configfile config/step-convergence.yaml
"""

from __future__ import annotations

import argparse
from pathlib import Path

from biaxial.accuracy.analysis import Ensembles, deviation, interval_upper
from biaxial.accuracy.plan import QUANTITIES, QUANTITY_LABELS
from biaxial.files import open_netcdf, read_yaml_mapping
from biaxial.fit.estimators import FitSettings


def study_ensembles(results: Path, study: str) -> Ensembles:
    """The isotropic and shear realizations of the base point of ``study``."""
    point = results / "studies" / study / "base"
    return Ensembles(*(open_netcdf(point / f"ensemble_{protocol}.nc", f"{study}'s {protocol} ensemble")
                       for protocol in ("isotropic", "shear")), study)


def table(results: Path, studies: list[str], reference: str, settings: FitSettings,
          n_bootstrap: int) -> str:
    """The Markdown table: one row per study against ``reference``."""
    against = study_ensembles(results, reference)
    resamples: dict = {}  # the reference's bootstrap, drawn once for every row
    lines = [f"| against {reference} | seeds | " + " | ".join(QUANTITY_LABELS[q] for q in QUANTITIES) + " |",
             "|---|---|" + "---|" * len(QUANTITIES)]
    for study in studies:
        d = deviation(study_ensembles(results, study), against, settings, n_bootstrap, seed=1,
                      cache=resamples)
        cells = []
        for q in QUANTITIES:
            delta, low, high = d.deviation[q]
            cells.append(f"{100 * delta:+.1f} % [{100 * low:+.1f}, {100 * high:+.1f}], "
                         f"u = {100 * interval_upper(low, high):.1f} %")
        lines.append(f"| {study} | {d.n_seeds} | " + " | ".join(cells) + " |")
    values = against.fit(settings)
    lines.append(f"| {reference} (values) | | " + " | ".join(f"{values[q]:.4g}" for q in QUANTITIES) + " |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--configfile", type=Path, default=Path("config/step-convergence.yaml"))
    parser.add_argument("--results", type=Path, default=Path("results"))
    parser.add_argument("--n-bootstrap", type=int, default=1000)
    args = parser.parse_args()
    config = read_yaml_mapping(args.configfile, "config")
    studies = list(config["studies"])
    settings = FitSettings.from_options(config.get("fit") or {})
    print(table(args.results, studies[1:], studies[0], settings, args.n_bootstrap))


if __name__ == "__main__":
    main()
