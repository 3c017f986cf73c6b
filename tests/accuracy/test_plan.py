"""The accuracy study's configs, settings (schema), knob points, references and plan."""

from __future__ import annotations

import json
import math
from pathlib import Path

import jsonschema
import pytest
import yaml
from planning import STUDY_RATES

from biaxial import params
from biaxial.accuracy import plan
from biaxial.errors import ParameterError
from biaxial.params import points
from biaxial.vocabulary.protocols import PROTOCOLS
from biaxial.vocabulary.strain_paths import duration_at_inertial_number, peak_inertial_number
from cli_runner import run_cli

REPO = Path(__file__).resolve().parents[2]
FULL = REPO / "config" / "accuracy.yaml"
QUICK = REPO / "config" / "accuracy-quick.yaml"
BUDGET_WALL_S = 90 * 60.0  # the full study's budget on two cores


def load(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def study_plan_of(config: dict) -> dict:
    return plan.build_study_plan(plan.from_config(config), config.get("fit") or {})


def knob_values(study_plan: dict, name: str) -> list:
    (knob,) = [k for k in study_plan["knobs"] if k["name"] == name]
    return knob, [study_plan["points"][e["point"]]["parameters"] for e in knob["points"]]


@pytest.mark.parametrize("path", [FULL, QUICK], ids=["full", "quick"])
def test_configs_pass_the_workflow_and_accuracy_schemas(path):
    config = load(path)
    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    jsonschema.validate(config, schema)
    jsonschema.validate(config["accuracy"], plan.schema())
    plan.from_config(config)


def test_full_study_runs_at_the_papers_scale_and_spans_the_ranges():
    study_plan = study_plan_of(load(FULL))
    baseline = study_plan["points"][study_plan["baseline"]]["parameters"]
    assert baseline == params.defaults()  # the paper's settings, N = 1000
    knob, rate = knob_values(study_plan, "rate")
    inertial = sorted(peak_inertial_number("shear", p) for p in rate)
    assert inertial[0] == pytest.approx(1e-4, rel=1e-9) and inertial[-1] == pytest.approx(1e-2)
    assert knob["reference"] == study_plan["quasistatic"]
    for p in rate:  # both ramps at the same I, except the paper's own point
        numbers = {protocol: peak_inertial_number(protocol, p) for protocol in PROTOCOLS}
        if p != baseline:
            assert numbers["isotropic"] == pytest.approx(numbers["shear"], rel=1e-9)
    _, joint = knob_values(study_plan, "rate_dt")  # slower ramps at a larger step
    assert {p["dt_fraction"] for p in joint} == {0.1}
    assert len({plan.packing_group(p) for p in joint + rate}) == 1  # shared packings
    knob, values = knob_values(study_plan, "strain_step")
    assert len({p["quasistatic.strain_step"] for p in values}) == 3
    assert all(p["loading"] == "quasistatic" for p in values)
    # around the converged quasi-static reference, against its most careful value
    assert study_plan["quasistatic"] in [e["point"] for e in knob["points"]]
    reference = study_plan["points"][knob["reference"]]["parameters"]
    assert reference["quasistatic.strain_step"] == min(p["quasistatic.strain_step"] for p in values)
    # N x seeds for both methods: the paper's 1000 discs against 4000 and 16000
    sizes = {(p["n_particles"], p["loading"]) for name in ("n_particles", "n_particles_16000")
             for p in knob_values(study_plan, name)[1]}
    assert sizes == {(1000, "dynamic"), (4000, "dynamic"), (16000, "dynamic")}
    # the linear response on the same packings as the ramps of those sizes
    groups = {study_plan["points"][e["point"]]["packing_group"]
              for name in ("linear_response", "linear_response_16000")
              for e in knob_values(study_plan, name)[0]["points"]}
    ramps = {study_plan["points"][e["point"]]["packing_group"]
             for name in ("n_particles", "n_particles_16000")
             for e in knob_values(study_plan, name)[0]["points"]}
    assert groups == ramps and len(groups) == 3
    # the critical-state window: gamma to 0.3, s_max fitted over 0.06-0.24, the dynamic ramps
    # (the paper's peak rate among them) against the quasi-static method sheared as far
    paper_rate = peak_inertial_number("shear", baseline)
    knob, window = knob_values(study_plan, "window_03")
    assert {p["shear.strain"] for p in window} == {0.3}
    reference = study_plan["points"][knob["reference"]]
    assert reference["parameters"]["loading"] == "quasistatic"
    assert any(peak_inertial_number("shear", p) == pytest.approx(paper_rate, rel=0.01)
               for p in window if p["loading"] == "dynamic")
    for entry in knob["points"]:
        fit = study_plan["points"][entry["point"]]["fit"]
        assert (fit["plateau_end"] - fit["plateau_fraction"]) * 0.3 == pytest.approx(0.06)  # start
    qs = study_plan["points"][study_plan["quasistatic"]]
    assert len(qs["seeds"]) >= len(knob_values(study_plan, "rate")[0]["seeds"])


@pytest.mark.parametrize("path, budget, rest", [(FULL, BUDGET_WALL_S, 900.0),
                                                (QUICK, 150.0, 30.0)], ids=["full", "quick"])
def test_planned_wall_time_is_within_budget_at_the_full_studys_rates(path, budget, rest):
    """The configs are sized for their budget of wall time on two cores at the rates the full
    study calibrated (the planner's arithmetic on given rates: what another machine takes,
    it prints)."""
    cost = plan.study_cost(study_plan_of(load(path)), STUDY_RATES)
    # the jobs, leaving ``rest`` for the stability maps, the report and the workflow
    assert 0.3 * budget < cost["wall_s"] < budget - rest
    assert cost["total_s"] / 2 <= cost["wall_s"] * (1 + 1e-12)


def test_ramp_duration_inverts_the_inertial_number():
    p = params.defaults()
    duration = duration_at_inertial_number(3e-4, p["shear.strain"], p)
    p["shear.duration"] = duration
    assert peak_inertial_number("shear", p) == pytest.approx(3e-4, rel=1e-12)
    # T = strain (pi/2) / (I / (d_mean sqrt(rho/p0))), d_mean = r_min + r_max
    scale = (p["r_min"] + p["r_max"]) * math.sqrt(p["density"] / p["p0"])
    assert duration == pytest.approx(0.1 * math.pi / 2 * scale / 3e-4)
    assert peak_inertial_number("shear", params.defaults()) == pytest.approx(4.9e-4, rel=0.01)


def test_knob_studies_are_workflow_studies_with_their_own_seeds():
    config = load(FULL)
    made = plan.studies(plan.from_config(config))
    assert set(made) >= {"acc_baseline", "acc_quasistatic", "acc_rate", "acc_rate_dt"}
    found, members = points.expand_studies(config["parameters"], made)
    study_plan = study_plan_of(config)
    assert set(found) == set(study_plan["points"])  # the workflow's ids are the study plan's
    for name, ids in members.items():
        seeds = points.study_seeds(made[name], config["seeds"])
        for pid in ids:
            assert set(seeds) <= set(study_plan["points"][pid]["seeds"])
    knobs = config["accuracy"]["knobs"]
    assert points.study_seeds(made["acc_rate"], config["seeds"]) == list(range(1, knobs["rate"]["seeds"] + 1))
    assert points.study_seeds(made["acc_n_particles"], config["seeds"]) == list(range(1, knobs["n_particles"]["seeds"] + 1))


def test_each_knobs_reference():
    study_plan = study_plan_of(load(QUICK))
    knobs = {k["name"]: k for k in study_plan["knobs"]}
    p = {pid: e["parameters"] for pid, e in study_plan["points"].items()}
    dt = knobs["dt_fraction"]
    assert p[dt["reference"]]["dt_fraction"] == min(p[e["point"]]["dt_fraction"] for e in dt["points"])
    size = knobs["n_particles"]
    assert p[size["reference"]]["n_particles"] == 200
    prep = knobs["prepare"]
    assert p[prep["reference"]]["prepare.pressure_tol"] == 1e-4  # the last explicit point
    assert knobs["rate"]["reference"] == study_plan["quasistatic"]
    assert p[study_plan["quasistatic"]]["loading"] == "quasistatic"
    # the baseline is a point of every knob without fixed parameters (shared id)
    for name in ("rate", "dt_fraction", "n_particles", "prepare"):
        assert study_plan["baseline"] in [e["point"] for e in knobs[name]["points"]]


@pytest.mark.parametrize("change, message", [
    ({"knobs": {"dt": {"parameter": "dt", "values": [0.1], "reference": "smallest"}}},
     "'dt' is not a run parameter"),
    ({"knobs": {"dt": {"parameter": "dt_fraction", "values": [0.1], "reference": "least"}}},
     "knobs/dt/reference"),
    ({"knobs": {"dt": {"parameter": "dt_fraction", "values": [0.1]}}}, "say which value"),
    ({"knobs": {"rate": {"inertial_numbers": [1e-3], "values": [1]}}}, "knobs/rate"),
    ({"targets": {"G": 0.05}}, "'G' was unexpected"),
    ({"targets": {"2B": -1}}, "targets/2B"),
    ({"stability": {"dt_fraction": [0.1]}}, "'dt_fraction' was unexpected"),
    ({"seeds": 0}, "seeds"),
    ({"quasistatic": {"parameters": {"quasistatic.step": 1e-4}}}, "'quasistatic.step' is not"),
])
def test_bad_accuracy_blocks_name_the_key(change, message):
    config = load(QUICK)
    config["accuracy"].update(change)
    with pytest.raises(ParameterError, match=message.replace("(", r"\(")):
        plan.from_config(config)


def test_targets_default_to_the_studys_values():
    config = load(QUICK)
    config["accuracy"].pop("targets", None)
    targets = plan.from_config(config).targets
    assert targets == {"2B": 0.01, "2G_S0": 0.05, "s_max": 0.05, "A_max_over_2B": 0.10,
                       "beta_A": 0.10}


def test_planned_interval_width_follows_the_pilot_numbers():
    # 2B, unpaired: 2 x 1.96 x c x sqrt(2) / sqrt(10 x 1000)
    width = plan.interval_width("2B", 10, 1000, shared_packings=False)
    assert width == pytest.approx(2 * 1.959964 * plan.PILOT_CONSTANTS["2B"] * math.sqrt(2) / 100)
    paired = plan.interval_width("2B", 10, 1000, shared_packings=True)
    assert paired == pytest.approx(width * math.sqrt(1 - plan.PILOT_CORRELATION["2B"]))
    n = plan.seeds_for_width("s_max", 0.025, 1000, True)
    assert plan.interval_width("s_max", n, 1000, True) <= 0.025
    assert plan.interval_width("s_max", n - 1, 1000, True) > 0.025


PACKING = "results/packings/{prep}/seed{seed}.nc"
RUN = "results/points/{point}/runs/{protocol}/seed{seed}.nc"


def test_the_study_plan_command_writes_the_study_plan_of_a_config_from_its_file_or_as_json(
        tmp_path, monkeypatch, capsys):
    config = load(QUICK)
    layout = ["--packing", PACKING, "--run", RUN]
    from_file, from_json = tmp_path / "file.yaml", tmp_path / "json.yaml"
    assert run_cli(monkeypatch, ["accuracy", "study-plan", "--config", str(QUICK), *layout,
                                 "--out", str(from_file)]) == 0
    assert run_cli(monkeypatch, ["accuracy", "study-plan", "--config-json", json.dumps(config),
                                 *layout, "--out", str(from_json)]) == 0
    assert from_json.read_bytes() == from_file.read_bytes()
    study_plan = plan.read_study_plan(from_file)
    assert study_plan == plan.build_study_plan(plan.from_config(config), config["fit"],
                                           plan.layout_files(PACKING, RUN))
    base = study_plan["points"][study_plan["baseline"]]
    assert base["files"]["packing"][0] == f"results/packings/{base['packing_group']}/seed1.nc"
    assert base["files"]["shear"][0] == f"results/points/{study_plan['baseline']}/runs/shear/seed1.nc"
    assert f"{len(study_plan['points'])} points" in capsys.readouterr().out


def test_the_study_plan_command_names_a_bad_json_config(tmp_path, monkeypatch, capsys):
    out = tmp_path / "study.yaml"
    assert run_cli(monkeypatch, ["accuracy", "study-plan", "--config-json", "{not json",
                                 "--packing", PACKING, "--run", RUN, "--out", str(out)]) != 0
    error = capsys.readouterr().err.strip().splitlines()
    assert len(error) == 1 and "--config-json" in error[0]
    assert not out.exists()


def _config(knobs: dict, **fit) -> dict:
    return {"parameters": {"n_particles": 200}, "seeds": 4, "fit": fit,
            "accuracy": {"knobs": knobs}}


def test_a_linear_response_knob_runs_moduli_on_its_packings_and_no_ramps():
    config = _config({"lr": {"method": "linear_response", "parameter": "n_particles",
                             "values": [100], "seeds": 6},
                      "dt": {"parameter": "dt_fraction", "values": [0.05], "reference": "smallest"}})
    settings = plan.from_config(config)
    made = plan.studies(settings)
    assert points.study_protocols(made["acc_lr"]) == [points.MODULI]
    assert "protocols" not in made["acc_dt"]
    files = plan.layout_files("pk/{prep}/{seed}.nc", "runs/{point}/{protocol}/{seed}.nc")
    study_plan = plan.build_study_plan(settings, {}, files)
    knob, values = knob_values(study_plan, "lr")
    assert knob["method"] == plan.LINEAR_RESPONSE and knob["reference"] == study_plan["quasistatic"]
    small = next(e["point"] for e, p in zip(knob["points"], values, strict=True)
                 if p["n_particles"] == 100)
    entry = study_plan["points"][small]
    assert entry["methods"] == [plan.LINEAR_RESPONSE]  # only evaluated by its packings
    assert set(entry["files"]) == {"packing", points.MODULI}
    assert entry["files"][points.MODULI] == [f"runs/{small}/moduli/{s}.nc" for s in range(1, 7)]
    baseline = study_plan["points"][study_plan["baseline"]]
    assert baseline["methods"] == [plan.RAMPS, plan.LINEAR_RESPONSE]
    # the baseline's ramps on every seed of the study, the other points' on their knob's
    dt_point = knob_values(study_plan, "dt")[0]["points"][1]["point"]
    assert study_plan["points"][dt_point]["method_seeds"] == {plan.RAMPS: [1, 2, 3, 4]}
    assert baseline["method_seeds"] == {plan.RAMPS: list(range(1, 7)),
                                        plan.LINEAR_RESPONSE: list(range(1, 7))}
    assert len(baseline["files"]["shear"]) == len(baseline["files"][points.MODULI]) == 6


def test_an_explicit_point_at_an_inertial_number_gets_both_ramps_at_that_rate():
    config = _config({"window": {"points": [{"shear.strain": 0.3, "inertial_number": 4.0e-4},
                                            {"inertial_number": 1e-4, "dt_fraction": 0.1}],
                                 "reference": "quasistatic", "baseline": False,
                                 "fit": {"plateau_fraction": 0.5}}})
    study_plan = study_plan_of(config)
    knob, values = knob_values(study_plan, "window")
    assert [p["shear.strain"] for p in values] == [0.3, 0.1] and values[1]["dt_fraction"] == 0.1
    for p, inertial in zip(values, (4e-4, 1e-4), strict=True):
        for protocol in PROTOCOLS:
            assert peak_inertial_number(protocol, p) == pytest.approx(inertial, rel=1e-9)
    assert knob["points"][0]["label"] == "I = 0.0004, shear.strain = 0.3"
    assert [study_plan["points"][e["point"]]["fit"] for e in knob["points"]] == [{"plateau_fraction": 0.5}] * 2
    assert study_plan["points"][study_plan["baseline"]]["fit"] == {}


@pytest.mark.parametrize("knobs, message", [
    ({"lr": {"method": "linear_response", "inertial_numbers": [1e-3]}},
     "knob 'lr': the linear response has no ramp rate"),
    ({"k": {"points": [{"inertial_number": 2.0}]}}, "knob 'k': points: inertial_number must be"),
    ({"k": {"points": [{"dt_fraction": 0.05}], "fit": {"plateau_end": 2.0}}}, "knob 'k': fit:"),
    ({"a": {"points": [{"dt_fraction": 0.05}], "fit": {"plateau_fraction": 0.4}, "baseline": False},
      "b": {"points": [{"dt_fraction": 0.05}]}},
     "knob 'b': its point 'dt_fraction = 0.05' is fitted by knob 'a' with other fit options"),
    ({"a": {"points": [{"dt_fraction": 0.05}], "fit": {"plateau_fraction": 0.4}}},
     "knob 'a': its point 'baseline' is fitted by the study with other fit options"),
])
def test_bad_joint_settings_are_one_line_naming_the_knob(knobs, message):
    with pytest.raises(ParameterError, match=message.replace("(", r"\(")):
        study_plan_of(_config(knobs))
