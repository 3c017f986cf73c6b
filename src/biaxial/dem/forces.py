"""Normal contact forces of frictionless discs (paper eq. 5) over a half Verlet list.

For a pair p, q with branch vector l = x_q - x_p (eq. 3), overlap Delta = r_p + r_q - |l|
(eq. 4) and unit normal n = l/|l|, the force on p is

    f^pq = -(k Delta + gamma_p dDelta/dt) n     if Delta > 0, else 0,

and q feels the opposite. dDelta/dt = -n . (v_q - v_p + D l), with D = diag(rate_x, rate_y)
the affine strain rate of the box (peculiar velocities plus the affine flow). The force is
not clipped at the end of a contact, exactly as eq. 5 is written (it may turn slightly
attractive while the overlap closes; the analytic restitution coefficient assumes the same).
No tangential force, no rotation.

The same loop accumulates the elastic stress sums of eq. 22, k sum Delta n_i l_j (N m; divide
by the box area for the stress), and the largest overlap relative to r_p + r_q.

The kernel takes the discs group (``State.discs``), the pairs group (``neighbours``), the box
and its affine rates as numbers, and the contact law (k, gamma_p): the stiffness (N/m) and
damping (N s/m) of eq. 5. The elastic law (k, None) gives the elastic forces, -dU/dx of
U = sum_c k Delta^2 / 2, with the damping term compiled out (numba prunes a branch on a None
argument when it compiles the kernel for it): the minimiser's force evaluations load no
velocities and compute no overlap rates.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def contact_forces(discs, pairs, Lx, Ly, rate_x, rate_y, law):  # pragma: no cover - compiled
    """Fill the forces ``fx, fy`` (N) of ``discs`` with the contact forces over ``pairs`` in
    the box ``Lx, Ly`` (m) deforming at the affine rates ``rate_x, rate_y`` (1/s), with the
    contact ``law`` (k, gamma_p), or (k, None) for the elastic forces; return (S_xx, S_yy,
    S_xy, max_rel_overlap).

    S_ij = k sum_c Delta n_i l_j over contacts (N m), so sigma_ij = S_ij / (Lx Ly) (eq. 22).
    """
    k, gamma_p = law
    return _pair_forces(discs, pairs, Lx, Ly, rate_x, rate_y, k, gamma_p)


@njit(cache=True, nogil=True, error_model="numpy", fastmath={"contract", "arcp", "nsz"})
def _pair_forces(discs, pairs, Lx, Ly, rate_x, rate_y, k, gamma_p):  # pragma: no cover - compiled
    """:func:`contact_forces` with the law's stiffness ``k`` and damping ``gamma_p`` as
    arguments, so that a None ``gamma_p`` compiles without the damping term."""
    x, y, vx, vy, r, inv_mass, fx, fy = discs
    pair_start, pair_j, pair_sx, pair_sy = pairs
    n = x.shape[0]
    fx[:] = 0.0
    fy[:] = 0.0
    s_xx = 0.0
    s_yy = 0.0
    s_xy = 0.0
    max_rel = 0.0
    for i in range(n):
        xi = x[i]
        yi = y[i]
        vxi = vx[i]
        vyi = vy[i]
        ri = r[i]
        fxi = 0.0
        fyi = 0.0
        for p in range(pair_start[i], pair_start[i + 1]):
            j = pair_j[p]
            lx = x[j] + pair_sx[p] * Lx - xi
            ly = y[j] + pair_sy[p] * Ly - yi
            d2 = lx * lx + ly * ly
            touch = ri + r[j]
            if d2 < touch * touch:
                d = np.sqrt(d2)
                inv_d = 1.0 / d
                nx = lx * inv_d
                ny = ly * inv_d
                overlap = touch - d
                f_spring = k * overlap
                fn = f_spring
                if gamma_p is not None:
                    overlap_rate = -(nx * (vx[j] - vxi + rate_x * lx) + ny * (vy[j] - vyi + rate_y * ly))
                    fn += gamma_p * overlap_rate
                fnx = fn * nx
                fny = fn * ny
                fxi -= fnx
                fyi -= fny
                fx[j] += fnx
                fy[j] += fny
                s_xx += f_spring * nx * lx
                s_yy += f_spring * ny * ly
                s_xy += f_spring * nx * ly
                rel = overlap / touch
                if rel > max_rel:
                    max_rel = rel
        fx[i] += fxi
        fy[i] += fyi
    return s_xx, s_yy, s_xy, max_rel
