"""The shifting formulas of `sph.shifting` (both schemes), against hand-worked cases."""
import math

import pytest

from sph.kernels import wendland_w
from sph.shifting import shift_displacement, tensile_weight

H, DP = 1.3e-3, 1.0e-3
ARGS = dict(speed=0.1, dt=1e-4, h=H, dp=DP, coef=-10.0, tfs=1.5, clamp=0.1)


def test_tensile_weight_is_one_plus_r_at_the_lattice_spacing_and_grows_inside_it():
    assert tensile_weight(DP, H, DP, 0.2) == pytest.approx(1.2, rel=1e-14)
    # at half the spacing: 1 + R (W(dp/2)/W(dp))^4, a close pair counts 3-5x a lattice one
    q = wendland_w(0.5 * DP, H) / wendland_w(DP, H)
    assert tensile_weight(0.5 * DP, H, DP, 0.2) == pytest.approx(1 + 0.2 * q**4, rel=1e-14)
    assert 3.0 < tensile_weight(0.5 * DP, H, DP, 0.2) / 1.2 < 5.0
    assert tensile_weight(2.1 * H, H, DP, 0.2) == 1.0     # beyond the support
    assert tensile_weight(0.5 * DP, H, DP, 0.0) == 1.0    # R = 0: plain grad C


def _shift(g, gt, divr, tangential):
    return shift_displacement(g[0], g[1], gt[0], gt[1], divr, ARGS["speed"], ARGS["dt"],
                              H, DP, ARGS["coef"], ARGS["tfs"], ARGS["clamp"], tangential)


def test_lind_scales_the_whole_shift_by_the_surface_ramp():
    a = ARGS["coef"] * H * ARGS["speed"] * ARGS["dt"]
    g = (30.0, -40.0)
    for divr, f in ((1.4, 0.0), (1.75, 0.5), (2.0, 1.0), (2.3, 1.0)):
        sx, sz = _shift(g, g, divr, False)
        assert (sx, sz) == pytest.approx((a * f * g[0], a * f * g[1]), rel=1e-12, abs=0)


def test_delta_plus_keeps_the_tangential_part_and_ramps_only_the_normal_one():
    a = ARGS["coef"] * H * ARGS["speed"] * ARGS["dt"]
    g = (0.0, -50.0)          # grad C: the surface normal is +z
    gt = (20.0, -60.0)        # the weighted sum: tangential 20, normal -60
    assert _shift(g, gt, 1.4, True) == (0.0, 0.0)          # at the surface: no shift
    sx, sz = _shift(g, gt, 1.75, True)                     # f = 0.5
    assert sx == pytest.approx(a * 20.0, rel=1e-12)
    assert sz == pytest.approx(a * -60.0 * 0.5, rel=1e-12)
    sx, sz = _shift(g, gt, 2.0, True)                      # interior: the whole sum
    assert (sx, sz) == pytest.approx((a * 20.0, a * -60.0), rel=1e-12)
    # the normal need not be along an axis: the part along grad C is what is ramped
    c, s = math.cos(0.3), math.sin(0.3)
    rot = lambda v: (c * v[0] - s * v[1], s * v[0] + c * v[1])  # noqa: E731
    rx, rz = _shift(rot(g), rot(gt), 1.75, True)
    assert (rx, rz) == pytest.approx(rot((a * 20.0, a * -30.0)), rel=1e-12)


def test_both_schemes_clamp_each_component():
    big = (1e9, -1e9)
    lim = ARGS["clamp"] * DP
    for tangential in (False, True):
        sx, sz = _shift(big, big, 2.0, tangential)
        assert (abs(sx), abs(sz)) == (lim, lim)
