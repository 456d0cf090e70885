"""Backward-Euler viscous step: the kernels and the preconditioned conjugate gradients.

The explicit viscous force of `sph.equations` (either operator) is, per particle,
``m_i a_i = V_i acc_i(v)`` with ``acc_i`` linear in the fluid velocities plus an affine
part from the wall velocities, and it is exactly ``-grad Psi(v)`` of a quadratic form
(implicit-viscosity.md section 2.1):

* the Morris part of ``hybrid`` is a weighted graph Laplacian, pair weight
  ``-V_i V_j (1/b_i + 1/b_j)/2 2 mu_ij F_ij`` (``mu_ij`` the harmonic mean), wall pairs
  on the diagonal;
* the stress part (``mu G^T`` for ``hybrid``, ``mu (G + G^T)`` for ``stress``) uses the
  divergence that is the exact adjoint of the normalised gradient, so with
  ``G_i = (1/b_i) Ghat_i`` it is ``-grad`` of ``1/2 sum_i V_i mu_i G_i : G_i^T``
  (resp. ``G_i : (G_i + G_i^T)``).

Hence ``K = hess Psi`` is symmetric, and each step solves

    (M + dt K) v = M v* + dt f_w

with ``v*`` the velocity after the explicit forces, the viscosities ``mu_i`` (and the
wall ghosts' ``muw_i``) frozen at the state of the force evaluation (one Picard
iteration), positions, densities and the neighbour list frozen too. The matrix is never
formed: a product is two gather passes (`visc_gradient`, `visc_apply`) over the pair
data of the frozen state, made once per solve (`visc_pairs`).
The block-Jacobi preconditioner is the exact 2x2 diagonal block of ``M + dt K`` per particle (built
in the first product's gradient pass, `visc_gradient`), which equilibrates the 10^4
spread of ``mu``.

Stopping test in velocity units: since ``M + dt K >= M``, the mass-weighted RMS error of
the velocities is at most ``e = sqrt(sum_i |r_i|^2 / m_i / sum_i m_i)``; the solve stops
at ``e <= min(tol, rtol dt |a_exp|)`` with ``tol`` in m/s and ``|a_exp|`` the
mass-weighted RMS explicit acceleration (``dt |a_exp|`` is the velocity change of a step,
which in a steady state the viscous increment cancels). The absolute part keeps the
creep of unyielded material (1e-4 of the flow speed or less) resolved, which a
tolerance relative to the flow speed (``|r| < 0.01 |b|``, as in graphics codes) would
hide (implicit-viscosity.md section 2.3); the relative part keeps slow flows, whose
step-to-step changes are far below ``tol``, from stopping before the first iteration.
A floor of 1e-13 of the RMS velocity stops the iteration at round-off.

In stiff material the residual bound overstates the error by the stiffness: in a plug
``dt K`` is 1e3 times ``M``, and at the dual scheme's long steps the bound read 40 times
the true error when it stopped (measured on the medium control segment: 50 iterations,
the true error 5e-9 m/s at a bound of 2e-7). So the solve also stops on the
Hestenes-Stiefel estimate of the energy-norm error (Strakos & Tichy 2002, "On error
estimation in the conjugate gradient method and why it works in finite precision
computations", Electron. Trans. Numer. Anal. 13, 56): ``|x* - x_k|_A^2 = sum_{j>=k}
alpha_j r_j . z_j``, summed over the next ``ENERGY_DELAY`` iterations; since ``M + dt K
>= M`` the energy norm bounds the mass-weighted error, and the solve returns the iterate
``ENERGY_DELAY`` iterations past the one estimated, whose error is smaller still (CG
decreases the energy norm monotonically). `StopTest` holds both tests for both backends.

Reductions are summed over fixed blocks of ``BLOCK`` slots, then in a fixed order, so
the iterates, and the run, are bitwise the same for any number of threads.
"""
from __future__ import annotations

import math

import numpy as np
from numba import prange

from ._jit import formula, kernel
from .kernels import wendland_f
from .neighbours import min_image
from .particles import KIND_FLUID, KIND_WALL
from .viscous_terms import morris_pair, morris_wall_pair, pair_volume, stress_pair
from .walls import mirror_beta

BLOCK = 256


@kernel(parallel=True)
def visc_pairs(n, x, z, kind, vol, wnx, wnz, wd, nbr, nn, h, dp, periodic, lx, beta_max,
               mu, muw, binv, pj, pdx, pdz, pf, pvf, pmf, pn):
    """The pair data of the viscous operator at the frozen state of a solve, per fluid
    row ``i`` (the neighbour list's order, pairs within ``2h``): the neighbour slot
    ``pj``, ``r_i - r_j`` (``pdx, pdz``), the kernel factor ``F_ij`` (``pf``), the
    gradient weight ``pvf`` (``V_j F_ij``, or ``V_b beta F_ij`` for a wall) and the Morris
    coefficient ``pmf`` (`morris_pair`, `morris_wall_pair`); ``pn`` the row's count.
    Every product of the solve reads them instead of recomputing distances, kernels,
    mirror factors and pair viscosities: the same numbers, so the same sums."""
    r2max = 4.0 * h * h
    vb = dp * dp
    for i in prange(n):
        c = 0
        if kind[i] == KIND_FLUID:
            xi = x[i]
            zi = z[i]
            bi = binv[i]
            mi = mu[i]
            for k in range(nn[i]):
                j = nbr[i, k]
                dx = min_image(xi - x[j], periodic, lx)
                dz = zi - z[j]
                r2 = dx * dx + dz * dz
                if r2 >= r2max:
                    continue
                f = wendland_f(math.sqrt(r2), h)
                pj[i, c] = j
                pdx[i, c] = dx
                pdz[i, c] = dz
                pf[i, c] = f
                if kind[j] == KIND_FLUID:
                    vj = vol[j]
                    pvf[i, c] = vj * f
                    pmf[i, c] = morris_pair(pair_volume(vj, bi, binv[j]), mi, mu[j], f)
                else:
                    beta = mirror_beta(dx, dz, wnx[j], wnz[j], wd[j], dp, beta_max)
                    pvf[i, c] = vb * f * beta
                    pmf[i, c] = morris_wall_pair(vb * bi, mi, muw[i], beta, f)
                c += 1
        pn[i] = c


@kernel(parallel=True)
def visc_gradient(n, pu, pw, kind, vol, pj, pdx, pdz, pf, pvf, pmf, pn, mus, binv, morris,
                  t00, t01, t10, t11, diag, mass, cx, cz, dt, d00, d01, d11):
    """Per fluid particle, the stress-like tensor ``T_i = (1/b_i) mus_i G_i^T``
    (``hybrid``, ``mus`` the transpose part's viscosity ``mut``) or ``(1/b_i) mus_i (G_i +
    G_i^T)`` (``stress``, ``mus = mu``) of the velocity field ``(pu, pw)``; wall slots
    hold the wall velocities (zero for the homogeneous product). The pairs are those of
    `visc_pairs`.

    With ``diag`` the same neighbour loop also writes the inverse of the 2x2 diagonal
    block of ``M + dt K`` (the preconditioner; once per solve). Particle ``k``'s gradient
    depends on ``v_i`` through ``v_i (x) c_ki`` with ``c_ki = V_i grad W_ki`` (``k != i``)
    and ``c_ii = -(sum_j V_j grad W_ij + c_i)``, so the stress part adds ``sum_k V_k
    mus_k / b_k^2 c_ki (x) c_ki`` (``hybrid``; plus ``|c_ki|^2 I`` for ``stress``) to the
    Morris diagonal ``sum_j k_ij I``."""
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            if diag:
                d00[i] = 0.0
                d01[i] = 0.0
                d11[i] = 0.0
            continue
        ui = pu[i]
        wi = pw[i]
        bi = binv[i]
        vi = vol[i]
        g00 = 0.0
        g01 = 0.0
        g10 = 0.0
        g11 = 0.0
        dm = 0.0
        sx = 0.0
        sz = 0.0
        k00 = 0.0
        k01 = 0.0
        k11 = 0.0
        for k in range(pn[i]):
            j = pj[i, k]
            dx = pdx[i, k]
            dz = pdz[i, k]
            vf = pvf[i, k]
            if diag:
                if morris:
                    dm -= vi * pmf[i, k]
                if kind[j] == KIND_FLUID:
                    bj = binv[j]
                    sx += vf * dx
                    sz += vf * dz
                    # c_ji = V_i grad W_ji = -V_i grad W_ij
                    wgt = vf * pf[i, k] * mus[j] * bj * bj * vi * vi
                    k00 += wgt * dx * dx
                    k01 += wgt * dx * dz
                    k11 += wgt * dz * dz
            du = pu[j] - ui
            dw = pw[j] - wi
            g00 += vf * du * dx
            g01 += vf * du * dz
            g10 += vf * dw * dx
            g11 += vf * dw * dz
        c = bi * bi * mus[i]
        if morris:
            t00[i] = c * g00
            t01[i] = c * g10
            t10[i] = c * g01
            t11[i] = c * g11
        else:
            t00[i] = 2.0 * c * g00
            t01[i] = c * (g01 + g10)
            t10[i] = t01[i]
            t11[i] = 2.0 * c * g11
        if diag:
            cix = -(sx + cx[i])
            ciz = -(sz + cz[i])
            wgt = vi * mus[i] * bi * bi
            k00 += wgt * cix * cix
            k01 += wgt * cix * ciz
            k11 += wgt * ciz * ciz
            if not morris:
                tr = k00 + k11
                k00 += tr
                k11 += tr
            a00 = mass[i] + dt * (dm + k00)
            a11 = mass[i] + dt * (dm + k11)
            a01 = dt * k01
            det = a00 * a11 - a01 * a01
            d00[i] = a11 / det
            d01[i] = -a01 / det
            d11[i] = a00 / det


@kernel(parallel=True)
def visc_apply(n, pu, pw, kind, vol, mass, pj, pdx, pdz, pf, pmf, pn, morris, t00, t01,
               t10, t11, cx, cz, dt, qu, qw):
    """``q_i = m_i p_i - dt V_i acc_i(p)`` for fluid rows (0 elsewhere), where ``acc_i`` is
    the viscous sum of `sph.equations.force_pass` (before the division by ``rho_i``), over
    the pairs of `visc_pairs`."""
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            qu[i] = 0.0
            qw[i] = 0.0
            continue
        ui = pu[i]
        wi = pw[i]
        s00 = t00[i]
        s01 = t01[i]
        s10 = t10[i]
        s11 = t11[i]
        axi = 0.0
        azi = 0.0
        for k in range(pn[i]):
            j = pj[i, k]
            if kind[j] == KIND_FLUID:
                f = pf[i, k]
                sx_, sz_ = stress_pair(vol[j], s00 + t00[j], s01 + t01[j], s10 + t10[j],
                                       s11 + t11[j], f * pdx[i, k], f * pdz[i, k])
                axi += sx_
                azi += sz_
            if morris:
                mf = pmf[i, k]
                axi += mf * (ui - pu[j])
                azi += mf * (wi - pw[j])
        axi += s00 * cx[i] + s01 * cz[i]
        azi += s10 * cx[i] + s11 * cz[i]
        vi = vol[i]
        qu[i] = mass[i] * ui - dt * vi * axi
        qw[i] = mass[i] * wi - dt * vi * azi


@kernel(parallel=True)
def block_dot(n, kind, au, aw, bu, bw, out):
    """Per block of ``BLOCK`` slots, ``sum a . b`` over fluid slots."""
    for b in prange(out.shape[0]):
        s = 0.0
        for i in range(b * BLOCK, min(n, (b + 1) * BLOCK)):
            if kind[i] == KIND_FLUID:
                s += au[i] * bu[i] + aw[i] * bw[i]
        out[b] = s


@formula
def cg_update_slot(i, alpha, mass, xu, xw, pu, pw, ru, rw, qu, qw, d00, d01, d11, zu, zw):
    """Slot ``i`` of the CG update: ``x += alpha p``, ``r -= alpha q``, ``z = D^-1 r``;
    returns its ``r . z`` and ``|r|^2 / m`` (the cuda backend's kernel calls it too)."""
    xu[i] += alpha * pu[i]
    xw[i] += alpha * pw[i]
    r0 = ru[i] - alpha * qu[i]
    r1 = rw[i] - alpha * qw[i]
    ru[i] = r0
    rw[i] = r1
    z0 = d00[i] * r0 + d01[i] * r1
    z1 = d01[i] * r0 + d11[i] * r1
    zu[i] = z0
    zw[i] = z1
    return r0 * z0 + r1 * z1, (r0 * r0 + r1 * r1) / mass[i]


@kernel(parallel=True)
def cg_update(n, kind, mass, alpha, xu, xw, pu, pw, ru, rw, qu, qw, d00, d01, d11,
              zu, zw, out_rz, out_e2):
    """`cg_update_slot` on fluid slots; per block ``r . z`` and ``sum |r|^2 / m``."""
    for b in prange(out_rz.shape[0]):
        rz = 0.0
        e2 = 0.0
        for i in range(b * BLOCK, min(n, (b + 1) * BLOCK)):
            if kind[i] != KIND_FLUID:
                continue
            a, c = cg_update_slot(i, alpha, mass, xu, xw, pu, pw, ru, rw, qu, qw, d00, d01,
                                  d11, zu, zw)
            rz += a
            e2 += c
        out_rz[b] = rz
        out_e2[b] = e2


@kernel(parallel=True)
def cg_direction(n, kind, beta, zu, zw, pu, pw):
    """``p = z + beta p`` on fluid slots (walls stay 0)."""
    for i in prange(n):
        if kind[i] == KIND_FLUID:
            pu[i] = zu[i] + beta * pu[i]
            pw[i] = zw[i] + beta * pw[i]
        else:
            pu[i] = 0.0
            pw[i] = 0.0


@kernel(parallel=True)
def explicit_accel(n, kind, mass, u, w, qu, qw, avx, avz):
    """The explicit viscous acceleration from a product with ``dt = 1``: ``q = M v -
    V acc(v)``, so ``a_v = (m v - q)/m`` on fluid slots (0 elsewhere)."""
    for i in prange(n):
        if kind[i] == KIND_FLUID:
            avx[i] = (mass[i] * u[i] - qu[i]) / mass[i]
            avz[i] = (mass[i] * w[i] - qw[i]) / mass[i]
        else:
            avx[i] = 0.0
            avz[i] = 0.0


@kernel(parallel=True)
def viscous_damping(n, kind, vol, mass, pj, pmf, pn, dt, u, w, us, ws, ou, ow):
    """Dual time stepping's sub-step damping: one Jacobi sweep of the backward-Euler step
    ``(M + dt K_M) d' = M d`` of the Morris part ``K_M`` for the change of velocity ``d =
    v - v_s`` since the advection step began (``v_s = (us, ws)``): ``o_i = (m_i d_i + dt V_i
    sum_j k_ij d_j) / (m_i + dt V_i (sum_j k_ij + sum_b k_ib))`` with the pair weights
    ``k = -V (1/b_i + 1/b_j)/2 2 mu_ij F`` of `visc_apply` (walls at rest in ``d``), taken
    at the advection step's start (`visc_pairs` there: ``pmf = -k``) and frozen over its
    sub-steps, as the viscous step freezes its operator. Each ``o_i`` is a convex
    combination of ``d_i``, its neighbours' and 0 (walls), so the sweep is stable for any
    ``dt``: in stiff material (``mu dt / (rho h^2)`` of 40 per sub-step in a plug at the
    study's cap) it takes out the particle-scale part of the change, the acoustic
    deformation that the frozen viscous acceleration would leave undamped; in yielded
    material it is a small explicit-like viscous relaxation."""
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            ou[i] = 0.0
            ow[i] = 0.0
            continue
        su = 0.0
        sw = 0.0
        sk = 0.0
        for k in range(pn[i]):
            j = pj[i, k]
            if kind[j] == KIND_FLUID:
                kk = -pmf[i, k]
                su += kk * (u[j] - us[j])
                sw += kk * (w[j] - ws[j])
                sk += kk
            elif kind[j] == KIND_WALL:
                sk -= pmf[i, k]
        c = dt * vol[i]
        m = mass[i]
        ou[i] = (m * (u[i] - us[i]) + c * su) / (m + c * sk)
        ow[i] = (m * (w[i] - ws[i]) + c * sw) / (m + c * sk)


@kernel(parallel=True)
def apply_damping(n, kind, u, w, us, ws, ou, ow, du, dw):
    """``v = v_s + o`` (the damped change, `viscous_damping`) on fluid slots; the damping's
    velocity change is added to ``(du, dw)``, which the advection step's viscous solve
    takes out again (it is part of the viscous response that solve computes whole)."""
    for i in prange(n):
        if kind[i] == KIND_FLUID:
            un = us[i] + ou[i]
            wn = ws[i] + ow[i]
            du[i] += un - u[i]
            dw[i] += wn - w[i]
            u[i] = un
            w[i] = wn


@kernel(parallel=True)
def start_advection(n, kind, u, w, us, ws, du, dw):
    """An advection step begins: ``v_s = v``, no damping yet."""
    for i in prange(n):
        if kind[i] == KIND_FLUID:
            us[i] = u[i]
            ws[i] = w[i]
        else:
            us[i] = 0.0
            ws[i] = 0.0
        du[i] = 0.0
        dw[i] = 0.0


@kernel(parallel=True)
def morris_rows(n, kind, pj, pmf, pn, dt, vol, d00, d01, d11, cols, vals, cnt):
    """The rows of the scalar matrix that preconditions the solve with algebraic
    multigrid (`AMGPreconditioner`): the Morris part of ``M + dt K`` (one ring, the same
    for both velocity components; the pairs of `visc_pairs`), with the mean of the exact
    2x2 diagonal block (stress part included, from the block-Jacobi inverse ``d``) on the
    diagonal. Row ``i`` (a fluid slot) lists its fluid neighbours' slots in ``cols[i,
    :cnt[i]]`` and the diagonal last."""
    for i in prange(n):
        if kind[i] != KIND_FLUID:
            cnt[i] = 0
            continue
        vi = vol[i]
        c = 0
        for k in range(pn[i]):
            j = pj[i, k]
            if kind[j] != KIND_FLUID:
                continue
            cols[i, c] = j
            vals[i, c] = dt * vi * pmf[i, k]
            c += 1
        det = d00[i] * d11[i] - d01[i] * d01[i]
        cols[i, c] = i
        vals[i, c] = 0.5 * (d00[i] + d11[i]) / det
        cnt[i] = c + 1


@kernel(parallel=True)
def csr_rows(fluid, pos, cols, vals, indptr, indices, data):
    """`morris_rows`' rows of the fluid slots ``fluid`` as a canonical CSR matrix over the
    fluid unknowns (``pos``: slot to unknown): each row's columns sorted (a row's columns
    are distinct, so no duplicates to sum)."""
    for r in prange(fluid.shape[0]):
        i = fluid[r]
        o = indptr[r]
        m = indptr[r + 1] - o
        for k in range(m):                   # insertion sort by column
            c = pos[cols[i, k]]
            v = vals[i, k]
            q = o + k
            while q > o and indices[q - 1] > c:
                indices[q] = indices[q - 1]
                data[q] = data[q - 1]
                q -= 1
            indices[q] = c
            data[q] = v


PRECONDITIONERS = ("block-jacobi", "amg", "auto")


@kernel(parallel=True)
def v_cycle(nlev, size, aoff, aptr, apos, aind, adat, poff, pptr, pind, pdat, cinv, boff,
            b, x, r):
    """One multigrid V-cycle for ``A x = b`` from ``x = 0``, two right-hand sides (the
    rows of ``b``, one per velocity component, each cycled by its own thread), on a
    hierarchy of CSR matrices concatenated level by level: forward Gauss-Seidel before
    the coarse correction, backward after (the same sweeps as pyamg's ``gauss_seidel``),
    restriction ``P^T``, prolongation ``P``, a dense inverse on the coarsest level.
    ``b``, ``x``, ``r`` hold every level's vectors at columns ``boff[l]:boff[l] +
    size[l]``; level 0's ``b`` is the input, its ``x`` the output; ``apos`` is the slot
    of each row's diagonal in ``aind``/``adat``. The two cycles share nothing but the
    matrices, so the result does not depend on the thread count."""
    for c in prange(2):
        _v_cycle_one(nlev, size, aoff, aptr, apos, aind, adat, poff, pptr, pind, pdat,
                     cinv, boff, b[c], x[c], r[c])


@formula
def _v_cycle_one(nlev, size, aoff, aptr, apos, aind, adat, poff, pptr, pind, pdat, cinv,
                 boff, b, x, r):
    """`v_cycle` for one right-hand side."""
    for lev in range(nlev - 1):
        o, n = boff[lev], size[lev]
        ao, po = aoff[lev], poff[lev]
        for i in range(n):
            x[o + i] = 0.0
        for i in range(n):                           # forward Gauss-Seidel
            s = b[o + i]
            kd = apos[ao + i]
            for k in range(aptr[ao + i], kd):
                s -= adat[k] * x[o + aind[k]]
            for k in range(kd + 1, aptr[ao + i + 1]):
                s -= adat[k] * x[o + aind[k]]
            x[o + i] = s / adat[kd]
        for i in range(n):                           # residual
            s = b[o + i]
            for k in range(aptr[ao + i], aptr[ao + i + 1]):
                s -= adat[k] * x[o + aind[k]]
            r[o + i] = s
        oc = boff[lev + 1]
        for i in range(size[lev + 1]):
            b[oc + i] = 0.0
        for i in range(n):                           # restriction P^T r
            for k in range(pptr[po + i], pptr[po + i + 1]):
                b[oc + pind[k]] += pdat[k] * r[o + i]
    lc = nlev - 1
    oc, nc = boff[lc], size[lc]
    for i in range(nc):                              # coarsest level: dense inverse
        s = 0.0
        for j in range(nc):
            s += cinv[i, j] * b[oc + j]
        x[oc + i] = s
    for lev in range(nlev - 2, -1, -1):
        o, n = boff[lev], size[lev]
        ao, po = aoff[lev], poff[lev]
        oc = boff[lev + 1]
        for i in range(n):                           # prolongation x += P x_c
            for k in range(pptr[po + i], pptr[po + i + 1]):
                x[o + i] += pdat[k] * x[oc + pind[k]]
        for i in range(n - 1, -1, -1):               # backward Gauss-Seidel
            s = b[o + i]
            kd = apos[ao + i]
            for k in range(aptr[ao + i], kd):
                s -= adat[k] * x[o + aind[k]]
            for k in range(kd + 1, aptr[ao + i + 1]):
                s -= adat[k] * x[o + aind[k]]
            x[o + i] = s / adat[kd]


COARSE_LOCAL = 24
# `coarse_matrix` sums in this many fixed chunks of the unknowns, one thread each: a fixed
# order of the sums whatever the thread count (1- and 2-thread runs are bitwise the same)
COARSE_CHUNKS = 4


@kernel(parallel=True)
def coarse_band(fluid, pos, agg, kind, pj, pn, spread):
    """The band half-width of `coarse_matrix`'s ``E`` (``|row - column|`` at most): each
    particle couples the aggregates its ring touches, 3 unknowns each."""
    for u in prange(fluid.shape[0]):
        i = fluid[u]
        lo = agg[u]
        hi = lo
        for k in range(pn[i]):
            j = pj[i, k]
            if kind[j] == KIND_FLUID:
                a = agg[pos[j]]
                lo = min(lo, a)
                hi = max(hi, a)
        spread[u] = hi - lo
    kb = 0
    for u in range(fluid.shape[0]):
        kb = max(kb, 3 * spread[u] + 2)
    return kb


@kernel(parallel=True)
def coarse_matrix(fluid, pos, agg, cxa, cza, x, z, kind, vol, mass, mus, binv, pj, pdx, pdz,
                  pvf, pmf, pn, dt, morris, kb, Ec):
    """``E = Z^T (M + dt K) Z`` for the rigid motions ``Z`` of the aggregates ``agg`` (of
    the fluid unknowns ``fluid``; columns ``3a + m``: the translations in x and z and the
    rotation about the aggregate's centre ``(cxa, cza)``), from the pair data of
    `visc_pairs`: the mass, the Morris part ``(K_M v)_i = -V_i (sum_j k_ij (v_i - v_j) +
    sum_b k_ib v_i)`` and the stress part ``sum_i V_i mus_i binv_i^2 g_i(v) : g_i(w)^T``
    (``hybrid``; ``g_i(v) : (g_i(w) + g_i(w)^T)`` for ``stress``) with ``g_i`` the
    gradient rows of `visc_gradient` (walls at rest), over the at most `COARSE_LOCAL`
    aggregates a particle's ring touches. ``E`` is banded (half-width ``kb``, from
    `coarse_band`): ``Ec[c, r, kb + col - r]`` holds chunk ``c``'s share of ``E[r,
    col]``, `COARSE_CHUNKS` contiguous chunks of the unknowns, each summed in a fixed
    order (`band_rows` adds them). Returns 0, or -1 where a ring touches more aggregates
    than `COARSE_LOCAL`."""
    nf = fluid.shape[0]
    nc = Ec.shape[0]
    bad = np.zeros(nc, dtype=np.int64)
    for c in prange(nc):
        Ek = Ec[c]
        for r in range(Ek.shape[0]):
            for q in range(Ek.shape[1]):
                Ek[r, q] = 0.0
        la = np.empty(COARSE_LOCAL, dtype=np.int64)
        g = np.empty((COARSE_LOCAL, 3, 4))
        zi = np.empty((3, 2))
        zj = np.empty((3, 2))
        for u in range(c * nf // nc, (c + 1) * nf // nc):
            i = fluid[u]
            ai = agg[u]
            zi[0, 0] = 1.0
            zi[0, 1] = 0.0
            zi[1, 0] = 0.0
            zi[1, 1] = 1.0
            zi[2, 0] = -(z[i] - cza[ai])
            zi[2, 1] = x[i] - cxa[ai]
            mi = mass[i]
            vi = vol[i]
            for n in range(3):
                for m in range(3):
                    Ek[3 * ai + n, kb + m - n] += mi * (zi[n, 0] * zi[m, 0]
                                                        + zi[n, 1] * zi[m, 1])
            nl = 1
            la[0] = ai
            for q in range(COARSE_LOCAL):
                for m in range(3):
                    for e in range(4):
                        g[q, m, e] = 0.0
            sdiag = 0.0
            sx = 0.0
            sz = 0.0
            for k in range(pn[i]):
                j = pj[i, k]
                dx = pdx[i, k]
                dz = pdz[i, k]
                vf = pvf[i, k]
                sx += vf * dx
                sz += vf * dz
                if morris:
                    sdiag += pmf[i, k]
                if kind[j] != KIND_FLUID:
                    continue
                aj = agg[pos[j]]
                zj[0, 0] = 1.0
                zj[0, 1] = 0.0
                zj[1, 0] = 0.0
                zj[1, 1] = 1.0
                zj[2, 0] = -(z[j] - cza[aj])
                zj[2, 1] = x[j] - cxa[aj]
                if morris:
                    f = dt * vi * pmf[i, k]
                    for n in range(3):
                        for m in range(3):
                            Ek[3 * ai + n, kb + 3 * (aj - ai) + m - n] += f * (
                                zi[n, 0] * zj[m, 0] + zi[n, 1] * zj[m, 1])
                q = 0
                while q < nl and la[q] != aj:
                    q += 1
                if q == nl:
                    if nl == COARSE_LOCAL:
                        bad[c] = 1
                        break
                    la[nl] = aj
                    nl += 1
                for m in range(3):
                    g[q, m, 0] += vf * zj[m, 0] * dx
                    g[q, m, 1] += vf * zj[m, 0] * dz
                    g[q, m, 2] += vf * zj[m, 1] * dx
                    g[q, m, 3] += vf * zj[m, 1] * dz
            if morris:
                f = -dt * vi * sdiag
                for n in range(3):
                    for m in range(3):
                        Ek[3 * ai + n, kb + m - n] += f * (zi[n, 0] * zi[m, 0]
                                                           + zi[n, 1] * zi[m, 1])
            for m in range(3):
                g[0, m, 0] -= zi[m, 0] * sx
                g[0, m, 1] -= zi[m, 0] * sz
                g[0, m, 2] -= zi[m, 1] * sx
                g[0, m, 3] -= zi[m, 1] * sz
            w = dt * vi * mus[i] * binv[i] * binv[i]
            for l1 in range(nl):
                for m1 in range(3):
                    a = g[l1, m1]
                    r = 3 * la[l1] + m1
                    for l2 in range(nl):
                        for m2 in range(3):
                            b = g[l2, m2]
                            # g_a : g_b^T (hybrid) or g_a : (g_b + g_b^T) (stress)
                            t = a[0] * b[0] + a[1] * b[2] + a[2] * b[1] + a[3] * b[3]
                            if not morris:
                                t += a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3]
                            Ek[r, kb + 3 * la[l2] + m2 - r] += w * t
    return -1 if bad.any() else 0


@kernel
def band_rows(Ec, kb, B):
    """The lower band of the symmetric ``E`` of `coarse_matrix` (its chunks ``Ec`` added
    in order) by rows, ``B[i, kb + k - i] = E[i, k]`` for ``i - kb <= k <= i``; an empty
    (zero) diagonal entry (a one-particle aggregate has no rotation) becomes 1, a
    decoupled unknown."""
    nc, m, _ = Ec.shape
    for i in range(m):
        for d in range(kb + 1):
            k = i - kb + d
            s = 0.0
            if k >= 0:                     # else the band's unused corner
                for c in range(nc):
                    s += Ec[c, i, d]
            B[i, d] = s
        if B[i, kb] == 0.0:
            B[i, kb] = 1.0


@kernel
def band_cholesky(B):
    """``E = L L^T`` in place in the row band of `band_rows` (``B[i, kb + k - i] =
    L[i, k]``). Returns 0, or ``i + 1`` where row ``i`` finds ``E`` not positive definite.

    Hand-written (30 lines) rather than LAPACK's ``dpbtrf``: OpenBLAS's threads, woken by
    it and ``dpbtrs`` in every iteration, fought numba's and made the solve 1.9 x slower
    (medium control, 2026-12-18); serial, the factorisation takes about 0.5 ms."""
    m, w = B.shape
    kb = w - 1
    for i in range(m):
        for k in range(max(0, i - kb), i + 1):
            # L[i, k] = (E[i, k] - sum_{l < k} L[i, l] L[k, l]) / L[k, k]
            s = B[i, kb + k - i]
            for q in range(max(0, i - kb), k):
                s -= B[i, kb + q - i] * B[k, kb + q - k]
            if k < i:
                B[i, kb + k - i] = s / B[k, kb]
            elif s > 0.0:
                B[i, kb] = math.sqrt(s)
            else:
                return i + 1
    return 0


@kernel
def band_solve(B, y):
    """``y = E^-1 y`` in place from the factor of `band_cholesky`."""
    m, w = B.shape
    kb = w - 1
    for i in range(m):                     # L t = y
        s = y[i]
        for k in range(max(0, i - kb), i):
            s -= B[i, kb + k - i] * y[k]
        y[i] = s / B[i, kb]
    for i in range(m - 1, -1, -1):         # L^T x = t
        s = y[i]
        for r in range(i + 1, min(m, i + kb + 1)):
            s -= B[r, kb + i - r] * y[r]
        y[i] = s / B[i, kb]


@kernel
def coarse_restrict(fluid, agg, cxa, cza, x, z, ru, rw, y):
    """``y = Z^T r`` (`coarse_matrix`'s modes), summed in the fluid unknowns' order."""
    for k in range(y.shape[0]):
        y[k] = 0.0
    for u in range(fluid.shape[0]):
        i = fluid[u]
        a = agg[u]
        y[3 * a] += ru[i]
        y[3 * a + 1] += rw[i]
        y[3 * a + 2] += -(z[i] - cza[a]) * ru[i] + (x[i] - cxa[a]) * rw[i]


@kernel(parallel=True)
def coarse_prolong(fluid, agg, cxa, cza, x, z, y, zu, zw):
    """``z += Z y`` on the fluid slots."""
    for u in prange(fluid.shape[0]):
        i = fluid[u]
        a = agg[u]
        zu[i] += y[3 * a] - (z[i] - cza[a]) * y[3 * a + 2]
        zw[i] += y[3 * a + 1] + (x[i] - cxa[a]) * y[3 * a + 2]


@kernel(parallel=True)
def gather_pair(slots, au, aw, out):
    """``out[:, k] = (au, aw)[slots[k]]``: the fluid slots' components, compressed."""
    for k in prange(slots.shape[0]):
        out[0, k] = au[slots[k]]
        out[1, k] = aw[slots[k]]


@kernel(parallel=True)
def scatter_pair(slots, src, au, aw):
    """``(au, aw)[slots[k]] = src[:, k]`` (`gather_pair` undone)."""
    for k in prange(slots.shape[0]):
        au[slots[k]] = src[0, k]
        aw[slots[k]] = src[1, k]


class AMGPreconditioner:
    """Algebraic multigrid (pyamg's aggregation) on the scalar Morris part of the viscous
    system (`morris_rows`), one V-cycle for both velocity components, plus a coarse
    correction in the rigid motions of the first level's aggregates with the true
    operator: ``z = V r + Z E^-1 Z^T r``, ``E = Z^T A Z``.

    pyamg builds the hierarchy (plain aggregation: smoothing the prolongator gave as few
    iterations here, at three times the set-up time); the cycle itself is `v_cycle`, the
    V-cycle pyamg would run (forward Gauss-Seidel before, backward after: a symmetric
    operator, as the conjugate gradients need) compiled in one kernel for both components
    (pyamg's Python-level cycle cost as much as the rest of a CG iteration). The scalar
    cycle cannot see the stress part of the operator (two-ring; the hybrid operator is
    ``2 mu |sym G|^2``, which a rigid rotation of a plug does not load while a Laplacian
    does), so the additive correction adds, per aggregate, its two translations and its
    rotation about its centre (`coarse_matrix` assembles ``E`` from the pair data; it is
    banded, the aggregates lie along the flume, and `band_cholesky` factors it; should
    it not be positive definite, that solve goes without the correction): on the medium
    control 34 -> 16 iterations per solve (README *Time stepping*). The sum of two
    symmetric positive (semi-)definite maps is one, so CG keeps its guarantees. Built
    afresh for every solve: the preconditioner then depends on the state alone, so a
    resumed, restarted or re-run segment repeats its numbers exactly."""

    def __init__(self):
        self.builds = 0
        self._cols = None
        self.chol = None
        self._ebuf = np.zeros(0)

    def setup(self, st, pairs, dt, d00, d01, d11) -> None:
        """Assemble the rows at the current state (``pairs``: `ViscousSolver.pairs`) and
        build the hierarchy."""
        import pyamg
        import scipy.sparse as sp
        pa, nl = st.pa, st.nl
        n = nl.n_active
        pj, _, _, _, _, pmf, pn = pairs
        width = pj.shape[1] + 1
        if self._cols is None or self._cols.shape != (pa.n, width):
            self._cols = np.zeros((pa.n, width), dtype=np.int32)
            self._vals = np.zeros((pa.n, width))
            self._cnt = np.zeros(pa.n, dtype=np.int32)
        morris_rows(n, pa.kind, pj, pmf, pn, dt, pa.vol, d00, d01, d11, self._cols,
                    self._vals, self._cnt)
        fluid = np.flatnonzero(pa.kind[:n] == KIND_FLUID).astype(np.int32)
        pos = np.full(pa.n, -1, dtype=np.int32)
        pos[fluid] = np.arange(fluid.size, dtype=np.int32)
        indptr = np.zeros(fluid.size + 1, dtype=np.int32)
        np.cumsum(self._cnt[fluid], out=indptr[1:])
        indices = np.empty(indptr[-1], dtype=np.int32)
        data = np.empty(indptr[-1])
        csr_rows(fluid, pos, self._cols, self._vals, indptr, indices, data)
        A = sp.csr_array((data, indices, indptr), shape=(fluid.size, fluid.size))
        A.has_canonical_format = True
        # B = 1 is the Morris part's null space already (its rows sum to the mass alone):
        # pyamg's default smoothing of it changed no iteration count and cost 30 % of the
        # set-up (medium control, 2026-12-18)
        ml = pyamg.smoothed_aggregation_solver(A, B=np.ones((fluid.size, 1)), smooth=None,
                                               improve_candidates=None, max_coarse=50,
                                               keep=True)
        self.builds += 1
        self._flatten(ml)
        self.slots = fluid
        self._pa = pa
        self._coarse_setup(st, pairs, dt, ml, fluid, pos)

    def _coarse_setup(self, st, pairs, dt, ml, fluid, pos) -> None:
        """The coarse correction in the rigid motions of the first level's aggregates
        (class docstring): ``E = Z^T A Z`` assembled (`coarse_matrix`) and factored."""
        self.chol = None
        if len(ml.levels) < 2:
            return
        pa = st.pa
        agg = ml.levels[0].AggOp.tocsr().indices.astype(np.int64)
        na = int(agg.max()) + 1
        cnt = np.bincount(agg, minlength=na).astype(np.float64)
        self.cxa = np.bincount(agg, pa.x[fluid], na) / cnt
        self.cza = np.bincount(agg, pa.z[fluid], na) / cnt
        m = 3 * na
        pj, pdx, pdz, _, pvf, pmf, pn = pairs
        fl, ps = fluid.astype(np.int64), pos.astype(np.int64)
        kb = min(coarse_band(fl, ps, agg, pa.kind, pj, pn, np.empty(fluid.size, np.int64)),
                 m - 1)
        size = COARSE_CHUNKS * m * (2 * kb + 1)
        if self._ebuf.size < size:
            self._ebuf = np.empty(size)
        Ec = self._ebuf[:size].reshape(COARSE_CHUNKS, m, 2 * kb + 1)
        if coarse_matrix(fl, ps, agg, self.cxa, self.cza, pa.x, pa.z, pa.kind, pa.vol,
                         pa.mass, st.stress_viscosity, pa.binv, pj, pdx, pdz, pvf, pmf, pn,
                         dt, st.morris, kb, Ec) < 0:
            return                        # a ring over more aggregates than it holds
        B = np.empty((m, kb + 1))
        band_rows(Ec, kb, B)
        if band_cholesky(B) != 0:         # not positive definite: no correction this solve
            return
        self.chol = B
        self.agg = agg
        self._y = np.zeros(3 * na)

    def _flatten(self, ml) -> None:
        """The hierarchy's matrices as the concatenated arrays `v_cycle` takes."""
        import scipy.sparse as sp
        levs = ml.levels
        mats = [sp.csr_matrix(lv.A) for lv in levs]
        pros = [sp.csr_matrix(lv.P) for lv in levs[:-1]]
        for m in mats + pros:
            m.sort_indices()
        size = np.array([m.shape[0] for m in mats], dtype=np.int64)
        self.nlev = len(mats)
        self.size = size
        self.boff = np.concatenate([[0], np.cumsum(size)]).astype(np.int64)
        self.aoff = np.concatenate([[0], np.cumsum(size[:-1] + 1)]).astype(np.int64)
        nnz = np.concatenate([[0], np.cumsum([m.nnz for m in mats])])
        self.aptr = np.concatenate([m.indptr + nnz[k] for k, m in enumerate(mats[:-1])]
                                   or [np.zeros(1, np.int64)]).astype(np.int64)
        self.aind = np.concatenate([m.indices for m in mats]).astype(np.int64)
        # each row's diagonal (every row has one: the matrices are positive definite)
        diag = []
        for k, m in enumerate(mats[:-1]):
            rows = np.repeat(np.arange(m.shape[0]), np.diff(m.indptr))
            at = np.flatnonzero(m.indices == rows)
            if at.size != m.shape[0]:
                raise ValueError("multigrid level without a full diagonal")
            diag.append(np.r_[nnz[k] + at, -1])     # indexed as aptr (one more per level)
        self.apos = np.concatenate(diag or [np.zeros(1, np.int64)]).astype(np.int64)
        self.adat = np.concatenate([m.data for m in mats]).astype(np.float64)
        pnz = np.concatenate([[0], np.cumsum([m.nnz for m in pros])])
        self.poff = np.concatenate([[0], np.cumsum(size[:-1] + 1)]).astype(np.int64)
        self.pptr = np.concatenate([m.indptr + pnz[k] for k, m in enumerate(pros)]
                                   or [np.zeros(1, np.int64)]).astype(np.int64)
        self.pind = np.concatenate([m.indices for m in pros] or [np.zeros(0, np.int64)]
                                   ).astype(np.int64)
        self.pdat = np.concatenate([m.data for m in pros] or [np.zeros(0)]).astype(np.float64)
        self.cinv = np.linalg.pinv(mats[-1].toarray())
        tot = int(self.boff[-1])
        self._b = np.zeros((2, tot))
        self._x = np.zeros((2, tot))
        self._r = np.zeros((2, tot))

    def apply(self, ru, rw, zu, zw) -> None:
        """``z = P r`` on the fluid slots of the last `setup` (other slots untouched)."""
        gather_pair(self.slots, ru, rw, self._b)
        v_cycle(self.nlev, self.size, self.aoff, self.aptr, self.apos, self.aind, self.adat,
                self.poff, self.pptr, self.pind, self.pdat, self.cinv, self.boff, self._b,
                self._x, self._r)
        scatter_pair(self.slots, self._x, zu, zw)
        if self.chol is not None:
            pa = self._pa
            coarse_restrict(self.slots, self.agg, self.cxa, self.cza, pa.x, pa.z, ru, rw,
                            self._y)
            band_solve(self.chol, self._y)
            coarse_prolong(self.slots, self.agg, self.cxa, self.cza, pa.x, pa.z, self._y, zu,
                           zw)


ENERGY_DELAY = 4


class StopTest:
    """When the conjugate gradients stop (module docstring): the mass-weighted residual
    bound ``err <= tol``, or the Hestenes-Stiefel energy-norm estimate of the iterate
    ``ENERGY_DELAY`` iterations back at most ``tol`` (``last`` says which stopped it)."""

    def __init__(self, tol: float, msum: float):
        self.tol = tol
        self.lim = tol * tol * msum
        self.terms: list[float] = []
        self.last = "bound"

    def done(self, err: float) -> bool:
        """The stopping test after an iteration (or before the first) with bound ``err``."""
        if err <= self.tol:
            self.last = "bound"
            return True
        k = len(self.terms)
        if k >= ENERGY_DELAY and sum(self.terms[k - ENERGY_DELAY:]) <= self.lim:
            self.last = "energy"
            return True
        return False

    def add(self, alpha: float, rz: float) -> None:
        """An iteration's ``alpha_j r_j . z_j`` (``rz`` before the update)."""
        self.terms.append(alpha * rz)


class ViscousSolveFailed(RuntimeError):
    """The conjugate gradients did not reach the tolerance (or broke down)."""


class ViscousSolver:
    """Workspace and driver of the backward-Euler viscous solve for one `Stepper`."""

    # auto: multigrid where a step's stiffness max(mu/rho) dt/h^2 exceeds this
    AMG_STIFFNESS = 200.0

    def __init__(self, n: int, tol: float, max_iterations: int, rtol: float = 1e-3,
                 preconditioner: str = "block-jacobi"):
        self.tol = float(tol)
        self.rtol = float(rtol)
        self.max_iterations = int(max_iterations)
        if preconditioner not in PRECONDITIONERS:
            raise ValueError(f"unknown viscous preconditioner {preconditioner!r}; allowed: "
                             f"{', '.join(PRECONDITIONERS)}")
        self.preconditioner = preconditioner
        self._amg_pc = None
        self.amg_solves = 0
        nb = (n + BLOCK - 1) // BLOCK
        names = ("xu", "xw", "bu", "bw", "ru", "rw", "pu", "pw", "qu", "qw", "zu", "zw",
                 "t00", "t01", "t10", "t11", "d00", "d01", "d11")
        self.a = {k: np.zeros(n, dtype=np.float64) for k in names}
        self.blk1 = np.zeros(nb, dtype=np.float64)
        self.blk2 = np.zeros(nb, dtype=np.float64)
        self.last_iterations = 0
        self.last_error = 0.0
        self.last_stop = "bound"
        self.amg = None
        self._pairs = None

    def _choose(self, st, dt: float) -> None:
        """The preconditioner of this solve (``self.amg``: None for block-Jacobi)."""
        p = self.preconditioner
        if p == "auto":
            nu = st._stats[2]
            p = "amg" if nu * dt / (st.h * st.h) > self.AMG_STIFFNESS else "block-jacobi"
        if p == "amg":
            if self._amg_pc is None:
                self._amg_pc = AMGPreconditioner()
            self.amg = self._amg_pc
            self.amg_solves += 1
        else:
            self.amg = None

    def _amg_z(self, st, n) -> float:
        """``z = P r`` by the multigrid preconditioner; returns ``r . z``."""
        a = self.a
        self.amg.apply(a["ru"], a["rw"], a["zu"], a["zw"])
        block_dot(n, st.pa.kind, a["ru"], a["rw"], a["zu"], a["zw"], self.blk1)
        return float(np.sum(self.blk1))

    @property
    def product_out(self):
        """Work vectors a caller may take a product into (`Stepper.explicit_viscous_accel`)."""
        return self.a["qu"], self.a["qw"]

    def pairs(self, st) -> tuple:
        """The operator's pair data at the current state (`visc_pairs`), which every
        `_product` until the next call reads: call it whenever positions, viscosities or
        the neighbour list changed (each solve does, first)."""
        pa, num, g, nl = st.pa, st.num, st.grid, st.nl
        shape = nl.nbr.shape
        if self._pairs is None or self._pairs[0].shape != shape:
            self._pairs = (np.zeros(shape, dtype=np.int32),
                           *(np.zeros(shape) for _ in range(5)),
                           np.zeros(shape[0], dtype=np.int32))
        visc_pairs(nl.n_active, pa.x, pa.z, pa.kind, pa.vol, pa.wnx, pa.wnz, pa.wd, nl.nbr,
                   nl.nn, st.h, num.dp, g.periodic, g.lx, num.wall_beta_max, pa.mu, pa.muw,
                   pa.binv, *self._pairs)
        return self._pairs

    def _product(self, st, pu, pw, out_u, out_w, dt, diag: bool = False) -> None:
        """``out = (M + dt K) p`` (with walls at the velocities held in ``p``) over the
        pairs of the last `pairs` call; with ``diag`` also the preconditioner
        (`visc_gradient`)."""
        pa, a = st.pa, self.a
        n = st.nl.n_active
        pj, pdx, pdz, pf, pvf, pmf, pn = self._pairs
        visc_gradient(n, pu, pw, pa.kind, pa.vol, pj, pdx, pdz, pf, pvf, pmf, pn,
                      st.stress_viscosity, pa.binv, st.morris, a["t00"], a["t01"], a["t10"],
                      a["t11"], diag, pa.mass, pa.cx, pa.cz, dt, a["d00"], a["d01"],
                      a["d11"])
        visc_apply(n, pu, pw, pa.kind, pa.vol, pa.mass, pj, pdx, pdz, pf, pmf, pn,
                   st.morris, a["t00"], a["t01"], a["t10"], a["t11"], pa.cx, pa.cz, dt,
                   out_u, out_w)

    def solve(self, st, vu, vw, x0u, x0w, dt, step_change=math.inf
              ) -> tuple[np.ndarray, np.ndarray]:
        """Solve ``(M + dt K) v = M v* + dt f_w`` for the fluid rows; ``(vu, vw)`` is
        ``v*``, ``(x0u, x0w)`` the first guess, ``step_change`` the RMS ``dt |a_exp|``
        [m/s]. Returns views of the solution."""
        pa, nl, a = st.pa, st.nl, self.a
        n = nl.n_active
        kind = pa.kind
        fluid = kind == KIND_FLUID
        wall = kind == KIND_WALL
        msum = float(pa.mass[fluid].sum())
        bu, bw, ru, rw = a["bu"], a["bw"], a["ru"], a["rw"]
        pu, pw, qu, qw, zu, zw = a["pu"], a["pw"], a["qu"], a["qw"], a["zu"], a["zw"]
        xu, xw = a["xu"], a["xw"]
        pairs = self.pairs(st)
        # right-hand side: M v* + dt f_w, the wall part from a product with the wall
        # velocities alone (it is -dt f_w there)
        bu[:] = np.where(fluid, pa.mass * vu, 0.0)
        bw[:] = np.where(fluid, pa.mass * vw, 0.0)
        if st.moving_walls:
            pu[:] = np.where(wall, pa.u, 0.0)
            pw[:] = np.where(wall, pa.w, 0.0)
            self._product(st, pu, pw, qu, qw, dt)
            bu -= qu
            bw -= qw
        xu[:] = np.where(fluid, x0u, 0.0)
        xw[:] = np.where(fluid, x0w, 0.0)
        self._product(st, xu, xw, qu, qw, dt, diag=True)
        ru[:] = bu - qu
        rw[:] = bw - qw
        pu[:] = 0.0
        pw[:] = 0.0
        # z = D^-1 r and the first error through cg_update with alpha = 0
        cg_update(n, kind, pa.mass, 0.0, xu, xw, pu, pw, ru, rw, qu, qw,
                  a["d00"], a["d01"], a["d11"], zu, zw, self.blk1, self.blk2)
        rz = float(np.sum(self.blk1))
        self._choose(st, dt)
        amg = self.amg
        if amg is not None:
            amg.setup(st, pairs, dt, a["d00"], a["d01"], a["d11"])
            rz = self._amg_z(st, n)
        err = math.sqrt(max(float(np.sum(self.blk2)), 0.0) / msum)
        vrms = math.sqrt(float(np.sum(pa.mass[fluid] * (vu[fluid]**2 + vw[fluid]**2))) / msum)
        tol = max(min(self.tol, self.rtol * step_change), 1e-13 * vrms, 1e-300)
        self.last_tol = tol
        it = 0
        cg_direction(n, kind, 0.0, zu, zw, pu, pw)
        stop = StopTest(tol, msum)
        while not stop.done(err):
            if it >= self.max_iterations:
                self.last_iterations, self.last_error = it, err
                raise ViscousSolveFailed(
                    f"no convergence in {it} iterations: velocity error {err:.3g} m/s "
                    f"> tolerance {tol:.3g} m/s")
            self._product(st, pu, pw, qu, qw, dt)
            block_dot(n, kind, pu, pw, qu, qw, self.blk1)
            pq = float(np.sum(self.blk1))
            if not pq > 0.0:
                self.last_iterations, self.last_error = it, err
                raise ViscousSolveFailed(f"breakdown (p.Ap = {pq:.3g}) after {it} "
                                         "iterations: the viscous operator is not "
                                         "positive definite here")
            alpha = rz / pq
            stop.add(alpha, rz)
            cg_update(n, kind, pa.mass, alpha, xu, xw, pu, pw, ru, rw, qu, qw,
                      a["d00"], a["d01"], a["d11"], zu, zw, self.blk1, self.blk2)
            rz_new = float(np.sum(self.blk1))
            if amg is not None:
                rz_new = self._amg_z(st, n)
            err = math.sqrt(max(float(np.sum(self.blk2)), 0.0) / msum)
            cg_direction(n, kind, rz_new / rz if rz > 0.0 else 0.0, zu, zw, pu, pw)
            rz = rz_new
            it += 1
        self.last_iterations, self.last_error, self.last_stop = it, err, stop.last
        return xu, xw
