"""``biaxial accuracy``: the stability maps, the accuracy report, and the study's plan."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("speed against accuracy: 'stability' maps the largest stable and accurate steps, "
        "'report' compares the study points with their references (charts, tables, REPORT.md), "
        "'plan' gives the seeds and CPU time of a config's accuracy study")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    stability = actions.add_parser("stability", help="stability maps of the time steps")
    stability.add_argument("--manifest", type=Path, required=True,
                           help="results/accuracy/study.yaml (its baseline and stability settings)")
    stability.add_argument("--out", type=Path, required=True,
                           help="probes CSV; the limits go beside it as <stem>_limits.csv, "
                                "the minimiser's as <stem>_minimiser[_limits].csv")
    report = actions.add_parser("report", help="errors, cost, charts, tables and REPORT.md")
    report.add_argument("--manifest", type=Path, required=True, help="results/accuracy/study.yaml")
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


def limits_path(probes: Path, suffix: str = "") -> Path:
    return probes.with_name(f"{probes.stem}{suffix}_limits.csv")


def minimiser_path(probes: Path) -> Path:
    return probes.with_name(f"{probes.stem}_minimiser.csv")


def main(args: argparse.Namespace) -> None:
    {"stability": run_stability, "report": run_report, "plan": run_plan}[args.action](args)


def run_stability(args: argparse.Namespace) -> None:
    from biaxial.accuracy.settings import StabilitySettings
    from biaxial.accuracy.stability import (
        LIMIT_COLUMNS,
        MINIMISER_COLUMNS,
        PROBE_COLUMNS,
        minimiser_map,
        stability_map,
    )
    from biaxial.accuracy.study import read_manifest
    from biaxial.report.tables import write_csv

    manifest = read_manifest(args.manifest)
    stability = {k: tuple(v) if isinstance(v, list) else v
                 for k, v in manifest["stability"].items()}
    settings = StabilitySettings(**stability)
    p = manifest["points"][manifest["baseline"]]["parameters"]
    limits, probes = stability_map(p, settings)
    write_csv(PROBE_COLUMNS, probes, args.out)
    write_csv(LIMIT_COLUMNS, limits, limits_path(args.out))
    qs = manifest["points"][manifest["quasistatic"]]["parameters"]
    m_limits, m_probes = minimiser_map(qs, settings)
    write_csv(MINIMISER_COLUMNS, m_probes, minimiser_path(args.out))
    write_csv(LIMIT_COLUMNS, m_limits, limits_path(args.out, "_minimiser"))
    summary = "; ".join(f"{r['system']} {r['damping']}: stable <= {r['largest_stable']:.3g}, "
                        f"accurate <= {r['largest_accurate']:.3g}" for r in [*limits, *m_limits])
    print(f"biaxial accuracy stability: {args.out} ({len(probes) + len(m_probes)} probes): "
          f"{summary}")


def run_report(args: argparse.Namespace) -> None:
    from biaxial.accuracy import charts, plan, recommend, report, statistics
    from biaxial.accuracy.analysis import analyse, rate_thresholds
    from biaxial.accuracy.study import read_manifest
    from biaxial.accuracy.tablefiles import read_rows
    from biaxial.files import write_text

    manifest = read_manifest(args.manifest)
    probes = read_rows(args.stability, ("system", "damping", "dt_fraction", "stable", "error"))
    limits = read_rows(limits_path(args.stability), ("system", "damping", "largest_stable"))
    m_probes = (read_rows(minimiser_path(args.stability))
                if minimiser_path(args.stability).is_file() else [])
    m_limits = (read_rows(limits_path(args.stability, "_minimiser"))
                if limits_path(args.stability, "_minimiser").is_file() else [])
    results = analyse(manifest)
    out = args.outdir
    baseline, quasistatic = manifest["baseline"], manifest["quasistatic"]
    cheapest = recommend.cheapest(results.totals, results.constants, manifest["targets"],
                                  baseline, int(manifest["paper_seeds"]))
    paper = recommend.paper_error(results.deviations, baseline, quasistatic, manifest["targets"])
    rate = [k for k in manifest["knobs"] if k["kind"] == "rate"]
    rate_points = [e["point"] for k in rate for e in k["points"]]
    thresholds = rate_thresholds(results.totals, rate_points)
    report.write_tables(results, cheapest, paper, out)
    seeds = sorted(len(e["seeds"]) for e in manifest["points"].values())
    charts.error_vs_cost(results.totals, results.constants, manifest["targets"],
                         (seeds[-1], max(seeds[-1], int(manifest["paper_seeds"]))),
                         int(manifest["points"][baseline]["parameters"]["n_particles"]), out)
    qs_half = {r["quantity"]: statistics.Z95 * r["relative_spread"] for r in results.statistics
               if r["point"] == quasistatic}
    charts.rate_dependence(results.deviations, results.totals, rate_points, quasistatic, qs_half,
                           thresholds, manifest["targets"], out)
    charts.stability_map(probes, limits, out)
    charts.stability_map(m_probes, m_limits, out, "minimiser_stability", "value",
                         "minimiser setting (dt_max in t_c, strain step)")
    write_text(report.render(results, cheapest, paper, thresholds, limits, m_limits),
               out / "REPORT.md")
    overall = cheapest[-1]
    verdict = (f"cheapest setting meeting every target: {overall['method']} at point "
               f"{overall['point']}, {overall['seeds']} seeds, {overall['speed_up']:.3g} x "
               "faster than the paper's" if overall.get("method")
               else "no tested setting meets every target")
    rates, _ = plan.machine_rates(args.rates)
    planned = plan.accuracy_text(plan.plan_accuracy(manifest, results.cost, rates))
    print(f"biaxial accuracy report: {out / 'REPORT.md'}; {verdict}; the plan at this "
          f"machine's rates: {planned}")


def run_plan(args: argparse.Namespace) -> None:
    from biaxial.accuracy import plan, settings, study
    from biaxial.accuracy.tablefiles import read_rows
    from biaxial.files import read_yaml_mapping

    config = read_yaml_mapping(args.config, "config")
    manifest = study.build_manifest(settings.from_config(config), config.get("fit") or {})
    rates, source = plan.machine_rates(args.rates, args.recalibrate)
    cost = plan.study_cost(manifest, rates)
    for row in plan.seeds_table(manifest):
        print(f"{row['knob']:>14} {row['quantity']:>14}: {row['seeds']:3d} seeds, interval "
              f"{100 * row['width']:.2g} % (wanted {100 * row['width_wanted']:.2g} %), "
              f"{row['seeds_needed']} seeds would reach it")
    parts = ", ".join(f"{k} {v:.0f} s" for k, v in cost["per_study_s"].items())
    print(f"biaxial accuracy plan: {args.config}: {len(manifest['points'])} points, "
          f"{cost['n_preparations']} preparations and {cost['n_runs']} runs, about "
          f"{cost['total_s']:.0f} CPU s ({parts}; without the report and the stability maps)")
    print(f"planning rates: {plan.rates_text(rates)} ({source})")
    measured = read_rows(args.measured) if args.measured.is_file() else []
    print(f"against {args.measured}: {plan.accuracy_text(plan.plan_accuracy(manifest, measured, rates))}")
