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
each ``costs.estimated_seconds`` at the planning rates of the machine that plans it.

The planning rates are calibrated where the plan is made (:func:`machine_rates`): a short
engine bench in CPU time (:func:`measure_rates`: ``biaxial.dem.bench`` on a tiled 1000-disc
packing for the time step and the minimiser's force evaluation, small ``biaxial run``
commands for a job's fixed cost), cached per machine (host, CPU, biaxial and numba versions)
in the user's cache folder. How well they plan is measured, not assumed:
:func:`plan_accuracy` compares the plan with the CPU seconds a study's jobs took.
"""

from __future__ import annotations

import json
import math
import os
import platform
import statistics
import time
from collections.abc import Mapping, Sequence
from dataclasses import asdict, fields
from datetime import datetime, timezone
from pathlib import Path
from typing import Any

from biaxial.accuracy import costs
from biaxial.accuracy.costs import PlanningRates
from biaxial.accuracy.settings import QUANTITIES
from biaxial.accuracy.statistics import Z95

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


def study_cost(manifest: Mapping[str, Any], rates: PlanningRates) -> dict[str, Any]:
    """Estimated CPU seconds of the study's jobs at ``rates``, each job counted once (see the
    module docstring): total, per study, and the number of jobs."""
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
                    spent += costs.estimated_seconds(p, rates, ("prepare",))
                if (pid, seed) not in ran:
                    ran.add((pid, seed))
                    spent += costs.estimated_seconds(p, rates, ("isotropic", "shear"))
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


def plan_accuracy(manifest: Mapping[str, Any], cost_rows: Sequence[Mapping[str, Any]],
                  rates: PlanningRates) -> dict[str, float] | None:
    """The plan at ``rates`` against the CPU seconds the study's jobs took: over every point of
    ``manifest`` and stage whose jobs were all measured in ``cost_rows`` (rows of the accuracy
    report's cost table: ``point``, ``n_realizations``, ``<stage>_s`` the mean measured CPU s of
    a job, NaN when not every job was measured), the planned and the measured CPU seconds of
    those jobs (a shared preparation counted with each of its points, in both). None when no
    stage of the manifest's points was measured."""
    planned = measured = 0.0
    n_jobs = 0
    for row in cost_rows:
        entry = manifest["points"].get(row["point"])
        if entry is None:
            continue
        n = int(row["n_realizations"])
        for stage in costs.STAGES:
            mean = float(row[f"{stage}_s"])
            if math.isfinite(mean):
                planned += n * costs.estimated_seconds(entry["parameters"], rates, (stage,))
                measured += n * mean
                n_jobs += n
    if not n_jobs:
        return None
    return {"n_jobs": n_jobs, "planned_s": planned, "measured_s": measured,
            "planned_over_measured": planned / measured}


BENCH_PARTICLES = 250  # the bench's packing, tiled 2 x 2 to the paper's 1000 discs
BENCH_STEPS = 2000  # time steps per repeat of the dynamic bench
BENCH_INCREMENTS = 4  # quasi-static shear increments of the minimiser bench


def measure_rates(repeats: int = 3, seed: int = 1) -> PlanningRates:
    """This machine's planning rates in CPU time, measured now (a few seconds on one core):
    the median thread CPU ns per particle-step of ``repeats`` x ``BENCH_STEPS`` pure-shear
    steps and the ns per disc and force evaluation of ``BENCH_INCREMENTS`` minimised shear
    increments (its wall time times the thread's CPU share over that bench: on a busy
    machine wall time also counts the waits for a core), both at the default parameters on a
    1000-disc packing (``BENCH_PARTICLES`` discs prepared from ``seed``, tiled), and a job's
    fixed cost (:func:`job_seconds`)."""
    from biaxial import params
    from biaxial.dem import bench
    from biaxial.dem.protocols import prepare
    from biaxial.dem.state import tile

    p = params.validate({"n_particles": BENCH_PARTICLES})
    dynamic = bench.run_benchmark(p, seed, (2,), BENCH_STEPS, repeats)[0]
    packing = tile(prepare(p, seed).state, 2, 2, p["density"])
    wall, cpu = time.perf_counter(), time.thread_time()
    minimiser = bench.time_minimiser(packing, {**p, "n_particles": packing.n}, "small strain",
                                     BENCH_INCREMENTS)
    share = (time.thread_time() - cpu) / (time.perf_counter() - wall)
    return PlanningRates(ns_per_particle_step=dynamic.cpu_ns_per_particle_step,
                         ns_per_evaluation=minimiser.ns_per_particle_iteration * share,
                         seconds_per_job=job_seconds(repeats))


def job_seconds(repeats: int) -> float:
    """A job's fixed CPU seconds as the workflow runs its jobs (a ``biaxial`` command in a
    thread, ``biaxial.commands.inprocess``): the median thread CPU time of ``repeats``
    ``biaxial run`` commands of ``bench.STARTUP_RUN`` (a ramp of a few hundred
    particle-steps: parsing, reading the packing, the run, writing its file) on a packing of
    ``bench.STARTUP_PREPARE``, after one that loads (or compiles) the kernels."""
    import io
    import tempfile

    from biaxial.commands.inprocess import run_logged
    from biaxial.dem import bench

    with tempfile.TemporaryDirectory(prefix="biaxial-rates-") as folder:
        packing = Path(folder) / "packing.nc"
        commands = [["prepare", *bench.STARTUP_PREPARE, "--out", packing]]
        commands += [["run", *bench.STARTUP_RUN, "--packing", packing, "--out",
                      Path(folder) / f"run{k}.nc"] for k in range(repeats + 1)]
        used = []
        for argv in commands:
            log = io.StringIO()
            started = time.thread_time()
            if run_logged(argv, log):
                raise RuntimeError(f"the bench's biaxial {argv[0]} failed: {log.getvalue()}")
            used.append(time.thread_time() - started)
    return statistics.median(used[2:])


def machine_key() -> str:
    """What the planning rates depend on: host, CPU model, biaxial and numba versions."""
    from importlib.metadata import version

    from biaxial import __version__

    cpu = platform.processor() or platform.machine()
    cpuinfo = Path("/proc/cpuinfo")
    if cpuinfo.is_file():
        names = [line.split(":", 1)[1].strip() for line in cpuinfo.read_text().splitlines()
                 if line.startswith("model name")]
        cpu = names[0] if names else cpu
    return f"{platform.node()} | {cpu} | biaxial {__version__} | numba {version('numba')}"


def default_rates_file() -> Path:
    """The per-machine cache of planning rates: ``$XDG_CACHE_HOME/biaxial/planning-rates.json``
    (``~/.cache`` without XDG_CACHE_HOME)."""
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "biaxial" / "planning-rates.json"


def machine_rates(path: Path | None = None, recalibrate: bool = False
                  ) -> tuple[PlanningRates, str]:
    """This machine's planning rates and where they come from: the entry of
    :func:`machine_key` in the rates file ``path`` (:func:`default_rates_file` by default),
    or, when it has none (or ``recalibrate``), :func:`measure_rates`, then written there
    beside the other machines' entries. A file that does not parse as rates is measured anew
    and rewritten, and one that cannot be written leaves the rates measured but not cached
    (it is a cache)."""
    from biaxial.files import write_text

    path = default_rates_file() if path is None else Path(path)
    key = machine_key()
    try:
        table = json.loads(path.read_text())
        table = table if isinstance(table, dict) else {}
    except (OSError, ValueError):
        table = {}
    names = [f.name for f in fields(PlanningRates)]
    entry = table.get(key)
    if not recalibrate and isinstance(entry, dict):
        try:
            rates = PlanningRates(**{name: float(entry[name]) for name in names})
        except (KeyError, TypeError, ValueError):
            rates = None
        if rates is not None and all(math.isfinite(v) and v > 0 for v in asdict(rates).values()):
            return rates, f"{path}, measured {entry.get('measured', 'at an unknown date')}"
    rates = measure_rates()
    measured = datetime.now(timezone.utc).strftime("%Y-%m-%d %H:%M UTC")
    table[key] = {**asdict(rates), "measured": measured}
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        write_text(json.dumps(table, indent=1, sort_keys=True) + "\n", path)
    except OSError as exc:
        return rates, f"measured now on this machine, not cached: {exc}"
    return rates, f"measured now on this machine, written to {path}"


def rates_text(rates: PlanningRates) -> str:
    """The rates in one phrase."""
    return (f"{rates.ns_per_particle_step:.3g} ns per particle-step, "
            f"{rates.ns_per_evaluation:.3g} ns per disc and minimiser evaluation, "
            f"{rates.seconds_per_job:.3g} CPU s per job")


def accuracy_text(found: Mapping[str, float] | None) -> str:
    """The plan against the measured jobs (:func:`plan_accuracy`) in one phrase."""
    if found is None:
        return "no measured jobs of this study to compare the plan with"
    return (f"planned {found['planned_s']:.0f} CPU s for the {found['n_jobs']} measured jobs, "
            f"which took {found['measured_s']:.0f} (planned / measured "
            f"{found['planned_over_measured']:.2f})")
