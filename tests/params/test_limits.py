"""Upper bounds of every size a parameter set or a workflow config asks for (params.limits)."""

import math

import pytest

from biaxial import params
from biaxial.dem import scales
from biaxial.dem.box import PROTOCOLS, preset_path
from biaxial.errors import ParameterError
from biaxial.params import limits, points


@pytest.mark.parametrize("key", ["n_particles", "n_samples", "quasistatic.max_iterations", "cyclic.cycles"])
def test_a_single_key_is_bounded_by_its_schema_maximum(key):
    bound = params.schema()["properties"][key]["maximum"]
    with pytest.raises(ParameterError, match=rf"'{key}': {bound + 1} is greater than the maximum of {bound}"):
        params.validate({key: bound + 1})


def test_the_steps_of_a_ramp_are_bounded_as_duration_over_dt():
    dt = scales.time_step(params.defaults())
    params.validate({"shear.duration": 0.99 * limits.MAX_STEPS * dt})
    with pytest.raises(ParameterError, match=r"'shear\.duration': the shear path takes 1\.01e\+09 time steps"):
        params.validate({"shear.duration": 1.01 * limits.MAX_STEPS * dt})
    # the step depends on dt_fraction: a coarser step makes the same duration acceptable
    params.validate({"shear.duration": 1.01 * limits.MAX_STEPS * dt, "dt_fraction": 0.04})


def test_the_wall_preparation_is_bounded_by_its_longest_time_in_steps():
    dt = scales.time_step(params.defaults(), "prepare.dt_fraction")
    with pytest.raises(ParameterError, match=r"'prepare\.max_time'"):
        params.validate({"prepare.max_time": 1.01 * limits.MAX_STEPS * dt})
    # the minimising preparation takes no time steps
    params.validate({"prepare.max_time": 1.01 * limits.MAX_STEPS * dt, "prepare.method": "minimise"})


def test_quasistatic_increments_are_bounded_by_the_strain_travelled_over_the_step():
    base = {"loading": "quasistatic"}
    travel = params.defaults()["shear.strain"]  # the longest of the two fitted paths
    params.validate({**base, "quasistatic.strain_step": travel / (0.9 * limits.MAX_INCREMENTS)})
    with pytest.raises(ParameterError, match=r"'quasistatic\.strain_step': the shear path takes about"):
        params.validate({**base, "quasistatic.strain_step": travel / (1.1 * limits.MAX_INCREMENTS)})


def test_a_step_larger_than_every_sample_interval_is_one_increment_per_interval_not_an_error():
    full = params.validate({"loading": "quasistatic", "shear.strain": 0.01, "n_samples": 101})
    assert full["quasistatic.strain_step"] == params.defaults()["quasistatic.strain_step"]


def test_the_memory_estimate_counts_discs_and_the_samples_of_the_whole_path(monkeypatch):
    full = params.validate({"n_samples": 1001})
    # the cyclic path samples each of its 2 cycles x 2 + 1 segments as densely as its
    # shortest (a quarter cycle): 4 x 2 x (n_samples - 1) + 1 samples in all
    cyclic = {**full, "cyclic.cycles": 2}
    durations = [segment.duration for segment in preset_path("cyclic", cyclic).segments]
    assert limits.path_samples(durations, 1001) == 8 * 1000 + 1
    need = limits.job_bytes(full["n_particles"], 8001)
    monkeypatch.setattr(limits, "MAX_JOB_BYTES", need)
    limits.check_path(cyclic, "cyclic")
    monkeypatch.setattr(limits, "MAX_JOB_BYTES", need - 1)
    with pytest.raises(ParameterError, match=r"'n_samples': the cyclic run of 1000 discs and 8001 samples "
                                             r"needs about .* GiB of memory, above the limit of .* GiB per job"):
        limits.check_path(cyclic, "cyclic")
    # the discs' share names n_particles when it is the larger one
    monkeypatch.setattr(limits, "MAX_JOB_BYTES", limits.job_bytes(100_000, 201) - 1)
    with pytest.raises(ParameterError, match="'n_particles'"):
        params.validate({"n_particles": 100_000})


def test_paths_beyond_the_fitted_two_are_checked_only_where_asked_for():
    long_cycles = {"cyclic.cycles": 1000, "cyclic.duration": 20.0}  # 1.5e6 steps a cycle
    full = params.validate(long_cycles)  # the fitted two are within bounds
    assert set(PROTOCOLS) == {"isotropic", "shear"}
    with pytest.raises(ParameterError, match=r"'cyclic\.duration': the cyclic path takes"):
        limits.check_path(full, "cyclic")
    found, members = points.expand_studies({}, {"c": long_cycles})
    seeds = {"c": [1, 2]}
    points.check_workflow_size(found, members, seeds)
    with pytest.raises(ParameterError, match=r"study 'c', point 1: parameter 'cyclic\.duration'"):
        points.check_workflow_size(found, members, seeds, ["cyclic"])


def test_too_many_seeds_are_refused_naming_seeds_before_their_list_is_made():
    for seeds, count in ((100_000, 100_000), (10**15, 10**15), (list(range(limits.MAX_SEEDS + 1)), limits.MAX_SEEDS + 1)):
        with pytest.raises(ParameterError, match=rf"^seeds: {count} seeds, above the workflow's bound of {limits.MAX_SEEDS}"):
            points.seed_list(seeds)
    assert len(points.seed_list(limits.MAX_SEEDS)) == limits.MAX_SEEDS


def test_a_study_of_more_points_than_the_bound_is_refused_before_its_points_are_made():
    side = math.isqrt(limits.MAX_STUDY_POINTS) + 1
    study = {"k": [1000.0 + i for i in range(side)], "p0": [10.0 + i for i in range(side)]}
    with pytest.raises(ParameterError, match=f"has {side * side} points"):
        points.study_points({}, study)
    assert len(points.study_points({}, {"k": study["k"]})) == side


def test_realizations_are_counted_once_per_point_and_seed():
    found, members = points.expand_studies({}, {"a": {}, "b": {}})  # the same point twice
    half = limits.MAX_REALIZATIONS // 2
    points.check_workflow_size(found, members, {"a": list(range(half + 1)), "b": list(range(1, half + 2))})
    with pytest.raises(ParameterError, match=f"^seeds: the studies ask for {limits.MAX_REALIZATIONS + 1} realizations"):
        points.check_workflow_size(found, members, {"a": list(range(half + 1)), "b": list(range(half + 1, 2 * half + 1))})


@pytest.mark.parametrize("protocol", ["shear", "reversal", "cyclic", "biaxial"])
def test_the_bound_counts_the_samples_the_engine_records(protocol):
    from biaxial.dem.protocols import PathSchedule

    full = params.validate({"n_samples": 51, "cyclic.cycles": 2})
    path = preset_path(protocol, full)
    schedule = PathSchedule.for_path(path, scales.time_step(full), full["n_samples"])
    durations = [segment.duration for segment in path.segments]
    assert limits.path_samples(durations, full["n_samples"]) == schedule.sample_times.size
