"""Failure records: what a failed realization leaves in place of its file.

A simulation that fails (an unstable integration, a minimisation with no minimum at the target
pressure: :class:`biaxial.errors.SimulationError`) costs that realization only. With
``--failure-record``, ``biaxial prepare`` and ``biaxial run`` write, atomically and in place of
the packing or run file, a small netCDF file with no data variables whose global attributes
say what failed: ``failed_stage`` (``prepare``, ``run shear``, ...), ``failure_exit_code``,
``failure_message`` (the command's one-line error), ``seed``, ``protocol`` (runs) and the
parameters. ``xr.open_dataset`` reads it like any other file of the project. A run whose
packing is a failure record is itself a failure record of the packing's stage.

Every attempt that failed is also appended, one line each, to ``<file>.attempts`` beside the
file (and a success after a failure, so the last line tells the file's state without opening
it). The workflow passes the number of failed attempts as a parameter of the job, so a rerun
retries exactly the realizations whose last attempt failed: their parameter changed.

Readers: :func:`read_record` returns the :class:`Failure` of a record and ``None`` for an
ordinary file; ``biaxial gather`` stacks the realizations that succeeded and names the others
(attribute ``missing_seeds``), and refuses when more than ``max_failed_fraction`` of them
failed (default :data:`MAX_FAILED_FRACTION`).
"""

from __future__ import annotations

import datetime as dt
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from biaxial.errors import InputFileError, SimulationError

# A study point whose failed realizations exceed this fraction of its seeds is not gathered.
MAX_FAILED_FRACTION = 0.1
STATUS_FAILED = "failed"
ATTEMPTS_SUFFIX = ".attempts"


@dataclass(frozen=True)
class Failure:
    """One failed realization: the stage that failed, its seed, the exit code of its command
    and the command's one-line message."""

    stage: str
    seed: int
    exit_code: int
    message: str

    @classmethod
    def from_cause(cls, seed: int, cause: Mapping[str, Any]) -> Failure:
        """The failure of ``seed`` from its cause as :meth:`as_dict` writes it."""
        return cls(str(cause["stage"]), int(seed), int(cause["exit_code"]), str(cause["message"]))

    def cause(self) -> str:
        """``prepare failed (exit 3): ...``, one line."""
        return f"{self.stage} failed (exit {self.exit_code}): {self.message}"

    def describe(self) -> str:
        """``seed 20: prepare failed (exit 3): ...``, one line."""
        return f"seed {self.seed}: {self.cause()}"

    def as_dict(self) -> dict[str, Any]:
        return {"stage": self.stage, "exit_code": self.exit_code, "message": self.message}


def attempts_path(path: str | Path) -> Path:
    """The attempts log beside a packing or run file."""
    path = Path(path)
    return path.with_name(path.name + ATTEMPTS_SUFFIX)


def failed_attempts(path: str | Path) -> int:
    """How many attempts at ``path`` failed so far (0 without an attempts log)."""
    log = attempts_path(path)
    if not log.is_file():
        return 0
    return sum(1 for line in log.read_text().splitlines() if line.startswith(STATUS_FAILED))


def last_attempt_failed(path: str | Path) -> bool:
    """Whether the last attempt at ``path`` failed (read from the attempts log only)."""
    log = attempts_path(path)
    if not log.is_file():
        return False
    lines = log.read_text().splitlines()
    return bool(lines) and lines[-1].startswith(STATUS_FAILED)


def last_failure_text(path: str | Path) -> str:
    """The last failed attempt at ``path`` as one line (stage, exit code, message), from the
    attempts log; empty without one."""
    log = attempts_path(path)
    lines = [line for line in log.read_text().splitlines()
             if line.startswith(STATUS_FAILED)] if log.is_file() else []
    if not lines:
        return ""
    try:
        cause = json.loads(lines[-1][len(STATUS_FAILED):].rsplit(" ", 1)[0])
        return Failure.from_cause(-1, cause).cause()
    except (ValueError, KeyError, TypeError):
        return lines[-1]


def _note_attempt(path: Path, line: str) -> None:
    stamp = dt.datetime.now(dt.timezone.utc).isoformat(timespec="seconds")
    with attempts_path(path).open("a") as log:
        log.write(f"{line} {stamp}\n")


def note_success(path: str | Path) -> None:
    """Append a success to the attempts log of ``path`` where one exists (a file that never
    failed has none)."""
    if attempts_path(path).is_file():
        _note_attempt(Path(path), "ok")


def write_record(path: str | Path, failure: Failure, parameters: Mapping[str, Any],
                 protocol: str | None = None) -> None:
    """Write the failure record of ``failure`` at ``path`` (atomically) and note the attempt."""
    import xarray as xr

    from biaxial.files import provenance, write_netcdf

    path = Path(path)
    attrs: dict[str, Any] = {**parameters, "seed": int(failure.seed), "status": STATUS_FAILED,
                             "failed_stage": failure.stage,
                             "failure_exit_code": int(failure.exit_code),
                             "failure_message": failure.message, **provenance()}
    if protocol is not None:
        attrs["protocol"] = protocol
    write_netcdf(xr.Dataset(attrs=attrs), path,
                 title=f"biaxial failure record: {failure.describe()}")
    _note_attempt(path, f"{STATUS_FAILED} {json.dumps(failure.as_dict())}")


def record_of_attrs(attrs: Mapping[str, Any]) -> Failure | None:
    """The :class:`Failure` that a file's (decoded) global attributes describe, or None."""
    if attrs.get("status") != STATUS_FAILED:
        return None
    return Failure(stage=str(attrs.get("failed_stage", "unknown")),
                   seed=int(attrs.get("seed", -1)),
                   exit_code=int(attrs.get("failure_exit_code", SimulationError.exit_code)),
                   message=str(attrs.get("failure_message", "")))


def read_record(path: str | Path) -> Failure | None:
    """The failure recorded at ``path``, or None when the file is an ordinary packing or run
    file. A file that netCDF cannot open is left to the ordinary reader's error."""
    import netCDF4

    from biaxial.files import NETCDF_LOCK

    try:
        with NETCDF_LOCK, netCDF4.Dataset(path) as nc:
            if "status" not in nc.ncattrs() or nc.getncattr("status") != STATUS_FAILED:
                return None
            attrs = {name: nc.getncattr(name) for name in nc.ncattrs()}
    except OSError:
        return None
    return record_of_attrs(attrs)


def check_failed_fraction(failed: Mapping[int, Failure], n_seeds: int,
                          max_fraction: float, what: str) -> None:
    """Refuse (SimulationError, one line naming the seeds) when the failed realizations of
    ``what`` exceed ``max_fraction`` of its ``n_seeds``, or when none succeeded."""
    if not failed:
        return
    seeds = ", ".join(str(seed) for seed in sorted(failed))
    first = failed[min(failed)]
    if len(failed) >= n_seeds:
        raise SimulationError(f"{what}: every realization failed (seeds {seeds}); first: "
                              f"{first.describe()}")
    if len(failed) > max_fraction * n_seeds:
        raise SimulationError(
            f"{what}: {len(failed)} of {n_seeds} realizations failed (seeds {seeds}), more than "
            f"max_failed_fraction = {max_fraction:g}; first: {first.describe()}")


def missing_seeds_attrs(failed: Mapping[int, Failure]) -> dict[str, Any]:
    """Ensemble attributes naming the failed seeds: ``missing_seeds`` (list, empty when none)
    and ``missing_causes`` (JSON: seed -> stage, exit code, message)."""
    return {"missing_seeds": [int(seed) for seed in sorted(failed)],
            "missing_causes": json.dumps({str(seed): failed[seed].as_dict()
                                          for seed in sorted(failed)})}


def missing_from_attrs(attrs: Mapping[str, Any]) -> dict[int, dict[str, Any]]:
    """seed -> cause from an ensemble's attributes (empty for an ensemble with none)."""
    causes = attrs.get("missing_causes")
    if not causes:
        return {}
    try:
        return {int(seed): dict(cause) for seed, cause in json.loads(causes).items()}
    except (TypeError, ValueError) as exc:
        raise InputFileError(f"attribute 'missing_causes' is not JSON of seed -> cause ({exc})") from None
