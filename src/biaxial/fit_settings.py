"""Options of the fits (``biaxial fit``), in a module light enough for the command line."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class FitSettings:
    """Fit windows and bootstrap options (their meaning and defaults: ``biaxial.fit``).

    Fractions are of the final eps_v (``bulk_window``) or of max |gamma| (``plateau_*``,
    ``anisotropy_end``); ``shear_window`` is an absolute |gamma|.
    """

    bulk_window: tuple[float, float] = (0.0, 1.0)
    shear_window: float = 2e-3
    shear_slope_degree: int = 2
    plateau_fraction: float = 0.3
    plateau_end: float = 0.8
    anisotropy_end: float = 0.8
    plateau_tolerance: float = 0.1
    min_points: int = 5
    min_beta_gamma: float = 3.0
    n_bootstrap: int = 200
    bootstrap_seed: int = 20240611
