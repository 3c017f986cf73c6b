"""Cost model: calibration from benchmark files, steps of a realization, the study's plan."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from snakemake.benchmark import BENCHMARK_INTERVAL_SHORT

from biaxial import params
from biaxial.accuracy.costs import (
    SAMPLING_S,
    calibrate,
    estimated_seconds,
    estimated_steps,
    measured_cpu,
    quasistatic_increments,
    read_benchmark,
)
from biaxial.dem import scales
from cli_runner import run_cli

REPO = Path(__file__).resolve().parents[2]


def test_benchmark_files_are_read_and_missing_ones_are_none(tmp_path):
    path = tmp_path / "bench.tsv"
    path.write_text("s\th:m:s\tmax_rss\tmax_vms\tmax_uss\tmax_pss\tio_in\tio_out\tmean_load"
                    "\tcpu_time\n3.5\t0:00:03\t200\t300\t150\t160\t0\t1\t40.0\t2.25\n")
    assert read_benchmark(path) == {"s": 3.5, "cpu_time": 2.25}
    assert read_benchmark(tmp_path / "absent.tsv") is None
    assert measured_cpu(read_benchmark(path)) == 2.25 + SAMPLING_S / 2  # the interval's middle
    assert SAMPLING_S == BENCHMARK_INTERVAL_SHORT  # Snakemake's own
    # Snakemake samples every 30 s after the first 15 s: a longer job's cpu_time misses its end
    assert math.isnan(measured_cpu({"s": 23.4, "cpu_time": 6.4}))
    assert math.isnan(measured_cpu(None))


def test_calibration_recovers_rate_and_fixed_cost():
    work = np.array([1e6, 2e6, 4e6, 8e6])
    assert calibrate(work, 150e-9 * work + 0.8) == pytest.approx((150.0, 0.8))
    rate, per_job = calibrate(work, 150e-9 * work - 0.1)  # no negative fixed cost
    assert per_job == 0.0 and rate < 150.0


def test_steps_of_the_papers_realization():
    p = params.defaults()
    dt = scales.time_step(p)  # 1.3e-5 s
    steps = estimated_steps(p, prepare_steps=60_000)
    assert steps["isotropic"] == math.ceil(0.32 / dt - 1e-9)
    assert steps["shear"] == math.ceil(1.6 / dt - 1e-9)
    assert steps["shear"] == pytest.approx(122_800, rel=0.01)  # the README's measured run
    halved = estimated_steps(params.validate({"dt_fraction": 0.01}), 60_000)
    assert halved["shear"] == pytest.approx(2 * steps["shear"], rel=1e-4)
    assert halved["prepare"] == steps["prepare"]  # the preparation keeps its own step
    # 1000 discs at 26 ns per particle-step + 0.95 s per job: about 4.1 s for the shear ramp,
    # which the full accuracy study measured at 4.0 CPU s (20 seeds)
    assert estimated_seconds(p, ("shear",)) == pytest.approx(26e-9 * 1000 * steps["shear"] + 0.95)
    assert 3.6 < estimated_seconds(p, ("shear",)) < 4.4


def test_quasistatic_increments_follow_the_sample_strains():
    p = params.validate({"loading": "quasistatic", "quasistatic.strain_step": 1e-4})
    # isotropic: every sample interval (at most 7.9e-5) is one increment
    assert quasistatic_increments(p, "isotropic") == 200
    # shear: gamma 0.1 in pieces of at most 1e-4, cut at 201 half-cosine samples
    assert 1000 <= quasistatic_increments(p, "shear") <= 1000 + 200
    coarse = params.validate({**p, "quasistatic.strain_step": 4e-4})
    assert quasistatic_increments(coarse, "shear") < 0.4 * quasistatic_increments(p, "shear")
    # the minimiser at its defaults (2e-4, 1e-5) measured 2.25 x the dynamic shear ramp's CPU
    # time and 3.03 x its steps; planned in between, at the dynamic method's planning rate
    default = params.validate({"loading": "quasistatic"})
    ratio = (estimated_seconds(default, ("shear",))
             / estimated_seconds(params.defaults(), ("shear",)))
    assert 2.2 < ratio < 3.1
    tight = params.validate({"loading": "quasistatic", "quasistatic.force_tol": 1e-6})
    assert estimated_steps(tight)["shear"] > estimated_steps(default)["shear"]


def test_plan_command_prints_seeds_and_budget(monkeypatch, capsys):
    code = run_cli(monkeypatch, ["accuracy", "plan", "--config",
                                 str(REPO / "config" / "accuracy.yaml")])
    assert code == 0
    out = capsys.readouterr().out
    assert "rate" in out and "seeds would reach it" in out
    total = float(out.split("about ")[1].split(" CPU s")[0])
    assert 2000 < total < 7000
