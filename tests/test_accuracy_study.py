"""The accuracy study's configs, settings and manifest: knobs, ranges, references."""

from __future__ import annotations

import math
from pathlib import Path

import jsonschema
import pytest
import yaml

from biaxial import params, points
from biaxial.accuracy import settings as accuracy_settings
from biaxial.accuracy import study
from biaxial.errors import ParameterError

REPO = Path(__file__).resolve().parents[1]
FULL = REPO / "config" / "accuracy.yaml"
QUICK = REPO / "config" / "accuracy-quick.yaml"


def load(path: Path) -> dict:
    return yaml.safe_load(path.read_text())


def manifest_of(config: dict) -> dict:
    found, members = points.expand_studies(config["parameters"], config["studies"])
    settings = accuracy_settings.from_config(config)
    return study.build_manifest(settings, found, members, points.seed_list(config["seeds"]),
                                config.get("fit", {}))


@pytest.mark.parametrize("path", [FULL, QUICK], ids=["full", "quick"])
def test_configs_pass_the_workflow_schema(path):
    schema = yaml.safe_load((REPO / "workflow" / "schemas" / "config.schema.yaml").read_text())
    jsonschema.validate(load(path), schema)
    accuracy_settings.from_config(load(path))


def test_full_study_spans_the_issues_ranges():
    manifest = manifest_of(load(FULL))
    knobs = {k["name"]: k for k in manifest["knobs"]}
    dt = [e["value"] for e in knobs["dt_fraction"]["points"]]
    assert min(dt) == pytest.approx(1 / 200) and max(dt) == pytest.approx(1 / 10)
    sizes = [e["value"] for e in knobs["n_particles"]["points"]]
    assert (min(sizes), max(sizes)) == (250, 4000)
    assert (min(manifest["realizations"]), max(manifest["realizations"])) == (5, 100)
    assert len(manifest["seeds"]) == 100
    inertial = [study.peak_inertial_numbers(manifest["points"][e["point"]])
                for e in knobs["ramp"]["points"]]
    for numbers in inertial:  # both protocols at the same peak inertial number
        assert numbers["isotropic"] == pytest.approx(numbers["shear"], rel=1e-3)
    shear = sorted(n["shear"] for n in inertial)
    assert shear[0] == pytest.approx(1e-5, rel=1e-3) and shear[-1] == pytest.approx(1e-2, rel=1e-3)


def test_ramp_duration_inverts_the_inertial_number():
    p = params.defaults()
    duration = study.ramp_duration(3e-4, p["shear.strain"], p)
    p["shear.duration"] = duration
    assert study.peak_inertial_numbers(p)["shear"] == pytest.approx(3e-4, rel=1e-12)
    # the paper's default shear ramp: I = 4.9e-4 (schema description)
    assert study.peak_inertial_numbers(params.defaults())["shear"] == pytest.approx(4.9e-4, rel=0.01)


def test_each_knobs_reference_is_its_most_careful_point():
    manifest = manifest_of(load(QUICK))
    knobs = {k["name"]: k for k in manifest["knobs"]}
    value = {name: [manifest["points"][e["point"]][k["parameter"]] for e in k["points"]]
             for name, k in knobs.items()}
    assert value["dt_fraction"] == sorted(value["dt_fraction"], reverse=True)
    assert value["ramp"] == sorted(value["ramp"])  # slowest ramp (longest) last
    assert value["n_particles"] == sorted(value["n_particles"])
    assert value["prepare_tolerance"] == sorted(value["prepare_tolerance"], reverse=True)
    for k in knobs.values():
        assert k["reference"] == k["points"][-1]["point"]
    baseline = manifest["points"][manifest["baseline"]]
    tight = knobs["prepare_tolerance"]["points"][-1]
    assert tight["changed"] == {"prepare.pressure_tol": 1e-4, "prepare.shear_tol": 1e-4,
                                "prepare.kinetic_tol": 1e-10}
    assert baseline["n_particles"] == 200
    # the baseline is a point of every knob study (shared id, simulated once)
    assert all(manifest["baseline"] in [e["point"] for e in k["points"]] for k in knobs.values())


@pytest.mark.parametrize("change, message", [
    ({"baseline_study": "nope"}, "baseline_study 'nope'"),
    ({"knobs": {"dt": {"study": "acc_dt", "parameter": "dt", "careful": "smallest"}}}, "'dt' is not a run parameter"),
    ({"knobs": {"dt": {"study": "acc_dt", "parameter": "dt_fraction", "careful": "least"}}}, "careful must be"),
    ({"realizations": [2, 50]}, "50 is more than the 5 seeds"),
    ({"targets": {"G": 0.05}}, "unknown quantity 'G'"),
    ({"targets": {"2B": -1}}, "2B must be a positive"),
    ({"stability": {"dt_fraction": [0.1]}}, "stability: unknown key 'dt_fraction'"),
])
def test_bad_accuracy_blocks_name_the_key(change, message):
    config = load(QUICK)
    config["accuracy"].update(change)
    with pytest.raises(ParameterError, match=message.replace("(", r"\(")):
        accuracy_settings.from_config(config)


def test_targets_default_to_the_issues_values():
    config = load(QUICK)
    del config["accuracy"]["targets"]
    targets = accuracy_settings.from_config(config).targets
    assert targets == {"2B": 0.01, "2G_S0": 0.05, "s_max": 0.05, "A_max_over_2B": 0.10,
                       "beta_A": 0.10}
    assert all(math.isfinite(v) for v in targets.values())


def test_candidate_realizations_default_to_the_resampled_ones():
    config = load(QUICK)
    assert accuracy_settings.from_config(config).candidate_realizations[-1] == 100
    del config["accuracy"]["candidate_realizations"]
    settings = accuracy_settings.from_config(config)
    assert settings.candidate_realizations == settings.realizations == (2, 3, 5)
