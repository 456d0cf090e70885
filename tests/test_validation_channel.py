"""Channel validation (validation.md sections 1.2, 1.4, 1.5, 6.5): periodic plane channel
between no-slip plates, driven by a body force along x (``slope_deg = 90``, ``g = f``).

* HB plane Poiseuille against the exact solution of the *regularised* (capped) law,
  `sph.exact.capped_poiseuille_*`, which is what the solver can converge to for any
  ``mu_reg`` (section 1.4). A small cap keeps the explicit viscous step affordable.
* Newtonian start-up Poiseuille (Morris, Fox & Zhu 1997) against the Fourier series at
  several times, and its convergence with resolution.
* Conservation of mass: particle masses are constants, so the fluid mass must be
  unchanged to the last bit however the slots are re-sorted.

Profiles are compared on the particles themselves (no interpolation), with the wall
surfaces at ``z = 0`` and ``z = gap`` as laid out by the ``channel`` scene.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from sph import exact
from sph.integrate import Stepper
from sph.options import Numerics, Shifting
from sph.particles import Phase, PhaseTable
from sph.scenes import build_scene

# Carbopol (validation.md "Conventions"), SI units.
TAU_Y, K, N, RHO = 58.0, 35.0, 0.33, 1000.0
G_EARTH = 9.81


def make_channel(ncross: int, gap: float, f: float, phase: Phase, c0: float,
                 length_dp: int = 12, h_over_dp: float = 1.3,
                 viscosity: str = "implicit", cfl: float = 0.2,
                 time_stepping: str = "acoustic",
                 shifting: Shifting | None = None) -> tuple[Stepper, float]:
    """A periodic channel ``ncross`` particles across, driven by body force ``f``
    (``shifting``: the default's when None)."""
    dp = gap / ncross
    num = Numerics(dp=dp, c0=c0, slope_deg=90.0, g=f, h_over_dp=h_over_dp,
                   viscosity=viscosity, cfl=cfl, time_stepping=time_stepping,
                   shifting=shifting if shifting is not None else Shifting())
    phases = PhaseTable([phase])
    scene = build_scene({"type": "channel", "length": length_dp * dp, "gap": gap},
                        phases, num)
    return Stepper(scene.particles, phases, num, scene.domain), dp


def run_to(st: Stepper, t_end: float) -> None:
    while st.t < t_end - 1e-12:
        st.advance(t_end)


def fluid(st: Stepper) -> np.ndarray:
    return st.pa.kind == 0


def stress_norm(pa) -> np.ndarray:
    """``|tau| = sqrt(tau:tau/2)`` (validation.md section 0.1 convention)."""
    return np.sqrt(0.5 * (pa.txx**2 + pa.tzz**2) + pa.txz**2)


def layer_means(coord: np.ndarray, values: np.ndarray, dp: float):
    """Mean coordinate and value per lattice layer (layers ``dp`` thick from 0)."""
    idx = np.floor(coord / dp + 1e-9).astype(int)
    keys = np.unique(idx)
    c = np.array([coord[idx == k].mean() for k in keys])
    v = np.array([values[idx == k].mean() for k in keys])
    return c, v


# --------------------------------------------------------------------------------------
# HB plane Poiseuille (sections 1.2, 1.4)
# --------------------------------------------------------------------------------------

HB_H = 0.010            # half-width [m]
HB_F = 2.0 * G_EARTH    # body force [m/s2]: G = rho f = 19620 Pa/m
HB_MU_REG = 20.0        # cap [Pa s]: dt_visc = 0.2 rho h^2/mu_reg ~ 4e-6 s at 40 across
# (explicit runs); the sheared layer near the walls has mu_eff ~ 3 Pa s, far below the
# cap, so a small cap changes the plug (the exact regularised solution accounts for it),
# not the wall layer. Measured centre speed +3.3 / +2.7 / +2.3 / +1.9 % at 20 / 30 / 40 /
# 60 across (h = 1.3 dp); the error sits where mu_eff varies fastest (30 % per layer
# between the walls and the cap).
HB_C0 = 2.0             # >= 10 x the plug speed 0.12 m/s (Mach < 0.06)
HB_T_END = 0.3          # the centre speed is within 0.4 % of its final value by then


def _hb_run(ncross: int, viscosity: str = "implicit", scheme: str = "acoustic") -> dict:
    st, dp = make_channel(ncross, 2 * HB_H, HB_F,
                          Phase("carbopol", RHO, TAU_Y, K, N, HB_MU_REG), HB_C0,
                          viscosity=viscosity, time_stepping=scheme)
    m0 = st.pa.by_pid("mass")
    kind0 = st.pa.by_pid("kind")
    run_to(st, HB_T_END)
    return {"st": st, "dp": dp, "ncross": ncross, "m0": m0, "kind0": kind0}


# 30 and 40 across (the brief: within 3 % from 30 across), and both viscous treatments
# on the same checks (the implicit one is the default).
@pytest.fixture(scope="module", params=[(30, "implicit"), (40, "implicit"), (40, "explicit")],
                ids=["30-implicit", "40-implicit", "40-explicit"])
def hb(request, scheme):
    return _hb_run(*request.param, scheme=scheme)


def _check_hb_centre(run: dict, tol: float) -> float:
    st, dp = run["st"], run["dp"]
    pa, fl = st.pa, fluid(st)
    y = pa.z[fl] - HB_H
    centre = np.abs(y) < dp  # the two layers either side of the centre line (|y| = dp/2)
    u_c = pa.u[fl][centre].mean()
    u_exact = exact.capped_poiseuille_centre_speed(HB_H, RHO * HB_F, TAU_Y, K, N, HB_MU_REG)
    rel = u_c / u_exact - 1.0
    print(f"HB Poiseuille {run['ncross']} across: centre speed {u_c:.5f} m/s, "
          f"exact {u_exact:.5f} m/s, rel {rel:+.4f} (tol {tol})")
    assert abs(rel) < tol
    return rel


def _check_hb_plug(run: dict, tol_dp: float) -> None:
    st, dp = run["st"], run["dp"]
    pa, fl = st.pa, fluid(st)
    ay = np.abs(pa.z[fl] - HB_H)
    # layers of |y| (the lattice is symmetric about the centre line: |y| = (k + 1/2) dp)
    c, tau = layer_means(ay, stress_norm(pa)[fl], dp)
    # plug edge from the stress criterion |tau| = tau_y (validation.md section 6.3):
    # first layer outwards at or above tau_y, linear interpolation with the one inside.
    k = int(np.flatnonzero(tau >= TAU_Y)[0])
    assert k > 0, "no unyielded layer at the centre line"
    y_p = c[k - 1] + (TAU_Y - tau[k - 1]) / (tau[k] - tau[k - 1]) * (c[k] - c[k - 1])
    y_0 = exact.hb_poiseuille_plug_half_width(HB_H, RHO * HB_F, TAU_Y, K, N)
    print(f"HB Poiseuille {run['ncross']} across: plug half-width {y_p * 1e3:.3f} mm, "
          f"tau_y/G {y_0 * 1e3:.3f} mm, diff {(y_p - y_0) / dp:+.2f} dp (tol {tol_dp} dp)")
    assert abs(y_p - y_0) < tol_dp * dp


def test_hb_poiseuille_centre_speed(hb):
    # Tolerance 3 %: the spec asks for 1-2 % on the plug speed at the default case; the
    # brief for this smaller case asks for 3 %. It fails for a stress-norm factor-2 bug
    # (u ~ tau^(1/n) = tau^3 here), a wrong cap (exact centre speed moves 4 % between
    # mu_reg = 50 and the ideal law) or a wall that slips.
    _check_hb_centre(hb, 0.03)


def test_hb_poiseuille_plug_half_width(hb):
    # The stress criterion |tau| < tau_y locates the plug edge at y_0 = tau_y/G for any
    # cap (steady momentum balance gives tau = G y whatever the law). Tolerance: about
    # 2 dp (validation.md section 1.2); a factor-2 error in the stress norm would move
    # the edge by y_0/2 = 2.2 dp and fail.
    _check_hb_plug(hb, 2.0)


def test_hb_poiseuille_mass_exact(hb):
    # Mass is a per-particle constant (no summation density): after thousands of steps
    # with the plug carried four times round the period and the slots re-sorted, each
    # particle's mass, the fluid count and the total must be bitwise unchanged. The
    # total is summed in particle-id order with math.fsum (exactly rounded), so the
    # comparison is exact equality, not a tolerance.
    st = hb["st"]
    pa = st.pa
    assert sorted(pa.pid.tolist()) == list(range(pa.n)), "particle ids are not a permutation"
    m = pa.by_pid("mass")
    kind = pa.by_pid("kind")
    assert np.array_equal(kind, hb["kind0"]), "particles changed kind (lost or gained)"
    assert np.array_equal(m, hb["m0"])
    fl = kind == 0
    assert math.fsum(m[fl]) == math.fsum(hb["m0"][fl])


@pytest.mark.slow
def test_hb_poiseuille_60_across(scheme):
    # Higher resolution (60 across). The error must keep falling: measured +1.9 %
    # against +2.3 % at 40 across; tolerance 2 % (validation.md section 1.2: 1-2 %).
    rel40 = _check_hb_centre(_hb_run(40, scheme=scheme), 0.03)
    run = _hb_run(60, scheme=scheme)
    rel60 = _check_hb_centre(run, 0.02)
    assert abs(rel60) < abs(rel40)
    _check_hb_plug(run, 2.0)


# --------------------------------------------------------------------------------------
# Newtonian start-up Poiseuille (Morris, Fox & Zhu 1997; section 1.5)
# --------------------------------------------------------------------------------------

M_L = 1e-3      # channel width [m]
M_NU = 1e-6     # kinematic viscosity [m2/s]
M_F = 1e-4      # body force [m/s2]: u_max = F L^2/(8 nu) = 1.25e-5 m/s, Re = 0.0125
M_RHO = 1000.0
# c0 = 1e-2 m/s: 800 x u_max (density variation ~ (u/c0)^2 ~ 1e-6), and the acoustic
# bound 0.2 h/c0 = 1.3e-3 s (20 across) stays above the viscous bound
# 0.2 h^2/nu = 8.5e-4 s, so the acoustic step is not the bottleneck (about 600 steps
# to steady state).
M_C0 = 1e-2
M_UMAX = M_F * M_L**2 / (8.0 * M_NU)
# Morris's plotting times (t = 0.0225, 0.045, 0.1125 s) and the steady state: the
# slowest mode decays as exp(-pi^2 nu t/L^2), e-fold 0.101 s, < 1 % left at 0.5 s.
M_TIMES = (0.0225, 0.045, 0.1125, 0.5)


def _morris_errors(ncross: int, h_over_dp: float = 1.3, viscosity: str = "explicit",
                   scheme: str = "acoustic") -> dict[float, float]:
    """L2 error / u_max against the series at each of `M_TIMES`. Explicit by default:
    this is the test of the spatial operator (the implicit step's time error is tested
    in test_implicit)."""
    mu = M_NU * M_RHO
    st, _ = make_channel(ncross, M_L, M_F, Phase("water", M_RHO, 0.0, mu, 1.0, mu), M_C0,
                         length_dp=int(12 * h_over_dp / 1.3), h_over_dp=h_over_dp,
                         viscosity=viscosity, time_stepping=scheme)
    errors = {}
    for t in M_TIMES:
        run_to(st, t)
        pa, fl = st.pa, fluid(st)
        ue = exact.morris_poiseuille(pa.z[fl], st.t, M_L, M_NU, M_F)
        errors[t] = float(np.sqrt(np.mean((pa.u[fl] - ue) ** 2)) / M_UMAX)
    print(f"Morris Poiseuille {ncross} across, L2/u_max:",
          ", ".join(f"t={t}: {e:.4f}" for t, e in errors.items()))
    return errors


@pytest.fixture(scope="module")
def morris20(scheme):
    return _morris_errors(20, scheme=scheme)


@pytest.fixture(scope="module")
def morris10(scheme):
    return _morris_errors(10, scheme=scheme)


@pytest.mark.parametrize("t", M_TIMES)
def test_morris_poiseuille_l2(morris20, t):
    # Tolerance 2 % of u_max: validation.md section 1.5, "L2 error against the series
    # below about 1-2 % at 20-40 particles across". Early times test the viscous
    # operator in the interior, the steady state the wall condition as well.
    assert morris20[t] < 0.02, f"L2 error {morris20[t]:.4f} of u_max at t = {t} s"


def test_morris_poiseuille_converges(morris10, morris20):
    # Doubling the resolution must reduce the steady-state error: by at least 20 %
    # (a consistent first-order wall treatment halves it; 0.8 allows a pre-asymptotic
    # mix and still fails if the error stagnates at a resolution-independent level).
    t = M_TIMES[-1]
    print(f"steady L2/u_max: 10 across {morris10[t]:.4f}, 20 across {morris20[t]:.4f}")
    assert morris20[t] < 0.8 * morris10[t]


def test_morris_poiseuille_at_the_studys_kernel_size(scheme):
    # h = 2.8 dp (the study's value, about 100 neighbours, 6 wall layers) must work as
    # well: the same 2 % of u_max at every time (validation.md section 1.5). Its kernel
    # spans 5.6 dp, so it needs 40 across (measured 1.84 % steady; 4.4 % at 20 across).
    errors = _morris_errors(40, h_over_dp=2.8, scheme=scheme)
    assert max(errors.values()) < 0.02, errors


# --------------------------------------------------------------------------------------
# A sealed channel's volume under shifting (issue 17, README 'Tensile clumping')
# --------------------------------------------------------------------------------------

SEAL_NCROSS = 30
SEAL_WINDOW = (0.3, 1.2)   # after the start-up (the centre speed within 3 % by 0.3 s)
SEAL_SAMPLES = 19


def _sealed_density_change(shifting: Shifting, scheme: str) -> float:
    """The HB Poiseuille channel's mean fluid density over `SEAL_WINDOW` [ppm of rho0]:
    the least-squares line through `SEAL_SAMPLES` samples, times the window (the
    samples scatter 50-70 ppm about it with the acoustic waves of the start-up)."""
    st, _ = make_channel(SEAL_NCROSS, 2 * HB_H, HB_F,
                         Phase("carbopol", RHO, TAU_Y, K, N, HB_MU_REG), HB_C0,
                         time_stepping=scheme, shifting=shifting)
    ts = np.linspace(*SEAL_WINDOW, SEAL_SAMPLES)
    rho = []
    for t in ts:
        run_to(st, t)
        rho.append(1e6 * (st.pa.rho[fluid(st)].mean() / RHO - 1.0))
    change = np.polyfit(ts, rho, 1)[0] * (SEAL_WINDOW[1] - SEAL_WINDOW[0])
    print(f"sealed channel, shifting {shifting.scheme} (consistent={shifting.consistent}, "
          f"spread={shifting.spread}, {scheme}): mean density {rho[0]:+.0f} -> "
          f"{rho[-1]:+.0f} ppm, trend {change:+.0f} ppm over {SEAL_WINDOW} s")
    return float(change)


# Plates and periodic ends fix the fluid's area, so its mean density cannot change: a
# shift that spreads the particles without their density following is pushed back by the
# pressure, whose convergent flow the continuity equation counts as compression. Bound:
# 500 ppm over the 0.9 s window, a mean pressure change of rho c0^2 5e-4 = 2 Pa (3 % of
# tau_y). Measured 2026-12-18 over the window, acoustic and dual: the plain schemes gain
# 4580 and 4200 ppm (a secular +4700-5100 ppm/s, +21 Pa by 1.2 s; the peak speed
# 0.1322 against 0.1293 m/s with the shift counted, exact centre speed 0.1261); with
# the shift counted +340 and +354 ppm (lind), -24 and +11 ppm (delta-plus).
SEAL_TOL_PPM = 500.0


@pytest.mark.parametrize("shifting_scheme", ["lind", "delta-plus"])
def test_sealed_channel_keeps_its_mean_density_with_consistent_shifting(scheme,
                                                                        shifting_scheme):
    change = _sealed_density_change(Shifting(scheme=shifting_scheme, consistent=True),
                                    scheme)
    assert abs(change) < SEAL_TOL_PPM


@pytest.mark.parametrize("scheme", ["dual"])
def test_sealed_channel_keeps_its_mean_density_with_spread_consistent_shifting(scheme):
    # The shift's density change spread over the kernel (numerics.shifting.spread) keeps
    # its sum, so the channel's volume holds as with the raw change. Measured 2026-12-18
    # over the window: delta-plus +18 ppm (dual; acoustic -17 ppm; lind +366 and +340).
    change = _sealed_density_change(Shifting(scheme="delta-plus", consistent=True,
                                             spread=True), scheme)
    assert abs(change) < SEAL_TOL_PPM


@pytest.mark.xfail(strict=True, reason="known defect of the default (plain) shifting: it "
                   "spreads the particles without their density following, so a sealed "
                   "channel's mean density climbs secularly, +4700-5100 ppm/s (its mean "
                   "pressure +21 Pa by 1.2 s), as a free film swells")
def test_sealed_channel_keeps_its_mean_density_with_default_shifting(scheme):
    assert abs(_sealed_density_change(Shifting(), scheme)) < SEAL_TOL_PPM
