"""The head-on collision of two smallest discs: the engine against the analytic linear
spring-dashpot (contact time pi/omega, restitution exp(-eta pi/omega), eqs. 5-6).

The engine's time-step stability and accuracy are probed on this system (``accuracy.execution``)
and tested against the analytic result.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import numpy as np

from biaxial.dem.simulation import Simulation
from biaxial.dem.state import make_state
from biaxial.errors import SimulationError

if TYPE_CHECKING:
    from biaxial.params.engine import EngineSettings


def analytic_collision(settings: EngineSettings) -> tuple[float, float]:
    """(contact time s, restitution) of two smallest discs with the stiffness k and damping
    gamma_p of ``settings.contact``."""
    m_reduced = settings.discs.smallest_mass / 2.0
    eta = settings.contact.gamma_p / (2.0 * m_reduced)
    omega = math.sqrt(settings.contact.k / m_reduced - eta**2)
    return math.pi / omega, math.exp(-eta * math.pi / omega)


def collide(settings: EngineSettings, speed: float = 0.01) -> tuple[float, float]:
    """Simulate the head-on collision at the ramps' time step of ``settings``, the discs
    approaching at ``speed`` m/s each: (contact time s, restitution).

    Raises SimulationError when the engine refuses a step, or when the discs do not separate
    within 20 contact times.
    """
    r = settings.discs.r_min
    box = 40.0 * r
    gap = 1e-3 * r
    state = make_state([0.5 * box - r - gap / 2, 0.5 * box + r + gap / 2], [0.5 * box] * 2,
                       [speed, -speed], [0.0, 0.0], [r, r], box, box, settings.discs.density)
    sim = Simulation(state, settings)
    t_contact, _ = analytic_collision(settings)
    hold = np.full(2, box)
    previous_gap, previous_time, start = math.inf, 0.0, None
    while sim.time < 20.0 * t_contact + gap / speed:
        sim.follow_path(hold, hold)
        order = np.argsort(sim.state.ids)
        x = sim.state.x[order]
        distance = abs(x[1] - x[0]) - 2.0 * r
        crossing = previous_time + sim.dt * previous_gap / (previous_gap - distance) \
            if math.isfinite(previous_gap) else sim.time
        if start is None and distance < 0.0:
            start = crossing
        elif start is not None and distance >= 0.0:
            v = sim.state.vx[order]
            return crossing - start, (v[1] - v[0]) / (2.0 * speed)
        previous_gap, previous_time = distance, sim.time
    raise SimulationError(f"the two discs did not separate (dt_fraction = {settings.steps.fraction})")
