"""The shifting formulas of `sph.shifting` (both schemes), against hand-worked cases."""
import math

import pytest

from sph.kernels import wendland_w
from sph.shifting import CLOSE_PAIR, shift_displacement, tensile_weight

H, DP = 1.3e-3, 1.0e-3
ARGS = dict(speed=0.1, dt=1e-4, h=H, dp=DP, coef=-10.0, tfs=1.5, clamp=0.1)


def test_tensile_weight_is_one_beyond_the_close_pair_distance_and_grows_inside_it():
    rc = CLOSE_PAIR * DP
    for r in (DP, 1.3 * DP, rc * 1.0001, 2.1 * H):      # the lattice, beyond the support
        assert tensile_weight(r, DP, 0.2) == 1.0
    # at half the spacing: 1 + R ((W(dp/2)/W(dp))^4 - (W(r_c)/W(dp))^4), a close pair
    # counts 3-4x a lattice one
    q = wendland_w(0.5 * DP, H) / wendland_w(DP, H)
    qc = wendland_w(rc, H) / wendland_w(DP, H)
    assert tensile_weight(0.5 * DP, DP, 0.2) == pytest.approx(1 + 0.2 * (q**4 - qc**4),
                                                                 rel=1e-14)
    assert 3.0 < tensile_weight(0.5 * DP, DP, 0.2) < 4.0
    assert tensile_weight(0.5 * DP, DP, 0.0) == 1.0    # R = 0: plain grad C
    # the weight's kernel is h = 1.3 dp whatever the run's h (at the study's h/dp 2.8 the
    # run's flat-cored kernel gave 1.16 at 0.3 dp; sph/shifting.py)
    assert tensile_weight(0.3 * DP, DP, 0.2) == pytest.approx(6.905, abs=1e-3)


def _shift(g, gt, divr, tangential):
    return shift_displacement(g[0], g[1], gt[0], gt[1], divr, ARGS["speed"], ARGS["dt"],
                              H, DP, ARGS["coef"], ARGS["tfs"], ARGS["clamp"], tangential)


def test_lind_scales_the_whole_shift_by_the_surface_ramp():
    a = ARGS["coef"] * H * ARGS["speed"] * ARGS["dt"]
    g = (30.0, -40.0)
    for divr, f in ((1.4, 0.0), (1.75, 0.5), (2.0, 1.0), (2.3, 1.0)):
        sx, sz = _shift(g, g, divr, False)
        assert (sx, sz) == pytest.approx((a * f * g[0], a * f * g[1]), rel=1e-12, abs=0)


def test_delta_plus_ramps_its_lattice_part_like_lind():
    # without a close pair (gt = grad C) the shift is along grad C, the surface normal:
    # none at the surface, f of it near it, all of it inside
    a = ARGS["coef"] * H * ARGS["speed"] * ARGS["dt"]
    g = (30.0, -40.0)
    for divr, f in ((1.4, 0.0), (1.75, 0.5), (2.0, 1.0), (2.3, 1.0)):
        assert _shift(g, g, divr, True) == pytest.approx((a * f * g[0], a * f * g[1]),
                                                         rel=1e-12, abs=0)


def test_delta_plus_close_pair_part_acts_at_the_surface_but_never_outwards():
    a = ARGS["coef"] * H * ARGS["speed"] * ARGS["dt"]     # < 0: down the gradients
    g = (0.0, -50.0)          # grad C points into the fluid (-z): outward is +z
    # a close pair above the particle: its part (gt - g) = (10, 40) moves it by
    # a (10, 40), down and sideways, inwards: kept whole, at the surface too
    up = (10.0, -10.0)
    for divr in (1.4, 1.75, 2.0):
        lattice = {1.4: (0.0, 0.0), 1.75: (0.0, -25.0), 2.0: (0.0, -50.0)}[divr]
        sx, sz = _shift(g, up, divr, True)
        assert (sx, sz) == pytest.approx((a * 10.0, a * (lattice[1] + 40.0)), rel=1e-12)
    # a close pair below it: a (10, -40) would move it up, out through the surface: that
    # component goes at the surface, half of it at f = 0.5, none of it is lost inside
    down = (10.0, -90.0)
    assert _shift(g, down, 1.4, True) == pytest.approx((a * 10.0, 0.0), rel=1e-12)
    assert _shift(g, down, 1.75, True) == pytest.approx((a * 10.0, a * (-25.0 - 20.0)),
                                                        rel=1e-12)
    assert _shift(g, down, 2.0, True) == pytest.approx((a * 10.0, a * -90.0), rel=1e-12)
    # the normal need not be along an axis: the component along grad C is what counts
    c, s = math.cos(0.3), math.sin(0.3)
    rot = lambda v: (c * v[0] - s * v[1], s * v[0] + c * v[1])  # noqa: E731
    assert _shift(rot(g), rot(down), 1.75, True) == pytest.approx(
        rot((a * 10.0, a * -45.0)), rel=1e-12)


def test_both_schemes_clamp_each_component():
    big = (1e9, -1e9)
    lim = ARGS["clamp"] * DP
    for tangential in (False, True):
        sx, sz = _shift(big, big, 2.0, tangential)
        assert (abs(sx), abs(sz)) == (lim, lim)


def _jittered_strip(seed: int = 7, rho_jitter: float = 0.0):
    """A periodic strip of 16 x 12 particles jittered by up to 0.2 dp, its all-pairs
    neighbour list, ``grad C``, a shift down it (``a grad C``, a < 0) and the shift's
    density change from the kernel `sph.integrate.shift_density` itself (the whole
    strip counted as bulk, ``div r = 2``). ``rho_jitter``: the densities spread by up
    to that fraction about 1000, the volumes ``m / rho`` of an equal mass."""
    import numpy as np

    from sph.integrate import shift_density
    from sph.kernels import wendland_f
    from sph.particles import KIND_FLUID

    rng = np.random.default_rng(seed)
    nx, nz = 16, 12
    lx = nx * DP
    gx, gz = np.meshgrid((np.arange(nx) + 0.5) * DP, (np.arange(nz) + 0.5) * DP)
    x = (gx.ravel() + rng.uniform(-0.2, 0.2, nx * nz) * DP) % lx
    z = gz.ravel() + rng.uniform(-0.2, 0.2, nx * nz) * DP
    n = x.size
    rho = 1000.0 * (1.0 + rho_jitter * rng.uniform(-1.0, 1.0, n))
    vol = 1000.0 * DP * DP / rho
    kind = np.full(n, KIND_FLUID, dtype=np.int8)
    dx = x[:, None] - x[None, :]
    dx -= lx * np.round(dx / lx)                  # periodic along x
    dz = z[:, None] - z[None, :]
    r = np.hypot(dx, dz)
    near = (r < 2.0 * H) & ~np.eye(n, dtype=bool)
    f = np.where(near, np.vectorize(lambda q: wendland_f(q, H))(np.where(near, r, H)), 0.0)
    gcx = (vol[None, :] * f * dx).sum(axis=1)     # grad C_i = sum_j V_j grad_i W_ij
    gcz = (vol[None, :] * f * dz).sum(axis=1)
    a = ARGS["coef"] * H * ARGS["speed"] * ARGS["dt"]
    sx, sz = a * gcx, a * gcz
    nn = near.sum(axis=1).astype(np.int32)
    nbr = np.zeros((n, int(nn.max())), dtype=np.int32)
    for i in range(n):
        nbr[i, :nn[i]] = np.flatnonzero(near[i])
    out = np.zeros(n)
    divr = np.full(n, 2.0)
    shift_density(n, x, z, kind, vol, rho, sx, sz, nbr, nn, H, True, lx, divr, 1.5, out,
                  False)
    return dict(n=n, x=x, z=z, kind=kind, vol=vol, rho=rho, sx=sx, sz=sz, gcx=gcx,
                gcz=gcz, nbr=nbr, nn=nn, lx=lx, nz=nz, divr=divr, drs=out, r=r, near=near)


def test_consistent_density_change_of_a_shift_down_grad_c_rarefies_on_average():
    # Why `consistent` changes a flowing run's answer (sph/shifting.py, README 'Tensile
    # clumping'): the shift's density change ``Delta rho_i = rho_i sum_j V_j (dr_i - dr_j)
    # . grad_i W_ij`` sums, over any set of particles, to exactly ``2 sum_i V_i rho dr_i .
    # grad C_i`` (the pair terms in dr_j, summed over i, give each j's own ``dr_j . grad
    # C_j``), and with the shift down the gradient, ``dr_i = a grad C_i`` with a < 0,
    # that is ``2 a sum_i V_i rho |grad C_i|^2 < 0``: on any disordered lattice the
    # shift's density change is a rarefaction, whatever the flow. Checked here on a
    # jittered periodic strip with the kernel `sph.integrate.shift_density` itself
    # (round-off only).
    import numpy as np

    s = _jittered_strip()
    vol, out = s["vol"], s["drs"]
    total = float(np.sum(vol * out))
    expected = 2.0 * 1000.0 * float(np.sum(vol * (s["sx"] * s["gcx"] + s["sz"] * s["gcz"])))
    assert total == pytest.approx(expected, rel=1e-9)
    assert expected < 0.0
    # not a surface effect or an edge effect of the strip: the interior rows alone lose
    # density on average too
    nz, z = s["nz"], s["z"]
    interior = (z > 3 * DP) & (z < (nz - 3) * DP)
    assert float(np.mean(out[interior])) < 0.0


def test_spread_shift_density_keeps_the_volume_change_and_removes_its_particle_scale():
    # `sph.integrate.spread_shift_density` (numerics.shifting.spread, README 'Tensile
    # clumping'): s_i = drs_i / rho_i becomes s_i + sum_j V_j W_ij (s_j - s_i) over the
    # bulk particles. Checked on the jittered strip, densities spread by 1 % so that
    # volumes and densities differ from particle to particle:
    import numpy as np

    from sph.integrate import spread_shift_density

    s = _jittered_strip(seed=11, rho_jitter=0.01)
    n, vol, rho, drs, divr = s["n"], s["vol"], s["rho"], s["drs"], s["divr"].copy()
    divr[s["z"] > (s["nz"] - 1) * DP] = 1.2       # the top row: a free surface
    args = (n, s["x"], s["z"], s["kind"], vol, rho)
    rest = (s["nbr"], s["nn"], H, True, s["lx"])
    out = np.zeros(n)
    spread_shift_density(*args, drs, divr, 1.5, *rest, out)
    bulk = divr >= 1.5
    # * the volume change sum_i V_i s_i is kept: the pair sum is antisymmetric (round-off)
    assert float(np.sum(vol * out / rho)) == pytest.approx(float(np.sum(vol * drs / rho)),
                                                           rel=1e-12)
    # * the surface particles keep their own change, exactly
    assert np.array_equal(out[~bulk], drs[~bulk])
    # * the particle-scale part goes: the part of s that differs from its own kernel
    #   average (Shepard, self included) falls to 0.38-0.43 of the raw one (measured
    #   2026-12-18 on seeds 3, 7 and 11; 1 for a spread that does nothing), while the
    #   longer-wavelength part and the mean stay (the whole spread falls only to 0.73-0.75)
    from sph.kernels import wendland_w

    near = s["near"] | np.eye(n, dtype=bool)
    w = np.where(near, np.vectorize(lambda q: wendland_w(q, H))(s["r"]), 0.0) * vol[None, :]

    def particle_scale(f):
        return f - (w @ f) / w.sum(axis=1)

    raw, spread = drs / rho, out / rho
    ratio = np.std(particle_scale(spread)[bulk]) / np.std(particle_scale(raw)[bulk])
    assert ratio < 0.5
    # * a uniform relative change is left as it is
    uniform = 1e-4 * rho
    spread_shift_density(*args, uniform, divr, 1.5, *rest, out)
    assert np.allclose(out, uniform, rtol=1e-13, atol=0.0)
