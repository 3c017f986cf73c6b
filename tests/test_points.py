"""Study expansion and point ids (biaxial.points)."""

import pytest

from biaxial import params, points
from biaxial.errors import ParameterError


def test_point_id_is_stable_under_spelling_of_the_same_parameters():
    a = points.point_id({})
    assert a == points.point_id({"k": 10000})  # the default, written as an integer
    assert a == points.point_id(params.defaults())
    assert a == points.point_id({"isotropic": {"strain": params.defaults()["isotropic.strain"]}})
    assert len(a) == points.ID_LENGTH and int(a, 16) >= 0


def _changed(value):
    return value + 1 if isinstance(value, int) else value * 1.1


def test_point_id_changes_with_any_parameter_the_run_reads():
    numeric = {key: value for key, value in params.defaults().items() if not isinstance(value, str)}
    for base_point in ({}, {"loading": "quasistatic"}, {"prepare.method": "minimise"}):
        base = points.point_id(base_point)
        read = {key: value for key, value in numeric.items()
                if not key.startswith("quasistatic.") or base_point}
        changed = {points.point_id({**base_point, key: _changed(value)}) for key, value in read.items()}
        assert base not in changed
        assert len(changed) == len(read)
    assert len({points.point_id({}), points.point_id({"loading": "quasistatic"}),
                points.point_id({"prepare.method": "minimise"})}) == 3


def test_dynamic_wall_prepared_point_hashes_what_it_hashed_before_the_other_methods():
    # the id of a point that neither minimises nor sets its own preparation step leaves out
    # the keys of those methods, so results made before them keep their ids
    full = params.validate({"dt_fraction": 0.01, "prepare.dt_fraction": 0.01})
    later = {"loading", "prepare.method", "prepare.dt_fraction"}
    expected = {k: v for k, v in full.items() if k not in later and not k.startswith("quasistatic.")}
    assert points.identity(full) == expected
    assert points.point_id({"quasistatic.force_tol": 1e-9}) == points.point_id({})
    assert points.point_id({"dt_fraction": 0.01}) != points.point_id({"dt_fraction": 0.01, "prepare.dt_fraction": 0.01})


def test_sweep_lists_form_a_cartesian_product_over_the_base():
    base = {"n_particles": 200}
    got = points.study_points(base, {"k": [5000, 20000], "p0": [50.0, 100.0, 200.0], "gamma_b": 0.0})
    assert len(got) == 6
    assert {(p["k"], p["p0"]) for p in got} == {(k, p) for k in (5000, 20000) for p in (50.0, 100.0, 200.0)}
    assert all(p["n_particles"] == 200 and p["gamma_b"] == 0.0 for p in got)


def test_explicit_points_and_empty_study():
    assert points.study_points({"k": 1.0}, {}) == [{"k": 1.0}]
    assert points.study_points({}, None) == [{}]
    got = points.study_points({"k": 1.0}, {"points": [{"p0": 5.0}, {"k": 2.0}]})
    assert got == [{"k": 1.0, "p0": 5.0}, {"k": 2.0}]


def test_shared_points_are_deduplicated_across_studies():
    found, members = points.expand_studies(
        {"n_particles": 200}, {"a": {}, "b": {"k": [10000.0, 5000.0]}, "c": {"n_particles": 200}})
    assert len(found) == 2
    assert members["a"] == members["c"] == [members["b"][0]]
    assert found[members["b"][1]]["k"] == 5000.0


@pytest.mark.parametrize(("study", "message"), [
    ({"kk": [1.0]}, "'kk'"),
    ({"k": [-1.0]}, "'k'"),
    ({"r_min": 0.1}, "r_min"),
    ({"k": []}, "'k'"),
    ({"k": [1.0], "points": [{}]}, "points"),
])
def test_bad_study_is_refused_naming_study_and_key(study, message):
    with pytest.raises(ParameterError, match=message) as info:
        points.expand_studies({}, {"sweep": study})
    assert "sweep" in str(info.value)


def test_seed_list():
    assert points.seed_list(3) == [1, 2, 3]
    assert points.seed_list([7, 2]) == [2, 7]
    for bad in (0, [], [1, 1], [-1], True):
        with pytest.raises(ParameterError, match="seeds"):
            points.seed_list(bad)
