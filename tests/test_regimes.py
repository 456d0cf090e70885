"""The regime classifier: one synthetic dataset per regime of science.md section 5, built
to show it, and the profile-shape counts on profiles of known shape."""
import numpy as np
import pytest

from analysis.regimes import REGIMES, classify, features, profile_shape, ramp
from tests._synthetic import diagnostics_like

T = np.arange(0.0, 10.01, 0.5)
DZ = 0.001


def column(h_b, top=0.025):
    return np.arange(-h_b + 0.5 * DZ, top, DZ)


def integrate(z, g):
    """A velocity profile from its gradient g(z), zero at the bottom of the column."""
    return np.concatenate([[0.0], np.cumsum(0.5 * (g[1:] + g[:-1]) * np.diff(z))])


def profile(h_b, gradient):
    z = column(h_b)
    return z, integrate(z, np.array([gradient(zz) for zz in z]))


# gradients g(z) in 1/s describing each regime's profile (science.md section 5)
def g_rigid(z):          # shear zone at the surge base, plug above, bed at rest
    return 4.0 if 0.0 <= z < 0.005 else 0.0


def g_lubrication(z, h_b=0.003):   # one shear zone at the channel floor, one plug
    return 4.0 if -h_b <= z < -h_b + 0.004 else 0.0


def g_shallow(z):        # a single shear zone with a shoulder at the interface
    return 4.0 if -0.006 <= z < -0.002 else (2.0 if z < 0.003 else 0.0)


def g_deep(z):           # bed and surge shear zones joined by an inflection, one plug
    if -0.030 <= z < -0.024:
        return 4.0
    if z < 0.0:
        return 1.6
    return 4.0 if z < 0.005 else 0.0


def g_plunging(z):       # two shear zones each with its plug
    if -0.030 <= z < -0.025:
        return 4.0
    if z < -0.005:
        return 0.0
    return 4.0 if z < 0.003 else 0.0


CONTROL = diagnostics_like(T, h_b=0.0, reach=0.30)
CASES = {
    "rigid": dict(h_b=0.006, reach=0.30, bed_momentum_fraction=0.001, displaced=0.0,
                  penetration=0.0, bed_leads=0.0, g=g_rigid),
    "surfing": dict(h_b=0.006, reach=0.285, bed_momentum_fraction=0.03, displaced=0.15,
                    penetration=0.0003, bed_leads=0.0, g=g_rigid),
    "lubrication": dict(h_b=0.003, reach=0.33, bed_momentum_fraction=0.15, displaced=0.95,
                        penetration=0.0003, bed_leads=0.0, g=g_lubrication),
    "shallow_ploughing": dict(h_b=0.006, reach=0.27, bed_momentum_fraction=0.10,
                              displaced=0.8, penetration=0.0012, bed_leads=0.7, g=g_shallow),
    "deep_ploughing": dict(h_b=0.030, reach=0.26, bed_momentum_fraction=0.10, displaced=0.2,
                           penetration=0.006, bed_leads=0.7, g=g_deep),
    "plunging": dict(h_b=0.030, reach=0.25, bed_momentum_fraction=0.35, displaced=0.5,
                     penetration=0.024, bed_leads=0.3, g=g_plunging),
}


def case(name):
    c = dict(CASES[name])
    z, u = profile(c["h_b"], c.pop("g"))
    return diagnostics_like(T, profile=u, z=z, **c)


@pytest.mark.parametrize("name", REGIMES)
def test_each_regime_is_recognised_with_confidence(name):
    f = features(case(name), CONTROL)
    c = classify(f)
    assert c.name == name, c.reason
    assert c.confidence > 0.5, c.reason
    assert c.reason.startswith(name)
    assert len(c.scores) == 6 and max(c.scores) == c.scores[c.regime]


def test_features_are_measured_not_looked_up():
    f = features(case("shallow_ploughing"), CONTROL)
    assert f["reach_ratio"] == pytest.approx(0.27 / 0.30)
    assert f["penetration_ratio"] == pytest.approx(0.2)
    assert f["bed_entrained"] == pytest.approx(0.8)
    # bed leads the front in the last 14 of 21 frames; the surge is on the bed in 16
    on_bed = np.linspace(-0.08, 0.3, T.size) >= 0
    leads = np.arange(T.size) >= 0.3 * T.size
    assert (on_bed.sum(), leads.sum()) == (16, 14)
    assert f["dam_fraction"] == pytest.approx(14 / 16)


@pytest.mark.parametrize("g, zones, plugs, inflections", [
    (g_rigid, 1, 1, 0),
    (g_lubrication, 1, 1, 0),
    (g_shallow, 1, 1, 0),
    (g_deep, 2, 1, 1),
    (g_plunging, 2, 2, 0),
])
def test_profile_shape_counts(g, zones, plugs, inflections):
    z, u = profile(0.030, g)
    s = profile_shape(u, z)
    assert (s["shear_zones"], s["plugs"], s["inflections"]) == (zones, plugs, inflections)


def test_profile_shape_of_an_empty_or_still_profile_is_unknown():
    assert np.isnan(profile_shape(np.zeros(10), np.arange(10.0))["shear_zones"])
    assert np.isnan(profile_shape(np.array([np.nan] * 3), np.arange(3.0))["plugs"])


def test_unmeasured_feature_is_no_evidence():
    assert ramp(np.nan, 0, 1) == 0.5
    assert ramp(-1, 0, 1) == 0.0 and ramp(2, 0, 1) == 1.0 and ramp(0.25, 0, 1) == 0.25
    # without a control the reach ratio is unknown: the surfing case is still surfing,
    # with a lower confidence than with the control
    f = features(case("surfing"), None)
    assert np.isnan(f["reach_ratio"])
    c = classify(f)
    assert c.name == "surfing"
    assert c.confidence < classify(features(case("surfing"), CONTROL)).confidence
