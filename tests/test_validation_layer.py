"""Free-surface layer validation on the periodic ``layer`` scene (validation.md sections
1.1, 1.4, 2.1, 6.2, 6.3): a uniform Carbopol layer on a no-slip bed inclined at
``slope_deg``, free surface on top, periodic along the slope.

* HB film (theta = 24 deg, h = 40 mm): surface speed against the exact solution of the
  capped law (`sph.exact.capped_film_surface_speed`, exact for any cap) and plug
  thickness from the stress criterion against ``h_p = tau_y/(rho g sin theta)``.
* The free surface of a steady film must not rise or sink (section 6.2).
* Yield (section 2.1, theta = 20 deg): a layer with G_s = 1.5 only creeps at the capped
  law's Newtonian creep speed and is unyielded everywhere; a layer with G_s = 0.8 is
  yielded at the bed and moves at the capped film speed.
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

TAU_Y, K, N, RHO = 58.0, 35.0, 0.33, 1000.0
G_EARTH = 9.81
LENGTH_DP = 12  # periodic length in dp: uniform along x, only > 3 neighbour cells needed


def make_layer(depth: float, nz: int, slope_deg: float, mu_reg: float, c0: float,
               shifting: bool = True, consistent: bool = False,
               viscosity: str = "implicit",
               time_stepping: str = "acoustic",
               shifting_scheme: str = "lind",
               spread: bool = False,
               diffusion_scheme: str = "fourtakas") -> tuple[Stepper, float]:
    dp = depth / nz
    num = Numerics(dp=dp, c0=c0, slope_deg=slope_deg, viscosity=viscosity,
                   shifting=Shifting(enabled=shifting, consistent=consistent,
                                     scheme=shifting_scheme, spread=spread),
                   time_stepping=time_stepping, density_diffusion_scheme=diffusion_scheme)
    phases = PhaseTable([Phase("carbopol", RHO, TAU_Y, K, N, mu_reg)])
    scene = build_scene({"type": "layer", "length": LENGTH_DP * dp, "depth": depth},
                        phases, num)
    return Stepper(scene.particles, phases, num, scene.domain), dp


def run_to(st: Stepper, t_end: float) -> None:
    while st.t < t_end - 1e-12:
        st.advance(t_end)


def stress_norm(pa) -> np.ndarray:
    return np.sqrt(0.5 * (pa.txx**2 + pa.tzz**2) + pa.txz**2)


def surface_height(st: Stepper, dp: float) -> float:
    """Free-surface height: mean z of the top particle of each column, plus dp/2."""
    fl = st.pa.kind == 0
    z = np.sort(st.pa.z[fl])
    return float(z[-LENGTH_DP:].mean() + 0.5 * dp)


def layer_thickness(st: Stepper) -> float:
    """Thickness of the layer from its centroid, ``2 mean(z)`` over the fluid (the wall's
    surface is ``z = 0``): ``N`` particles in a uniform layer of thickness ``H`` have
    ``mean(z) = H/2``. Unlike `surface_height` it does not change when particles trade
    places between rows (one particle leaving the top row moves that mean by up to
    ``1/LENGTH_DP`` = 0.083 dp), and any net upward move of the particles raises it."""
    fl = st.pa.kind == 0
    return float(2.0 * st.pa.z[fl].mean())


def hydrostatic_deviation(st: Stepper, dp: float) -> np.ndarray:
    """Per row of height ``dp`` from the floor, the mean of ``p - rho g cos(theta) (H -
    z)`` [Pa], ``H`` the `layer_thickness`: the exact film's pressure is hydrostatic with
    zero at its surface (NaN for a row that is empty at this instant)."""
    fl = st.pa.kind == 0
    z, p = st.pa.z[fl], st.pa.p[fl]
    dev = p - RHO * G_EARTH * math.cos(math.radians(F_SLOPE)) * (layer_thickness(st) - z)
    rows = np.floor(z / dp).astype(int)
    n = int(rows.max()) + 1
    total = np.bincount(rows, weights=dev, minlength=n)
    count = np.bincount(rows, minlength=n)
    with np.errstate(invalid="ignore"):
        return total / count


def surface_speed(st: Stepper) -> float:
    """Mean down-slope speed of the top ``LENGTH_DP`` particles (the surface row)."""
    fl = st.pa.kind == 0
    top = np.argsort(st.pa.z[fl])[-LENGTH_DP:]
    return float(st.pa.u[fl][top].mean())


# --------------------------------------------------------------------------------------
# HB film, theta = 24 deg, h = 40 mm (sections 1.1, 1.4)
# --------------------------------------------------------------------------------------

F_SLOPE, F_DEPTH, F_NZ = 24.0, 0.040, 20
# mu_reg = 25 Pa s: viscous bound 0.2 rho h^2/mu_reg = 5.4e-5 s equals the acoustic one
# (0.2 h/c0 with c0 = 10 m/s >= 10 sqrt(g h cos theta) = 6 m/s and 45 x u_s), so the cap
# costs nothing; the capped-law reference is exact for this cap (u_s = 0.2104 m/s
# against 0.1596 m/s for the ideal law).
F_MU_REG, F_C0 = 25.0, 10.0
# Spin-up: the surface speed is within 1 % of its final value after about 1 s.
F_T_END = 1.2


def film_run(nz: int, viscosity: str = "implicit", mu_reg: float = F_MU_REG,
             scheme: str = "acoustic"):
    """The film with the rheology isolated: shifting off (see the surface test)."""
    st, dp = make_layer(F_DEPTH, nz, F_SLOPE, mu_reg, F_C0,
                        shifting=False, viscosity=viscosity, time_stepping=scheme)
    run_to(st, F_T_END)
    return st, dp


# Both viscous treatments must pass the same checks (the implicit one is the default;
# this cap keeps the explicit one affordable).
@pytest.fixture(scope="module", params=["implicit", "explicit"])
def film(request, scheme):
    return film_run(F_NZ, request.param, scheme=scheme)


def check_film_surface_speed(st: Stepper, tol: float, mu_reg: float = F_MU_REG) -> None:
    us = surface_speed(st)
    ref = exact.capped_film_surface_speed(F_DEPTH, F_SLOPE, TAU_Y, K, N, mu_reg, RHO)
    rel = us / ref - 1.0
    print(f"film surface speed {us:.5f} m/s, exact (capped) {ref:.5f} m/s, rel {rel:+.4f}")
    assert abs(rel) < tol


def check_film_plug_thickness(st: Stepper, dp: float, tol: float) -> None:
    pa = st.pa
    fl = pa.kind == 0
    z, tau = pa.z[fl], stress_norm(pa)[fl]
    zs = surface_height(st, dp)
    idx = np.floor(z / dp).astype(int)
    keys = np.unique(idx)
    zc = np.array([z[idx == k].mean() for k in keys])
    tc = np.array([tau[idx == k].mean() for k in keys])
    # last layer (upwards) still yielded; interpolate to |tau| = tau_y with the next one
    k = int(np.flatnonzero(tc >= TAU_Y)[-1])
    z_y = zc[k] + (tc[k] - TAU_Y) / (tc[k] - tc[k + 1]) * (zc[k + 1] - zc[k])
    hp = zs - z_y
    ref = exact.hb_film_plug_thickness(F_DEPTH, F_SLOPE, TAU_Y, K, N, RHO)
    rel = hp / ref - 1.0
    print(f"film plug thickness {hp * 1e3:.3f} mm, exact {ref * 1e3:.3f} mm, rel {rel:+.4f}")
    assert abs(rel) < tol


def test_film_surface_speed(film):
    # Tolerance 5 %: u_s ~ h_0^(1+1/n) ~ h_0^4, so 5 % in u_s is 1.2 % (0.3 mm, 0.15 dp)
    # in the sheared thickness, or 1.3 % in the bed stress; a factor-2 error in the
    # stress norm, a slipping bed or a wrong cap fails by far more.
    check_film_surface_speed(film[0], 0.05)


def test_film_plug_thickness(film):
    # Plug thickness from the stress criterion |tau| < tau_y (section 6.3), measured
    # from the free surface; exact h_p = tau_y/(rho g sin theta) = 14.54 mm whatever the
    # cap (steady momentum balance: tau = rho g sin theta (h - z)). Tolerance 5 % (0.73 mm,
    # 0.36 dp): the stress must be right to about 3 Pa at the yield surface.
    check_film_plug_thickness(*film, 0.05)


def test_film_at_the_studys_cap(scheme):
    # The same film at mu_reg = 1e4 Pa s (science.md), only affordable with the implicit
    # step (explicit bound 1.4e-7 s against the acoustic 5.2e-5 s). A plug 1e3 times
    # stiffer than the yielded layer beneath: the harmonic pair viscosity keeps mu_reg
    # from leaking into the yielded layer (the arithmetic mean gave -8.2 % here).
    # Measured +4.4 % at 20 layers and +2.2 % at 40 (slow test below, 3 %); tolerance as
    # for the film above. No plug-thickness check: in a plug at this cap the particle
    # stress mu_reg |gdot| is dominated by the gradient noise (1e-2 1/s of noise reads
    # 100 Pa), so the stress criterion of section 6.3 finds the plug 31 % (20 layers) and
    # 14 % (40) too thin, while the velocities are right.
    st, _ = film_run(F_NZ, "implicit", mu_reg=1e4, scheme=scheme)
    check_film_surface_speed(st, 0.05, mu_reg=1e4)


@pytest.mark.slow
def test_film_at_the_studys_cap_40_layers(scheme):
    st, _ = film_run(40, "implicit", mu_reg=1e4, scheme=scheme)
    check_film_surface_speed(st, 0.03, mu_reg=1e4)


@pytest.mark.slow
def test_film_40_layers(scheme):
    # Full resolution (40 particles across the depth, section 1.1's upper end); same
    # tolerances and reasons as at 20.
    st, dp = film_run(40, scheme=scheme)
    check_film_surface_speed(st, 0.05)
    check_film_plug_thickness(st, dp, 0.05)


F_SAMPLES = 25    # surface samples over the window, every 0.05 s
# The film's pressure is hydrostatic (zero at the surface): each row's mean over the
# window within 2 % of the floor's 358 Pa. Measured 2026-12-25 (dual, the presets'
# shifting, over the window 1.2-2.4 s): at most 2.6 Pa under Fourtakas's diffusion,
# 3.9 Pa under Antuono's. The surge's free surface after the dam break sits 50-80 Pa
# below it at 4-1 mm (README, Antuono's density diffusion), which this bound would catch.
F_PRESSURE_TOL = 0.02


def _floor_pressure() -> float:
    return RHO * G_EARTH * math.cos(math.radians(F_SLOPE)) * F_DEPTH


def test_layer_thickness_of_the_initial_film_is_its_depth():
    # The measure the film's steadiness is judged by: 2 mean(z) of the initial lattice
    # (rows at (k + 1/2) dp above the wall) is the depth itself, to rounding.
    st, dp = make_layer(F_DEPTH, F_NZ, F_SLOPE, F_MU_REG, F_C0)
    assert layer_thickness(st) == pytest.approx(F_DEPTH, rel=1e-12)
    assert surface_height(st, dp) == pytest.approx(F_DEPTH, rel=1e-12)


def _film_surface_window(consistent: bool, scheme: str = "acoustic",
                         shifting_scheme: str = "lind", spread: bool = False,
                         diffusion_scheme: str = "fourtakas"):
    """The free surface's secular change between ``F_T_END`` and ``2 F_T_END``: the
    least-squares line through ``F_SAMPLES`` samples of the layer's thickness [dp]
    (`layer_thickness`) and of its surface speed (relative), times the window. The
    thickness, not the top row's height: as particles trade places between the top rows
    that height jumps (one particle by up to 0.083 dp; a ``consistent`` film's fell 0.18
    dp in its first 0.6 s, 0.22 dp under ``delta-plus``, 2026-12-18, while its
    thickness changed by -0.007 and -0.017 dp), which a trend over a 0.01 dp bound
    cannot tell from a volume change."""
    st, dp = make_layer(F_DEPTH, F_NZ, F_SLOPE, F_MU_REG, F_C0, shifting=True,
                        consistent=consistent, time_stepping=scheme,
                        shifting_scheme=shifting_scheme, spread=spread,
                        diffusion_scheme=diffusion_scheme)
    run_to(st, F_T_END)
    ts = np.linspace(F_T_END, 2.0 * F_T_END, F_SAMPLES)
    zs, tops, us, devs = [], [], [], []
    for t in ts:
        run_to(st, t)
        zs.append(layer_thickness(st) / dp)
        tops.append(surface_height(st, dp) / dp)
        us.append(surface_speed(st))
        devs.append(hydrostatic_deviation(st, dp))
    dz = np.polyfit(ts, zs, 1)[0] * F_T_END
    dtop = np.polyfit(ts, tops, 1)[0] * F_T_END
    du = np.polyfit(ts, us, 1)[0] * F_T_END / float(np.mean(us))
    print(f"shifting {shifting_scheme} (consistent={consistent}, spread={spread}, "
          f"{scheme}): layer "
          f"thickness trend {dz:+.4f} dp (top row {dtop:+.4f} dp), surface speed trend "
          f"{100 * du:+.2f} % between t = {F_T_END} and {2 * F_T_END} s (mean thickness "
          f"{np.mean(zs):.4f} dp, speed {np.mean(us):.5f} m/s)")
    dev = np.mean(devs, axis=0)
    print("pressure - hydrostatic per row from the floor, mean over the window [Pa]: "
          + " ".join(f"{v:+.1f}" for v in dev))
    return dz, du, us[-1], float(np.nanmax(np.abs(dev)))


def test_film_free_surface_steady_with_consistent_shifting(scheme):
    # Section 6.2: "no secular change of free-surface height". Plain shifting spreads the
    # particles without their density following and the film swells (the xfail below);
    # with the shift counted in the continuity equation (numerics.shifting.consistent)
    # it holds: measured 2026-12-18, thickness trend over 1.2-2.4 s +0.0007 dp and
    # -0.00 % surface speed (acoustic), +0.0012 dp and +0.15 % (dual). Tolerances: 0.02
    # dp of thickness (0.4 % of u_s, u_s ~ h_0^4) and 0.5 % of surface speed over that
    # window, and the speed within 5 % of the capped solution as in the shifting-free
    # test.
    dz, du, u1, _ = _film_surface_window(consistent=True, scheme=scheme)
    exact_us = exact.capped_film_surface_speed(F_DEPTH, F_SLOPE, TAU_Y, K, N, F_MU_REG, RHO)
    assert abs(dz) < 0.02
    assert abs(du) < 0.005
    assert abs(u1 / exact_us - 1.0) < 0.05


def test_film_free_surface_steady_with_consistent_delta_plus_shifting(scheme):
    # The clumping-free scheme (sph/shifting.py, README 'Tensile clumping') with the shift
    # counted in the continuity equation. Measured 2026-12-18, thickness trend over
    # 1.2-2.4 s: acoustic -0.0027 dp and -0.17 % surface speed, dual -0.0088 dp and
    # -0.54 % (the top row's height +0.0071 and +0.0015 dp). Tolerances: the issue's
    # 0.01 dp; 1 % of surface speed (0.01 dp is 0.2 % of u_s ~ h^4, and 1 % still fails
    # the plain schemes' +2.5 to +4.8 %); 5 % of the capped exact speed as above.
    dz, du, u1, _ = _film_surface_window(consistent=True, scheme=scheme,
                                      shifting_scheme="delta-plus")
    exact_us = exact.capped_film_surface_speed(F_DEPTH, F_SLOPE, TAU_Y, K, N, F_MU_REG, RHO)
    assert abs(dz) < 0.01
    assert abs(du) < 0.01
    assert abs(u1 / exact_us - 1.0) < 0.05


@pytest.mark.parametrize("scheme", ["dual"])
def test_film_free_surface_steady_with_spread_consistent_delta_plus_shifting(scheme):
    # The same with the shift's density change spread over the kernel
    # (numerics.shifting.spread, sph.integrate.spread_shift_density), which keeps its
    # sum: the film's volume must hold as well. Measured 2026-12-18, thickness trend over
    # 1.2-2.4 s: dual -0.0028 dp and -0.32 % surface speed (acoustic -0.0035 dp, -0.22 %;
    # dual only here, the production scheme). Tolerances as above.
    dz, du, u1, dev = _film_surface_window(consistent=True, scheme=scheme,
                                           shifting_scheme="delta-plus", spread=True)
    exact_us = exact.capped_film_surface_speed(F_DEPTH, F_SLOPE, TAU_Y, K, N, F_MU_REG, RHO)
    assert abs(dz) < 0.01
    assert abs(du) < 0.01
    assert abs(u1 / exact_us - 1.0) < 0.05
    assert dev < F_PRESSURE_TOL * _floor_pressure()


@pytest.mark.parametrize("scheme", ["dual"])
def test_film_free_surface_steady_with_antuono_diffusion(scheme):
    # The presets' shifting (delta-plus, consistent, spread) with Antuono's density
    # diffusion (numerics.density_diffusion_scheme: antuono, sph.diffusion), which
    # diffuses no linear density field: the film must hold its volume and its speed as
    # with Fourtakas's. Tolerances as above.
    dz, du, u1, dev = _film_surface_window(consistent=True, scheme=scheme,
                                           shifting_scheme="delta-plus", spread=True,
                                           diffusion_scheme="antuono")
    exact_us = exact.capped_film_surface_speed(F_DEPTH, F_SLOPE, TAU_Y, K, N, F_MU_REG, RHO)
    assert abs(dz) < 0.01
    assert abs(du) < 0.01
    assert abs(u1 / exact_us - 1.0) < 0.05
    assert dev < F_PRESSURE_TOL * _floor_pressure()


@pytest.mark.xfail(strict=True, reason="known defect of the default (plain) shifting: it "
                   "spreads the particles without their density following, so a flowing "
                   "free-surface layer swells, +0.096 dp and +3.5 % surface speed "
                   "(acoustic; dual +0.080 dp, +2.5 %) over 1.2-2.4 s, secularly and more "
                   "at finer dp; numerics.shifting.consistent keeps the film but costs "
                   "1.6-5x more steps (density-rate bound) and changes a flowing run's "
                   "answer (test_consistent_shifting_keeps_the_flow), so it is off by "
                   "default")
def test_film_free_surface_steady_with_default_shifting(scheme):
    dz, du, _, _ = _film_surface_window(consistent=False, scheme=scheme)
    assert abs(dz) < 0.02
    assert abs(du) < 0.005


# --------------------------------------------------------------------------------------
# Yield: static and flowing layers at theta = 20 deg (section 2.1)
# --------------------------------------------------------------------------------------

Y_SLOPE = 20.0
Y_MU_REG = 100.0  # creep speed rho g sin(theta) h^2/(2 mu_reg) = 2.2 mm/s at G_s = 1.5
Y_NZ = 16
Y_T_SETTLE = 0.02  # creep spin-up time h^2/nu = 1.3e-3 s (G_s = 1.5), 4.7e-3 s (G_s = 0.8)
Y_T_END = 0.06


def _yield_run(gs: float, viscosity: str = "implicit", scheme: str = "acoustic"):
    hs = exact.critical_depth(TAU_Y, Y_SLOPE, RHO)
    depth = hs / gs
    # c0 = 5 m/s >= 10 sqrt(g h cos theta) = 4.5 m/s for the deeper layer
    st, dp = make_layer(depth, Y_NZ, Y_SLOPE, Y_MU_REG, 5.0, viscosity=viscosity,
                        time_stepping=scheme)
    run_to(st, Y_T_SETTLE)
    vmax = 0.0
    while st.t < Y_T_END - 1e-12:
        st.advance(Y_T_END)
        fl = st.pa.kind == 0
        vmax = max(vmax, float(np.hypot(st.pa.u[fl], st.pa.w[fl]).max()))
    return st, dp, depth, vmax


@pytest.mark.parametrize("viscosity", ["implicit", "explicit"])
def test_static_layer_only_creeps(viscosity, scheme):
    # G_s = 1.5 (depth = h_s/1.5): the bed stress 38.7 Pa is below tau_y, so the ideal
    # law is static and the capped law creeps as a Newtonian fluid of viscosity mu_reg
    # (section 1.4; exact here because the bed stress is also below tau_c = 92 Pa).
    # Tolerance: max |v| at most 2 x creep after the spin-up (brief; the spatial error of
    # the viscous operator at 16 layers is ~5-8 %, so 2x leaves margin yet fails for any
    # real yielding: the G_s = 0.8 layer below moves at 3.5 x this creep speed).
    st, _, depth, vmax = _yield_run(1.5, viscosity, scheme)
    creep = exact.creep_speed(depth, Y_SLOPE, Y_MU_REG, RHO)
    fl = st.pa.kind == 0
    tau_max = float(stress_norm(st.pa)[fl].max())
    print(f"G_s = 1.5: max speed {vmax:.3e} m/s, creep {creep:.3e} m/s, "
          f"ratio {vmax / creep:.3f}; max |tau| {tau_max:.1f} Pa")
    assert vmax <= 2.0 * creep
    # unyielded everywhere by the stress criterion: bed stress tau_y/1.5 = 38.7 Pa;
    # tolerance to tau_y (a 50 % margin) allows the kernel-truncated surface and bed rows.
    assert tau_max < TAU_Y


@pytest.mark.parametrize("viscosity", ["implicit", "explicit"])
def test_flowing_layer_moves_at_capped_speed(viscosity, scheme):
    # G_s = 0.8 (depth = h_s/0.8): the bed stress 72.5 Pa exceeds tau_y, so the bed is
    # yielded by the stress criterion. With mu_reg = 100 Pa s the bed stress is still
    # below tau_c = 92 Pa, so the capped law's speed (7.83 mm/s) is its Newtonian creep;
    # the ideal-HB speed is only 7.4e-5 m/s. Tolerance 10 % on the surface speed
    # (brief). The Newtonian operator error at 16 layers is a 3.7 % lattice deficit of
    # the Morris Laplacian at h = 1.3 dp plus the wall_beta_max = 1.5 wall error (see
    # test_validation_channel), about 6 % in all.
    st, dp, depth, _ = _yield_run(0.8, viscosity, scheme)
    us = surface_speed(st)
    ref = exact.capped_film_surface_speed(depth, Y_SLOPE, TAU_Y, K, N, Y_MU_REG, RHO)
    fl = st.pa.kind == 0
    z = st.pa.z[fl]
    tau_bed = float(stress_norm(st.pa)[fl][z < dp].mean())
    bed_exact = RHO * G_EARTH * math.sin(math.radians(Y_SLOPE)) * (depth - 0.5 * dp)
    print(f"G_s = 0.8: surface speed {us:.4e} m/s, capped exact {ref:.4e} m/s, "
          f"rel {us / ref - 1:+.4f}; bed-row |tau| {tau_bed:.1f} Pa (exact {bed_exact:.1f})")
    assert abs(us / ref - 1.0) < 0.10
    # yielded at the bed: the first row's exact stress is 69.5 Pa, 20 % above tau_y
    assert tau_bed > TAU_Y
