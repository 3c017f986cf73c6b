"""The stability map: two-disc collision and a small dense packing, with and without damping."""

from __future__ import annotations

import math

import pytest

from biaxial import params
from biaxial.accuracy.execution import (
    dense_prober,
    limits,
    minimiser_map,
    minimiser_prober,
    quasistatic_stress,
    two_disc_probe,
)
from biaxial.accuracy.plan import StabilitySettings
from biaxial.dem.protocols import prepare
from biaxial.errors import SimulationError
from engine_settings import engine

VERLET_LIMIT = 2.0 / math.pi  # omega dt < 2 for undamped velocity Verlet: dt_fraction < 2/pi


@pytest.fixture(scope="module")
def table1():
    return params.defaults()


def test_collision_at_the_papers_step_is_stable_and_accurate(table1):
    for damping in ("damped", "undamped"):
        probe = two_disc_probe(table1, 0.02, damping)
        assert probe.stable and probe.cause == ""
        assert probe.error < 0.01


def test_collision_beyond_the_verlet_limit_is_flagged_with_its_cause(table1):
    probe = two_disc_probe(table1, 0.8, "undamped")
    assert not probe.stable and math.isnan(probe.error)
    assert "amplifies the motion" in probe.cause and "dt_fraction = 0.8" in probe.cause


def test_undamped_collision_limit_lies_just_below_the_verlet_bound(table1):
    row, probes = limits(lambda f: two_disc_probe(table1, f, "undamped"),
                         [0.02, 0.1, 0.3, 0.5, 0.7, 1.0], tolerance=0.01, refine_steps=7)
    assert 0.55 < row["largest_stable"] < row["smallest_unstable"] <= VERLET_LIMIT * 1.01
    assert row["smallest_unstable"] / row["largest_stable"] < 1.01  # bisected
    assert row["largest_accurate"] < row["largest_stable"]
    assert "amplifies" in row["cause"]
    assert len(probes) == 6 + 2 * 7


def test_contact_damping_lowers_the_collision_limit(table1):
    grid = [0.1, 0.3, 0.5, 0.7]
    damped, _ = limits(lambda f: two_disc_probe(table1, f, "damped"), grid, 0.01, 6)
    undamped, _ = limits(lambda f: two_disc_probe(table1, f, "undamped"), grid, 0.01, 6)
    assert damped["largest_stable"] < undamped["largest_stable"]


@pytest.fixture(scope="module")
def packing():
    p = params.validate({"n_particles": 40})
    return p, prepare(engine(p), seed=3).state


@pytest.mark.parametrize("damping", ["damped", "undamped"])
def test_dense_packing_is_refused_by_the_engine_at_large_steps(packing, damping):
    p, state = packing
    probe = dense_prober(state, p, StabilitySettings(contact_times=30.0), damping, 0.01)
    fine, coarse = probe(0.02), probe(0.9)
    assert fine.stable and fine.error < 1e-3
    assert not coarse.stable
    assert "unstable simulation" in coarse.cause and "dt_fraction = 0.9" in coarse.cause


@pytest.fixture(scope="module")
def minimiser_packing():
    p = params.validate({"n_particles": 40, "loading": "quasistatic"})
    return p, prepare(engine(p), seed=4).state


def test_minimiser_steps_give_the_same_elastic_stress(minimiser_packing):
    p, state = minimiser_packing
    strain = 2e-3  # elastic: the minimum does not depend on how the box got there
    for key, grid in (("quasistatic.dt_max", [0.05, 0.4, 2.0]),
                      ("quasistatic.strain_step", [1e-4, 2e-3])):
        probe = minimiser_prober(state, p, key, grid[0], strain, key)
        for value in grid[1:]:
            result = probe(value)
            assert result.stable and result.error < 1e-3, (key, value, result)
            assert result.cost > 0


def test_a_minimiser_that_cannot_converge_is_flagged_with_its_cause(minimiser_packing):
    p, state = minimiser_packing
    with pytest.raises(SimulationError) as info:
        quasistatic_stress(state, {**p, "quasistatic.max_iterations": 3}, 2e-3)
    probe = minimiser_prober(state, {**p, "quasistatic.max_iterations": 100000},
                             "quasistatic.max_iterations", 100000, 2e-3, "starved minimiser")
    starved = probe(3)
    assert not starved.stable and starved.cause == str(info.value)


def test_minimiser_map_names_both_systems(minimiser_packing):
    p, _ = minimiser_packing
    settings = StabilitySettings(n_particles=30, dt_max=(0.1, 1.0), strain_steps=(5e-4, 2e-3),
                                 refine_steps=1, minimiser_strain=4e-3)
    limits_rows, probes = minimiser_map(p, settings)
    assert [r["system"] for r in limits_rows] == ["minimiser dt_max", "minimiser strain step"]
    assert all(r["cause"] == "" and r["largest_stable"] > 0 for r in limits_rows)
    assert {r["system"] for r in probes} == {"minimiser dt_max", "minimiser strain step"}
