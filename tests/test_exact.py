"""Tests of `sph.exact` against the numbers tabulated in validation.md.

Most tables in validation.md are the section's own formula evaluated and printed to 3-4
significant figures. The principled tolerance for such a number is therefore half a unit
in its last printed digit (`assert_table`): the exact value must round to the printed one.
Identities that hold to round-off (closed form vs quadrature, capped model vs the creep
formula) are checked much more tightly, with the reason next to each tolerance.
"""

from __future__ import annotations

import itertools
import math
from decimal import Decimal

import numpy as np
import pytest
from scipy.integrate import quad

from sph import exact as ex

# Carbopol, validation.md "Conventions".
TAU_Y, K, N, RHO = 58.0, 35.0, 0.33, 1000.0


def assert_table(value: float, printed: str, scale: float = 1.0) -> None:
    """Assert ``value/scale`` rounds to the table entry ``printed``.

    Tolerance: half a unit in the last printed digit (plus 1e-9 of it for float
    round-off), since the tables are exact values rounded for printing.
    """
    exponent = Decimal(printed).as_tuple().exponent
    half_unit = 0.5 * 10.0**exponent
    got = value / scale
    assert abs(got - float(printed)) <= half_unit * (1.0 + 1e-9), (
        f"{got!r} does not round to table value {printed}"
    )


# --------------------------------------------------------------------------------------
# section 0.1 rheology table
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("gdot", "eta", "tau"),
    [(0.1, "743.7", "74.37"), (1.0, "93.0", "93.0"), (10.0, "13.28", "132.83"),
     (100.0, "2.180", "217.98")],
)
def test_rheology_table(gdot: float, eta: str, tau: str) -> None:
    # Tolerance: half a unit in the printed digit (table given to 3-5 s.f.).
    t = ex.hb_stress(gdot, TAU_Y, K, N)
    assert_table(t, tau)
    assert_table(t / gdot, eta)
    # With a cap far above the HB viscosity the capped law is the ideal one: exact to
    # round-off, so rel 1e-12.
    assert ex.capped_hb_stress(gdot, TAU_Y, K, N, 1e12) == pytest.approx(t, rel=1e-12)


def test_couette_wall_stress() -> None:
    # section 1.3: tau_wall = 132.8 Pa at V/L = 10 1/s and 93.0 Pa at 1 1/s; printed
    # to 4 and 3 s.f., so half a unit in the last digit.
    assert_table(ex.hb_stress(10.0, TAU_Y, K, N), "132.8")
    assert_table(ex.hb_stress(1.0, TAU_Y, K, N), "93.0")


def test_hb_stress_vectorised_and_odd() -> None:
    g = np.array([-10.0, 0.0, 10.0])
    t = ex.hb_stress(g, TAU_Y, K, N)
    assert isinstance(t, np.ndarray) and t.shape == (3,)
    # Pure arithmetic identities: exact to round-off.
    assert t[0] == pytest.approx(-t[2], rel=1e-15)
    assert t[1] == TAU_Y
    assert isinstance(ex.hb_stress(1.0, TAU_Y, K, N), float)


@pytest.mark.parametrize("mu_reg", [1e2, 1e3, 1e4, 1e5])
def test_capped_critical_shear_rate(mu_reg: float) -> None:
    gc = ex.capped_critical_shear_rate(TAU_Y, K, N, mu_reg)
    # brentq is run to ~machine precision in log(gdot): residual relative 1e-12.
    assert TAU_Y / gc + K * gc ** (N - 1.0) == pytest.approx(mu_reg, rel=1e-12)
    # Both branches of the capped law meet at gdot_c (continuity), to round-off.
    tau_c = mu_reg * gc
    assert ex.hb_stress(gc, TAU_Y, K, N) == pytest.approx(tau_c, rel=1e-12)
    g = np.array([0.5 * gc, 2.0 * gc])
    t = ex.capped_hb_stress(g, TAU_Y, K, N, mu_reg)
    assert t[0] == pytest.approx(mu_reg * g[0], rel=1e-14)
    assert t[1] == pytest.approx(ex.hb_stress(g[1], TAU_Y, K, N), rel=1e-14)


def test_capped_critical_shear_rate_bingham_and_degenerate() -> None:
    # Bingham has the closed form tau_y/(mu_reg - mu); exact to round-off.
    assert ex.capped_critical_shear_rate(TAU_Y, 35.0, 1.0, 1e3) == pytest.approx(
        TAU_Y / (1e3 - 35.0), rel=1e-14)
    assert math.isinf(ex.capped_critical_shear_rate(TAU_Y, 35.0, 1.0, 20.0))
    assert ex.capped_critical_shear_rate(0.0, 1e-3, 1.0, 1.0) == 0.0
    # Power law (tau_y = 0): closed form (k/mu)^(1/(1-n)).
    assert ex.capped_critical_shear_rate(0.0, K, N, 1e3) == pytest.approx(
        (K / 1e3) ** (1.0 / (1.0 - N)), rel=1e-14)
    with pytest.raises(ValueError):
        ex.capped_critical_shear_rate(TAU_Y, K, 1.5, 1e3)


def test_capped_hb_stress_zero_rate() -> None:
    # mu_reg is the viscosity at rest, so the stress is exactly 0 there.
    assert ex.capped_hb_stress(0.0, TAU_Y, K, N, 1e4) == 0.0


@pytest.mark.parametrize("mu_reg", [1e2, 1e4, 1e6])
def test_inverse_capped_flow_curve_round_trip(mu_reg: float) -> None:
    pos = np.geomspace(1e-3, 1e4, 60)
    tau = np.concatenate([-pos[::-1], [0.0], pos])
    gd = ex.inverse_capped_flow_curve(tau, TAU_Y, K, N, mu_reg)
    # Inverse then forward must give the stress back to round-off (rel 1e-11 leaves room
    # for the 1/n = 3 power amplifying the last bit); sign preserved, monotone.
    back = ex.capped_hb_stress(gd, TAU_Y, K, N, mu_reg)
    np.testing.assert_allclose(back, tau, rtol=1e-11, atol=0.0)
    assert np.all(np.sign(gd) == np.sign(tau))
    assert np.all(np.diff(gd) > 0.0)


def test_inverse_capped_flow_curve_branches() -> None:
    mu_reg = 1e3
    tau_c = mu_reg * ex.capped_critical_shear_rate(TAU_Y, K, N, mu_reg)
    # Exact branch formulas, compared to round-off.
    assert ex.inverse_capped_flow_curve(0.5 * tau_c, TAU_Y, K, N, mu_reg) == pytest.approx(
        0.5 * tau_c / mu_reg, rel=1e-14)
    assert ex.inverse_capped_flow_curve(300.0, TAU_Y, K, N, mu_reg) == pytest.approx(
        ((300.0 - TAU_Y) / K) ** (1.0 / N), rel=1e-14)


# --------------------------------------------------------------------------------------
# section 1.1 HB film
# --------------------------------------------------------------------------------------

# (theta, h [mm], h_p [mm], h_0 [mm], u_s, q, ubar) exactly as printed in validation.md.
FILM_TABLE = [
    (12, 30, "28.44", "1.56", "2.727e-7", "8.096e-9", "2.70e-7"),
    (12, 40, "28.44", "11.56", "8.674e-4", "3.270e-5", "8.18e-4"),
    (12, 50, "28.44", "21.56", "1.069e-2", "4.887e-4", "9.77e-3"),
    (18, 30, "19.13", "10.87", "2.244e-3", "6.248e-5", "2.08e-3"),
    (18, 40, "19.13", "20.87", "3.112e-2", "1.116e-3", "2.79e-2"),
    # DISCREPANCY: validation.md prints ubar = 3.06e-4 for this row, but its own q/h is
    # 6.109259e-6/0.020 = 3.0546e-4, i.e. 3.05e-4 to 3 s.f. We trust the formula.
    (24, 20, "14.54", "5.46", "3.230e-4", "6.109e-6", "3.05e-4"),
    (24, 30, "14.54", "15.46", "2.139e-2", "5.759e-4", "1.92e-2"),
    (24, 40, "14.54", "25.46", "0.1596", "5.577e-3", "0.139"),
    (24, 50, "14.54", "35.46", "0.6067", "2.606e-2", "0.521"),
]


def _film_flux(depth: float, slope: float, tau_y: float, k: float, n: float) -> float:
    # epsrel 1e-12: far below the 4 s.f. being checked, so quadrature error is irrelevant.
    h_p = ex.hb_film_plug_thickness(depth, slope, tau_y, k, n, RHO)
    pts = [depth - h_p] if 0.0 < depth - h_p < depth else None
    return quad(lambda z: ex.hb_film_profile(z, depth, slope, tau_y, k, n, RHO),
                0.0, depth, epsabs=0.0, epsrel=1e-12, limit=200, points=pts)[0]


@pytest.mark.parametrize(("theta", "h_mm", "hp", "h0", "us", "q", "ubar"), FILM_TABLE)
def test_film_table(theta, h_mm, hp, h0, us, q, ubar) -> None:
    # Tolerance: half a unit in the last printed digit of each column.
    h = h_mm * 1e-3
    h_p = ex.hb_film_plug_thickness(h, theta, TAU_Y, K, N, RHO)
    assert_table(h_p, hp, scale=1e-3)
    assert_table(h - h_p, h0, scale=1e-3)
    u_s = ex.hb_film_surface_speed(h, theta, TAU_Y, K, N, RHO)
    assert_table(u_s, us)
    flux = _film_flux(h, theta, TAU_Y, K, N)
    assert_table(flux, q)
    assert_table(flux / h, ubar)
    # The document's closed-form flux vs our quadrature of the profile: both exact, so
    # they agree to the quadrature accuracy (rel 1e-9).
    hh0 = h - h_p
    a = N / (N + 1) * (RHO * 9.81 * math.sin(math.radians(theta)) / K) ** (1 / N)
    q_closed = a * hh0 ** (1 + 1 / N) * (h - N * hh0 / (2 * N + 1))
    assert flux == pytest.approx(q_closed, rel=1e-9)


def test_film_bingham_cross_check() -> None:
    # section 1.1 Bingham cross-check (mu = 35, 24 deg, 40 mm): printed to 4 and 5 s.f.
    assert_table(ex.hb_film_surface_speed(0.04, 24, TAU_Y, 35.0, 1.0, RHO), "0.03696")
    assert_table(_film_flux(0.04, 24, TAU_Y, 35.0, 1.0), "1.1647e-3")


def test_film_newtonian_limit() -> None:
    # tau_y = 0, n = 1: u = G z (2h - z)/(2 mu); exact to round-off.
    mu, h, th = 2.0, 0.01, 30.0
    gd = RHO * 9.81 * math.sin(math.radians(th))
    z = np.linspace(0.0, h, 11)
    np.testing.assert_allclose(ex.hb_film_profile(z, h, th, 0.0, mu, 1.0, RHO),
                               gd * z * (2 * h - z) / (2 * mu), rtol=1e-13, atol=0.0)


def test_film_profile_shape() -> None:
    h, th = 0.04, 24.0
    h_p = ex.hb_film_plug_thickness(h, th, TAU_Y, K, N, RHO)
    z = np.linspace(-0.01, 0.05, 121)
    u = ex.hb_film_profile(z, h, th, TAU_Y, K, N, RHO)
    u_s = ex.hb_film_surface_speed(h, th, TAU_Y, K, N, RHO)
    # No slip, monotone, rigid plug above h - h_p; these are exact statements.
    assert u[z <= 0.0].max() == 0.0
    assert np.all(np.diff(u) >= 0.0)
    np.testing.assert_array_equal(u[z >= h - h_p + 1e-12], u_s)
    # A layer thinner than h_p does not flow at all.
    assert ex.hb_film_surface_speed(0.8 * h_p, th, TAU_Y, K, N, RHO) == 0.0


# --------------------------------------------------------------------------------------
# section 1.2 HB Poiseuille
# --------------------------------------------------------------------------------------

POISEUILLE_TABLE = [
    # (H [mm], G [Pa/m], k, n, y_0 [mm], u_p, Q)
    (10, 9810.0, K, N, "5.91", "1.532e-3", "2.814e-5"),
    (10, 19620.0, K, N, "2.96", "0.1122", "1.929e-3"),
    (20, 9810.0, K, N, "5.91", "0.2243", "7.717e-3"),
    (10, 9810.0, 35.0, 1.0, "5.91", "2.342e-3", "4.045e-5"),  # Bingham mu = 35
]


@pytest.mark.parametrize(("h_mm", "G", "k", "n", "y0", "up", "Q"), POISEUILLE_TABLE)
def test_poiseuille_table(h_mm, G, k, n, y0, up, Q) -> None:
    # Tolerance: half a unit in the last printed digit.
    H = h_mm * 1e-3
    y_0 = ex.hb_poiseuille_plug_half_width(H, G, TAU_Y, k, n)
    assert_table(y_0, y0, scale=1e-3)
    u_p = ex.hb_poiseuille_plug_speed(H, G, TAU_Y, k, n)
    assert_table(u_p, up)
    # epsrel 1e-12 with the yield surfaces as breakpoints: quadrature error negligible.
    flux = quad(lambda y: ex.hb_poiseuille_profile(y, H, G, TAU_Y, k, n), -H, H,
                epsabs=0.0, epsrel=1e-12, limit=200, points=[-y_0, y_0])[0]
    assert_table(flux, Q)
    # Document's closed form Q = 2 u_p [H - n (H - y0)/(2n+1)], to quadrature accuracy.
    assert flux == pytest.approx(2 * u_p * (H - n * (H - y_0) / (2 * n + 1)), rel=1e-9)


def test_poiseuille_profile_properties() -> None:
    H, G = 0.02, 9810.0
    y = np.linspace(-H, H, 81)
    u = ex.hb_poiseuille_profile(y, H, G, TAU_Y, K, N)
    y_0 = ex.hb_poiseuille_plug_half_width(H, G, TAU_Y, K, N)
    # Symmetric, no slip, flat plug: exact statements (round-off only).
    np.testing.assert_allclose(u, u[::-1], rtol=0.0, atol=1e-15)
    assert u[0] == 0.0 and u[-1] == 0.0
    u_p = ex.hb_poiseuille_plug_speed(H, G, TAU_Y, K, N)
    np.testing.assert_array_equal(u[np.abs(y) <= y_0], u_p)
    # Newtonian limit: u = G (H^2 - y^2)/(2 mu).
    np.testing.assert_allclose(ex.hb_poiseuille_profile(y, H, G, 0.0, 3.0, 1.0),
                               G * (H**2 - y**2) / 6.0, rtol=1e-13, atol=1e-18)
    # No flow when the plug fills the gap.
    assert ex.hb_poiseuille_plug_speed(0.005, G, TAU_Y, K, N) == 0.0


# --------------------------------------------------------------------------------------
# section 1.4 capped model
# --------------------------------------------------------------------------------------

MU_REGS = [1e2, 1e3, 1e4, 1e5]
# Film surface speeds printed in validation.md section 1.4, one column per eta_max.
CAPPED_FILM_TABLE = [
    (24.0, 0.040, ["0.1683", "0.1602", "0.1597", "0.1596"]),  # flowing
    (12.0, 0.020, ["4.08e-3", "4.08e-4", "4.08e-5", "4.08e-6"]),  # static
    (24.0, 0.010, ["2.0e-3", "2.0e-4", "2.0e-5", "2.0e-6"]),  # static
]


@pytest.mark.parametrize(("theta", "h", "printed"), CAPPED_FILM_TABLE)
def test_capped_film_table(theta: float, h: float, printed: list[str]) -> None:
    for mu_reg, p in zip(MU_REGS, printed, strict=True):
        u_s = ex.capped_film_surface_speed(h, theta, TAU_Y, K, N, mu_reg, RHO)
        # Tolerance: half a unit in the last printed digit.
        assert_table(u_s, p)
        if theta == 24.0 and h == 0.040:
            continue
        # Static cases: the bed stress is below tau_c, so the layer is Newtonian with
        # mu_reg and the creep formula is exact (rel 1e-12), not just to the 3 s.f. the
        # document claims.
        assert u_s == pytest.approx(ex.creep_speed(h, theta, mu_reg, RHO), rel=1e-12)
        assert f"{ex.creep_speed(h, theta, mu_reg, RHO):.2e}" == f"{float(p):.2e}"


def test_creep_speed_example() -> None:
    # section 2.1: "4e-5 m/s at 12 deg, h = 20 mm, eta_max = 1e4", printed to 1 s.f.
    assert_table(ex.creep_speed(0.02, 12.0, 1e4, RHO), "4e-5")


@pytest.mark.parametrize("mu_reg", [1e2, 1e3, 1e4])
@pytest.mark.parametrize(("theta", "h"), [(24.0, 0.040), (12.0, 0.020), (24.0, 0.030)])
def test_capped_film_matches_quadrature(mu_reg: float, theta: float, h: float) -> None:
    # The analytic piecewise profile vs direct quadrature of the inverse flow curve
    # (section 1.4 definition). Breakpoint at the depth where tau = tau_c; epsrel 1e-11
    # so the two must agree to ~1e-9 relative to u_s.
    gd = RHO * 9.81 * math.sin(math.radians(theta))
    tau_c = mu_reg * ex.capped_critical_shear_rate(TAU_Y, K, N, mu_reg)
    z_c = h - tau_c / gd
    pts = [z_c] if 0.0 < z_c < h else None
    u_s = ex.capped_film_surface_speed(h, theta, TAU_Y, K, N, mu_reg, RHO)
    for z in np.linspace(0.0, h, 9)[1:]:
        u_q = quad(lambda s: ex.inverse_capped_flow_curve(gd * (h - s), TAU_Y, K, N, mu_reg),
                   0.0, z, epsabs=0.0, epsrel=1e-11, limit=200,
                   points=[p for p in (pts or []) if p < z] or None)[0]
        u_a = ex.capped_film_profile(z, h, theta, TAU_Y, K, N, mu_reg, RHO)
        assert u_a == pytest.approx(u_q, rel=1e-9, abs=1e-9 * u_s)


def test_capped_film_tends_to_ideal() -> None:
    h, th = 0.04, 24.0
    z = np.linspace(0.0, h, 41)
    ideal = ex.hb_film_profile(z, h, th, TAU_Y, K, N, RHO)
    errs = [np.abs(ex.capped_film_profile(z, h, th, TAU_Y, K, N, m, RHO) - ideal).max()
            for m in [1e2, 1e3, 1e4, 1e5, 1e6, 1e8]]
    # The error must shrink monotonically with the cap ...
    assert all(b < a for a, b in itertools.pairwise(errs))
    # ... and be negligible for a very stiff cap: the pseudo-plug extra shear scales
    # like 1/mu_reg, so 1e-6 of u_s at mu_reg = 1e8 is a generous bound.
    assert errs[-1] < 1e-6 * ideal.max()
    # The capped layer is always at least as fast as the ideal one (mu_eff <= eta_HB).
    assert np.all(ex.capped_film_profile(z, h, th, TAU_Y, K, N, 1e3, RHO) >= ideal)


@pytest.mark.parametrize("mu_reg", [1e2, 1e3, 1e4])
@pytest.mark.parametrize(("H", "G"), [(0.02, 9810.0), (0.01, 9810.0), (0.01, 19620.0)])
def test_capped_poiseuille_matches_quadrature(mu_reg: float, H: float, G: float) -> None:
    # Analytic piecewise profile vs quadrature of section 1.4's channel integral; same
    # reasoning and tolerance as the film.
    y_c = mu_reg * ex.capped_critical_shear_rate(TAU_Y, K, N, mu_reg) / G
    u0 = ex.capped_poiseuille_centre_speed(H, G, TAU_Y, K, N, mu_reg)
    for y in np.linspace(0.0, H, 9)[:-1]:
        pts = [y_c] if y < y_c < H else None
        u_q = quad(lambda s: ex.inverse_capped_flow_curve(G * s, TAU_Y, K, N, mu_reg),
                   y, H, epsabs=0.0, epsrel=1e-11, limit=200, points=pts)[0]
        u_a = ex.capped_poiseuille_profile(y, H, G, TAU_Y, K, N, mu_reg)
        assert u_a == pytest.approx(u_q, rel=1e-9, abs=1e-9 * u0)
        # even in y
        assert ex.capped_poiseuille_profile(-y, H, G, TAU_Y, K, N, mu_reg) == u_a


def test_capped_poiseuille_tends_to_ideal() -> None:
    H, G = 0.02, 9810.0
    y = np.linspace(-H, H, 81)
    ideal = ex.hb_poiseuille_profile(y, H, G, TAU_Y, K, N)
    errs = [np.abs(ex.capped_poiseuille_profile(y, H, G, TAU_Y, K, N, m) - ideal).max()
            for m in [1e2, 1e3, 1e4, 1e5, 1e6, 1e8]]
    assert all(b < a for a, b in itertools.pairwise(errs))
    # Same 1/mu_reg argument as for the film.
    assert errs[-1] < 1e-6 * ideal.max()
    # section 1.2 pass criterion for SPH is u_p within 1-2%; the cap used by the
    # reference study (1e4) must itself sit well inside that (here < 0.1%).
    u_c = ex.capped_poiseuille_centre_speed(H, G, TAU_Y, K, N, 1e4)
    assert u_c == pytest.approx(ex.hb_poiseuille_plug_speed(H, G, TAU_Y, K, N), rel=1e-3)


def test_capped_poiseuille_newtonian_when_wall_stress_below_tau_c() -> None:
    # Wall stress G H = 49 Pa < tau_y: the ideal fluid is static, the capped one is
    # exactly Newtonian with mu_reg (round-off tolerance).
    H, G, mu_reg = 0.005, 9810.0, 1e3
    y = np.linspace(-H, H, 11)
    np.testing.assert_allclose(ex.capped_poiseuille_profile(y, H, G, TAU_Y, K, N, mu_reg),
                               G * (H**2 - y**2) / (2 * mu_reg), rtol=1e-13, atol=1e-20)


# --------------------------------------------------------------------------------------
# section 2.1 stopping criterion
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize(
    ("theta", "hs"),
    [(12, "28.44"), (15, "22.84"), (18, "19.13"), (20, "17.29"), (22, "15.78"),
     (24, "14.54")],
)
def test_critical_depth_table(theta: float, hs: str) -> None:
    # Tolerance: half a unit in the last printed digit (0.005 mm).
    h_s = ex.critical_depth(TAU_Y, theta, RHO)
    assert_table(h_s, hs, scale=1e-3)
    # G_s = 1 exactly at h_s, and G_s = 1/0.8 at the "static" test depth (round-off).
    assert ex.static_yield_number(TAU_Y, h_s, theta, RHO) == pytest.approx(1.0, rel=1e-14)
    assert ex.static_yield_number(TAU_Y, 0.8 * h_s, theta, RHO) == pytest.approx(1.25,
                                                                              rel=1e-14)
    assert h_s == ex.hb_film_plug_thickness(0.1, theta, TAU_Y, K, N, RHO)


def test_critical_depth_horizontal() -> None:
    assert math.isinf(ex.critical_depth(TAU_Y, 0.0, RHO))


def test_bed_layers_are_far_below_h_s() -> None:
    # section 2.1: "beds 3-9 mm deep are far below h_s (14.5 mm at 24 deg)".
    assert_table(ex.critical_depth(TAU_Y, 24.0, RHO), "14.5", scale=1e-3)
    assert ex.static_yield_number(TAU_Y, 0.009, 24.0, RHO) > 1.5


# --------------------------------------------------------------------------------------
# section 1.5 Morris et al. transient channel flows
# --------------------------------------------------------------------------------------

L_M, NU_M, F_M, V0_M = 1e-3, 1e-6, 1e-4, 1.25e-5


def test_morris_poiseuille_limits() -> None:
    y = np.linspace(0.0, L_M, 41)
    u_max = F_M * L_M**2 / (8 * NU_M)
    assert_table(u_max, "1.25e-5")  # section 1.5 states u_max = 1.25e-5 m/s
    # Large t (10 s = 100 e-folding times of the slowest mode): the transient is below
    # e^-98, so the steady parabola holds to round-off.
    u_inf = ex.morris_poiseuille(y, 10.0, L_M, NU_M, F_M)
    np.testing.assert_allclose(u_inf, F_M / (2 * NU_M) * y * (L_M - y), rtol=1e-12,
                               atol=1e-20)
    assert ex.morris_poiseuille(L_M / 2, 10.0, L_M, NU_M, F_M) == pytest.approx(u_max,
                                                                                rel=1e-12)
    # t = 0: u vanishes up to the truncated tail, bounded by
    # sum_{m>=N} 4/((2m+1)^3 pi^3) F L^2/nu <= 8 u_max/(pi^3 (2N-1)^2).
    n_terms = 200
    bound = 8.0 * u_max / (math.pi**3 * (2 * n_terms - 1) ** 2)
    u0 = ex.morris_poiseuille(y, 0.0, L_M, NU_M, F_M, n_terms=n_terms)
    assert np.abs(u0).max() <= bound
    # Steady by t = 0.5 s with residual < 1% (section 1.5 text).
    u_half = ex.morris_poiseuille(L_M / 2, 0.5, L_M, NU_M, F_M)
    assert 0.99 * u_max < u_half < u_max


def test_morris_poiseuille_solves_pde() -> None:
    # Independent check of the series: u_t = nu u_yy + F at interior points, by central
    # differences (O(dt^2, dy^2) truncation ~1e-5 relative here, so rtol 1e-4 of F).
    t, dt, dy = 0.03, 1e-5, 1e-5
    y = np.linspace(0.2e-3, 0.8e-3, 7)
    u_t = (ex.morris_poiseuille(y, t + dt, L_M, NU_M, F_M)
           - ex.morris_poiseuille(y, t - dt, L_M, NU_M, F_M)) / (2 * dt)
    u_yy = (ex.morris_poiseuille(y + dy, t, L_M, NU_M, F_M)
            - 2 * ex.morris_poiseuille(y, t, L_M, NU_M, F_M)
            + ex.morris_poiseuille(y - dy, t, L_M, NU_M, F_M)) / dy**2
    np.testing.assert_allclose(u_t, NU_M * u_yy + F_M, rtol=0.0, atol=1e-4 * F_M)


def test_morris_couette_limits() -> None:
    y = np.linspace(0.1 * L_M, 0.9 * L_M, 33)
    # Large t: linear profile to round-off (transient below e^-98).
    np.testing.assert_allclose(ex.morris_couette(y, 10.0, L_M, NU_M, V0_M), V0_M * y / L_M,
                               rtol=1e-12)
    # t = 0: the 1/m series converges slowly. By Abel summation its tail after N terms
    # is bounded by 2 V0/(pi (N+1) |cos(pi y/(2L))|) in the interior; we test that bound.
    n_terms = 200
    bound = 2 * V0_M / (math.pi * (n_terms + 1) * np.abs(np.cos(np.pi * y / (2 * L_M))))
    u0 = ex.morris_couette(y, 0.0, L_M, NU_M, V0_M, n_terms=n_terms)
    assert np.all(np.abs(u0) <= bound)
    # Walls: u(0) = 0 and u(L) = V0 for t > 0 (sin terms vanish there; round-off).
    assert ex.morris_couette(0.0, 0.01, L_M, NU_M, V0_M) == 0.0
    assert ex.morris_couette(L_M, 0.01, L_M, NU_M, V0_M) == pytest.approx(V0_M, rel=1e-12)


def test_morris_broadcasting() -> None:
    y = np.linspace(0.0, L_M, 5)
    t = np.array([[0.01], [0.1]])
    u = ex.morris_poiseuille(y, t, L_M, NU_M, F_M)
    assert u.shape == (2, 5)
    # Row i equals the scalar-t call (same arithmetic).
    np.testing.assert_allclose(u[1], ex.morris_poiseuille(y, 0.1, L_M, NU_M, F_M),
                               rtol=1e-15)
    with pytest.raises(ValueError):
        ex.morris_couette(y, -1.0, L_M, NU_M, V0_M)


# --------------------------------------------------------------------------------------
# section 3.2 Martin & Moyce
# --------------------------------------------------------------------------------------

def test_martin_moyce_tables() -> None:
    assert ex.MARTIN_MOYCE_T.shape == ex.MARTIN_MOYCE_Z.shape == (15,)
    assert ex.MARTIN_MOYCE_SMALL_T.shape == ex.MARTIN_MOYCE_SMALL_Z.shape == (10,)
    # Spot values copied from validation.md (exact decimal literals).
    assert (ex.MARTIN_MOYCE_T[0], ex.MARTIN_MOYCE_Z[0]) == (0.832, 1.217)
    assert (ex.MARTIN_MOYCE_T[-1], ex.MARTIN_MOYCE_Z[-1]) == (9.237, 13.970)
    assert (ex.MARTIN_MOYCE_SMALL_T[0], ex.MARTIN_MOYCE_SMALL_Z[0]) == (0.849, 1.245)
    assert (ex.MARTIN_MOYCE_SMALL_T[-1], ex.MARTIN_MOYCE_SMALL_Z[-1]) == (5.316, 6.717)
    for t, z in [(ex.MARTIN_MOYCE_T, ex.MARTIN_MOYCE_Z),
                 (ex.MARTIN_MOYCE_SMALL_T, ex.MARTIN_MOYCE_SMALL_Z)]:
        assert np.all(np.diff(t) > 0) and np.all(np.diff(z) > 0)
        # Physical sanity: slower than Ritter (Z = 1 + 2T), as section 3.2 says.
        assert np.all(z < 1.0 + 2.0 * t)
    with pytest.raises(ValueError):
        ex.MARTIN_MOYCE_T[0] = 0.0  # read-only reference data


def test_martin_moyce_front() -> None:
    # At the nodes np.interp returns the data exactly; midway it is the mean.
    np.testing.assert_array_equal(ex.martin_moyce_front(ex.MARTIN_MOYCE_T), ex.MARTIN_MOYCE_Z)
    mid = 0.5 * (ex.MARTIN_MOYCE_T[2] + ex.MARTIN_MOYCE_T[3])
    assert ex.martin_moyce_front(mid) == pytest.approx(
        0.5 * (ex.MARTIN_MOYCE_Z[2] + ex.MARTIN_MOYCE_Z[3]), rel=1e-14)
    assert isinstance(ex.martin_moyce_front(2.0), float)
    for bad in (0.5, 10.0, [1.0, 9.5], np.nan):
        with pytest.raises(ValueError):
            ex.martin_moyce_front(bad)
