"""Energy minimisation at fixed box: FIRE 2.0 over the elastic energy U = sum_c k Delta^2 / 2.

The quasi-static method (athermal quasi-static loading) and the minimising preparation move
the discs to the nearest minimum of U (eq. 5 without its damping term) at a fixed box. The
minimiser is FIRE 2.0 (Guenole et al., Comput. Mater. Sci. 175, 109584, 2020) with the
semi-implicit Euler integrator, the half step back when the power P = F.v turns
non-positive, and the published settings (dt growth 1.1, shrink 0.5, alpha shrink 0.99, at
most 2000 successive non-positive P; alpha0 and the delay are the parameters
quasistatic.fire_alpha0 and quasistatic.fire_delay, by default the published 0.25 and 20
steps). Each iteration is

1. P = F.v at the current positions;
2. P > 0: after ``delay`` positive steps in a row, dt <- min(1.1 dt, dt_max) and
   alpha <- 0.99 alpha; the velocity is then mixed toward the force after the kick;
   P <= 0 (after the first ``delay`` iterations): alpha <- alpha0, dt <- dt/2 (not below
   dt_min); in any case x <- x - dt v/2 and v <- 0, forces are recomputed;
3. v <- v + dt F/m, then (P > 0) v <- (1 - alpha) v + alpha |v| F/|F|;
4. x <- x + dt v, with dt cut so that no disc moves more than ``max_move``;
5. forces at the new positions.

All discs carry one mass m (the smallest disc's): U has one stiffness k for every contact,
so equal masses condition the iteration best, and the stability bound of the time step is
that of the dynamic method's smallest pair (dt in units of t_c).

The kernel takes the engine's groups like ``integrator.advance`` (the discs, the box array,
the pairs and their reference, the contact law, here without damping) and its settings: it
returns early with ``REBUILD`` when the neighbour list might miss a contact, and the caller
rebuilds, evaluates the forces again and calls it once more; the FIRE state (dt, alpha,
counters) lives in a small array so the minimisation continues where it stopped.

Two limits of the iteration are the caller's to handle. The forces cannot be resolved below
the rounding of the positions: a disc placed within one unit in the last place of its
coordinate, at most eps L (eps the double precision's 2.2e-16, L the longer box side), carries
a net force of order k eps L from that rounding alone (docs/quasistatic.md, "The stall at the
jamming point"), so a stopping force below :func:`force_resolution` would never be met. And
the kernel returns ``STALLED`` when the largest net force has not fallen below half its value
at the last progress within ``STALL_WINDOW`` iterations.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from biaxial.dem.integrator import (
    LX,
    LY,
    MAX_REL_OVERLAP,
    UNSTABLE_NONFINITE,
    UNSTABLE_OVERLAP,
    evaluate_forces,
)
from biaxial.dem.neighbours import needs_rebuild

RUNNING = -1  # stopping_status: no stop holds, the iteration goes on
CONVERGED = 0
REBUILD = 1
NOT_CONVERGED = 6  # beside the integrator's UNSTABLE_* codes
STUCK = 7
STALLED = 8

DT_GROW = 1.1
DT_SHRINK = 0.5
ALPHA_SHRINK = 0.99
MAX_NONPOSITIVE = 2000
DT_MIN_FRACTION = 0.02  # dt_min = 0.02 dt_start
RESOLUTION = 10.0  # force_resolution in units of k eps L: a margin over the rounding floor
STALL_WINDOW = 10_000  # iterations without the largest net force halving: a stall
STALL_PROGRESS = 0.5  # the factor by which the largest net force must fall to count as progress
MAX_RESTARTS = 3  # restarts of a stalled minimisation, each at half the previous dt_max

# slots of the FIRE state array
(DT, ALPHA, POSITIVE_RUN, NONPOSITIVE_RUN, ITERATIONS, EVALUATIONS,
 PROGRESS_FORCE_SQ, PROGRESS_AT) = range(8)
FIRE_SLOTS = 8


def fire_state(dt_start: float, alpha0: float, counted: np.ndarray | None = None) -> np.ndarray:
    """A fresh FIRE state: dt = dt_start (s), alpha = ``alpha0``, no progress recorded yet; the
    iteration and evaluation counters at 0 or, for a restart, those of ``counted``."""
    state = np.zeros(FIRE_SLOTS)
    state[DT] = dt_start
    state[ALPHA] = alpha0
    state[PROGRESS_FORCE_SQ] = np.inf
    if counted is not None:
        state[ITERATIONS] = state[PROGRESS_AT] = counted[ITERATIONS]
        state[EVALUATIONS] = counted[EVALUATIONS]
    return state


def force_resolution(k: float, Lx: float, Ly: float) -> float:
    """The smallest net force (N) a minimisation can be asked for: ``RESOLUTION`` k eps L,
    with eps the double precision's relative rounding and L = max(Lx, Ly) (m)."""
    return RESOLUTION * k * float(np.finfo(np.float64).eps) * max(Lx, Ly)


@njit(cache=True, nogil=True, error_model="numpy")
def stopping_status(counters, largest_sq, limit_sq, max_iterations):  # pragma: no cover - compiled
    """The stops a minimiser checks before each iteration, from the squared largest net force
    on a disc ``largest_sq`` (N^2) against ``limit_sq``: ``CONVERGED``, ``NOT_CONVERGED`` after
    ``max_iterations`` (``counters[ITERATIONS]``), ``STALLED`` when the largest net force has
    not fallen below ``STALL_PROGRESS`` times its value at the last progress for
    ``STALL_WINDOW`` iterations, else ``RUNNING``; records a progress in ``counters``
    (``PROGRESS_FORCE_SQ``, ``PROGRESS_AT``: the slots of the FIRE state)."""
    if largest_sq < limit_sq:
        return CONVERGED
    if counters[ITERATIONS] >= max_iterations:
        return NOT_CONVERGED
    if largest_sq < STALL_PROGRESS * STALL_PROGRESS * counters[PROGRESS_FORCE_SQ]:
        counters[PROGRESS_FORCE_SQ] = largest_sq
        counters[PROGRESS_AT] = counters[ITERATIONS]
    elif counters[ITERATIONS] - counters[PROGRESS_AT] >= STALL_WINDOW:
        return STALLED
    return RUNNING


@njit(cache=True, nogil=True, error_model="numpy")
def fire_iterate(discs, box, pairs, reference, law, settings, fire):  # pragma: no cover - compiled
    """FIRE iterations at the fixed box ``box[LX], box[LY]`` from the state ``fire``; returns
    a status. ``settings`` = (inv_mass, dt_start, dt_max, force_limit, max_iterations,
    max_move, alpha0, delay): the inverse mass of every disc (1/kg), the first and the largest
    step (s), the net force every disc must fall below (N), the iteration budget, the largest
    move of a disc in one iteration (m), FIRE's alpha0 and its delay (steps).

    On entry the forces of ``discs`` hold those of the current positions under ``law``
    (undamped). Stops with ``CONVERGED`` when every disc's net force is below
    ``force_limit`` (N), ``REBUILD`` (positions moved, forces not yet evaluated),
    ``NOT_CONVERGED`` after ``max_iterations`` (counted in ``fire[ITERATIONS]``), ``STUCK``
    after ``MAX_NONPOSITIVE`` successive non-positive powers, ``STALLED`` when the largest net
    force has not fallen below ``STALL_PROGRESS`` times its value at the last progress
    (``fire[PROGRESS_FORCE_SQ]``, squared, at iteration ``fire[PROGRESS_AT]``) for
    ``STALL_WINDOW`` iterations, or an ``UNSTABLE_*`` code of the integrator.
    """
    x, y, vx, vy, r, disc_inv_mass, fx, fy = discs
    inv_mass, dt_start, dt_max, force_limit, max_iterations, max_move, alpha0, delay = settings
    x_ref, y_ref, Lx_ref, Ly_ref, r_max, skin = reference
    n = x.shape[0]
    Lx = box[LX]
    Ly = box[LY]
    limit_sq = force_limit * force_limit
    max_move_sq = max_move * max_move
    dt_min = DT_MIN_FRACTION * dt_start
    while True:
        power = 0.0
        vv = 0.0
        ff = 0.0
        largest_sq = 0.0
        for i in range(n):
            f2 = fx[i] * fx[i] + fy[i] * fy[i]
            power += fx[i] * vx[i] + fy[i] * vy[i]
            vv += vx[i] * vx[i] + vy[i] * vy[i]
            ff += f2
            if f2 > largest_sq:
                largest_sq = f2
        if not np.isfinite(ff):
            return UNSTABLE_NONFINITE
        status = stopping_status(fire, largest_sq, limit_sq, max_iterations)
        if status != RUNNING:
            return status
        dt = fire[DT]
        mix = power > 0.0
        if mix:
            fire[POSITIVE_RUN] += 1
            fire[NONPOSITIVE_RUN] = 0
            if fire[POSITIVE_RUN] > delay:
                dt = min(dt * DT_GROW, dt_max)
                fire[ALPHA] *= ALPHA_SHRINK
            keep = 1.0 - fire[ALPHA]
            toward = fire[ALPHA] * np.sqrt(vv / ff) if ff > 0.0 else 0.0
        else:
            fire[POSITIVE_RUN] = 0
            fire[NONPOSITIVE_RUN] += 1
            if fire[NONPOSITIVE_RUN] > MAX_NONPOSITIVE:
                return STUCK
            if fire[ITERATIONS] >= delay:
                fire[ALPHA] = alpha0
                if dt * DT_SHRINK >= dt_min:
                    dt *= DT_SHRINK
            if vv > 0.0:
                # half step back (the positions lie between two checked ones: no rebuild needed)
                for i in range(n):
                    x[i] -= 0.5 * dt * vx[i]
                    y[i] -= 0.5 * dt * vy[i]
                    vx[i] = 0.0
                    vy[i] = 0.0
                evaluate_forces(discs, box, pairs, law)
                fire[EVALUATIONS] += 1
            keep = 1.0
            toward = 0.0
        fire[DT] = dt
        # kick, mix, then cut the step so that no disc moves more than max_move
        fastest_sq = 0.0
        kick = dt * inv_mass
        for i in range(n):
            vxi = keep * (vx[i] + kick * fx[i]) + toward * fx[i]
            vyi = keep * (vy[i] + kick * fy[i]) + toward * fy[i]
            vx[i] = vxi
            vy[i] = vyi
            fastest_sq = max(fastest_sq, vxi * vxi + vyi * vyi)
        step = dt
        if fastest_sq * dt * dt > max_move_sq:
            step = max_move / np.sqrt(fastest_sq)
        max_disp_sq = 0.0
        scale_x = Lx / Lx_ref
        scale_y = Ly / Ly_ref
        for i in range(n):
            x[i] += step * vx[i]
            y[i] += step * vy[i]
            dx = x[i] - x_ref[i] * scale_x
            dy = y[i] - y_ref[i] * scale_y
            max_disp_sq = max(max_disp_sq, dx * dx + dy * dy)
        fire[ITERATIONS] += 1
        if needs_rebuild(max_disp_sq, Lx, Ly, reference):
            return REBUILD
        max_rel = evaluate_forces(discs, box, pairs, law)
        fire[EVALUATIONS] += 1
        if max_rel > MAX_REL_OVERLAP:
            return UNSTABLE_OVERLAP
