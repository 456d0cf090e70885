"""Cell-linked neighbour search with particles re-sorted by cell.

The domain is covered by square-ish cells at least ``2h + skin`` wide. Cell keys run
with the short (vertical) axis fastest, so neighbouring columns of a long flume sit
close in memory. A stable serial counting sort orders the slots by key (deterministic;
the parallel parts only ever write row ``i``), then each particle gathers its
neighbours from the 3 x 3 surrounding cells into a fixed-width row of ``nbr``.

The list holds every pair within ``2h + skin`` (a Verlet skin) and is reused until some
particle has moved more than ``skin / 2`` since the build, which is safe: a pair that
was further apart than ``2h + skin`` cannot have come within ``2h``. Fluid rows list
fluid and wall neighbours; wall rows list fluid neighbours only (walls need nothing from
each other). Periodicity along ``x`` uses the minimum image convention, which needs
at least three cells across the period.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from numba import prange

from ._jit import formula, kernel
from .particles import KIND_FLUID, KIND_OUT, KIND_WALL


@dataclass(frozen=True)
class Grid:
    """Cell grid: origin, cell sizes, cell counts; periodic along x with period ``lx``."""

    x0: float
    z0: float
    csx: float
    csz: float
    ncx: int
    ncz: int
    periodic: bool
    lx: float

    @classmethod
    def covering(cls, xmin, xmax, zmin, zmax, radius, periodic=False) -> Grid:
        """Grid over the box with cells at least ``radius`` wide (one cell of margin)."""
        if periodic:
            lx = xmax - xmin
            ncx = int(math.floor(lx / radius))
            if ncx < 3:
                raise ValueError(
                    f"periodic length {lx:.4g} m is shorter than three neighbour cells "
                    f"({3 * radius:.4g} m); lengthen the domain or reduce h")
            csx = lx / ncx
            x0 = xmin
        else:
            lx = 0.0
            x0 = xmin - radius
            ncx = int(math.ceil((xmax - xmin) / radius)) + 2
            csx = radius
        z0 = zmin - radius
        ncz = int(math.ceil((zmax - zmin) / radius)) + 2
        return cls(x0, z0, csx, radius, ncx, ncz, periodic, lx)

    @property
    def ncells(self) -> int:
        return self.ncx * self.ncz


@formula
def min_image(dx, periodic, lx):
    """Minimum-image separation along a periodic axis."""
    if periodic:
        if dx > 0.5 * lx:
            return dx - lx
        if dx < -0.5 * lx:
            return dx + lx
    return dx


@kernel(parallel=True)
def cell_keys(x, z, kind, x0, z0, csx, csz, ncx, ncz, keys):
    """Cell key of every slot (``ncx*ncz`` for particles that have left)."""
    for i in prange(x.shape[0]):
        if kind[i] == KIND_OUT:
            keys[i] = ncx * ncz
            continue
        ix = int(math.floor((x[i] - x0) / csx))
        iz = int(math.floor((z[i] - z0) / csz))
        ix = min(max(ix, 0), ncx - 1)
        iz = min(max(iz, 0), ncz - 1)
        keys[i] = ix * ncz + iz


@kernel
def counting_sort(keys, pid, nkeys, counts, perm):
    """Counting sort by (key, particle id): ``perm`` lists slots by key and, within a
    key, by id; ``counts`` becomes cell starts. The order depends on the positions and
    ids only, not on the slots' previous order, so a run restarted from a saved state
    lists its particles exactly as the run that saved it does after a rebuild."""
    n = keys.shape[0]
    counts[:] = 0
    for i in range(n):
        counts[keys[i] + 1] += 1
    for c in range(nkeys):
        counts[c + 1] += counts[c]
    cursor = counts[:nkeys].copy()
    slot_of = np.empty(n, dtype=np.int64)
    for i in range(n):
        slot_of[pid[i]] = i
    for q in range(n):
        i = slot_of[q]
        k = keys[i]
        perm[cursor[k]] = i
        cursor[k] += 1


@kernel(parallel=True)
def build_list(x, z, kind, keys, cell_start, ncx, ncz, periodic, lx, radius, nbr, nn):
    """Fill row ``i`` of ``nbr`` with the slots within ``radius`` (sorted slots)."""
    r2max = radius * radius
    kmax = nbr.shape[1]
    n_active = cell_start[ncx * ncz]
    for i in prange(n_active):
        key = keys[i]
        ix = key // ncz
        iz = key - ix * ncz
        ki = kind[i]
        cnt = 0
        for dix in range(-1, 2):
            jx = ix + dix
            if periodic:
                if jx < 0:
                    jx += ncx
                elif jx >= ncx:
                    jx -= ncx
            elif jx < 0 or jx >= ncx:
                continue
            for diz in range(-1, 2):
                jz = iz + diz
                if jz < 0 or jz >= ncz:
                    continue
                c = jx * ncz + jz
                for j in range(cell_start[c], cell_start[c + 1]):
                    if j == i:
                        continue
                    if ki == KIND_WALL and kind[j] != KIND_FLUID:
                        continue
                    dx = min_image(x[i] - x[j], periodic, lx)
                    dz = z[i] - z[j]
                    if dx * dx + dz * dz < r2max:
                        if cnt < kmax:
                            nbr[i, cnt] = j
                        cnt += 1
        nn[i] = cnt
    for i in prange(n_active, x.shape[0]):
        nn[i] = 0


@kernel(parallel=True)
def max_displacement2(x, z, xref, zref, kind, periodic, lx):
    """Largest squared displacement of a fluid particle since the list was built."""
    m = 0.0
    for i in prange(x.shape[0]):
        if kind[i] == KIND_FLUID:
            dx = min_image(x[i] - xref[i], periodic, lx)
            dz = z[i] - zref[i]
            m = max(m, dx * dx + dz * dz)
    return m


class NeighbourList:
    """Owns the grid, the sort buffers and the fixed-width list; see module docstring."""

    def __init__(self, grid: Grid, n: int, radius: float, skin: float, width: int = 32):
        self.grid = grid
        self.radius = float(radius)       # 2h + skin
        self.skin = float(skin)
        self.keys = np.zeros(n, dtype=np.int32)
        self.perm = np.zeros(n, dtype=np.int32)
        self.cell_start = np.zeros(grid.ncells + 2, dtype=np.int32)
        self.nbr = np.zeros((n, width), dtype=np.int32)
        self.nn = np.zeros(n, dtype=np.int32)
        self.builds = 0
        self.n_active = 0

    def _keys(self, pa):
        g = self.grid
        cell_keys(pa.x, pa.z, pa.kind, g.x0, g.z0, g.csx, g.csz, g.ncx, g.ncz, self.keys)

    def rebuild(self, pa) -> None:
        """Re-sort ``pa`` by cell and rebuild the list from its current positions."""
        g = self.grid
        self._keys(pa)
        counting_sort(self.keys, pa.pid, g.ncells + 1, self.cell_start, self.perm)
        pa.permute(self.perm)
        self._keys(pa)          # keys now ascend with the slot
        self._fill(pa.x, pa.z, pa.kind)
        pa.xref[:] = pa.x
        pa.zref[:] = pa.z
        self.builds += 1

    def restore(self, pa) -> None:
        """Rebuild the list exactly as it was built at ``(xref, zref)`` (a resumed run).

        The slots must be in the order they had then (checkpoints keep it), so the sort
        is the identity and every row lists the same neighbours in the same order.
        """
        g = self.grid
        cell_keys(pa.xref, pa.zref, pa.kind, g.x0, g.z0, g.csx, g.csz, g.ncx, g.ncz, self.keys)
        counting_sort(self.keys, pa.pid, g.ncells + 1, self.cell_start, self.perm)
        if not np.array_equal(self.perm, np.arange(pa.n, dtype=self.perm.dtype)):
            raise ValueError("checkpoint slots are not in neighbour-list order")
        self._fill(pa.xref, pa.zref, pa.kind)

    def _fill(self, x, z, kind) -> None:
        """Fill the rows from positions ``x, z`` (slots sorted by ``keys``), widening
        the rows when a particle has more neighbours than fit."""
        g = self.grid
        while True:
            build_list(x, z, kind, self.keys, self.cell_start, g.ncx, g.ncz, g.periodic,
                       g.lx, self.radius, self.nbr, self.nn)
            need = int(self.nn.max()) if self.nn.size else 0
            if need <= self.nbr.shape[1]:
                break
            self.nbr = np.zeros((x.shape[0], int(need * 1.25) + 4), dtype=np.int32)
        self.n_active = int(self.cell_start[g.ncells])

    def needs_rebuild(self, pa) -> bool:
        g = self.grid
        d2 = max_displacement2(pa.x, pa.z, pa.xref, pa.zref, pa.kind, g.periodic, g.lx)
        return d2 > (0.5 * self.skin) ** 2

    def mean_neighbours(self, pa, h: float) -> float:
        """Mean number of fluid-row neighbours strictly within ``2h`` (for reports)."""
        return float(_mean_within(pa.x, pa.z, pa.kind, self.nbr, self.nn, 2.0 * h,
                                  self.grid.periodic, self.grid.lx))


@kernel
def _mean_within(x, z, kind, nbr, nn, r, periodic, lx):
    tot = 0
    cnt = 0
    for i in range(x.shape[0]):
        if kind[i] != KIND_FLUID:
            continue
        cnt += 1
        for k in range(nn[i]):
            j = nbr[i, k]
            dx = min_image(x[i] - x[j], periodic, lx)
            dz = z[i] - z[j]
            if dx * dx + dz * dz < r * r:
                tot += 1
    return tot / max(cnt, 1)
