"""Sub-commands of ``biaxial`` (one module each) and the options they share."""

from __future__ import annotations

import argparse
from collections.abc import Callable
from pathlib import Path
from typing import Any, TypeVar

T = TypeVar("T")


def add_param_options(parser: argparse.ArgumentParser) -> None:
    """``--config FILE`` and repeatable ``--set KEY=VALUE`` (see ``biaxial.params``)."""
    parser.add_argument(
        "--config", metavar="FILE", default=None,
        help="YAML file of parameters (flat dotted keys, nested, or under 'parameters:'); "
        "default: the built-in defaults (the paper's Table 1)",
    )
    parser.add_argument(
        "--set", metavar="KEY=VALUE", action="append", default=[], dest="overrides",
        help="override one parameter, e.g. --set k=5000 --set shear.strain=0.05 (repeatable)",
    )


def add_out_option(parser: argparse.ArgumentParser, what: str) -> None:
    parser.add_argument("--out", metavar="PATH", required=True, type=Path, help=what)


def add_failure_option(parser: argparse.ArgumentParser) -> None:
    """``--failure-record``: a failed simulation leaves a failure record (``biaxial.failures``)
    at ``--out`` and the command exits 0, so that one failed realization costs only itself."""
    parser.add_argument(
        "--failure-record", action="store_true",
        help="if the simulation fails (exit 3), write a failure record (stage, seed, exit "
        "code, message) at --out instead of a data file and exit 0; so does a run whose "
        "packing is a failure record",
    )


def record_failure(args: argparse.Namespace, failure: Any, parameters: dict[str, Any],
                   protocol: str | None = None) -> None:
    """Write the failure record of ``failure`` (a :class:`biaxial.failures.Failure`) at
    ``args.out`` and say so: the error on standard error, the record on standard output."""
    import sys

    from biaxial.failures import write_record

    write_record(args.out, failure, parameters, protocol)
    print(f"biaxial {args.command}: error: {failure.message}", file=sys.stderr)
    print(f"{failure.describe()}; failure record -> {args.out}")


def packing_failed(args: argparse.Namespace, parameters: dict[str, Any],
                   protocol: str) -> bool:
    """Whether ``args.packing`` is a failure record: then, with ``--failure-record``, its
    failure is recorded at ``args.out`` for this ``protocol`` (True); without, InputFileError."""
    from biaxial.errors import InputFileError
    from biaxial.failures import read_record

    failure = read_record(args.packing) if args.packing.is_file() else None
    if failure is None:
        return False
    if not args.failure_record:
        raise InputFileError(f"packing file {str(args.packing)!r} is a failure record: "
                             f"{failure.describe()}")
    record_failure(args, failure, parameters, protocol)
    return True


def simulate_or_record(args: argparse.Namespace, simulate: Callable[[], T], stage: str, seed: int,
                       parameters: dict[str, Any], protocol: str | None = None) -> T | None:
    """``simulate()``; if it fails (SimulationError) under ``--failure-record``, the failure
    of ``stage`` and ``seed`` is recorded at ``args.out`` and None returned."""
    from biaxial.errors import SimulationError
    from biaxial.failures import Failure

    try:
        return simulate()
    except SimulationError as exc:
        if not args.failure_record:
            raise
        record_failure(args, Failure(stage, seed, exc.exit_code, one_line(exc)), parameters,
                       protocol)
        return None


def one_line(exc: BaseException) -> str:
    """An exception's message on one line, whatever its own formatting."""
    return " ".join(str(exc).split())


def load_params(args: argparse.Namespace) -> dict[str, Any]:
    """Validated parameters from ``--config`` and ``--set``."""
    from biaxial import params

    return params.load(args.config, args.overrides)
