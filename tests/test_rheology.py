"""Regularised HB law and the shear-rate convention (validation.md section 0.1)."""
import numpy as np
import pytest

from sph import exact
from sph.rheology import hb_viscosity, hb_viscosity_np, shear_rate_norm

CARBOPOL = dict(tau_y=58.0, k=35.0, n=0.33)


@pytest.mark.parametrize(
    "gdot, eta, tau",
    # validation.md section 0.1 table, given to 4 significant figures
    [(0.1, 743.7, 74.37), (1.0, 93.0, 93.0), (10.0, 13.28, 132.83), (100.0, 2.180, 217.98)],
)
def test_hb_table(gdot, eta, tau):
    # the table is printed to 4 s.f.: half a unit of the last digit is < 1e-3 relative
    mu = hb_viscosity(gdot, mu_reg=1e9, **CARBOPOL)
    assert mu == pytest.approx(eta, rel=1e-3)
    assert mu * gdot == pytest.approx(tau, rel=1e-3)


def test_cap_and_zero_shear():
    # below the critical shear rate the cap holds exactly; at gdot = 0 the cap is returned
    gc = exact.capped_critical_shear_rate(mu_reg=1e4, **CARBOPOL)
    assert hb_viscosity(0.5 * gc, mu_reg=1e4, **CARBOPOL) == 1e4
    assert hb_viscosity(0.0, mu_reg=1e4, **CARBOPOL) == 1e4
    assert hb_viscosity(2.0 * gc, mu_reg=1e4, **CARBOPOL) < 1e4
    # continuity at the switch (the reference's hard floor made it jump)
    assert hb_viscosity(gc * (1 + 1e-9), mu_reg=1e4, **CARBOPOL) == pytest.approx(1e4, rel=1e-6)


def test_vectorised_matches_scalar():
    g = np.logspace(-3, 3, 25)
    vec = hb_viscosity_np(g, mu_reg=1e3, **CARBOPOL)
    ref = [hb_viscosity(x, mu_reg=1e3, **CARBOPOL) for x in g]
    np.testing.assert_allclose(vec, ref, rtol=1e-12)
    np.testing.assert_allclose(vec * g, exact.capped_hb_stress(g, mu_reg=1e3, **CARBOPOL),
                               rtol=1e-12)


def test_shear_rate_convention():
    # simple shear u = G z: gdot_xz = G, |gdot| = G (not 2G, not G/sqrt 2)
    G = 3.7
    assert shear_rate_norm(0.0, G, 0.0) == pytest.approx(G, rel=1e-15)
    # planar extension u = (e x, -e z): gdot_xx = 2e, gdot_zz = -2e -> |gdot| = 2e
    e = 0.8
    assert shear_rate_norm(2 * e, 0.0, -2 * e) == pytest.approx(2 * e, rel=1e-15)
