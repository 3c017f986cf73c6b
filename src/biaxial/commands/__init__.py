"""Sub-commands of ``biaxial`` (one module each), their dispatcher, and the options they share.

Each sub-command lives in ``biaxial.commands.<name>`` with ``HELP``, ``add_arguments(parser)``
and ``main(args)``; those modules import nothing heavy at module level, so ``--help`` and
argument errors are instant. Expected failures (:class:`biaxial.errors.BiaxialError`) are
printed as one line naming the cause and turn into a non-zero exit code, without traceback
(:func:`main`, called by the ``biaxial`` executable and by ``biaxial.commands.inprocess``).
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any, TypeVar

from biaxial import __version__
from biaxial.errors import BiaxialError

T = TypeVar("T")

COMMANDS = ("prepare", "run", "gather", "fit", "predict", "figures", "db", "bench", "tables", "accuracy", "paths", "timings", "moduli")


def build_parser(command: str | None = None) -> argparse.ArgumentParser:
    """The argument parser; only ``command``'s own options are built (``add_arguments`` may
    import what computing its defaults needs), the other sub-commands carry just their help."""
    parser = argparse.ArgumentParser(
        prog="biaxial",
        description="2D frictionless DEM biaxial box: prepare packings, run isotropic compression "
        "and pure shear, gather ensembles, fit the Magnanimo-Luding model, draw the figures.",
    )
    parser.add_argument("--version", action="version", version=f"biaxial {__version__}")
    subparsers = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for name in COMMANDS:
        module = importlib.import_module(f"biaxial.commands.{name}")
        sub = subparsers.add_parser(
            name, help=module.HELP, description=module.HELP,
            formatter_class=argparse.ArgumentDefaultsHelpFormatter,
        )
        if name == command:
            module.add_arguments(sub)
        sub.set_defaults(handler=module.main)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run ``biaxial argv`` (default: the process's arguments); its exit code: 0, or that of
    the one-line error (:mod:`biaxial.errors`), 130 when interrupted."""
    argv = list(sys.argv[1:] if argv is None else argv)
    command = next((arg for arg in argv if not arg.startswith("-")), None)
    args = build_parser(command).parse_args(argv)
    try:
        args.handler(args)
    except BiaxialError as exc:
        print(f"biaxial {args.command}: error: {one_line(exc)}", file=sys.stderr)
        return exc.exit_code
    except KeyboardInterrupt:
        print(f"biaxial {args.command}: interrupted, nothing written", file=sys.stderr)
        return 130
    return 0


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


def read_packing(args: argparse.Namespace) -> tuple[Any, dict[str, Any]]:
    """``args.packing`` read once (``biaxial.files.read_packing_file``) and the parameters a
    run or linear response of it takes (``params.inherited_parameters``: the packing's,
    ``--config`` and ``--set`` on top)."""
    from biaxial import params
    from biaxial.files import read_packing_file

    packing = read_packing_file(args.packing)
    return packing, params.inherited_parameters(packing.attrs, args.config, args.overrides,
                                                args.packing)


def packing_failed(args: argparse.Namespace, packing: Any, parameters: dict[str, Any],
                   protocol: str) -> bool:
    """Whether the read ``packing`` is a failure record: then, with ``--failure-record``, its
    failure is recorded at ``args.out`` for this ``protocol`` (True); without, InputFileError."""
    from biaxial.errors import InputFileError
    from biaxial.failures import record_of_attrs

    failure = record_of_attrs(packing.attrs)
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
