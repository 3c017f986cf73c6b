"""Start-up of the numba kernels: numba's CPU target initialised without importing scipy.linalg.

The first call of any numba function in a process, even one loaded from the on-disk cache,
initialises numba's CPU target: it loads every typing and lowering registry. One of them
(``numba.np.arraymath``) checks for a BLAS by importing ``scipy.linalg``, which costs about
0.25 s per process (a third of a whole ``biaxial run`` start-up), for no kernel of the engine:
none calls ``np.dot`` or ``np.linalg``. :func:`initialise_target` runs that initialisation
once with ``scipy.linalg`` unimportable, so numba notes "no BLAS" (``np.dot`` of 1-D arrays
in kernels compiled later in the process would take numba's plain loop; ``np.linalg``
functions still import scipy when compiled), then makes scipy.linalg importable again. In a
process that has already imported scipy.linalg it does nothing beyond the initialisation.
"""

from __future__ import annotations

import sys

from numba import njit

BLOCKED = "scipy.linalg"


@njit(cache=True)
def _first_kernel() -> int:  # pragma: no cover - compiled
    """The cheapest cached kernel: its first call initialises numba's CPU target."""
    return 0


def initialise_target() -> None:
    """Initialise numba's CPU target (idempotent) without importing scipy.linalg."""
    if BLOCKED in sys.modules:
        _first_kernel()
        return
    sys.modules[BLOCKED] = None  # type: ignore[assignment]  # makes `import scipy.linalg` fail
    try:
        _first_kernel()
    finally:
        if sys.modules.get(BLOCKED, 0) is None:
            del sys.modules[BLOCKED]
