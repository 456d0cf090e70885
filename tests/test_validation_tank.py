"""Still tank of Carbopol (validation.md sections 3.3, 6.1, 6.2): fluid 0.05 m deep at
rest in a 0.1 m wide tank with no-slip floor and side walls.

It must stay static: the hydrostatic pressure p = rho g (H - z) at the bottom, no
rearrangement of the particle lattice (RMS displacement < 0.1 dp once settled), no
particle through a wall, no particle pairing. The HB version is sharper than a water
tank: any spurious shear is met by the cap viscosity.
"""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial import cKDTree

from sph.integrate import Stepper
from sph.options import Numerics
from sph.particles import Phase, PhaseTable
from sph.scenes import build_scene

TAU_Y, K, N, RHO = 58.0, 35.0, 0.33, 1000.0
G_EARTH = 9.81
WIDTH, DEPTH, DP = 0.10, 0.05, 2.5e-3
# c0 = 7 m/s = 10 sqrt(g H) (section 3.3; bottom compression gH/c0^2 = 1 %).
C0 = 7.0
# mu_reg = 100 Pa s: a still Carbopol tank is the cap's Newtonian regime throughout, so
# the cap sets how strongly the lattice resists rearranging. At mu_reg = 10 Pa s the
# square lattice slowly relaxes (RMS ~0.12 dp over 1 s in a prototype), a lattice
# instability that a higher cap (the study's is 1e4 Pa s) suppresses. 100 Pa s keeps
# the viscous step 0.2 rho h^2/mu_reg = 2.1e-5 s affordable.
MU_REG = 100.0
T_SETTLE = 0.25   # ~20 acoustic crossings of the depth, damped by the cap viscosity
T_END = 1.25      # displacement measured over the following 1 s


def run_to(st: Stepper, t_end: float) -> None:
    while st.t < t_end - 1e-12:
        st.advance(t_end)


# Both viscous treatments must pass the same checks (the implicit one is the default).
@pytest.fixture(scope="module", params=["implicit", "explicit"])
def tank(request, scheme):
    num = Numerics(dp=DP, c0=C0, viscosity=request.param, time_stepping=scheme)
    phases = PhaseTable([Phase("carbopol", RHO, TAU_Y, K, N, MU_REG)])
    scene = build_scene({"type": "still_tank", "width": WIDTH, "depth": DEPTH}, phases, num)
    st = Stepper(scene.particles, phases, num, scene.domain)
    run_to(st, T_SETTLE)
    x1, z1 = st.pa.by_pid("x"), st.pa.by_pid("z")
    rho1 = float(st.pa.rho[st.pa.kind == 0].mean())
    run_to(st, T_END)
    return st, x1, z1, rho1


def test_tank_bottom_pressure(tank):
    # Bottom fluid row against p = rho0 g (H - z) at the particles' own height (section
    # 3.3: "p_bottom within 1-2 %"). Tolerance 2 %; the weakly compressible bias is well
    # below that: the Tait density of the compressed column makes its weight exceed
    # rho0 g (H - z) by about gH/(2 c0^2) = 0.5 % at the bottom.
    st, _, _, _ = tank
    pa = st.pa
    fl = pa.kind == 0
    bottom = fl & (pa.z < DP)
    p_exact = RHO * G_EARTH * (DEPTH - pa.z[bottom])
    rel = pa.p[bottom].mean() / p_exact.mean() - 1.0
    print(f"bottom row pressure {pa.p[bottom].mean():.2f} Pa, rho g (H - z) "
          f"{p_exact.mean():.2f} Pa, rel {rel:+.4f}")
    assert abs(rel) < 0.02


def test_tank_stays_static(tank):
    # RMS displacement over 1 s after settling < 0.1 dp (sections 3.3, 6.1).
    st, x1, z1, _ = tank
    fl = st.pa.by_pid("kind") == 0
    d = np.hypot(st.pa.by_pid("x") - x1, st.pa.by_pid("z") - z1)[fl]
    rms = float(np.sqrt(np.mean(d**2)))
    print(f"RMS displacement {rms / DP:.4f} dp, max {d.max() / DP:.4f} dp, "
          f"between t = {T_SETTLE} and {T_END} s")
    assert rms < 0.1 * DP


def test_tank_no_wall_penetration_no_pairing(tank):
    # Every fluid particle on the fluid side of each wall surface (floor z = 0, sides
    # x = 0 and x = W). The stepper's guard only trips at dp/2 behind a wall, so this is
    # stricter: a particle centre must stay at least 0.25 dp inside (they start dp/2 in).
    # Pairing (section 6.1): minimum fluid pair distance above 0.5 dp.
    st, _, _, _ = tank
    pa = st.pa
    fl = pa.kind == 0
    x, z = pa.x[fl], pa.z[fl]
    margin = 0.25 * DP
    print(f"closest to walls: floor {z.min() / DP:.3f} dp, left {x.min() / DP:.3f} dp, "
          f"right {(WIDTH - x.max()) / DP:.3f} dp")
    assert z.min() > margin and x.min() > margin and x.max() < WIDTH - margin
    dmin, _ = cKDTree(np.column_stack([x, z])).query(np.column_stack([x, z]), k=2)
    print(f"minimum pair distance {dmin[:, 1].min() / DP:.3f} dp")
    assert dmin[:, 1].min() > 0.5 * DP


def test_tank_density_drift(tank):
    # Density changes only through the continuity equation (with the conservative
    # density-diffusion term), so in a static tank the mean density must not drift:
    # section 6.2, "density drift Delta rho/rho0 < 1e-3 per second" over a static run.
    # A non-conservative diffusion term or a wrong hydrostatic correction near the walls
    # shows up here as a steady drift.
    st, _, _, rho1 = tank
    rho2 = float(st.pa.rho[st.pa.kind == 0].mean())
    rate = (rho2 - rho1) / RHO / (T_END - T_SETTLE)
    print(f"mean density drift {rate:+.2e} per second between t = {T_SETTLE} and {T_END} s")
    assert abs(rate) < 1e-3


def test_wall_pressure_never_pulls_beside_a_free_surface():
    # sph.walls "No suction": Adami's hydrostatic extrapolation gives the side-wall
    # particles above the free surface (up to 2h of them reach fluid) -rho g (z_b - z_f),
    # i.e. a pull on the fluid at the contact line (at h/dp = 2.8 it put a particle through
    # the sensitivity scene's back wall). `clipped` floors exactly those at zero and leaves
    # every wall particle whose extrapolated pressure is >= 0 bitwise as it was.
    phases = PhaseTable([Phase("carbopol", RHO, TAU_Y, K, N, MU_REG)])
    walls = {}
    for mode in ("extrapolated", "clipped"):
        num = Numerics(dp=5e-3, c0=C0, h_over_dp=2.8, wall_pressure=mode)
        scene = build_scene({"type": "still_tank", "width": WIDTH, "depth": DEPTH}, phases,
                            num)
        st = Stepper(scene.particles, phases, num, scene.domain)
        pa = st.pa
        wall = pa.kind != 0
        walls[mode] = (pa.p[wall].copy(), pa.z[wall].copy())
    p_ex, z_w = walls["extrapolated"]
    p_cl, _ = walls["clipped"]
    h = 2.8 * 5e-3
    above = z_w > DEPTH
    # the extrapolation pulls: beside the free surface down to about -rho g h
    assert p_ex[above].min() < -0.5 * RHO * G_EARTH * h
    assert p_cl.min() == 0.0
    keep = p_ex >= 0.0
    np.testing.assert_array_equal(p_cl[keep], p_ex[keep])
    # below the floor (under hydrostatic fluid) nothing is clipped: every floor particle
    # within reach of the fluid (the deepest layers are not, and read 0) pushes
    floor = (z_w < 0.0) & (p_ex != 0.0)
    assert floor.sum() > 100 and np.all(p_ex[floor] > 0.0)
