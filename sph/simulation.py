"""Run control for one simulation: outputs, progress, checkpoints, failure records.

`run_simulation` builds the scene of a resolved run file, steps it to ``time.t_end``
writing a frame every ``time.output_interval``, checkpoints every
``time.checkpoint_interval`` wall-clock seconds (``--resume`` continues from the last
one; the solver is deterministic, so a resumed run gives the same numbers), and ends by
writing ``state.nc`` and ``run.json``. A tripped stability guard ends the run with
status ``failed``, the guard, the time and the particle in ``run.json``; ``state.nc``
then holds the last good state (the latest frame's) and ``frames.nc`` the frames up to
it.
"""
from __future__ import annotations

import logging
import sys
import time
from pathlib import Path

import numba
from tqdm import tqdm

from .config import Run
from .integrate import Stepper, Unstable
from .io import FrameWriter, code_version, read_state, write_json, write_state
from .scenes import build_scene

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


def run_simulation(config: dict, outdir: str | Path, progress: str = "auto",
                   resume: bool = False, threads: int | None = None) -> dict:
    """Run the resolved ``config`` into ``outdir``; returns the ``run.json`` record."""
    if threads:
        numba.set_num_threads(int(threads))
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    run = Run.from_config(config)
    tcfg = config["time"]
    t_end, dt_out = float(tcfg["t_end"]), float(tcfg["output_interval"])
    ckpt_path = outdir / "checkpoint.nc"

    frames_done = 0
    restored = False
    if resume and ckpt_path.exists():
        pa, t0, steps0, attrs = read_state(ckpt_path)
        frames_done = int(attrs["frames_written"])
        restored = True
        scene = build_scene(config["scene"], run.phases, run.numerics)
        log.info("resuming from %s at t = %.6g s", ckpt_path, t0)
    else:
        scene = build_scene(config["scene"], run.phases, run.numerics)
        pa, t0, steps0 = scene.particles, 0.0, 0
    wall0 = time.perf_counter()
    stepper = Stepper(pa, run.phases, run.numerics, scene.domain, t=t0, steps=steps0,
                      restored=restored)
    compile_s = time.perf_counter() - wall0
    writer = FrameWriter(outdir / "frames.nc", stepper.pa, run.phases, config,
                         float(tcfg["segment_start"]),
                         resume_at=frames_done if frames_done else None)
    record = {
        "status": "running", "code_version": code_version(), "config": config,
        "particles": int(stepper.pa.n), "fluid_particles": stepper.n_fluid,
        "threads": numba.get_num_threads(), "threading_layer": None,
    }
    if frames_done == 0:
        writer.write(stepper.t, stepper.pa, 0.0, stepper.steps)
    last_good = (stepper.pa.copy(), stepper.t, stepper.steps)
    bar = _Progress(progress, stepper.t, t_end)
    t_loop = time.perf_counter()
    steps_at_start = stepper.steps
    last_ckpt = time.perf_counter()
    failure = None
    n_frame = round(stepper.t / dt_out)
    try:
        while stepper.t < t_end - 1e-12 * max(1.0, t_end):
            t_next = min((n_frame + 1) * dt_out, t_end)
            while stepper.t < t_next - 1e-12 * max(1.0, t_next):
                stepper.advance(t_next)
            n_frame += 1
            writer.write(stepper.t, stepper.pa, stepper.last_dt, stepper.steps)
            last_good = (stepper.pa.copy(), stepper.t, stepper.steps)
            bar.update(stepper.t, stepper)
            if time.perf_counter() - last_ckpt >= float(tcfg["checkpoint_interval"]):
                writer.sync()
                write_state(ckpt_path, stepper.pa, stepper.t, stepper.steps, config,
                            {"frames_written": writer.index}, slot_order=True)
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
        "neighbour_builds": stepper.nl.builds,
        "timers_seconds": dict(stepper.timers),
        "particles_left_domain": stepper.n_out,
        "viscous_treatment": stepper.visc.name,
        "viscous_solver": stepper.visc.stats(),
    })
    if failure is None:
        record["status"] = "completed"
        state = (stepper.pa, stepper.t, stepper.steps)
    else:
        record.update({"status": "failed", "failure": {
            "guard": failure.guard, "time": failure.time, "particle": failure.particle,
            "message": str(failure)}})
        state = last_good
        log.error("run failed: %s", failure)
    writer.close()
    write_state(outdir / "state.nc", state[0], state[1], state[2], config,
                {"status": record["status"]})
    write_json(outdir / "run.json", record)
    if ckpt_path.exists():
        ckpt_path.unlink()
    return record

