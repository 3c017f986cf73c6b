"""Small builders shared by the engine tests (independent of the code under test where it matters)."""

from __future__ import annotations

import subprocess
import sys

import numpy as np

from biaxial import params
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import make_state
from engine_settings import random_start


def engine_params(**overrides) -> dict:
    p = params.defaults()
    p.update(overrides)
    return params.validate(p)


def dense_random_state(n, Lx, Ly, seed, p, velocity=0.05, edge_fraction=0.3):
    """Random discs, overlapping (area fraction ~0.9), a share of them on the box edges and corners."""
    rng = np.random.default_rng(seed)
    r = rng.uniform(p["r_min"], p["r_max"], n)
    x = rng.uniform(0, Lx, n)
    y = rng.uniform(0, Ly, n)
    n_edge = int(edge_fraction * n)
    eps = 1e-9
    x[: n_edge // 3] = rng.choice([eps, Lx - eps], n_edge // 3)
    y[n_edge // 3: 2 * n_edge // 3] = rng.choice([eps, Ly - eps], 2 * n_edge // 3 - n_edge // 3)
    corner = slice(2 * n_edge // 3, n_edge)
    n_corner = n_edge - 2 * n_edge // 3
    jitter = rng.uniform(0, 0.5 * p["r_min"], (2, n_corner))
    x[corner] = np.mod(rng.choice([1.0, -1.0], n_corner) * (eps + jitter[0]), Lx)
    y[corner] = np.mod(rng.choice([1.0, -1.0], n_corner) * (eps + jitter[1]), Ly)
    vx = rng.normal(0, velocity, n)
    vy = rng.normal(0, velocity, n)
    return make_state(x, y, vx, vy, r, Lx, Ly, p["density"])


def constant_box_steps(sim: Simulation, n_steps: int) -> None:
    """Advance ``n_steps`` with the box held fixed."""
    sim.follow_path(np.full(n_steps + 1, sim.box[0]), np.full(n_steps + 1, sim.box[1]))


def all_pairs(state):
    """Minimum-image branch vectors l[i, j] = x_j - x_i, distances (inf on the diagonal), overlaps."""
    lx = state.x[None, :] - state.x[:, None]
    ly = state.y[None, :] - state.y[:, None]
    lx -= state.Lx * np.round(lx / state.Lx)
    ly -= state.Ly * np.round(ly / state.Ly)
    d = np.hypot(lx, ly)
    np.fill_diagonal(d, np.inf)
    return lx, ly, d, state.r[:, None] + state.r[None, :] - d


def moving_random_state(p, seed, velocity):
    """A random non-overlapping state (``prepare.packing_fraction``) with Gaussian velocities."""
    state = random_start(p, seed)
    rng = np.random.default_rng(seed)
    state.vx[:], state.vy[:] = rng.normal(0, velocity, (2, state.n))
    return state


def brute_force_forces(state, k, gamma_p, rate_x=0.0, rate_y=0.0):
    """O(N^2) contact forces with the minimum image, written independently with numpy."""
    vx, vy = state.vx, state.vy
    lx, ly, d, overlap = all_pairs(state)
    touching = overlap > 0
    nx = np.where(touching, lx / d, 0.0)
    ny = np.where(touching, ly / d, 0.0)
    rel_vx = vx[None, :] - vx[:, None] + rate_x * lx
    rel_vy = vy[None, :] - vy[:, None] + rate_y * ly
    overlap_rate = -(nx * rel_vx + ny * rel_vy)
    fn = np.where(touching, k * overlap + gamma_p * overlap_rate, 0.0)
    return -(fn * nx).sum(axis=1), -(fn * ny).sum(axis=1)


def run_biaxial(*args):
    """The ``biaxial`` command in a fresh interpreter: (returncode, stdout, stderr)."""
    return subprocess.run([sys.executable, "-m", "biaxial.cli", *map(str, args)],
                          capture_output=True, text=True, timeout=300)


def cli_packing(directory, seed, options):
    """A packing made by ``biaxial prepare --seed seed *options`` in ``directory``."""
    out = directory / "packing.nc"
    result = run_biaxial("prepare", "--seed", seed, *options, "--out", out)
    assert result.returncode == 0, result.stderr
    return out, result
