"""Particle state of the periodic biaxial box, random initial states, and packing files.

Velocities are *peculiar* velocities: relative to the homogeneous affine flow of the deforming
box, v_affine(x) = (dLx/dt / Lx * x, dLy/dt / Ly * y). The box deformation carries positions
affinely (x -> x Lx'/Lx), the integrator moves them by the peculiar velocity, background
damping acts on the peculiar velocity and the kinetic energy is the peculiar one. Contact
damping sees the full relative velocity, the affine part included.

The kernels take the per-disc arrays as one group, the discs (a plain tuple: numba compiles
it, and passes it to a kernel as fast as one array), built by :meth:`State.discs` with the
force arrays beside them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numba import njit

from biaxial.dem import scales
from biaxial.dem.numba_start import initialise_target
from biaxial.errors import InputFileError, SimulationError
from biaxial.files import PACKING_VARIABLES, Columns, PackingFile

if TYPE_CHECKING:
    from biaxial.params.engine import Discs

initialise_target()  # before any kernel loads: cached kernels load with numba's runtime only

PARTICLE_KEYS = ("n_particles", "r_min", "r_max", "density")  # parameters and Discs fields


@dataclass
class State:
    """Discs in a periodic box. Arrays are float64 of length N, SI units.

    ``ids`` maps the current storage order (which the neighbour list re-sorts) to the
    particle labels of the packing file.
    """

    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    r: np.ndarray
    inv_mass: np.ndarray
    Lx: float
    Ly: float
    ids: np.ndarray = field(default=None)  # type: ignore[assignment]

    def __post_init__(self) -> None:
        if self.ids is None:
            self.ids = np.arange(self.x.shape[0])

    @property
    def n(self) -> int:
        return int(self.x.shape[0])

    def discs(self, fx: np.ndarray, fy: np.ndarray) -> tuple[np.ndarray, ...]:
        """The kernels' discs group, (x, y, vx, vy, r, inv_mass, fx, fy): the current arrays
        with the force arrays ``fx, fy`` (N) the force kernels fill; valid until
        :meth:`permute` replaces the arrays."""
        return (self.x, self.y, self.vx, self.vy, self.r, self.inv_mass, fx, fy)

    def permute(self, order: np.ndarray) -> None:
        """Re-index every per-particle array: new particle k is old particle order[k]."""
        for name in ("x", "y", "vx", "vy", "r", "inv_mass", "ids"):
            setattr(self, name, np.ascontiguousarray(getattr(self, name)[order]))

    def in_label_order(self) -> dict[str, np.ndarray]:
        """Positions (wrapped into the box), velocities and radii sorted by particle label."""
        back = np.argsort(self.ids, kind="stable")
        x = np.mod(self.x[back], self.Lx)
        y = np.mod(self.y[back], self.Ly)
        return {"x": x, "y": y, "vx": self.vx[back], "vy": self.vy[back], "r": self.r[back]}


def make_state(x, y, vx, vy, r, Lx: float, Ly: float, density: float) -> State:
    """A :class:`State` from arrays (copied, float64) and the areal density (kg/m^2)."""
    arrays = [np.array(a, dtype=np.float64) for a in (x, y, vx, vy, r)]
    inv_mass = 1.0 / scales.mass(arrays[4], density)
    return State(*arrays, inv_mass=inv_mass, Lx=float(Lx), Ly=float(Ly))


@njit(cache=True, nogil=True, error_model="numpy")
def _place_without_overlap(r, L, rng_uniform, max_tries):  # pragma: no cover - compiled
    """Random sequential placement of discs (largest first) in a periodic square box L.

    ``rng_uniform`` holds pre-drawn uniform numbers (2 per try), so the result depends on
    the seed only. Returns positions and a success flag.
    """
    n = r.shape[0]
    x = np.empty(n)
    y = np.empty(n)
    cell = 2.0 * r.max()
    n_cells = max(1, int(L / cell))
    head = -np.ones(n_cells * n_cells, dtype=np.int64)
    nxt = -np.ones(n, dtype=np.int64)
    draw = 0
    for i in range(n):
        placed = False
        for _ in range(max_tries):
            if draw + 2 > rng_uniform.shape[0]:
                return x, y, False
            xi = rng_uniform[draw] * L
            yi = rng_uniform[draw + 1] * L
            draw += 2
            cx = min(int(xi / L * n_cells), n_cells - 1)
            cy = min(int(yi / L * n_cells), n_cells - 1)
            ok = True
            for dy in range(-1, 2):
                for dx in range(-1, 2):
                    c = ((cy + dy) % n_cells) * n_cells + (cx + dx) % n_cells
                    j = head[c]
                    while j >= 0 and ok:
                        lx = x[j] - xi
                        ly = y[j] - yi
                        lx -= L * np.rint(lx / L)
                        ly -= L * np.rint(ly / L)
                        if lx * lx + ly * ly < (r[i] + r[j]) ** 2:
                            ok = False
                        j = nxt[j]
            if ok:
                x[i] = xi
                y[i] = yi
                c = cy * n_cells + cx
                nxt[i] = head[c]
                head[c] = i
                placed = True
                break
        if not placed:
            return x, y, False
    return x, y, True


def random_state(discs: Discs, packing_fraction: float, seed: int) -> State:
    """``discs.n_particles`` radii uniform in [r_min, r_max], placed at random without
    overlap, at rest.

    The square box has area fraction ``packing_fraction`` (prepare.packing_fraction). Same
    seed, same state.
    """
    rng = np.random.Generator(np.random.PCG64(seed))
    n = discs.n_particles
    r = rng.uniform(discs.r_min, discs.r_max, size=n)
    r = -np.sort(-r)  # largest first: random sequential placement succeeds more easily
    L = math.sqrt(np.sum(np.pi * r**2) / packing_fraction)
    max_tries = 1000
    x, y, ok = _place_without_overlap(r, L, rng.uniform(size=2 * n * 50), max_tries)
    if not ok:
        raise SimulationError(
            f"could not place {n} discs without overlap at prepare.packing_fraction = "
            f"{packing_fraction}: lower it"
        )
    # shuffle labels so that label order carries no size order
    labels = rng.permutation(n)
    zeros = np.zeros(n)
    return make_state(x[labels], y[labels], zeros, zeros, r[labels], L, L, discs.density)


def tile(state: State, n_x: int, n_y: int, density: float) -> State:
    """Periodic images of a state side by side: an n_x by n_y larger periodic state."""
    shift_x, shift_y = np.meshgrid(np.arange(n_x) * state.Lx, np.arange(n_y) * state.Ly, indexing="ij")
    x = (np.mod(state.x, state.Lx)[None, :] + shift_x.ravel()[:, None]).ravel()
    y = (np.mod(state.y, state.Ly)[None, :] + shift_y.ravel()[:, None]).ravel()
    copies = n_x * n_y
    return make_state(x, y, np.tile(state.vx, copies), np.tile(state.vy, copies), np.tile(state.r, copies),
                      state.Lx * n_x, state.Ly * n_y, density)


# --- packing files --------------------------------------------------------------------------

def packing_dataset(state: State, attrs: dict[str, Any]) -> Columns:
    """The packing netCDF content: per-particle arrays on ``particle``, box in attributes."""
    arrays = state.in_label_order()
    return Columns(
        dim="particle",
        coords={"particle": (np.arange(state.n, dtype=np.int32),
                             {"units": "1", "long_name": "particle label"})},
        variables={name: (arrays[name], {"units": unit, "long_name": long})
                   for name, (unit, long) in PACKING_VARIABLES.items()},
        attrs={**attrs, "Lx": state.Lx, "Ly": state.Ly})


def packing_state(packing: PackingFile, discs: Discs) -> State:
    """The state of a packing file read by ``biaxial.files.read_packing_file``, checked: it
    holds the particle variables and the box, well-formed (1-D arrays of one length, finite
    values, positive radii and box, no discs piled on one another: :func:`piled_up_discs`),
    and matches the particle parameters of ``discs`` (``PARTICLE_KEYS``). Raises :class:`InputFileError` naming the
    file and the cause.
    """
    from biaxial.files import check_holds, file_parameters

    values, attrs = packing.arrays, packing.attrs
    name = str(packing.path)
    check_holds((*PACKING_VARIABLES, "Lx", "Ly"), {*values, *attrs}, packing.path, "packing")
    recorded = file_parameters(attrs)
    arrays = {k: np.asarray(values[k], dtype=np.float64) for k in PACKING_VARIABLES}
    n = arrays["x"].shape[0]
    if any(a.ndim != 1 or a.shape[0] != n for a in arrays.values()) or n < 2:
        raise InputFileError(f"packing file {name!r}: x, y, r, vx, vy must be 1-D of one length >= 2")
    Lx, Ly = float(attrs["Lx"]), float(attrs["Ly"])
    if not all(np.all(np.isfinite(a)) for a in arrays.values()) or not (Lx > 0 and Ly > 0):
        raise InputFileError(f"packing file {name!r} holds non-finite values or a non-positive box")
    if np.any(arrays["r"] <= 0):
        raise InputFileError(f"packing file {name!r} holds non-positive radii")
    for key in PARTICLE_KEYS:
        asked = getattr(discs, key)
        if key in recorded and not math.isclose(float(recorded[key]), float(asked), rel_tol=1e-12):
            raise InputFileError(
                f"packing file {name!r} was prepared with {key} = {recorded[key]} but the run "
                f"asks for {key} = {asked}"
            )
    if n != discs.n_particles:
        raise InputFileError(f"packing file {name!r} holds {n} particles, n_particles = {discs.n_particles}")
    state = make_state(arrays["x"], arrays["y"], arrays["vx"], arrays["vy"], arrays["r"], Lx, Ly, discs.density)
    piled = piled_up_discs(state)
    if piled is not None:
        raise InputFileError(f"packing file {name!r} is not a packing: {piled}")
    return state


def piled_up_discs(state: State) -> str | None:
    """Why ``state`` is no packing a preparation makes, or None: a disc's centre inside
    another disc (centre distance, minimum image, below the larger radius: an overlap of more
    than the smaller radius; discs all at one point are the extreme case). Particles in label
    order are named by their labels.

    First the discs are binned into cells of side at least 2 r_max: where no centre lies
    inside another disc, centres are at least r_min apart, so a cell of a x b holds at most
    (a + r_min)(b + r_min) / (pi r_min^2 / 4) of them (discs of radius r_min/2 around the
    centres do not overlap); a fuller cell is refused at once, so the pair search after it
    (the engine's neighbour list without skin) is never quadratic.
    """
    from biaxial.dem.neighbours import NeighbourList

    r_min, r_max = float(state.r.min()), float(state.r.max())
    cells_x, cells_y = max(1, int(state.Lx / (2 * r_max))), max(1, int(state.Ly / (2 * r_max)))
    a, b = state.Lx / cells_x, state.Ly / cells_y
    cx = np.minimum((np.mod(state.x, state.Lx) / a).astype(np.int64), cells_x - 1)
    cy = np.minimum((np.mod(state.y, state.Ly) / b).astype(np.int64), cells_y - 1)
    fullest = int(np.bincount(cy * cells_x + cx).max())
    if fullest > (a + r_min) * (b + r_min) / (math.pi * r_min**2 / 4):
        return f"{fullest} disc centres lie within one {a:.3g} m x {b:.3g} m cell (discs piled up)"
    copy = make_state(state.x, state.y, state.vx, state.vy, state.r, state.Lx, state.Ly, 1.0)
    copy.ids = state.ids.copy()
    neighbours = NeighbourList(0.0, r_max)
    neighbours.rebuild(copy)
    start, j, sx, sy = neighbours.pairs
    i = np.repeat(np.arange(copy.n), np.diff(start))
    distance = np.hypot(copy.x[j] + sx * copy.Lx - copy.x[i], copy.y[j] + sy * copy.Ly - copy.y[i])
    inside = np.flatnonzero(distance < np.maximum(copy.r[i], copy.r[j]))
    if inside.size == 0:
        return None
    k = inside[np.argmin(distance[inside] / np.maximum(copy.r[i], copy.r[j])[inside])]
    first, second = sorted((int(copy.ids[i[k]]), int(copy.ids[j[k]])))
    return (f"discs {first} and {second} are {distance[k]:.3g} m apart, the centre of one inside the "
            f"other (radii {copy.r[i[k]]:.3g} and {copy.r[j[k]]:.3g} m); {inside.size} such pairs")
