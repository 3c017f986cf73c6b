"""FitSettings: one definition of the fit options (command line, checks, config schema)."""

import jsonschema
import pytest

from biaxial.commands import build_parser
from biaxial.errors import ParameterError
from biaxial.fit.settings import FitSettings, json_schema, option_names, valid_range


def test_the_command_line_has_one_option_per_field_with_its_default():
    parser = build_parser("fit")
    args = parser.parse_args(["fit", "--isotropic", "i.nc", "--shear", "s.nc", "--out", "f.json"])
    defaults = FitSettings()
    for name in option_names():
        expected = getattr(defaults, name)
        assert getattr(args, name) == (list(expected) if isinstance(expected, tuple) else expected)
    args = parser.parse_args(["fit", "--isotropic", "i", "--shear", "s", "--out", "f",
                              "--bulk-window", "0.1", "0.6", "--min-points", "7"])
    settings = FitSettings(**{name: getattr(args, name) for name in option_names()})
    assert settings.bulk_window == (0.1, 0.6) and settings.min_points == 7


def test_values_are_checked_and_converted():
    settings = FitSettings(bulk_window=[0, 1], shear_window=1, n_bootstrap=10.0)
    assert settings.bulk_window == (0.0, 1.0) and isinstance(settings.shear_window, float)
    assert settings.n_bootstrap == 10 and isinstance(settings.n_bootstrap, int)
    for bad, message in (({"n_bootstrap": 2.5}, "must be an integer"),
                         ({"shear_slope_degree": 3}, "must be one of 1, 2"),
                         ({"bulk_window": (0.0,)}, "needs 2 numbers"),
                         ({"plateau_tolerance": float("nan")}, "must be finite"),
                         ({"plateau_end": True}, "must be a number"),
                         ({"bootstrap_seed": -1}, "must be >= 0")):
        with pytest.raises(ParameterError, match=message):
            FitSettings(**bad)


def test_from_options_refuses_an_unknown_name():
    assert FitSettings.from_options({"shear_window": 0.003}).shear_window == 0.003
    assert FitSettings.from_options({"bulk_window": [0.0, 0.5]}).bulk_window == (0.0, 0.5)
    with pytest.raises(ParameterError, match="unknown option 'shear_windw' .*shear_window"):
        FitSettings.from_options({"shear_windw": 0.003})


def test_the_json_schema_has_the_same_names_and_ranges():
    schema = json_schema()
    assert list(schema["properties"]) == list(option_names())
    assert schema["properties"]["anisotropy_end"]["exclusiveMinimum"] == 0.0
    assert schema["properties"]["shear_slope_degree"]["enum"] == [1, 2]
    assert schema["properties"]["bulk_window"]["items"]["maximum"] == 1.0
    validator = jsonschema.Draft202012Validator(schema)
    assert not list(validator.iter_errors({"bulk_window": [0.0, 0.5], "n_bootstrap": 5}))
    for bad in ({"n_bootstrap": 0}, {"anisotropy_end": 1.5}, {"bulk_window": [0.5]},
                {"plateau_tolerance": 0}, {"typo": 1}):
        assert list(validator.iter_errors(bad)), bad
        with pytest.raises(ParameterError):
            FitSettings.from_options(bad)
    assert valid_range("plateau_end") == "> 0 and <= 1"
