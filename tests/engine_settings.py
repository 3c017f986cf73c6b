"""The engine's settings of a parameter set, for tests that write parameters as dicts."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

from biaxial.dem.protocols import run_protocol
from biaxial.dem.state import State, random_state
from biaxial.params.engine import EngineSettings, strain_path


def engine(p: Mapping[str, Any]) -> EngineSettings:
    """The engine's settings of the validated parameters ``p``."""
    return EngineSettings.from_parameters(p)


def run_path(state: State, p: Mapping[str, Any], protocol: str):
    """``protocol``'s path at the parameters ``p`` run from ``state`` (``run_protocol``)."""
    return run_protocol(state, engine(p), protocol, strain_path(protocol, p))


def random_start(p: Mapping[str, Any], seed: int) -> State:
    """The random dilute state of ``seed`` a preparation at ``p`` starts from."""
    return random_state(engine(p).discs, p["prepare.packing_fraction"], seed)
