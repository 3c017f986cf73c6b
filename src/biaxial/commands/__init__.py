"""Sub-commands of ``biaxial`` (one module each) and the options they share."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any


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


def one_line(exc: BaseException) -> str:
    """An exception's message on one line, whatever its own formatting."""
    return " ".join(str(exc).split())


def load_params(args: argparse.Namespace) -> dict[str, Any]:
    """Validated parameters from ``--config`` and ``--set``."""
    from biaxial import params

    return params.load(args.config, args.overrides)
