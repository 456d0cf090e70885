"""`sph bench`: times the stepping loop on fixed scenes (compile excluded).

Scenes (25 k particles each):

* ``pysph-dambreak``: the scene and settings of ``shared/peers/pysph_dambreak.py``
  (PySPH's dam_break_2d): 1 x 2 m water column in a 4 x 4 m tank, dx = 0.01 m, four
  wall layers, h = 1.3 dx, Tait with c0 = 62.6 m/s, artificial viscosity 0.1, no
  physical viscosity, no density diffusion, no shifting, one force evaluation per
  step (``integrator: pec``);
* ``hb-dambreak``: the same geometry with the full production step: regularised HB
  stress (Carbopol), implicit viscosity, Fourtakas density diffusion, shifting,
  symplectic integrator (two force evaluations, four neighbour passes per step, plus
  the viscous solve).

* ``paper-downstream`` (not in the default list; about 250 000 particles, a GPU job): the
  flume of the campaign at the ``paper`` preset (dp = 0.5 mm, h/dp = 2.8, c0 = 25 m/s)
  with a 12 mm bed of 98 Pa, the downstream segment's scene and settings, timed from
  rest over a short stretch; it prints the projected wall time of a full 10 s
  downstream segment, ``10 s x wall seconds per simulated second`` of the stretch (a
  flowing surge takes about the same acoustic time step but rebuilds its neighbour
  list more often, so the projection is a lower bound of the order of the cost).

and, timing the two time-stepping schemes against each other on a real downstream
segment (`bench_downstream`; not in the default list):

* ``downstream-coarse``, ``downstream-medium``: the control segment of the campaign (the
  repository's ``config/flume/downstream.yaml`` with ``bed_depth: 0``) at that preset,
  restarted from the preset's dam-break state (``config/flume/dambreak.yaml``, with the
  preset's gate from ``config/calibration.tsv`` where it has a row). The state
  is made on first use by running that dam break (minutes at ``coarse``, tens of minutes
  at ``medium``) and cached, keyed by the resolved run file, under ``$SPH_BENCH_CACHE``
  (default ``~/.cache/sph-entrainment/bench``); the path is printed. The first
  ``--segment-seconds`` (1) simulated seconds are timed under today's scheme,
  ``time_stepping: acoustic`` at the study's A_CFL 0.2 with the symplectic integrator
  (`ACOUSTIC_BASELINE`), and under
  ``dual`` with the preset's numerics, in one run, stepping to the output times as ``sph
  run`` does (compile excluded by a short untimed run of each first). One line per scheme,
  and one for the pair: ``speedup`` (acoustic wall time over dual) and the differences of
  the end states: ``front_rel_diff`` (surge front, relative to the distance it travelled),
  ``depth_rel_diff`` (surge depth) and ``profile_l2_rel_diff`` (the relative L2 difference
  of the mass-weighted velocity profile ``u(z)``, bins one ``dp`` high) in the bench's
  window, ``2 dp`` wide and 50 mm behind the front at the restart (inside the surge body
  after 1 s; the campaign's 100-105 mm window is reached seconds later).

and, timing the viscous treatments against each other (`bench_film`):

* ``film-cap``: the HB film of validation.md section 1.1 (theta = 24 deg, h = 40 mm, 20
  particles across the depth, periodic) at the study's cap ``mu_reg = 1e4 Pa s``, c0 =
  10 m/s, started from the exact capped profile. The implicit treatment runs 1 s of
  simulated time. The explicit one needs 2 700 x more steps (viscous bound 1.4e-7 s
  against the acoustic 5.2e-5 s), so it runs a window (0.01 s by default) and its wall
  time per simulated second is that window's, scaled; the printed ratio is of wall
  time per simulated second. Accuracy: both against each other at the end of the
  window, and the implicit surface speed at 1 s against the exact one.

Per scene it prints particles, steps, wall seconds, particle-steps per second, mean
neighbours (within 2h), threads, the time split between neighbour search, pair kernels
and integration, and the memory held per particle. Compare against a peer only when
both ran in one session on the same machine.
"""
from __future__ import annotations

import hashlib
import json
import math
import os
import sys
import time
from pathlib import Path

import numba
import numpy as np

from . import exact
from .backend import make_stepper
from .integrate import Stepper
from .options import Numerics, Shifting
from .particles import KIND_FLUID, Phase, PhaseTable
from .scenes import build_scene

_GEOMETRY = {"type": "dambreak", "column_width": 1.0, "column_height": 2.0,
             "tank_length": 4.0, "tank_height": 4.0, "wall_layers": 4}
_C0 = 10.0 * math.sqrt(2.0 * 9.81 * 2.0)

SCENES = {
    "pysph-dambreak": dict(
        phases=[Phase("water", 1000.0, 0.0, 1e-3, 1.0, 1e-3)],
        numerics=dict(dp=0.01, c0=_C0, h_over_dp=1.3, artificial_viscosity=0.1,
                      viscosity="none", density_diffusion=0.0, integrator="pec",
                      shifting=Shifting(enabled=False))),
    "hb-dambreak": dict(
        phases=[Phase("carbopol", 1000.0, 58.0, 35.0, 0.33, 10.0)],
        numerics=dict(dp=0.01, c0=_C0, h_over_dp=1.3, viscosity="implicit",
                      density_diffusion=0.1, integrator="symplectic")),
    "paper-downstream": dict(
        phases=[Phase("surge", 1000.0, 58.0, 35.0, 0.33, 1e4),
                Phase("bed", 1000.0, 98.0, 35.0, 0.33, 1e4)],
        numerics=dict(dp=0.0005, h_over_dp=2.8, c0=25.0),
        geometry={"type": "flume", "bed_depth": 0.012}, slope_deg=20.0,
        segment_seconds=10.0),
}
DEFAULT_SCENES = ("pysph-dambreak", "hb-dambreak")
FILM_SCENES = ("film-cap",)
DOWNSTREAM_SCENES = {"downstream-coarse": "coarse", "downstream-medium": "medium"}
_FILM = dict(slope_deg=24.0, depth=0.040, nz=20, mu_reg=1e4, c0=10.0)


def _nbytes(a) -> int:
    return int(a.size) * a.dtype.itemsize


def bench_scene(name: str, steps: int = 200, warmup: int = 20,
                backend: str = "cpu") -> dict:
    """Time ``steps`` steps of scene ``name`` after ``warmup`` untimed ones."""
    spec = SCENES[name]
    num = Numerics(**spec["numerics"], g=9.81, slope_deg=spec.get("slope_deg", 0.0))
    phases = PhaseTable(spec["phases"])
    scene = build_scene(spec.get("geometry", _GEOMETRY), phases, num)
    st = make_stepper(backend, scene.particles, phases, num, scene.domain)
    for _ in range(warmup):
        st.advance()
    for k in st.timers:
        st.timers[k] = 0.0
    t_start = st.t
    t0 = time.perf_counter()
    for _ in range(steps):
        st.advance()
    wall = time.perf_counter() - t0
    pa = st.pa
    n = pa.n
    mem = pa.nbytes() + _nbytes(st.nl.nbr) + _nbytes(st.nl.nn) + _nbytes(st.nl.keys) * 2
    split = {k: v / wall for k, v in st.timers.items()}
    split["other"] = max(0.0, 1.0 - sum(split.values()))
    simulated = st.t - t_start
    out = {
        "code": "sph", "scene": name, "backend": st.backend, "device": st.device,
        "particles": n, "steps": steps, "wall_s": wall,
        "particle_steps_per_s": n * steps / wall,
        "mean_neighbours": st.nl.mean_neighbours(pa, st.h),
        "threads": numba.get_num_threads(), "time_fraction": split,
        "bytes_per_particle": mem / n, "neighbour_builds": st.nl.builds,
        "force_evaluations_per_step": 1 if num.integrator == "pec" else 2,
        "simulated_s": simulated,
        "wall_s_per_simulated_s": wall / simulated if simulated > 0 else math.inf,
        "viscous_solver": st.visc.stats(),
    }
    if "segment_seconds" in spec:
        out["projected_segment_wall_s"] = spec["segment_seconds"] * out["wall_s_per_simulated_s"]
        out["segment_seconds"] = spec["segment_seconds"]
    return out


def _film_stepper(viscosity: str, backend: str = "cpu") -> Stepper:
    f = _FILM
    dp = f["depth"] / f["nz"]
    num = Numerics(dp=dp, c0=f["c0"], slope_deg=f["slope_deg"], viscosity=viscosity)
    carbopol = Phase("carbopol", 1000.0, 58.0, 35.0, 0.33, f["mu_reg"])
    phases = PhaseTable([carbopol])
    scene = build_scene({"type": "layer", "length": 12 * dp, "depth": f["depth"]},
                        phases, num)
    pa = scene.particles
    fl = pa.kind == KIND_FLUID
    pa.u[fl] = exact.capped_film_profile(np.clip(pa.z[fl], 0.0, f["depth"]), f["depth"],
                                         f["slope_deg"], carbopol.tau_y, carbopol.k,
                                         carbopol.n, f["mu_reg"], carbopol.rho0)
    return make_stepper(backend, pa, phases, num, scene.domain)


def _run_timed(st: Stepper, t_end: float) -> float:
    for k in st.timers:
        st.timers[k] = 0.0
    t0 = time.perf_counter()
    while st.t < t_end - 1e-12:
        st.advance(t_end)
    return time.perf_counter() - t0


def _surface_speed(st: Stepper) -> float:
    fl = st.pa.kind == KIND_FLUID
    top = np.argsort(st.pa.z[fl])[-12:]
    return float(st.pa.u[fl][top].mean())


def bench_film(seconds: float = 1.0, explicit_window: float = 0.01,
               backend: str = "cpu") -> dict:
    """Implicit against explicit viscosity on the ``film-cap`` scene (module docstring)."""
    f = _FILM
    ref = exact.capped_film_surface_speed(f["depth"], f["slope_deg"], 58.0, 35.0, 0.33,
                                          f["mu_reg"], 1000.0)
    # warm the kernels (compile excluded from the timings)
    for v in ("explicit", "implicit"):
        w = _film_stepper(v, backend)
        for _ in range(3):
            w.advance()
    ex = _film_stepper("explicit", backend)
    wall_ex = _run_timed(ex, explicit_window)
    im = _film_stepper("implicit", backend)
    wall_window = _run_timed(im, explicit_window)
    fl = ex.pa.by_pid("kind") == KIND_FLUID
    du = float(np.abs(im.pa.by_pid("u") - ex.pa.by_pid("u"))[fl].max())
    steps_window = im.steps
    wall_im = wall_window + _run_timed(im, seconds)
    stats = im.visc.stats()
    per_s_ex = wall_ex / explicit_window
    per_s_im = wall_im / (explicit_window + seconds)
    return {
        "code": "sph", "scene": "film-cap", "backend": im.backend, "device": im.device,
        "particles": im.pa.n,
        "threads": numba.get_num_threads(), "mu_reg": f["mu_reg"],
        "explicit": {"simulated_s": explicit_window, "steps": ex.steps, "wall_s": wall_ex,
                     "dt_s": explicit_window / ex.steps, "wall_s_per_simulated_s": per_s_ex},
        "implicit": {"simulated_s": explicit_window + seconds, "steps": im.steps, "wall_s": wall_im,
                     "dt_s": (explicit_window + seconds) / im.steps,
                     "wall_s_per_simulated_s": per_s_im,
                     "iterations_mean": stats["iterations_mean"],
                     "iterations_max": stats["iterations_max"],
                     "iterations_histogram": stats["iterations_histogram"],
                     "solve_time_fraction": im.timers["viscous solve"] / wall_im},
        "speedup": per_s_ex / per_s_im,
        "max_speed_difference_at_window_rel": du / ref,
        "implicit_surface_speed_rel_error": _surface_speed(im) / ref - 1.0,
        "steps_in_window": {"explicit": ex.steps, "implicit": steps_window},
    }


# -- downstream segments: acoustic against dual time stepping ---------------------------

def _repo_config() -> Path:
    return Path(__file__).resolve().parents[1] / "config"


def _flume_configs(preset: str, config_dir: Path | None = None) -> tuple[dict, dict]:
    """The resolved dam-break and control run files of ``preset`` (the repository's
    ``config/flume/*.yaml`` with ``config/presets/<preset>.yaml`` and the preset's
    calibrated ``x_gate``; the control is the downstream segment with ``bed_depth: 0`` and
    the campaign's rigid 1000 Pa bed phase)."""
    import yaml

    from .calibrate import read_calibration_table
    from .config import merge, validate
    root = Path(config_dir) if config_dir else _repo_config()
    files = {"dambreak": root / "flume" / "dambreak.yaml",
             "downstream": root / "flume" / "downstream.yaml",
             "preset": root / "presets" / f"{preset}.yaml"}
    missing = [str(f) for f in files.values() if not f.exists()]
    if missing:
        raise BenchError("the downstream bench scenes need the repository's run files "
                         f"(missing: {', '.join(missing)}); run from a checkout or give "
                         "--config-dir")
    base = yaml.safe_load(files["preset"].read_text())
    # the preset's calibrated gate, as the workflow runs it (config/calibration.tsv)
    table = root / "calibration.tsv"
    gate = (read_calibration_table(table).get(preset, {}).get("x_gate")
            if table.exists() else None)
    out = {}
    for name in ("dambreak", "downstream"):
        raw = yaml.safe_load(files[name].read_text())
        raw["preset"] = f"../presets/{preset}.yaml"
        if gate is not None:
            raw["scene"] = {**raw.get("scene", {}), "x_gate": gate}
        cfg = merge(base, raw)
        if name == "downstream":
            cfg = merge(cfg, {"scene": {"bed_depth": 0.0}, "name": "control"})
            cfg["phases"] = [cfg["phases"][0], {**cfg["phases"][1], "tau_y": 1000.0}]
        out[name] = validate(cfg, str(files[name]))
    return out["dambreak"], out["downstream"]


class BenchError(RuntimeError):
    """A bench scene cannot run here (the message says why)."""


def cache_dir() -> Path:
    """Where the downstream bench keeps its dam-break states."""
    env = os.environ.get("SPH_BENCH_CACHE")
    return Path(env) if env else Path.home() / ".cache" / "sph-entrainment" / "bench"


def dambreak_state(preset: str, config_dir: Path | None = None, threads: int | None = None,
                   log=print) -> Path:
    """The cached dam-break ``state.nc`` of ``preset``, made by ``sph run`` if missing."""
    from .simulation import run_simulation
    db, _ = _flume_configs(preset, config_dir)
    key = hashlib.sha256(json.dumps(db, sort_keys=True).encode()).hexdigest()[:12]
    folder = cache_dir() / f"dambreak-{preset}-{key}"
    state = folder / "state.nc"
    if state.exists():
        log(f"dam-break state of the {preset} preset: {state} (cached)")
        return state
    log(f"dam-break state of the {preset} preset: running the dam break into {folder} "
        "(once; cached for later runs)")
    rec = run_simulation(db, folder, progress="log", threads=threads, resume=True)
    if rec["status"] != "completed":
        raise BenchError(f"the {preset} dam break failed: {rec.get('failure')}")
    return state


# the baseline: today's scheme at the study's A_CFL
ACOUSTIC_BASELINE = {"time_stepping": "acoustic", "cfl": 0.2, "integrator": "symplectic"}


def _downstream_stepper(cfg: dict, state: Path, scheme: str):
    """A stepper for the control segment from ``state``: the run file's numerics with
    ``time_stepping: dual``, or `ACOUSTIC_BASELINE` for ``acoustic``."""
    from .config import Run
    from .restart import restart_particles, restart_sound_speed
    cfg = json.loads(json.dumps(cfg))
    cfg["numerics"].update(ACOUSTIC_BASELINE if scheme == "acoustic"
                           else {"time_stepping": "dual"})
    run = Run.from_config(cfg)
    run, _ = restart_sound_speed(state, cfg, run)
    pa, t0, steps0, scene, _ = restart_particles(state, cfg, run)
    return make_stepper(cfg.get("backend", "cpu"), pa, run.phases, run.numerics,
                        scene.domain, t=t0, steps=steps0), cfg


def _segment(st, seconds: float, interval: float) -> float:
    """Step ``seconds`` from the restart to the output times; returns the wall time."""
    for k in st.timers:
        st.timers[k] = 0.0
    t_start = st.t
    t0 = time.perf_counter()
    k = 0
    while st.t < t_start + seconds - 1e-9:
        k += 1
        t_next = min(t_start + k * interval, t_start + seconds)
        while st.t < t_next - 1e-12 * max(1.0, t_next):
            st.advance(t_next)
    return time.perf_counter() - t0


def _window_measures(pa, window: tuple[float, float], dp: float, z_edges) -> dict:
    fl = (pa.kind == KIND_FLUID) & (pa.phase == 0)
    x, z, u, m = pa.x[fl], pa.z[fl], pa.u[fl], pa.mass[fl]
    inw = (x >= window[0]) & (x < window[1])
    depth = float(z[inw].max() + 0.5 * dp) if inw.any() else 0.0
    idx = np.digitize(z[inw], z_edges) - 1
    nb = len(z_edges) - 1
    mu_ = np.bincount(idx[(idx >= 0) & (idx < nb)], (m * u)[inw][(idx >= 0) & (idx < nb)], nb)
    mm = np.bincount(idx[(idx >= 0) & (idx < nb)], m[inw][(idx >= 0) & (idx < nb)], nb)
    prof = np.where(mm > 0, mu_ / np.where(mm > 0, mm, 1.0), np.nan)
    return {"front": float(x.max()), "depth": depth, "profile": prof}


def bench_downstream(name: str, seconds: float = 1.0, config_dir: Path | None = None,
                     state: Path | None = None, log=print) -> list[dict]:
    """Acoustic against dual time stepping on a downstream segment (module docstring)."""
    preset = DOWNSTREAM_SCENES[name]
    _, cfg = _flume_configs(preset, config_dir)
    if state is None:
        state = dambreak_state(preset, config_dir, log=log)
    interval = float(cfg["time"]["output_interval"])
    dp = float(cfg["numerics"]["dp"])
    results, measures = [], {}
    window = None
    for scheme in ("acoustic", "dual"):
        warm, _ = _downstream_stepper(cfg, state, scheme)      # compile, untimed
        for _ in range(2):
            warm.advance()
        st, _ = _downstream_stepper(cfg, state, scheme)
        x_front0 = st.front()
        if window is None:
            centre = x_front0 - 0.05
            window = (centre - dp, centre + dp)
            z_edges = np.arange(0.0, 0.2 + dp, dp)
        steps0 = st.steps
        wall = _segment(st, seconds, interval)
        stats = st.visc.stats()
        vs = st.timers["viscous solve"]
        r = {
            "code": "sph", "scene": name, "time_stepping": scheme, "backend": st.backend,
            "device": st.device, "particles": st.pa.n, "threads": numba.get_num_threads(),
            "c0": st.num.c0, "cfl": st.num.cfl, "wall_s": wall, "simulated_s": seconds,
            "wall_s_per_simulated_s": wall / seconds,
            "steps": {"advection": st.steps - steps0 if scheme == "dual" else None,
                      "acoustic": st.substeps if scheme == "dual" else st.steps - steps0},
            "viscous_solver": {"solves": stats.get("solves", 0),
                               "iterations_per_solve": stats.get("iterations_mean", 0.0),
                               "iterations_max": stats.get("iterations_max", 0),
                               "explicit_steps": stats.get("explicit_steps", 0),
                               "time_fraction": vs / wall if wall > 0 else 0.0},
            "time_fraction": {k: v / wall for k, v in st.timers.items()},
            "dt_active_limit_counts": dict(st.dt_active),
            "neighbour_builds": st.nl.builds,
            "state": str(state), "window": list(window),
        }
        if scheme == "dual":
            r["dt_advection_limit_counts"] = dict(st.dt_advection_active)
        m = _window_measures(st.pa, window, dp, z_edges)
        m["travel"] = m["front"] - x_front0
        measures[scheme] = m
        r.update(front_x=m["front"], depth=m["depth"])
        results.append(r)
    a, d = measures["acoustic"], measures["dual"]
    both = np.isfinite(a["profile"]) & np.isfinite(d["profile"])
    l2 = (float(np.sqrt(np.sum((a["profile"][both] - d["profile"][both]) ** 2)
                        / np.sum(a["profile"][both] ** 2))) if both.any() else math.nan)
    results.append({
        "code": "sph", "scene": name, "pair": "acoustic/dual",
        "speedup": results[0]["wall_s"] / results[1]["wall_s"],
        "front_rel_diff": (d["front"] - a["front"]) / a["travel"] if a["travel"] else math.nan,
        "depth_rel_diff": d["depth"] / a["depth"] - 1.0 if a["depth"] else math.nan,
        "profile_l2_rel_diff": l2,
        "front_travel_m": a["travel"], "profile_bins": int(both.sum()),
    })
    return results


def _print_downstream(rows: list[dict]) -> None:
    for r in rows:
        if "pair" in r:
            print(f"{r['scene']:>17}: dual {r['speedup']:.2f}x faster than acoustic | "
                  f"front {r['front_rel_diff']:+.2%} of its {r['front_travel_m'] * 1e3:.1f} "
                  f"mm travel, depth {r['depth_rel_diff']:+.2%}, profile L2 "
                  f"{r['profile_l2_rel_diff']:.2%} ({r['profile_bins']} bins)", flush=True)
            continue
        v, s = r["viscous_solver"], r["steps"]
        steps = (f"{s['advection']} advection steps, {s['acoustic']} acoustic sub-steps"
                 if r["time_stepping"] == "dual" else f"{s['acoustic']} steps")
        print(f"{r['scene']:>17} [{r['time_stepping']}]: {r['particles']} particles, "
              f"c0 {r['c0']:.3g} m/s, {r['threads']} threads, {steps}, {r['wall_s']:.1f} s "
              f"for {r['simulated_s']:g} simulated s | viscous solve "
              f"{v['iterations_per_solve']:.1f} iterations per solve, "
              f"{v['time_fraction']:.0%} of the time", flush=True)


def run_bench(scenes=None, steps: int = 200, as_json: bool = False,
              film_seconds: float = 1.0, explicit_window: float = 0.01,
              backend: str = "cpu", warmup: int = 20, segment_seconds: float = 1.0,
              config_dir=None, state=None) -> list[dict]:
    results = []
    for name in scenes or (*DEFAULT_SCENES, *FILM_SCENES):
        if name in DOWNSTREAM_SCENES:
            if backend != "cpu":
                raise BenchError("the downstream scenes run on the cpu backend (their "
                                 "dam-break state is made with sph run; pass the run "
                                 "files' backend key instead)")
            rows = bench_downstream(name, segment_seconds, config_dir, state,
                                    log=(lambda m: print(m, file=sys.stderr, flush=True)))
            results += rows
            if as_json:
                for r in rows:
                    print(json.dumps(r), flush=True)
            else:
                _print_downstream(rows)
            continue
        if name in FILM_SCENES:
            r = bench_film(film_seconds, explicit_window, backend)
            results.append(r)
            if as_json:
                print(json.dumps(r), flush=True)
                continue
            e, i = r["explicit"], r["implicit"]
            print(f"{name:>15}: {r['particles']} particles, mu_reg {r['mu_reg']:g} Pa s, "
                  f"{r['threads']} threads | explicit: {e['steps']} steps of "
                  f"{e['dt_s']:.2e} s over {e['simulated_s']:g} s, {e['wall_s']:.2f} s "
                  f"({e['wall_s_per_simulated_s']:.0f} s per simulated s) | implicit: "
                  f"{i['steps']} steps of {i['dt_s']:.2e} s over {i['simulated_s']:g} s, "
                  f"{i['wall_s']:.2f} s, {i['iterations_mean']:.1f} CG iterations per "
                  f"step (max {i['iterations_max']}), solve {i['solve_time_fraction']:.0%} "
                  f"| implicit {r['speedup']:.0f}x faster | max |du| at the window "
                  f"{r['max_speed_difference_at_window_rel']:.1e} u_s, implicit u_s at "
                  f"{i['simulated_s']:g} s {r['implicit_surface_speed_rel_error']:+.2%} "
                  f"from exact", flush=True)
            continue
        r = bench_scene(name, steps=steps, warmup=warmup, backend=backend)
        results.append(r)
        if as_json:
            print(json.dumps(r), flush=True)
        else:
            f = r["time_fraction"]
            print(f"{name:>15} [{r['backend']}: {r['device']}]: {r['particles']} "
                  f"particles, {r['steps']} steps, "
                  f"{r['wall_s']:.2f} s, {r['particle_steps_per_s'] / 1e6:.2f} M particle-steps/s, "
                  f"{r['mean_neighbours']:.1f} neighbours, {r['threads']} threads, "
                  f"{r['bytes_per_particle']:.0f} B/particle | neighbours {f['neighbours']:.0%}, "
                  f"pairs {f['pairs']:.0%}, integration {f['integration']:.0%}, "
                  f"viscous solve {f['viscous solve']:.0%}, "
                  f"other {f['other']:.0%} | {r['wall_s_per_simulated_s']:.4g} wall s "
                  f"per simulated s", flush=True)
            if "projected_segment_wall_s" in r:
                print(f"{'':>15}  projected wall time of a {r['segment_seconds']:g} s "
                      f"segment: {r['projected_segment_wall_s'] / 3600:.2f} h "
                      f"({r['simulated_s']:.3g} s simulated in the stretch)", flush=True)
    return results
