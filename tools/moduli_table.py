"""The table of docs/linear-response.md from `biaxial moduli` files: 2B and 2G (relaxed and
affine) and A/2B over the packings (mean, standard error of the mean, 95 % percentile
bootstrap interval of the mean), and the CPU time per packing (median).

    python tools/moduli_table.py moduli/*.nc
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import scipy.stats

from biaxial.files import open_netcdf

ROWS = (("2B", "B", 2.0, "N/m"), ("2G", "G", 2.0, "N/m"), ("2B affine", "B_affine", 2.0, "N/m"),
        ("2G affine", "G_affine", 2.0, "N/m"), ("A/2B", "anisotropy", 1.0, "1"))


def table(paths: list[Path], n_resamples: int = 10000, seed: int = 0) -> str:
    """The Markdown table of the files ``paths``."""
    files = [open_netcdf(path, "moduli") for path in paths]
    lines = [f"| quantity ({len(files)} packings) | mean | sem | 95 % bootstrap interval | unit |",
             "|---|---|---|---|---|"]
    for label, name, factor, unit in ROWS:
        values = np.array([factor * float(f[name]) for f in files])
        interval = scipy.stats.bootstrap((values,), np.mean, confidence_level=0.95, method="percentile",
                                         n_resamples=n_resamples, random_state=seed).confidence_interval
        digits = ".4g" if unit == "1" else ".0f"
        lines.append(f"| {label} | {values.mean():{digits}} | {scipy.stats.sem(values):{digits}} | "
                     f"{interval.low:{digits}} – {interval.high:{digits}} | {unit} |")
    cpu = np.array([float(f.attrs["cpu_seconds"]) for f in files])
    lines.append(f"| CPU per packing (median, min – max) | {np.median(cpu):.2f} | | "
                 f"{cpu.min():.2f} – {cpu.max():.2f} | s |")
    return "\n".join(lines)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("files", nargs="+", type=Path, help="moduli netCDF files")
    print(table(parser.parse_args().files))


if __name__ == "__main__":
    main()
