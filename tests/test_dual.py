"""Dual-criteria time stepping's own pieces (`sph.integrate`, `sph.implicit`): the
sub-step damping, the multigrid preconditioner, the explicit viscous acceleration, and
the fixed point of an advection step. The validation tests run under both schemes
(``tests/conftest.py``); the bench measures the downstream segment (README)."""
from __future__ import annotations

import numpy as np
import pyamg
import pytest
import scipy.sparse as sp
from scipy.spatial import cKDTree

from sph import exact
from sph.implicit import AMGPreconditioner, viscous_damping
from sph.integrate import Stepper
from sph.options import Numerics
from sph.particles import KIND_FLUID, PhaseTable
from sph.scenes import build_scene

from .test_implicit import CARBOPOL, _scene


def test_v_cycle_is_pyamgs():
    # The compiled V-cycle must be the cycle pyamg's preconditioner runs (forward
    # Gauss-Seidel, coarse correction, backward Gauss-Seidel, dense coarsest solve): equal
    # to round-off (1e-12 relative) on a graph Laplacian with weights over 1e4, and a
    # symmetric operator (the conjugate gradients need it), to round-off.
    rng = np.random.default_rng(3)
    n = 2000
    pts = rng.random((n, 2))
    pairs = cKDTree(pts).query_pairs(0.035, output_type="ndarray")
    w = rng.random(len(pairs)) * 10 ** rng.uniform(0, 4, len(pairs))
    i, j = np.r_[pairs[:, 0], pairs[:, 1]], np.r_[pairs[:, 1], pairs[:, 0]]
    lap = sp.csr_array((np.r_[-w, -w], (i, j)), shape=(n, n))
    a = sp.csr_array(lap - sp.diags(np.asarray(lap.sum(1)).ravel()) + sp.eye(n))
    a.sum_duplicates()
    a.sort_indices()
    ml = pyamg.smoothed_aggregation_solver(
        a, B=np.ones((n, 1)), smooth=None, max_coarse=50,
        presmoother=("gauss_seidel", {"sweep": "forward"}),
        postsmoother=("gauss_seidel", {"sweep": "backward"}))
    assert len(ml.levels) >= 3
    pc = AMGPreconditioner()
    pc._flatten(ml)
    pc.slots = np.arange(n)
    ru, rw = rng.random(n), rng.random(n)
    zu, zw = np.zeros(n), np.zeros(n)
    pc.apply(ru, rw, zu, zw)
    m = ml.aspreconditioner(cycle="V")
    assert np.allclose(zu, m.matvec(ru), rtol=1e-12, atol=0)
    assert np.allclose(zw, m.matvec(rw), rtol=1e-12, atol=0)
    assert abs(rw @ zu - ru @ zw) < 1e-12 * abs(ru @ zw)


def test_multigrid_solve_agrees_with_block_jacobi():
    # Both preconditioners solve the same system to the same tolerance: the solutions
    # agree to the solver's velocity tolerance (the stopping test bounds the
    # mass-weighted error of each), the multigrid one in fewer iterations at a stiff
    # step (mu dt/(rho h^2) = 1e4 here).
    st = _scene("layer", "implicit", nz=10)
    pa = st.pa
    dt = 1e4 * 1000.0 * st.h ** 2 / 1e4          # mu dt / (rho h^2) = 1e4
    fl = pa.kind == KIND_FLUID
    out = {}
    for pre in ("block-jacobi", "amg"):
        ws = st.viscous_workspace
        ws.preconditioner = pre
        ws.max_iterations = 5000
        xu, xw = ws.solve(st, pa.u.copy(), pa.w.copy(), pa.u.copy(), pa.w.copy(), dt)
        out[pre] = (xu[fl].copy(), xw[fl].copy(), ws.last_iterations)
    du = np.abs(out["amg"][0] - out["block-jacobi"][0]).max()
    dw = np.abs(out["amg"][1] - out["block-jacobi"][1]).max()
    print(f"iterations: block-Jacobi {out['block-jacobi'][2]}, amg {out['amg'][2]}; "
          f"max difference {max(du, dw):.2e} m/s")
    assert max(du, dw) < 20 * ws.tol
    assert out["amg"][2] < out["block-jacobi"][2]


def test_substep_damping_is_a_convex_combination():
    # One Jacobi sweep of backward Euler on the Morris part: every damped change is a
    # convex combination of the particle's, its neighbours' and 0 (walls), so the
    # largest change cannot grow (stable at any dt), and a uniform change is kept away
    # from the walls (no damping of a translation).
    st = _scene("channel", "implicit", nz=10)
    pa, nl = st.pa, st.nl
    n = pa.n
    fl = pa.kind == KIND_FLUID
    rng = np.random.default_rng(5)
    us, ws = np.zeros(n), np.zeros(n)
    pj, _, _, _, _, pmf, pn = st.viscous_workspace.pairs(st)
    for dt, field in ((1e-6, "random"), (1.0, "random"), (1.0, "uniform")):
        u = np.where(fl, rng.standard_normal(n) if field == "random" else 1.0, 0.0)
        w = np.where(fl, rng.standard_normal(n) if field == "random" else -2.0, 0.0)
        ou, ow = np.zeros(n), np.zeros(n)
        viscous_damping(nl.n_active, pa.kind, pa.vol, pa.mass, pj, pmf, pn, dt, u, w, us,
                        ws, ou, ow)
        assert np.abs(ou[fl]).max() <= np.abs(u[fl]).max() * (1 + 1e-12)
        assert np.abs(ow[fl]).max() <= np.abs(w[fl]).max() * (1 + 1e-12)
        if field == "uniform":
            far = fl & (pa.wall_s > 2.0 * st.h)
            assert far.any()
            np.testing.assert_allclose(ou[far], 1.0, rtol=1e-12)
            np.testing.assert_allclose(ow[far], -2.0, rtol=1e-12)


@pytest.mark.parametrize("operator", ["hybrid", "stress"])
def test_explicit_accel_is_the_explicit_viscous_force(operator):
    # The prior of an explicit dual step comes from the implicit operator's product; it
    # must be the force pass's own viscous acceleration (the explicit scheme's) to
    # round-off, walls included.
    st = _scene("channel", "explicit", operator=operator, plate=0.05)
    st.evaluate()
    pa = st.pa
    fl = pa.kind == KIND_FLUID
    a_full = np.stack([pa.ax[fl].copy(), pa.az[fl].copy()])
    st.visc.in_force_pass = False
    st._forces(False, False)
    a_inviscid = np.stack([pa.ax[fl].copy(), pa.az[fl].copy()])
    st.explicit_viscous_accel()
    av = np.stack([pa.avx[fl], pa.avz[fl]])
    scale = np.abs(a_full - a_inviscid).max()
    assert np.abs(a_full - a_inviscid - av).max() < 1e-9 * scale


def test_advection_step_keeps_a_state_at_rest_at_rest():
    # The fixed point of an advection step: a layer on a slope whose yield stress holds
    # it (10 mm at 5 deg: bed stress 8.6 Pa, G_s = 6.8) creeps at the capped law's
    # speed, 4.3e-6 m/s; advection steps of up to 20 h/c0 (100 sub-steps) must not move
    # it faster than a few times that: the prior cancels the explicit forces, the
    # sub-steps do not move the velocity, and the viscous step returns it.
    dp, depth = 0.001, 0.010
    num = Numerics(dp=dp, c0=10.0, slope_deg=5.0, time_stepping="dual")
    phases = PhaseTable([CARBOPOL])
    sc = build_scene({"type": "layer", "length": 12 * dp, "depth": depth}, phases, num)
    fl = sc.particles.kind == KIND_FLUID
    dual = Stepper(sc.particles, phases, num, sc.domain)
    for _ in range(15):
        dual.advance()
    speed = np.hypot(dual.pa.u[fl], dual.pa.w[fl]).max()
    creep = exact.creep_speed(depth, 5.0, 1e4, 1000.0)
    print(f"{dual.substeps} sub-steps in {dual.steps} advection steps; max speed "
          f"{speed:.2e} m/s, creep {creep:.2e} m/s")
    assert dual.substeps >= 10 * dual.steps
    assert speed < 3 * creep


@pytest.mark.parametrize("operator", ["hybrid", "stress"])
@pytest.mark.parametrize("kind", ["layer", "channel"])
def test_coarse_matrix_is_the_operator_on_the_aggregates_rigid_motions(kind, operator):
    # The multigrid's coarse correction needs E = Z^T A Z for the rigid motions Z of the
    # aggregates (two translations and the rotation about each aggregate's centre):
    # `coarse_matrix` builds it from the pair data, without products; it must equal
    # Z^T A Z of the matrix-free operator assembled column by column, to round-off
    # (1e-10 of its largest entry), walls and viscosities over 1 .. 1e4 Pa s included,
    # and be symmetric. Its band half-width must cover every entry.
    from sph.implicit import COARSE_CHUNKS, coarse_band, coarse_matrix

    from .test_implicit import _assemble, _spread_viscosities
    st = _scene(kind, "implicit", operator)
    pa = st.pa
    _spread_viscosities(st, 7)
    dt = 1e-3
    A, slots = _assemble(st, dt)
    m = len(slots)
    # aggregates: cells of 3 dp
    cell = (np.floor(pa.x[slots] / (3 * st.num.dp)) * 1000
            + np.floor(pa.z[slots] / (3 * st.num.dp)))
    _, agg = np.unique(cell, return_inverse=True)
    agg = agg.astype(np.int64)
    na = agg.max() + 1
    cnt = np.bincount(agg, minlength=na)
    cxa = np.bincount(agg, pa.x[slots], na) / cnt
    cza = np.bincount(agg, pa.z[slots], na) / cnt
    Z = np.zeros((2 * m, 3 * na))
    u = np.arange(m)
    Z[u, 3 * agg] = 1.0
    Z[m + u, 3 * agg + 1] = 1.0
    Z[u, 3 * agg + 2] = -(pa.z[slots] - cza[agg])
    Z[m + u, 3 * agg + 2] = pa.x[slots] - cxa[agg]
    expect = Z.T @ A @ Z
    pos = np.full(pa.n, -1, dtype=np.int64)
    pos[slots] = u
    pj, pdx, pdz, _, pvf, pmf, pn = st.viscous_workspace.pairs(st)
    fl = slots.astype(np.int64)
    kb = coarse_band(fl, pos, agg, pa.kind, pj, pn, np.empty(m, np.int64))
    mc = 3 * na
    kb = min(kb, mc - 1)
    Ec = np.full((COARSE_CHUNKS, mc, 2 * kb + 1), np.nan)     # the kernel zeroes it
    assert coarse_matrix(fl, pos, agg, cxa, cza, pa.x, pa.z, pa.kind, pa.vol, pa.mass,
                         st.stress_viscosity, pa.binv, pj, pdx, pdz, pvf, pmf, pn, dt,
                         st.morris, kb, Ec) == 0
    # the band unpacked: every entry of Z^T A Z lies in it (else it is missed)
    E = np.zeros((mc, mc))
    rows = np.arange(mc)
    for d in range(-kb, kb + 1):
        ok = (rows + d >= 0) & (rows + d < mc)
        E[rows[ok], rows[ok] + d] = Ec[:, rows[ok], kb + d].sum(axis=0)
    scale = np.abs(expect).max()
    np.testing.assert_allclose(E, expect, rtol=0, atol=1e-10 * scale)
    assert np.abs(E - E.T).max() <= 1e-12 * scale


def _chunks(E, kb, nc=3):
    """``E`` in `coarse_matrix`'s chunked band layout, split in ``nc`` random shares."""
    m = E.shape[0]
    Ec = np.zeros((nc, m, 2 * kb + 1))
    w = np.random.default_rng(0).uniform(0.0, 1.0, (nc, m, m))
    w /= w.sum(axis=0)
    for r in range(m):
        for c in range(max(0, r - kb), min(m, r + kb + 1)):
            Ec[:, r, kb + c - r] = w[:, r, c] * E[r, c]
    return Ec


def test_band_cholesky_solves_the_coarse_system():
    # The coarse correction factors E (banded, symmetric positive definite) with the
    # hand-written banded Cholesky of sph.implicit: the band taken from E's chunks
    # (`coarse_matrix`'s layout, added; empty diagonal entries become 1) and
    # E^-1 y must agree with a dense solve to round-off (1e-10 relative: E's condition
    # number here is below 1e3); an indefinite E is reported, not factored.
    from sph.implicit import band_cholesky, band_rows, band_solve
    rng = np.random.default_rng(3)
    m, kb = 60, 7
    F = np.zeros((m, m))
    for d in range(kb + 1):
        F += np.diag(rng.uniform(-1.0, 1.0, m - d), -d)
    E = F @ F.T + 0.5 * np.eye(m)
    E[np.abs(np.subtract.outer(np.arange(m), np.arange(m))) > kb] = 0.0
    E += 2.0 * kb * np.eye(m)                 # diagonally dominant after the trim
    E[[5, 40], :] = 0.0                       # two empty unknowns
    E[:, [5, 40]] = 0.0
    expect = E.copy()
    expect[[5, 40], [5, 40]] = 1.0
    B = np.full((m, kb + 1), np.nan)
    band_rows(_chunks(E, kb), kb, B)
    assert band_cholesky(B) == 0
    y = rng.standard_normal(m)
    x = y.copy()
    band_solve(B, x)
    np.testing.assert_allclose(x, np.linalg.solve(expect, y), rtol=1e-10, atol=1e-12)
    bad = expect.copy()
    bad[20, 20] = -1.0
    B2 = np.empty((m, kb + 1))
    band_rows(_chunks(bad, kb), kb, B2)
    assert band_cholesky(B2) == 21
