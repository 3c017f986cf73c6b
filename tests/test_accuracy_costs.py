"""Cost estimates: steps of a realization, and the CPU time of a whole config."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from biaxial import params
from biaxial.accuracy.costs import calibrate, estimated_seconds, estimated_steps
from biaxial.accuracy.tablefiles import write_rows
from cli_runner import run_cli

REPO = Path(__file__).resolve().parents[1]


def test_steps_of_the_papers_realization():
    p = params.defaults()
    dt = params.time_step(p)  # 1.3e-5 s
    expected = math.ceil(0.32 / dt) + math.ceil(1.6 / dt) + 0.5 / dt
    assert estimated_steps(p, prepare_time=0.5) == pytest.approx(expected)
    assert expected == pytest.approx((0.32 + 1.6 + 0.5) / 1.3e-5, rel=0.02)
    # 100 ns per particle-step, 1000 discs, 100 realizations, 2 s per job (3 jobs each)
    assert estimated_seconds(p, 100, 100.0, 0.5) == pytest.approx(1e-7 * 1000 * expected * 100)
    assert estimated_seconds(p, 100, 100.0, 0.5, 2.0) == pytest.approx(
        1e-7 * 1000 * expected * 100 + 600.0)


def test_calibration_recovers_rate_and_fixed_cost():
    work = np.array([1e6, 2e6, 4e6, 8e6])
    assert calibrate(work, 150e-9 * work + 0.8) == pytest.approx((150.0, 0.8))
    # a negative intercept is not a cost: refitted through the origin
    rate, per_job = calibrate(work, 150e-9 * work - 0.1)
    assert per_job == 0.0 and rate < 150.0


def test_estimate_command_counts_every_point_and_seed(tmp_path, monkeypatch, capsys):
    cost = tmp_path / "cost.csv"
    write_rows([{"point": "a", "ns_per_particle_step": 100.0, "seconds_per_job": 0.0,
                 "prepare_time_s": 0.5}], cost)
    code = run_cli(monkeypatch, ["accuracy", "estimate", "--config",
                                 str(REPO / "config" / "accuracy.yaml"), "--cost", str(cost)])
    assert code == 0
    out = capsys.readouterr().out
    assert "18 points x 100 realizations" in out  # 1 + 4 + 7 + 4 + 2 (baseline shared)
    hours = float(out.split("about ")[1].split(" CPU hours")[0])
    # the slowest ramp alone: 100 x 1000 discs x (7.8 + 78 + 0.5) s / 1.3e-5 s x 100 ns = 18 h
    assert 18 < hours < 100
