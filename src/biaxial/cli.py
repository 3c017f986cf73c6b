"""The ``biaxial`` command: one sub-command per workflow stage.

Each sub-command lives in ``biaxial.commands.<name>`` with ``HELP``, ``add_arguments(parser)``
and ``main(args)``; those modules import nothing heavy at module level, so ``--help`` and
argument errors are instant. Expected failures (:class:`biaxial.errors.BiaxialError`) are
printed as one line naming the cause and turn into a non-zero exit code, without traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys
from collections.abc import Sequence

from biaxial import __version__
from biaxial.commands import one_line
from biaxial.errors import BiaxialError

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


if __name__ == "__main__":
    sys.exit(main())
