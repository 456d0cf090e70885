"""Particle shifting, Lind et al. (2012) / Skillen et al. (2013) form.

``delta r_i = A h |v_i| dt grad C_i`` with ``grad C_i = sum_j V_j grad W_ij`` (fluid and
wall neighbours) and ``A < 0`` (the reference's -10), so particles move down
concentration gradients. Near the free surface, detected by the position divergence
``div r_i = -sum_j V_j r_ij . grad W_ij`` (about 2 inside a 2D fluid), the shift is
switched off below the threshold ``TFS`` (1.5) and scaled by ``(div r - TFS)/(2 - TFS)``
above it. Each component is clamped to ``+- clamp * dp`` on *both* sides (the
reference clamped only positive shifts). Applied in the corrector only.

With ``consistent`` (off by default) the shift is also counted in the continuity
equation, ``Delta rho_i = rho_i sum_j V_j (dr_i - dr_j) . grad W_ij`` (one more
neighbour pass per step, `sph.integrate.shift_density`), ramped by the same free-surface
switch, so the density follows the particles it moves. Without it particles pushed
towards a free surface keep their density and a flowing layer swells: the HB film of
the tests rises 0.086 dp and its surface speed 2.7 % between 1.2 and 2.4 s; with it the
surface stays within 0.009 dp and the speed within 0.07 %. Its cost is the density noise
it adds: in a dam break the density-rate bound of eq. A.1 takes over (1.6-2.8x more
steps), which is why it is off by default.
"""
from ._jit import formula


@formula
def shift_displacement(gcx, gcz, divr, speed, dt, h, dp, coef, tfs, clamp):
    """Shift ``(sx, sz)`` [m] of one particle; zero at the free surface."""
    if divr < tfs:
        return 0.0, 0.0
    f = min((divr - tfs) / (2.0 - tfs), 1.0)
    a = coef * h * speed * dt * f
    lim = clamp * dp
    sx = min(max(a * gcx, -lim), lim)
    sz = min(max(a * gcz, -lim), lim)
    return sx, sz
