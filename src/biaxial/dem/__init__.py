"""The discrete element engine: frictionless discs in a periodic, deformable box.

Kernels are plain numba functions over arrays (``forces``, ``integrator``, ``minimise``,
``measure``, ``neighbours``); ``state`` holds the discs, ``box`` the strain paths, ``scales`` the
physical scales (mass, contact time, time step), ``simulation`` the ``Simulation`` object that
drives the kernels outside the hot loop, ``protocols`` the preparation and the loading protocols,
``collision`` the two-disc collision against its analytic solution, ``bench`` the timings. The
engine imports nothing of the package above it but the base modules ``biaxial.errors`` and
``biaxial.files``. It takes numbers, arrays and the typed settings of
``biaxial.params.engine`` (named in its type hints only), never the flat parameter mapping.
"""
