"""Planning an accuracy study: seeds per knob from a pilot's paired variance, and its CPU cost.

The pilot is the reduced study: the relative standard error of each quantity is c/sqrt(nN)
with ``PILOT_CONSTANTS`` (measured at 100-400 discs and five seeds), and a deviation between
two points on the same packings (a protocol-only knob) is correlated seed by seed with
``PILOT_CORRELATION``, from the pairing table of ``config/accuracy-quick.yaml`` (rho = 1 -
(paired / unpaired width)^2, medians over its rate and time-step deviations; 2B capped at
0.99): strong at small strain (2B, 2G S0), weak in the critical state (s_max, A_max/2B,
beta_A). Points loaded by different methods (a dynamic ramp against the quasi-static reference:
the rate knob, every total error) pair much less: ``PILOT_CORRELATION_ACROSS_METHODS``, from a
pilot at the paper's N = 1000 (six seeds, the paper's ramps and I = 1e-3 against the
quasi-static reference; negative estimates taken as 0). The 95 % interval of a paired
deviation of n seeds of N discs is then

    width = 2 x 1.96 x c sqrt(2 (1 - rho)) / sqrt(n N)

(rho = 0 for points on different packings), so a wanted width w takes
n = (2 x 1.96 x c sqrt(2 (1 - rho)) / w)^2 / N seeds. The report measures the paired spread
of every deviation itself and says, where the study's seeds fall short, how many it would take
(``analysis.seeds_needed``).

The cost of a study counts every job once: one preparation per packing group and seed (points
with the same preparation parameters share packings) and one run per point, protocol and seed,
each ``costs.estimated_seconds``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from biaxial.accuracy import costs
from biaxial.accuracy.settings import QUANTITIES

Z95 = 1.959964
PILOT_CONSTANTS = {"2B": 0.36, "2G_S0": 4.1, "s_max": 1.7, "A_max_over_2B": 3.9, "beta_A": 8.8}
PILOT_CORRELATION = {"2B": 0.99, "2G_S0": 0.99, "s_max": 0.55, "A_max_over_2B": 0.55,
                     "beta_A": 0.75}
PILOT_CORRELATION_ACROSS_METHODS = {"2B": 0.75, "2G_S0": 0.7, "s_max": 0.0,
                                    "A_max_over_2B": 0.3, "beta_A": 0.6}


def interval_width(q: str, n_seeds: int, n_particles: int, shared_packings: bool,
                   constants: Mapping[str, float] = PILOT_CONSTANTS,
                   correlation: Mapping[str, float] = PILOT_CORRELATION) -> float:
    """Expected width of the 95 % interval of a deviation in ``q`` (relative)."""
    rho = correlation[q] if shared_packings else 0.0
    return 2 * Z95 * constants[q] * math.sqrt(2 * (1 - rho)) / math.sqrt(n_seeds * n_particles)


def seeds_for_width(q: str, wanted: float, n_particles: int, shared_packings: bool,
                    constants: Mapping[str, float] = PILOT_CONSTANTS,
                    correlation: Mapping[str, float] = PILOT_CORRELATION) -> int:
    """Seeds for a 95 % interval of width ``wanted`` in ``q``."""
    one = interval_width(q, 1, n_particles, shared_packings, constants, correlation)
    return max(2, math.ceil((one / wanted) ** 2))


def study_cost(manifest: Mapping[str, Any]) -> dict[str, Any]:
    """Estimated CPU seconds of the study's jobs, each counted once (see the module
    docstring): total, per study, and the number of jobs."""
    prepared: set[tuple[str, int]] = set()
    ran: set[tuple[str, int]] = set()
    per_study: dict[str, float] = {}
    total = 0.0
    knob_studies = [(k["study"], [e["point"] for e in k["points"]], k["seeds"])
                    for k in manifest["knobs"]]
    entries = manifest["points"]
    others = [("acc_baseline", [manifest["baseline"]], entries[manifest["baseline"]]["seeds"]),
              ("acc_quasistatic", [manifest["quasistatic"]],
               entries[manifest["quasistatic"]]["seeds"])]
    for study, ids, seeds in [*others, *knob_studies]:
        spent = 0.0
        for pid in ids:
            p, group = entries[pid]["parameters"], entries[pid]["packing_group"]
            for seed in seeds:
                if (group, seed) not in prepared:
                    prepared.add((group, seed))
                    spent += costs.estimated_seconds(p, ("prepare",))
                if (pid, seed) not in ran:
                    ran.add((pid, seed))
                    spent += costs.estimated_seconds(p, ("isotropic", "shear"))
        per_study[study] = spent
        total += spent
    return {"total_s": total, "per_study_s": per_study, "n_preparations": len(prepared),
            "n_runs": 2 * len(ran)}


def seeds_table(manifest: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Per knob and quantity: the seeds planned, the interval width they give (pilot numbers)
    against the width wanted, and the seeds that width would take."""
    entries = manifest["points"]
    rows = []
    for knob in manifest["knobs"]:
        reference = entries[knob["reference"]]
        others = [entries[e["point"]] for e in knob["points"] if e["point"] != knob["reference"]]
        shared = all(e["packing_group"] == reference["packing_group"] for e in others)
        across = any(e["parameters"]["loading"] != reference["parameters"]["loading"]
                     for e in others)
        correlation = PILOT_CORRELATION_ACROSS_METHODS if across else PILOT_CORRELATION
        n_particles = min(e["parameters"]["n_particles"] for e in [reference, *others])
        n = len(knob["seeds"])
        for q in QUANTITIES:
            wanted = manifest["interval_fraction"][q] * manifest["targets"][q]
            width = interval_width(q, n, n_particles, shared, correlation=correlation)
            rows.append({"knob": knob["name"], "quantity": q, "seeds": n,
                         "shared_packings": shared, "across_methods": across, "width": width,
                         "width_wanted": wanted,
                         "seeds_needed": seeds_for_width(q, wanted, n_particles, shared,
                                                         correlation=correlation)})
    return rows
