"""Run control for one simulation: outputs, progress, checkpoints, failure records.

`run_simulation` builds the scene of a resolved run file, steps it to ``time.t_end``
writing a frame every ``time.output_interval``, checkpoints every
``time.checkpoint_interval`` wall-clock seconds (``--resume`` continues from the last
one; the solver is deterministic, so a resumed run gives the same numbers), and ends by
writing ``state.nc`` and ``run.json``. A tripped stability guard ends the run with
status ``failed``, the guard, the time and the particle in ``run.json``; ``state.nc``
then holds the last good state (the latest frame's) and ``frames.nc`` the frames up to
it; a guard that trips on the initial state (in the stepper's first check) gives the
same three files with the one initial frame. ``--resume`` uses a checkpoint only if it
is this run file's, by this code (this code version, or another whose ``sph`` source is
the same: `sph.io.source_digest`, so a commit to the README or the workflow does not
restart a long run; the record's ``resumed_from_version`` then names it); any other (or a
corrupt one) is renamed
``checkpoint.stale-<UTC time>.nc`` with the reason logged, and the run starts afresh.
"""
from __future__ import annotations

import json
import logging
import sys
import time
from pathlib import Path

import numba
from tqdm import tqdm

from .backend import make_stepper
from .config import Run
from .integrate import Stepper, Unstable
from .io import (
    FrameWriter,
    code_version,
    read_state,
    same_solver,
    source_digest,
    write_json,
    write_state,
)
from .resources import check_memory
from .scenes import build_scene
from .soundspeed import peak_measures
from .soundspeed import resolve as resolve_c0

log = logging.getLogger("sph")


class _Progress:
    """A tqdm bar in simulated time on a terminal, else a log line every ``every`` s."""

    def __init__(self, mode: str, t0: float, t_end: float, every: float = 10.0):
        if mode == "auto":
            mode = "bar" if sys.stderr.isatty() else "log"
        self.mode, self.t_end, self.every = mode, t_end, every
        self.last = time.perf_counter()
        self.bar = None
        if mode == "bar":
            self.bar = tqdm(total=t_end, initial=t0, unit="s", unit_scale=False,
                            bar_format="{l_bar}{bar}| {n:.4f}/{total:.4f} s "
                                       "[{elapsed}<{remaining}] {postfix}")
        self.t = t0

    def update(self, t: float, stepper: Stepper) -> None:
        if self.bar is not None:
            self.bar.update(t - self.t)
            self.bar.set_postfix_str(f"dt={stepper.dt_stable:.2e} steps={stepper.steps}",
                                     refresh=False)
        elif self.mode == "log" and time.perf_counter() - self.last >= self.every:
            self.last = time.perf_counter()
            log.info("t = %.5f / %.5f s, %d steps, dt = %.3e s", t, self.t_end,
                     stepper.steps, stepper.dt_stable)
        self.t = t

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()


def _peak_record(sound: dict, peak: list, restored: bool) -> dict:
    """The peak Mach number and density variation over the frames, and a warning where
    they exceed what ``c0: auto`` assumed (logged too: the run is not stopped)."""
    out = {"measured_peak_mach": peak[0], "measured_peak_density_variation": peak[1],
           "measured_over": "the frames of this attempt" if restored else "every frame"}
    if sound["rule"] == "auto":
        over = []
        if peak[0] > sound["mach_max"]:
            over.append(f"peak Mach {peak[0]:.3g} > mach_max {sound['mach_max']}")
        if peak[1] > sound["density_variation_max"]:
            over.append(f"peak density variation {peak[1]:.3g} > density_variation_max "
                        f"{sound['density_variation_max']}")
        if over:
            out["warning"] = ("c0: auto under-estimated the flow (" + "; ".join(over)
                              + "): give numerics.expected_velocity or a fixed c0")
            log.warning(out["warning"])
    return out


class ResumeError(ValueError):
    """A checkpoint that can neither be used nor set aside (the message says why)."""


def _differences(saved, config, path: str = "") -> list[str]:
    """The dotted keys where two resolved run files differ, with both values."""
    if isinstance(saved, dict) and isinstance(config, dict):
        out = []
        for k in sorted(set(saved) | set(config), key=str):
            sub = f"{path}.{k}" if path else str(k)
            if k not in saved or k not in config:
                out.append(f"{sub} ({'absent' if k not in saved else repr(saved[k])} in the "
                           f"checkpoint, {'absent' if k not in config else repr(config[k])} "
                           "here)")
            else:
                out += _differences(saved[k], config[k], sub)
        return out
    if isinstance(saved, list) and isinstance(config, list) and len(saved) == len(config):
        return [d for i, (a, b) in enumerate(zip(saved, config, strict=True))
                for d in _differences(a, b, f"{path}.{i}")]
    return [] if saved == config else [f"{path} ({saved!r} in the checkpoint, {config!r} here)"]


def _stale_reason(path: Path, config: dict):
    """``(state, None)`` if the checkpoint is this run's, by this code; else
    ``(None, why not)``."""
    try:
        pa, t0, steps0, attrs = read_state(path)
        saved = json.loads(attrs["run_config"])
        frames = int(attrs["frames_written"])
    except (OSError, KeyError, ValueError, RuntimeError) as exc:
        return None, f"corrupt or unreadable ({exc})"
    diff = _differences(saved, json.loads(json.dumps(config, sort_keys=True)))
    if diff:
        more = f" and {len(diff) - 5} more" if len(diff) > 5 else ""
        return None, f"written for another run file (differs in: {'; '.join(diff[:5])}{more})"
    if not same_solver(attrs):
        return None, (f"written by sph {attrs.get('code_version')}, this is sph "
                      f"{code_version()} with another solver source (the results would "
                      "not repeat)")
    return (pa, t0, steps0, frames, attrs), None


def _set_aside(path: Path, reason: str) -> dict:
    """Rename a checkpoint that must not be resumed to ``checkpoint.stale-<UTC time>.nc``
    (and the frames copy taken with it, ``frames.nc.ckpt``, to ``frames.stale-<UTC
    time>.nc``), so that the run starts afresh and nothing is lost; returns the record
    of it for ``run.json``."""
    stamp = time.strftime("%Y%m%dT%H%M%SZ", time.gmtime())
    aside = path.with_name(f"{path.stem}.stale-{stamp}{path.suffix}")
    k = 1
    while aside.exists():
        k += 1
        aside = path.with_name(f"{path.stem}.stale-{stamp}-{k}{path.suffix}")
    try:
        path.rename(aside)
        frames = path.with_name("frames.nc.ckpt")
        if frames.exists():
            frames.rename(path.with_name(f"frames{aside.stem[len(path.stem):]}.nc"))
    except OSError as exc:
        raise ResumeError(f"{path}: {reason}, and it cannot be set aside ({exc.strerror}); "
                          "move it away to start afresh") from None
    log.warning("%s: %s; set aside as %s, starting afresh", path, reason, aside.name)
    return {"path": str(aside), "reason": reason}


def _failed_at_start(failure: Unstable, pa, steps: int, run, outdir: Path, start: dict,
                     sound: dict, setup_s: float) -> dict:
    """The outputs of a run whose initial state trips a guard (a phase's density outside
    the guards, a NaN from the first force evaluation, ...): a failed run at its first
    time, as a later failure is: ``frames.nc`` with that one frame, ``state.nc`` and
    ``run.json`` saying ``failed`` with the guard."""
    config = start["config"]
    t0 = failure.time
    writer = FrameWriter(outdir / "frames.nc", pa, run.phases, config, start["segment_start"],
                         extra_attrs={"c0": run.numerics.c0})
    writer.write(t0, pa, 0.0, steps)
    writer.close()
    record = {
        "status": "failed", "code_version": code_version(), "source_digest": source_digest(),
        "config": config,
        "particles": int(pa.n), "fluid_particles": pa.n_fluid,
        "threads": numba.get_num_threads(), "threading_layer": None,
        "backend": config.get("backend", "cpu"), "device": None, **start,
        "steps": steps, "time": float(t0), "wall_seconds": 0.0, "setup_seconds": setup_s,
        "particle_steps_per_second": None, "viscous_treatment": run.numerics.viscosity,
        "sound_speed": {**sound, **_peak_record(
            sound, list(peak_measures(pa, run.phases, run.numerics.c0)),
            start["resumed_at"] is not None)},
        "failure": {"guard": failure.guard, "time": failure.time,
                    "particle": failure.particle, "message": str(failure)},
    }
    log.error("run failed on its initial state: %s", failure)
    write_state(outdir / "state.nc", pa, t0, steps, config,
                {"status": "failed", "segment_start": start["segment_start"],
                 "c0": run.numerics.c0,
                 **{k: start[k] for k in ("restart_from", "restart_time") if k in start}})
    write_json(outdir / "run.json", record)
    if (outdir / "checkpoint.nc").exists():
        (outdir / "checkpoint.nc").unlink()
    return record


def run_simulation(config: dict, outdir: str | Path, progress: str = "auto",
                   resume: bool = False, threads: int | None = None,
                   restart_from: str | Path | None = None) -> dict:
    """Run the resolved ``config`` into ``outdir``; returns the ``run.json`` record.

    ``restart_from``: a ``state.nc`` to continue from as a downstream segment
    (`sph.restart`): its time goes on, the segment clock starts there and
    ``time.t_end`` counts from it. Raises `sph.restart.RestartError` for a state that
    must not be used, `sph.config.ConfigError` for a run that would not fit in memory
    (`sph.resources`), `ResumeError` for a stale checkpoint that cannot be set aside
    (nothing is written then). With ``resume``, a checkpoint of another run file, of
    another code version, or a corrupt one is set aside (`_set_aside`, logged and
    recorded as ``checkpoint_set_aside``) and the run starts afresh. A guard that trips
    on the initial state is a failed run like a later one (`_failed_at_start`)."""
    check_memory(config)
    if threads:
        numba.set_num_threads(int(threads))
    outdir = Path(outdir)
    run = Run.from_config(config)
    tcfg = config["time"]
    t_end, dt_out = float(tcfg["t_end"]), float(tcfg["output_interval"])
    segment_start = float(tcfg["segment_start"])
    stop_x = tcfg.get("stop_at_front_x")
    ckpt_path = outdir / "checkpoint.nc"

    frames_done = 0
    restored = False
    restart_info = {}
    if restart_from is not None:
        from .restart import restart_particles, restart_sound_speed
        run, sound = restart_sound_speed(restart_from, config, run)
        pa_r, t_r, steps_r, scene, _ = restart_particles(restart_from, config, run)
        segment_start = t_r
        t_end = t_r + t_end
        restart_info = {"restart_from": str(restart_from), "restart_time": t_r}
        for k in ("restart_surge", "regenerated_velocity", "regenerated_velocity_factor"):
            if k in scene.info:
                restart_info[k] = scene.info[k]
    else:
        if (config.get("restart") or {}).get("surge", "kept") != "kept":
            from .restart import RestartError
            raise RestartError("restart.surge: regenerated needs a state to restart from "
                               "(sph run --restart-from STATE)")
        run, sound = resolve_c0(config, run, lambda r: build_scene(
            config["scene"], r.phases, r.numerics).particles)
    ckpt, stale = None, None
    if resume and ckpt_path.exists():
        ckpt, stale = _stale_reason(ckpt_path, config)
    set_aside = _set_aside(ckpt_path, stale) if stale else None
    if ckpt is not None:
        pa, t0, steps0, frames_done, attrs = ckpt
        restored = True
        if restart_from is None:
            scene = build_scene(config["scene"], run.phases, run.numerics)
        log.info("resuming from %s at t = %.6g s", ckpt_path, t0)
        if attrs.get("code_version") != code_version():
            log.info("the checkpoint was written by sph %s, this is sph %s: the same solver "
                     "source (digest %s)", attrs.get("code_version"), code_version(),
                     source_digest())
    elif restart_from is not None:
        pa, t0, steps0 = pa_r, t_r, steps_r
        log.info("restarting from %s at t = %.6g s", restart_from, t0)
    else:
        scene = build_scene(config["scene"], run.phases, run.numerics)
        pa, t0, steps0 = scene.particles, 0.0, 0
    outdir.mkdir(parents=True, exist_ok=True)
    wall0 = time.perf_counter()
    c0 = run.numerics.c0
    # the record's keys known before the stepper exists (a failure at start has them too);
    # resumed_at: the simulated time this attempt resumed from a checkpoint at (None: from
    # the start; wall_seconds and steps/s then count this attempt only); resumed_from_version:
    # the code version that wrote that checkpoint
    start = {"config": config, "scene": scene.info, "segment_start": segment_start,
             **restart_info, "resumed_at": float(t0) if restored else None,
             "resumed_from_version": attrs.get("code_version") if restored else None,
             "checkpoint_set_aside": set_aside}
    try:
        stepper = make_stepper(config.get("backend", "cpu"), pa, run.phases, run.numerics,
                               scene.domain, t=t0, steps=steps0, restored=restored,
                               resume=attrs if restored else None)
    except Unstable as exc:
        return _failed_at_start(exc, pa, steps0, run, outdir, start, sound,
                                time.perf_counter() - wall0)
    compile_s = time.perf_counter() - wall0
    writer = FrameWriter(outdir / "frames.nc", stepper.pa, run.phases, config,
                         segment_start, resume_at=frames_done if frames_done else None,
                         extra_attrs={"c0": c0})
    peak = list(peak_measures(stepper.pa, run.phases, c0))
    record = {
        "status": "running", "code_version": code_version(), "source_digest": source_digest(),
        "particles": int(stepper.pa.n), "fluid_particles": stepper.n_fluid,
        "threads": numba.get_num_threads(), "threading_layer": None,
        "backend": stepper.backend, "device": stepper.device, **start,
    }
    if frames_done == 0:
        writer.write(stepper.t, stepper.pa, 0.0, stepper.steps)
    last_good = (stepper.pa.copy(), stepper.t, stepper.steps)
    bar = _Progress(progress, stepper.t, t_end)
    t_loop = time.perf_counter()
    steps_at_start = stepper.steps
    last_ckpt = time.perf_counter()
    failure = None
    event = None
    n_frame = round((stepper.t - segment_start) / dt_out)
    try:
        while stepper.t < t_end - 1e-12 * max(1.0, t_end) and event is None:
            t_next = min(segment_start + (n_frame + 1) * dt_out, t_end)
            while stepper.t < t_next - 1e-12 * max(1.0, t_next):
                stepper.advance(t_next)
                if stop_x is not None and stepper.front() >= stop_x:
                    event = {"event": f"surge front reached x = {stop_x} m",
                             "event_time": float(stepper.t),
                             "front_x": stepper.front()}
                    log.info("%s at t = %.6g s", event["event"], stepper.t)
                    break
            n_frame += 1
            writer.write(stepper.t, stepper.pa, stepper.last_dt, stepper.steps)
            peak = [max(a, b) for a, b in zip(peak, peak_measures(stepper.pa, run.phases, c0),
                                              strict=True)]
            last_good = (stepper.pa.copy(), stepper.t, stepper.steps)
            bar.update(stepper.t, stepper)
            if time.perf_counter() - last_ckpt >= float(tcfg["checkpoint_interval"]):
                writer.snapshot()
                write_state(ckpt_path, stepper.pa, stepper.t, stepper.steps, config,
                            {"frames_written": writer.index, "c0": c0,
                             **stepper.resume_attrs()}, slot_order=True)
                last_ckpt = time.perf_counter()
    except Unstable as exc:
        failure = exc
    finally:
        bar.close()
    loop_s = time.perf_counter() - t_loop
    steps_run = stepper.steps - steps_at_start
    try:
        record["threading_layer"] = numba.threading_layer()
    except ValueError:
        pass
    record.update({
        "steps": int(stepper.steps), "time": float(stepper.t),
        "wall_seconds": loop_s, "setup_seconds": compile_s,
        "particle_steps_per_second": (stepper.pa.n * steps_run / loop_s) if loop_s > 0 else None,
        "dt_active_limit_counts": dict(stepper.dt_active),
        **stepper.stepping_record(),
        "neighbour_builds": stepper.nl.builds,
        "timers_seconds": dict(stepper.timers),
        "particles_left_domain": stepper.n_out,
        "viscous_treatment": stepper.visc.name,
        "viscous_solver": stepper.visc.stats(),
        "sound_speed": {**sound, **_peak_record(sound, peak, restored)},
    })
    if failure is None:
        record["status"] = "completed"
        state = (stepper.pa, stepper.t, stepper.steps)
        if event is not None:
            record.update(event)
        elif stop_x is not None:
            record["event"] = f"t_end reached before the surge front reached x = {stop_x} m"
    else:
        record.update({"status": "failed", "failure": {
            "guard": failure.guard, "time": failure.time, "particle": failure.particle,
            "message": str(failure)}})
        state = last_good
        log.error("run failed: %s", failure)
    writer.close()
    write_state(outdir / "state.nc", state[0], state[1], state[2], config,
                {"status": record["status"], "segment_start": segment_start, "c0": c0,
                 **({"event": event["event"], "event_time": event["event_time"]}
                    if event and failure is None else {}),
                 **restart_info})
    write_json(outdir / "run.json", record)
    if ckpt_path.exists():
        ckpt_path.unlink()
    return record

