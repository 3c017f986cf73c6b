"""What a packing's second shear is worth: each Table 2 quantity from the shear alone and from
both shear directions of the same packings.

    python tools/shear_directions.py SEED_SET_DIR [SEED_SET_DIR ...]

SEED_SET_DIR: ``results/points/<id>/<seed_set>/`` of a study whose fits pool both shear
directions (``fit: {shear_directions: 2}``), holding ``ensemble_isotropic.nc``,
``ensemble_shear.nc``, ``ensemble_mirrored_shear.nc`` and ``fit.json`` (whose fit options,
the study's, are used). Several directories are pooled as one ensemble of their packings (the
same point, other seeds). Prints a Markdown table, per quantity of the shear (2G S0, s_max,
A_max/2B, beta_A):

- the value [95 % bootstrap interval] from the shear alone and from both directions, over the
  packings that ran both;
- c of each, the relative standard deviation of the bootstrap estimates times sqrt(n N) (n
  packings of N discs), and the worth of a packing sheared both ways, (c_one / c_both)^2: how
  many packings sheared one way it replaces at the same interval;
- the correlation of the two directions' single-packing estimates, and the mean over the
  packings of the shear's estimate minus the mirror's, with its 95 % interval (zero within it
  where the preparation treats x and y alike).

Quantities the ramp does not identify (s_max and eq. 21 on a short ramp) are left out.
"""

from __future__ import annotations

import json
import math
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np
import xarray as xr

from biaxial.ensemble import load_ensemble
from biaxial.fit.estimators import (
    PARAMETERS,
    FitSettings,
    Realizations,
    bootstrap,
    estimate,
    matched_directions,
    per_realization,
)
from biaxial.fit.settings import option_names
from biaxial.vocabulary.protocols import MIRRORED_SHEAR

# the quantities of the shear ramp (2B comes from the isotropic ramp alone): label, factor
QUANTITIES = {"G": ("2G·S0", 2.0), "s_max": ("s_max", 1.0), "A_max_over_2B": ("A_max/2B", 1.0),
              "beta_A": ("beta_A", 1.0)}


def ensembles(directories: list[Path]) -> tuple[xr.Dataset, xr.Dataset, xr.Dataset, FitSettings]:
    """The three ensembles of the directories, concatenated over their realizations, and the
    fit options of the first one's fit.json."""
    loaded = {protocol: [load_ensemble(d / f"ensemble_{protocol}.nc", protocol) for d in directories]
              for protocol in ("isotropic", "shear", MIRRORED_SHEAR)}
    joined = {protocol: xr.concat(sets, dim="realization", data_vars="minimal", coords="minimal",
                                  compat="override", combine_attrs="override")
              if len(sets) > 1 else sets[0] for protocol, sets in loaded.items()}
    recorded = json.loads((directories[0] / "fit.json").read_text())["settings"]
    options = {name: recorded[name] for name in option_names() if name in recorded}
    options["bulk_window"] = tuple(recorded["bulk_window_fraction"])
    settings = FitSettings(**options)
    return joined["isotropic"], joined["shear"], joined[MIRRORED_SHEAR], settings


def interval(values: np.ndarray) -> tuple[float, float]:
    finite = values[np.isfinite(values)]
    return tuple(np.percentile(finite, [2.5, 97.5])) if finite.size else (math.nan, math.nan)


def main(arguments: list[str]) -> None:
    if not arguments:
        sys.exit(__doc__)
    isotropic, shear, mirrored, settings = ensembles([Path(a) for a in arguments])
    shear, mirrored, _ = matched_directions(shear, mirrored)  # the packings that ran both
    one = Realizations(isotropic, shear)
    image = Realizations(isotropic, mirrored)
    both = Realizations(isotropic, shear, mirrored)
    n, discs = both.n_shear, int(shear.attrs["n_particles"])
    alone = replace(settings, shear_directions=1)
    pooled = replace(settings, shear_directions=2)
    fits = {"one": (estimate(one.everything(), alone, strict=False), bootstrap(one, alone)),
            "both": (estimate(both.everything(), pooled, strict=False), bootstrap(both, pooled))}
    singles = per_realization(one, alone), per_realization(image, alone)
    print(f"{n} packings of {discs} discs, each sheared both ways; {settings.n_bootstrap} "
          "bootstrap resamples of the packings\n")
    print("| quantity | shear alone | c | both directions | c | worth of a packing | "
          "correlation of the two | shear minus mirror |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- |")
    for name, (label, factor) in QUANTITIES.items():
        if not math.isfinite(fits["both"][0][name]):
            continue  # unidentified by this ramp (a short one: s_max and eq. 21)
        column = PARAMETERS.index(name)
        cells, cs = [], []
        for key in ("one", "both"):
            best, resampled = fits[key]
            values = resampled[:, column]
            low, high = interval(values)
            c = np.nanstd(values) / abs(best[name]) * math.sqrt(n * discs)
            cells.append(f"{factor * best[name]:.4g} [{factor * low:.4g}, {factor * high:.4g}] "
                         f"| {c:.2f}")
            cs.append(c)
        plus, minus = singles[0][:, column], singles[1][:, column]
        finite = np.isfinite(plus) & np.isfinite(minus)
        difference = factor * (plus[finite] - minus[finite])
        half = 1.96 * difference.std(ddof=1) / math.sqrt(finite.sum()) if finite.sum() > 1 else math.nan
        rho = np.corrcoef(plus[finite], minus[finite])[0, 1] if finite.sum() > 2 else math.nan
        print(f"| {label} | {cells[0]} | {cells[1]} | {(cs[0] / cs[1]) ** 2:.2f} | {rho:.2f} | "
              f"{difference.mean():+.3g} ± {half:.2g} |")


if __name__ == "__main__":
    main(sys.argv[1:])
