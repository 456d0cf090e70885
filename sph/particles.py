"""Structure-of-arrays particle state and the per-phase material table.

Every per-particle quantity is one contiguous numpy array (float64 for physics,
int32 for codes), indexed by the particle's *slot*. Slots are re-sorted by cell for
memory locality (`sph.neighbours`); the stable identity of a particle is ``pid``.
Wall particles are fixed: they carry a prescribed velocity (a moving plate), an
inward unit normal ``(wnx, wnz)`` and their depth ``wd`` behind the wall surface,
which the wall condition uses (`sph.walls`). Particles that leave through an outflow
are given ``kind = KIND_OUT``: they keep their slot and id and take no further part.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
from numba import prange

from ._jit import kernel

KIND_FLUID = 0
KIND_WALL = 1
KIND_OUT = 2
KIND_NAMES = {KIND_FLUID: "fluid", KIND_WALL: "wall", KIND_OUT: "out"}


@dataclass(frozen=True)
class Phase:
    """One material: density [kg m-3], yield stress [Pa], consistency [Pa s^n],
    flow index [-] and viscosity cap [Pa s] of the regularised HB law."""

    name: str
    rho0: float
    tau_y: float
    k: float
    n: float
    mu_reg: float

    def as_dict(self) -> dict:
        return asdict(self)


class PhaseTable:
    """The phases as parallel float64 arrays, the form the kernels take."""

    def __init__(self, phases: list[Phase]):
        if not phases:
            raise ValueError("at least one phase is required")
        self.phases = list(phases)
        self.names = [p.name for p in phases]
        self.rho0 = np.array([p.rho0 for p in phases], dtype=np.float64)
        self.tau_y = np.array([p.tau_y for p in phases], dtype=np.float64)
        self.k = np.array([p.k for p in phases], dtype=np.float64)
        self.n = np.array([p.n for p in phases], dtype=np.float64)
        self.mu_reg = np.array([p.mu_reg for p in phases], dtype=np.float64)

    def __len__(self) -> int:
        return len(self.phases)


# Arrays that persist from step to step and so follow a particle when slots are
# re-sorted. Work arrays recomputed at every force evaluation are not listed. ``binv``
# (the lattice factor of the gradient pass) and ``muw`` (the wall ghosts' viscosity)
# persist because dual time stepping keeps them over an advection step, across list
# rebuilds and checkpoints (`sph.integrate`).
PERSISTENT_FLOAT = ("x", "z", "u", "w", "rho", "p", "mass", "wnx", "wnz", "wd",
                    "txx", "txz", "tzz", "gdot", "mu", "ax", "az", "drho",
                    "x0", "z0", "u0", "w0", "rho_n", "avx", "avz", "binv", "muw")
PERSISTENT_INT = ("kind", "phase", "pid")
# persistent arrays that state files written before they existed lack, and the value
# they take when such a file is read (`sph.io.read_state`)
PERSISTENT_DEFAULTS = {"binv": 1.0, "muw": 0.0}
# Arrays that live within one advection step of dual time stepping (`sph.integrate`):
# permuted with the persistent ones when slots are re-sorted mid-step, never saved (a
# checkpoint falls between advection steps, which reset them).
STEP_FLOAT = ("u_step", "w_step", "u_damp", "w_damp")
WORK_FLOAT = ("drho_shift", "drho_spread", "vol", "mut", "u_tmp", "w_tmp", "qxx", "qxz",
              "qzx", "qzz", "cx", "cz", "gcx", "gcz", "gtx", "gtz", "divr", "wall_s", "xref",
              "zref", "sx", "sz", "grx", "grz")


class Particles:
    """Particle state. Build with `Particles.from_arrays`; see module docstring."""

    def __init__(self, n: int):
        self.n = int(n)
        for name in PERSISTENT_FLOAT + STEP_FLOAT + WORK_FLOAT:
            setattr(self, name, np.zeros(self.n, dtype=np.float64))
        for name in PERSISTENT_INT:
            setattr(self, name, np.zeros(self.n, dtype=np.int32))
        self._scratch_f = np.zeros(self.n, dtype=np.float64)
        self._scratch_i = np.zeros(self.n, dtype=np.int32)

    @classmethod
    def from_arrays(cls, **arrays) -> Particles:
        """Create from keyword arrays (``x, z, kind`` required; others default to 0)."""
        n = len(arrays["x"])
        pa = cls(n)
        for name, value in arrays.items():
            if name not in PERSISTENT_FLOAT + PERSISTENT_INT:
                raise KeyError(f"unknown particle array {name!r}")
            getattr(pa, name)[:] = value
        if "pid" not in arrays:
            pa.pid[:] = np.arange(n, dtype=np.int32)
        return pa

    @property
    def n_fluid(self) -> int:
        return int(np.count_nonzero(self.kind == KIND_FLUID))

    @property
    def n_wall(self) -> int:
        return int(np.count_nonzero(self.kind == KIND_WALL))

    def permute(self, perm: np.ndarray) -> None:
        """Reorder every persistent array (and the advection step's) so that new slot ``s``
        holds old slot ``perm[s]``."""
        for name in PERSISTENT_FLOAT + STEP_FLOAT:
            arr = getattr(self, name)
            gather(arr, perm, self._scratch_f)
            setattr(self, name, self._scratch_f)
            self._scratch_f = arr
        for name in PERSISTENT_INT:
            arr = getattr(self, name)
            gather(arr, perm, self._scratch_i)
            setattr(self, name, self._scratch_i)
            self._scratch_i = arr

    def by_pid(self, name: str) -> np.ndarray:
        """Array ``name`` in particle-id order (a new array)."""
        out = np.empty_like(getattr(self, name))
        out[self.pid] = getattr(self, name)
        return out

    def copy(self) -> Particles:
        """A deep copy of the persistent state (for last-good-state keeping)."""
        pa = Particles(self.n)
        for name in PERSISTENT_FLOAT + PERSISTENT_INT:
            getattr(pa, name)[:] = getattr(self, name)
        return pa

    def nbytes(self) -> int:
        return sum(a.nbytes for a in vars(self).values() if isinstance(a, np.ndarray))


@kernel(parallel=True)
def gather(src, perm, dst):
    """``dst[s] = src[perm[s]]`` in parallel (float or integer arrays)."""
    for s in prange(perm.shape[0]):
        dst[s] = src[perm[s]]
