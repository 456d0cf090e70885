"""Numba compilation flags shared by every kernel of the package.

`fastmath` is an explicit flag set without ``nnan``/``ninf`` (so NaN stays detectable)
and without ``reassoc`` (so sums keep their order and results stay bitwise identical
for any thread count). Kernels are cached on disk (``cache=True``) in a folder named
by a digest of the package's sources, under ``NUMBA_CACHE_DIR`` where it is set, else
under ``sph/__pycache__``: numba keys a cached kernel by its own file's time stamp only,
not by the formulas it inlines from other modules, so after a change to, say,
`sph.shifting` alone the kernels of `sph.integrate` would run stale from the cache
(seen 2026-12-18: a changed shift formula gave bitwise the old run). Set
``NUMBA_CACHE_DIR`` to a writable folder when the package directory is read-only; each
code version leaves its own folder there.
"""
import hashlib
import os
from pathlib import Path

import numba
from numba import njit

PACKAGE = Path(__file__).resolve().parent


def source_digest(package: Path = PACKAGE) -> str:
    """A digest of every ``.py`` file under ``package`` (names and contents)."""
    h = hashlib.sha256()
    for p in sorted(package.rglob("*.py")):
        if "__pycache__" in p.parts:
            continue
        h.update(p.relative_to(package).as_posix().encode())
        h.update(b"\0")
        h.update(p.read_bytes())
    return h.hexdigest()[:16]


def cache_dir() -> str:
    """The folder the kernels are cached in (module docstring)."""
    base = os.environ.get("NUMBA_CACHE_DIR") or str(PACKAGE / "__pycache__")
    return os.path.join(base, f"sph-{source_digest()}")


numba.config.CACHE_DIR = cache_dir()

FASTMATH = {"nsz", "arcp", "contract", "afn"}


def kernel(fn=None, *, parallel=False):
    """Decorate a numba kernel with the package's flags (cached, explicit fastmath)."""
    def wrap(f):
        return njit(cache=True, fastmath=FASTMATH, parallel=parallel, error_model="numpy")(f)
    return wrap(fn) if fn is not None else wrap


def formula(fn):
    """Decorate a small pure physics formula (inlined into the pair loops)."""
    return njit(cache=True, fastmath=FASTMATH, inline="always", error_model="numpy")(fn)
