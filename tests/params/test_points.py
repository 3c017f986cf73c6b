"""Study expansion and point ids (biaxial.params.points)."""

import pytest

from biaxial import params
from biaxial.errors import ParameterError
from biaxial.params import points
from biaxial.params.loading import FIRE_TUNING


def point_id(values):
    """The id of a parameter set as the workflow makes it: validated once, then hashed."""
    return points.point_id(params.validate(values))


def preparation_id(values):
    return points.preparation_id(params.validate(values))


def test_point_id_is_stable_under_spelling_of_the_same_parameters():
    a = point_id({})
    assert a == point_id({"k": 10000})  # the default, written as an integer
    assert a == point_id(params.defaults())
    assert a == point_id({"isotropic": {"strain": params.defaults()["isotropic.strain"]}})
    assert len(a) == points.ID_LENGTH and int(a, 16) >= 0


def _changed(value):
    return value + 1 if isinstance(value, int) else value * 1.1


def test_point_id_changes_with_any_parameter_the_run_reads():
    numeric = {key: value for key, value in params.defaults().items()
               if isinstance(value, int | float) and not isinstance(value, bool)}
    for base_point in ({}, {"loading": "quasistatic"}, {"prepare.method": "minimise"}):
        base = point_id(base_point)
        read = {key: value for key, value in numeric.items()
                if not key.startswith("quasistatic.") or base_point}
        changed = {point_id({**base_point, key: _changed(value)}) for key, value in read.items()}
        assert base not in changed
        assert len(changed) == len(read)
    assert len({point_id({}), point_id({"loading": "quasistatic"}),
                point_id({"prepare.method": "minimise"})}) == 3


def test_dynamic_wall_prepared_point_hashes_what_it_hashed_before_the_other_methods():
    # the id of a point that neither minimises nor sets its own preparation step leaves out
    # the keys of those methods, so results made before them keep their ids
    full = params.validate({"dt_fraction": 0.01, "prepare.dt_fraction": 0.01})
    later = {"loading", "prepare.method", "prepare.dt_fraction"}
    expected = {k: v for k, v in full.items() if k not in later
                and not k.startswith(("quasistatic.", *points.PATH_PREFIXES))}
    assert points.identity(full) == expected
    assert point_id({"quasistatic.force_tol": 1e-9}) == point_id({})
    assert point_id({"dt_fraction": 0.01}) != point_id({"dt_fraction": 0.01, "prepare.dt_fraction": 0.01})


def test_path_protocol_settings_enter_the_id_only_away_from_their_defaults():
    """The paper's point keeps its id with the path protocols' keys in the schema; each of
    them, set to another value, makes a new point."""
    assert point_id({}) == "f05bd895c361"
    assert point_id({"biaxial.stress_ratio": 1, "custom.segments": "", "cyclic.cycles": 5}) == "f05bd895c361"
    changed = {"reversal.strain": 0.05, "reversal.duration": 0.8, "cyclic.amplitude": 0.01,
               "cyclic.cycles": 6, "cyclic.duration": 2.0, "biaxial.strain": 0.05,
               "biaxial.duration": 0.8, "biaxial.stress_ratio": 0.5,
               "custom.segments": [{"duration": 1.0, "eps_xx": 0.01}],
               "hold.wall_mass": 0.002, "hold.gamma_w": 1.0}
    ids = {point_id({key: value}) for key, value in changed.items()}
    assert len(ids) == len(changed) and "f05bd895c361" not in ids
    assert set(changed) == {key for key in params.defaults() if key.startswith(points.PATH_PREFIXES)}


def test_fire_tuning_enters_the_ids_only_away_from_its_defaults():
    """The quasi-static point and the minimised packing keep the ids they had before FIRE's
    alpha0 and delay were parameters; either, set to another value, makes a new point and,
    for a minimising preparation, a new packing (a wall preparation does not read them)."""
    at_default = {key: params.defaults()[key] for key in FIRE_TUNING}
    tuned = [{"quasistatic.fire_alpha0": 0.1}, {"quasistatic.fire_delay": 5}]
    quasistatic, minimised = {"loading": "quasistatic"}, {"prepare.method": "minimise"}
    for start, before in ((quasistatic, "788a382b741e"), (minimised, "3c7614007dbb")):
        assert point_id({**start, **at_default}) == point_id(start) == before
        assert len({point_id({**start, **change}) for change in tuned} | {before}) == 3
    assert preparation_id({**minimised, **at_default}) == preparation_id(minimised) == "44fb9ca8d474"
    assert len({preparation_id({**minimised, **change}) for change in tuned} | {"44fb9ca8d474"}) == 3
    assert preparation_id({**quasistatic, **tuned[0]}) == preparation_id({})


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


PROTOCOL_ONLY = {"shear.duration": 0.8, "isotropic.duration": 0.1, "shear.strain": 0.05,
                 "isotropic.strain": 0.02, "dt_fraction": 0.01, "n_samples": 51,
                 "loading": "quasistatic", "quasistatic.strain_step": 5e-5,
                 "quasistatic.force_tol": 1e-8}


def test_preparation_id_is_shared_by_protocol_only_changes():
    base = preparation_id({})
    for key, value in PROTOCOL_ONLY.items():
        start = {"loading": "quasistatic"} if key.startswith("quasistatic.") else {}
        assert point_id({**start, key: value}) != point_id(start)  # another point
        assert preparation_id({**start, key: value}) == base, key  # the same packing
    assert preparation_id(PROTOCOL_ONLY) == base
    assert preparation_id({"k": 10000}) == base  # spelled differently, same set
    assert len(base) == points.ID_LENGTH and int(base, 16) >= 0


def test_preparation_id_changes_with_every_preparation_parameter():
    for method in ("walls", "minimise"):
        full = params.validate({"prepare.method": method})
        read = {key: value for key, value in params.preparation_parameters(full).items()
                if not isinstance(value, str)}
        base = preparation_id(full)
        changed = {preparation_id({**full, key: _changed(value)}) for key, value in read.items()}
        assert base not in changed and len(changed) == len(read)
    assert preparation_id({"prepare.method": "minimise"}) != preparation_id({})
    # ramps at another time step share the packing; its own step does not
    assert preparation_id({"prepare.dt_fraction": 0.01}) != preparation_id({})


def test_seed_set_id_labels_ranges_and_hashes_other_lists():
    assert points.seed_set_id(100) == "seeds-1-100"
    assert points.seed_set_id([3, 4, 5]) == points.seed_set_id([5, 3, 4]) == "seeds-3-5"
    odd = points.seed_set_id([1, 3])
    assert odd.startswith("seeds-") and len(odd) == len("seeds-") + points.SEED_HASH_LENGTH
    assert odd != points.seed_set_id([1, 4]) and "-" not in odd[len("seeds-"):]
    with pytest.raises(ParameterError, match="seeds"):
        points.seed_set_id([])


def test_a_study_with_fit_options_of_its_own_gets_a_label_of_its_own():
    long = {"plateau_fraction": 0.6, "plateau_end": 0.8}
    own = points.seed_set_id(20, long)
    assert own.startswith("seeds-1-20-fit-")
    assert len(own) == len("seeds-1-20-fit-") + points.SEED_HASH_LENGTH
    # the label follows the options, not their order; no options, no suffix
    assert own == points.seed_set_id(range(1, 21), dict(reversed(list(long.items()))))
    assert own != points.seed_set_id(20, {"plateau_fraction": 0.5, "plateau_end": 0.8})
    assert own != points.seed_set_id(21, long)
    assert points.seed_set_id(20, {}) == points.seed_set_id(20, None) == "seeds-1-20"
    assert points.seed_set_id([1, 3], long).startswith(points.seed_set_id([1, 3]) + "-fit-")


def test_a_study_has_its_own_fit_options_that_are_no_parameters():
    base = {"n_particles": 100}
    study = {"fit": {"plateau_fraction": 0.6}, "k": [5000.0]}
    with_fit, _ = points.expand_studies(base, {"f": study})
    without, _ = points.expand_studies(base, {"plain": {"k": [5000.0]}})
    assert list(with_fit) == list(without)  # the same point: fit options enter no id
    assert points.study_fit(study) == {"plateau_fraction": 0.6}
    assert points.study_fit({"k": 5000.0}) == {} and points.study_fit(None) == {}
    assert points.study_point_names(base, study, without, list(without)) == {
        pid: "k=5000" for pid in without}
    with pytest.raises(ParameterError) as info:
        points.study_fit({"fit": 0.6})
    assert str(info.value) == "fit: a mapping of biaxial fit options, got 0.6"


def test_a_study_has_its_own_seeds_or_the_default():
    assert points.study_seeds({"seeds": 8, "k": [1.0]}, 100) == list(range(1, 9))
    assert points.study_seeds({"seeds": [9, 2]}, 100) == [2, 9]
    assert points.study_seeds({"k": [1.0]}, 3) == [1, 2, 3]
    assert points.study_seeds(None, [4]) == [4]
    # `seeds` is not a parameter: it does not enter the points
    assert points.study_points({}, {"seeds": 8, "k": [1.0, 2.0]}) == [{"k": 1.0}, {"k": 2.0}]
    with pytest.raises(ParameterError, match="seeds"):
        points.study_seeds({"seeds": 0}, 3)


def test_nested_study_values_are_the_dotted_ones():
    assert points.study_points({"shear": {"strain": 0.05}}, {"shear": {"duration": [0.8, 1.6]}}) == \
        points.study_points({"shear.strain": 0.05}, {"shear.duration": [0.8, 1.6]})


def test_point_names_are_what_differs_from_the_study_base():
    base = {"n_particles": 200}
    study = {"k": [5000.0, 10000.0], "p0": [50.0, 100.0], "gamma_b": 0.0}
    found, members = points.expand_studies(base, {"s": study})
    names = points.study_point_names(base, study, found, members["s"])
    assert sorted(names.values()) == ["base", "k=5000", "k=5000,p0=50", "p0=50"]
    by_name = {name: found[pid] for pid, name in names.items()}
    assert by_name["base"]["k"] == 10000.0 and by_name["base"]["gamma_b"] == 0.0
    assert by_name["k=5000,p0=50"]["p0"] == 50.0
    picked = {"points": [{"loading": "quasistatic"}, {"dt_fraction": 2e-05}]}
    found, members = points.expand_studies({}, {"p": picked})
    assert sorted(points.study_point_names({}, picked, found, members["p"]).values()) == [
        "dt_fraction=2e-05", "loading=quasistatic"]
    many = params.validate({key: _changed(value) for key, value in params.defaults().items()
                            if isinstance(value, int | float) and not key.startswith("quasistatic.")})
    assert points.point_name(many, params.defaults()) == point_id(many)


def test_a_study_adds_protocols_that_are_no_parameters():
    base = {"n_particles": 100}
    with_moduli, _ = points.expand_studies(base, {"m": {"protocols": ["moduli"], "k": [5000.0]}})
    without, _ = points.expand_studies(base, {"plain": {"k": [5000.0]}})
    assert list(with_moduli) == list(without)  # the same point: protocols enter no id
    assert points.study_protocols({"protocols": ["moduli"]}) == ["moduli"]
    assert points.study_protocols({"k": 5000.0}) == [] and points.study_protocols(None) == []
    assert points.study_point_names(base, {"protocols": ["moduli"]}, without, list(without)) == {
        pid: "k=5000" for pid in without}


@pytest.mark.parametrize(("listed", "message"), [
    (["modulus"], "protocols: 'modulus' is not a protocol a study can add; choose from moduli"),
    (["shear"], "protocols: 'shear' is not a protocol a study can add (run for every point); "
                "choose from moduli"),
])
def test_an_unknown_study_protocol_is_one_line_naming_it(listed, message):
    with pytest.raises(ParameterError) as info:
        points.study_protocols({"protocols": listed})
    assert str(info.value) == message
