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


def load_params(args: argparse.Namespace) -> dict[str, Any]:
    """Validated parameters from ``--config`` and ``--set``."""
    from biaxial import params

    return params.load(args.config, args.overrides)
