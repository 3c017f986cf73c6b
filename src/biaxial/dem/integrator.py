"""Velocity-Verlet time stepping of discs in a deforming periodic box (eq. 2).

One step of length dt:

1. half kick   v += dt/2 (f - gamma_b v) / m
2. drift       x += dt v, then the box moves L -> L' and positions follow affinely,
               x -> x L'/L (peculiar velocities are left as they are)
3. forces      f = contact forces at the new positions (eq. 5)
4. half kick   v += dt/2 (f - gamma_b v) / m

Each box axis either follows a prescribed path (``path_x/y`` of length n_total + 1, one
value per step boundary: the strain-controlled protocols) or is driven by its stress-controlled
wall of eqs. 7-8, m_w d2L_x/dt2 = -gamma_w dL_x/dt + (sigma_xx - target_xx) L_y (and
x <-> y), integrated by the same velocity-Verlet scheme: both axes in the preparation
(target p0), one axis in a mixed-control path segment (its target the held stress).

The kernel returns early with ``REBUILD`` when the neighbour list might miss a contact
(after step 2, before step 3); the caller rebuilds and calls again with ``resume`` set,
which completes the interrupted step first. It also returns early, with a status naming the
cause, when the motion becomes unphysical (``UNSTABLE_*``), so that nothing unstable is
ever measured or written.

The kernels take their arguments grouped by what they hold, as named tuples (which numba
compiles): the discs (``state.Discs``: positions, velocities, radii, inverse masses, forces),
the box array (``box[LX:]``, below), the pair list and the state it was built for
(``neighbours.Pairs``, ``neighbours.ListReference``), the contact law (``forces.ContactLaw``),
the time stepping (:class:`Motion`) and how each axis of the box moves (:class:`BoxControl`).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np
from numba import njit

from biaxial.dem.forces import contact_forces
from biaxial.dem.neighbours import needs_rebuild

DONE = 0
REBUILD = 1
UNSTABLE_MOTION = 2
UNSTABLE_NONFINITE = 3
UNSTABLE_OVERLAP = 4
UNSTABLE_BOX = 5

STATUS_CAUSE = {
    UNSTABLE_MOTION: "a particle moved more than a quarter of r_min in one time step",
    UNSTABLE_NONFINITE: "positions or velocities became non-finite",
    UNSTABLE_OVERLAP: "an overlap exceeded half the sum of the two radii",
    UNSTABLE_BOX: "the box collapsed or exploded (a box length left (0, 1e6) m or became non-finite)",
}

# box[] slots: current lengths, wall velocities, stress of the last force evaluation (N/m)
LX, LY, VLX, VLY, SXX, SYY, SXY = range(7)
BOX_SLOTS = 7
MAX_REL_OVERLAP = 0.5


class Motion(NamedTuple):
    """The time stepping of eq. 2: time step ``dt`` (s), background damping ``gamma_b``
    (N s/m) on the peculiar velocity, and ``max_step`` (m), the largest displacement of a disc
    in one step before the motion counts as unstable."""

    dt: float
    gamma_b: float
    max_step: float


class BoxControl(NamedTuple):
    """How each box axis moves: ``wall_x`` (``wall_y``) selects the stress-controlled wall of
    eqs. 7-8 (mass ``wall_mass`` kg, damping ``gamma_w`` N s/m, target stress ``target_xx``,
    ``target_yy`` N/m) for that axis instead of its prescribed lengths ``path_x`` (``path_y``,
    m, one per step boundary; may be empty for a wall axis)."""

    wall_x: bool
    wall_y: bool
    path_x: np.ndarray
    path_y: np.ndarray
    wall_mass: float
    gamma_w: float
    target_xx: float
    target_yy: float


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def _kick(discs, gamma_b, half_dt):  # pragma: no cover - compiled
    """Half kick of the peculiar velocities, v += half_dt (f - gamma_b v) / m."""
    vx, vy, fx, fy, inv_mass = discs.vx, discs.vy, discs.fx, discs.fy, discs.inv_mass
    for i in range(vx.shape[0]):
        c = half_dt * inv_mass[i]
        vx[i] += c * (fx[i] - gamma_b * vx[i])
        vy[i] += c * (fy[i] - gamma_b * vy[i])


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def _drift(discs, dt, scale_x, scale_y, reference, ref_scale_x, ref_scale_y):  # pragma: no cover
    """Move by ``dt`` v, map affinely by ``scale_x, scale_y``; return (max squared peculiar
    displacement since the list build of ``reference``, whose positions map by
    ``ref_scale_x, ref_scale_y`` to the new box, max squared step), m^2."""
    x, y, vx, vy = discs.x, discs.y, discs.vx, discs.vy
    x_ref, y_ref = reference.x, reference.y
    max_disp_sq = 0.0
    max_step_sq = 0.0
    for i in range(x.shape[0]):
        step_x = dt * vx[i]
        step_y = dt * vy[i]
        xi = (x[i] + step_x) * scale_x
        yi = (y[i] + step_y) * scale_y
        x[i] = xi
        y[i] = yi
        dx = xi - x_ref[i] * ref_scale_x
        dy = yi - y_ref[i] * ref_scale_y
        max_disp_sq = max(max_disp_sq, dx * dx + dy * dy)
        max_step_sq = max(max_step_sq, step_x * step_x + step_y * step_y)
    return max_disp_sq, max_step_sq


@njit(cache=True, nogil=True, error_model="numpy")
def _wall_kick(box, control, half_dt):  # pragma: no cover - compiled
    """Half kick of the velocities of the walls of eqs. 7-8 on the wall axes of ``control``."""
    c = half_dt / control.wall_mass
    if control.wall_x:
        box[VLX] += c * ((box[SXX] - control.target_xx) * box[LY] - control.gamma_w * box[VLX])
    if control.wall_y:
        box[VLY] += c * ((box[SYY] - control.target_yy) * box[LX] - control.gamma_w * box[VLY])


@njit(cache=True, nogil=True, error_model="numpy")
def evaluate_forces(discs, box, pairs, law):  # pragma: no cover - compiled
    """Forces and stress (eq. 22) of the current state with the contact ``law`` into
    ``discs.fx, discs.fy`` and ``box[SXX:]``; returns the largest overlap ratio."""
    Lx = box[LX]
    Ly = box[LY]
    s_xx, s_yy, s_xy, max_rel = contact_forces(discs, pairs, Lx, Ly, box[VLX] / Lx, box[VLY] / Ly, law)
    box[SXX] = s_xx / (Lx * Ly)
    box[SYY] = s_yy / (Lx * Ly)
    box[SXY] = s_xy / (Lx * Ly)
    return max_rel


@njit(cache=True, nogil=True, error_model="numpy")
def advance(discs, box, pairs, reference, law, motion, control, step0, n_steps, resume):  # pragma: no cover - compiled
    """Advance up to ``n_steps`` steps; return (completed steps, status).

    The prescribed lengths of ``control`` are indexed by the global step number ``step0 +
    completed``. On entry ``discs.fx, discs.fy`` and ``box[SXX:]`` must hold the forces and
    stress of the current positions; ``resume`` completes a step interrupted by ``REBUILD``.
    """
    dt = motion.dt
    gamma_b = motion.gamma_b
    wall_x = control.wall_x
    wall_y = control.wall_y
    half_dt = 0.5 * dt
    done = 0
    max_step_sq = motion.max_step * motion.max_step
    while done < n_steps:
        Lx = box[LX]
        Ly = box[LY]
        if not resume:
            _kick(discs, gamma_b, half_dt)
            _wall_kick(box, control, half_dt)
            Lx_new = Lx + dt * box[VLX] if wall_x else control.path_x[step0 + done + 1]
            Ly_new = Ly + dt * box[VLY] if wall_y else control.path_y[step0 + done + 1]
            if not (0.0 < Lx_new < 1e6 and 0.0 < Ly_new < 1e6):
                return done, UNSTABLE_BOX
            scale_x = Lx_new / Lx
            scale_y = Ly_new / Ly
            disp_sq, step_sq = _drift(discs, dt, scale_x, scale_y, reference,
                                      Lx_new / reference.Lx, Ly_new / reference.Ly)
            box[LX] = Lx_new
            box[LY] = Ly_new
            if not wall_x:
                box[VLX] = np.log(scale_x) / dt * Lx_new
            if not wall_y:
                box[VLY] = np.log(scale_y) / dt * Ly_new
            if not (step_sq <= max_step_sq):
                return done, UNSTABLE_MOTION if np.isfinite(step_sq) else UNSTABLE_NONFINITE
            if needs_rebuild(disp_sq, Lx_new, Ly_new, reference):
                return done, REBUILD
        resume = False
        max_rel = evaluate_forces(discs, box, pairs, law)
        _kick(discs, gamma_b, half_dt)
        _wall_kick(box, control, half_dt)
        done += 1
        if max_rel > MAX_REL_OVERLAP:
            return done, UNSTABLE_OVERLAP
    return done, DONE
