"""The quasi-static method's minimisations compared, increment by increment and ensemble by ensemble.

    python tools/quasistatic_methods.py prediction SEED [--set KEY=VALUE ...]
    python tools/quasistatic_methods.py increments SEED [--first 1] [--count 10] [--set KEY=VALUE ...]
    python tools/quasistatic_methods.py paired SEEDS [--set KEY=VALUE ...] [--against KEY=VALUE ...]
    python tools/quasistatic_methods.py minimisers SEED [--increments 1-5,300-304] [--costliest 5] [--repeat 3]
        [--pairs 4] [--set KEY=VALUE ...]
    python tools/quasistatic_methods.py realizations SEEDS [--rounds 3] [--pairs 4] [--set KEY=VALUE ...]
    python tools/quasistatic_methods.py conditioning SEEDS [--set KEY=VALUE ...]
    python tools/quasistatic_methods.py cost SEEDS [--rounds 3] [--set KEY=VALUE ...]

``prediction``: the wall-prepared packing of SEED relaxed to 1e-8 of the mean contact force;
for pure-shear increments of 1e-6 to 2e-4, the state the linear response predicts (the
affine map, then du = -H^-1 Xi d_eps on the backbone, as ``biaxial.dem.linear_response``)
against the affine state: their energies above the minimum FIRE reaches from the affine
state, and the prediction's largest net force over the mean contact force.

``increments``: the wall-prepared packing of SEED, sheared quasi-statically in increments of
``quasistatic.strain_step`` (FIRE, the defaults); from the same affine start state of each of
the ``--count`` increments from ``--first`` on, three minimisations to ``quasistatic.force_tol``:

- FIRE 2.0 (``Simulation.minimise``, the path goes on from its state);
- the linear-response first guess: the Newton step du = H^-1 F of the backbone at the affine
  state (rattlers and the two translations removed as in ``biaxial.dem.linear_response``),
  halved until the energy falls (at most 6 times, else not taken), then FIRE;
- FIRE to 1e-3 of the mean contact force, then Newton steps on the Hessian of every contact
  (the rattlers' floppy directions tethered as in the linear response's relaxation), each
  kept only when the energy falls, at most 6; FIRE finishes where Newton does not converge.

For each it prints the force evaluations (a Newton step counts one), the thread's CPU time
and the energy reached against the minimum that Newton steps from FIRE's state reach (to
1e-11 of the mean contact force, where they lower the energy).

``paired``: the isotropic and shear protocols at the parameter defaults (``loading:
quasistatic``, with the ``--against`` changes) and with the ``--set`` overrides on top, on
the wall-prepared packings of SEEDS (e.g. 1-8,11-20); the force evaluations and CPU time of both, and the change of 2B, 2G S0, s_max and A_max/2B
(``biaxial.fit``, its default windows, from the ensemble means; s_max without the plateau
check) with a 95 % bootstrap interval over the seeds, resampled jointly for both settings.
One process, single-threaded BLAS advised (``OPENBLAS_NUM_THREADS=1``).

``minimisers``: the shear protocol of the wall-prepared packing of SEED run quasi-statically
(FIRE, the parameters), keeping the affine start states of the ``--increments`` (counted as
the run counts them) and of the ``--costliest`` increments of the run (by FIRE's force
evaluations); each minimised to ``quasistatic.force_tol`` by FIRE and by the L-BFGS prototype
below (``--pairs`` correction pairs), ``--repeat`` times in alternation: the force
evaluations, the median thread CPU time of each, and the energies reached against the
minimum that Newton steps from FIRE's state reach.

``realizations``: the isotropic and shear protocols (``loading: quasistatic``) on the
wall-prepared packings of SEEDS, every minimisation by FIRE and then by the L-BFGS prototype,
alternated, ``--rounds`` times: the force evaluations and CPU time of each pair, the largest
change of sigma_v between them, and the medians of the pairs' ratios.

``conditioning``: the wall-prepared packings of SEEDS relaxed to 1e-8 of the mean contact
force; the Hessian of their backbone (rattlers and the two translations removed, as in
``biaxial.dem.linear_response``): its largest eigenvalue, its lowest ones and their ratio
kappa, for the engine's equal masses (the spectrum of H) and for a mass of each disc
proportional to its stiffness (the trace of its 2 x 2 diagonal block: the spectrum of
D^-1/2 H D^-1/2), which is FIRE with a diagonal preconditioner. A momentum method's
iterations per decade of residual grow as kappa^1/2.

``cost``: on the wall-prepared packings of SEEDS, ``--rounds`` times in alternation, a
dynamic realization at the parameters (the isotropic and shear ramps) against two
quasi-static ones (``loading: quasistatic`` with the ``--set`` overrides): the isotropic and
shear protocols, as the workflow runs a point, and one that models no more than Table 2
needs, the linear response of the packing (``biaxial.dem.linear_response``: 2B, 2G and A at
small strain) and the quasi-static shear for the critical state; the force evaluations (time
steps) and the simulating thread's CPU of each (``cpu_seconds``, start-up excluded), and the
medians of the pairs' ratios.

The L-BFGS prototype (:func:`lbfgs_iterate`, :func:`lbfgs_minimise`) is a numba kernel in the
style of ``biaxial.dem.minimise.fire_iterate``: the same groups, stopping test, rebuild
contract and stall detection. It is not part of the package: at N = 1000 it saves a third of
FIRE's force evaluations but costs more per evaluation (docs/quasistatic.md, "A numba L-BFGS").
"""

from __future__ import annotations

import argparse
import math
import time
from contextlib import contextmanager
from typing import Any

import numpy as np
import scipy.sparse
import scipy.sparse.linalg
from numba import njit

from biaxial import params
from biaxial.dem import hessian as second
from biaxial.dem import scales
from biaxial.dem.integrator import (
    LX,
    LY,
    MAX_REL_OVERLAP,
    UNSTABLE_NONFINITE,
    UNSTABLE_OVERLAP,
    evaluate_forces,
)
from biaxial.dem.linear_response import (
    RATTLER_TETHER,
    _backbone_pairs,
    _Factorised,
    linear_response,
)
from biaxial.dem.measure import _contact_list, _rattlers
from biaxial.dem.minimise import (
    CONVERGED,
    EVALUATIONS,
    FIRE_SLOTS,
    ITERATIONS,
    MAX_RESTARTS,
    PROGRESS_AT,
    PROGRESS_FORCE_SQ,
    REBUILD,
    RUNNING,
    STALLED,
    stopping_status,
)
from biaxial.dem.neighbours import needs_rebuild
from biaxial.dem.protocols import prepare, run_protocol
from biaxial.dem.simulation import MinimisationError, Simulation
from biaxial.dem.state import State, make_state
from biaxial.fit.estimators import Curves, FitSettings, estimate
from biaxial.params.engine import EngineSettings, strain_path

NEWTON_START_TOL = 1e-3  # the hybrid's FIRE stops here, then Newton
MAX_NEWTON = 6
MAX_HALVINGS = 6
REFERENCE_TOL = 1e-11  # the Newton polish of FIRE's minimum
FITTED = ("B", "G", "s_max", "A_max_over_2B")


# --- the L-BFGS prototype ------------------------------------------------------------------

LBFGS_PAIRS = 4  # correction pairs (s, y) kept by the L-BFGS memory

# slots 0-3 of the L-BFGS state array; the counters sit in FIRE's slots 4-7 (biaxial.dem.minimise),
# then rho_i = 1/(s_i.y_i) and the two-loop's alpha_i of each pair
(STORED, NEWEST, CURVATURE, PENDING) = range(4)
STEP_TAKEN = 1.0  # PENDING: a step was taken, its pair not yet formed
STEP_SHORTENED = 2.0  # PENDING: the step was shortened to its secant minimum


def lbfgs_state(inverse_stiffness: float, counted: np.ndarray | None = None,
                pairs: int = LBFGS_PAIRS) -> np.ndarray:
    """A fresh L-BFGS state with an empty memory of ``pairs`` pairs and H0 =
    ``inverse_stiffness`` (m/N) until a first pair is stored; the counters at 0 or, for a
    restart, those of ``counted``."""
    state = np.zeros(FIRE_SLOTS + 2 * pairs)
    state[CURVATURE] = inverse_stiffness
    state[NEWEST] = pairs - 1
    state[PROGRESS_FORCE_SQ] = np.inf
    if counted is not None:
        state[ITERATIONS] = state[PROGRESS_AT] = counted[ITERATIONS]
        state[EVALUATIONS] = counted[EVALUATIONS]
    return state


def lbfgs_history(n: int, pairs: int = LBFGS_PAIRS) -> np.ndarray:
    """The L-BFGS vectors of ``n`` discs, shape (2 pairs + 2, 2 n), x and y of disc i at 2i
    and 2i + 1: the steps s_i (m), the force changes y_i = F_before - F_after (N), the forces
    before the last step (N) and the direction being built."""
    return np.zeros((2 * pairs + 2, 2 * n))


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _pair(before, fx, fy, s, change):  # pragma: no cover - compiled
    """change <- before - F (interleaved); returns (-before.s, s.change, change.change,
    F.F, the largest squared net force)."""
    g0 = 0.0
    sy = 0.0
    yy = 0.0
    ff = 0.0
    largest_sq = 0.0
    for i in range(fx.shape[0]):
        cx = before[2 * i] - fx[i]
        cy = before[2 * i + 1] - fy[i]
        change[2 * i] = cx
        change[2 * i + 1] = cy
        g0 -= before[2 * i] * s[2 * i] + before[2 * i + 1] * s[2 * i + 1]
        sy += s[2 * i] * cx + s[2 * i + 1] * cy
        yy += cx * cx + cy * cy
        f2 = fx[i] * fx[i] + fy[i] * fy[i]
        ff += f2
        largest_sq = max(largest_sq, f2)
    return g0, sy, yy, ff, largest_sq


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _forces(fx, fy):  # pragma: no cover - compiled
    """(F.F, the largest squared net force)."""
    ff = 0.0
    largest_sq = 0.0
    for i in range(fx.shape[0]):
        f2 = fx[i] * fx[i] + fy[i] * fy[i]
        ff += f2
        largest_sq = max(largest_sq, f2)
    return ff, largest_sq


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _start(fx, fy, before, q, scale, w):  # pragma: no cover - compiled
    """before <- F and q <- scale F (interleaved); returns w.q."""
    total = 0.0
    for i in range(fx.shape[0]):
        before[2 * i] = fx[i]
        before[2 * i + 1] = fy[i]
        q[2 * i] = scale * fx[i]
        q[2 * i + 1] = scale * fy[i]
        total += w[2 * i] * q[2 * i] + w[2 * i + 1] * q[2 * i + 1]
    return total


@njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _update(c, a, b, scale, w):  # pragma: no cover - compiled
    """b <- scale (b + c a); returns w.b."""
    total = 0.0
    for i in range(a.shape[0]):
        value = scale * (b[i] + c * a[i])
        b[i] = value
        total += w[i] * value
    return total


@njit(cache=True, nogil=True, error_model="numpy")
def lbfgs_iterate(discs, box, pairs, reference, law, settings, state, history):  # pragma: no cover - compiled
    """L-BFGS iterations at the fixed box from ``state`` and ``history``; returns a status
    as ``biaxial.dem.fire_iterate``. ``settings`` = (force_limit, max_iterations, max_move): the net
    force every disc must fall below (N), the iteration budget and the largest move of a
    disc in one iteration (m).

    Each iteration is the two-loop recursion d = H F over the stored pairs, H0 = (s.y)/(y.y)
    of the newest; a direction with F.d <= 0 is replaced by H0 F and the memory cleared. The
    step is cut so that no disc moves more than ``max_move``. Along the step s the energy is
    quadratic between contact changes, U(t s) - U(0) = t g0 + t^2 (g1 - g0)/2 with
    g = -F.s at both ends: where g1 > -g0 the step raised the energy, and it is shortened
    to the secant minimum t = g0/(g0 - g1) (one more force evaluation). A pair with
    s.y <= 0 clears the memory. Convergence, the budget, the stall and the ``REBUILD``
    contract are those of ``biaxial.dem.fire_iterate``; the caller re-sorts
    ``history`` with the discs at a rebuild (:func:`lbfgs_minimise`).
    """
    x, y, vx, vy, r, disc_inv_mass, fx, fy = discs
    force_limit, max_iterations, max_move = settings
    x_ref, y_ref, Lx_ref, Ly_ref, r_max, skin = reference
    n = x.shape[0]
    m = (history.shape[0] - 2) // 2
    before = history[2 * m]
    q = history[2 * m + 1]
    rho = state[FIRE_SLOTS:FIRE_SLOTS + m]
    alpha = state[FIRE_SLOTS + m:FIRE_SLOTS + 2 * m]
    limit_sq = force_limit * force_limit
    g0 = sy = yy = 0.0
    while True:
        newest = int(state[NEWEST])
        pending = state[PENDING] > 0.0
        if pending:
            s = history[newest]
            g0, sy, yy, ff, largest_sq = _pair(before, fx, fy, s, history[m + newest])
        else:
            ff, largest_sq = _forces(fx, fy)
        if not np.isfinite(ff):
            return UNSTABLE_NONFINITE
        if pending:
            if state[PENDING] == STEP_TAKEN and g0 + sy > -g0:  # g1 = -F_after.s = g0 + s.y
                t = g0 / (-sy)
                for i in range(n):
                    x[i] += (t - 1.0) * s[2 * i]
                    y[i] += (t - 1.0) * s[2 * i + 1]
                for i in range(2 * n):
                    s[i] *= t
                max_rel = evaluate_forces(discs, box, pairs, law)
                state[EVALUATIONS] += 1
                if max_rel > MAX_REL_OVERLAP:
                    return UNSTABLE_OVERLAP
                state[PENDING] = STEP_SHORTENED
                continue
            if sy > 0.0 and yy > 0.0:
                rho[newest] = 1.0 / sy
                state[CURVATURE] = sy / yy
                state[STORED] = min(state[STORED] + 1.0, m)
            else:
                state[STORED] = 0.0
            state[PENDING] = 0.0
        status = stopping_status(state, largest_sq, limit_sq, max_iterations)
        if status != RUNNING:
            return status
        # the two-loop recursion q = H F, each pass fused with the next one's dot product
        stored = int(state[STORED])
        h0 = state[CURVATURE]
        if stored > 0:
            dot = _start(fx, fy, before, q, 1.0, history[newest])
            for k in range(stored):
                j = (newest - k) % m
                alpha[j] = rho[j] * dot
                last = k == stored - 1
                dot = _update(-alpha[j], history[m + j], q, h0 if last else 1.0,
                              history[m + j] if last else history[(j - 1) % m])
            for k in range(stored - 1, -1, -1):
                j = (newest - k) % m
                dot = _update(alpha[j] - rho[j] * dot, history[j], q, 1.0,
                              before if k == 0 else history[m + (j + 1) % m])
            if not dot > 0.0:  # not a descent direction
                stored = 0
                state[STORED] = 0.0
        if stored == 0:
            _start(fx, fy, before, q, h0, before)
        fastest_sq = 0.0
        for i in range(n):
            fastest_sq = max(fastest_sq, q[2 * i] * q[2 * i] + q[2 * i + 1] * q[2 * i + 1])
        cut = 1.0
        if fastest_sq > max_move * max_move:
            cut = max_move / np.sqrt(fastest_sq)
        slot = (newest + 1) % m
        s = history[slot]
        max_disp_sq = 0.0
        scale_x = box[LX] / Lx_ref
        scale_y = box[LY] / Ly_ref
        for i in range(n):
            sx = cut * q[2 * i]
            sy = cut * q[2 * i + 1]
            s[2 * i] = sx
            s[2 * i + 1] = sy
            x[i] += sx
            y[i] += sy
            dx = x[i] - x_ref[i] * scale_x
            dy = y[i] - y_ref[i] * scale_y
            max_disp_sq = max(max_disp_sq, dx * dx + dy * dy)
        state[NEWEST] = slot
        state[PENDING] = STEP_TAKEN
        state[ITERATIONS] += 1
        if needs_rebuild(max_disp_sq, box[LX], box[LY], reference):
            return REBUILD
        max_rel = evaluate_forces(discs, box, pairs, law)
        state[EVALUATIONS] += 1
        if max_rel > MAX_REL_OVERLAP:
            return UNSTABLE_OVERLAP


def resort(history: np.ndarray, old_ids: np.ndarray, new_ids: np.ndarray) -> None:
    """Re-sort the L-BFGS vectors with the discs: the disc stored at k, labelled
    ``new_ids[k]``, was stored where ``old_ids`` holds that label."""
    order = np.argsort(old_ids)[new_ids]
    history[:] = history.reshape(len(history), -1, 2)[:, order].reshape(history.shape)


def lbfgs_minimise(sim: Simulation, force_tol: float, max_iterations: int, where: str,
                   pairs: int = LBFGS_PAIRS) -> tuple[int, int, float]:
    """``Simulation.minimise`` with :func:`lbfgs_iterate` in place of FIRE: the same stopping
    force, unjammed floor, neighbour rebuilds (the memory re-sorted with the discs), restarts
    of a stall (an empty memory, half the largest move) and errors; returns (iterations,
    force evaluations, residual)."""
    sim._come_to_rest()
    sim._evaluate_elastic_forces()
    progress = lbfgs_state(1.0 / sim.k, pairs=pairs)
    history = lbfgs_history(sim.state.n, pairs)
    progress[EVALUATIONS] = 1
    max_move = 0.1 * sim.settings.discs.r_min
    floor = sim.unjammed_force
    restarts = 0
    while True:
        _, mean_force = sim.force_balance()
        if mean_force < floor:
            residual = 0.0
            break
        nl = sim.neighbours
        settings = (sim._stopping_force(force_tol, mean_force), max_iterations, max_move / 2**restarts)
        status = lbfgs_iterate(sim.discs, sim.box, nl.pairs, nl.reference, sim.elastic, settings, progress, history)
        if status == REBUILD:
            ids = sim.state.ids
            sim._rebuild()
            resort(history, ids, sim.state.ids)
            sim._evaluate_elastic_forces()
            progress[EVALUATIONS] += 1
            continue
        if status == CONVERGED:
            largest, mean_force = sim.force_balance()
            if mean_force >= floor and largest < sim._stopping_force(force_tol, mean_force):
                residual = largest / mean_force
                break
            continue
        if status == STALLED and restarts < MAX_RESTARTS:
            restarts += 1
            sim.n_restarts += 1
            progress = lbfgs_state(1.0 / sim.k, progress, pairs)
            continue
        sim.n_steps += int(progress[EVALUATIONS])
        raise MinimisationError(f"L-BFGS failed at {where}: status {status}", status)
    iterations, evaluations = int(progress[ITERATIONS]), int(progress[EVALUATIONS])
    sim.n_steps += evaluations
    return iterations, evaluations, residual


@contextmanager
def lbfgs_everywhere(pairs: int):
    """Every ``Simulation.minimise`` inside (the quasi-static increments of ``run_protocol``)
    by :func:`lbfgs_minimise`."""
    original = Simulation.minimise

    def replaced(self, force_tol, max_iterations, dt_max, where):
        return lbfgs_minimise(self, force_tol, max_iterations, where, pairs)

    Simulation.minimise = replaced
    try:
        yield
    finally:
        Simulation.minimise = original


def copy_state(state: State, density: float) -> State:
    return make_state(state.x.copy(), state.y.copy(), state.vx.copy(), state.vy.copy(),
                      state.r.copy(), state.Lx, state.Ly, density)


def energy(sim: Simulation) -> float:
    return sim.measure()["elastic_energy"]


def forces(sim: Simulation) -> np.ndarray:
    return np.column_stack([sim.fx, sim.fy]).ravel()


def displace(sim: Simulation, du: np.ndarray) -> None:
    """Move the discs by du (length 2n, m); forces of the new positions, rebuilt if needed."""
    sim.state.x += du[0::2]
    sim.state.y += du[1::2]
    sim.deform_affinely(sim.state.Lx, sim.state.Ly)


def rattlers(sim: Simulation) -> np.ndarray:
    s = sim.state
    contact_i, contact_j, _, _, n_c = _contact_list(sim.discs, sim.neighbours.pairs, s.Lx, s.Ly)
    return _rattlers(contact_i, contact_j, n_c, s.n)


def newton(sim: Simulation, max_steps: int, tol: float) -> tuple[int, bool]:
    """Newton steps on the Hessian of every contact, disc 0 held, the rattlers tethered; a
    step that raises the energy is undone. Returns (steps kept, converged to ``tol``)."""
    for step in range(max_steps):
        largest = float(np.sqrt(np.max(sim.fx**2 + sim.fy**2)))
        if largest < sim._stopping_force(tol, sim.force_balance()[1]):
            return step, True
        free = np.ones(2 * sim.state.n, dtype=bool)
        free[:2] = False
        tether = np.repeat(np.where(rattlers(sim), RATTLER_TETHER * sim.k, 0.0), 2)
        before = energy(sim)
        du = _Factorised(sim, sim.neighbours.pairs, free, tether).solve(forces(sim))
        displace(sim, du)
        if energy(sim) > before:
            displace(sim, -du)
            return step, False
    return max_steps, False


def backbone_free(rattler: np.ndarray) -> np.ndarray:
    """The degrees of freedom of the backbone (mask of length 2n): the rattlers' removed, and
    the first non-rattler held against the two translations, as in the linear response."""
    free = np.repeat(~rattler, 2)
    held = int(np.flatnonzero(~rattler)[0])
    free[2 * held:2 * held + 2] = False
    return free


def linear_response_guess(sim: Simulation) -> float:
    """The backbone's Newton step from the affine state, halved until the energy falls;
    returns the fraction taken (0: none)."""
    rattler = rattlers(sim)
    free = backbone_free(rattler)
    du = _Factorised(sim, _backbone_pairs(sim.neighbours, rattler), free).solve(forces(sim))
    start = energy(sim)
    fraction = 1.0
    for _ in range(MAX_HALVINGS):
        displace(sim, fraction * du)
        if energy(sim) < start:
            return fraction
        displace(sim, -fraction * du)
        fraction /= 2.0
    return 0.0


PREDICTED_STRAINS = (1e-6, 1e-5, 1e-4, 2e-4)
PREDICTION_TOL = 1e-8


def prediction(seed: int, p: dict[str, Any]) -> None:
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    engine = EngineSettings.from_parameters(p)
    relaxed = Simulation(prepare(engine, seed).state, engine)
    relaxed.minimise(PREDICTION_TOL, p["quasistatic.max_iterations"], dt_max, "the start")
    print("increment  (U_LR - U_min)/(U_affine - U_min)  largest net force of the prediction / mean contact force")
    for strain in PREDICTED_STRAINS:
        sim = Simulation(copy_state(relaxed.state, p["density"]), engine)
        rattler = rattlers(sim)
        free = backbone_free(rattler)
        backbone = _Factorised(sim, _backbone_pairs(sim.neighbours, rattler), free)
        contact_i, contact_j, _, mixed = backbone.contacts
        xi = second.mixed_derivatives(contact_i, contact_j, mixed, sim.state.n)
        du = backbone.solve(-(xi[:, 0] - xi[:, 1]) * strain)  # eps_xx = strain, eps_yy = -strain
        sim.deform_affinely(sim.state.Lx * math.exp(-strain), sim.state.Ly * math.exp(strain))
        affine = copy_state(sim.state, p["density"])
        u_affine = energy(sim)
        displace(sim, du)
        largest, mean_force = float(np.sqrt(np.max(sim.fx**2 + sim.fy**2))), sim.force_balance()[1]
        u_predicted = energy(sim)
        minimum = Simulation(affine, engine)
        minimum.minimise(PREDICTION_TOL, p["quasistatic.max_iterations"], dt_max, f"shear {strain:g}")
        u_min = energy(minimum)
        print(f"{strain:9.0e}  {(u_predicted - u_min) / (u_affine - u_min):10.3g}  {largest / mean_force:10.3g}")


def increments(seed: int, first: int, count: int, p: dict[str, Any]) -> None:
    tol, max_iterations = p["quasistatic.force_tol"], p["quasistatic.max_iterations"]
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    engine = EngineSettings.from_parameters(p)
    sim = Simulation(prepare(engine, seed).state, engine)
    sim.minimise(tol, max_iterations, dt_max, "the start")
    Lx0, Ly0 = sim.state.Lx, sim.state.Ly
    print("increment  evaluations: FIRE, guess+FIRE, FIRE+Newton (Newton steps)  CPU ms: same  "
          "(U - U_Newton)/U_Newton: same  guess fraction")
    totals = np.zeros(6)
    for k in range(1, first + count):
        gamma = k * p["quasistatic.strain_step"]
        sim.deform_affinely(Lx0 * math.exp(-gamma), Ly0 * math.exp(gamma))
        if k < first:
            sim.minimise(tol, max_iterations, dt_max, f"increment {k}")
            continue
        affine = copy_state(sim.state, p["density"])
        started = time.thread_time()
        _, fire_evaluations, _ = sim.minimise(tol, max_iterations, dt_max, f"increment {k}")
        fire_cpu = time.thread_time() - started
        reference = Simulation(copy_state(sim.state, p["density"]), engine)
        newton(reference, 2 * MAX_NEWTON, REFERENCE_TOL)
        u_min = energy(reference)

        guessed = Simulation(copy_state(affine, p["density"]), engine)
        started = time.thread_time()
        fraction = linear_response_guess(guessed)
        _, guess_evaluations, _ = guessed.minimise(tol, max_iterations, dt_max, f"increment {k}")
        guess_cpu = time.thread_time() - started

        hybrid = Simulation(copy_state(affine, p["density"]), engine)
        started = time.thread_time()
        _, hybrid_evaluations, _ = hybrid.minimise(NEWTON_START_TOL, max_iterations, dt_max, f"increment {k}")
        steps, converged = newton(hybrid, MAX_NEWTON, tol)
        hybrid_evaluations += steps
        if not converged:
            hybrid_evaluations += hybrid.minimise(tol, max_iterations, dt_max, f"increment {k}")[1]
        hybrid_cpu = time.thread_time() - started
        excess = [(energy(s) - u_min) / u_min for s in (sim, guessed, hybrid)]
        totals += (fire_evaluations, guess_evaluations, hybrid_evaluations, fire_cpu, guess_cpu, hybrid_cpu)
        print(f"{k:9d}  {fire_evaluations:6d} {guess_evaluations:6d} {hybrid_evaluations:6d} ({steps}"
              f"{'' if converged else ', then FIRE'})  {1e3 * fire_cpu:6.1f} {1e3 * guess_cpu:6.1f} "
              f"{1e3 * hybrid_cpu:6.1f}  {excess[0]:9.2e} {excess[1]:9.2e} {excess[2]:9.2e}  {fraction:g}")
    print(f"all       {totals[0]:6.0f} {totals[1]:6.0f} {totals[2]:6.0f}  CPU s {totals[3]:.3f} "
          f"{totals[4]:.3f} {totals[5]:.3f}")


def realization(packing: State, p: dict[str, Any]) -> dict[str, Any]:
    out: dict[str, Any] = {"evaluations": 0, "cpu": 0.0}
    for protocol in ("isotropic", "shear"):
        run = run_protocol(copy_state(packing, p["density"]), EngineSettings.from_parameters(p), protocol,
                           strain_path(protocol, p))[0]
        out[protocol] = run.to_dataset()
        out["evaluations"] += run.attrs["n_steps"]
        out["cpu"] += run.attrs["cpu_seconds"]
    return out


def fitted(runs: list[dict[str, Any]], rows: np.ndarray) -> np.ndarray:
    def mean(protocol: str, name: str) -> np.ndarray:
        return np.mean([runs[i][protocol][name].values for i in rows], axis=0)

    curves = Curves(eps_v=runs[0]["isotropic"].eps_v.values, sigma_v_iso=mean("isotropic", "sigma_v"),
                    gamma=runs[0]["shear"].gamma.values, sigma_v_shear=mean("shear", "sigma_v"),
                    tau_shear=mean("shear", "tau"), anisotropy=mean("shear", "anisotropy"))
    values = estimate(curves, FitSettings(), strict=False, checks=False)
    return np.array([values[name] for name in FITTED])


def paired(seeds: list[int], overrides: dict[str, Any], against: dict[str, Any],
           n_bootstrap: int = 400) -> None:
    base = params.validate({**params.defaults(), "loading": "quasistatic", **against})
    other = params.validate({**base, **overrides})
    reference, changed = [], []
    for seed in seeds:
        packing = prepare(EngineSettings.from_parameters(base), seed).state
        reference.append(realization(packing, base))
        changed.append(realization(packing, other))
        print(f"seed {seed}: evaluations {reference[-1]['evaluations']} -> {changed[-1]['evaluations']}, "
              f"CPU s {reference[-1]['cpu']:.2f} -> {changed[-1]['cpu']:.2f}", flush=True)
    rows = np.arange(len(seeds))
    before, after = fitted(reference, rows), fitted(changed, rows)
    rng = np.random.default_rng(1)
    ratios = []
    for _ in range(n_bootstrap):
        pick = rng.integers(0, len(seeds), len(seeds))
        ratios.append(fitted(changed, pick) / fitted(reference, pick) - 1.0)
    low, high = np.nanpercentile(ratios, [2.5, 97.5], axis=0)
    total = {key: (sum(r[key] for r in reference), sum(r[key] for r in changed)) for key in ("evaluations", "cpu")}
    print(f"{len(seeds)} seeds, {overrides}: force evaluations x {total['evaluations'][1] / total['evaluations'][0]:.3f}, "
          f"CPU x {total['cpu'][1] / total['cpu'][0]:.3f}")
    for k, name in enumerate(FITTED):
        scale = 2.0 if name in ("B", "G") else 1.0
        print(f"{'2' if scale == 2.0 else ''}{name}: {scale * before[k]:.5g} -> {scale * after[k]:.5g}, "
              f"{100 * (after[k] / before[k] - 1):+.1f} % [{100 * low[k]:+.1f}, {100 * high[k]:+.1f}]")


def minimisers(seed: int, chosen: list[int], costliest: int, repeat: int, pairs: int, p: dict[str, Any]) -> None:
    tol, max_iterations = p["quasistatic.force_tol"], p["quasistatic.max_iterations"]
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    engine = EngineSettings.from_parameters({**p, "loading": "quasistatic"})
    packing = prepare(engine, seed).state
    starts: dict[int, State] = {}
    original = Simulation.minimise
    calls = []

    def recording(self, *args):
        start = copy_state(self.state, p["density"])
        result = original(self, *args)
        if len(calls) in chosen or costliest:
            starts[len(calls)] = start
        calls.append(result[1])
        return result

    Simulation.minimise = recording
    try:
        run_protocol(copy_state(packing, p["density"]), engine, "shear", strain_path("shear", p))
    finally:
        Simulation.minimise = original
    chosen = chosen + [int(k) for k in np.argsort(calls[1:])[::-1][:costliest] + 1 if k not in chosen]
    methods = {"fire": lambda sim, k: sim.minimise(tol, max_iterations, dt_max, f"increment {k}"),
               "lbfgs": lambda sim, k: lbfgs_minimise(sim, tol, max_iterations, f"increment {k}", pairs)}
    print(f"increment  evaluations: FIRE, L-BFGS ({pairs} pairs)  CPU ms (median of {repeat}): FIRE, L-BFGS  "
          "(U - U_Newton)/U_Newton: FIRE, L-BFGS")
    totals = np.zeros(4)
    for k in chosen:
        cpu: dict[str, list[float]] = {name: [] for name in methods}
        done = {}
        for _ in range(repeat):
            for name, method in methods.items():
                sim = Simulation(copy_state(starts[k], p["density"]), engine)
                started = time.thread_time()
                evaluations = method(sim, k)[1]
                cpu[name].append(time.thread_time() - started)
                done[name] = (sim, evaluations)
        reference = Simulation(copy_state(done["fire"][0].state, p["density"]), engine)
        newton(reference, 2 * MAX_NEWTON, REFERENCE_TOL)
        u_min = energy(reference)
        row = [done["fire"][1], done["lbfgs"][1], float(np.median(cpu["fire"])), float(np.median(cpu["lbfgs"]))]
        totals += row
        excess = [(energy(done[name][0]) - u_min) / u_min for name in methods]
        print(f"{k:9d}  {row[0]:6d} {row[1]:6d}  {1e3 * row[2]:7.2f} {1e3 * row[3]:7.2f}  "
              f"{excess[0]:9.2e} {excess[1]:9.2e}")
    print(f"all        {totals[0]:6.0f} {totals[1]:6.0f} ({totals[1] / totals[0]:.2f})  CPU s {totals[2]:.3f} "
          f"{totals[3]:.3f} ({totals[3] / totals[2]:.2f})")


def realizations(seeds: list[int], rounds: int, pairs: int, p: dict[str, Any]) -> None:
    base = {**p, "loading": "quasistatic"}
    packings = [prepare(EngineSettings.from_parameters(base), seed).state for seed in seeds]
    warm_up = Simulation(copy_state(packings[0], p["density"]), EngineSettings.from_parameters(base))
    try:  # compile the kernel outside the timed runs
        lbfgs_minimise(warm_up, 1e-3, 10, "the warm-up", pairs)
    except MinimisationError:
        pass
    ratios = []
    for round_ in range(rounds):
        for seed, packing in zip(seeds, packings, strict=True):
            fire = realization(packing, base)
            with lbfgs_everywhere(pairs):
                lbfgs = realization(packing, base)
            ratios.append((lbfgs["evaluations"] / fire["evaluations"], lbfgs["cpu"] / fire["cpu"],
                           (lbfgs["cpu"] / lbfgs["evaluations"]) / (fire["cpu"] / fire["evaluations"])))
            print(f"round {round_ + 1}, seed {seed}: force evaluations {fire['evaluations']} -> {lbfgs['evaluations']}, "
                  f"CPU s {fire['cpu']:.2f} -> {lbfgs['cpu']:.2f}", flush=True)
            for protocol in ("isotropic", "shear"):
                change = np.abs(lbfgs[protocol]["sigma_v"].values - fire[protocol]["sigma_v"].values)
                print(f"  {protocol}: largest |sigma_v change| {change.max():.3g} N/m", flush=True)
    evaluations, cpu, per_evaluation = np.median(ratios, axis=0)
    print(f"L-BFGS ({pairs} pairs) against FIRE, medians over {len(ratios)} alternated pairs: force evaluations "
          f"x {evaluations:.3f}, CPU x {cpu:.3f}, CPU per evaluation x {per_evaluation:.3f}")


def cost(seeds: list[int], rounds: int, p: dict[str, Any]) -> None:
    dynamic = {**p, "loading": "dynamic"}
    quasistatic = {**p, "loading": "quasistatic"}
    engine = EngineSettings.from_parameters(quasistatic)
    packings = [prepare(engine, seed).state for seed in seeds]
    ratios = []
    for round_ in range(rounds):
        for seed, packing in zip(seeds, packings, strict=True):
            ramps = realization(packing, dynamic)
            quasi = realization(packing, quasistatic)
            response = linear_response(copy_state(packing, p["density"]), engine)
            shear = quasi["shear"].attrs
            modelled = (shear["n_steps"] + response["n_steps"], shear["cpu_seconds"] + response["cpu_seconds"])
            ratios.append((modelled[0] / ramps["evaluations"], modelled[1] / ramps["cpu"],
                           quasi["evaluations"] / ramps["evaluations"], quasi["cpu"] / ramps["cpu"]))
            print(f"round {round_ + 1}, seed {seed}: dynamic {ramps['evaluations']} time steps, "
                  f"{ramps['cpu']:.2f} CPU s; quasi-static shear {shear['n_steps']} evaluations, "
                  f"{shear['cpu_seconds']:.2f} CPU s, isotropic {quasi['isotropic'].attrs['n_steps']}, "
                  f"{quasi['isotropic'].attrs['cpu_seconds']:.2f} CPU s; linear response {response['n_steps']} "
                  f"evaluations, {response['cpu_seconds']:.3f} CPU s", flush=True)
    medians = np.median(ratios, axis=0)
    for label, column in (("linear response + quasi-static shear", 0), ("quasi-static isotropic + shear", 2)):
        cpu = [r[column + 1] for r in ratios]
        print(f"{label} against the dynamic realization, medians over {len(ratios)} alternated pairs: "
              f"force evaluations x {medians[column]:.3f}, CPU x {medians[column + 1]:.3f} "
              f"(pairs {min(cpu):.2f}-{max(cpu):.2f})")


CONDITION_MODES = (1, 2, 5, 10, 20, 60)  # the lowest eigenvalues printed, by rank


def spectrum_ends(matrix: scipy.sparse.csc_matrix) -> tuple[float, np.ndarray]:
    """The largest eigenvalue of a symmetric sparse matrix and its ``max(CONDITION_MODES)``
    lowest, ascending."""
    top = scipy.sparse.linalg.eigsh(matrix, k=1, which="LA", return_eigenvectors=False)[0]
    low = scipy.sparse.linalg.eigsh(matrix, k=max(CONDITION_MODES), sigma=0.0, which="LM",
                                    return_eigenvectors=False)
    return float(top), np.sort(low)


def conditioning(seeds: list[int], p: dict[str, Any]) -> None:
    dt_max = scales.time_step(p, "quasistatic.dt_max")
    engine = EngineSettings.from_parameters(p)
    print("seed  rattlers  lambda_max/k  lowest lambda/k (ranks " + ", ".join(map(str, CONDITION_MODES))
          + ")  kappa: equal masses, masses by stiffness")
    for seed in seeds:
        sim = Simulation(prepare(engine, seed).state, engine)
        sim.minimise(PREDICTION_TOL, p["quasistatic.max_iterations"], dt_max, "the start")
        rattler = rattlers(sim)
        free = backbone_free(rattler)
        contact_i, contact_j, block, _ = second.contact_derivatives(
            sim.discs, _backbone_pairs(sim.neighbours, rattler), sim.state.Lx, sim.state.Ly, sim.k)
        reduced = second.hessian(contact_i, contact_j, block, sim.state.n)[free][:, free].tocsc()
        disc = np.flatnonzero(free) // 2
        stiffness = np.bincount(disc, weights=reduced.diagonal())[disc] / 2.0
        scaled = (scipy.sparse.diags(stiffness**-0.5) @ reduced @ scipy.sparse.diags(stiffness**-0.5)).tocsc()
        largest, lowest = spectrum_ends(reduced)
        scaled_largest, scaled_lowest = spectrum_ends(scaled)
        print(f"{seed:4d}  {int(rattler.sum()):8d}  {largest / sim.k:12.3g}  "
              + " ".join(f"{lowest[rank - 1] / sim.k:.2g}" for rank in CONDITION_MODES)
              + f"  {largest / lowest[0]:.3g} {scaled_largest / scaled_lowest[0]:.3g}")


def seed_list(text: str) -> list[int]:
    """Seeds from "1-8,11-20,25": ranges (both ends included) and single seeds."""
    seeds = []
    for part in text.split(","):
        low, _, high = part.partition("-")
        seeds.extend(range(int(low), int(high or low) + 1))
    return seeds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    predict = sub.add_parser("prediction")
    predict.add_argument("seed", type=int)
    one = sub.add_parser("increments")
    one.add_argument("seed", type=int)
    one.add_argument("--first", type=int, default=1)
    one.add_argument("--count", type=int, default=10)
    ensemble = sub.add_parser("paired")
    ensemble.add_argument("seeds", type=seed_list)
    ensemble.add_argument("--against", action="append", default=[], metavar="KEY=VALUE",
                          help="the reference's changes from the defaults (default: none)")
    compared = sub.add_parser("minimisers")
    compared.add_argument("seed", type=int)
    compared.add_argument("--increments", type=seed_list, default=seed_list("1-5,300-304"))
    compared.add_argument("--costliest", type=int, default=5)
    compared.add_argument("--repeat", type=int, default=3)
    whole = sub.add_parser("realizations")
    whole.add_argument("seeds", type=seed_list)
    whole.add_argument("--rounds", type=int, default=3)
    for command in (compared, whole):
        command.add_argument("--pairs", type=int, default=LBFGS_PAIRS)
    spectrum = sub.add_parser("conditioning")
    spectrum.add_argument("seeds", type=seed_list)
    priced = sub.add_parser("cost")
    priced.add_argument("seeds", type=seed_list)
    priced.add_argument("--rounds", type=int, default=3)
    for command in (predict, one, ensemble, compared, whole, spectrum, priced):
        command.add_argument("--set", action="append", default=[], metavar="KEY=VALUE")
    args = parser.parse_args()
    overrides = params.parse_overrides(args.set)
    p = params.validate({**params.defaults(), **overrides})
    if args.command == "prediction":
        prediction(args.seed, p)
    elif args.command == "increments":
        increments(args.seed, args.first, args.count, p)
    elif args.command == "minimisers":
        minimisers(args.seed, args.increments, args.costliest, args.repeat, args.pairs, p)
    elif args.command == "realizations":
        realizations(args.seeds, args.rounds, args.pairs, p)
    elif args.command == "conditioning":
        conditioning(args.seeds, p)
    elif args.command == "cost":
        cost(args.seeds, args.rounds, p)
    else:
        paired(args.seeds, overrides, params.parse_overrides(args.against))


if __name__ == "__main__":
    main()
