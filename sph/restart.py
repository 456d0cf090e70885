"""Downstream segments restarted from a saved state (science.md section 3).

`restart_particles` takes the ``state.nc`` of a finished run (the dam-break segment) and
the resolved run file of a downstream segment (a ``flume`` with its bed), and returns
the particles to continue with: every surge particle of the state as it was (positions,
velocities, densities, stresses, accelerations, the implicit solver's last increment:
every persistent array), the walls of the new scene (the bed recess included) and its
bed particles, which lie downstream of the front and start at rest with hydrostatic
densities. No surge particle is moved; ids of surge particles are kept, bed and wall
particles are numbered after them.

The two run files must describe the same flume and resolution: everything but the bed
(``bed_depth``, the bed phase) must match, or the restart is refused with the keys that
differ.

``restart: {surge: regenerated, velocity_factor: F}`` imitates the study's procedure
instead (science.md section 3; reference-implementation.md section 10): its software
could not restart, so it rebuilt the surge from its outline in a new case, where every
fluid density starts at the rest density and the velocity is one uniform value. Here the
surge keeps its particles (the same outline and mass), but their densities are set to
``rho0`` (pressure zero), their stresses, strain rates and the solvers' carried state to
zero, and every surge particle moves at ``F`` times the surge's mass-weighted mean
velocity along the channel (none across it). `regenerate_surge` does it.
"""
from __future__ import annotations

import json
import math

import numpy as np

from .io import read_state
from .particles import KIND_FLUID, KIND_WALL, PERSISTENT_FLOAT, PERSISTENT_INT, Particles
from .scenes import build_scene
from .scenes.flume import layout
from .soundspeed import AUTO, remap_density
from .soundspeed import resolve as resolve_c0

# scene keys that may differ between the dam-break segment and a downstream one
BED_KEYS = ("bed_depth",)


class RestartError(ValueError):
    """The state cannot be continued with this run file (the message says why)."""


def _mismatches(old: dict, new: dict) -> list[str]:
    out = []
    so, sn = old["scene"], new["scene"]
    if sn.get("type") != "flume" or so.get("type") != "flume":
        out.append("scene.type: both runs must be 'flume' scenes")
    for key in sorted(set(so) | set(sn)):
        if key not in BED_KEYS and so.get(key) != sn.get(key):
            out.append(f"scene.{key}: {so.get(key)!r} in the state, {sn.get(key)!r} here")
    # c0 may differ: the densities are mapped to the new Tait law (`state_c0`)
    for key in ("dp", "h_over_dp", "gamma"):
        if old["numerics"][key] != new["numerics"][key]:
            out.append(f"numerics.{key}: {old['numerics'][key]!r} in the state, "
                       f"{new['numerics'][key]!r} here")
    if old["gravity"] != new["gravity"]:
        out.append(f"gravity: {old['gravity']} in the state, {new['gravity']} here")
    if old["phases"][0] != new["phases"][0]:
        out.append("phases.0 (the surge): differs from the state's")
    return out


def _read(state_path):
    try:
        old_pa, t0, steps0, attrs = read_state(state_path)
        old_cfg = json.loads(attrs["run_config"])
    except (OSError, KeyError, ValueError) as exc:
        raise RestartError(f"{state_path}: not a readable sph state file ({exc})") from None
    return old_pa, t0, steps0, attrs, old_cfg


def state_c0(attrs: dict, old_cfg: dict, state_path) -> float:
    """The speed of sound the state's densities belong to."""
    if "c0" in attrs:
        return float(attrs["c0"])
    c0 = old_cfg["numerics"]["c0"]
    if c0 == AUTO:
        raise RestartError(f"{state_path}: written with c0: auto but without the chosen c0 "
                           "(an older sph); rerun that segment")
    return float(c0)


# carried state a regenerated surge starts without (its stresses, strain rates, rates,
# the dual integrator's start-of-step copies and averaged velocities)
_REGENERATED_ZERO = ("txx", "txz", "tzz", "gdot", "ax", "az", "drho", "avx", "avz", "p")


def regenerate_surge(arrays: dict, rho0: np.ndarray, factor: float) -> float:
    """Turn the surge (fluid particles of ``arrays``, persistent arrays by name) into the
    study's regenerated one in place (module docstring); ``rho0`` per phase. Returns the
    uniform velocity it gave [m/s]."""
    live = arrays["kind"] == KIND_FLUID
    if not np.any(live):
        raise RestartError("the state has no surge particles to regenerate")
    m = arrays["mass"][live]
    u = float(factor * np.sum(m * arrays["u"][live]) / np.sum(m))
    rest = np.asarray(rho0, float)[arrays["phase"][live]]
    for k in ("u", "u0"):
        arrays[k][live] = u
    for k in ("w", "w0"):
        arrays[k][live] = 0.0
    for k in ("rho", "rho_n"):
        arrays[k][live] = rest
    for k in _REGENERATED_ZERO:
        arrays[k][live] = 0.0
    arrays["x0"][live] = arrays["x"][live]
    arrays["z0"][live] = arrays["z"][live]
    return u


def _regenerated(config: dict) -> float | None:
    """The velocity factor of a regenerated restart, None for the default (kept)."""
    r = config.get("restart") or {}
    return float(r.get("velocity_factor", 1.0)) if r.get("surge") == "regenerated" else None


def restart_sound_speed(state_path, config: dict, run):
    """``(run, choice)``: ``run`` with ``c0`` resolved for this segment
    (`sph.soundspeed`; with ``c0: auto`` from the state's flow, regenerated if the run
    file says so, and the bed's depth)."""
    old_pa, _, _, _, _ = _read(state_path)
    factor = _regenerated(config)
    if factor is not None:
        # c0 from the regenerated velocities but the state's pressures: the rest-density
        # start has none, yet the flow builds its hydrostatic pressure within a few
        # acoustic periods, which c0 must carry (else auto would take Mach alone)
        arrays = {k: getattr(old_pa, k) for k in PERSISTENT_FLOAT + PERSISTENT_INT}
        kept = {k: arrays[k].copy() for k in ("rho", "p", "rho_n")}
        regenerate_surge(arrays, run.phases.rho0, factor)
        for k, v in kept.items():
            arrays[k][:] = v
    info = layout(config["scene"], run.numerics)
    rho_b = run.phases.rho0[1] if len(run.phases) > 1 else run.phases.rho0[0]
    g_n = run.numerics.g * math.cos(math.radians(run.numerics.slope_deg))
    return resolve_c0(config, run, None, restart_particles=old_pa,
                      bed_pressure=rho_b * g_n * info["bed_depth"])


def restart_particles(state_path, config: dict, run) -> tuple[Particles, float, int, object,
                                                               dict]:
    """Particles, time, steps, scene and the state's attributes for a restart."""
    old_pa, t0, steps0, attrs, old_cfg = _read(state_path)
    problems = _mismatches(old_cfg, config)
    if problems:
        raise RestartError(f"{state_path} does not continue into this run file:\n"
                           + "\n".join(f"  - {p}" for p in problems))
    num = run.numerics
    remap_density(old_pa, run.phases, state_c0(attrs, old_cfg, state_path), num.c0,
                  num.gamma, num.rho_min, num.rho_max)
    factor = _regenerated(config)
    u_regen = None
    if factor is not None:
        arrays = {k: getattr(old_pa, k) for k in PERSISTENT_FLOAT + PERSISTENT_INT}
        u_regen = regenerate_surge(arrays, run.phases.rho0, factor)
    scene = build_scene(config["scene"], run.phases, run.numerics)
    new = scene.particles
    keep = old_pa.kind != KIND_WALL                      # surge (fluid and left ones)
    surge = {k: getattr(old_pa, k)[keep] for k in PERSISTENT_FLOAT + PERSISTENT_INT}
    ns = int(keep.sum())
    if not np.array_equal(np.sort(surge["pid"]), np.arange(ns)):
        raise RestartError(f"{state_path}: surge particle ids are not 0..{ns - 1}")
    bed = (new.kind == KIND_FLUID) & (new.phase >= 1)
    wall = new.kind == KIND_WALL
    info = scene.info
    lb, hb = info["bed_length"], info["bed_depth"]
    live = surge["kind"] == KIND_FLUID
    inside = live & (surge["x"] > -0.5 * run.numerics.dp) & (surge["x"] < lb) & (surge["z"] < 0)
    if hb > 0.0 and np.any(inside):
        raise RestartError("surge particles lie inside the bed recess; the state must end "
                           "before the front reaches the bed")
    order = np.argsort(surge["pid"])
    arrays = {}
    for k in PERSISTENT_FLOAT + PERSISTENT_INT:
        arrays[k] = np.concatenate([surge[k][order], getattr(new, k)[bed],
                                    getattr(new, k)[wall]])
    n_b, n_w = int(bed.sum()), int(wall.sum())
    arrays["pid"] = np.arange(ns + n_b + n_w, dtype=np.int32)
    pa = Particles.from_arrays(**arrays)
    info = {**info, "restart_from": str(state_path), "restart_time": t0,
            "surge_particles": ns, "bed_particles": n_b, "wall_particles": n_w}
    if u_regen is not None:
        info.update(restart_surge="regenerated", regenerated_velocity=u_regen,
                    regenerated_velocity_factor=factor)
    scene.info = info
    return pa, t0, steps0, scene, attrs
