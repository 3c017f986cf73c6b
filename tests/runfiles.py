"""Synthetic run files in the per-run file format (docs/formats.md), for tests that must not
depend on the DEM engine (values are random, layout and attributes are the contract's)."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from biaxial import params
from biaxial.files import write_netcdf

VARIABLES = {
    "Lx": "m", "Ly": "m", "eps_xx": "1", "eps_yy": "1", "sigma_xx": "N/m", "sigma_yy": "N/m",
    "sigma_xy": "N/m", "sigma_v": "N/m", "tau": "N/m", "C1111": "N/m", "C2222": "N/m",
    "C1122": "N/m", "C1212": "N/m", "C1112": "N/m", "C2212": "N/m", "B": "N/m", "G": "N/m",
    "A": "N/m", "anisotropy": "1", "n_contacts": "1", "coordination": "1",
    "kinetic_energy": "J", "elastic_energy": "J",
}
DRIVING = {"isotropic": ("eps_v", "gamma"), "shear": ("gamma", "eps_v")}


def make_run(seed: int, protocol: str, overrides: dict[str, Any] | None = None,
             n_samples: int = 11) -> xr.Dataset:
    """A run dataset with random data seeded by ``seed``."""
    rng = np.random.default_rng(seed)
    run_params = params.validate({"n_samples": n_samples, **(overrides or {})})
    driving, other = DRIVING[protocol]
    strain = np.linspace(0.0, run_params[f"{protocol}.strain"], n_samples)
    coords = {
        "time": ("sample", np.linspace(0.0, run_params[f"{protocol}.duration"], n_samples),
                 {"units": "s", "long_name": "time"}),
        driving: ("sample", strain, {"units": "1", "long_name": f"driving strain {driving}"}),
    }
    data = {name: ("sample", rng.normal(size=n_samples), {"units": unit, "long_name": name})
            for name, unit in VARIABLES.items()}
    data["n_contacts"] = ("sample", rng.integers(100, 200, n_samples), {"units": "1", "long_name": "contacts"})
    data[other] = ("sample", rng.normal(scale=1e-4, size=n_samples), {"units": "1", "long_name": other})
    attrs = dict(run_params)
    attrs.update(seed=seed, protocol=protocol, biaxial_version="0.1.0+test", numba_version="0.0",
                 n_steps=1000 + seed, wall_seconds=0.5 * seed, ns_per_particle_step=40.0 + seed,
                 peak_inertial_number=2e-4 * seed, max_kinetic_to_elastic=1e-3 * seed,
                 quasi_static_warning="not quasi-static: test" if seed >= 5 else "")
    return xr.Dataset(data, coords=coords, attrs=attrs)


def write_run(path: Path, seed: int, protocol: str, **kwargs: Any) -> Path:
    write_netcdf(make_run(seed, protocol, **kwargs), path, title=f"synthetic {protocol} run")
    return path


def write_moduli_run(path: Path, seed: int, overrides: dict[str, Any] | None = None) -> Path:
    """A moduli file (``biaxial moduli``'s layout, written by its own writer) with random
    values seeded by ``seed``."""
    from biaxial.dem.linear_response import VARIABLES as MODULI_VARIABLES
    from biaxial.dem.linear_response import write_moduli

    rng = np.random.default_rng(seed)
    result: dict[str, Any] = {name: float(rng.normal(1000.0, 100.0)) for name in MODULI_VARIABLES}
    result.update(n_contacts=int(rng.integers(200, 300)), n_rattlers=int(rng.integers(0, 10)),
                  minimiser_iterations=int(rng.integers(100, 1000)), newton_steps=2,
                  n_steps=100 + seed, wall_seconds=0.1 * seed, cpu_seconds=0.1 * seed)
    attrs = {"protocol": "moduli", **params.validate(overrides or {}), "seed": seed,
             "biaxial_version": "0.1.0+test", "numba_version": "0.0"}
    write_moduli(result, attrs, path, title=f"synthetic moduli run, seed {seed}")
    return path
