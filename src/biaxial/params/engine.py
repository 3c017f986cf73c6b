"""What the engine (``biaxial.dem``) needs of a parameter set, as typed settings.

The engine takes numbers, arrays and these frozen groups, never the flat parameter mapping:
:meth:`EngineSettings.from_parameters` is the one place that reads the dotted keys for it,
each once, and derives the time steps (eq. 6), the smallest disc's mass and the mean
diameter with the formulas of :mod:`biaxial.vocabulary.scales`. A run's strain path is built
by :func:`strain_path` (the presets of :mod:`biaxial.vocabulary.strain_paths`). SI units.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

from biaxial.errors import ParameterError
from biaxial.vocabulary import scales
from biaxial.vocabulary.protocols import RUN_PROTOCOLS
from biaxial.vocabulary.strain_paths import StrainPath, preset_path


@dataclass(frozen=True)
class Discs:
    """The discs: ``n_particles``, radii uniform in [``r_min``, ``r_max``] (m), areal
    ``density`` (kg/m^2); ``smallest_mass`` (kg, of a disc of r_min) and ``mean_diameter``
    (m, r_min + r_max) derived from them."""

    n_particles: int
    r_min: float
    r_max: float
    density: float
    smallest_mass: float
    mean_diameter: float


@dataclass(frozen=True)
class ContactLaw:
    """The linear spring-dashpot of eq. 5 and the damping of eq. 2: stiffness ``k`` (N/m),
    contact damping ``gamma_p`` and background damping ``gamma_b`` (N s/m); and the Verlet
    list's ``skin`` (m, verlet_skin r_min)."""

    k: float
    gamma_p: float
    gamma_b: float
    skin: float


@dataclass(frozen=True)
class TimeSteps:
    """The time steps, s: ``ramp`` (dt_fraction t_c, eq. 6: the largest step of a dynamic
    ramp) and ``preparation`` (prepare.dt_fraction t_c, the wall preparation's);
    ``fraction`` is dt_fraction itself (named in the engine's error messages)."""

    ramp: float
    preparation: float
    fraction: float


@dataclass(frozen=True)
class PreparationSettings:
    """The preparation at ``p0`` (N/m, Sec. 2.5) by ``method`` (``walls``: eqs. 7-8 with
    walls of ``wall_mass`` kg and damping ``gamma_w`` N s/m; ``minimise``: energy
    minimisations with box updates), from random discs at ``packing_fraction``. It stops at
    |p - p0|/p0 < ``pressure_tol``, |tau|/p < ``shear_tol`` and (walls) a kinetic energy
    per particle < ``kinetic_tol`` p0 r_mean^2, checked every ``check_interval`` s; the walls
    fail after ``max_time`` s."""

    method: str
    p0: float
    packing_fraction: float
    pressure_tol: float
    shear_tol: float
    kinetic_tol: float
    check_interval: float
    max_time: float
    wall_mass: float
    gamma_w: float


@dataclass(frozen=True)
class MinimiserSettings:
    """What a minimisation (``dem.simulation.Simulation.minimise``) stops at and may take:
    ``force_tol``, the largest net force over the mean contact force at convergence;
    ``max_iterations``; ``dt_max``, FIRE's largest step (s, quasistatic.dt_max t_c); FIRE's
    ``alpha0`` and ``delay`` (quasistatic.fire_alpha0, quasistatic.fire_delay)."""

    force_tol: float
    max_iterations: int
    dt_max: float
    alpha0: float
    delay: int


@dataclass(frozen=True)
class QuasistaticSettings:
    """The quasi-static method: affine increments of at most ``strain_step`` of the driving
    strain, each minimised by ``minimiser`` (to its force_tol where the increment ends at a
    sample, to ``between_samples_factor`` times that between two samples)."""

    strain_step: float
    between_samples_factor: float
    minimiser: MinimiserSettings


@dataclass(frozen=True)
class StressHold:
    """An axis that holds a stress: in a dynamic path its wall of eqs. 7-8 (``wall_mass`` kg,
    ``gamma_w`` N s/m); quasi-statically, box updates until |sigma - target|/target <
    ``tolerance`` (prepare.pressure_tol)."""

    wall_mass: float
    gamma_w: float
    tolerance: float


@dataclass(frozen=True)
class LoadingSettings:
    """How a protocol loads the packing: ``method`` (``dynamic`` or ``quasistatic``) and the
    ``n_samples`` of a one-segment path (both ends included)."""

    method: str
    n_samples: int


@dataclass(frozen=True)
class EngineSettings:
    """Everything the engine takes of one parameter set, by what it holds."""

    discs: Discs
    contact: ContactLaw
    steps: TimeSteps
    preparation: PreparationSettings
    quasistatic: QuasistaticSettings
    hold: StressHold
    loading: LoadingSettings

    @classmethod
    def from_parameters(cls, p: Mapping[str, Any]) -> EngineSettings:
        """The settings of the validated parameter set ``p`` (``params.validate``)."""
        r_min, density = p["r_min"], p["density"]
        pressure_tol = p["prepare.pressure_tol"]
        return cls(
            discs=Discs(n_particles=p["n_particles"], r_min=r_min, r_max=p["r_max"],
                        density=density, smallest_mass=scales.mass(r_min, density),
                        mean_diameter=scales.mean_diameter(p)),
            contact=ContactLaw(k=float(p["k"]), gamma_p=float(p["gamma_p"]),
                               gamma_b=float(p["gamma_b"]), skin=float(p["verlet_skin"] * r_min)),
            steps=TimeSteps(ramp=scales.time_step(p), preparation=scales.time_step(p, "prepare.dt_fraction"),
                            fraction=p["dt_fraction"]),
            preparation=PreparationSettings(
                method=p["prepare.method"], p0=p["p0"], packing_fraction=p["prepare.packing_fraction"],
                pressure_tol=pressure_tol, shear_tol=p["prepare.shear_tol"],
                kinetic_tol=p["prepare.kinetic_tol"], check_interval=p["prepare.check_interval"],
                max_time=p["prepare.max_time"], wall_mass=p["wall_mass"], gamma_w=p["gamma_w"]),
            quasistatic=QuasistaticSettings(
                strain_step=p["quasistatic.strain_step"],
                between_samples_factor=p["quasistatic.between_samples_factor"],
                minimiser=MinimiserSettings(p["quasistatic.force_tol"], p["quasistatic.max_iterations"],
                                            scales.time_step(p, "quasistatic.dt_max"),
                                            p["quasistatic.fire_alpha0"], p["quasistatic.fire_delay"])),
            hold=StressHold(wall_mass=p["hold.wall_mass"], gamma_w=p["hold.gamma_w"], tolerance=pressure_tol),
            loading=LoadingSettings(method=p["loading"], n_samples=p["n_samples"]),
        )

    def inertial_number(self, strain_rate: float) -> float:
        """I = rate d_mean sqrt(density/p0) of a strain rate (1/s), dimensionless
        (``vocabulary.scales.inertial_number``)."""
        discs = self.discs
        return scales.inertial_number(strain_rate, {"r_min": discs.r_min, "r_max": discs.r_max,
                                                    "density": discs.density, "p0": self.preparation.p0})


def strain_path(protocol: str, p: Mapping[str, Any]) -> StrainPath:
    """The strain path of the ``biaxial run`` protocol ``protocol`` at the validated
    parameters ``p`` (``vocabulary.strain_paths.preset_path``); ParameterError (one line)
    for an unknown protocol or a path no simulation can follow."""
    if protocol not in RUN_PROTOCOLS:
        raise ParameterError(f"unknown protocol {protocol!r} (choose from {', '.join(RUN_PROTOCOLS)})")
    try:
        return preset_path(protocol, p)
    except ValueError as exc:
        raise ParameterError(str(exc)) from None
