"""The implicit (backward-Euler) viscous step, `sph.implicit` (implicit-viscosity.md
section 2.6): the operator's algebra, its identity with the explicit force, the time
error of the step, and the creep of an unyielded layer at the study's cap."""
from __future__ import annotations

import numpy as np
import pytest

from sph import exact
from sph.equations import transpose_viscosity
from sph.implicit import ViscousSolver
from sph.integrate import Stepper
from sph.options import Numerics, Shifting
from sph.particles import KIND_FLUID, Phase, PhaseTable
from sph.scenes import build_scene

CARBOPOL = Phase("carbopol", 1000.0, 58.0, 35.0, 0.33, 1e4)


def _scene(kind: str, viscosity: str, operator: str = "hybrid", plate: float = 0.0,
           seed: int = 1, nz: int = 8) -> Stepper:
    """A small disordered scene: a free-surface ``layer`` or a Couette ``channel``."""
    dp = 0.001
    num = Numerics(dp=dp, c0=10.0, slope_deg=20.0, viscosity=viscosity,
                   viscous_operator=operator, shifting=Shifting(enabled=False))
    phases = PhaseTable([CARBOPOL])
    if kind == "layer":
        spec = {"type": "layer", "length": 10 * dp, "depth": nz * dp}
    else:
        spec = {"type": "channel", "length": 10 * dp, "gap": nz * dp,
                "plate_velocity": plate}
    sc = build_scene(spec, phases, num)
    pa = sc.particles
    rng = np.random.default_rng(seed)
    fl = pa.kind == KIND_FLUID
    pa.x[fl] += 0.15 * dp * rng.uniform(-1, 1, fl.sum())
    pa.z[fl] += 0.15 * dp * rng.uniform(-1, 1, fl.sum())
    pa.u[fl] = 0.05 * rng.standard_normal(fl.sum())
    pa.w[fl] = 0.05 * rng.standard_normal(fl.sum())
    return Stepper(pa, phases, num, sc.domain)


def _spread_viscosities(st: Stepper, seed: int, same_wall: bool = False) -> None:
    """Viscosities log-uniform over 1 .. 1e4 Pa s (a yielded bed under a capped plug,
    section 2.6) on the fluid particles, the wall ghosts' too (equal to the particles'
    with ``same_wall``), and the transpose part's viscosity made from them."""
    pa = st.pa
    rng = np.random.default_rng(seed)
    fl = pa.kind == KIND_FLUID
    pa.mu[fl] = 10.0 ** rng.uniform(0.0, 4.0, fl.sum())
    pa.muw[fl] = pa.mu[fl] if same_wall else 10.0 ** rng.uniform(0.0, 4.0, fl.sum())
    scratch = [np.zeros(pa.n) for _ in range(4)]      # the q arrays are not needed here
    transpose_viscosity(st.nl.n_active, pa.x, pa.z, pa.kind, pa.mu, st.nl.nbr, st.nl.nn,
                        st.h, st.grid.periodic, st.grid.lx, pa.mut, *scratch)


def _assemble(st: Stepper, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """The matrix ``M + dt K`` over the fluid unknowns (u then w of each fluid slot),
    column by column from the matrix-free product; and the fluid slots."""
    pa = st.pa
    n = pa.n
    slots = np.flatnonzero(pa.kind[: st.nl.n_active] == KIND_FLUID)
    sol = ViscousSolver(n, 1e-12, 10)
    pu, pw = np.zeros(n), np.zeros(n)
    qu, qw = np.zeros(n), np.zeros(n)
    m = len(slots)
    A = np.empty((2 * m, 2 * m))
    sol.pairs(st)
    for c in range(2 * m):
        pu[:] = 0.0
        pw[:] = 0.0
        (pu if c < m else pw)[slots[c % m]] = 1.0
        sol._product(st, pu, pw, qu, qw, dt)
        A[:m, c] = qu[slots]
        A[m:, c] = qw[slots]
    return A, slots


@pytest.mark.parametrize("operator", ["hybrid", "stress"])
@pytest.mark.parametrize("kind", ["layer", "channel"])
def test_operator_symmetric_positive_with_exact_diagonal_blocks(kind, operator):
    # A disordered cloud with a wall and (layer) a free surface, viscosities log-uniform
    # over the 1 .. 1e4 Pa s of a yielded bed under a capped plug (section 2.6).
    st = _scene(kind, "implicit", operator)
    pa = st.pa
    fl = pa.kind == KIND_FLUID
    _spread_viscosities(st, 7)
    dt = 1e-4
    A, slots = _assemble(st, dt)
    m = len(slots)
    scale = np.abs(A).max()
    # symmetric to round-off: the stress divergence is the exact adjoint of the gradient
    assert np.abs(A - A.T).max() <= 1e-12 * scale
    # K = (A - M)/dt is positive semi-definite; A = M + dt K positive definite
    mass = np.concatenate([pa.mass[slots]] * 2)
    K = (A - np.diag(mass)) / dt
    K = 0.5 * (K + K.T)
    ev = np.linalg.eigvalsh(K)
    print(f"{kind}/{operator}: eigenvalues of K in [{ev[0]:.3e}, {ev[-1]:.3e}]")
    assert ev[0] >= -1e-10 * ev[-1]
    assert np.linalg.eigvalsh(0.5 * (A + A.T))[0] > 0.0
    # the preconditioner (built by the first product of a solve) is the exact inverse
    # of A's 2x2 diagonal blocks
    sol = ViscousSolver(pa.n, 1e-12, 10)
    sol.pairs(st)
    a = sol.a
    rng_p = np.random.default_rng(3)
    pu, pw = rng_p.standard_normal(pa.n), rng_p.standard_normal(pa.n)
    sol._product(st, pu * fl, pw * fl, np.zeros(pa.n), np.zeros(pa.n), dt, diag=True)
    for k, s in enumerate(slots):
        block = np.array([[A[k, k], A[k, m + k]], [A[m + k, k], A[m + k, m + k]]])
        inv = np.array([[a["d00"][s], a["d01"][s]], [a["d01"][s], a["d11"][s]]])
        np.testing.assert_allclose(inv @ block, np.eye(2), atol=1e-10)


def test_uniform_velocity_feels_no_viscous_force_away_from_walls():
    st = _scene("layer", "implicit", nz=12)
    pa = st.pa
    n = pa.n
    fl = pa.kind == KIND_FLUID
    pu = np.where(fl, 0.3, 0.0)
    pw = np.where(fl, -0.2, 0.0)
    qu, qw = np.zeros(n), np.zeros(n)
    sol = ViscousSolver(n, 1e-12, 10)
    sol.pairs(st)
    sol._product(st, pu, pw, qu, qw, 1.0)
    # beyond two supports: a neighbour of a neighbour of a wall particle feels the wall
    # through that neighbour's gradient (the stress form is a two-ring operator)
    far = fl & (pa.z > 4.0 * st.h + st.num.dp)      # the bed surface is z = 0
    assert far.sum() > 10
    # q = M p - dt V acc(p): acc vanishes for a uniform field (no wall in the support)
    np.testing.assert_allclose(qu[far], 0.3 * pa.mass[far], rtol=1e-12)
    np.testing.assert_allclose(qw[far], -0.2 * pa.mass[far], rtol=1e-12)


@pytest.mark.parametrize("operator", ["hybrid", "stress"])
def test_implicit_operator_is_the_explicit_viscous_force(operator):
    # The explicit force pass (viscosity on minus off) and the matrix-free product at the
    # same state, moving plate included (the affine wall part), must agree to round-off:
    # the implicit step integrates the very operator the explicit one does.
    st_e = _scene("channel", "explicit", operator, plate=0.2)
    a_all, b_all = st_e.pa.by_pid("ax"), st_e.pa.by_pid("az")
    st_e.visc.in_force_pass = False                    # the same evaluation without it
    st_e.evaluate()
    a_visc = a_all - st_e.pa.by_pid("ax")
    b_visc = b_all - st_e.pa.by_pid("az")
    pa = st_e.pa
    n = pa.n
    qu, qw = np.zeros(n), np.zeros(n)
    sol = ViscousSolver(n, 1e-12, 10)
    sol.pairs(st_e)
    sol._product(st_e, pa.u.copy(), pa.w.copy(), qu, qw, 1.0)
    fl = pa.kind == KIND_FLUID
    acc_u = np.zeros(n)
    acc_w = np.zeros(n)
    acc_u[fl] = (pa.mass[fl] * pa.u[fl] - qu[fl]) / (pa.vol[fl] * pa.rho[fl])
    acc_w[fl] = (pa.mass[fl] * pa.w[fl] - qw[fl]) / (pa.vol[fl] * pa.rho[fl])
    out_u = np.empty(n)
    out_w = np.empty(n)
    out_u[pa.pid] = acc_u
    out_w[pa.pid] = acc_w
    flp = pa.by_pid("kind") == KIND_FLUID
    scale = np.abs(a_visc[flp]).max()
    assert scale > 1.0                                 # a real viscous force
    np.testing.assert_allclose(out_u[flp], a_visc[flp], atol=1e-9 * scale)
    np.testing.assert_allclose(out_w[flp], b_visc[flp], atol=1e-9 * scale)


# --------------------------------------------------------------------------------------
# Time error: Morris start-up Poiseuille (validation.md section 1.5)
# --------------------------------------------------------------------------------------

@pytest.mark.parametrize("preconditioner", ["block-jacobi", "amg"])
def test_solve_error_within_tolerance_when_stopped_by_the_energy_estimate(preconditioner):
    # A stiff step (mu up to 1e4 Pa s, dt K up to 1e3 M as in a plug at the dual
    # scheme's long steps): the residual bound overstates the error there, and the
    # solve stops on the Hestenes-Stiefel energy-norm estimate (sph.implicit.StopTest).
    # The stopped iterate's mass-weighted RMS error against the exact solution of the
    # assembled system must still be within the tolerance: ||e||_M <= ||e||_A, and the
    # returned iterate is ENERGY_DELAY iterations past the one estimated.
    st = _scene("layer", "implicit", nz=10)
    pa = st.pa
    _spread_viscosities(st, 11, same_wall=True)
    dt = 2e-2
    A, slots = _assemble(st, dt)
    m = len(slots)
    mass = pa.mass[slots]
    vs = np.concatenate([pa.u[slots], pa.w[slots]])
    exact_x = np.linalg.solve(A, np.concatenate([mass, mass]) * vs)
    tol = 1e-7
    sol = ViscousSolver(pa.n, tol, 2000, rtol=1.0, preconditioner=preconditioner)
    xu, xw = sol.solve(st, pa.u.copy(), pa.w.copy(), pa.u.copy(), pa.w.copy(), dt)
    err = np.sqrt(np.sum(mass * ((xu[slots] - exact_x[:m]) ** 2
                                 + (xw[slots] - exact_x[m:]) ** 2)) / mass.sum())
    print(f"{preconditioner}: {sol.last_iterations} iterations, stopped by "
          f"{sol.last_stop}, bound {sol.last_error:.2e}, true error {err:.2e} m/s")
    if preconditioner == "block-jacobi":
        # (multigrid converges so fast on this small cloud that the bound passes the
        # tolerance within the estimate's delay: it stops by the bound there)
        assert sol.last_stop == "energy"
        assert sol.last_error > tol       # the bound alone would have gone on
    assert err <= tol


def _morris_profile(viscosity: str, t_end: float, cfl: float = 0.2):
    from tests.test_validation_channel import M_F, M_L, M_NU, M_RHO, make_channel
    mu = M_NU * M_RHO
    st, _ = make_channel(20, M_L, M_F, Phase("water", M_RHO, 0.0, mu, 1.0, mu), 1e-3,
                         viscosity=viscosity, cfl=cfl)
    while st.t < t_end - 1e-12:
        st.advance(t_end)
    return st.pa.by_pid("u"), st


def test_implicit_time_error_is_first_order_and_steady_state_exact():
    # c0 = 1e-3 m/s (Mach 0.0125): the acoustic step 0.2 h/c0 = 1.3e-2 s is 15 x the
    # viscous bound 0.2 h^2/nu = 8.5e-4 s at 20 across; cfl = 0.02 gives 1.5 x. Against
    # the explicit run (same spatial operator) at t = 0.052 s (4 and 40 steps), the
    # difference must fall with the step as a first-order scheme's does: by 5 to 20 x
    # for a 10 x smaller step. The steady state (t = 0.5 s, < 1 % of the slowest mode
    # left) must not depend on the step: at t = 1 s (e^-10 of the slowest mode left,
    # which backward Euler damps a little slower) within 0.2 % of u_max.
    u_max = 1.25e-5
    ref, _ = _morris_profile("explicit", 0.052)
    coarse, st_c = _morris_profile("implicit", 0.052)
    fine, st_f = _morris_profile("implicit", 0.052, cfl=0.02)
    fl = st_c.pa.by_pid("kind") == KIND_FLUID
    e_c = np.sqrt(np.mean((coarse[fl] - ref[fl]) ** 2)) / u_max
    e_f = np.sqrt(np.mean((fine[fl] - ref[fl]) ** 2)) / u_max
    print(f"implicit - explicit, L2/u_max: {st_c.steps} steps {e_c:.5f}, "
          f"{st_f.steps} steps {e_f:.5f}")
    assert 5.0 * e_f < e_c < 20.0 * e_f
    ref_s, _ = _morris_profile("explicit", 1.0)
    coarse_s, _ = _morris_profile("implicit", 1.0)
    assert np.abs(coarse_s[fl] - ref_s[fl]).max() < 2e-3 * u_max


# --------------------------------------------------------------------------------------
# Creep of an unyielded layer at the study's cap (validation.md section 1.4)
# --------------------------------------------------------------------------------------

def test_creep_at_the_studys_cap(scheme):
    # theta = 12 deg, h = 20 mm (G_s = 1.43: static for the ideal law), mu_reg = 1e4 Pa s:
    # the capped law creeps as a Newtonian film, u_s = rho g sin(theta) h^2/(2 mu_reg) =
    # 4.08e-5 m/s (the table of section 1.4). The explicit step would need
    # 0.2 rho h^2/mu_reg = 5e-8 s; the implicit one runs at the acoustic 6.5e-5 s,
    # 1300 x longer. The creep is spun up within h^2/nu = 4e-5 s. Tolerance 4 %: the
    # spatial error of the Newtonian profile at 16 layers (the Morris and film tests
    # show 1-3 % at these resolutions); a solver tolerance relative to the flow speed,
    # or a cap applied wrongly, misses it by orders of magnitude. Read at 0.1 s: the layer
    # starts from rest, and dual time stepping's 6 ms advection steps carry the start's
    # pressure waves (period 4 depth/c0 = 16 ms) in their step-mean force: at 0.04 s the
    # surface read +0.6 % or +174 % depending on how the steps fell (9 steps to targets
    # 0.01 s apart, or 7 to one target), from 0.06 s on +0.56 % either way (acoustic:
    # +0.54 % at 0.02 s), 2026-12-17.
    depth, nz, slope = 0.020, 16, 12.0
    dp = depth / nz
    num = Numerics(dp=dp, c0=5.0, slope_deg=slope, viscosity="implicit",
                   time_stepping=scheme)
    phases = PhaseTable([CARBOPOL])
    sc = build_scene({"type": "layer", "length": 12 * dp, "depth": depth}, phases, num)
    st = Stepper(sc.particles, phases, num, sc.domain)
    while st.t < 0.1 - 1e-12:
        st.advance(0.1)
    fl = st.pa.kind == KIND_FLUID
    top = np.argsort(st.pa.z[fl])[-12:]
    us = float(st.pa.u[fl][top].mean())
    ref = exact.creep_speed(depth, slope, 1e4, 1000.0)
    stats = st.visc.stats()
    print(f"creep: surface speed {us:.4e} m/s, exact {ref:.4e} m/s, rel {us / ref - 1:+.4f};"
          f" {st.steps} steps of {st.last_dt:.2e} s, mean {stats['iterations_mean']:.1f}"
          f" CG iterations (max {stats['iterations_max']})")
    assert abs(ref - 4.08e-5) < 1e-7
    assert abs(us / ref - 1.0) < 0.04


def test_low_viscosity_steps_skip_the_solve():
    # Water (mu = 1e-3 Pa s): the explicit viscous bound is 1e4 x the acoustic one, so the
    # implicit treatment applies the operator explicitly (no solve) and the run is
    # bitwise the explicit treatment's.
    from sph.config import Run, validate

    from ._tiny import tiny

    def run(viscosity):
        cfg = tiny()
        cfg["phases"] = [{"name": "water", "tau_y": 0.0, "k": 1e-3, "n": 1.0,
                          "mu_reg": 1e-3}]
        cfg["numerics"]["viscosity"] = viscosity
        r = Run.from_config(validate(cfg))
        sc = build_scene(r.config["scene"], r.phases, r.numerics)
        st = Stepper(sc.particles, r.phases, r.numerics, sc.domain)
        for _ in range(20):
            st.advance()
        return st

    im, ex = run("implicit"), run("explicit")
    assert im.visc.stats()["explicit_steps"] == 20 and im.visc.stats()["solves"] == 0
    for name in ("x", "z", "u", "w", "rho"):
        assert np.array_equal(im.pa.by_pid(name), ex.pa.by_pid(name)), name
