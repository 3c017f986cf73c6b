"""The reduced accuracy study end to end: `snakemake accuracy` with config/accuracy-quick.yaml
(dynamic and quasi-static points on shared packings), then its report, pairing, cost model
against the measured benchmark files, and the database rows."""

from __future__ import annotations

import math
import statistics
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from biaxial.accuracy import database, plan
from biaxial.accuracy.costs import SAMPLING_S, measured_cpu, read_benchmark
from biaxial.accuracy.study import read_manifest
from biaxial.accuracy.tablefiles import read_rows

REPO = Path(__file__).resolve().parents[2]


@pytest.fixture(scope="module")
def quick(tmp_path_factory) -> Path:
    workdir = tmp_path_factory.mktemp("accuracy-quick")
    cmd = [sys.executable, "-m", "snakemake", "accuracy", "--cores", "2", "-s",
           str(REPO / "Snakefile"), "-d", str(workdir), "--configfile",
           str(REPO / "config" / "accuracy-quick.yaml")]
    result = subprocess.run(cmd, capture_output=True, text=True, timeout=1500, cwd=workdir)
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


def test_quasistatic_runs_compare_sample_by_sample_with_the_dynamic_ones(quick):
    manifest = read_manifest(quick / "study.yaml")
    qs = manifest["points"][manifest["quasistatic"]]
    base = manifest["points"][manifest["baseline"]]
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


def test_cost_model_against_the_measured_benchmark_files(quick):
    manifest = read_manifest(quick / "study.yaml")
    workdir = quick.parents[1]
    cost = {r["point"]: r for r in read_rows(quick / "cost.csv")}
    errors = []
    jobs: dict[str, float] = {}  # every job once (shared packings), measured or modelled
    for pid, entry in manifest["points"].items():
        for stage in ("prepare", "isotropic", "shear"):
            model = cost[pid][f"{stage}_model_s"]
            measured = []
            for path in entry["files"][f"bench_{stage}"]:
                cpu = measured_cpu(read_benchmark(workdir / path))
                if math.isfinite(cpu):
                    measured.append(cpu)
                jobs[path] = cpu if math.isfinite(cpu) else model
            if measured:
                # Snakemake records the CPU time of its last sample, one sample every
                # SAMPLING_S: a job's true CPU time lies within SAMPLING_S / 2 of measured_cpu
                # (the middle of that interval), which is half of a one-second job. The model's
                # error is its distance from that interval of the mean over seeds.
                middle = statistics.mean(measured)
                low, high = middle - SAMPLING_S / 2, middle + SAMPLING_S / 2
                errors.append(max(low - model, model - high, 0.0) / low)
    assert len(errors) >= len(manifest["points"])  # most stages were measured
    # The reduced study's jobs last 0.5-2.5 s, sampled in steps of 0.5 s on a shared machine:
    # the typical stage is modelled to 15 %, nine in ten to 40 % (a stray slow job can put
    # one or two stages beyond that).
    assert statistics.median(errors) < 0.15
    assert sum(error < 0.4 for error in errors) >= 0.9 * len(errors)
    # the plan (the planning rates: the full study's calibration) against what the jobs took
    # (1.2 measured on an idle machine)
    planned = plan.study_cost(manifest)["total_s"]
    assert 0.8 < planned / sum(jobs.values()) < 3.0


def test_database_rows_of_the_quick_study(quick):
    columns, rows = database.rows(quick)
    manifest = read_manifest(quick / "study.yaml")
    expected = sum(len(k["points"]) for k in manifest["knobs"]) * 5
    assert len(rows) == expected
    meets = columns.index("meets_target")
    assert {r[meets] for r in rows} <= {0, 1, None}
