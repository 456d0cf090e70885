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

* the sum is weighted against close pairs, ``sum_j V_j [1 + R max((W_ij/W(dp))^4 -
  (W(r_c)/W(dp))^4, 0)] grad W_ij`` (their ``R`` = 0.2, ``n`` = 4, the tensile-instability
  control of Monaghan 2000 applied to the shift), counted only for pairs closer than
  ``r_c`` = ``CLOSE_PAIR`` dp = 0.7 dp: the Wendland gradient vanishes as ``r -> 0``, so
  plain ``grad C`` hardly separates a pair that has come closer than about 0.5 dp; the
  weight makes such a pair's share 3-4 times its lattice share. ``W`` in the weight is
  the kernel of ``h`` = 1.3 dp (``WEIGHT_H_OVER_DP``) at every h/dp: the run's own
  kernel is flat in its core at the study's h/dp = 2.8, where the weight then hardly
  grew (1.16 at 0.3 dp against 6.9), pairs closed to 0.004-0.04 dp (6-26 % of the
  particles clumped in the 4 and 8 mm dam breaks) and at 8 mm a particle was pushed
  through the floor (2026-12-24, README 'Tensile clumping'); at h/dp 1.3 the two are
  the same kernel;
* near the free surface the lattice part (``grad C``) loses ``1 - f`` of its component
  along the surface normal ``n = -grad C / |grad C|`` (Sun et al.'s projection ``(I - n
  n)``, ramped by the same switch), which is all of it: it is ``lind``'s shift; the
  close-pair part acts everywhere, the surface included, less ``1 - f`` of its outward
  component: of a pair stacked across the surface the lower particle moves inwards.

Why these choices (README 'Tensile clumping', measured 2026-12-18 on the sensitivity
scene): ramping the close-pair part with the normal (the scheme's first form) left a
surface particle and the one 0.4 dp below it at the draining reservoir's back wall
(dp 8 mm); letting it act outwards as well pushed the front on (0.152 against 0.078 m at
0.4 s). Weighting every pair inside the lattice spacing (``r_c`` = dp, and the first
form's ``1 + R (W/W(dp))^4`` on every pair) acts on the bulk of a flowing lattice, whose
median nearest-neighbour distance is 0.92 dp: it kept 31-32 % of the material behind the
gate at 0.8 s against 24-25 % under ``lind`` and without shifting, at dp 4 and 2 mm
alike (a converged, different answer). With ``r_c`` = 0.6-0.8 dp the flow is
``lind``'s (24 %, the front within 4 mm) and the closest pair 0.59-0.72 dp (0.5 dp:
3 % clumped); 0.7 dp keeps 0.66 dp at dp 8 and 4 mm. Sun et al.'s vicinity rule (the
whole normal part removed within 2h of a surface particle) and the weight without the
tangential treatment clumped more.

With ``consistent`` (off by default) the shift is also counted in the continuity
equation, ``Delta rho_i = rho_i sum_j V_j (dr_i - dr_j) . grad W_ij`` (one more
neighbour pass per step, `sph.integrate.shift_density`), ramped by the same free-surface
switch, so the density follows the particles it moves. Under ``delta-plus`` the density
change is counted in full where ``div r >= TFS`` and not at the surface (a surface
particle's close-pair move is left out of its density, as its kernel is truncated).
Under ``lind`` the ramp under-counts the bulk too (a disordered lattice has ``div r``
below 2 there: the sealed channel's +340 ppm, against -21 ppm without it), but ``lind``
needs it: without it the ``xcoarse`` dam break fails at 0.92 s with a clumped particle
rarefied to 483 kg/m^3 (README 'Tensile clumping', The density-rate cost).

Without it the shifted particles spread at constant ``sum m/rho``, which two scenes
with an exact answer show (README 'Known defect', measured 2026-12-18):

* a free film swells: the HB film of the tests thickens (``2 mean(z)``) +0.096 dp
  (``lind``) and +0.224 dp (``delta-plus``) between 1.2 and 2.4 s, acoustic, while the
  kernel sum in its bulk falls from the lattice's 1.011 to 0.990 by 3.6 s (``lind``),
  secularly and more at finer dp (+0.79 / +0.96 dp in 6 s);
* a sealed channel's pressure climbs: the HB Poiseuille channel's mean density gains
  +4700-5100 ppm/s, the continuity equation counting as compression the convergent
  flow by which the pressure pushes the spreading back.

With it the film's thickness holds within 0.009 dp and the sealed channel's mean
density within 360 ppm over 0.9 s (tested, both schemes). The density change sums to
exactly ``2 rho sum_i V_i dr_i . grad C_i``, negative on any disordered lattice for a
shift down the gradient (tested); the sealed channel shows that this is the spreading
the shift really causes. It is off in the solver's default and on, with ``spread``, in
the campaign's presets since 2026-12-22 (README 'Tensile clumping'). Its costs: the
density-rate bound of eq. A.1 takes over (3.1-3.5x lind's sub-steps in the flume's dam
break, 4-5x on the sensitivity scene), and a flowing run changes: on the sensitivity
scene (0.8 s, dual, CFL 0.2) 26.4, 26.3 and 31.3 % of the material stays behind the
gate at dp 8, 4 and 2 mm against
22.6, 23.9 and 24.6 % without it, the front 30-35 mm short at each dp. That scene has no
exact answer. Shifting off (25.2 % at 2 mm) is no reference, as it fails in shear: the
sealed channel's mean density jumps 2 % and its peak speed runs 20-34 % fast. The
Taylor correction ``dr . grad rho`` of Lind et al. (2012) does not touch the swelling
(the film's thickness within 3e-4 dp of plain ``lind``).

Why the density-rate bound takes over with ``consistent``: the raw change measures the
lattice particle by particle, and in each sub-step the flow undoes most of it with a
continuity rate of the opposite sign, 3e3-1.4e4 kg/m^3/s at the 99th percentile in the
``xcoarse`` dam break against 80-260 without ``consistent`` (the density's own
particle-scale scatter about the same, 3-4e-4). Bounding the net rate instead takes
4.7x fewer sub-steps but moves the dam-break front 15 mm ahead at 2 s (it comes back only
at a CFL as small as the bound's steps): not done. ``spread`` (off in the solver's default) spreads
the change over the kernel, conservatively (`sph.integrate.spread_shift_density`): the
volume checks hold, the dam break takes 2.0-2.4x fewer sub-steps and its front stays
within 1-3 mm of the raw form's at ``coarse`` and ``medium``, but on the sensitivity
scene 0.8-2.1 points more material stays behind the gate (README 'Tensile clumping',
The density-rate cost).
"""
from ._jit import formula
from .kernels import wendland_w

# the close-pair weight acts on pairs closer than this many dp (module docstring)
CLOSE_PAIR = 0.7
# the close-pair weight's kernel, h = WEIGHT_H_OVER_DP dp whatever the run's h (module
# docstring): the default h/dp, at which R = 0.2 and n = 4 were chosen
WEIGHT_H_OVER_DP = 1.3


@formula
def tensile_weight(r, dp, big_r):
    """``1 + R max((W(r)/W(dp))^4 - (W(r_c)/W(dp))^4, 0)`` with ``r_c = CLOSE_PAIR dp``,
    the delta-plus weight of a pair at distance ``r``: 1 beyond ``r_c``, growing steeply
    inside it. ``W`` is the kernel of ``h = WEIGHT_H_OVER_DP dp``, not the run's: with
    the run's own kernel at h/dp 2.8, whose core is flat, the weight of a pair at 0.3 dp
    would be 1.16 instead of 6.9."""
    hw = WEIGHT_H_OVER_DP * dp
    w0 = wendland_w(dp, hw)
    q = wendland_w(r, hw) / w0
    qc = wendland_w(CLOSE_PAIR * dp, hw) / w0
    q2 = q * q
    qc2 = qc * qc
    return 1.0 + big_r * max(q2 * q2 - qc2 * qc2, 0.0)


@formula
def shift_displacement(gcx, gcz, gtx, gtz, divr, speed, dt, h, dp, coef, tfs, clamp,
                       tangential):
    """Shift ``(sx, sz)`` [m] of one particle, ``A h |v| dt`` times a direction.

    ``lind`` (``tangential`` false): along ``(gtx, gtz)`` (``grad C`` itself), zero at the
    free surface (``div r < tfs``), near it scaled by ``f = (div r - tfs)/(2 - tfs)``.
    ``delta-plus`` (``tangential``): ``(gtx, gtz)`` is the tensile-weighted sum, split
    into its lattice part ``grad C = (gcx, gcz)`` and its close-pair part ``gt - gc``.
    The lattice part is zero at the free surface and near it stripped of ``1 - f`` of
    its component along the normal of ``grad C``; the close-pair part acts everywhere,
    the surface included, less ``1 - f`` of its outward component (along ``-grad C``):
    a close pair at the surface separates by its lower particle moving inwards, and no
    particle is pushed out through the surface."""
    a = coef * h * speed * dt
    if tangential:
        g2 = gcx * gcx + gcz * gcz
        f = 0.0 if divr < tfs else min((divr - tfs) / (2.0 - tfs), 1.0)
        sx = 0.0
        sz = 0.0
        if divr >= tfs:
            sx = a * gcx
            sz = a * gcz
            if g2 > 0.0 and f < 1.0:
                sn = (1.0 - f) * (sx * gcx + sz * gcz) / g2
                sx -= sn * gcx
                sz -= sn * gcz
        rx = a * (gtx - gcx)
        rz = a * (gtz - gcz)
        if g2 > 0.0 and f < 1.0:
            out = -(rx * gcx + rz * gcz)       # times |grad C|: the outward component
            if out > 0.0:
                c = (1.0 - f) * out / g2
                rx += c * gcx
                rz += c * gcz
        sx += rx
        sz += rz
    elif divr < tfs:
        return 0.0, 0.0
    else:
        a *= min((divr - tfs) / (2.0 - tfs), 1.0)
        sx = a * gtx
        sz = a * gtz
    lim = clamp * dp
    sx = min(max(sx, -lim), lim)
    sz = min(max(sz, -lim), lim)
    return sx, sz
