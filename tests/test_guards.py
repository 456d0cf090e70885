"""Stability guards: each names itself, the time and the particle."""
import numpy as np
import pytest

from sph.config import Run, validate
from sph.integrate import Stepper, Unstable
from sph.particles import KIND_FLUID
from sph.scenes import build_scene

from ._tiny import tiny


@pytest.fixture
def stepper():
    run = Run.from_config(validate(tiny()))
    sc = build_scene(run.config["scene"], run.phases, run.numerics)
    st = Stepper(sc.particles, run.phases, run.numerics, sc.domain)
    for _ in range(5):
        st.advance()
    return st


def _slot(st):
    return int(np.flatnonzero(st.pa.kind == KIND_FLUID)[7])


@pytest.mark.parametrize("guard, poke", [
    ("non-finite state", lambda pa, s: pa.u.__setitem__(s, np.nan)),
    ("density out of range", lambda pa, s: pa.rho.__setitem__(s, 400.0)),
    ("particle escaped the domain", lambda pa, s: pa.z.__setitem__(s, 10.0)),
])
def test_guard_names_cause_time_and_particle(stepper, guard, poke):
    s = _slot(stepper)
    pid = int(stepper.pa.pid[s])
    poke(stepper.pa, s)
    with pytest.raises(Unstable) as exc:
        stepper.check_guards(dt=stepper.last_dt)
    assert exc.value.guard == guard
    assert exc.value.particle == pid
    assert exc.value.time == stepper.t > 0
    assert guard in str(exc.value) and str(pid) in str(exc.value)


def test_particle_through_wall(stepper):
    pa = stepper.pa
    s = _slot(stepper)
    pid = int(pa.pid[s])
    pa.z[s] = -1.2 * 0.005     # between the first and second wall layers
    pa.x[s] = 0.1012
    stepper.evaluate()          # the wall distance comes from the pair pass
    with pytest.raises(Unstable) as exc:
        stepper.check_guards(dt=stepper.last_dt)
    assert exc.value.guard == "particle through a wall"
    assert exc.value.particle == pid


def _stiff(cfl, viscosity="explicit", scheme="acoustic", **numerics):
    # Newtonian, mu = 200 Pa s: rho h^2/mu = 2.1e-4 s against h/c0 = 6.5e-4 s. The
    # density-rate bound of eq. A.1 would otherwise shrink dt as the blow-up starts and
    # hide it, so kappa is made ineffective here. The acoustic scheme: these pin its
    # viscous bound (the dual scheme's are below).
    cfg = tiny(scheme)
    cfg["phases"] = [{"name": "stiff", "tau_y": 0.0, "k": 200.0, "n": 1.0, "mu_reg": 200.0}]
    cfg["numerics"].update(cfl=cfl, kappa=1e3, viscosity=viscosity, **numerics)
    run = Run.from_config(validate(cfg))
    sc = build_scene(run.config["scene"], run.phases, run.numerics)
    return Stepper(sc.particles, run.phases, run.numerics, sc.domain)


def test_explicit_viscosity_above_its_bound_blows_up_and_is_caught():
    st = _stiff(cfl=1.0)
    st.visc.dt_bound = lambda h, nu: float("inf")    # drop the viscous bound of eq. A.1
    with pytest.raises(Unstable) as exc:
        for _ in range(500):
            st.advance()
    assert st.steps < 100                            # it fails fast, not by accident
    assert exc.value.guard in ("non-finite state", "density out of range",
                               "particle escaped the domain", "particle through a wall")
    assert 0.0 < exc.value.time == st.t and exc.value.guard in str(exc.value)


def test_explicit_viscosity_within_its_bound_is_stable():
    st = _stiff(cfl=0.2)
    for _ in range(500):
        st.advance()
    assert st.dt_active["viscous"] == 500
    fl = st.pa.kind == KIND_FLUID
    assert np.abs(st.pa.u[fl]).max() < 0.1           # a slow viscous slump, no blow-up


def test_implicit_viscosity_at_the_acoustic_step_is_stable_and_right():
    # The same scene with the implicit treatment: its step is the acoustic one (no
    # viscous bound), 3 x the explicit bound here and 3 x past where the explicit
    # treatment blew up. After the 500 explicit steps' time the slump must agree with
    # the stable explicit run: speeds within 5 % of the peak speed and positions within
    # 0.05 dp (a first-order time error at 3 x the step, measured 1-2 %).
    ref = _stiff(cfl=0.2)
    for _ in range(500):
        ref.advance()
    st = _stiff(cfl=0.2, viscosity="implicit")
    while st.t < ref.t - 1e-12:
        st.advance(ref.t)
    assert st.dt_active["acoustic"] > 0 and st.dt_active["viscous"] == 0
    assert st.steps < 0.5 * ref.steps
    fl = ref.pa.by_pid("kind") == KIND_FLUID
    du = np.abs(st.pa.by_pid("u") - ref.pa.by_pid("u"))[fl].max()
    dz = np.abs(st.pa.by_pid("z") - ref.pa.by_pid("z"))[fl].max()
    peak = np.abs(ref.pa.by_pid("u")[fl]).max()
    print(f"implicit vs explicit after {ref.t:.4f} s ({st.steps} vs {ref.steps} steps): "
          f"max |du| {du / peak:.4f} of peak, max |dz| {dz / ref.num.dp:.4f} dp")
    assert du < 0.05 * peak
    assert dz < 0.05 * ref.num.dp


def test_dual_explicit_viscosity_needs_its_bound_too():
    # Dual time stepping with the same explicit viscosity: with its bound on the
    # advection step (A_CFL rho h^2/mu) the slump is as slow as the acoustic scheme's;
    # with the bound dropped the frozen explicit viscous force of each advection step is
    # unstable as the acoustic scheme's was. No guard catches it here: the advection
    # step's acceleration bound h/sqrt(4 h |a|) shrinks with the growing acceleration to
    # a sub-step per advection step and holds the run-away bounded (measured: 0.71 m/s
    # at advection_cfl 0.25, 15 m/s at 1.0 after 300 steps, against < 0.1 m/s).
    kept = _stiff(cfl=0.2, scheme="dual")
    for _ in range(100):
        kept.advance()
    assert kept.dt_advection_active["viscous"] > 50
    fl = kept.pa.kind == KIND_FLUID
    assert np.abs(kept.pa.u[fl]).max() < 0.1
    dropped = _stiff(cfl=1.0, scheme="dual", advection_cfl=1.0)
    dropped.visc.dt_bound = lambda h, nu: float("inf")
    for _ in range(300):
        dropped.advance()
    assert dropped.dt_advection_active["acceleration"] == 300
    assert np.abs(dropped.pa.u[dropped.pa.kind == KIND_FLUID]).max() > 1.0


@pytest.mark.parametrize("z_dp, through", [(0.265, False), (-0.625, True)])
def test_wall_guard_at_the_recess_edge(z_dp, through):
    # the bed recess's upstream edge is a convex corner whose wall particle has a
    # diagonal normal: a particle on the floor beside it, 0.265 dp above the floor but
    # nearer the corner particle than the floor's, read 0.50 dp behind its diagonal
    # plane and stopped a coarse bed run at 9.98 s (2026-12-22). The guard measures from
    # the wall particle whose surface point is nearest (sph.walls.surface_point_r2):
    # that particle is 0.265 dp clear; one 0.625 dp under the floor is still caught
    from pathlib import Path

    from sph.config import load, merge
    cfg = load(Path(__file__).resolve().parents[1] / "config" / "flume" / "downstream.yaml")
    cfg = validate(merge(cfg, {"numerics": {"c0": 10.0}, "time": {"t_end": 1e-3}}))
    run = Run.from_config(cfg)
    sc = build_scene(run.config["scene"], run.phases, run.numerics)
    st = Stepper(sc.particles, run.phases, run.numerics, sc.domain)
    pa, dp = st.pa, run.numerics.dp
    s = int(np.flatnonzero(pa.kind == KIND_FLUID)[0])      # a reservoir particle
    pid = int(pa.pid[s])
    pa.x[s], pa.z[s] = -0.975 * dp, z_dp * dp               # the recess edge is x = 0
    st.evaluate()                       # (the rebuilt list may reorder the particles)
    s = int(np.flatnonzero(pa.pid == pid)[0])
    assert pa.wall_s[s] == pytest.approx(z_dp * dp, abs=1e-9)
    if through:
        with pytest.raises(Unstable) as exc:
            st.check_guards(dt=1e-4)
        assert exc.value.guard == "particle through a wall"
        assert exc.value.particle == int(pa.pid[s])
    else:
        st.check_guards(dt=1e-4)
