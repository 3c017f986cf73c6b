"""``biaxial accuracy``: the study plan, the stability maps, the accuracy report, and
the study's plan (``biaxial.accuracy``: plan, execution, analysis, presentation)."""

from __future__ import annotations

import argparse
import json
from pathlib import Path

HELP = ("speed against accuracy: 'study-plan' writes the study plan, 'stability' maps the "
        "largest stable and accurate steps, 'report' compares the study points with their "
        "references (charts, tables, REPORT.md), 'plan' gives the seeds and CPU time of a "
        "config's accuracy study")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    study_plan = actions.add_parser("study-plan", help="the study's knobs, points, references, "
                                  "seeds and files (results/accuracy/study.yaml)")
    config = study_plan.add_mutually_exclusive_group(required=True)
    config.add_argument("--config", type=Path, help="a workflow config with an 'accuracy:' block")
    config.add_argument("--config-json", help="the same as JSON text (what the workflow passes: "
                        "its config's parameters, seeds, fit and accuracy blocks)")
    study_plan.add_argument("--packing", required=True,
                          help="path pattern of a packing file, of {prep} and {seed}")
    study_plan.add_argument("--run", required=True,
                          help="path pattern of a run file, of {point}, {protocol} and {seed}")
    study_plan.add_argument("--out", type=Path, required=True, help="results/accuracy/study.yaml")
    stability = actions.add_parser("stability", help="stability maps of the time steps")
    stability.add_argument("--plan", type=Path, required=True,
                           help="results/accuracy/study.yaml (its baseline and stability settings)")
    stability.add_argument("--out", type=Path, required=True,
                           help="probes CSV; the limits go beside it as <stem>_limits.csv, "
                                "the minimiser's as <stem>_minimiser[_limits].csv")
    report = actions.add_parser("report", help="errors, cost, charts, tables and REPORT.md")
    report.add_argument("--plan", type=Path, required=True, help="results/accuracy/study.yaml")
    report.add_argument("--stability", type=Path, required=True,
                        help="probes CSV of 'biaxial accuracy stability' (limits beside it)")
    report.add_argument("--outdir", type=Path, required=True, help="results/accuracy")
    plan = actions.add_parser("plan", help="seeds per knob and CPU time of a config's study")
    plan.add_argument("--config", type=Path, required=True, help="a workflow config")
    plan.add_argument("--measured", type=Path, default=Path("results/accuracy/cost.csv"),
                      help="the cost table of a study run (the plan is compared with the jobs "
                           "it measured, where it has them; default %(default)s)")
    plan.add_argument("--recalibrate", action="store_true",
                      help="measure this machine's planning rates anew")
    for action in (report, plan):
        action.add_argument("--rates", type=Path, default=None,
                            help="planning rates per machine (JSON; default "
                                 "$XDG_CACHE_HOME/biaxial/planning-rates.json), measured "
                                 "by a short engine bench where this machine has none")


def main(args: argparse.Namespace) -> None:
    {"study-plan": run_study_plan, "stability": run_stability, "report": run_report,
     "plan": run_plan}[args.action](args)


def job_seconds(repeats: int) -> float:
    """A job's fixed CPU seconds as the workflow runs its jobs (a ``biaxial`` command in a
    thread, ``biaxial.commands.inprocess``): the median thread CPU time of ``repeats``
    ``biaxial run`` commands of ``bench.STARTUP_RUN`` (a ramp of a few hundred
    particle-steps: parsing, reading the packing, the run, writing its file) on a packing of
    ``bench.STARTUP_PREPARE``, after one that loads (or compiles) the kernels. The planner's
    job-cost measurer (``biaxial.accuracy.plan.measure_rates``)."""
    import io
    import statistics
    import tempfile
    import time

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


def run_study_plan(args: argparse.Namespace) -> None:
    from biaxial.accuracy import plan
    from biaxial.errors import ParameterError
    from biaxial.files import read_yaml_mapping, write_text

    if args.config is not None:
        config = read_yaml_mapping(args.config, "config")
    else:
        try:
            config = json.loads(args.config_json)
        except ValueError as exc:
            raise ParameterError(f"--config-json: not valid JSON ({exc})") from None
        if not isinstance(config, dict):
            raise ParameterError("--config-json: expected a JSON object (the config)")
    study_plan = plan.build_study_plan(plan.from_config(config), config.get("fit") or {},
                                   plan.layout_files(args.packing, args.run))
    write_text(plan.study_plan_text(study_plan), args.out)
    print(f"biaxial accuracy study-plan: {args.out}: {len(study_plan['knobs'])} knobs, "
          f"{len(study_plan['points'])} points")


def run_stability(args: argparse.Namespace) -> None:
    from biaxial.accuracy import execution, plan

    summary = execution.write_stability_maps(plan.read_study_plan(args.plan), args.out)
    print(f"biaxial accuracy stability: {summary}")


def run_report(args: argparse.Namespace) -> None:
    from biaxial.accuracy import execution, plan

    study_plan = plan.read_study_plan(args.plan)
    results, verdict = execution.write_report(study_plan, args.stability, args.outdir)
    rates, _ = plan.machine_rates(job_seconds, args.rates)
    planned = plan.accuracy_text(plan.plan_accuracy(study_plan, results.cost, rates))
    print(f"biaxial accuracy report: {args.outdir / 'REPORT.md'}; {verdict}; the plan at this "
          f"machine's rates: {planned}")


def run_plan(args: argparse.Namespace) -> None:
    from biaxial.accuracy import plan
    from biaxial.accuracy.presentation import read_rows
    from biaxial.files import read_yaml_mapping

    config = read_yaml_mapping(args.config, "config")
    study_plan = plan.build_study_plan(plan.from_config(config), config.get("fit") or {})
    rates, source = plan.machine_rates(job_seconds, args.rates, args.recalibrate)
    cost = plan.study_cost(study_plan, rates)
    for row in plan.seeds_table(study_plan):
        print(f"{row['knob']:>14} {row['quantity']:>14}: {row['seeds']:3d} seeds, interval "
              f"{100 * row['width']:.2g} % (wanted {100 * row['width_wanted']:.2g} %), "
              f"{row['seeds_needed']} seeds would reach it")
    parts = ", ".join(f"{k} {v:.0f} s" for k, v in cost["per_study_s"].items())
    print(f"biaxial accuracy plan: {args.config}: {len(study_plan['points'])} points, "
          f"{plan.cost_text(cost)}; per study: {parts}")
    print(f"planning rates: {plan.rates_text(rates)} ({source})")
    measured = read_rows(args.measured) if args.measured.is_file() else []
    print(f"against {args.measured}: {plan.accuracy_text(plan.plan_accuracy(study_plan, measured, rates))}")
