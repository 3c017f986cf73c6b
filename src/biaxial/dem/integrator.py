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

The kernels take their arguments grouped by what they hold, as plain tuples (numba compiles
tuples of arrays and scalars and types a plain one in its compiled dispatcher, as it does a
single array; a named tuple it types in Python on every call): the discs (``State.discs``),
the box array (slots below), the pairs and their reference (``neighbours``), the contact law
(``forces``), the motion (dt, gamma_b, max_step): time step (s), background damping of eq. 2
(N s/m) and the largest displacement of a disc in one step (m) before the motion counts as
unstable, and how each axis of the box moves (:func:`box_control`).
"""

from __future__ import annotations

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


def box_control(path_x: np.ndarray | None, path_y: np.ndarray | None, wall_mass: float,
                gamma_w: float, target_xx: float, target_yy: float) -> tuple:
    """The control group of :func:`advance`, (wall_x, wall_y, path_x, path_y, wall_mass,
    gamma_w, target_xx, target_yy): each axis follows its prescribed lengths ``path_x``
    (``path_y``, m, one per step boundary) or, where that is None, is driven by its
    stress-controlled wall of eqs. 7-8 (mass ``wall_mass`` kg, damping ``gamma_w`` N s/m)
    toward its target stress ``target_xx`` (``target_yy``, N/m)."""
    empty = np.empty(0)
    return (path_x is None, path_y is None, empty if path_x is None else path_x,
            empty if path_y is None else path_y, float(wall_mass), float(gamma_w),
            float(target_xx), float(target_yy))


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def _kick(discs, gamma_b, half_dt):  # pragma: no cover - compiled
    """Half kick of the peculiar velocities, v += half_dt (f - gamma_b v) / m."""
    x, y, vx, vy, r, inv_mass, fx, fy = discs
    for i in range(vx.shape[0]):
        c = half_dt * inv_mass[i]
        vx[i] += c * (fx[i] - gamma_b * vx[i])
        vy[i] += c * (fy[i] - gamma_b * vy[i])


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def _drift(discs, dt, scale_x, scale_y, reference, ref_scale_x, ref_scale_y):  # pragma: no cover
    """Move by ``dt`` v, map affinely by ``scale_x, scale_y``; return (max squared peculiar
    displacement since the list build of ``reference``, whose positions map by
    ``ref_scale_x, ref_scale_y`` to the new box, max squared step), m^2."""
    x, y, vx, vy, r, inv_mass, fx, fy = discs
    x_ref, y_ref, Lx_ref, Ly_ref, r_max, skin = reference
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
    wall_x, wall_y, path_x, path_y, wall_mass, gamma_w, target_xx, target_yy = control
    c = half_dt / wall_mass
    if wall_x:
        box[VLX] += c * ((box[SXX] - target_xx) * box[LY] - gamma_w * box[VLX])
    if wall_y:
        box[VLY] += c * ((box[SYY] - target_yy) * box[LX] - gamma_w * box[VLY])


@njit(cache=True, nogil=True, error_model="numpy")
def evaluate_forces(discs, box, pairs, law):  # pragma: no cover - compiled
    """Forces and stress (eq. 22) of the current state with the contact ``law`` into the
    forces of ``discs`` and ``box[SXX:]``; returns the largest overlap ratio."""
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
    completed``. On entry the forces of ``discs`` and ``box[SXX:]`` must hold the forces and
    stress of the current positions; ``resume`` completes a step interrupted by ``REBUILD``.
    """
    dt, gamma_b, max_step = motion
    wall_x, wall_y, path_x, path_y, wall_mass, gamma_w, target_xx, target_yy = control
    x_ref, y_ref, Lx_ref, Ly_ref, r_max, skin = reference
    half_dt = 0.5 * dt
    done = 0
    max_step_sq = max_step * max_step
    while done < n_steps:
        Lx = box[LX]
        Ly = box[LY]
        if not resume:
            _kick(discs, gamma_b, half_dt)
            _wall_kick(box, control, half_dt)
            Lx_new = Lx + dt * box[VLX] if wall_x else path_x[step0 + done + 1]
            Ly_new = Ly + dt * box[VLY] if wall_y else path_y[step0 + done + 1]
            if not (0.0 < Lx_new < 1e6 and 0.0 < Ly_new < 1e6):
                return done, UNSTABLE_BOX
            scale_x = Lx_new / Lx
            scale_y = Ly_new / Ly
            disp_sq, step_sq = _drift(discs, dt, scale_x, scale_y, reference,
                                      Lx_new / Lx_ref, Ly_new / Ly_ref)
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
