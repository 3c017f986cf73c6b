"""Linear response: the rate-free small-strain moduli of a packing at force balance, from one
sparse factorisation of the Hessian (no dynamics, no strain path).

At a minimum of U (``hessian``) at fixed box, an infinitesimal box strain deps moves the discs
affinely plus the non-affine displacement du that keeps the forces balanced,
H du = -Xi deps. The stress of eq. 22 then changes by (compression positive, true strain
eps = -ln(L/L0) as the run files, tensor components, symmetric strain)

    d sigma_ij / d eps_kl = C_ijkl + delta_kl sigma_ij - (delta_ik sigma_lj + sigma_ik delta_lj)_(kl)
    C_ijkl = C_ijkl^affine - [Xi_ij^T H^+ Xi_kl] / (Lx Ly),

with C^affine the fabric stiffness of eq. 23 (k/(Lx Ly) sum_c R d n_i n_j n_k n_l, exactly as
``measure`` reports it in the run files) and (...)_(kl) symmetrised in k, l. The two
prestress terms come from the area Lx Ly and the branch vectors changing with the strain.
From C (affine or relaxed) the moduli of eq. 14 follow as the ramps define them:

- 2B = d sigma_v / d eps_v = (C1111 + C2222 + 2 C1122)/2 (eq. 15: the prestress terms cancel);
- 2G = d tau / d gamma = (C1111 + C2222 - 2 C1122)/2 - 2 sigma_v (eq. 17 less the prestress);
- A = d tau / d eps_v = (C1111 - C2222)/2 (eq. 16; d sigma_v / d gamma is A - 2 tau);
- anisotropy = A / 2B (eq. 24; its form with C1212 holds where C1212 = C1122, as in eq. 23).

The simple-shear modulus d sigma_xy / d(2 eps_xy) is C1212 - sigma_v; the box of the
protocols never drives eps_xy, so C1212, C1112 and C2212 are for completeness.

Rattlers (discs with fewer than 3 contacts, removed iteratively: ``measure._rattlers``) carry
no load at force balance and move freely: their contacts are left out of the Hessian, and
their share of eq. 23 is relaxed in full (it belongs to the non-affine relaxation, C^affine -
C). The two translations are removed by holding one backbone disc in place (the response
is translation-invariant).

The relaxation: the engine's FIRE minimiser (``Simulation.minimise``) to ``RELAX_FORCE_TOL``
times the mean contact force, then Newton steps on the Hessian of every disc (the rattlers'
floppy directions tethered by a spring of ``RATTLER_TETHER`` k). scipy.sparse
assembles, scipy.sparse.linalg.splu factorises.
"""

from __future__ import annotations

import time
from typing import TYPE_CHECKING, Any

import numpy as np
import scipy.sparse.linalg

from biaxial.dem import hessian as second
from biaxial.dem.measure import RAW, _contact_list, _rattlers, raw_sums
from biaxial.dem.neighbours import NeighbourList
from biaxial.dem.simulation import Simulation
from biaxial.dem.state import State
from biaxial.errors import SimulationError

if TYPE_CHECKING:
    from biaxial.params.engine import EngineSettings

RELAX_FORCE_TOL = 1e-8  # the minimiser's tolerance (largest net force over mean contact force)
NEWTON_FORCE_TOL = 1e-12  # Newton steps stop below this residual, after MAX_NEWTON_STEPS, or
MAX_NEWTON_STEPS = 8  # when a step no longer halves it (a step that raises it is undone)
RATTLER_TETHER = 1e-3  # Newton's spring on the rattlers, in units of k (their floppy directions)
SOLVE_TOL = 1e-8  # relative residual of the response solves above which the backbone is floppy

# tensor component: (strain index of ``hessian.STRAINS`` for ij, for kl; raw sum of eq. 23)
TENSOR = {
    "C1111": (0, 0, "K1111"),
    "C2222": (1, 1, "K2222"),
    "C1122": (0, 1, "K1122"),
    "C1212": (2, 2, "K1122"),  # eq. 23 is symmetric in all four indices
    "C1112": (0, 2, "K1112"),
    "C2212": (1, 2, "K2212"),
}

# name: (units, what it is) of the quantities with a relaxed and an affine value
_TWINS = {
    **{name: ("N/m", f"stiffness {name}") for name in TENSOR},
    "B": ("N/m", "bulk modulus, 2B = d sigma_v / d eps_v (eq. 15)"),
    "G": ("N/m", "shear modulus, 2G = d tau / d gamma (eq. 17 less the prestress sigma_v)"),
    "A": ("N/m", "anisotropy, A = d tau / d eps_v (eq. 16)"),
    "anisotropy": ("1", "normalised anisotropy A/2B (eq. 24)"),
}
# name: (units, long_name) of the variables of a moduli file
VARIABLES = {
    **{name: (units, f"{what}, relaxed: the affine value less the non-affine relaxation")
       for name, (units, what) in _TWINS.items()},
    **{f"{name}_affine": (units, f"{what}, affine motion (the stiffness of eq. 23)")
       for name, (units, what) in _TWINS.items()},
    "sigma_xx": ("N/m", "stress xx of the relaxed packing, eq. 22, compression positive"),
    "sigma_yy": ("N/m", "stress yy of the relaxed packing, eq. 22, compression positive"),
    "sigma_xy": ("N/m", "stress xy of the relaxed packing, eq. 22"),
    "sigma_v": ("N/m", "volumetric stress (sigma_xx + sigma_yy)/2 of the relaxed packing"),
    "tau": ("N/m", "deviatoric stress (sigma_xx - sigma_yy)/2 of the relaxed packing"),
    "n_contacts": ("1", "number of contacts of the relaxed packing"),
    "n_rattlers": ("1", "rattlers (fewer than 3 contacts, removed iteratively), left out of the Hessian"),
    "residual_force": ("1", "largest net force on a non-rattler disc over the mean contact force, after the relaxation"),
    "solve_residual": ("1", "largest |H du + Xi| of the three response solves over the norm of the contacts' terms of Xi"),
    "minimiser_iterations": ("1", "FIRE iterations of the relaxation"),
    "newton_steps": ("1", "Newton steps of the relaxation after the minimiser"),
}


def moduli(C: dict[str, float], sigma_v: float) -> dict[str, float]:
    """B, G, A (N/m) and A/2B of a stiffness tensor ``C`` (N/m) at the stress ``sigma_v``
    (N/m), as the derivatives of the stress under true strain (see the module's docstring)."""
    B = (C["C1111"] + C["C2222"] + 2.0 * C["C1122"]) / 4.0
    G = (C["C1111"] + C["C2222"] - 2.0 * C["C1122"]) / 4.0 - sigma_v
    A = (C["C1111"] - C["C2222"]) / 2.0
    return {"B": B, "G": G, "A": A, "anisotropy": A / (2.0 * B)}


def _backbone_pairs(nl: NeighbourList, rattler: np.ndarray) -> tuple[np.ndarray, ...]:
    """The half pair list of ``nl`` without the pairs that touch a rattler."""
    every_start, j, sx, sy = nl.pairs
    owner = np.repeat(np.arange(rattler.size), np.diff(every_start))
    keep = ~rattler[owner] & ~rattler[j]
    start = np.concatenate([[0], np.cumsum(np.bincount(owner[keep], minlength=rattler.size))])
    return start.astype(np.int64), j[keep], sx[keep], sy[keep]


class _Factorised:
    """The Hessian of U over the pairs ``pairs`` at the current positions, restricted to the
    degrees of freedom ``free`` (mask of length 2n) and factorised."""

    def __init__(self, sim: Simulation, pairs: tuple[np.ndarray, ...], free: np.ndarray,
                 tether: np.ndarray | None = None):
        s = sim.state
        self.contacts = second.contact_derivatives(sim.discs, pairs, s.Lx, s.Ly, sim.k)
        contact_i, contact_j, block, _ = self.contacts
        self.matrix = second.hessian(contact_i, contact_j, block, s.n)
        self.free = free
        reduced = self.matrix[free][:, free]
        if tether is not None:  # a spring (N/m) on each degree of freedom, to be factorised
            reduced = reduced + scipy.sparse.diags(tether[free])
        try:
            self.lu = scipy.sparse.linalg.splu(reduced.tocsc())
        except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
            raise SimulationError(f"the Hessian of the packing's backbone is singular ({exc}): "
                                  "the packing is not rigid") from None

    def solve(self, rhs: np.ndarray) -> np.ndarray:
        """H du = rhs on the free degrees of freedom, the others not moving (length 2n)."""
        du = np.zeros_like(rhs)
        du[self.free] = self.lu.solve(np.ascontiguousarray(rhs[self.free]))
        return du


def linear_response(state: State, settings: EngineSettings) -> dict[str, float]:
    """The relaxed and affine stiffness tensors and moduli of ``state`` (modified: relaxed to
    force balance) with ``settings`` (the contact law's k, p0 and the radii, the quasi-static
    minimiser's max_iterations and dt_max). Returns the values of ``VARIABLES`` as plain
    numbers, plus ``n_steps`` (the minimiser's force evaluations), ``wall_seconds`` and
    ``cpu_seconds`` (the whole calculation).

    Raises SimulationError for an unjammed packing (no contacts, or a mean contact force
    below ``simulation.UNJAMMED_FORCE`` p0 d_mean), one without a rigid backbone, or a
    relaxation that fails.
    """
    started, cpu_started = time.perf_counter(), time.thread_time()
    sim = Simulation(state, settings)
    minimiser = settings.quasistatic.minimiser
    iterations, _, _ = sim.minimise(RELAX_FORCE_TOL, minimiser.max_iterations, minimiser.dt_max,
                                    "the relaxation of the packing before its linear response")
    s, nl = sim.state, sim.neighbours
    largest, mean_force = sim.force_balance()
    floor = sim.unjammed_force
    if mean_force < floor:
        raise SimulationError(
            f"the packing is unjammed (mean contact force {mean_force:.3g} N below the floor "
            f"{floor:.3g} N after relaxation): it has no small-strain moduli")
    contact_i, contact_j, _, _, n_c = _contact_list(sim.discs, nl.pairs, s.Lx, s.Ly)
    rattler = _rattlers(contact_i, contact_j, n_c, s.n)
    if rattler.all():
        raise SimulationError("every disc of the packing is a rattler (fewer than 3 contacts): "
                              "it has no rigid backbone")
    # the response: the backbone's contacts, one disc held against the two translations
    held = int(np.flatnonzero(~rattler)[0])
    free = np.repeat(~rattler, 2)
    free[2 * held:2 * held + 2] = False
    pairs = _backbone_pairs(nl, rattler)
    # Newton: every disc under every contact, the same disc held, the rattlers' floppy
    # directions tethered by a weak spring
    every_pair = nl.pairs
    newton_free = np.ones(2 * s.n, dtype=bool)
    newton_free[2 * held:2 * held + 2] = False
    tether = np.repeat(np.where(rattler, RATTLER_TETHER * sim.k, 0.0), 2)

    residual = largest / mean_force
    newton_steps = 0
    while residual > NEWTON_FORCE_TOL and newton_steps < MAX_NEWTON_STEPS:
        step = _Factorised(sim, every_pair, newton_free, tether).solve(np.column_stack([sim.fx, sim.fy]).ravel())
        if np.abs(step).max() > 0.01 * settings.discs.r_min:
            raise SimulationError("a Newton step of the relaxation moved a disc by more than "
                                  "0.01 r_min: the packing's minimum is not stable")
        s.x += step[0::2]
        s.y += step[1::2]
        sim.evaluate_forces()
        largest, mean_force = sim.force_balance()
        if largest / mean_force > residual:  # rounding dominates: undo the step, stop
            s.x -= step[0::2]
            s.y -= step[1::2]
            sim.evaluate_forces()
            break
        newton_steps += 1
        halved, residual = largest / mean_force < 0.5 * residual, largest / mean_force
        if not halved:
            break

    backbone = _Factorised(sim, pairs, free)
    contact_i, contact_j, _, mixed = backbone.contacts
    xi = second.mixed_derivatives(contact_i, contact_j, mixed, s.n)
    du = backbone.solve(-xi)
    misfit = backbone.matrix @ du + xi
    scale = np.sqrt(2.0 * np.sum(mixed**2, axis=(0, 2)))  # |Xi| had no contact cancelled
    solve_residual = float(np.max(np.linalg.norm(misfit, axis=0) / scale))
    if not solve_residual < SOLVE_TOL:
        raise SimulationError(f"the response solve left a relative residual {solve_residual:.3g}: "
                              "the packing's backbone is not rigid")
    relaxation = -(xi.T @ du)  # Xi^T H^+ Xi (N m), symmetric

    measured = sim.measure()
    area = s.Lx * s.Ly
    backbone_sums = dict(zip(RAW, raw_sums(sim.discs, pairs, s.Lx, s.Ly, sim.k), strict=True))
    affine = {name: measured[name] for name in TENSOR}
    relaxed = {name: (backbone_sums[raw] - relaxation[a, b]) / area for name, (a, b, raw) in TENSOR.items()}
    out = {**relaxed, **moduli(relaxed, measured["sigma_v"])}
    out.update({f"{name}_affine": value
                for name, value in {**affine, **moduli(affine, measured["sigma_v"])}.items()})
    out.update({name: measured[name] for name in ("sigma_xx", "sigma_yy", "sigma_xy", "sigma_v", "tau")})
    out.update({"n_contacts": int(measured["n_contacts"]), "n_rattlers": int(rattler.sum()),
                "residual_force": float(residual), "solve_residual": solve_residual,
                "minimiser_iterations": int(iterations), "newton_steps": newton_steps,
                "n_steps": sim.n_steps, "wall_seconds": time.perf_counter() - started,
                "cpu_seconds": time.thread_time() - cpu_started})
    return {name: float(value) if isinstance(value, np.floating) else value for name, value in out.items()}


def write_moduli(result: dict[str, Any], attrs: dict[str, Any], path: Any, title: str) -> None:
    """The moduli file (netCDF, CF-1.8, written atomically): the scalar variables of
    ``VARIABLES`` from ``result`` (:func:`linear_response`), the global attributes ``attrs``
    (the run's parameters and provenance) with the calculation's ``n_steps``,
    ``wall_seconds`` and ``cpu_seconds``."""
    import xarray as xr

    from biaxial.files import write_netcdf

    dataset = xr.Dataset(
        {name: xr.Variable((), result[name], {"units": units, "long_name": long})
         for name, (units, long) in VARIABLES.items()},
        attrs={**attrs, **{key: result[key] for key in ("n_steps", "wall_seconds", "cpu_seconds")}})
    write_netcdf(dataset, path, title=title)
