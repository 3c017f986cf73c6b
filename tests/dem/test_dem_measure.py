"""Stress (eq. 22) and fabric stiffness (eq. 23) against independent results."""

import numpy as np
import pytest
from helpers import all_pairs, engine_params
from test_dem_integrator import jammed_ish_state

from biaxial.dem.simulation import Simulation
from biaxial.dem.state import make_state
from engine_settings import engine


def elastic_energy_after_stretch(state, p, stretch_x, stretch_y):
    s = make_state(state.x * stretch_x, state.y * stretch_y, state.vx, state.vy, state.r,
                   state.Lx * stretch_x, state.Ly * stretch_y, p["density"])
    return Simulation(s, engine(p)).measure()["elastic_energy"]


def test_stress_is_minus_the_strain_derivative_of_the_elastic_energy():
    """sigma_xx = -(1/Ly) dE/dLx under an affine stretch (compression positive)."""
    p = engine_params(**{"n_particles": 300, "prepare.packing_fraction": 0.5})
    state = jammed_ish_state(4, p, 0.0)
    m = Simulation(state, engine(p)).measure()
    assert m["n_contacts"] > 200
    h = 1e-7
    area = state.Lx * state.Ly
    dE_x = (elastic_energy_after_stretch(state, p, 1 + h, 1) - elastic_energy_after_stretch(state, p, 1 - h, 1)) / (2 * h)
    dE_y = (elastic_energy_after_stretch(state, p, 1, 1 + h) - elastic_energy_after_stretch(state, p, 1, 1 - h)) / (2 * h)
    assert m["sigma_xx"] == pytest.approx(-dE_x / area, rel=1e-6)
    assert m["sigma_yy"] == pytest.approx(-dE_y / area, rel=1e-6)
    assert m["sigma_xx"] > 0 and m["sigma_yy"] > 0


def test_stress_equals_an_independent_virial_sum():
    p = engine_params(**{"n_particles": 300, "prepare.packing_fraction": 0.5})
    state = jammed_ish_state(5, p, 0.0)
    m = Simulation(state, engine(p)).measure()
    Lx, Ly = state.Lx, state.Ly
    lx, ly, d, overlap = all_pairs(state)
    overlap = np.clip(overlap, 0, None)
    f = p["k"] * overlap / d  # force magnitude over distance; half of each pair counted twice
    sigma = np.array([[np.sum(f * lx * lx), np.sum(f * lx * ly)],
                      [np.sum(f * ly * lx), np.sum(f * ly * ly)]]) / (2 * Lx * Ly)
    assert m["sigma_xx"] == pytest.approx(sigma[0, 0], rel=1e-12)
    assert m["sigma_yy"] == pytest.approx(sigma[1, 1], rel=1e-12)
    assert m["sigma_xy"] == pytest.approx(sigma[0, 1], rel=1e-9, abs=1e-12 * sigma[0, 0])
    assert m["n_contacts"] == pytest.approx(np.count_nonzero(overlap) / 2)


def triangular_lattice(n_x, n_y, radius, spacing):
    """Equal discs on a triangular lattice filling a periodic n_x by n_y (even) box."""
    i, j = np.meshgrid(np.arange(n_x), np.arange(n_y), indexing="xy")
    x = (i + 0.5 * (j % 2)) * spacing
    y = j * spacing * np.sqrt(3) / 2
    return x.ravel() + 1e-3 * spacing, y.ravel() + 1e-3 * spacing, n_x * spacing, n_y * spacing * np.sqrt(3) / 2


@pytest.mark.parametrize("rotation", [False, True])
def test_triangular_lattice_stiffness_and_stress_are_analytic(rotation):
    """Bonds at 0, 60, 120 degrees: sum cos^4 = sum sin^4 = 9/8, sum cos^2 sin^2 = 3/8 per disc."""
    p = engine_params()
    radius, overlap = 5e-3, 1e-4
    spacing = 2 * radius - overlap
    x, y, Lx, Ly = triangular_lattice(12, 14, radius, spacing)
    if rotation:  # the same lattice with x and y swapped: bonds at 30, 90, 150 degrees
        x, y, Lx, Ly = y, x, Ly, Lx
    n = x.size
    zeros = np.zeros(n)
    m = Simulation(make_state(x, y, zeros, zeros, np.full(n, radius), Lx, Ly, p["density"]), engine(p)).measure()
    area_per_disc = spacing**2 * np.sqrt(3) / 2
    per_bond = p["k"] * (2 * radius) * spacing / area_per_disc
    assert m["n_contacts"] == 3 * n
    assert m["C1111"] == pytest.approx(9 / 8 * per_bond, rel=1e-12)
    assert m["C2222"] == pytest.approx(9 / 8 * per_bond, rel=1e-12)
    assert m["C1122"] == pytest.approx(3 / 8 * per_bond, rel=1e-12)
    assert abs(m["C1112"]) < 1e-12 * per_bond and abs(m["C2212"]) < 1e-12 * per_bond
    assert m["B"] == pytest.approx(0.75 * per_bond, rel=1e-12)
    assert m["G"] == pytest.approx(0.375 * per_bond, rel=1e-12)
    assert abs(m["anisotropy"]) < 1e-12
    sigma = p["k"] * overlap * spacing * 1.5 / area_per_disc
    assert m["sigma_xx"] == pytest.approx(sigma, rel=1e-12)
    assert m["sigma_yy"] == pytest.approx(sigma, rel=1e-12)
    assert m["coordination"] == pytest.approx(6.0)
    assert m["rattler_fraction"] == 0.0
    assert m["elastic_energy"] == pytest.approx(3 * n * 0.5 * p["k"] * overlap**2, rel=1e-9)


def contact_matrix(state):
    return all_pairs(state)[3] > 0


def test_rattlers_are_peeled_iteratively(small_packing, small_params):
    """Rattlers (fewer than 3 contacts, removed until none is left) against a dense-matrix peel."""
    p = small_params
    s = small_packing.state
    f = 1.002  # loosen a little: more rattlers, and some only after their neighbours go
    state = make_state(s.x * f, s.y * f, s.vx, s.vy, s.r, s.Lx * f, s.Ly * f, p["density"])
    contacts = contact_matrix(state)
    alive = np.ones(state.n, dtype=bool)
    rounds = 0
    while True:
        degree = (contacts & alive[None, :]).sum(axis=1)
        drop = alive & (degree < 3)
        if not drop.any():
            break
        alive &= ~drop
        rounds += 1
    assert rounds >= 2 and 0 < (~alive).sum() < state.n
    m = Simulation(state, engine(p)).measure()
    assert m["rattler_fraction"] == pytest.approx((~alive).sum() / state.n)
    kept = contacts[np.ix_(alive, alive)].sum() / 2
    assert m["coordination_nonrattler"] == pytest.approx(2 * kept / alive.sum())
    assert m["coordination"] == pytest.approx(contacts.sum() / state.n)
