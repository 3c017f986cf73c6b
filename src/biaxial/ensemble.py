"""Ensembles: stacking the runs of one study point and protocol over their random seeds.

The ensemble file holds every data variable of the runs with dimensions
(``realization``, ``sample``), coordinate ``seed`` on ``realization`` (sorted), the runs'
``sample`` coordinates (``time``, the driving strain, and ``segment`` for the paths beyond
the fitted protocols), and for every data variable ``<var>_mean`` and ``<var>_std`` over
realizations. The files of the ``moduli`` protocol (``biaxial moduli``) hold scalars and no
``sample`` dimension: their ensemble has each variable on (``realization``,) and its
``_mean`` and ``_std`` as scalars. Samples are stacked by index, so a non-monotonic driving strain (gamma of the
reversal and cyclic paths) stacks as any other when the runs' coordinates agree.

Statistics: the mean is the plain arithmetic mean; the standard deviation is the sample
standard deviation (``ddof=1``), the unbiased estimator of the variance between realizations.
With a single realization it is NaN (undefined), not 0. NaN values are not skipped: a NaN in
any realization makes that sample's mean and std NaN, so missing data cannot pass unseen.

Per-run attributes that differ between seeds become coordinates on ``realization``, not data
variables: the cost (``n_steps``, ``wall_seconds``, ``ns_per_particle_step``, and
``n_force_evaluations`` of the quasi-static loading) and the quasi-static diagnostics
(``peak_inertial_number``, ``max_kinetic_to_elastic``, ``median_kinetic_to_elastic``, and
``quasi_static_warning``, a string, empty for a quasi-static run), and a stress-holding path's
``max_held_stress_error``. Each one is carried when every run has it.

Failed realizations: a run file that is a failure record (``biaxial.failures``) is left out of
the stack and named in the attributes ``missing_seeds`` and ``missing_causes``; more failures
than ``max_failed_fraction`` of the files (or no run that succeeded) is an error naming the
seeds. Given the point's parameters, every run must have been made with them.

Reading: :func:`load_ensemble` opens an ensemble file for the analysis and checks everything
the fit, the figures and the predictions read (one line naming the file and the variable at
fault); :func:`strain_path` is its ensemble-mean strain path; :func:`load_moduli` opens a
moduli ensemble for the fit's linear-response entries.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from biaxial import params
from biaxial.errors import InputFileError
from biaxial.failures import (
    MAX_FAILED_FRACTION,
    check_failed_fraction,
    missing_seeds_attrs,
    record_of_attrs,
)
from biaxial.files import open_netcdf
from biaxial.params.points import MODULI
from biaxial.vocabulary.protocols import RUN_DRIVING_STRAIN

PER_RUN_ATTRS = ("n_steps", "wall_seconds", "ns_per_particle_step", "n_force_evaluations",
                 "peak_inertial_number", "max_kinetic_to_elastic", "median_kinetic_to_elastic",
                 "quasi_static_warning", "max_held_stress_error")
# Sample coordinates of two runs agree if they differ by float rounding only (they are the
# same prescribed ramp, recomputed from each run's own box lengths).
COORD_RTOL = 1e-9
COORD_ATOL = 1e-12


def _check_run(run: Any, path: Path) -> Any:
    """``run`` (the open file ``path``) if it is a run of a known protocol with its samples."""
    protocol = run.attrs["protocol"]
    if protocol == MODULI:
        if "sample" in run.dims or any(run[name].dims for name in run.data_vars):
            raise InputFileError(f"run file {str(path)!r} of protocol {MODULI!r} holds variables "
                                 "with dimensions; expected scalars only")
        return run
    if protocol not in RUN_DRIVING_STRAIN:
        raise InputFileError(f"run file {str(path)!r}: unknown protocol {protocol!r}")
    if "sample" not in run.dims or RUN_DRIVING_STRAIN[protocol] not in run.coords:
        raise InputFileError(
            f"run file {str(path)!r} lacks the 'sample' dimension or its "
            f"'{RUN_DRIVING_STRAIN[protocol]}' coordinate"
        )
    return run


def _run_parameters(run: Any, path: Path) -> dict[str, Any]:
    """The run's parameters; a file written before the path protocols existed lacks their
    settings and ran at their defaults."""
    from biaxial.files import file_parameters
    from biaxial.params.points import PATH_PREFIXES

    recorded = file_parameters(run.attrs)
    missing = [key for key in params.defaults() if key not in recorded]
    lacking = [key for key in missing if not key.startswith(PATH_PREFIXES)]
    if lacking:
        raise InputFileError(f"run file {str(path)!r} lacks parameter attribute {lacking[0]!r}")
    return {**{key: params.defaults()[key] for key in missing}, **recorded}


def _check_expected(reference: dict[str, Any], expected: dict[str, Any], path: Path) -> None:
    """The runs' parameters are the point's: every key of ``expected`` has its value."""
    for key, value in expected.items():
        if key in reference and not np.array_equal(reference[key], value):
            raise InputFileError(
                f"run file {str(path)!r} has parameter {key!r} = {reference[key]!r}, but the "
                f"point's parameters have {value!r} (a run of another point?)"
            )


def _check_consistent(runs: Sequence[Any], paths: Sequence[Path],
                      expected: dict[str, Any] | None = None) -> None:
    """All runs share protocol, parameters (those of ``expected`` when given), variables and
    sample coordinates, seeds differ."""
    first, first_path = runs[0], paths[0]
    reference = _run_parameters(first, first_path)
    if expected is not None:
        _check_expected(reference, expected, first_path)
    seen: dict[int, Path] = {}
    for run, path in zip(runs, paths, strict=True):
        seed = int(run.attrs["seed"])
        if seed in seen:
            raise InputFileError(f"run files {str(seen[seed])!r} and {str(path)!r} have the same seed {seed}")
        seen[seed] = path
        if run.attrs["protocol"] != first.attrs["protocol"]:
            raise InputFileError(
                f"run file {str(path)!r} has protocol {run.attrs['protocol']!r}, "
                f"but {str(first_path)!r} has {first.attrs['protocol']!r}"
            )
        for key, value in _run_parameters(run, path).items():
            if not np.array_equal(value, reference[key]):
                raise InputFileError(
                    f"run file {str(path)!r} has parameter {key!r} = {value!r}, "
                    f"but {str(first_path)!r} has {reference[key]!r}"
                )
        if set(run.data_vars) != set(first.data_vars):
            odd = sorted(set(run.data_vars) ^ set(first.data_vars))
            raise InputFileError(
                f"run file {str(path)!r} and {str(first_path)!r} differ in variables {odd}"
            )
        if run.sizes.get("sample") != first.sizes.get("sample"):
            raise InputFileError(
                f"run file {str(path)!r} has {run.sizes['sample']} samples, "
                f"but {str(first_path)!r} has {first.sizes['sample']}"
            )
        for name, coord in first.coords.items():
            if coord.dims != ("sample",):
                continue
            if name not in run.coords or not np.allclose(
                run[name].values, coord.values, rtol=COORD_RTOL, atol=COORD_ATOL
            ):
                raise InputFileError(
                    f"run file {str(path)!r}: sample coordinate {name!r} differs from {str(first_path)!r}"
                )


def _joined(runs: Sequence[Any], attr: str) -> str:
    values = sorted({str(run.attrs.get(attr, "unknown")) for run in runs})
    return ", ".join(values)


def stack(paths: Sequence[str | Path], expected: dict[str, Any] | None = None,
          max_failed_fraction: float = MAX_FAILED_FRACTION) -> Any:
    """Build the ensemble Dataset of the given run files (see the module docstring); failure
    records among them are left out and named. ``expected``: the point's parameters, which
    every run must have.

    Raises :class:`InputFileError` naming the odd file if the runs do not belong together,
    :class:`SimulationError` if more than ``max_failed_fraction`` of them failed.
    """
    import xarray as xr

    if not paths:
        raise InputFileError("no run files given")
    opened = [(Path(path), open_netcdf(path, "run", required=("seed", "protocol")))
              for path in paths]
    failed = {}
    paths, runs = [], []
    for path, run in opened:
        failure = record_of_attrs(run.attrs)
        if failure is None:
            paths.append(path)
            runs.append(_check_run(run, path))
        else:
            failed[failure.seed] = failure
    check_failed_fraction(failed, len(opened), max_failed_fraction,
                          f"the {len(opened)} run files")
    _check_consistent(runs, paths, expected)
    order = np.argsort([int(run.attrs["seed"]) for run in runs], kind="stable")
    runs = [runs[i] for i in order]
    first = runs[0]
    seeds = np.array([int(run.attrs["seed"]) for run in runs], dtype=np.int64)

    coords: dict[str, Any] = {name: first[name] for name in first.coords}
    coords["seed"] = ("realization", seeds, {"long_name": "random seed of the preparation"})
    for attr in PER_RUN_ATTRS:
        if all(attr in run.attrs for run in runs):
            coords[attr] = ("realization", np.array([run.attrs[attr] for run in runs]),
                            {"long_name": f"{attr} of each run"})

    data_vars: dict[str, Any] = {}
    for name in first.data_vars:
        values = np.stack([run[name].values for run in runs])
        var_attrs = dict(first[name].attrs)
        dims = ("realization", *first[name].dims)
        data_vars[name] = (dims, values, var_attrs)
        if not np.issubdtype(values.dtype, np.number):
            continue
        label = var_attrs.get("long_name", name)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)  # std of one realization is NaN
            mean = values.mean(axis=0)
            std = values.std(axis=0, ddof=1) if len(runs) > 1 else np.full(mean.shape, np.nan)
        data_vars[f"{name}_mean"] = (dims[1:], mean, {**var_attrs, "long_name": f"mean of {label} over realizations"})
        data_vars[f"{name}_std"] = (
            dims[1:], std,
            {**var_attrs, "long_name": f"standard deviation (ddof=1) of {label} over realizations"},
        )

    attrs: dict[str, Any] = dict(_run_parameters(first, paths[0]))
    attrs.update(
        protocol=first.attrs["protocol"],
        n_realizations=len(runs),
        std_ddof=1,
        biaxial_version=_joined(runs, "biaxial_version"),
        numba_version=_joined(runs, "numba_version"),
        source_runs=", ".join(str(paths[i]) for i in order),
        **missing_seeds_attrs(failed),
    )
    return xr.Dataset(data_vars=data_vars, coords=coords, attrs=attrs)


def gather(paths: Sequence[str | Path], out: str | Path, expected: dict[str, Any] | None = None,
           max_failed_fraction: float = MAX_FAILED_FRACTION) -> Any:
    """Stack the run files into an ensemble (:func:`stack`) and write it atomically to ``out``."""
    from biaxial.files import write_netcdf

    ensemble = stack(paths, expected, max_failed_fraction)
    write_netcdf(ensemble, out, title=f"biaxial {ensemble.attrs['protocol']} ensemble of "
                 f"{ensemble.attrs['n_realizations']} realizations")
    return ensemble


CURVES = ("eps_v", "gamma", "sigma_v", "tau", "A", "anisotropy")


def load_ensemble(path: str | Path, protocol: str | None = None,
                  variables: Sequence[str] = CURVES) -> Any:
    """Open an ensemble file of ``protocol`` (any protocol of ``biaxial run`` when None: the
    file's own, in ``attrs["protocol"]``) and check that ``variables`` are there, on
    (``realization``, ``sample``) or, for the driving strain, as the coordinate on ``sample``,
    and finite.

    Raises :class:`InputFileError` with one line naming the file and the variable at fault.
    """
    what = f"{protocol} ensemble" if protocol else "ensemble"
    dataset = open_netcdf(path, what, required=(*variables, "p0", "protocol"))
    name = repr(str(path))
    found = dataset.attrs["protocol"]
    if protocol is not None and found != protocol:
        raise InputFileError(f"{what} file {name} holds protocol {found!r}, not {protocol!r}")
    if found not in RUN_DRIVING_STRAIN:
        raise InputFileError(f"{what} file {name} holds the unknown protocol {found!r}")
    driving = RUN_DRIVING_STRAIN[found]
    if driving not in dataset.coords or dataset[driving].dims != ("sample",):
        raise InputFileError(f"{what} file {name}: {driving!r} must be a coordinate on 'sample'")
    for variable in variables:
        if variable == driving:
            continue
        if dataset[variable].dims != ("realization", "sample"):
            raise InputFileError(
                f"{what} file {name}: variable {variable!r} has dimensions "
                f"{dataset[variable].dims}, expected ('realization', 'sample')"
            )
    for variable in variables:
        if not np.all(np.isfinite(dataset[variable].values)):
            raise InputFileError(f"{what} file {name}: variable {variable!r} has non-finite values")
    if dataset.sizes["sample"] < 2 or dataset.sizes["realization"] < 1:
        raise InputFileError(f"{what} file {name} needs >= 1 realization and >= 2 samples")
    if "seed" not in dataset.coords:
        raise InputFileError(f"{what} file {name} lacks the coordinate 'seed' on 'realization'")
    return dataset


def load_moduli(path: str | Path, variables: Sequence[str]) -> Any:
    """Open a moduli ensemble file (``biaxial gather`` of ``biaxial moduli`` files) and check
    that ``variables`` are there, on (``realization``,), finite, with the coordinate ``seed``.

    Raises :class:`InputFileError` with one line naming the file and the variable at fault.
    """
    dataset = open_netcdf(path, "moduli ensemble", required=(*variables, "protocol"))
    name = repr(str(path))
    if dataset.attrs["protocol"] != MODULI:
        raise InputFileError(f"moduli ensemble file {name} holds protocol "
                             f"{dataset.attrs['protocol']!r}, not {MODULI!r}")
    if "seed" not in dataset.coords or dataset.sizes.get("realization", 0) < 1:
        raise InputFileError(f"moduli ensemble file {name} needs the coordinate 'seed' on "
                             "'realization' and >= 1 realization")
    for variable in variables:
        if dataset[variable].dims != ("realization",):
            raise InputFileError(f"moduli ensemble file {name}: variable {variable!r} has "
                                 f"dimensions {dataset[variable].dims}, expected ('realization',)")
        if not np.all(np.isfinite(dataset[variable].values)):
            raise InputFileError(f"moduli ensemble file {name}: variable {variable!r} has "
                                 "non-finite values")
    return dataset


def strain_path(dataset: Any) -> tuple[np.ndarray, np.ndarray]:
    """Ensemble-mean (eps_v, gamma) on the sample grid; the driving strain is the coordinate."""

    def mean(variable: str) -> np.ndarray:
        values = dataset[variable]
        return values.values if values.dims == ("sample",) else values.mean("realization").values

    return mean("eps_v"), mean("gamma")
