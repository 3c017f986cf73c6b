"""Reading and checking the ensemble files the analysis starts from (written by ``gather``).

An ensemble holds per-realization curves on dimensions (``realization``, ``sample``), the
driving strain as a coordinate on ``sample`` (``eps_v`` for protocol isotropic, ``gamma`` for
shear), SI units, compression positive, and every run parameter as a global attribute.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from biaxial.dem.box import DRIVING_STRAIN
from biaxial.errors import InputFileError
from biaxial.files import open_netcdf

CURVES = ("eps_v", "gamma", "sigma_v", "tau", "A", "anisotropy")


def load_ensemble(path: str | Path, protocol: str) -> Any:
    """Open an ensemble file of ``protocol`` and check everything the analysis reads.

    Raises :class:`InputFileError` with one line naming the file and the variable at fault.
    """
    what = f"{protocol} ensemble"
    dataset = open_netcdf(path, what, required=(*CURVES, "p0", "protocol"))
    name = repr(str(path))
    if dataset.attrs["protocol"] != protocol:
        raise InputFileError(
            f"{what} file {name} holds protocol {dataset.attrs['protocol']!r}, not {protocol!r}"
        )
    driving = DRIVING_STRAIN[protocol]
    if driving not in dataset.coords or dataset[driving].dims != ("sample",):
        raise InputFileError(f"{what} file {name}: {driving!r} must be a coordinate on 'sample'")
    for variable in CURVES:
        if variable == driving:
            continue
        if dataset[variable].dims != ("realization", "sample"):
            raise InputFileError(
                f"{what} file {name}: variable {variable!r} has dimensions "
                f"{dataset[variable].dims}, expected ('realization', 'sample')"
            )
    for variable in CURVES:
        if not np.all(np.isfinite(dataset[variable].values)):
            raise InputFileError(f"{what} file {name}: variable {variable!r} has non-finite values")
    if dataset.sizes["sample"] < 2 or dataset.sizes["realization"] < 1:
        raise InputFileError(f"{what} file {name} needs >= 1 realization and >= 2 samples")
    if "seed" not in dataset.coords:
        raise InputFileError(f"{what} file {name} lacks the coordinate 'seed' on 'realization'")
    return dataset


def strain_path(dataset: Any) -> tuple[np.ndarray, np.ndarray]:
    """Ensemble-mean (eps_v, gamma) on the sample grid; the driving strain is the coordinate."""

    def mean(variable: str) -> np.ndarray:
        values = dataset[variable]
        return values.values if values.dims == ("sample",) else values.mean("realization").values

    return mean("eps_v"), mean("gamma")
