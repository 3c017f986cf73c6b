"""Each study of a config against its first (the reference): the tables of docs/quasistatic.md
("The step convergence over the long window", config/step-convergence.yaml; "The finite-size
effect in the quasi-static limit", config/finite-size.yaml). Each study's Table 2 quantities
(ensemble means, fitted with the config's fit options) against the reference's, with 95 %
bootstrap intervals: paired (the seeds both hold, resampled jointly) where the two share their
packings, unpaired (each resampled on its own) with ``--unpaired``; u is the upper end of the
interval of |deviation| (as in the accuracy report). Then, for each study, the realizations
of its own that meet each target of Table 2 with u as its systematic error and its own
statistical constant c (relative spread x sqrt(realizations x N)), as the accuracy report's
cheapest-setting table counts them.

    snakemake --cores 2 --configfile config/step-convergence.yaml
    python tools/compare_studies.py --configfile config/step-convergence.yaml
    python tools/compare_studies.py --configfile config/finite-size.yaml --unpaired
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from biaxial.accuracy.analysis import (
    Ensembles,
    deviation,
    interval_upper,
    realizations_needed,
    relative_spread,
)
from biaxial.accuracy.plan import DEFAULT_TARGETS, QUANTITIES, QUANTITY_LABELS
from biaxial.files import open_netcdf, read_yaml_mapping
from biaxial.fit.estimators import FitSettings


def study_ensembles(results: Path, study: str) -> tuple[Ensembles, int]:
    """The isotropic and shear realizations of the base point of ``study``, and its N."""
    point = results / "studies" / study / "base"
    ensembles = Ensembles(*(open_netcdf(point / f"ensemble_{protocol}.nc",
                                        f"{study}'s {protocol} ensemble")
                            for protocol in ("isotropic", "shear")), study)
    values = read_yaml_mapping(point.resolve().parent / "params.yaml", f"{study}'s parameters")
    return ensembles, int(values["n_particles"])


def tables(results: Path, studies: list[str], reference: str, settings: FitSettings,
           n_bootstrap: int, paired: bool) -> str:
    """The Markdown tables: one row per study against ``reference``, then the realizations
    each study needs per target."""
    against, _ = study_ensembles(results, reference)
    resamples: dict = {}  # each ensemble's bootstrap, drawn once (the reference's for every row)
    header = " | ".join(QUANTITY_LABELS[q] for q in QUANTITIES)
    lines = [f"| against {reference} | seeds | {header} |", "|---|---|" + "---|" * len(QUANTITIES)]
    needed = [f"| realizations to the target (u, c) | {header} |", "|---|" + "---|" * len(QUANTITIES),
              "| target | " + " | ".join(f"{100 * DEFAULT_TARGETS[q]:g} %" for q in QUANTITIES) + " |"]
    for study in studies:
        ensembles, n_particles = study_ensembles(results, study)
        d = deviation(ensembles, against, settings, n_bootstrap, seed=1, paired=paired,
                      cache=resamples)
        spread = relative_spread(ensembles, settings, n_bootstrap, 1, cache=resamples)
        cells, counts = [], []
        for q in QUANTITIES:
            delta, low, high = d.deviation[q]
            upper = interval_upper(low, high)
            cells.append(f"{100 * delta:+.1f} % [{100 * low:+.1f}, {100 * high:+.1f}], "
                         f"u = {100 * upper:.1f} %")
            c = spread[q] * (ensembles.n_realizations * n_particles) ** 0.5
            n = realizations_needed(upper, DEFAULT_TARGETS[q], c, n_particles)
            counts.append(f"{'none' if math.isnan(n) else f'{n:.0f}'} ({100 * upper:.1f} %, {c:.2f})")
        seeds = d.n_seeds if d.paired else ensembles.n_realizations
        lines.append(f"| {study} | {seeds} | " + " | ".join(cells) + " |")
        needed.append(f"| {study} | " + " | ".join(counts) + " |")
    values = against.fit(settings)
    lines.append(f"| {reference} (values) | | " + " | ".join(f"{values[q]:.4g}" for q in QUANTITIES) + " |")
    return "\n".join(lines) + "\n\n" + "\n".join(needed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--configfile", type=Path, default=Path("config/step-convergence.yaml"))
    parser.add_argument("--results", type=Path, default=Path("results"))
    parser.add_argument("--n-bootstrap", type=int, default=1000)
    parser.add_argument("--unpaired", action="store_true",
                        help="resample each study on its own (studies on other packings)")
    args = parser.parse_args()
    config = read_yaml_mapping(args.configfile, "config")
    studies = list(config["studies"])
    settings = FitSettings.from_options(config.get("fit") or {})
    print(tables(args.results, studies[1:], studies[0], settings, args.n_bootstrap,
                 not args.unpaired))


if __name__ == "__main__":
    main()
