"""Particle shifting: Lind et al. (2012) / Skillen et al. (2013), and a free-surface-aware
variant with the tensile correction of Sun et al. (2017).

``lind`` (the reference's): ``delta r_i = A h |v_i| dt grad C_i`` with ``grad C_i =
sum_j V_j grad W_ij`` (fluid and wall neighbours) and ``A < 0`` (the reference's -10),
so particles move down concentration gradients. Near the free surface, detected by the
position divergence ``div r_i = -sum_j V_j r_ij . grad W_ij`` (about 2 inside a 2D
fluid), the shift is switched off below the threshold ``TFS`` (1.5) and scaled by ``f =
(div r - TFS)/(2 - TFS)`` above it. Each component is clamped to ``+- clamp * dp`` on
*both* sides (the reference clamped only positive shifts). Applied in the corrector only.

``delta-plus`` changes two things, after the delta-plus-SPH shifting of Sun, Colagrossi,
Marrone & Zhang (2017), CMAME 315, 25-49, keeping the magnitude ``A h |v_i| dt`` (a
particle at rest is not shifted, so a plug and a resting bed stay put):

* the sum is weighted against close pairs, ``sum_j V_j [1 + R (W_ij / W(dp))^4]
  grad W_ij`` (their ``R`` = 0.2, ``n`` = 4, the tensile-instability control of Monaghan
  2000 applied to the shift): the Wendland gradient vanishes as ``r -> 0``, so plain
  ``grad C`` hardly separates a pair that has come closer than about 0.5 dp; the weight
  makes such a pair's share 3-5 times its lattice share;
* near the free surface the component along the surface normal ``n = -grad C / |grad
  C|`` is removed in proportion to ``1 - f`` (Sun et al.'s projection ``(I - n n)``, ramped
  by the same switch) instead of the whole shift being scaled by ``f``: particles keep
  re-ordering along the surface, so surface pairs separate too.

Measured (README 'Tensile clumping'): on the sensitivity scene the closest pair stays at
0.50-0.63 dp with none below 0.5 dp, where ``lind`` reaches 0.03-0.05 dp with 7-11 % of
the particles clumped. Sun et al.'s vicinity rule (the whole normal part removed within
2h of a surface particle) and the weight without the tangential treatment clumped more.

With ``consistent`` (off by default) the shift is also counted in the continuity
equation, ``Delta rho_i = rho_i sum_j V_j (dr_i - dr_j) . grad W_ij`` (one more
neighbour pass per step, `sph.integrate.shift_density`), ramped by the same free-surface
switch, so the density follows the particles it moves. Without it particles pushed
towards a free surface keep their density and a flowing layer swells under ``lind``: the
HB film of the tests rises 0.086 dp and its surface speed 2.7 % between 1.2 and 2.4 s;
with it the surface stays within 0.009 dp and the speed within 0.07 %. Its cost is the
density noise it adds: in a dam break the density-rate bound of eq. A.1 takes over
(1.6-2.8x more steps), which is why it is off by default. Under ``delta-plus`` the density
change follows the shift's own switch (all of it where ``div r >= TFS``, none below, as
the shift has no ramp there); ``delta-plus`` alone swells the film as ``lind`` does
(+0.25 dp dual), with ``consistent`` it stays within 0.007 dp.
"""
from ._jit import formula
from .kernels import wendland_w


@formula
def tensile_weight(r, h, dp, big_r):
    """``1 + R (W(r) / W(dp))^4``, the delta-plus weight of a pair at distance ``r``."""
    q = wendland_w(r, h) / wendland_w(dp, h)
    q2 = q * q
    return 1.0 + big_r * q2 * q2


@formula
def shift_displacement(gcx, gcz, gtx, gtz, divr, speed, dt, h, dp, coef, tfs, clamp,
                       tangential):
    """Shift ``(sx, sz)`` [m] of one particle along ``(gtx, gtz)`` (``grad C`` itself, or
    its tensile-weighted form); zero at the free surface (``div r < tfs``); near it scaled
    by ``f = (div r - tfs)/(2 - tfs)`` (``lind``) or, with ``tangential``, stripped of
    ``1 - f`` of its part along the normal of ``grad C = (gcx, gcz)``."""
    if divr < tfs:
        return 0.0, 0.0
    f = min((divr - tfs) / (2.0 - tfs), 1.0)
    a = coef * h * speed * dt
    if tangential:
        sx = a * gtx
        sz = a * gtz
        g2 = gcx * gcx + gcz * gcz
        if g2 > 0.0 and f < 1.0:
            sn = (1.0 - f) * (sx * gcx + sz * gcz) / g2
            sx -= sn * gcx
            sz -= sn * gcz
    else:
        a *= f
        sx = a * gtx
        sz = a * gtz
    lim = clamp * dp
    sx = min(max(sx, -lim), lim)
    sz = min(max(sz, -lim), lim)
    return sx, sz
