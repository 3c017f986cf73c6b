"""The strain paths and protocols the engine follows, under the engine's names: defined in
:mod:`biaxial.vocabulary.strain_paths` and :mod:`biaxial.vocabulary.protocols`."""

from biaxial.vocabulary.protocols import (
    DRIVING_STRAIN,
    MIRRORED_SHEAR,
    PATH_DRIVING_STRAIN,
    PATH_PROTOCOLS,
    PROTOCOLS,
    RAMP_PROTOCOLS,
    RUN_DRIVING_STRAIN,
    RUN_PROTOCOLS,
)
from biaxial.vocabulary.strain_paths import (
    AXES,
    HalfCosineRamp,
    Segment,
    StrainPath,
    check_segment,
    custom_path,
    preset_path,
    protocol_path,
    shear_segments,
)

__all__ = ["AXES", "DRIVING_STRAIN", "MIRRORED_SHEAR", "PATH_DRIVING_STRAIN", "PATH_PROTOCOLS",
           "PROTOCOLS", "RAMP_PROTOCOLS", "RUN_DRIVING_STRAIN", "RUN_PROTOCOLS",
           "HalfCosineRamp", "Segment", "StrainPath",
           "check_segment", "custom_path", "preset_path", "protocol_path", "shear_segments"]
