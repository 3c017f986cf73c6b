"""biaxial: 2D frictionless DEM in a periodic biaxial box, ensembles, and the Magnanimo-Luding model.

The package is built in layers: :data:`LAYERS` lists its top-level modules and packages from
the bottom up, and each imports (at module level or inside a function) only from those
before it in the list and from this root module; no circles. The workflow sits on top.
"""

__version__ = "0.1.0"

LAYERS = ("errors", "vocabulary", "files", "failures", "params", "dem", "ensemble", "model",
          "fit", "report", "accuracy", "db", "commands", "cli")
