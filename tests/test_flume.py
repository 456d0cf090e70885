"""The flume (geometry.md, science.md section 3): layout, start at rest, the dam-break
segment's event stop, downstream restarts and checkpoint refusal. Coarse lattices keep
these fast; the physics of the solver is validated elsewhere."""
from __future__ import annotations

import copy
import json
import math
import subprocess
import sys
from pathlib import Path

import netCDF4
import numpy as np
import pytest

from sph import exact
from sph.config import Run, validate
from sph.integrate import Stepper
from sph.io import code_version, write_state
from sph.particles import KIND_FLUID, PERSISTENT_FLOAT, PERSISTENT_INT, Particles
from sph.restart import RestartError, restart_particles, restart_sound_speed
from sph.scenes import build_scene
from sph.simulation import ResumeError, run_simulation

SURGE = {"name": "surge", "tau_y": 58.0, "k": 35.0, "n": 0.33, "mu_reg": 1e4}


def flume_cfg(dp=0.008, bed_depth=0.0, tau_b=98.0, **scene):
    cfg = {
        "name": "flume-test",
        "scene": {"type": "flume", "x_gate": -0.4, "bed_length": 0.1, "runout_length": 0.1,
                  "bed_depth": bed_depth, **scene},
        "phases": [dict(SURGE), {"name": "bed", "tau_y": tau_b, "k": 35.0, "n": 0.33,
                                 "mu_reg": 1e4}],
        "gravity": {"g": 9.81, "slope_deg": 20.0},
        "numerics": {"dp": dp, "c0": 20.0},
        "time": {"t_end": 0.05, "output_interval": 0.01},
    }
    return validate(cfg)


def _stepper(cfg):
    run = Run.from_config(cfg)
    sc = build_scene(cfg["scene"], run.phases, run.numerics)
    return Stepper(sc.particles, run.phases, run.numerics, sc.domain), sc


def test_layout_matches_geometry_md():
    cfg = flume_cfg(dp=0.004, bed_depth=0.012, x_gate=-1.05, bed_length=0.3,
                    runout_length=0.3)
    st, sc = _stepper(cfg)                 # the guards pass on the initial state
    info = sc.info
    # reservoir: 0.05 m2 below a lab-horizontal surface, 0.198 m deep at the gate and
    # 0.052 m at the back wall (geometry.md); the lattice resolves the area to ~dp/depth
    assert abs(info["depth_at_gate"] - 0.198) < 1e-3
    assert abs(info["depth_at_back_wall"] - 0.052) < 1e-3
    pa = st.pa
    surge = (pa.kind == KIND_FLUID) & (pa.phase == 0)
    bed = (pa.kind == KIND_FLUID) & (pa.phase == 1)
    assert abs(surge.sum() * 0.004**2 / 0.05 - 1.0) < 0.02
    assert bed.sum() == round(0.3 / 0.004) * round(0.012 / 0.004)
    assert pa.z[bed].max() < 0.0 < pa.z[surge].min()
    # no fluid particle behind a wall surface; all half a spacing or more from the
    # nearest one but the bed's two corner particles, which see the recess edges'
    # diagonal (corner) normals at distance 0
    ws = pa.wall_s[pa.kind == KIND_FLUID]
    assert ws.min() >= -1e-12
    assert np.count_nonzero(ws < 0.5 * 0.004 - 1e-12) == 2
    # the outflow is at the end of the runout
    assert sc.domain.outflow_x == pytest.approx(0.6)


def test_scene_png_and_impossible_scene(tmp_path):
    import yaml
    good = flume_cfg()
    f = tmp_path / "flume.yaml"
    f.write_text(yaml.safe_dump({k: good[k] for k in ("scene", "phases", "gravity",
                                                       "numerics", "time")}))
    png = tmp_path / "flume.png"
    r = subprocess.run([sys.executable, "-m", "sph", "scene", str(f), "--png", str(png)],
                       capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads(r.stdout.split("sph scene:")[0])["surge_particles"] > 0
    bad = yaml.safe_load(f.read_text())
    bad["scene"]["x_gate"] = 0.2
    f.write_text(yaml.safe_dump(bad))
    r = subprocess.run([sys.executable, "-m", "sph", "scene", str(f)], capture_output=True,
                       text=True)
    assert r.returncode == 2 and "x_gate" in r.stderr


# --------------------------------------------------------------------------------------
# Start at rest: the bed alone (validation.md section 2.1)
# --------------------------------------------------------------------------------------

def _bed_only(gs: float, scheme: str = "dual"):
    hb, theta, dp = 0.012, 20.0, 0.002
    tau_b = gs * 1000.0 * 9.81 * math.sin(math.radians(theta)) * hb
    cfg = flume_cfg(dp=dp, bed_depth=hb, tau_b=tau_b, x_gate=-0.1)
    cfg["numerics"]["c0"] = 5.0            # >= 10 sqrt(g h_b): the bed moves at < 1 mm/s
    cfg["numerics"]["time_stepping"] = scheme
    run = Run.from_config(cfg)
    sc = build_scene(cfg["scene"], run.phases, run.numerics)
    pa = sc.particles
    # no surge, and no walls far upstream of the bed (they would only cost time)
    keep = ~((pa.kind == KIND_FLUID) & (pa.phase == 0)) & (pa.x > -0.02)
    arrays = {k: getattr(pa, k)[keep] for k in PERSISTENT_FLOAT + PERSISTENT_INT}
    arrays["pid"] = np.arange(keep.sum(), dtype=np.int32)
    st = Stepper(Particles.from_arrays(**arrays), run.phases, run.numerics, sc.domain)
    return st, dp, hb, tau_b


def _yielded_fraction(st, tau_b):
    pa = st.pa
    fl = pa.kind == KIND_FLUID
    tau = np.sqrt(0.5 * (pa.txx**2 + pa.tzz**2) + pa.txz**2)[fl]
    return float((tau > tau_b).mean())


# the share of the bed that may read a stress above tau_y (see the test)
YIELDED_MAX = {"acoustic": 0.02, "dual": 0.15}


def test_strong_bed_starts_at_rest(scheme):
    # G_s = 2 (12 mm, tau_y = 80.5 Pa): the ideal law is static and the capped law only
    # creeps, 2.4e-5 m/s at the surface for mu_reg = 1e4, i.e. 0.024 dp in 2 s; the
    # brief's tolerance is 0.1 dp. Hydrostatic densities for the tilted gravity mean no
    # settling. Measured (acoustic, 2026-12-13): 0.038 dp in 2 s; 0.7 % of the particles
    # (a few at the recess edges, where the corner walls distort the SPH gradient) read a
    # stress above tau_y. Dual (2026-12-17): 0.052 dp, but 9.7 % read above tau_y: the
    # stress is read in the gradient pass that sets the step's viscosity, on the velocity
    # the acoustic sub-steps leave before the step's viscous solve takes their acoustic
    # deformation out (mu_reg times a small strain rate); the displacement, what the bed
    # does, is the claim, the stress read a diagnostic of it.
    st, dp, hb, tau_b = _bed_only(2.0, scheme)
    x0, z0 = st.pa.by_pid("x"), st.pa.by_pid("z")
    while st.t < 2.0 - 1e-12:
        st.advance(2.0)
    fl = st.pa.by_pid("kind") == KIND_FLUID
    disp = np.hypot(st.pa.by_pid("x") - x0, st.pa.by_pid("z") - z0)[fl]
    print(f"G_s = 2: max displacement {disp.max() / dp:.4f} dp in 2 s, yielded "
          f"{_yielded_fraction(st, tau_b):.3f}")
    assert disp.max() < 0.1 * dp
    assert _yielded_fraction(st, tau_b) < YIELDED_MAX[scheme]


def test_weak_bed_fails_by_itself():
    # G_s = 0.7 (tau_y = 28.2 Pa < the bed stress 40.3 Pa): the lower part of the bed
    # yields at once and flows faster than the strong bed's creep. At this cap the capped
    # law's film speed is only 5.1e-5 m/s (2.1 x the creep) for an infinite layer; the
    # confined recess slumps at its ends. Measured after 0.5 s: 43 % of the bed yielded,
    # max speed 1.0e-4 m/s. Thresholds: 20 % and 2 x the creep speed.
    st, dp, hb, tau_b = _bed_only(0.7)
    while st.t < 0.5 - 1e-12:
        st.advance(0.5)
    fl = st.pa.kind == KIND_FLUID
    vmax = float(np.hypot(st.pa.u[fl], st.pa.w[fl]).max())
    creep = exact.creep_speed(hb, 20.0, 1e4, 1000.0)
    frac = _yielded_fraction(st, tau_b)
    print(f"G_s = 0.7: yielded {frac:.3f}, max speed {vmax:.2e} m/s, creep {creep:.2e}")
    assert frac > 0.2
    assert vmax > 2.0 * creep


# --------------------------------------------------------------------------------------
# Dam-break segment and downstream restarts (science.md section 3)
# --------------------------------------------------------------------------------------

STOP_X = -0.3  # 0.1 m below the test gate at -0.4 m


def test_dambreak_segment_stops_on_the_front_event(tmp_path):
    cfg = flume_cfg()
    cfg["time"].update(t_end=2.0, stop_at_front_x=STOP_X)
    rec = run_simulation(cfg, tmp_path / "db", progress="none")
    assert rec["status"] == "completed"
    te = rec["event_time"]
    assert 0.0 < te < 2.0 and rec["front_x"] >= STOP_X
    with netCDF4.Dataset(tmp_path / "db" / "state.nc") as ds:
        assert ds.getncattr("event_time") == te == ds.getncattr("time")
        assert "front reached" in ds.getncattr("event")
        x = ds["x"][:][(ds["kind"][:] == KIND_FLUID) & (ds["phase"][:] == 0)]
        assert x.max() >= STOP_X
    with netCDF4.Dataset(tmp_path / "db" / "frames.nc") as ds:
        assert ds["time"][-1] == te                   # a last frame at the event


def _to_event(cfg):
    st, _ = _stepper(cfg)
    while True:
        st.advance()
        fl = (st.pa.kind == KIND_FLUID) & (st.pa.phase == 0)
        if st.pa.x[fl].max() >= STOP_X:
            return st


def test_restart_without_bed_continues_bitwise(tmp_path, scheme):
    # h_b = 0: the restarted segment must continue exactly as the dam-break run itself
    # does (after a neighbour-list rebuild, which the restart implies; rows are ordered
    # by cell and particle id, so that rebuild gives the same list in both). Dual time
    # stepping: the restart also keeps what the gradient pass left for the next
    # advection step (binv, mu, ...), which the state holds.
    cfg = flume_cfg()
    cfg["numerics"]["time_stepping"] = scheme
    st = _to_event(cfg)
    write_state(tmp_path / "state.nc", st.pa, st.t, st.steps, cfg)
    down = copy.deepcopy(cfg)
    run = Run.from_config(down)
    pa, t0, steps0, scene, _ = restart_particles(tmp_path / "state.nc", down, run)
    assert t0 == st.t and steps0 == st.steps
    re = Stepper(pa, run.phases, run.numerics, scene.domain, t=t0, steps=steps0)
    fl = st.pa.by_pid("kind") == KIND_FLUID
    # the surge at the restart is the dam break's, velocity profile included
    for name in ("x", "z", "u", "w", "rho"):
        assert np.array_equal(re.pa.by_pid(name)[fl], st.pa.by_pid(name)[fl])
    st._force_rebuild = True
    for _ in range(30):
        st.advance()
        re.advance()
    for name in ("x", "z", "u", "w", "rho", "p"):
        assert np.array_equal(re.pa.by_pid(name)[fl], st.pa.by_pid(name)[fl]), name
    assert re.t == st.t


def test_restart_adds_the_bed_without_moving_the_surge(tmp_path):
    cfg = flume_cfg()
    st = _to_event(cfg)
    write_state(tmp_path / "state.nc", st.pa, st.t, st.steps, cfg)
    down = flume_cfg(bed_depth=0.024)
    down["time"]["t_end"] = 0.01
    rec = run_simulation(down, tmp_path / "down", progress="none",
                         restart_from=tmp_path / "state.nc")
    assert rec["status"] == "completed"
    assert rec["segment_start"] == st.t and rec["time"] == pytest.approx(st.t + 0.01)
    assert rec["scene"]["bed_particles"] == round(0.1 / 0.008) * 3
    with netCDF4.Dataset(tmp_path / "down" / "frames.nc") as ds:
        ids = ds["particle"][:]
        surge = ds["phase"][:] == 0
        x0 = ds["x"][0, :]
        assert ds["t_segment"][0] == 0.0 and ds["time"][0] == st.t
    # the first frame is the state itself: no surge particle moved
    ref = st.pa.by_pid("x")
    np.testing.assert_array_equal(x0[surge], ref[ids[surge]].astype(np.float32))


def test_regenerated_restart_is_the_studys_surge(tmp_path):
    # restart.surge: regenerated (the study's procedure): the same particles, at rest
    # density, stress-free, all moving at velocity_factor x the surge's mass-weighted
    # mean velocity along the channel; mass and positions unchanged
    cfg = flume_cfg()
    st = _to_event(cfg)
    write_state(tmp_path / "state.nc", st.pa, st.t, st.steps, cfg)
    fl = st.pa.by_pid("kind") == KIND_FLUID
    m, u = st.pa.by_pid("mass")[fl], st.pa.by_pid("u")[fl]
    mean = float(np.sum(m * u) / np.sum(m))
    assert mean > 0.0 and np.ptp(u) > 0.1 * mean        # a developed, non-uniform surge
    down = flume_cfg(bed_depth=0.024)
    down["restart"] = {"surge": "regenerated", "velocity_factor": 1.5}
    run = Run.from_config(down)
    pa, _, _, scene, _ = restart_particles(tmp_path / "state.nc", down, run)
    surge = (pa.kind == KIND_FLUID) & (pa.phase == 0)
    assert np.allclose(pa.u[surge], 1.5 * mean, rtol=1e-12) and np.all(pa.w[surge] == 0.0)
    assert np.all(pa.rho[surge] == run.phases.rho0[0]) and np.all(pa.txz[surge] == 0.0)
    assert np.array_equal(np.sort(pa.x[surge]), np.sort(st.pa.by_pid("x")[fl]))
    assert scene.info["regenerated_velocity"] == pytest.approx(1.5 * mean)
    # c0: auto takes the state's pressures, not the rest-density start's zero (which
    # would leave only the Mach bound, a c0 far below the hydrostatic one's)
    kept = flume_cfg(bed_depth=0.024)
    kept["numerics"]["c0"] = down["numerics"]["c0"] = "auto"
    down["restart"]["velocity_factor"] = 1.0
    c_kept = restart_sound_speed(tmp_path / "state.nc", kept, Run.from_config(kept))[0]
    c_regen = restart_sound_speed(tmp_path / "state.nc", down, Run.from_config(down))[0]
    assert c_regen.numerics.c0 == pytest.approx(c_kept.numerics.c0)
    # and it runs: the record names what the restart did
    down["time"]["t_end"] = 0.01
    rec = run_simulation(down, tmp_path / "down", progress="none",
                         restart_from=tmp_path / "state.nc")
    assert rec["status"] == "completed" and rec["restart_surge"] == "regenerated"
    # without a state to restart from, regenerated is refused
    with pytest.raises(RestartError, match="restart-from"):
        run_simulation(down, tmp_path / "none", progress="none")


def test_resume_over_a_commit_that_left_the_solver_source_alone(tmp_path, caplog):
    # a commit to the README or the workflow changes code_version but not the sph
    # package's source: the checkpoint is resumed (a fine segment of an hour is not
    # restarted by a docs commit) and the record names the version that wrote it; one of
    # another source is set aside as before
    cfg = flume_cfg()
    cfg["time"]["t_end"] = 0.01
    st, _ = _stepper(cfg)
    out = tmp_path / "run"
    out.mkdir()

    def checkpoint(**attrs):
        write_state(out / "checkpoint.nc", st.pa, st.t, st.steps, cfg, {"frames_written": 1},
                    slot_order=True)
        with netCDF4.Dataset(out / "checkpoint.nc", "a") as ds:
            ds.setncatts({k: v for k, v in attrs.items() if v is not None})
            if attrs.get("source_digest", "") is None:
                ds.delncattr("source_digest")

    checkpoint(code_version="0.0.1+gdeadbee")
    with caplog.at_level("INFO", logger="sph"):
        rec = run_simulation(cfg, out, progress="none", resume=True)
    assert rec["status"] == "completed" and rec["checkpoint_set_aside"] is None
    assert rec["resumed_at"] == st.t and rec["resumed_from_version"] == "0.0.1+gdeadbee"
    assert "the same solver source" in caplog.text
    # another source is set aside, even under this very code version (two -dirty trees
    # of one commit), and so is one written before the digest by another code version
    for version, digest in (("0.0.1+gdeadbee", "0" * 16), (code_version(), "0" * 16),
                            ("0.0.1+gdeadbee", None)):
        checkpoint(code_version=version, source_digest=digest)
        rec = run_simulation(cfg, out, progress="none", resume=True)
        assert rec["resumed_at"] is None and rec["resumed_from_version"] is None
        assert "with another solver source" in rec["checkpoint_set_aside"]["reason"]


def test_restart_refuses_another_flume(tmp_path):
    cfg = flume_cfg()
    st, _ = _stepper(cfg)
    write_state(tmp_path / "state.nc", st.pa, st.t, st.steps, cfg)
    other = flume_cfg(dp=0.01)
    with pytest.raises(RestartError, match="numerics.dp"):
        restart_particles(tmp_path / "state.nc", other, Run.from_config(other))


def test_resume_sets_foreign_or_corrupt_checkpoints_aside(tmp_path, caplog, monkeypatch):
    # a checkpoint of another run file (the config was edited), of another code version
    # or a corrupt one is never used: it is renamed with the reason logged and recorded,
    # and the run starts afresh (so rerunning Snakemake after a config change just works)
    cfg = flume_cfg()
    cfg["time"]["t_end"] = 0.01
    st, _ = _stepper(cfg)
    out = tmp_path / "run"
    out.mkdir()
    other = copy.deepcopy(cfg)
    other["numerics"]["c0"] = 25.0
    cases = [("another run file", "numerics.c0 (25.0 in the checkpoint, 20.0 here)",
              lambda: write_state(out / "checkpoint.nc", st.pa, st.t, st.steps, other,
                                  {"frames_written": 1}, slot_order=True)),
             ("corrupt", "", lambda: (out / "checkpoint.nc").write_bytes(b"not netCDF"))]
    for i, (why, detail, make) in enumerate(cases, start=1):
        make()
        with caplog.at_level("WARNING", logger="sph"):
            rec = run_simulation(cfg, out, progress="none", resume=True)
        assert rec["status"] == "completed" and rec["resumed_at"] is None
        aside = rec["checkpoint_set_aside"]
        assert why in aside["reason"] and detail in aside["reason"]
        assert why in caplog.text and Path(aside["path"]).name in caplog.text
        assert not (out / "checkpoint.nc").exists()
        assert len(list(out.glob("checkpoint.stale-*.nc"))) == i
        assert json.loads((out / "run.json").read_text())["checkpoint_set_aside"] == aside
    # one that cannot be renamed (a read-only folder) is refused, never used
    (out / "checkpoint.nc").write_bytes(b"not netCDF")

    def read_only(self, target):
        raise PermissionError(13, "Permission denied")

    monkeypatch.setattr(Path, "rename", read_only)
    with pytest.raises(ResumeError, match="cannot be set aside"):
        run_simulation(cfg, out, progress="none", resume=True)


@pytest.mark.slow
def test_study_kernel_size_runs_the_coarse_dambreak(tmp_path):
    # issue 17 item 2: at the study's h/dp = 2.8 the coarse dam break (dp = 4 mm, its own
    # c0: auto) runs 2 s with walls that cannot pull (sph/walls.py; 556 steps, 91 s on 2
    # threads, 2026-12-18, lind; passed under the presets' delta-plus + consistent +
    # spread shifting in 329 s with compilation, 2026-12-22). The sensitivity scene's
    # h/dp = 2.8 pin is in tests/test_sensitivity.py (dp = 8 mm) and below (dp = 4 mm).
    from sph.config import load, merge
    cfg = load(Path(__file__).resolve().parents[1] / "config" / "flume" / "dambreak.yaml")
    cfg = validate(merge(cfg, {"numerics": {"h_over_dp": 2.8},
                               "time": {"t_end": 2.0, "output_interval": 0.5}}))
    cfg["time"].pop("stop_at_front_x")
    rec = run_simulation(cfg, tmp_path / "db", progress="none", threads=2)
    assert rec["status"] == "completed", rec.get("failure")


def test_study_kernel_size_keeps_pairs_apart_in_the_8_mm_dambreak(tmp_path):
    # the presets' shifting (delta-plus + consistent + spread) at the study's h/dp = 2.8,
    # dp = 8 mm (xcoarse, its gate): with the close-pair weight taken from the run's own
    # kernel, whose core is flat at h/dp 2.8, pairs came within 0.37 dp by 0.24 s and a
    # particle of one was pushed through the floor at 0.388 s ("particle through a
    # wall"); with the weight's kernel fixed at h = 1.3 dp (sph/shifting.py) the dam
    # break reaches -0.083 m with its closest pair 0.54 dp (2026-12-24). 0.6 s, past the
    # old failure, and the 0.5 dp of issue 17's target
    # (xcoarse is coarse's numerics at dp = 8 mm)
    from analysis.sensitivity import pair_measures
    from sph.config import load, merge
    cfg = load(Path(__file__).resolve().parents[1] / "config" / "flume" / "dambreak.yaml")
    cfg = merge(cfg, {"scene": {"x_gate": -1.096},
                      "numerics": {"dp": 0.008, "h_over_dp": 2.8},
                      "time": {"t_end": 0.6, "output_interval": 0.2}})
    cfg["time"].pop("stop_at_front_x")
    rec = run_simulation(validate(cfg), tmp_path / "db", progress="none", threads=2)
    assert rec["status"] == "completed", rec.get("failure")
    with netCDF4.Dataset(tmp_path / "db" / "frames.nc") as fr:
        closest = min(pair_measures(fr["x"][k].filled(np.nan), fr["z"][k].filled(np.nan),
                                    0.008)[0] for k in range(len(fr["time"])))
    assert closest >= 0.5


@pytest.mark.slow
def test_study_kernel_size_control_stays_on_the_floor_with_the_wall_hold(tmp_path):
    # issue 17 item 2: the xcoarse control at h/dp 2.8 (dp 8 mm, the presets' numerics):
    # without the wall's hold its resting residue sank into the floor and stopped the run
    # at 8.9 s ('particle through a wall'); with the paper preset's wall_hold (2) in
    # both segments the dam break reaches -0.083 m and the control runs its 10 s with
    # every particle at least 0.16 dp above the floor surface (2026-12-24; 25 s on 2
    # threads with the numba cache warm). The floor is z = 0 all along a flume without a
    # bed; we ask for the surface itself, which the residue crossed without the hold
    import yaml

    from sph.config import load, merge
    root = Path(__file__).resolve().parents[1]
    hold = yaml.safe_load((root / "config" / "presets" / "paper.yaml").read_text())[
        "numerics"]["wall_hold"]
    study = {"scene": {"x_gate": -1.104},
             "numerics": {"dp": 0.008, "h_over_dp": 2.8, "wall_hold": hold}}
    dam = merge(load(root / "config" / "flume" / "dambreak.yaml"), study)
    rec = run_simulation(validate(dam), tmp_path / "db", progress="none", threads=2)
    assert rec["status"] == "completed", rec.get("failure")
    ctl = merge(load(root / "config" / "flume" / "downstream.yaml"),
                {**study, "scene": {"x_gate": -1.104, "bed_depth": 0.0},
                 "time": {"output_interval": 0.5}})
    rec = run_simulation(validate(ctl), tmp_path / "ctl", progress="none", threads=2,
                         restart_from=tmp_path / "db" / "state.nc")
    assert rec["status"] == "completed", rec.get("failure")
    with netCDF4.Dataset(tmp_path / "ctl" / "frames.nc") as fr:
        lowest = min(np.nanmin(fr["z"][k].filled(np.nan)) for k in range(len(fr["time"])))
    assert lowest > 0.0


@pytest.mark.slow
@pytest.mark.parametrize("scheme_", ["acoustic", "dual"])
def test_study_kernel_size_runs_the_sensitivity_scene_at_4_mm(tmp_path, scheme_):
    # the sensitivity scene (c0 = 10 m/s) at h/dp = 2.8, dp = 4 mm, 0.8 s: with the
    # extrapolated wall pressure "particle through a wall" at 0.22 s (both schemes), with
    # the clipped one completed (3 846 acoustic / 198 dual steps, 2026-12-18)
    import yaml
    base = yaml.safe_load((Path(__file__).resolve().parents[1] / "config" / "sensitivity"
                           / "base.yaml").read_text())
    base["numerics"].update(dp=0.004, h_over_dp=2.8, c0=10.0, time_stepping=scheme_)
    base["time"] = {"t_end": 0.8, "output_interval": 0.1}
    rec = run_simulation(validate(base), tmp_path / "s", progress="none", threads=2)
    assert rec["status"] == "completed", rec.get("failure")
