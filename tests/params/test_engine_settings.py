"""The engine's typed settings of a parameter set (``params.engine``)."""

from __future__ import annotations

import ast
import inspect
import math
from collections import Counter

import pytest

from biaxial import params
from biaxial.errors import ParameterError
from biaxial.params import engine
from biaxial.params.engine import EngineSettings, strain_path
from biaxial.vocabulary.strain_paths import preset_path

# parameter: the field of EngineSettings that holds it
FIELDS = {
    "n_particles": "discs.n_particles", "r_min": "discs.r_min", "r_max": "discs.r_max",
    "density": "discs.density", "k": "contact.k", "gamma_p": "contact.gamma_p",
    "gamma_b": "contact.gamma_b", "dt_fraction": "steps.fraction", "p0": "preparation.p0",
    "prepare.method": "preparation.method",
    "prepare.packing_fraction": "preparation.packing_fraction",
    "prepare.pressure_tol": "preparation.pressure_tol", "prepare.shear_tol": "preparation.shear_tol",
    "prepare.kinetic_tol": "preparation.kinetic_tol",
    "prepare.check_interval": "preparation.check_interval", "prepare.max_time": "preparation.max_time",
    "wall_mass": "preparation.wall_mass", "gamma_w": "preparation.gamma_w",
    "quasistatic.strain_step": "quasistatic.strain_step",
    "quasistatic.between_samples_factor": "quasistatic.between_samples_factor",
    "quasistatic.force_tol": "quasistatic.minimiser.force_tol",
    "quasistatic.max_iterations": "quasistatic.minimiser.max_iterations",
    "hold.wall_mass": "hold.wall_mass", "hold.gamma_w": "hold.gamma_w",
    "loading": "loading.method", "n_samples": "loading.n_samples",
}
PATH_FAMILIES = ("isotropic.", "shear.", "reversal.", "cyclic.", "biaxial.", "custom.")


def field(settings: EngineSettings, dotted: str):
    value = settings
    for name in dotted.split("."):
        value = getattr(value, name)
    return value


@pytest.fixture(scope="module")
def changed():
    """Every engine parameter away from its default."""
    return params.validate({
        "n_particles": 300, "r_min": 0.002, "r_max": 0.005, "density": 12.0, "k": 5000.0,
        "gamma_p": 0.1, "gamma_b": 0.01, "dt_fraction": 0.01, "p0": 40.0, "verlet_skin": 0.4,
        "prepare.method": "minimise", "prepare.packing_fraction": 0.25,
        "prepare.pressure_tol": 0.002, "prepare.shear_tol": 0.003, "prepare.kinetic_tol": 1e-7,
        "prepare.check_interval": 0.004, "prepare.max_time": 20.0, "prepare.dt_fraction": 0.03,
        "wall_mass": 0.02, "gamma_w": 5.0, "quasistatic.strain_step": 1e-4,
        "quasistatic.between_samples_factor": 10.0, "quasistatic.force_tol": 1e-6,
        "quasistatic.max_iterations": 5000, "quasistatic.dt_max": 0.1, "hold.wall_mass": 0.002,
        "hold.gamma_w": 2.0, "loading": "quasistatic", "n_samples": 51})


def test_every_setting_holds_its_parameter(changed):
    settings = EngineSettings.from_parameters(changed)
    for key, dotted in FIELDS.items():
        assert field(settings, dotted) == changed[key], key
    assert settings.hold.tolerance == changed["prepare.pressure_tol"]


def test_the_derived_settings_are_the_papers_scales(changed):
    p, settings = changed, EngineSettings.from_parameters(changed)
    m_min = p["density"] * math.pi * p["r_min"] ** 2
    t_c = math.pi / math.sqrt(2.0 * p["k"] / m_min)  # eq. 6
    assert settings.discs.smallest_mass == pytest.approx(m_min, rel=1e-14)
    assert settings.discs.mean_diameter == pytest.approx(p["r_min"] + p["r_max"], rel=1e-14)
    assert settings.contact.skin == pytest.approx(p["verlet_skin"] * p["r_min"], rel=1e-14)
    assert settings.steps.ramp == pytest.approx(p["dt_fraction"] * t_c, rel=1e-12)
    assert settings.steps.preparation == pytest.approx(p["prepare.dt_fraction"] * t_c, rel=1e-12)
    assert settings.quasistatic.minimiser.dt_max == pytest.approx(p["quasistatic.dt_max"] * t_c, rel=1e-12)
    rate = 0.3
    assert settings.inertial_number(rate) == pytest.approx(
        rate * (p["r_min"] + p["r_max"]) * math.sqrt(p["density"] / p["p0"]), rel=1e-12)


def test_from_parameters_reads_every_parameter_but_the_paths_once():
    source = inspect.getsource(engine)
    function = next(node for node in ast.walk(ast.parse(source))
                    if isinstance(node, ast.FunctionDef) and node.name == "from_parameters")
    reads = Counter(node.slice.value for node in ast.walk(function)
                    if isinstance(node, ast.Subscript) and isinstance(node.value, ast.Name)
                    and node.value.id == "p" and isinstance(node.slice, ast.Constant))
    # the time steps' fractions, read by scales.time_step(p, key)
    reads.update(node.args[1].value for node in ast.walk(function)
                 if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute)
                 and node.func.attr == "time_step" and len(node.args) == 2)
    assert [key for key, count in reads.items() if count > 1] == []
    engine_keys = {key for key in params.schema()["properties"] if not key.startswith(PATH_FAMILIES)}
    assert set(reads) == engine_keys


def test_a_strain_path_is_the_presets_and_a_bad_one_is_a_parameter_error():
    p = params.defaults()
    assert strain_path("shear", p) == preset_path("shear", p)
    with pytest.raises(ParameterError, match="unknown protocol 'twist' .*choose from"):
        strain_path("twist", p)
    with pytest.raises(ParameterError, match="custom protocol needs one segment"):
        strain_path("custom", p)
