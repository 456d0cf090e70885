"""Fixed wall particles that give no-slip and no penetration by themselves.

Walls are layers of fixed particles behind each wall surface; each knows its inward
unit normal ``n_b`` and its depth ``d_b`` behind the surface.

* **Velocity (no-slip).** In the velocity gradient a wall particle ``b`` seen from fluid
  particle ``i`` carries a mirror velocity such that ``v_i - v_b = beta_ib (v_i - v_w)``
  with ``beta_ib = min(beta_max, 1 + d_b / d_i)`` (Morris, Fox & Zhu 1997; Takeda et al.
  1994), ``d_i = (r_i - r_b).n_b - d_b`` the distance of ``i`` from the wall surface,
  floored at ``dp/2``. This extrapolates the fluid velocity linearly through the wall so
  that it equals ``v_w`` on the wall surface itself; the reference's rule
  ``v_b = -v_i`` is ``beta = 2`` for every wall particle, which is exact only for the
  first wall layer seen from the first fluid layer, and needed eight layers of stiff
  fluid to compensate. The stress divergence uses the exact adjoint of that term,
  ``tau_i . c_i / rho_i`` with ``c_i = sum_b beta_ib V_b grad W_ib``, which keeps the
  viscous operator symmetric (`sph.viscosity`); the Morris part of the ``hybrid``
  operator sees the wall at the same mirror velocity.
* **Pressure (no penetration).** Each wall particle takes the pressure extrapolated
  from its fluid neighbours with the hydrostatic correction of Adami, Hu & Adams (2012),
  ``p_b = [sum_f p_f W_bf + g . sum_f rho_f (r_b - r_f) W_bf] / sum_f W_bf`` (walls are
  fixed, so their acceleration is zero), and a volume ``V_b = dp^2``.
* **No suction** (``numerics.wall_pressure: clipped``, the default): that pressure is
  floored at zero. Beside a free surface the hydrostatic term extrapolates the fluid's
  pressure to wall particles that have no fluid in front of them (up to ``2h`` above the
  contact line or behind a wall the fluid drains from), which then read ``-rho g 2h`` and
  pull the fluid into the wall; the fluid's own tensile pressure (weakly compressible
  rarefaction, ``-c0^2 d rho``) adds to it. At ``h/dp = 2.8`` this put a particle at the
  draining reservoir's back wall through it (``particle through a wall``, sensitivity
  scene at c0 = 10 m/s: wall pressures down to -616 Pa, a pull of 16 m/s2 against
  gravity's 2.7 m/s2 away from the wall). The study's own walls could not pull: its
  DualSPHysics DBC floors the wall particles' density at ``rho0``, i.e. their pressure at
  zero, "to prevent absorption of fluid particles by boundaries"
  (reference-implementation.md, section 5). ``extrapolated`` keeps Adami's value.
* **Hold** (``numerics.wall_hold``, ``eps``; 0, off, by default; 2 in the `paper`
  preset): a fluid particle closer than ``dp/2`` to the nearest wall surface (the first
  row's lattice height, where the mirror above assumes it: ``d_i`` is floored there) is
  pushed along that wall's normal by ``eps |p_i| (1 - 2 d_i/dp) / dp`` per unit volume,
  nothing from ``dp/2`` on, so an ordered layer and every run without it are bitwise
  unchanged. Why: at the study's ``h/dp = 2.8`` the kernel is smooth over the wall's
  lattice and the pressure force hardly changes as a particle nears the wall (the first
  row's stiffness 0.37 m/s2 per 0.1 dp on a fresh layer against 6.1 at ``h/dp = 1.3``);
  the dam break's disorder then left the `xcoarse` control's resting residue sinking
  into the floor, under the viscous pull of the plug above it, until ``particle through
  a wall`` at 8.9 s. Particles within ``dp/2`` of the wall also see more of it in their
  kernel than the mirror is built for, so a sunk row grips the wall harder: with the
  hold the h/dp 2.8 surge runs faster (README 'Tensile clumping', At the study's kernel
  size, 2026-12-24, with the measurements and the choice of ``eps``). Scaled by the
  particle's own pressure, it carries what the wall's pressure carries. The campaign's
  presets (h/dp 1.3) keep it off: there it speeds the control by an amount not shown to
  vanish with dp (U_s +4.5, +2.4, +2.1 and +1.6 mm/s at 8, 4, 2 and 1 mm, under the
  body's definitions before 2026-12-25), a disordered exact film is closer to exact
  without it, and it lifts the peak density variation just above c0: auto's 0.5 %
  (README, same section).
"""
from ._jit import formula


@formula
def mirror_beta(dx, dz, wnx, wnz, wd, dp, beta_max):
    """``beta_ib`` for fluid ``i`` and wall ``b`` separated by ``(dx, dz) = r_i - r_b``."""
    di = dx * wnx + dz * wnz - wd
    di = max(di, 0.5 * dp)
    return min(beta_max, 1.0 + wd / di)


@formula
def surface_distance(dx, dz, wnx, wnz, wd):
    """Signed distance of a fluid particle from the surface of wall particle ``b``."""
    return dx * wnx + dz * wnz - wd


@formula
def surface_point_r2(dx, dz, wnx, wnz, wd):
    """Squared distance of a fluid particle from wall particle ``b``'s surface point
    ``r_b + d_b n_b``, the point of the wall surface in front of ``b``.

    The wall guard measures a particle's distance from the surface of the wall particle
    whose surface point is nearest, not of the nearest wall particle: at a convex corner
    (the bed recess's upstream edge) the corner particle's normal is diagonal and its
    plane, ``surface_distance`` = 0, cuts through the fluid above the floor beside it, so
    a particle on the floor 1 mm above it, nearer the corner particle than the floor's,
    read 0.52 dp *behind* the wall (a coarse bed run failed so, 2026-12-22). Along a flat
    wall both choices give the same distance."""
    sx = dx - wd * wnx
    sz = dz - wd * wnz
    return sx * sx + sz * sz


@formula
def wall_hold(d, p, dp, eps):
    """The wall's hold on a fluid particle ``d`` from the nearest wall surface, at
    pressure ``p``: a push along that wall's normal [N m-3; over ``rho``, m s-2] of
    ``eps |p| (1 - 2 d/dp) / dp`` where ``d < dp/2``, the first fluid row's lattice
    height, and zero from there on (module docstring)."""
    s = 1.0 - 2.0 * d / dp
    if s <= 0.0:
        return 0.0
    return eps * abs(p) * s / dp
