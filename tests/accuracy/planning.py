"""Planning rates given to the planner's tests: they check its arithmetic, not a machine."""

from __future__ import annotations

import json
from dataclasses import asdict
from pathlib import Path

from biaxial.accuracy import plan
from biaxial.accuracy.plan import PlanningRates

# the full accuracy study's own calibration of its jobs (docs/accuracy.md, "Budget and seeds")
STUDY_RATES = PlanningRates(ns_per_particle_step=26.0, ns_per_evaluation=26.0,
                            seconds_per_job=0.95)


def rates_file(path: Path, rates: PlanningRates = STUDY_RATES) -> Path:
    """A rates file at ``path`` holding ``rates`` as this machine's."""
    path.write_text(json.dumps({plan.machine_key(): {**asdict(rates), "measured": "given"}}))
    return path
