"""The simulation object: a state, its neighbour list and forces, advanced by the kernels.

Python-level bookkeeping only (rebuild loop, status handling, timing); all per-particle work
happens in the numba kernels of ``forces``, ``integrator``, ``neighbours`` and ``measure``.
The simulation holds the kernels' argument groups (tuples, see ``integrator``): ``discs``
(rebuilt with the neighbour list, whose re-sort replaces the arrays), ``box``, the contact
``law`` (k, gamma_p) and its undamped form ``elastic`` (k, None: see ``forces``), and
``motion`` (dt, gamma_b, max_step); the neighbour list holds ``pairs`` and ``reference``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from biaxial.dem import integrator as kernel
from biaxial.dem import minimise as fire
from biaxial.dem.measure import derived, force_balance, raw_sums
from biaxial.dem.neighbours import NeighbourList, needs_rebuild
from biaxial.dem.state import State
from biaxial.errors import SimulationError

if TYPE_CHECKING:
    from biaxial.params.engine import EngineSettings

UNJAMMED_FORCE = 1e-9  # mean contact force, in units of p0 d_mean, below which a state is unjammed


class MinimisationError(SimulationError):
    """An energy minimisation failed; ``status`` is the kernel's (``minimise`` or
    ``integrator`` status code)."""

    def __init__(self, message: str, status: int):
        super().__init__(message)
        self.status = status


class Simulation:
    """Discs of ``state`` with the contact law and time step of ``settings``
    (``params.engine.EngineSettings``; the time step ``dt`` s when given, else the ramps').

    Attributes: ``state`` (current, re-sorted at neighbour rebuilds), ``dt`` (s), ``time``
    (s simulated), ``n_steps`` (time steps, or force evaluations of the minimiser, taken),
    ``neighbours`` (the :class:`NeighbourList`), ``n_restarts`` (restarts of stalled
    minimisations, :meth:`minimise`), and the kernels' groups (see the module docstring).
    """

    def __init__(self, state: State, settings: EngineSettings, dt: float | None = None):
        self.state = state
        self.settings = settings
        contact = settings.contact
        self.k = contact.k
        self.law = (self.k, contact.gamma_p)
        self.elastic = (self.k, None)
        self.motion = (float(settings.steps.ramp if dt is None else dt), contact.gamma_b,
                       0.25 * float(state.r.min()))
        self.box = np.zeros(kernel.BOX_SLOTS)
        self.box[kernel.LX] = state.Lx
        self.box[kernel.LY] = state.Ly
        self.fx = np.zeros(state.n)
        self.fy = np.zeros(state.n)
        self.neighbours = NeighbourList(contact.skin, float(state.r.max()))
        self.time = 0.0
        self.n_steps = 0
        self.n_restarts = 0
        self._rebuild()
        self.evaluate_forces()

    @property
    def dt(self) -> float:
        """Time step, s (the first entry of ``motion``)."""
        return self.motion[0]

    @dt.setter
    def dt(self, dt: float) -> None:
        _, gamma_b, max_step = self.motion
        self.motion = (float(dt), gamma_b, max_step)

    # --- internals ------------------------------------------------------------------------

    def _sync_box(self) -> None:
        self.state.Lx = float(self.box[kernel.LX])
        self.state.Ly = float(self.box[kernel.LY])

    def _rebuild(self) -> None:
        self._sync_box()
        self.neighbours.rebuild(self.state)
        self.discs = self.state.discs(self.fx, self.fy)

    def evaluate_forces(self) -> None:
        """Recompute forces and stress (eq. 22) of the current positions and velocities."""
        kernel.evaluate_forces(self.discs, self.box, self.neighbours.pairs, self.law)

    def _advance(self, n_steps: int, control: tuple) -> None:
        done_total = 0
        resume = False
        while done_total < n_steps:
            nl = self.neighbours
            done, status = kernel.advance(self.discs, self.box, nl.pairs, nl.reference, self.law,
                                          self.motion, control, done_total, n_steps - done_total,
                                          resume)
            done_total += done
            if status == kernel.REBUILD:
                # the interrupted step has drifted; its forces and second kick follow the
                # rebuild (the re-sort permutes velocities with positions; forces are redone)
                self._rebuild()
                resume = True
            elif status != kernel.DONE:
                self.n_steps += done_total
                self.time += done_total * self.dt
                self._sync_box()
                raise SimulationError(
                    f"unstable simulation at t = {self.time:.6g} s (step {self.n_steps}): "
                    f"{kernel.STATUS_CAUSE[status]}; dt = {self.dt:.3g} s "
                    f"(dt_fraction = {self.settings.steps.fraction}) is too large or the loading too violent"
                )
            else:
                resume = False
        self.n_steps += n_steps
        self.time += n_steps * self.dt
        self._sync_box()

    # --- public -----------------------------------------------------------------------------

    def follow_path(self, Lx_path: np.ndarray, Ly_path: np.ndarray) -> None:
        """Take ``len(Lx_path) - 1`` steps with the box at ``Lx_path[n], Ly_path[n]`` after step n.

        ``Lx_path[0], Ly_path[0]`` must be the current box.
        """
        self.follow_mixed_path(Lx_path, Ly_path, 1.0, 0.0, (0.0, 0.0))

    def follow_mixed_path(self, Lx_path: np.ndarray | None, Ly_path: np.ndarray | None,
                          wall_mass: float, gamma_w: float, targets: tuple[float, float]) -> None:
        """Steps with each axis either on its prescribed path (as :meth:`follow_path`) or,
        where the path is None, driven by its wall of eqs. 7-8 (mass kg, damping N s/m) toward
        its entry of ``targets`` = (sigma_xx, sigma_yy), N/m. The number of steps is the
        given path's length minus one; one path at least must be given."""
        paths = []
        for path, slot in ((Lx_path, kernel.LX), (Ly_path, kernel.LY)):
            if path is not None:
                path = np.ascontiguousarray(path, dtype=np.float64)
                if not np.isclose(path[0], self.box[slot], rtol=1e-12):
                    raise ValueError("a box path must start at the current box")
            paths.append(path)
        given = [path for path in paths if path is not None]
        if not given:
            raise ValueError("a mixed path needs a prescribed path on one axis at least")
        self._advance(len(given[0]) - 1, kernel.box_control(*paths, wall_mass, gamma_w, *targets))

    def run_walls(self, n_steps: int, wall_mass: float, gamma_w: float, p0: float) -> None:
        """Take ``n_steps`` steps with the stress-controlled walls of eqs. 7-8 on both axes."""
        self._advance(n_steps, kernel.box_control(None, None, wall_mass, gamma_w, p0, p0))

    def stop_walls(self) -> None:
        """Bring the box to rest (wall velocities zero)."""
        self.box[kernel.VLX] = 0.0
        self.box[kernel.VLY] = 0.0

    @property
    def stress(self) -> tuple[float, float, float]:
        """(sigma_xx, sigma_yy, sigma_xy) of the last force evaluation, N/m (eq. 22)."""
        return (float(self.box[kernel.SXX]), float(self.box[kernel.SYY]),
                float(self.box[kernel.SXY]))

    @property
    def kinetic_energy(self) -> float:
        """Kinetic energy of the peculiar velocities, J."""
        s = self.state
        return float(0.5 * np.sum((s.vx**2 + s.vy**2) / s.inv_mass))

    def deform_affinely(self, Lx: float, Ly: float) -> None:
        """Map the box to ``Lx, Ly`` (m) and the positions with it, x -> x Lx/Lx_old, at rest.

        Velocities are set to zero and the conservative forces of the new positions are
        evaluated (the state of an athermal quasi-static increment before its minimisation).
        """
        reference = self.neighbours.reference
        _, _, Lx_ref, Ly_ref, _, _ = reference
        scale_x, scale_y = Lx / self.box[kernel.LX], Ly / self.box[kernel.LY]
        disp_sq, _ = kernel._drift(self.discs, 0.0, scale_x, scale_y, reference, Lx / Lx_ref, Ly / Ly_ref)
        self.box[kernel.LX], self.box[kernel.LY] = Lx, Ly
        self._sync_box()
        self._come_to_rest()
        if needs_rebuild(disp_sq, Lx, Ly, reference):
            self._rebuild()
        self._evaluate_elastic_forces()

    def _come_to_rest(self) -> None:
        self.state.vx[:] = 0.0
        self.state.vy[:] = 0.0
        self.box[kernel.VLX] = 0.0
        self.box[kernel.VLY] = 0.0

    def _evaluate_elastic_forces(self) -> None:
        kernel.evaluate_forces(self.discs, self.box, self.neighbours.pairs, self.elastic)

    def force_balance(self) -> tuple[float, float]:
        """(largest net force on a non-rattler disc, mean contact force), N, of the forces of
        the last evaluation."""
        return force_balance(self.discs, self.neighbours.pairs, float(self.box[kernel.LX]),
                             float(self.box[kernel.LY]), self.k)

    def minimise(self, force_tol: float, max_iterations: int, dt_max: float, where: str) -> tuple[int, int, float]:
        """Move the discs to the nearest minimum of the elastic energy at the current box (FIRE).

        Converged when the largest net force on any disc (a fortiori on any non-rattler) is
        below ``force_tol`` times the mean contact force or the force resolution of the
        positions' rounding (``minimise.force_resolution``), whichever is larger, or, for a
        state that unjams (mean contact force below ``UNJAMMED_FORCE`` p0 d_mean), at once.
        ``dt_max`` is FIRE's largest step (s); it starts at dt_max/10, with the alpha0 and
        delay of the settings' quasi-static minimiser. A stalled iteration
        (``minimise.STALLED``, or ``STUCK``) restarts from its current positions at rest with
        dt_max halved, at most ``minimise.MAX_RESTARTS`` times. The discs end at rest. Returns
        (iterations, force evaluations, residual = largest net force on a non-rattler / mean
        contact force); ``n_restarts`` counts the restarts of all minimisations. Raises
        :class:`MinimisationError` naming ``where`` (the increment) when it does not converge
        within ``max_iterations`` iterations, stalls after its restarts or becomes unstable.
        """
        self._come_to_rest()
        self._evaluate_elastic_forces()
        tuning = self.settings.quasistatic.minimiser
        progress = fire.fire_state(0.1 * dt_max, tuning.alpha0)
        progress[fire.EVALUATIONS] = 1
        discs = self.settings.discs
        inv_mass = 1.0 / discs.smallest_mass
        max_move = 0.1 * discs.r_min
        floor = self.unjammed_force
        restarts = 0
        while True:
            _, mean_force = self.force_balance()
            if mean_force < floor:  # unjammed: no load to balance
                residual = 0.0
                break
            nl = self.neighbours
            step_max = dt_max / 2**restarts
            settings = (inv_mass, 0.1 * step_max, step_max,
                        self._stopping_force(force_tol, mean_force), max_iterations, max_move,
                        tuning.alpha0, tuning.delay)
            status = fire.fire_iterate(self.discs, self.box, nl.pairs, nl.reference, self.elastic,
                                       settings, progress)
            if status == fire.REBUILD:
                self._rebuild()
                self._evaluate_elastic_forces()
                progress[fire.EVALUATIONS] += 1
                continue
            if status == fire.CONVERGED:
                largest, mean_force = self.force_balance()
                if mean_force >= floor and largest < self._stopping_force(force_tol, mean_force):
                    residual = largest / mean_force
                    break
                continue  # the mean contact force fell during the minimisation: go on
            if status in (fire.STALLED, fire.STUCK) and restarts < fire.MAX_RESTARTS:
                restarts += 1
                self.n_restarts += 1
                self._come_to_rest()
                progress = fire.fire_state(0.1 * dt_max / 2**restarts, tuning.alpha0, progress)
                continue
            largest, mean_force = self.force_balance()
            cause = {
                fire.NOT_CONVERGED: f"no convergence within quasistatic.max_iterations = {max_iterations}",
                fire.STUCK: f"{fire.MAX_NONPOSITIVE} successive uphill FIRE steps, after "
                            f"{fire.MAX_RESTARTS} restarts down to dt_max/{2**fire.MAX_RESTARTS}",
                fire.STALLED: f"the largest net force did not halve within {fire.STALL_WINDOW} "
                              f"iterations, after {fire.MAX_RESTARTS} restarts down to "
                              f"dt_max/{2**fire.MAX_RESTARTS}",
            }.get(status, kernel.STATUS_CAUSE.get(status, f"status {status}"))
            self.n_steps += int(progress[fire.EVALUATIONS])
            raise MinimisationError(
                f"energy minimisation failed at {where}: {cause}; residual force "
                f"{largest / max(mean_force, 1e-300):.3g} of the mean contact force "
                f"(quasistatic.force_tol = {force_tol:g}); try a smaller quasistatic.strain_step "
                "or quasistatic.dt_max", status)
        self._come_to_rest()
        iterations, evaluations = int(progress[fire.ITERATIONS]), int(progress[fire.EVALUATIONS])
        self.n_steps += evaluations
        return iterations, evaluations, residual

    @property
    def unjammed_force(self) -> float:
        """The mean contact force (N) below which a state is unjammed: ``UNJAMMED_FORCE`` p0
        d_mean."""
        return UNJAMMED_FORCE * self.settings.preparation.p0 * self.settings.discs.mean_diameter

    def _stopping_force(self, force_tol: float, mean_force: float) -> float:
        """The net force (N) below which a minimisation at this box has converged."""
        return max(force_tol * mean_force,
                   fire.force_resolution(self.k, float(self.box[kernel.LX]), float(self.box[kernel.LY])))

    def measure(self) -> dict[str, float]:
        """All measured quantities of the current state (see ``measure.VARIABLES``)."""
        Lx, Ly = float(self.box[kernel.LX]), float(self.box[kernel.LY])
        raw = raw_sums(self.discs, self.neighbours.pairs, Lx, Ly, self.k)
        return derived(raw, Lx, Ly, self.state.n)
