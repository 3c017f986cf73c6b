"""Second derivatives of the elastic energy U = sum_c k Delta_c^2 / 2 (eq. 5 without damping):
the Hessian with respect to the disc positions and the mixed derivatives with respect to the
box strains, beside the contact kernel of ``forces``.

For a contact c of discs i, j with branch vector l = x_j - x_i (eq. 3), d = |l|, n = l/d,
overlap Delta = R - d (R = r_i + r_j, eq. 4) and force f = k Delta:

- Hessian block K = d^2 U_c / dl dl = k n n^T - (f/d)(I - n n^T) (N/m); the Hessian H of U
  has K on the diagonal blocks (i, i) and (j, j) and -K on (i, j) and (j, i).
- Box strains (compression positive, as the run files): the affine map l -> (I - eps) l.
  Then dU/deps_ab = sum_c f n_a l_b = Lx Ly sigma_ab, the stress of eq. 22 times the area,
  and its derivative with respect to l,

      Xi_ab = d^2 U_c / dl deps_ab = -k R n (n_a n_b) + f (e_a n_b + e_b n_a)      (N),

  for ab = xx, yy, xy (e_a the unit vector of axis a), enters disc j with a plus sign and
  disc i with a minus sign.

Degrees of freedom are ordered (x_0, y_0, x_1, y_1, ...). Assembly uses scipy.sparse.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse
from numba import njit

from biaxial.dem.measure import _contact_list

STRAINS = ("xx", "yy", "xy")  # the box strains of the mixed derivatives, in column order


@njit(cache=True, nogil=True, error_model="numpy")
def contact_derivatives(discs, pairs, Lx, Ly, k):  # pragma: no cover - compiled
    """The contacts of the discs group (``State.discs``) over a pairs group (a half pair list,
    ``neighbours``) in the box ``Lx, Ly`` (m) and their second derivatives of U, with
    stiffness ``k`` (N/m).

    Returns (contact_i, contact_j, block, mixed): for each contact its discs, ``block[c]`` =
    (K_xx, K_xy, K_yy) of its Hessian block (N/m) and ``mixed[c, s]`` = (Xi_x, Xi_y) of the
    strain ``STRAINS[s]`` (N), both with respect to the branch vector x_j - x_i.
    """
    x, y, vx, vy, r, inv_mass, fx, fy = discs
    contact_i, contact_j, branch_x, branch_y, n_c = _contact_list(discs, pairs, Lx, Ly)
    block = np.empty((n_c, 3))
    mixed = np.empty((n_c, 3, 2))
    for c in range(n_c):
        lx = branch_x[c]
        ly = branch_y[c]
        d = np.sqrt(lx * lx + ly * ly)
        nx = lx / d
        ny = ly / d
        touch = r[contact_i[c]] + r[contact_j[c]]
        f = k * (touch - d)
        t = f / d
        block[c, 0] = k * nx * nx - t * (1.0 - nx * nx)
        block[c, 1] = (k + t) * nx * ny
        block[c, 2] = k * ny * ny - t * (1.0 - ny * ny)
        kr = k * touch
        mixed[c, 0, 0] = -kr * nx * nx * nx + 2.0 * f * nx
        mixed[c, 0, 1] = -kr * nx * nx * ny
        mixed[c, 1, 0] = -kr * ny * ny * nx
        mixed[c, 1, 1] = -kr * ny * ny * ny + 2.0 * f * ny
        mixed[c, 2, 0] = -kr * nx * nx * ny + f * ny
        mixed[c, 2, 1] = -kr * nx * ny * ny + f * nx
    return contact_i[:n_c], contact_j[:n_c], block, mixed


def hessian(contact_i: np.ndarray, contact_j: np.ndarray, block: np.ndarray, n: int) -> scipy.sparse.csc_matrix:
    """The Hessian of U (2n x 2n, N/m, sparse) from the contacts' blocks."""
    kxx, kxy, kyy = block[:, 0], block[:, 1], block[:, 2]
    rows, cols, values = [], [], []
    for a, b, sign in ((contact_i, contact_i, 1.0), (contact_j, contact_j, 1.0),
                       (contact_i, contact_j, -1.0), (contact_j, contact_i, -1.0)):
        for da, db, value in ((0, 0, kxx), (0, 1, kxy), (1, 0, kxy), (1, 1, kyy)):
            rows.append(2 * a + da)
            cols.append(2 * b + db)
            values.append(sign * value)
    return scipy.sparse.coo_matrix(
        (np.concatenate(values), (np.concatenate(rows), np.concatenate(cols))),
        shape=(2 * n, 2 * n)).tocsc()


def mixed_derivatives(contact_i: np.ndarray, contact_j: np.ndarray, mixed: np.ndarray, n: int) -> np.ndarray:
    """d^2 U / dx deps (2n x 3, N): one column per strain of ``STRAINS``."""
    xi = np.zeros((n, 2, len(STRAINS)))
    per_contact = mixed.transpose(0, 2, 1)  # (contact, axis, strain)
    np.add.at(xi, contact_j, per_contact)
    np.add.at(xi, contact_i, -per_contact)
    return xi.reshape(2 * n, len(STRAINS))
