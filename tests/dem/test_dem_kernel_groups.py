"""The kernels' argument groups: built from the simulation's current arrays, and of one numba
type whatever number types a caller passes (one compiled specialisation per kernel)."""

import numpy as np
from helpers import constant_box_steps, engine_params
from test_dem_integrator import jammed_ish_state

from biaxial.dem import integrator
from biaxial.dem.simulation import Simulation
from engine_settings import engine


def test_the_discs_group_follows_the_state_through_neighbour_rebuilds():
    """The rebuild re-sorts the state into new arrays: the group the kernels get is rebuilt with
    it, so the kernels write the forces and move the discs the simulation reports."""
    p = engine_params(**{"n_particles": 300, "prepare.packing_fraction": 0.5})
    sim = Simulation(jammed_ish_state(2, p, 0.3), engine(p))
    first = sim.discs
    constant_box_steps(sim, 400)
    assert sim.neighbours.n_builds > 1
    s = sim.state
    assert first[0] is not s.x
    for held, current in zip(sim.discs, (s.x, s.y, s.vx, s.vy, s.r, s.inv_mass, sim.fx, sim.fy), strict=True):
        assert held is current


def test_walls_and_paths_given_as_integers_step_as_floats_in_one_specialisation(small_params):
    """The same steps with the wall mass, damping and targets given as ints and as floats: the
    same positions and box, and ``advance`` compiled for one argument type only."""
    p = small_params
    sims = [Simulation(jammed_ish_state(3, p, 0.0), engine(p)) for _ in range(2)]
    for sim, number in zip(sims, (int, float), strict=True):
        sim.run_walls(50, number(1), number(10), number(100))
        path = np.full(51, sim.box[integrator.LX])
        sim.follow_mixed_path(path, None, number(1), number(10), (number(0), number(100)))
    np.testing.assert_array_equal(sims[0].state.x, sims[1].state.x)
    np.testing.assert_array_equal(sims[0].box, sims[1].box)
    assert len(integrator.advance.signatures) == 1
