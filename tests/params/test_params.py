"""Parameter defaults, loading and validation."""

import math

import pytest
import yaml

from biaxial import params
from biaxial.dem import scales
from biaxial.errors import ParameterError


def test_defaults_are_table_1():
    p = params.defaults()
    assert (p["k"], p["gamma_b"], p["gamma_w"], p["gamma_p"], p["p0"], p["density"]) == (
        10000.0, 0.0294, 10.0, 0.2938, 100.0, 20.0)
    assert (p["n_particles"], p["r_min"], p["r_max"]) == (1000, 3.7e-3, 7.4e-3)
    assert p["dt_fraction"] == pytest.approx(1 / 50)


def test_every_parameter_is_described_with_a_default():
    for key, spec in params.schema()["properties"].items():
        assert "default" in spec and spec["description"], key
    assert params.validate({}) == params.defaults()


def test_nested_flat_and_parameters_block_configs_agree(tmp_path):
    nested = tmp_path / "nested.yaml"
    nested.write_text(yaml.safe_dump({"k": 5000, "shear": {"strain": 0.05}}))
    flat = tmp_path / "flat.yaml"
    flat.write_text(yaml.safe_dump({"k": 5000, "shear.strain": 0.05}))
    block = tmp_path / "workflow.yaml"
    block.write_text(yaml.safe_dump({"parameters": {"k": 5000, "shear.strain": 0.05}, "seeds": 3}))
    loaded = [params.load(path) for path in (nested, flat, block)]
    assert loaded[0] == loaded[1] == loaded[2]
    assert loaded[0]["k"] == 5000.0 and loaded[0]["shear.strain"] == 0.05


def test_overrides_win_over_the_config(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text("k: 5000\n")
    assert params.load(config, ["k=2e4"])["k"] == 2e4


@pytest.mark.parametrize("bad,key", [
    ({"kk": 1}, "kk"), ({"k": 0}, "k"), ({"gamma_p": -1}, "gamma_p"), ({"n_particles": 1}, "n_particles"),
    ({"n_particles": 10.5}, "n_particles"), ({"k": True}, "k"), ({"k": math.nan}, "k"),
    ({"dt_fraction": 1.5}, "dt_fraction"), ({"r_min": 8e-3}, "r_min"), ({"shear": {"strian": 1}}, "shear.strian"),
])
def test_bad_values_name_their_key(bad, key):
    with pytest.raises(ParameterError, match=key.replace(".", r"\.")):
        params.validate(bad)


def test_integers_given_as_floats_are_accepted():
    assert params.validate({"n_particles": 500.0})["n_particles"] == 500


def test_time_step_and_inertial_number_of_the_defaults():
    p = params.defaults()
    assert scales.time_step(p) == pytest.approx(1.30e-5, rel=0.01)
    iso_rate = math.pi * p["isotropic.strain"] / (2 * p["isotropic.duration"])
    shear_rate = math.pi * p["shear.strain"] / (2 * p["shear.duration"])
    assert scales.inertial_number(iso_rate, p) <= 2.5e-4
    assert scales.inertial_number(shear_rate, p) <= 5e-4


def test_yaml_exponents_without_a_dot_are_numbers(tmp_path):
    config = tmp_path / "c.yaml"
    config.write_text("k: 2e4\nr_min: 3e-3\n")
    p = params.load(config)
    assert p["k"] == 2e4 and p["r_min"] == 3e-3


def test_custom_segments_are_stored_as_canonical_json_whatever_their_spelling():
    from biaxial.params import points

    listed = params.validate({"custom.segments": [{"eps_xx": 0.01, "duration": 1}]})
    written = params.validate({"custom.segments": "[{duration: 1, eps_xx: 0.01}]"})
    assert listed["custom.segments"] == written["custom.segments"] == '[{"duration":1,"eps_xx":0.01}]'
    assert len({points.point_id(params.validate(v)) for v in (listed, written)}) == 1
    assert points.point_id(params.validate(listed)) != points.point_id(params.defaults())
    assert params.validate({"custom.segments": []})["custom.segments"] == ""
    with pytest.raises(ParameterError, match="'custom.segments': expected a list of segment mappings"):
        params.validate({"custom.segments": "{duration: 1}"})
    with pytest.raises(ParameterError, match="'custom.segments': not valid YAML"):
        params.validate({"custom.segments": "[{duration: 1"})


@pytest.mark.parametrize("spec,message", [
    ([{"duration": 0.0, "eps_xx": 0.01}], "segment 0: duration 0.0 s must be positive"),
    ([{"duration": 1.0, "sigma_xx": 100.0, "sigma_yy": 100.0}], "segment 0: holds a stress on both axes"),
    ([{"duration": 1.0, "eps_xx": 0.01}, {"duration": 1.0, "eps_xx": 0.01, "sigma_yy": 0.0}],
     "segment 1: stress target sigma_yy = 0.0 N/m must be positive"),
    ([{"duration": 1.0, "eps_xx": 0.01, "sigma_xx": 50.0}], "segment 0: axis xx both ramps"),
    ([{"duration": 1.0, "eps_zz": 0.01}], "segment 0: unknown key 'eps_zz'"),
    ([{"eps_xx": 0.01}], "segment 0: no duration"),
    ([{"duration": "long"}], "segment 0: values must be numbers"),
])
def test_a_custom_path_no_simulation_can_follow_names_the_segment(spec, message):
    with pytest.raises(ParameterError, match=f"'custom.segments': {message}"):
        params.validate({"custom.segments": spec})


@pytest.mark.parametrize("key,value", [("reversal.duration", 0.0), ("cyclic.duration", -1.0),
                                       ("biaxial.stress_ratio", 0.0), ("biaxial.stress_ratio", -0.5),
                                       ("cyclic.cycles", 0), ("hold.wall_mass", 0.0)])
def test_path_preset_settings_out_of_range_name_the_key(key, value):
    with pytest.raises(ParameterError, match=f"parameter '{key}'"):
        params.validate({key: value})
