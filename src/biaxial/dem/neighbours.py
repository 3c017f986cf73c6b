"""Neighbour search: a cell list builds a half Verlet list with a skin.

The list holds each pair (i, j > i) whose surface gap is below the skin, with the integer
periodic image (shift_x, shift_y) that makes the branch vector

    l = (x_j + shift_x Lx - x_i, y_j + shift_y Ly - y_i)

the minimum image at build time. Between rebuilds positions are not wrapped, and the box
deformation maps them affinely (x -> x L'/L, shifts scale with L), so the stored images stay
right. At each rebuild particles are wrapped into the box and re-sorted by cell, so neighbours
sit close in memory.

When to rebuild (rigorous): a pair absent from the list had |l0| > r_i + r_j + skin. After the
box has stretched by s = L/L_ref per axis and particles have moved by their peculiar
displacements d (relative to the affine map), |l| >= s_min |l0| - 2 max|d|. No contact can be
missed while 2 max|d| + (1 - s_min) 2 r_max < s_min skin; see :func:`needs_rebuild`.

The kernels take the list as two groups, plain tuples (numba compiles tuples of arrays and
scalars and passes them to a kernel as fast as single arrays): the pairs (start, j, sx, sy),
the list itself in CSR form (the partners of disc i are ``j[start[i]:start[i+1]]``, int32,
each j > i, with the images ``sx, sy``, float64; ``start``, int64, has N + 1 entries), and the
reference (x_ref, y_ref, Lx_ref, Ly_ref, r_max, skin), the positions and box (m) it was built
for with the largest radius and the skin (m) of the rebuild criterion.
:meth:`NeighbourList.rebuild` makes both once per build.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from biaxial.dem.state import State
from biaxial.errors import SimulationError


@njit(cache=True, nogil=True, error_model="numpy")
def wrap_positions(x, y, Lx, Ly):  # pragma: no cover - compiled
    """Map positions into [0, L) in place."""
    for i in range(x.shape[0]):
        x[i] -= Lx * np.floor(x[i] / Lx)
        y[i] -= Ly * np.floor(y[i] / Ly)
        if x[i] >= Lx:  # floor rounding at the upper edge
            x[i] -= Lx
        if y[i] >= Ly:
            y[i] -= Ly


@njit(cache=True, nogil=True, error_model="numpy")
def cell_order(x, y, Lx, Ly, n_cells_x, n_cells_y):  # pragma: no cover - compiled
    """Counting sort of particles by cell (row-major); returns (order, cell_start).

    ``order`` lists particle indices cell by cell (stable within a cell);
    ``cell_start[c]:cell_start[c+1]`` are the positions in ``order`` of cell ``c``.
    """
    n = x.shape[0]
    n_cells = n_cells_x * n_cells_y
    cell = np.empty(n, dtype=np.int64)
    for i in range(n):
        cx = min(int(x[i] / Lx * n_cells_x), n_cells_x - 1)
        cy = min(int(y[i] / Ly * n_cells_y), n_cells_y - 1)
        cell[i] = cy * n_cells_x + cx
    cell_start = np.zeros(n_cells + 1, dtype=np.int64)
    for i in range(n):
        cell_start[cell[i] + 1] += 1
    for c in range(n_cells):
        cell_start[c + 1] += cell_start[c]
    fill = cell_start[:-1].copy()
    order = np.empty(n, dtype=np.int64)
    for i in range(n):
        order[fill[cell[i]]] = i
        fill[cell[i]] += 1
    return order, cell_start


@njit(cache=True, nogil=True, error_model="numpy", inline="always")
def _periodic_cell(c, n_cells):  # pragma: no cover - compiled
    """Cell index c wrapped into [0, n_cells) and the image shift (-1, 0 or 1) it implies."""
    if c < 0:
        return c + n_cells, -1.0
    if c >= n_cells:
        return c - n_cells, 1.0
    return c, 0.0


@njit(cache=True, nogil=True, error_model="numpy")
def _scan_cells(x, y, r, Lx, Ly, skin, n_cells_x, n_cells_y, cell_start,
                count_only, pair_start, pair_j, pair_sx, pair_sy):  # pragma: no cover
    """One pass over the 3x3 cell neighbourhoods (particles already sorted by cell).

    With ``count_only`` it fills ``pair_start[i+1]`` with the number of partners of i;
    otherwise it writes partners at ``pair_start[i]...``.
    """
    for cy in range(n_cells_y):
        for cx in range(n_cells_x):
            c = cy * n_cells_x + cx
            for i in range(cell_start[c], cell_start[c + 1]):
                xi = x[i]
                yi = y[i]
                ri = r[i]
                slot = 0 if count_only else pair_start[i]
                for dy in range(-1, 2):
                    ny, sy = _periodic_cell(cy + dy, n_cells_y)
                    for dx in range(-1, 2):
                        nx, sx = _periodic_cell(cx + dx, n_cells_x)
                        c2 = ny * n_cells_x + nx
                        for j in range(max(cell_start[c2], i + 1), cell_start[c2 + 1]):
                            lx = x[j] + sx * Lx - xi
                            ly = y[j] + sy * Ly - yi
                            cut = ri + r[j] + skin
                            if lx * lx + ly * ly < cut * cut:
                                if not count_only:
                                    pair_j[slot] = j
                                    pair_sx[slot] = sx
                                    pair_sy[slot] = sy
                                slot += 1
                if count_only:
                    pair_start[i + 1] = slot


@njit(cache=True, nogil=True, error_model="numpy")
def build_cell_list_pairs(x, y, r, Lx, Ly, skin, n_cells_x, n_cells_y, cell_start):  # pragma: no cover
    """The pairs group (CSR half Verlet list) from a cell list; particles must be sorted by cell."""
    n = x.shape[0]
    pair_start = np.zeros(n + 1, dtype=np.int64)
    empty_i = np.empty(0, dtype=np.int32)
    empty_f = np.empty(0, dtype=np.float64)
    _scan_cells(x, y, r, Lx, Ly, skin, n_cells_x, n_cells_y, cell_start,
                True, pair_start, empty_i, empty_f, empty_f)
    for i in range(n):
        pair_start[i + 1] += pair_start[i]
    n_pairs = pair_start[n]
    pair_j = np.empty(n_pairs, dtype=np.int32)
    pair_sx = np.empty(n_pairs, dtype=np.float64)
    pair_sy = np.empty(n_pairs, dtype=np.float64)
    _scan_cells(x, y, r, Lx, Ly, skin, n_cells_x, n_cells_y, cell_start,
                False, pair_start, pair_j, pair_sx, pair_sy)
    return pair_start, pair_j, pair_sx, pair_sy


@njit(cache=True, nogil=True, error_model="numpy")
def build_all_pairs(x, y, r, Lx, Ly, skin):  # pragma: no cover - compiled
    """The pairs group by checking all pairs (minimum image): for boxes under 3 cells wide."""
    n = x.shape[0]
    pair_start = np.zeros(n + 1, dtype=np.int64)
    js = []
    sxs = []
    sys_ = []
    for i in range(n):
        for j in range(i + 1, n):
            lx = x[j] - x[i]
            ly = y[j] - y[i]
            sx = -np.rint(lx / Lx)
            sy = -np.rint(ly / Ly)
            lx += sx * Lx
            ly += sy * Ly
            cut = r[i] + r[j] + skin
            if lx * lx + ly * ly < cut * cut:
                js.append(j)
                sxs.append(sx)
                sys_.append(sy)
        pair_start[i + 1] = len(js)
    pair_j = np.empty(len(js), dtype=np.int32)
    pair_sx = np.empty(len(js), dtype=np.float64)
    pair_sy = np.empty(len(js), dtype=np.float64)
    for p in range(len(js)):
        pair_j[p] = js[p]
        pair_sx[p] = sxs[p]
        pair_sy[p] = sys_[p]
    return pair_start, pair_j, pair_sx, pair_sy


@njit(cache=True, nogil=True, error_model="numpy")
def needs_rebuild(max_disp_sq, Lx, Ly, reference):  # pragma: no cover - compiled
    """True when a contact could be missing from the list built for ``reference`` (see the
    module docstring), the box now ``Lx, Ly`` (m) and the largest squared peculiar
    displacement since the build ``max_disp_sq`` (m^2)."""
    x_ref, y_ref, Lx_ref, Ly_ref, r_max, skin = reference
    s_min = min(Lx / Lx_ref, Ly / Ly_ref)
    return 2.0 * np.sqrt(max_disp_sq) + (1.0 - s_min) * 2.0 * r_max >= s_min * skin


class NeighbourList:
    """Half Verlet list with skin, rebuilt from a cell list on demand.

    Parameters: ``skin`` (m), the largest radius ``r_max`` (m).
    :meth:`rebuild` wraps the particles, re-sorts the state by cell and builds. Afterwards
    ``pairs`` holds the list and ``reference`` the state it was built for (the groups of the
    module docstring), and ``n_builds`` counts rebuilds.
    """

    def __init__(self, skin: float, r_max: float):
        self.skin = float(skin)
        self.r_max = float(r_max)
        self.n_builds = 0

    def rebuild(self, state: State) -> None:
        """Wrap the particles into the box, sort them by cell (``state.permute``), build."""
        Lx, Ly = state.Lx, state.Ly
        cutoff = 2.0 * self.r_max + self.skin
        if min(Lx, Ly) <= 2.0 * cutoff:
            raise SimulationError(
                f"box {Lx:.4g} x {Ly:.4g} m is too small for the neighbour cutoff {cutoff:.4g} m "
                "(needs more than two cutoffs per side: use more particles)"
            )
        wrap_positions(state.x, state.y, Lx, Ly)
        n_cells_x = int(Lx / cutoff)
        n_cells_y = int(Ly / cutoff)
        if n_cells_x >= 3 and n_cells_y >= 3:
            order, cell_start = cell_order(state.x, state.y, Lx, Ly, n_cells_x, n_cells_y)
            state.permute(order)
            lists = build_cell_list_pairs(
                state.x, state.y, state.r, Lx, Ly, self.skin, n_cells_x, n_cells_y, cell_start
            )
        else:
            lists = build_all_pairs(state.x, state.y, state.r, Lx, Ly, self.skin)
        self.pairs = lists
        self.reference = (state.x.copy(), state.y.copy(), float(Lx), float(Ly), self.r_max, self.skin)
        self.n_builds += 1
