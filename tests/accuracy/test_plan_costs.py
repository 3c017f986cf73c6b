"""Cost model: calibration from benchmark files, steps of a realization, the study's plan."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from planning import STUDY_RATES, rates_file

from biaxial import params
from biaxial.accuracy import plan
from biaxial.accuracy.analysis import calibrate
from biaxial.accuracy.plan import (
    QUASISTATIC_EVALUATIONS,
    QUASISTATIC_INCREMENT_EXPONENTS,
    STAGES,
    PlanningRates,
    estimated_seconds,
    estimated_steps,
    quasistatic_increments,
)
from biaxial.dem import scales
from biaxial.files import read_netcdf, read_yaml_mapping
from cli_runner import run_cli

REPO = Path(__file__).resolve().parents[2]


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
    halved = estimated_steps(params.validate({"dt_fraction": 0.01}), 60_000)
    assert halved["shear"] == pytest.approx(2 * steps["shear"], rel=1e-4)
    assert halved["prepare"] == steps["prepare"]  # the preparation keeps its own step


RATES = PlanningRates(ns_per_particle_step=30.0, ns_per_evaluation=45.0, seconds_per_job=0.8)


def test_estimated_seconds_are_the_rates_times_the_work_plus_a_fixed_cost_per_job():
    dynamic = params.defaults()
    quasistatic = params.validate({"loading": "quasistatic"})
    for p in (dynamic, quasistatic):
        steps = estimated_steps(p)
        # the preparation and the dynamic ramps at the step's rate, the minimiser at its own
        ramp_rate = 45.0 if p["loading"] == "quasistatic" else 30.0
        for stage, rate in (("prepare", 30.0), ("isotropic", ramp_rate), ("shear", ramp_rate)):
            assert estimated_seconds(p, RATES, (stage,)) == pytest.approx(
                rate * 1e-9 * 1000 * steps[stage] + 0.8, rel=1e-12)
        assert estimated_seconds(p, RATES) == pytest.approx(
            sum(estimated_seconds(p, RATES, (stage,)) for stage in STAGES), rel=1e-12)


def test_quasistatic_increments_follow_the_sample_strains():
    p = params.validate({"loading": "quasistatic", "quasistatic.strain_step": 1e-4})
    # isotropic: every sample interval (at most 7.9e-5) is one increment
    assert quasistatic_increments(p, "isotropic") == 200
    # shear: gamma 0.1 in pieces of at most 1e-4, cut at 201 half-cosine samples
    assert 1000 <= quasistatic_increments(p, "shear") <= 1000 + 200
    coarse = params.validate({**p, "quasistatic.strain_step": 4e-4})
    assert quasistatic_increments(coarse, "shear") < 0.4 * quasistatic_increments(p, "shear")
    # at force_tol 1e-5 an increment of the defaults' mean size plans QUASISTATIC_EVALUATIONS
    # force evaluations, a larger one more, as its mean strain to the protocol's exponent, so
    # that fewer, larger increments cost less in all; each tenfold tighter tolerance 20 % more
    default = params.validate({"loading": "quasistatic"})
    assert estimated_steps(default)["shear"] == pytest.approx(
        quasistatic_increments(default, "shear") * QUASISTATIC_EVALUATIONS["shear"], rel=1e-12)
    fine, large = (estimated_steps(q)["shear"] / quasistatic_increments(q, "shear")
                   for q in (p, coarse))
    mean_ratio = quasistatic_increments(p, "shear") / quasistatic_increments(coarse, "shear")
    assert large / fine == pytest.approx(mean_ratio ** QUASISTATIC_INCREMENT_EXPONENTS["shear"],
                                         rel=1e-12)
    assert estimated_steps(coarse)["shear"] < estimated_steps(p)["shear"]
    tight = params.validate({"loading": "quasistatic", "quasistatic.force_tol": 1e-6})
    assert estimated_steps(tight)["shear"] == pytest.approx(
        1.2 * estimated_steps(default)["shear"], rel=1e-12)


def test_plan_command_prints_seeds_and_the_budget_at_the_given_rates(monkeypatch, capsys,
                                                                      tmp_path):
    config = REPO / "config" / "accuracy.yaml"
    code = run_cli(monkeypatch, ["accuracy", "plan", "--config", str(config), "--rates",
                                 str(rates_file(tmp_path / "rates.json")), "--measured",
                                 str(tmp_path / "absent.csv")])
    assert code == 0
    out = capsys.readouterr().out
    assert "rate" in out and "seeds would reach it" in out
    total = float(out.split("about ")[1].split(" CPU s")[0])
    expected = plan.study_cost(study_plan_of(config), STUDY_RATES)["total_s"]
    assert total == round(expected)
    wall = float(out.split("CPU s, ")[1].split(" min of wall time on 2 cores")[0])
    expected_wall = plan.study_cost(study_plan_of(config), STUDY_RATES)["wall_s"] / 60
    assert wall == pytest.approx(expected_wall, rel=5e-3)
    assert "planning rates: 26 ns per particle-step" in out and "measured given" in out
    assert "no measured jobs of this study" in out


def study_plan_of(config: Path) -> dict:
    loaded = read_yaml_mapping(config, "config")
    return plan.build_study_plan(plan.from_config(loaded), loaded.get("fit") or {})


def test_plan_accuracy_compares_the_measured_jobs_with_their_plan():
    study_plan = study_plan_of(REPO / "config" / "accuracy-quick.yaml")
    first, second = list(study_plan["points"])[:2]
    rows = [{"point": first, "n_realizations": 4, "prepare_s": 2.0, "isotropic_s": 1.0,
             "shear_s": math.nan},  # one shear job not measured: that stage is left out
            {"point": second, "n_realizations": 3, "prepare_s": math.nan,
             "isotropic_s": math.nan, "shear_s": 5.0},
            {"point": "not-in-this-study", "n_realizations": 9, "prepare_s": 1.0,
             "isotropic_s": 1.0, "shear_s": 1.0}]
    found = plan.plan_accuracy(study_plan, rows, RATES)

    def planned(point, stage):
        return estimated_seconds(study_plan["points"][point]["parameters"], RATES, (stage,))

    assert found["n_jobs"] == 4 + 4 + 3
    assert found["measured_s"] == pytest.approx(4 * 2.0 + 4 * 1.0 + 3 * 5.0)
    assert found["planned_s"] == pytest.approx(4 * planned(first, "prepare")
                                               + 4 * planned(first, "isotropic")
                                               + 3 * planned(second, "shear"))
    assert found["planned_over_measured"] == pytest.approx(found["planned_s"] / found["measured_s"])
    assert plan.plan_accuracy(study_plan, rows[2:], RATES) is None
    assert "planned / measured" in plan.accuracy_text(found)


def no_job(repeats: int) -> float:
    """A job-cost measurer the planner must not call in these tests (they replace its bench)."""
    raise AssertionError("the job cost was measured")


def test_the_rates_are_measured_once_per_machine_and_then_read(monkeypatch, tmp_path):
    measured = []

    def bench(job_seconds):
        assert job_seconds is no_job  # the caller's job-cost measurer, passed on
        measured.append(RATES)
        return RATES

    monkeypatch.setattr(plan, "measure_rates", bench)
    path = tmp_path / "cache" / "rates.json"
    rates, source = plan.machine_rates(no_job, path)
    assert rates == RATES and len(measured) == 1 and "measured now" in source
    rates, source = plan.machine_rates(no_job, path)  # read back, not measured
    assert rates == RATES and len(measured) == 1 and str(path) in source
    monkeypatch.setattr(plan, "machine_key", lambda: "another host | another CPU")
    plan.machine_rates(no_job, path)  # another machine: measured, beside the first one's entry
    assert len(measured) == 2 and len(json.loads(path.read_text())) == 2
    plan.machine_rates(no_job, path, recalibrate=True)
    assert len(measured) == 3
    path.write_text("{not json")  # a broken cache is measured anew and rewritten
    assert plan.machine_rates(no_job, path)[0] == RATES and len(measured) == 4
    assert json.loads(path.read_text())["another host | another CPU"]["seconds_per_job"] == 0.8


def test_rates_that_cannot_be_cached_are_still_measured(monkeypatch, tmp_path):
    monkeypatch.setattr(plan, "measure_rates", lambda job_seconds: RATES)
    (tmp_path / "a file").write_text("")
    rates, source = plan.machine_rates(no_job, tmp_path / "a file" / "rates.json")
    assert rates == RATES and "not cached" in source


def test_the_default_rates_file_is_in_the_user_cache(monkeypatch, tmp_path):
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path))
    assert plan.default_rates_file() == tmp_path / "biaxial" / "planning-rates.json"
    assert plan.machine_key().count(" | ") == 3


@pytest.fixture(scope="module")
def small_packing(tmp_path_factory):
    path = tmp_path_factory.mktemp("planned-increments") / "packing.nc"
    with pytest.MonkeyPatch.context() as monkeypatch:
        assert run_cli(monkeypatch, ["prepare", "--seed", "1", "--set", "n_particles=64",
                                     "--out", str(path)]) == 0
    return path


@pytest.mark.parametrize(("protocol", "settings"), [
    ("shear", {"shear.strain": 0.002, "n_samples": 5}),  # up to 4 increments per interval
    ("isotropic", {"isotropic.strain": 0.003, "n_samples": 7,
                   "quasistatic.strain_step": 1.5e-4}),
])
def test_the_planned_increments_are_the_engines(small_packing, tmp_path, monkeypatch, protocol,
                                                 settings):
    p = params.validate({"n_particles": 64, "loading": "quasistatic", **settings})
    out = tmp_path / "run.nc"
    options = [item for key, value in {"loading": "quasistatic", **settings}.items()
               for item in ("--set", f"{key}={value}")]
    assert run_cli(monkeypatch, ["run", "--protocol", protocol, "--packing", str(small_packing),
                                 "--set", "n_particles=64", *options, "--out", str(out)]) == 0
    _, attrs = read_netcdf(out, "run")
    assert quasistatic_increments(p, protocol) == attrs["n_increments"]


def test_the_bench_takes_a_jobs_fixed_cost_from_its_caller():
    asked = []

    def job_seconds(repeats):
        asked.append(repeats)
        return 0.5

    rates = plan.measure_rates(job_seconds, repeats=1)
    assert asked == [1] and rates.seconds_per_job == 0.5
    assert math.isfinite(rates.ns_per_particle_step) and rates.ns_per_particle_step > 0
    assert math.isfinite(rates.ns_per_evaluation) and rates.ns_per_evaluation > 0


def test_a_jobs_fixed_cost_is_measured_by_running_biaxial_commands():
    from biaxial.commands.accuracy import job_seconds

    seconds = job_seconds(1)
    assert math.isfinite(seconds) and seconds > 0


def test_a_linear_response_costs_its_preparations_and_one_moduli_job_per_packing():
    config = {"parameters": {"n_particles": 200}, "seeds": 3,
              "accuracy": {"knobs": {"lr": {"method": "linear_response", "parameter": "n_particles",
                                            "values": [400]}}}}
    study_plan = plan.build_study_plan(plan.from_config(config), {})
    cost = plan.study_cost(study_plan, STUDY_RATES)
    big = params.validate({"n_particles": 400})
    base = params.validate({"n_particles": 200})
    # its study: the 400-disc packings and every packing's linear response (the baseline's
    # packings are the baseline study's), no ramps
    expected = 3 * (estimated_seconds(big, STUDY_RATES, ("prepare", plan.MODULI))
                    + estimated_seconds(base, STUDY_RATES, (plan.MODULI,)))
    assert cost["per_study_s"]["acc_lr"] == pytest.approx(expected)
    assert cost["n_moduli"] == 6 and cost["n_runs"] == 2 * 3 * 2  # baseline and quasi-static
    assert estimated_seconds(big, STUDY_RATES, (plan.MODULI,)) == pytest.approx(
        26e-9 * 400 * plan.MODULI_EVALUATIONS + 0.95)


def _best_split(chains: list[float], cores: int) -> float:
    """The least makespan of independent chains on ``cores`` cores, by trying every split."""
    import itertools

    return min(max(sum(c for c, k in zip(chains, split, strict=True) if k == core)
                   for core in range(cores))
               for split in itertools.product(range(cores), repeat=len(chains)))


@pytest.mark.parametrize("seed", range(6))
@pytest.mark.parametrize("cores", [1, 2, 3])
def test_the_planned_wall_time_is_within_four_thirds_of_the_best_schedule(seed, cores):
    chains = list(np.random.default_rng(seed).uniform(1.0, 100.0, 7))
    best = _best_split(chains, cores)
    wall = plan.wall_seconds(chains, cores)
    assert best * (1 - 1e-12) <= wall <= (4 / 3 - 1 / (3 * cores)) * best * (1 + 1e-12)
    assert wall >= max(sum(chains) / cores, max(chains)) * (1 - 1e-12)
