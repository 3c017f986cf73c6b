"""``biaxial accuracy report`` end to end on a synthetic study of known errors: run files made
from the model plus noise shared by the points (shared packings), each recording a known CPU
time, the report's tables, charts and database rows."""

from __future__ import annotations

import dataclasses
import math
import sqlite3

import pytest
from planning import STUDY_RATES, rates_file

from biaxial import params
from biaxial.accuracy import plan, presentation
from biaxial.accuracy.analysis import realizations_needed
from biaxial.accuracy.execution import LIMIT_COLUMNS, PROBE_COLUMNS
from biaxial.accuracy.presentation import read_rows
from biaxial.files import write_netcdf, write_text
from biaxial.report.tables import write_csv
from cli_runner import run_cli
from synthetic_ensembles import TRUE_PARAMETERS, model_ensemble

SEEDS = [1, 2, 3, 4, 5, 6]
CONFIG = {
    "parameters": {}, "seeds": SEEDS, "studies": {"paper": {}},
    "accuracy": {"label": "synthetic", "n_bootstrap": 40,
                 "knobs": {"rate": {"inertial_numbers": [1e-2]},
                           "lr": {"method": "linear_response", "parameter": "n_particles",
                                  "values": [500]}}},
}
STEPS = {"prepare": 50_000, "isotropic": 20_000, "shear": 100_000, "moduli": 600}
SOFTER = 0.995  # the synthetic linear response's 2B over the model's


def cpu(steps: float, n_particles: int = 1000) -> float:
    """Synthetic CPU time of a job: 50 ns per particle-step and 1.5 s per job."""
    return 5e-8 * steps * n_particles + 1.5


def write_point(files, p, parameters, quasistatic, fast=False):
    import xarray as xr

    for i, seed in enumerate(SEEDS if "moduli" in files else ()):
        write_netcdf(xr.Dataset({"B": SOFTER * TRUE_PARAMETERS.B + 10.0 * (i - 2.5),
                                 "G": TRUE_PARAMETERS.G + 30.0 * (i - 2.5)},
                                attrs={**p, "seed": seed, "protocol": "moduli",
                                       "n_steps": STEPS["moduli"], "wall_seconds": 1.0,
                                       "cpu_seconds": cpu(STEPS["moduli"], p["n_particles"])}),
                     files["moduli"][i])
    for protocol in ("isotropic", "shear") if "shear" in files else ():
        ensemble = model_ensemble(protocol, parameters, n_realizations=len(SEEDS), seeds=SEEDS,
                                  seed=7 if protocol == "shear" else 3,  # the same noise
                                  stress_noise=0.5, anisotropy_noise=1e-3)
        steps = STEPS[protocol] * (3 if quasistatic else 0.1 if fast else 1)
        for i, seed in enumerate(SEEDS):
            run = ensemble.isel(realization=i).drop_vars("seed")
            run = run[[v for v in run.data_vars if not v.endswith(("_mean", "_std"))]]
            run.attrs = {**p, "seed": seed, "protocol": protocol, "n_steps": steps,
                         "wall_seconds": 1.0, "cpu_seconds": cpu(steps)}
            write_netcdf(run, files[protocol][i])
    for i, _ in enumerate(SEEDS):
        write_netcdf(xr.Dataset(attrs={"n_steps": STEPS["prepare"], "wall_seconds": 1.0,
                                       "cpu_seconds": cpu(STEPS["prepare"], p["n_particles"]),
                                       "time": 0.5}),
                     files["packing"][i])


def test_report_finds_the_known_errors_and_writes_everything(tmp_path, monkeypatch, capsys):
    def namer(kind, point, group, seed):
        return str(tmp_path / "files" / point / kind / f"seed{seed}")

    study_plan = plan.build_study_plan(plan.from_config(CONFIG), {}, namer)
    baseline, quasistatic = study_plan["baseline"], study_plan["quasistatic"]
    knob, lr_knob = study_plan["knobs"]
    fast = next(e["point"] for e in knob["points"] if not e["baseline"])
    larger = next(e["point"] for e in lr_knob["points"] if not e["baseline"])
    assert knob["reference"] == quasistatic
    truth = {quasistatic: TRUE_PARAMETERS,
             baseline: dataclasses.replace(TRUE_PARAMETERS, B=1.004 * TRUE_PARAMETERS.B),
             fast: dataclasses.replace(TRUE_PARAMETERS, s_max=1.3 * TRUE_PARAMETERS.s_max),
             larger: None}
    for pid, entry in study_plan["points"].items():
        write_point(entry["files"], entry["parameters"], truth[pid], pid == quasistatic,
                    pid == fast)
    study_plan_path = tmp_path / "accuracy" / "study.yaml"
    write_text(plan.study_plan_text(study_plan), study_plan_path)
    probes = tmp_path / "accuracy" / "stability.csv"
    write_csv(PROBE_COLUMNS, [{"system": "two discs", "damping": "damped", "dt_fraction": f, "stable": f < 0.5,
                               "error": f if f < 0.5 else float("nan"), "cause": "" if f < 0.5 else "boom"}
                              for f in (0.01, 0.1, 1.0)], probes)
    write_csv(LIMIT_COLUMNS, [{"system": "two discs", "damping": "damped", "largest_stable": 0.1,
                               "smallest_unstable": 1.0, "largest_accurate": 0.01, "smallest_inaccurate": 0.1,
                               "tolerance": 0.01, "cause": "boom"}],
              tmp_path / "accuracy" / "stability_limits.csv")
    out = tmp_path / "accuracy"
    code = run_cli(monkeypatch, ["accuracy", "report", "--plan", str(study_plan_path),
                                 "--stability", str(probes), "--outdir", str(out), "--rates",
                                 str(rates_file(tmp_path / "rates.json"))])
    assert code == 0
    # the plan at the given rates against the jobs' known CPU time: every job measured
    found = plan.plan_accuracy(study_plan, read_rows(out / "cost.csv"), STUDY_RATES)
    # three jobs per realization of a point's ramps, two of its linear response
    n_ramps = sum(plan.RAMPS in e["methods"] for e in study_plan["points"].values())
    n_linear = sum(plan.LINEAR_RESPONSE in e["methods"] for e in study_plan["points"].values())
    assert found["n_jobs"] == (3 * n_ramps + 2 * n_linear) * len(SEEDS)
    assert plan.accuracy_text(found) in capsys.readouterr().out
    paper = {r["quantity"]: r for r in read_rows(out / "paper_error.csv")}
    assert paper["2B"]["deviation"] == pytest.approx(0.004, abs=1e-3)
    assert paper["2B"]["within_target"] is True and paper["2B"]["resolved"] is True
    every_total = read_rows(out / "totals.csv")
    totals = {(r["point"], r["quantity"]): r for r in every_total
              if r["method"] != plan.LINEAR_RESPONSE}
    linear = {(r["point"], r["quantity"]): r for r in every_total
              if r["method"] == plan.LINEAR_RESPONSE}
    # the linear response: 2B 0.5 % below the model (against the quasi-static fit of the
    # model's curves), 2G·S0 the packings' mean 2G against the fit's secant over its window;
    # nothing of the critical state
    reference_2G = next(r["reference_value"] for r in read_rows(out / "deviations.csv")
                        if r["method"] == plan.LINEAR_RESPONSE and r["quantity"] == "2G_S0")
    for pid in (baseline, larger):
        assert linear[(pid, "2B")]["total"] == pytest.approx(SOFTER - 1, abs=3e-3)
        assert linear[(pid, "2G_S0")]["total"] == pytest.approx(
            2 * TRUE_PARAMETERS.G / reference_2G - 1, rel=1e-9)
        assert math.isnan(linear[(pid, "s_max")]["total"])
    fast_s_max = totals[(fast, "s_max")]
    assert fast_s_max["total"] == pytest.approx(0.3, abs=0.02)
    assert fast_s_max["meets_target"] is False
    assert totals[(baseline, "s_max")]["meets_target"] is True
    # the reference's own error is bounded only by a coarser quasi-static setting (none here)
    assert totals[(quasistatic, "2B")]["total"] == 0.0
    assert math.isnan(totals[(quasistatic, "2B")]["upper"])
    assert totals[(quasistatic, "2B")]["meets_target"] is False
    cost_rows = read_rows(out / "cost.csv")
    cost = {r["point"]: r for r in cost_rows if r["method"] != plan.LINEAR_RESPONSE}
    # the linear response's realization: its packing and one moduli job
    (lr_cost,) = [r for r in cost_rows if r["point"] == larger]
    assert lr_cost["method"] == plan.LINEAR_RESPONSE
    assert lr_cost["per_realization_s"] == pytest.approx(cpu(STEPS["prepare"], 500)
                                                         + cpu(STEPS["moduli"], 500))
    assert math.isnan(lr_cost["shear_s"])
    # three jobs, each the CPU time its file records
    expected = cpu(STEPS["prepare"]) + cpu(STEPS["isotropic"]) + cpu(STEPS["shear"])
    assert cost[baseline]["per_realization_s"] == pytest.approx(expected)
    assert cost[quasistatic]["per_realization_s"] == pytest.approx(
        cpu(STEPS["prepare"]) + cpu(3 * STEPS["isotropic"]) + cpu(3 * STEPS["shear"]))
    assert cost[baseline]["ns_per_particle_step"] == pytest.approx(50.0, rel=1e-6)
    cheapest = {r["target"]: r for r in read_rows(out / "cheapest.csv")}
    # 2B: the linear response meets it, for the packings its statistics take; the cheapest
    # of every setting and method wins; its 2G·S0 (the tangent) misses the fitted secant's
    # target; every target: the paper's ramp
    lr_2B = linear[(larger, "2B")]
    assert lr_2B["meets_target"] is True
    assert lr_2B["cpu_to_target_s"] == pytest.approx(lr_cost["per_realization_s"] * realizations_needed(
        lr_2B["upper"], 0.01, lr_2B["c"], 500))
    assert cheapest["2B"]["cpu_s"] == pytest.approx(min(
        r["cpu_to_target_s"] for r in every_total if r["quantity"] == "2B" and r["meets_target"]))
    assert linear[(baseline, "2G_S0")]["meets_target"] is False
    assert cheapest["2G·S0"]["method"] != plan.LINEAR_RESPONSE
    assert cheapest["all"]["point"] == baseline and cheapest["all"]["seeds"] >= 1
    assert cheapest["all"]["speed_up"] == pytest.approx(100 / cheapest["all"]["seeds"])
    report = (out / "REPORT.md").read_text()
    for heading in ("## The paper's settings against the quasi-static limit",
                    "## Cheapest settings meeting each target", "## Rate dependence",
                    "## Pairing", "## Stability maps", "## Where the methods fail"):
        assert heading in report
    for name in ("error_vs_cost", "rate_dependence", "stability_map"):
        assert (out / f"{name}.png").stat().st_size > 0
    columns, rows = presentation.database_rows(out)
    assert columns[:6] == ["knob", "point", "label", "value", "method", "n_particles"]
    with sqlite3.connect(":memory:") as con:
        con.execute(presentation.DATABASE_CREATE)
        con.executemany(f"INSERT INTO accuracy VALUES ({', '.join('?' * len(columns))})", rows)
        (count,) = con.execute("SELECT COUNT(*) FROM accuracy WHERE knob = 'rate'").fetchone()
        (meets,) = con.execute("SELECT meets_target FROM accuracy WHERE point = ? AND "
                               "quantity = 's_max'", (fast,)).fetchone()
    assert count == 2 * 5 and meets == 0
    with sqlite3.connect(":memory:") as con:
        con.execute(presentation.DATABASE_CREATE)
        con.executemany(f"INSERT INTO accuracy VALUES ({', '.join('?' * len(columns))})", rows)
        found = con.execute("SELECT n_particles, quantity, status FROM accuracy WHERE method = "
                            "'linear_response' AND point = ? ORDER BY quantity", (larger,)).fetchall()
        (I_fast,) = con.execute("SELECT DISTINCT I_shear FROM accuracy WHERE point = ?",
                                (fast,)).fetchone()
    assert found == [(500, q, "ok" if q in ("2B", "2G_S0") else "not given by the method")
                     for q in sorted(plan.QUANTITIES)]
    assert I_fast == pytest.approx(1e-2)
    assert all(math.isfinite(r[columns.index("cost")]) for r in rows)
    assert params.validate(study_plan["points"][fast]["parameters"])["shear.duration"] < 0.1
