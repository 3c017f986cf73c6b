"""The layout of a netCDF file as netCDF4 sees it, for comparing two writers of one content."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import netCDF4
import numpy as np


def netcdf_layout(path: Path) -> dict[str, Any]:
    """Everything of a netCDF file but its ``history`` (a time stamp): the data model, the
    dimensions, every variable in file order (dtype, dimensions, storage, its attributes in
    order with their types, the bytes of its values) and the global attributes in order."""
    with netCDF4.Dataset(path) as nc:
        nc.set_auto_mask(False)
        variables = [(name, str(var.dtype), var.dimensions, var.chunking(), var.filters(),
                      [(key, repr(var.getncattr(key))) for key in var.ncattrs()],
                      np.asarray(var[...]).tobytes())
                     for name, var in nc.variables.items()]
        return {"data_model": nc.data_model,
                "dimensions": {name: len(dim) for name, dim in nc.dimensions.items()},
                "variables": variables,
                "attrs": [(key, repr(nc.getncattr(key))) for key in nc.ncattrs() if key != "history"]}
