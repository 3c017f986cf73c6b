"""biaxial: 2D frictionless DEM in a periodic biaxial box, ensembles, and the Magnanimo-Luding model."""

__version__ = "0.1.0"
