"""The protocols by name, and the strain each drives (the coordinate of a run's samples):
plain names, importable without numpy (the command line's parsers list them)."""

PROTOCOLS = ("isotropic", "shear")  # the two fitted protocols, run by the workflow by default
DRIVING_STRAIN = {"isotropic": "eps_v", "shear": "gamma"}  # the strain each protocol ramps
# The pure shear's mirror image, y compressed and x extended (gamma from 0 to -shear.strain, by
# the shear.* parameters): a second shear of each packing, which the fit pools with the shear
# (``FitSettings.shear_directions``).
MIRRORED_SHEAR = "mirrored_shear"
RAMP_PROTOCOLS = (*PROTOCOLS, MIRRORED_SHEAR)  # one half-cosine ramp each, no segments
# Paths beyond the paper's two; the driving strain is the run's coordinate on ``sample``
# (non-monotonic for reversal and cyclic).
PATH_PROTOCOLS = ("reversal", "cyclic", "biaxial")
PATH_DRIVING_STRAIN = {"reversal": "gamma", "cyclic": "gamma", "biaxial": "eps_xx"}
# every protocol of ``biaxial run``: the presets and the user's own segments (custom.segments)
RUN_PROTOCOLS = (*RAMP_PROTOCOLS, *PATH_PROTOCOLS, "custom")
RUN_DRIVING_STRAIN = {**DRIVING_STRAIN, MIRRORED_SHEAR: "gamma", **PATH_DRIVING_STRAIN,
                      "custom": "gamma"}
