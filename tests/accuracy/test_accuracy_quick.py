"""The reduced accuracy study end to end: `snakemake accuracy` with config/accuracy-quick.yaml
(dynamic and quasi-static points on shared packings), then its report, pairing, cost table,
the planning rates it calibrated on this machine, and the database rows."""

from __future__ import annotations

import dataclasses
import json
import math
import os
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from biaxial.accuracy import analysis, plan, presentation
from biaxial.accuracy.plan import PlanningRates, read_study_plan
from biaxial.accuracy.presentation import read_rows

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    """The study run in a folder of its own, with a user cache of its own: the report
    calibrates the planning rates of this machine there (plan.machine_rates)."""
    workdir = tmp_path_factory.mktemp("accuracy-quick")
    cmd = [sys.executable, "-m", "snakemake", "accuracy", "--cores", "2", "-s",
           str(REPO / "Snakefile"), "-d", str(workdir), "--configfile",
           str(REPO / "config" / "accuracy-quick.yaml")]
    env = {**os.environ, "XDG_CACHE_HOME": str(workdir / "cache")}
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=1500, cwd=workdir,
                            env=env)
    assert result.returncode == 0, result.stderr[-3000:]
    return workdir / "results" / "accuracy"


def test_quick_study_writes_its_report_charts_and_tables(quick):
    report = (quick / "REPORT.md").read_text()
    assert "## The paper's settings against the quasi-static limit" in report
    for name in ("error_vs_cost", "rate_dependence", "stability_map", "minimiser_stability"):
        assert (quick / f"{name}.png").stat().st_size > 10_000
    paper = read_rows(quick / "paper_error.csv")
    assert [r["quantity"] for r in paper] == ["2B", "2G·S0", "s_max", "A_max/2B", "beta_A"]
    assert abs(paper[0]["deviation"]) < 0.02  # 2B barely depends on the ramp rate
    cheapest = read_rows(quick / "cheapest.csv")
    assert cheapest[-1]["target"] == "all"
    # the linear response of the packings: 2B and 2G·S0 against the quasi-static reference
    linear = [r for r in read_rows(quick / "totals.csv") if r["method"] == plan.LINEAR_RESPONSE]
    assert {r["n_particles"] for r in linear} == {100, 200}
    assert all(math.isfinite(r["total"]) == (r["quantity"] in ("2B", "2G_S0")) for r in linear)


def test_quasistatic_runs_compare_sample_by_sample_with_the_dynamic_ones(quick):
    study_plan = read_study_plan(quick / "study.yaml")
    qs = study_plan["points"][study_plan["quasistatic"]]
    base = study_plan["points"][study_plan["baseline"]]
    assert qs["parameters"]["loading"] == "quasistatic"
    assert qs["packing_group"] == base["packing_group"]
    workdir = quick.parents[1]
    for protocol, strain in (("isotropic", "eps_v"), ("shear", "gamma")):
        ours = xr.open_dataset(workdir / qs["files"][protocol][0])
        dynamic = xr.open_dataset(workdir / base["files"][protocol][0])
        assert ours.attrs["loading"] == "quasistatic" and ours.attrs["n_force_evaluations"] > 0
        np.testing.assert_allclose(ours[strain].values, dynamic[strain].values, rtol=1e-9,
                                   atol=1e-12)


def test_pairing_on_shared_packings_narrows_the_small_strain_intervals(quick):
    rows = [r for r in read_rows(quick / "deviations.csv")
            if r["knob"] in ("rate", "dt_fraction") and not r["is_reference"]
            and r["quantity"] in ("2B", "2G_S0") and r["width_unpaired"] > 0]
    assert rows and all(r["paired"] for r in rows)
    ratios = [r["width"] / r["width_unpaired"] for r in rows]
    assert statistics.median(ratios) < 0.5


def test_cost_table_and_the_machines_planning_rates(quick):
    """Every point's cost per realization is its measured one where every job was measured
    and the calibrated model's otherwise; the report calibrated this machine's planning
    rates (a short engine bench) and cached them, and the plan at those rates is compared
    with the measured jobs (a figure the report prints, not a bound: it is this machine's)."""
    study_plan = read_study_plan(quick / "study.yaml")
    cost = read_rows(quick / "cost.csv")
    assert {(r["point"], r["method"]) for r in cost} == {
        (pid, analysis.method(e["parameters"], how)) for pid, e in study_plan["points"].items()
        for how in e["methods"]}
    measured = 0
    for row in cost:
        how = plan.LINEAR_RESPONSE if row["method"] == plan.LINEAR_RESPONSE else plan.RAMPS
        stages = [row[f"{stage}_s"] for stage in analysis.setting_stages(how)]
        measured += sum(math.isfinite(s) for s in stages)
        assert row["model_per_realization_s"] == pytest.approx(
            sum(row[f"{stage}_model_s"] for stage in analysis.setting_stages(how)), rel=1e-9)
        assert row["model_per_realization_s"] > 0
        complete = all(math.isfinite(s) for s in stages)
        assert row["per_realization_s"] == pytest.approx(
            row["measured_per_realization_s"] if complete else row["model_per_realization_s"])
    assert measured >= len(study_plan["points"])  # most stages were measured
    (entry,) = json.loads((quick.parents[1] / "cache" / "biaxial" / "planning-rates.json")
                          .read_text()).values()
    rates = PlanningRates(**{k: v for k, v in entry.items() if k != "measured"})
    assert all(math.isfinite(v) and v > 0 for v in dataclasses.astuple(rates))
    found = plan.plan_accuracy(study_plan, cost, rates)
    assert found["n_jobs"] >= len(study_plan["points"]) and found["measured_s"] > 0
    log = quick.parents[1] / "results" / "logs" / "accuracy" / "report.log"
    assert plan.accuracy_text(found) in log.read_text()


def test_database_rows_of_the_quick_study(quick):
    columns, rows = presentation.database_rows(quick)
    study_plan = read_study_plan(quick / "study.yaml")
    expected = sum(len(k["points"]) for k in study_plan["knobs"]) * 5
    assert len(rows) == expected
    meets = columns.index("meets_target")
    assert {r[meets] for r in rows} <= {0, 1, None}
