"""``biaxial accuracy``: the stability map, the accuracy report, and cost estimates."""

from __future__ import annotations

import argparse
from pathlib import Path

HELP = ("speed against accuracy: 'stability' maps the largest stable and accurate dt_fraction, "
        "'report' compares the study points with their references (charts, tables, REPORT.md), "
        "'estimate' gives the CPU time of a workflow config from measured costs")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    actions = parser.add_subparsers(dest="action", required=True, metavar="ACTION")
    stability = actions.add_parser("stability", help="stability map of the time step")
    stability.add_argument("--manifest", type=Path, required=True,
                           help="results/accuracy/study.yaml (its baseline and stability settings)")
    stability.add_argument("--out", type=Path, required=True,
                           help="probes CSV; the limits go beside it as <stem>_limits.csv")
    report = actions.add_parser("report", help="errors, cost, charts and REPORT.md")
    report.add_argument("--manifest", type=Path, required=True, help="results/accuracy/study.yaml")
    report.add_argument("--stability", type=Path, required=True,
                        help="probes CSV of 'biaxial accuracy stability' (limits beside it)")
    report.add_argument("--points-dir", type=Path, required=True, help="results/points")
    report.add_argument("--outdir", type=Path, required=True, help="results/accuracy")
    estimate = actions.add_parser("estimate", help="CPU time of a config's whole study")
    estimate.add_argument("--config", type=Path, required=True, help="a workflow config")
    estimate.add_argument("--cost", type=Path, required=True,
                          help="cost.csv of an accuracy report (the calibration)")


def limits_path(probes: Path) -> Path:
    return probes.with_name(f"{probes.stem}_limits.csv")


def main(args: argparse.Namespace) -> None:
    {"stability": run_stability, "report": run_report, "estimate": run_estimate}[args.action](args)


def run_stability(args: argparse.Namespace) -> None:
    from biaxial.accuracy.settings import StabilitySettings
    from biaxial.accuracy.stability import LIMIT_COLUMNS, PROBE_COLUMNS, stability_map
    from biaxial.accuracy.study import read_manifest
    from biaxial.accuracy.tablefiles import write_rows

    manifest = read_manifest(args.manifest)
    stability = dict(manifest["stability"])
    stability["dt_fractions"] = tuple(stability["dt_fractions"])
    p = manifest["points"][manifest["baseline"]]
    limits, probes = stability_map(p, StabilitySettings(**stability))
    write_rows(probes, args.out, PROBE_COLUMNS)
    write_rows(limits, limits_path(args.out), LIMIT_COLUMNS)
    summary = "; ".join(f"{r['system']} {r['damping']}: stable <= {r['largest_stable']:.3g}, "
                        f"accurate <= {r['largest_accurate']:.3g}" for r in limits)
    print(f"biaxial accuracy stability: {args.out} ({len(probes)} probes): {summary}")


def run_report(args: argparse.Namespace) -> None:
    from biaxial.accuracy import charts, study
    from biaxial.accuracy.analysis import analyse
    from biaxial.accuracy.costs import estimated_seconds
    from biaxial.accuracy.recommend import knob_options, recommend
    from biaxial.accuracy.report import render
    from biaxial.accuracy.tablefiles import read_rows, write_rows
    from biaxial.files import write_text

    manifest = study.read_manifest(args.manifest)
    probes = read_rows(args.stability, ("system", "damping", "dt_fraction", "stable", "error"))
    limits = read_rows(limits_path(args.stability), ("system", "damping", "largest_stable"))
    results = analyse(manifest, args.points_dir)
    baseline_cost = next(r for r in results.cost if r["point"] == manifest["baseline"])
    rate, per_job = baseline_cost["ns_per_particle_step"], baseline_cost["seconds_per_job"]
    best = recommend(knob_options(results.deviations, results.cost, manifest),
                     manifest["points"][manifest["baseline"]], manifest["candidate_realizations"],
                     results.constants, manifest["targets"], rate, baseline_cost["prepare_time_s"],
                     per_job)
    paper = manifest["paper"]
    paper_seconds = estimated_seconds(paper["parameters"], paper["seeds"], rate,
                                      baseline_cost["prepare_time_s"], per_job)
    out = args.outdir
    for name in ("deviations", "curves", "cost", "statistics", "phi", "failures"):
        write_rows(getattr(results, name), out / f"{name}.csv",
                   ("kind", "point", "where", "cause") if name == "failures" else None)
    write_rows([{"knob": k, "value": v} for k, v in best["choice"].items()]
               + [{"knob": "realizations", "value": best["n_realizations"]}]
               + [{"knob": f"error {q}", "value": e} for q, e in best["errors"].items()]
               + [{"knob": "cpu_seconds", "value": best["cpu_seconds"]},
                  {"knob": "paper_cpu_seconds", "value": paper_seconds},
                  {"knob": "targets_met", "value": best["met"]}],
               out / "recommendation.csv", ("knob", "value"))
    axis = {k["name"]: study.knob_axis(k["parameter"])[0] for k in manifest["knobs"]}
    systematic = [k["name"] for k in manifest["knobs"]
                  if k["parameter"] in ("dt_fraction", "shear.duration", "isotropic.duration")]
    charts.error_vs_cost(results.deviations, results.cost, manifest["targets"], out)
    charts.curves_rms(results.curves, axis, out)
    charts.statistical_vs_systematic(results.statistics, results.constants, results.deviations,
                                     systematic, axis, out)
    charts.stability_map(probes, limits, out)
    write_text(render(results, limits, best, paper_seconds), out / "REPORT.md")
    choice = ", ".join(f"{k} = {v:g}" for k, v in best["choice"].items())
    print(f"biaxial accuracy report: {out / 'REPORT.md'}; recommended ({'meets' if best['met'] else 'misses'}"
          f" the targets): {choice}, {best['n_realizations']} realizations, "
          f"{best['cpu_seconds'] / paper_seconds:.2g} x the paper's cost")


def run_estimate(args: argparse.Namespace) -> None:
    import yaml

    from biaxial import points
    from biaxial.accuracy.costs import estimated_seconds
    from biaxial.accuracy.tablefiles import read_rows
    from biaxial.errors import InputFileError

    try:
        config = yaml.safe_load(args.config.read_text())
    except (OSError, yaml.YAMLError) as exc:
        raise InputFileError(f"config {str(args.config)!r} cannot be read ({exc})") from None
    rows = read_rows(args.cost, ("ns_per_particle_step", "seconds_per_job", "prepare_time_s"))
    rate, per_job = rows[0]["ns_per_particle_step"], rows[0]["seconds_per_job"]
    prepare_time = max(r["prepare_time_s"] for r in rows)
    found, _ = points.expand_studies(config["parameters"] or {}, config["studies"])
    seeds = len(points.seed_list(config["seeds"]))
    total = sum(estimated_seconds(p, seeds, rate, prepare_time, per_job) for p in found.values())
    print(f"biaxial accuracy estimate: {args.config}: {len(found)} points x {seeds} "
          f"realizations, about {total / 3600:.3g} CPU hours ({rate:.3g} ns per particle-step, "
          f"{per_job:.3g} s per job, preparations of {prepare_time:.3g} s simulated; Python "
          "start-up and I/O not included)")
