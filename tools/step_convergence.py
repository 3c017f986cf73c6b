"""The step-convergence table of docs/quasistatic.md from the studies of
config/step-convergence.yaml: each study's Table 2 quantities against a reference study on the
same packings (ensemble means over the seeds both hold, fitted with the config's fit options),
with 95 % bootstrap intervals over the seeds resampled jointly (paired), and u, the upper end
of the interval of |deviation| (as in the accuracy report); then, for each study, the
realizations of its own that meet each target of Table 2 with u as its systematic error and its
own statistical constant c (relative spread x sqrt(realizations x N)), as the accuracy
report's cheapest-setting table counts them.

    snakemake --cores 2 --configfile config/step-convergence.yaml
    python tools/step_convergence.py --configfile config/step-convergence.yaml
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from biaxial import params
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


def study_ensembles(results: Path, study: str) -> Ensembles:
    """The isotropic and shear realizations of the base point of ``study``."""
    point = results / "studies" / study / "base"
    return Ensembles(*(open_netcdf(point / f"ensemble_{protocol}.nc", f"{study}'s {protocol} ensemble")
                       for protocol in ("isotropic", "shear")), study)


def tables(results: Path, studies: list[str], reference: str, settings: FitSettings,
           n_bootstrap: int, n_particles: int) -> str:
    """The Markdown tables: one row per study against ``reference``, then the realizations
    each study needs per target."""
    against = study_ensembles(results, reference)
    resamples: dict = {}  # the reference's bootstrap, drawn once for every row
    header = " | ".join(QUANTITY_LABELS[q] for q in QUANTITIES)
    lines = [f"| against {reference} | seeds | {header} |", "|---|---|" + "---|" * len(QUANTITIES)]
    needed = [f"| realizations to the target (u, c) | {header} |", "|---|" + "---|" * len(QUANTITIES),
              "| target | " + " | ".join(f"{100 * DEFAULT_TARGETS[q]:g} %" for q in QUANTITIES) + " |"]
    for study in studies:
        ensembles = study_ensembles(results, study)
        d = deviation(ensembles, against, settings, n_bootstrap, seed=1, cache=resamples)
        spread = relative_spread(ensembles, settings, n_bootstrap, 1)
        cells, counts = [], []
        for q in QUANTITIES:
            delta, low, high = d.deviation[q]
            upper = interval_upper(low, high)
            cells.append(f"{100 * delta:+.1f} % [{100 * low:+.1f}, {100 * high:+.1f}], "
                         f"u = {100 * upper:.1f} %")
            c = spread[q] * (ensembles.n_realizations * n_particles) ** 0.5
            n = realizations_needed(upper, DEFAULT_TARGETS[q], c, n_particles)
            counts.append(f"{'none' if math.isnan(n) else f'{n:.0f}'} ({100 * upper:.1f} %, {c:.2f})")
        lines.append(f"| {study} | {d.n_seeds} | " + " | ".join(cells) + " |")
        needed.append(f"| {study} | " + " | ".join(counts) + " |")
    values = against.fit(settings)
    lines.append(f"| {reference} (values) | | " + " | ".join(f"{values[q]:.4g}" for q in QUANTITIES) + " |")
    return "\n".join(lines) + "\n\n" + "\n".join(needed)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--configfile", type=Path, default=Path("config/step-convergence.yaml"))
    parser.add_argument("--results", type=Path, default=Path("results"))
    parser.add_argument("--n-bootstrap", type=int, default=1000)
    args = parser.parse_args()
    config = read_yaml_mapping(args.configfile, "config")
    studies = list(config["studies"])
    settings = FitSettings.from_options(config.get("fit") or {})
    n_particles = params.validate(params.flatten(config.get("parameters") or {}))["n_particles"]
    print(tables(args.results, studies[1:], studies[0], settings, args.n_bootstrap, n_particles))


if __name__ == "__main__":
    main()
