"""Numba compilation flags shared by every kernel of the package.

`fastmath` is an explicit flag set without ``nnan``/``ninf`` (so NaN stays detectable)
and without ``reassoc`` (so sums keep their order and results stay bitwise identical
for any thread count). Kernels are cached on disk (``cache=True``): set
``NUMBA_CACHE_DIR`` to a writable folder when the package directory is read-only.
"""
from numba import njit

FASTMATH = {"nsz", "arcp", "contract", "afn"}


def kernel(fn=None, *, parallel=False):
    """Decorate a numba kernel with the package's flags (cached, explicit fastmath)."""
    def wrap(f):
        return njit(cache=True, fastmath=FASTMATH, parallel=parallel, error_model="numpy")(f)
    return wrap(fn) if fn is not None else wrap


def formula(fn):
    """Decorate a small pure physics formula (inlined into the pair loops)."""
    return njit(cache=True, fastmath=FASTMATH, inline="always", error_model="numpy")(fn)
