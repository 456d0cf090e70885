"""The pair-loop kernels: two gather passes over the neighbour list per force evaluation
(three with Antuono's density diffusion).

Pass A, `gradient_pass`
    fluid rows: SPH velocity gradient ``G_i = sum_j V_j (v_j - v_i) (x) grad W_ij`` with
    the wall mirror of `sph.walls`, then ``gdot = G + G^T``, ``mu_eff`` of the particle's
    own phase (`sph.rheology`) and ``tau_i = mu_eff gdot``; the shifting sums
    (`sph.shifting`); the wall vector ``c_i``; the distance to the nearest wall surface
    and the wall ghosts' viscosity ``mu(|v_i - v_w| / d_i)`` there (``muw``).
    wall rows: the extrapolated wall pressure, floored at zero unless
    ``numerics.wall_pressure`` is ``extrapolated`` (`sph.walls`).
Pass B, `force_pass`
    fluid rows only: acceleration and density rate,

    * pressure ``-sum_j V_j (p_i + p_j)/rho_i grad W_ij``;
    * stress divergence ``sum_j V_j (tau_i + tau_j)/rho_i . grad W_ij + tau_i . c_i/rho_i``
      (the reference's constitutive-equation path; each particle uses its own phase, so
      two phases couple through the arithmetic sum ``tau_i + tau_j``), or its ``hybrid``
      form, only when the viscous stress is treated explicitly. Either is the exact
      negative gradient of a quadratic form in the velocities (`sph.implicit` solves the
      same operator implicitly);
    * optional Monaghan artificial viscosity ``alpha`` (0 in the study);
    * optional walls' hold ``numerics.wall_hold`` (`sph.walls.wall_hold`): a push along
      the normal of the wall whose surface point is nearest, on a particle closer to
      that surface than ``dp/2``;
    * gravity ``(g sin(theta), -g cos(theta))``;
    * continuity ``rho_i sum_j V_j (v_i - v_j) . grad W_ij`` (walls at their own velocity)
      with density diffusion between same-phase fluid pairs,
      ``-2 delta h c0 sum_j psi_ij (r_ij . grad W_ij)/r_ij^2 V_j`` (the ratio is the
      kernel factor ``F_ij``, finite at ``r = 0``: no ``eta^2`` needed), the bracket
      ``psi_ij`` of `sph.diffusion`: Fourtakas's (the default) takes off the hydrostatic
      part ``rho^H_ji = rho_i g . (r_j - r_i) / c_i^2`` (``c_i^2 = dp/drho`` of the Tait
      law at ``rho_i``) with the *full* gravity vector, so it is right in the tilted
      frame (the reference used ``g_z`` alone); Antuono's (``numerics.
      density_diffusion_scheme: antuono``) takes off the linear part of the density
      field, from the renormalised gradients of pass A'.
Pass A', `density_gradient_pass`
    (only with ``antuono``, before every pass B) fluid rows: ``<grad rho>_i = (M_i^T)^-1
    sum_j V_j (rho_j - rho_i) grad W_ij`` over same-phase fluid neighbours, with ``M_i =
    sum_j V_j (r_j - r_i) (x) grad W_ij``: exact for a linear field, also where a free
    surface or a wall cuts the kernel; zero where ``det M_i`` < 1/4 (a particle with
    too few neighbours to fit a gradient).

Every loop is a gather (row ``i`` writes only slot ``i``), so results do not depend on
the number of threads.
"""
import math

from numba import prange

from ._jit import kernel
from .diffusion import antuono_bracket, fourtakas_bracket
from .kernels import wendland_f, wendland_w
from .neighbours import min_image
from .particles import KIND_FLUID, KIND_WALL
from .rheology import hb_viscosity, shear_rate_norm
from .shifting import tensile_weight
from .viscous_terms import morris_pair, morris_wall_pair, pair_volume, stress_pair
from .walls import mirror_beta, surface_distance, surface_point_r2, wall_hold


@kernel(parallel=True)
def gradient_pass(n_active, x, z, u, w, rho, p, vol, kind, phase, wnx, wnz, wd,
                  nbr, nn, h, dp, periodic, lx, gx, gz, beta_max,
                  ph_tau_y, ph_k, ph_n, ph_mu_reg,
                  txx, txz, tzz, gdot, mu, cx, cz, gcx, gcz, divr, wall_s,
                  qxx, qxz, qzx, qzz, binv, muw, bn_lo, bn_hi, fluid_rows, flow,
                  tensile_r, gtx, gtz, wall_clip):
    """Pass A (see module docstring). Writes the arrays after ``ph_mu_reg``;
    ``q = G^T`` (scaled to the transpose part of the stress by `transpose_viscosity`). With
    ``flow`` false the fluid rows keep their viscosities and stresses (``gdot, mu, tau,
    q, muw``) and only the geometry is recomputed (``binv``, the wall vector, the
    shifting sums, the wall distance: dual time stepping's end-of-step pass). With
    ``tensile_r`` > 0 the tensile-weighted shifting sums ``gtx, gtz`` are computed too
    (`sph.shifting`, scheme ``delta-plus``). With
    ``fluid_rows`` false only the wall rows are computed (inviscid runs without
    shifting need nothing else from this pass). With ``wall_clip`` a wall pressure below
    zero is raised to zero (`sph.walls`, ``numerics.wall_pressure: clipped``)."""
    r2max = 4.0 * h * h
    vb = dp * dp
    for i in prange(n_active):
        xi = x[i]
        zi = z[i]
        if kind[i] == KIND_WALL:
            # Adami extrapolation of pressure from the fluid neighbours
            sw = 0.0
            sp = 0.0
            for k in range(nn[i]):
                j = nbr[i, k]
                dx = min_image(xi - x[j], periodic, lx)
                dz = zi - z[j]
                r2 = dx * dx + dz * dz
                if r2 >= r2max:
                    continue
                wij = wendland_w(math.sqrt(r2), h)
                sw += wij
                sp += (p[j] + rho[j] * (gx * dx + gz * dz)) * wij
            pb = sp / sw if sw > 0.0 else 0.0
            if wall_clip and pb < 0.0:
                pb = 0.0
            p[i] = pb
            binv[i] = 1.0
            continue
        if kind[i] != KIND_FLUID or not fluid_rows:
            continue
        ui = u[i]
        wi = w[i]
        g00 = 0.0
        g01 = 0.0
        g10 = 0.0
        g11 = 0.0
        ccx = 0.0
        ccz = 0.0
        gcxi = 0.0
        gczi = 0.0
        gtxi = 0.0
        gtzi = 0.0
        dv = 0.0
        wall_r2 = 1e300
        wall_d = 1e300
        wall_j = -1
        guard_r2 = 1e300
        guard_d = 1e300
        btr = 0.0
        for k in range(nn[i]):
            j = nbr[i, k]
            dx = min_image(xi - x[j], periodic, lx)
            dz = zi - z[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            rij = math.sqrt(r2)
            f = wendland_f(rij, h)
            gwx = f * dx
            gwz = f * dz
            if kind[j] == KIND_FLUID:
                vj = vol[j]
                du = u[j] - ui
                dw = w[j] - wi
            else:
                vj = vb
                beta = mirror_beta(dx, dz, wnx[j], wnz[j], wd[j], dp, beta_max)
                onepb = beta
                du = onepb * (u[j] - ui)
                dw = onepb * (w[j] - wi)
                ccx += onepb * vb * gwx
                ccz += onepb * vb * gwz
                if r2 < wall_r2:
                    wall_r2 = r2
                    wall_j = j
                    wall_d = surface_distance(dx, dz, wnx[j], wnz[j], wd[j])
                # the wall guard's distance: from the surface of the wall particle whose
                # surface point is nearest (`sph.walls.surface_point_r2`: at a convex
                # corner the nearest particle's plane cuts through the fluid)
                s2 = surface_point_r2(dx, dz, wnx[j], wnz[j], wd[j])
                if s2 < guard_r2:
                    guard_r2 = s2
                    guard_d = surface_distance(dx, dz, wnx[j], wnz[j], wd[j])
            g00 += vj * du * gwx
            g01 += vj * du * gwz
            g10 += vj * dw * gwx
            g11 += vj * dw * gwz
            gcxi += vj * gwx
            gczi += vj * gwz
            if tensile_r > 0.0:
                tw = vj * tensile_weight(rij, dp, tensile_r)
                gtxi += tw * gwx
                gtzi += tw * gwz
            dv -= vj * f * r2
            btr -= vj * f * r2
        # lattice normalisation: the gradient of a linear field reads tr(B)/2 of its
        # value (B = sum_j V_j (r_j - r_i) (x) grad W_ij); clipped so that the kernel
        # truncation at a free surface is not 'corrected'
        ib = 1.0 / min(max(0.5 * btr, bn_lo), bn_hi)
        binv[i] = ib
        cx[i] = ccx
        cz[i] = ccz
        gcx[i] = gcxi
        gcz[i] = gczi
        gtx[i] = gtxi
        gtz[i] = gtzi
        divr[i] = dv
        wall_s[i] = guard_d
        if not flow:
            continue
        g00 *= ib
        g01 *= ib
        g10 *= ib
        g11 *= ib
        sxx = 2.0 * g00
        szz = 2.0 * g11
        sxz = g01 + g10
        gd = shear_rate_norm(sxx, sxz, szz)
        ph = phase[i]
        m = hb_viscosity(gd, ph_tau_y[ph], ph_k[ph], ph_n[ph], ph_mu_reg[ph])
        gdot[i] = gd
        mu[i] = m
        txx[i] = m * sxx
        txz[i] = m * sxz
        tzz[i] = m * szz
        # G^T here; `transpose_viscosity` scales it by the transpose part's viscosity
        qxx[i] = g00
        qxz[i] = g10
        qzx[i] = g01
        qzz[i] = g11
        if wall_j >= 0:
            # the ghosts' viscosity is the fluid's at the wall surface (where the wall
            # pairs' midpoints lie), from the shear rate |v_i - v_w| / d_i
            duw = ui - u[wall_j]
            dww = wi - w[wall_j]
            gw = math.sqrt(duw * duw + dww * dww) / max(wall_d, 0.5 * dp)
            muw[i] = hb_viscosity(gw, ph_tau_y[ph], ph_k[ph], ph_n[ph], ph_mu_reg[ph])
        else:
            muw[i] = m


@kernel(parallel=True)
def transpose_viscosity(n_active, x, z, kind, mu, nbr, nn, h, periodic, lx, mut,
                        qxx, qxz, qzx, qzz):
    """The ``hybrid`` operator's transpose part ``q_i = mut_i G_i^T`` with ``mut_i`` the
    smallest viscosity of ``i`` and its fluid neighbours.

    With the harmonic pair viscosity of the Morris part, a capped particle next to
    yielded ones couples to them with about twice their viscosity; its transpose stress
    with its own ``mu_i = mu_reg`` would then be up to 1e3 times stronger than the Morris
    term that keeps the operator dissipative, and the viscous operator would gain
    growing (negative-energy) modes at yield surfaces. The neighbourhood minimum is at
    most every pair viscosity ``i`` takes part in, which keeps the operator positive
    (tested on clouds with viscosities spread over 1e4), and equals ``mu`` wherever
    ``mu`` is uniform (first-order where it varies; the transpose term vanishes in
    unidirectional shear)."""
    r2max = 4.0 * h * h
    for i in prange(n_active):
        if kind[i] != KIND_FLUID:
            continue
        m = mu[i]
        for k in range(nn[i]):
            j = nbr[i, k]
            if kind[j] != KIND_FLUID:
                continue
            dx = min_image(x[i] - x[j], periodic, lx)
            dz = z[i] - z[j]
            if dx * dx + dz * dz < r2max:
                m = min(m, mu[j])
        mut[i] = m
        qxx[i] *= m
        qxz[i] *= m
        qzx[i] *= m
        qzz[i] *= m


# below this det(M) the renormalised gradient is not fitted (M = I in a full kernel, about
# 1/2 at a flat free surface): a particle with too few neighbours
GRADIENT_DET_MIN = 0.25


@kernel(parallel=True)
def density_gradient_pass(n_active, x, z, rho, vol, kind, phase, nbr, nn, h, periodic, lx,
                          grx, grz):
    """Pass A' (see module docstring): the renormalised density gradient ``grx, grz`` of
    fluid rows (0 elsewhere)."""
    r2max = 4.0 * h * h
    for i in prange(n_active):
        grx[i] = 0.0
        grz[i] = 0.0
        if kind[i] != KIND_FLUID:
            continue
        xi = x[i]
        zi = z[i]
        ri = rho[i]
        phi = phase[i]
        m00 = 0.0
        m01 = 0.0
        m10 = 0.0
        m11 = 0.0
        sx = 0.0
        sz = 0.0
        for k in range(nn[i]):
            j = nbr[i, k]
            if kind[j] != KIND_FLUID or phase[j] != phi:
                continue
            dx = min_image(xi - x[j], periodic, lx)
            dz = zi - z[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max or r2 == 0.0:
                continue
            f = wendland_f(math.sqrt(r2), h)
            vj = vol[j]
            # M = sum V_j (r_j - r_i) (x) grad W_ij, r_j - r_i = -(dx, dz), grad W = f (dx, dz)
            m00 -= vj * dx * f * dx
            m01 -= vj * dx * f * dz
            m10 -= vj * dz * f * dx
            m11 -= vj * dz * f * dz
            drj = (rho[j] - ri) * vj * f
            sx += drj * dx
            sz += drj * dz
        det = m00 * m11 - m01 * m10
        if det < GRADIENT_DET_MIN:
            continue
        # <grad rho> = (M^T)^-1 s, M^T = [[m00, m10], [m01, m11]]
        grx[i] = (m11 * sx - m10 * sz) / det
        grz[i] = (m00 * sz - m01 * sx) / det


@kernel(parallel=True)
def force_pass(n_active, x, z, u, w, rho, p, vol, kind, phase, wnx, wnz, wd, nbr, nn,
               h, dp, periodic, lx, gx, gz, c0, gamma, delta, alpha, visc_explicit,
               morris, beta_max, ph_rho0, mu, muw, binv,
               sxx, sxz, szx, szz, cx, cz, ax, az, drho, prior, pax, paz,
               shift_sums, gcx, gcz, divr, tensile_r, gtx, gtz, hold, antuono, grx, grz):
    """Pass B (see module docstring). Writes ``ax, az, drho`` of fluid rows; with
    ``prior`` the acceleration ``(pax, paz)`` is added (the viscous acceleration frozen
    over an advection step of `sph.integrate`'s dual time stepping), and with
    ``shift_sums`` the shifting sums ``gcx, gcz, divr`` of pass A are computed too (dual
    sub-steps shift as acoustic steps do, without pass A). With ``antuono`` the density
    diffusion takes Antuono's bracket with pass A''s gradients ``grx, grz``, else
    Fourtakas's (`sph.diffusion`).

    ``s`` is the per-particle tensor whose divergence is taken in stress form: the
    whole stress ``tau`` (operator ``stress``), or only its transpose part
    ``mu G^T`` when ``morris`` adds the ``div(mu grad v)`` part as the compact Morris
    operator ``sum_j V_j 2 mu_ij/rho_i F_ij v_ij`` with the harmonic pair mean
    ``mu_ij`` (`sph.rheology.pair_viscosity`) (operator ``hybrid``;
    ``grad W_ij = F_ij r_ij`` is finite at ``r = 0``, so no ``eta^2`` is needed; wall
    neighbours at the mirror velocity with the ghost viscosity ``muw_i`` of pass A).

    The pressure and Morris sums are multiplied by the pair mean of ``1/b``, ``b =
    tr(B)/2`` the lattice factor of pass A (``binv``; 1 for an exact kernel sum, 0.974 on
    a square lattice at h = 1.3 dp), which makes them exact for linear (gradient) and
    quadratic (Laplacian) fields on a lattice; the pair mean keeps the pair forces equal
    and opposite, so momentum is conserved. The stress sum weights each particle's own
    tensor by its own factor, ``(s_i/b_i + s_j/b_j)`` (``s`` is built from the
    normalised gradient, ``1/b`` is ``binv``), the exact adjoint of that gradient: the
    viscous force is then minus the gradient of a quadratic form, so its implicit
    counterpart is a symmetric system.
    """
    r2max = 4.0 * h * h
    eta2 = 0.01 * h * h
    vb = dp * dp
    ddt = 2.0 * delta * h * c0
    for i in prange(n_active):
        if kind[i] != KIND_FLUID:
            continue
        xi = x[i]
        zi = z[i]
        ui = u[i]
        wi = w[i]
        ri = rho[i]
        pi = p[i]
        mi = mu[i]
        phi = phase[i]
        rho0 = ph_rho0[phi]
        # c_i^2 = dp/drho of the Tait law at rho_i
        ici2 = 1.0 / (c0 * c0 * (ri / rho0) ** (gamma - 1.0))
        bi = binv[i]
        s00 = sxx[i]
        s01 = sxz[i]
        s10 = szx[i]
        s11 = szz[i]
        axi = 0.0
        azi = 0.0
        dri = 0.0
        gcxi = 0.0
        gczi = 0.0
        gtxi = 0.0
        gtzi = 0.0
        dvi = 0.0
        hold_r2 = 1e300
        hold_d = 0.0
        hold_j = -1
        for k in range(nn[i]):
            j = nbr[i, k]
            dx = min_image(xi - x[j], periodic, lx)
            dz = zi - z[j]
            r2 = dx * dx + dz * dz
            if r2 >= r2max:
                continue
            rij = math.sqrt(r2)
            f = wendland_f(rij, h)
            gwx = f * dx
            gwz = f * dz
            uij = ui - u[j]
            wij = wi - w[j]
            if kind[j] == KIND_FLUID:
                rj = rho[j]
                vj = vol[j]
                # symmetric pair normalisation keeps the pair forces equal and opposite
                vn = pair_volume(vj, bi, binv[j])
                if visc_explicit:
                    bj = binv[j]
                    sx_, sz_ = stress_pair(vj, bi * s00 + bj * sxx[j], bi * s01 + bj * sxz[j],
                                           bi * s10 + bj * szx[j], bi * s11 + bj * szz[j],
                                           gwx, gwz)
                    axi += sx_
                    azi += sz_
                    if morris:
                        mf = morris_pair(vn, mi, mu[j], f)
                        axi += mf * uij
                        azi += mf * wij
                if delta > 0.0 and phase[j] == phi:
                    if antuono:
                        psi = antuono_bracket(ri, rj, grx[i], grz[i], grx[j], grz[j], dx, dz)
                    else:
                        psi = fourtakas_bracket(ri, rj, ici2, gx, gz, dx, dz)
                    # (r_ij . grad W_ij)/r_ij^2 = F_ij exactly: no eta^2 needed
                    dri -= ddt * psi * f * vj
            else:
                rj = ri
                vj = vb
                vn = vb * bi
                if visc_explicit and morris:
                    beta = mirror_beta(dx, dz, wnx[j], wnz[j], wd[j], dp, beta_max)
                    mf = morris_wall_pair(vn, mi, muw[i], beta, f)
                    axi += mf * uij
                    azi += mf * wij
                if hold > 0.0:
                    # the wall whose surface point is nearest, as the wall guard's
                    sr2 = surface_point_r2(dx, dz, wnx[j], wnz[j], wd[j])
                    if sr2 < hold_r2:
                        hold_r2 = sr2
                        hold_j = j
                        hold_d = surface_distance(dx, dz, wnx[j], wnz[j], wd[j])
            pp = vn * (pi + p[j])
            axi -= pp * gwx
            azi -= pp * gwz
            dri += ri * vj * (uij * gwx + wij * gwz)
            if shift_sums:
                gcxi += vj * gwx
                gczi += vj * gwz
                dvi -= vj * f * r2
                if tensile_r > 0.0:
                    tw = vj * tensile_weight(rij, dp, tensile_r)
                    gtxi += tw * gwx
                    gtzi += tw * gwz
            if alpha > 0.0:
                vr = uij * dx + wij * dz
                if vr < 0.0:
                    muij = h * vr / (r2 + eta2)
                    pij = -alpha * c0 * muij / (0.5 * (ri + rj))
                    # -m_j Pi_ij grad W with m_j = rho_j V_j (times rho_i: divided below)
                    axi -= ri * rj * vj * pij * gwx
                    azi -= ri * rj * vj * pij * gwz
        if visc_explicit:
            axi += (s00 * cx[i] + s01 * cz[i]) * bi
            azi += (s10 * cx[i] + s11 * cz[i]) * bi
        if hold_j >= 0:
            a = wall_hold(hold_d, pi, dp, hold)
            axi += a * wnx[hold_j]
            azi += a * wnz[hold_j]
        ax[i] = axi / ri + gx
        az[i] = azi / ri + gz
        drho[i] = dri
        if prior:
            ax[i] += pax[i]
            az[i] += paz[i]
        if shift_sums:
            gcx[i] = gcxi
            gcz[i] = gczi
            divr[i] = dvi
            gtx[i] = gtxi
            gtz[i] = gtzi
