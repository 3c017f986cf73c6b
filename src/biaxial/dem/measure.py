"""Measurements of a state: stress (eq. 22), fabric stiffness (eq. 23), moduli (eqs. 15-17),
anisotropy (eq. 24), contacts, coordination, energies.

Compression is positive (the project's convention): with l the branch vector and Delta_i = Delta n_i the
overlap vector of a contact,

    sigma_ij = k/(Lx Ly) sum_c Delta_i l_j                                   (eq. 22)
    C_ijkl   = k/(Lx Ly) sum_c (r_p + r_q) l_i n_j n_k n_l                   (eq. 23)

Eq. 23 is symmetric in all four indices, so C1212 = C1122. From the C's:
B = (C1111 + C2222 + 2 C1122)/4, A = (C1111 - C2222)/2, G = (C1111 + C2222 - 2 C1122)/4
(eqs. 15-17) and A/2B = (C1111 - C2222)/(C1111 + C2222 + 2 C1212) (eq. 24).

The kernels take the discs group (``State.discs``) and a pairs group (``neighbours``), the box
lengths and the stiffness as numbers.
"""

from __future__ import annotations

import numpy as np
from numba import njit

# Order of the raw sums returned by the kernel.
RAW = ("S_xx", "S_yy", "S_xy", "K1111", "K2222", "K1122", "K1112", "K2212",
       "n_contacts", "elastic_energy", "kinetic_energy", "n_rattlers", "n_contacts_nonrattler")

# name: (units, long_name) of every sampled variable of a run file, in output order.
VARIABLES = {
    "Lx": ("m", "box length in x"),
    "Ly": ("m", "box length in y"),
    "eps_xx": ("1", "true strain in x, -ln(Lx/Lx0), compression positive"),
    "eps_yy": ("1", "true strain in y, -ln(Ly/Ly0), compression positive"),
    "eps_v": ("1", "volumetric strain (eps_xx + eps_yy)/2"),
    "gamma": ("1", "deviatoric strain (eps_xx - eps_yy)/2"),
    "sigma_xx": ("N/m", "stress xx, eq. 22, compression positive"),
    "sigma_yy": ("N/m", "stress yy, eq. 22, compression positive"),
    "sigma_xy": ("N/m", "stress xy, eq. 22"),
    "sigma_v": ("N/m", "volumetric stress (pressure) (sigma_xx + sigma_yy)/2"),
    "tau": ("N/m", "deviatoric stress (sigma_xx - sigma_yy)/2"),
    "C1111": ("N/m", "fabric stiffness C1111, eq. 23"),
    "C2222": ("N/m", "fabric stiffness C2222, eq. 23"),
    "C1122": ("N/m", "fabric stiffness C1122, eq. 23"),
    "C1212": ("N/m", "fabric stiffness C1212, eq. 23 (equals C1122)"),
    "C1112": ("N/m", "fabric stiffness C1112, eq. 23"),
    "C2212": ("N/m", "fabric stiffness C2212, eq. 23"),
    "B": ("N/m", "bulk modulus (C1111 + C2222 + 2 C1122)/4, eq. 15"),
    "G": ("N/m", "shear modulus (C1111 + C2222 - 2 C1122)/4, eq. 17"),
    "A": ("N/m", "anisotropy (C1111 - C2222)/2, eq. 16"),
    "anisotropy": ("1", "normalised anisotropy A/2B, eq. 24"),
    "n_contacts": ("1", "number of contacts (overlap > 0)"),
    "coordination": ("1", "mean contacts per particle 2 n_contacts / N"),
    "coordination_nonrattler": ("1", "mean contacts per particle without rattlers (fewer than 3 contacts, removed iteratively)"),
    "rattler_fraction": ("1", "fraction of particles that are rattlers"),
    "kinetic_energy": ("J", "kinetic energy of the peculiar velocities"),
    "elastic_energy": ("J", "elastic energy k Delta^2 / 2 summed over contacts"),
}


@njit(cache=True, nogil=True, error_model="numpy")
def _rattlers(contact_i, contact_j, n_c, n):  # pragma: no cover - compiled
    """Rattler mask: discs with fewer than 3 contacts, removed iteratively together with their
    contacts until every remaining disc has at least 3."""
    degree = np.zeros(n, dtype=np.int64)
    for c in range(n_c):
        degree[contact_i[c]] += 1
        degree[contact_j[c]] += 1
    # contact adjacency (CSR), then peel
    adj_start = np.zeros(n + 1, dtype=np.int64)
    for c in range(n_c):
        adj_start[contact_i[c] + 1] += 1
        adj_start[contact_j[c] + 1] += 1
    for i in range(n):
        adj_start[i + 1] += adj_start[i]
    fill = adj_start[:-1].copy()
    adj = np.empty(2 * n_c, dtype=np.int64)
    for c in range(n_c):
        adj[fill[contact_i[c]]] = contact_j[c]
        fill[contact_i[c]] += 1
        adj[fill[contact_j[c]]] = contact_i[c]
        fill[contact_j[c]] += 1
    rattler = np.zeros(n, dtype=np.bool_)
    stack = np.empty(n + 2 * n_c, dtype=np.int64)
    top = 0
    for i in range(n):
        if degree[i] < 3:
            stack[top] = i
            top += 1
    while top > 0:
        top -= 1
        i = stack[top]
        if rattler[i]:
            continue
        rattler[i] = True
        for a in range(adj_start[i], adj_start[i + 1]):
            j = adj[a]
            if not rattler[j]:
                degree[j] -= 1
                if degree[j] < 3:
                    stack[top] = j
                    top += 1
    return rattler


@njit(cache=True, nogil=True, error_model="numpy")
def _contact_list(discs, pairs, Lx, Ly):  # pragma: no cover - compiled
    """The pairs of ``pairs`` that touch in the box ``Lx, Ly`` (m): (contact_i, contact_j,
    branch_x, branch_y, number of contacts); the branch vector l = x_j - x_i (m) of each
    contact, with its periodic image."""
    x, y, vx, vy, r, inv_mass, fx, fy = discs
    pair_start, pair_j, pair_sx, pair_sy = pairs
    n = x.shape[0]
    n_pairs = pair_start[n]
    contact_i = np.empty(n_pairs, dtype=np.int64)
    contact_j = np.empty(n_pairs, dtype=np.int64)
    branch_x = np.empty(n_pairs)
    branch_y = np.empty(n_pairs)
    n_c = 0
    for i in range(n):
        for p in range(pair_start[i], pair_start[i + 1]):
            j = pair_j[p]
            lx = x[j] + pair_sx[p] * Lx - x[i]
            ly = y[j] + pair_sy[p] * Ly - y[i]
            touch = r[i] + r[j]
            if lx * lx + ly * ly < touch * touch:
                contact_i[n_c] = i
                contact_j[n_c] = j
                branch_x[n_c] = lx
                branch_y[n_c] = ly
                n_c += 1
    return contact_i, contact_j, branch_x, branch_y, n_c


@njit(cache=True, nogil=True, error_model="numpy")
def raw_sums(discs, pairs, Lx, Ly, k):  # pragma: no cover - compiled
    """Contact sums of the discs over ``pairs`` in the box ``Lx, Ly`` (m) with stiffness ``k``
    (N/m), see ``RAW`` for their order; not divided by the area.

    Rattlers: discs with fewer than 3 contacts, removed iteratively (see ``_rattlers``).
    """
    x, y, vx, vy, r, inv_mass, fx, fy = discs
    n = x.shape[0]
    out = np.zeros(len(RAW))
    contact_i, contact_j, branch_x, branch_y, n_c = _contact_list(discs, pairs, Lx, Ly)
    for c in range(n_c):
        i = contact_i[c]
        j = contact_j[c]
        lx = branch_x[c]
        ly = branch_y[c]
        d = np.sqrt(lx * lx + ly * ly)
        overlap = r[i] + r[j] - d
        nx = lx / d
        ny = ly / d
        f = k * overlap
        out[0] += f * nx * lx
        out[1] += f * ny * ly
        out[2] += f * nx * ly
        w = k * (r[i] + r[j]) * d
        out[3] += w * nx * nx * nx * nx
        out[4] += w * ny * ny * ny * ny
        out[5] += w * nx * nx * ny * ny
        out[6] += w * nx * nx * nx * ny
        out[7] += w * ny * ny * ny * nx
        out[9] += 0.5 * k * overlap * overlap
    out[8] = n_c
    for i in range(n):
        out[10] += 0.5 * (vx[i] * vx[i] + vy[i] * vy[i]) / inv_mass[i]
    rattler = _rattlers(contact_i, contact_j, n_c, n)
    n_c_nr = 0
    for c in range(n_c):
        if not rattler[contact_i[c]] and not rattler[contact_j[c]]:
            n_c_nr += 1
    out[11] = rattler.sum()
    out[12] = n_c_nr
    return out


def derived(raw: np.ndarray, Lx: float, Ly: float, n_particles: int) -> dict[str, float]:
    """Stress, stiffness, moduli, anisotropy, coordination from the raw sums (eqs. 15-17, 22-24)."""
    s = dict(zip(RAW, raw, strict=True))
    area = Lx * Ly
    out = {
        "sigma_xx": s["S_xx"] / area,
        "sigma_yy": s["S_yy"] / area,
        "sigma_xy": s["S_xy"] / area,
        "C1111": s["K1111"] / area,
        "C2222": s["K2222"] / area,
        "C1122": s["K1122"] / area,
        "C1112": s["K1112"] / area,
        "C2212": s["K2212"] / area,
    }
    out["C1212"] = out["C1122"]
    out["sigma_v"] = 0.5 * (out["sigma_xx"] + out["sigma_yy"])
    out["tau"] = 0.5 * (out["sigma_xx"] - out["sigma_yy"])
    out["B"] = (out["C1111"] + out["C2222"] + 2.0 * out["C1122"]) / 4.0
    out["G"] = (out["C1111"] + out["C2222"] - 2.0 * out["C1122"]) / 4.0
    out["A"] = (out["C1111"] - out["C2222"]) / 2.0
    denominator = out["C1111"] + out["C2222"] + 2.0 * out["C1212"]
    out["anisotropy"] = (out["C1111"] - out["C2222"]) / denominator if denominator > 0 else np.nan
    n_nonrattler = n_particles - s["n_rattlers"]
    out["n_contacts"] = s["n_contacts"]
    out["coordination"] = 2.0 * s["n_contacts"] / n_particles
    out["coordination_nonrattler"] = (
        2.0 * s["n_contacts_nonrattler"] / n_nonrattler if n_nonrattler > 0 else 0.0
    )
    out["rattler_fraction"] = s["n_rattlers"] / n_particles
    out["kinetic_energy"] = s["kinetic_energy"]
    out["elastic_energy"] = s["elastic_energy"]
    out["Lx"] = Lx
    out["Ly"] = Ly
    return out


@njit(cache=True, nogil=True, error_model="numpy")
def force_balance(discs, pairs, Lx, Ly, k):  # pragma: no cover - compiled
    """(largest net force on a non-rattler disc, mean contact force k Delta), N, of the discs
    over ``pairs`` in the box ``Lx, Ly`` (m) with stiffness ``k`` (N/m).

    The forces of ``discs`` must hold the conservative forces of the current positions. With
    no contact both are 0.
    """
    x, y, vx, vy, r, inv_mass, fx, fy = discs
    n = x.shape[0]
    contact_i, contact_j, branch_x, branch_y, n_c = _contact_list(discs, pairs, Lx, Ly)
    if n_c == 0:
        return 0.0, 0.0
    total = 0.0
    for c in range(n_c):
        total += k * (r[contact_i[c]] + r[contact_j[c]]
                      - np.sqrt(branch_x[c] ** 2 + branch_y[c] ** 2))
    rattler = _rattlers(contact_i, contact_j, n_c, n)
    largest_sq = 0.0
    for i in range(n):
        if not rattler[i]:
            largest_sq = max(largest_sq, fx[i] * fx[i] + fy[i] * fy[i])
    return np.sqrt(largest_sq), total / n_c
