"""The engine's physical scales under the engine's names: defined in
:mod:`biaxial.vocabulary.scales`."""

from biaxial.vocabulary.scales import contact_time, inertial_number, mass, mean_diameter, time_step

__all__ = ["contact_time", "inertial_number", "mass", "mean_diameter", "time_step"]
