"""Start-up of the numba kernels: cached kernels load without numba's compiler registries.

Loading a kernel from numba's on-disk cache (``numba.core.caching.Cache.load_overload``)
first refreshes the whole CPU target: it imports and installs every typing and lowering
registry, a noticeable part of a process's start-up (docs/performance.md), although a cached kernel is machine code that needs
only numba's runtime (NRT). :func:`initialise_target` makes the cache load initialise just
that runtime; compiling a function (a cache miss, a new kernel) refreshes the target in
numba's compiler pipeline as before (``numba.core.compiler.CompilerBase``), so nothing is
lost but the refresh's time. The method is replaced only where numba's reads as the one the
replacement was written against (the refresh, then the I/O guard around ``_load_overload``,
as in numba 0.68): a numba whose cache loader reads otherwise keeps its own, and its cached
kernels load with the full refresh, as slowly as before and as correctly.

One of the registries, ``numba.np.arraymath``, also checks for a BLAS by importing
``scipy.linalg`` (as long again), for no kernel of the engine: none calls ``np.dot`` or
``np.linalg``. Cached kernels that use numpy's array functions import that module when
they load, so :func:`initialise_target` imports it once with ``scipy.linalg`` unimportable:
numba notes "no BLAS" (``np.dot`` of 1-D arrays in kernels compiled later in the process
would take numba's plain loop; ``np.linalg`` functions still import scipy when compiled).
``scipy.linalg`` is importable again afterwards. In a process that has already imported it,
only the cache load changes.
"""

from __future__ import annotations

import importlib
import sys

from numba.core.caching import Cache
from numba.core.runtime import rtsys

BLOCKED = "scipy.linalg"
BLAS_CHECK = "numba.np.arraymath"
# the names numba's Cache.load_overload(self, sig, target_context) uses, in order
KNOWN_LOAD_OVERLOAD_NAMES = ("refresh", "_guard_against_spurious_io_errors", "_load_overload")


def is_known_load_overload(method: object) -> bool:
    """True when ``method`` reads as the ``Cache.load_overload`` that
    :func:`_load_overload_with_runtime_only` replaces: three arguments, and no names used
    but the target's refresh, the I/O guard and ``_load_overload`` (and numba's runtime has
    the ``initialize`` the replacement calls)."""
    code = getattr(method, "__code__", None)
    return (code is not None and code.co_argcount == 3
            and code.co_names == KNOWN_LOAD_OVERLOAD_NAMES and hasattr(rtsys, "initialize"))


def _load_overload_with_runtime_only(self: Cache, sig, target_context):
    """``Cache.load_overload`` without the target's full refresh: only the runtime it needs."""
    rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)


def initialise_target() -> None:
    """Cached kernels load with numba's runtime only (where numba's cache loader is the known
    one); the BLAS check runs without scipy.linalg (idempotent)."""
    if is_known_load_overload(Cache.load_overload):
        Cache.load_overload = _load_overload_with_runtime_only
    if BLAS_CHECK in sys.modules or BLOCKED in sys.modules:
        return
    sys.modules[BLOCKED] = None  # type: ignore[assignment]  # makes `import scipy.linalg` fail
    try:
        importlib.import_module(BLAS_CHECK)
    finally:
        if sys.modules.get(BLOCKED, 0) is None:
            del sys.modules[BLOCKED]
