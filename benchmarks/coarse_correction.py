"""Iterations of the viscous solve under other preconditioners, on one real solve.

A research measurement (issue 16, README *Time stepping*), not part of the package: it
restarts the control segment of a preset from a dam-break state, takes a few advection
steps of dual time stepping, captures the next viscous solve, assembles its operator
``A = M + Dt K`` exactly (probing the matrix-free product with a colouring of the
fluid particles in which two particles of a colour are more than 8h apart, so every row
sees at most one probed column per colour) and counts the iterations of plain PCG to
the solver's residual bound under

* the solver's preconditioner (`sph.implicit.AMGPreconditioner`: the scalar Morris
  V-cycle plus its coarse correction in the aggregates' rigid motions), and the V-cycle
  alone;
* the V-cycle plus an additive coarse correction ``Z E^-1 Z^T r`` in the rigid motions
  (two translations and the rotation about the aggregate's centre) of its own
  first-level aggregates, ``E = Z^T A Z`` from the probed operator (and the translations
  alone, and a symmetric multiplicative cycle: V-cycle, coarse correction, V-cycle);
* with ``--full-multigrid``, pyamg's smoothed aggregation on the whole assembled
  two-ring operator (2x2 blocks), with translations or rigid motions as near-null space.

Usage (from the repository root, after a `medium` workflow dam break)::

    python benchmarks/coarse_correction.py results/medium/dambreak-*/state.nc \
        --preset medium --steps 6 [--full-multigrid]

Measured 2026-12-18 (medium control, 6 steps in, Dt 4.5 ms, 12 500 fluid particles),
before the solver took the coarse correction: the V-cycle alone 46 iterations, with the
rigid-motion coarse correction 19, translations only 27, multiplicative 9;
smoothed aggregation on the whole operator 28 (translations), 21 (rigid motions), 16
(smoothed prolongator), set-up 160-450 ms.
"""
from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

import numpy as np
import pyamg
import scipy.sparse as sp
from pyamg.aggregation.aggregate import standard_aggregation
from pyamg.strength import symmetric_strength_of_connection
from scipy.spatial import cKDTree

from sph import bench, implicit
from sph.implicit import ViscousSolver


def capture_solve(state: Path, preset: str, steps: int):
    """The stepper after ``steps`` advection steps and the arguments of its last solve."""
    _, cfg = bench._flume_configs(preset)
    st, _ = bench._downstream_stepper(cfg, state, "dual")
    cap = {}
    solve = ViscousSolver.solve

    def keep(self, st_, vu, vw, x0u, x0w, dt, change=math.inf):
        cap.update(vu=vu.copy(), vw=vw.copy(), x0u=x0u.copy(), x0w=x0w.copy(), dt=dt,
                   change=change)
        return solve(self, st_, vu, vw, x0u, x0w, dt, change)

    ViscousSolver.solve = keep
    try:
        for _ in range(steps):
            st.advance()
    finally:
        ViscousSolver.solve = solve
    return st, cap


def assemble(st, dt: float, fluid: np.ndarray) -> sp.csr_array:
    """``M + dt K`` over the fluid unknowns, interleaved (u_i, w_i), by probing."""
    ws, pa = st.viscous_workspace, st.pa
    nf = fluid.size
    X = np.c_[pa.x[fluid], pa.z[fluid]]
    h = st.h
    far = cKDTree(X).query_pairs(8.0 * h * 1.0001, output_type="ndarray")
    near = cKDTree(X).query_pairs(4.0 * h * 1.0001, output_type="ndarray")
    g8 = sp.coo_array((np.ones(len(far)), (far[:, 0], far[:, 1])), shape=(nf, nf))
    g8 = (g8 + g8.T).tocsr()
    color = -np.ones(nf, dtype=np.int64)
    for i in range(nf):                                  # greedy colouring
        used = set(color[g8.indices[g8.indptr[i]:g8.indptr[i + 1]]].tolist())
        c = 0
        while c in used:
            c += 1
        color[i] = c
    ncol = int(color.max()) + 1
    ws.pairs(st)
    Q = np.zeros((ncol, 2, 2, nf))
    pu, pw, qu, qw = (np.zeros(pa.n) for _ in range(4))
    for c in range(ncol):
        sel = fluid[color == c]
        for comp in range(2):
            pu[:] = 0.0
            pw[:] = 0.0
            (pu if comp == 0 else pw)[sel] = 1.0
            ws._product(st, pu, pw, qu, qw, dt)
            Q[c, comp, 0] = qu[fluid]
            Q[c, comp, 1] = qw[fluid]
    g4 = sp.coo_array((np.ones(len(near)), (near[:, 0], near[:, 1])), shape=(nf, nf))
    S = (g4 + g4.T + sp.eye(nf)).tocoo()
    rows, cols, vals = [], [], []
    for comp in range(2):
        for b in range(2):
            rows.append(2 * S.row + b)
            cols.append(2 * S.col + comp)
            vals.append(Q[color[S.col], comp, b, S.row])
    A = sp.csr_array((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                     shape=(2 * nf, 2 * nf))
    A.eliminate_zeros()
    A.sum_duplicates()
    A.sort_indices()
    print(f"assembled: {ncol} colours, {A.nnz / (2 * nf):.1f} nonzeros per row")
    return A


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("state", type=Path)
    ap.add_argument("--preset", default="medium")
    ap.add_argument("--steps", type=int, default=6)
    ap.add_argument("--full-multigrid", action="store_true")
    args = ap.parse_args()
    st, cap = capture_solve(args.state, args.preset, args.steps)
    ws, pa = st.viscous_workspace, st.pa
    dt = cap["dt"]
    ws.solve(st, cap["vu"], cap["vw"], cap["x0u"], cap["x0w"], dt, cap["change"])
    tol = ws.last_tol
    print(f"the solver: {ws.last_iterations} iterations (stopped by {ws.last_stop}), "
          f"tolerance {tol:.2g} m/s, Dt {dt:.3g} s")
    fluid = np.flatnonzero(pa.kind[:st.nl.n_active] == 0)
    nf = fluid.size
    A = assemble(st, dt, fluid)
    mass = np.repeat(pa.mass[fluid], 2)
    msum = pa.mass[fluid].sum()
    b = np.empty(2 * nf)
    x0 = np.empty(2 * nf)
    b[0::2], b[1::2] = pa.mass[fluid] * cap["vu"][fluid], pa.mass[fluid] * cap["vw"][fluid]
    x0[0::2], x0[1::2] = cap["x0u"][fluid], cap["x0w"][fluid]

    def pcg(prec, maxit=500) -> int:
        x = x0.copy()
        r = b - A @ x
        z = prec(r)
        p = z.copy()
        rz = r @ z
        for k in range(maxit):
            if math.sqrt(max(np.sum(r * r / mass), 0.0) / msum) <= tol:
                return k
            q = A @ p
            alpha = rz / (p @ q)
            x += alpha * p
            r -= alpha * q
            z = prec(r)
            rz_new = r @ z
            p = z + (rz_new / rz) * p
            rz = rz_new
        return maxit

    # today's V-cycle, through the solver's own object (its hierarchy at this state)
    pc = ws._amg_pc
    store = {}
    flatten = implicit.AMGPreconditioner._flatten

    def keep(self, ml):
        store["ml"] = ml
        return flatten(self, ml)

    implicit.AMGPreconditioner._flatten = keep
    try:
        a = ws.a
        pc.setup(st, ws.pairs(st), dt, a["d00"], a["d01"], a["d11"])
    finally:
        implicit.AMGPreconditioner._flatten = flatten
    tu, tw, ou, ow = (np.zeros(pa.n) for _ in range(4))
    chol = pc.chol

    def solver_pc(r):
        tu[fluid], tw[fluid] = r[0::2], r[1::2]
        pc.apply(tu, tw, ou, ow)
        z = np.empty_like(r)
        z[0::2], z[1::2] = ou[fluid], ow[fluid]
        return z

    print(f"the solver's preconditioner (V-cycle + its coarse correction): "
          f"{pcg(solver_pc)} iterations")

    def today(r):                      # the scalar V-cycle alone
        pc.chol = None
        try:
            return solver_pc(r)
        finally:
            pc.chol = chol

    print(f"the scalar Morris V-cycle alone: {pcg(today)} iterations")
    # coarse spaces from today's first-level aggregates
    Am = sp.csr_matrix(store["ml"].levels[0].A)
    agg = standard_aggregation(symmetric_strength_of_connection(Am, 0.0))[0].tocsr().indices
    na = int(agg.max()) + 1
    X = np.c_[pa.x[fluid], pa.z[fluid]]
    cnt = np.bincount(agg, None, na)
    cx, cz = np.bincount(agg, X[:, 0], na) / cnt, np.bincount(agg, X[:, 1], na) / cnt
    idx = np.arange(nf)
    Z = sp.csr_array((np.r_[np.ones(nf), np.ones(nf), -(X[:, 1] - cz[agg]), X[:, 0] - cx[agg]],
                      (np.r_[2 * idx, 2 * idx + 1, 2 * idx, 2 * idx + 1],
                       np.r_[3 * agg, 3 * agg + 1, 3 * agg + 2, 3 * agg + 2])),
                     shape=(2 * nf, 3 * na))
    for name, cols in (("rigid motions", np.arange(3 * na)),
                       ("translations", np.flatnonzero(np.arange(3 * na) % 3 < 2))):
        Zs = Z[:, cols]
        Einv = np.linalg.pinv((Zs.T @ (A @ Zs)).toarray())

        def additive(r, Zs=Zs, Einv=Einv):
            return today(r) + Zs @ (Einv @ (Zs.T @ r))

        print(f"today + additive coarse correction in the aggregates' {name} "
              f"({Zs.shape[1]} columns): {pcg(additive)} iterations")
        if name == "rigid motions":
            def multiplicative(r, Zs=Zs, Einv=Einv):
                z = today(r)
                z = z + Zs @ (Einv @ (Zs.T @ (r - A @ z)))
                return z + today(r - A @ z)

            print(f"  symmetric multiplicative (two V-cycles, two products): "
                  f"{pcg(multiplicative)} iterations")
    if args.full_multigrid:
        Ab = sp.bsr_matrix(A, blocksize=(2, 2))
        B = np.zeros((2 * nf, 3))
        B[0::2, 0] = 1.0
        B[1::2, 1] = 1.0
        B[0::2, 2] = -(X[:, 1] - X[:, 1].mean())
        B[1::2, 2] = X[:, 0] - X[:, 0].mean()
        for name, modes, smooth in (("translations, plain", B[:, :2], None),
                                    ("rigid motions, plain", B, None),
                                    ("rigid motions, smoothed", B, "jacobi")):
            t0 = time.perf_counter()
            ml = pyamg.smoothed_aggregation_solver(
                Ab, B=modes, smooth=smooth, max_coarse=100,
                presmoother=("block_gauss_seidel", {"sweep": "forward", "blocksize": 2}),
                postsmoother=("block_gauss_seidel", {"sweep": "backward", "blocksize": 2}))
            setup = time.perf_counter() - t0
            M = ml.aspreconditioner(cycle="V")
            print(f"smoothed aggregation on the whole operator, {name}: {pcg(M.matvec)} "
                  f"iterations, set-up {setup * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
