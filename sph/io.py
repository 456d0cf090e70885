"""Files written by `sph run` (architecture.md "Files"): frames, state, run record.

Every file is written under a temporary name in the output folder and renamed into
place when complete, so a reader (Snakemake) never sees half a file. netCDF files follow
CF conventions: every variable has ``units`` and ``long_name``; global attributes carry
the resolved run configuration (JSON), the code version and the creation time.

* ``frames.nc``: fluid particles only, dims ``(time, particle)``, float32 with zlib;
  ``time`` is time since the start of the simulation (since gate opening for the flume),
  ``t_segment`` the segment clock (science.md section 3). Particles that have left the
  domain are NaN (masked), never renumbered.
* ``state.nc`` / ``checkpoint.nc``: every particle (walls included) in float64, all that
  is needed to continue the run exactly.
* ``run.json``: status, failure, steps, timings, throughput, version, configuration.
"""
from __future__ import annotations

import contextlib
import datetime as _dt
import functools
import hashlib
import json
import os
import shutil
import subprocess
from pathlib import Path

import netCDF4
import numpy as np

from . import __version__
from .particles import (
    KIND_NAMES,
    KIND_OUT,
    KIND_WALL,
    PERSISTENT_DEFAULTS,
    PERSISTENT_FLOAT,
    PERSISTENT_INT,
    Particles,
)

FRAME_VARS = {
    # name: (source array, units, long_name)
    "x": ("x", "m", "position along the channel"),
    "z": ("z", "m", "position normal to the channel"),
    "u": ("u", "m s-1", "velocity along the channel"),
    "w": ("w", "m s-1", "velocity normal to the channel"),
    "rho": ("rho", "kg m-3", "density"),
    "p": ("p", "Pa", "pressure"),
    "shear_rate": ("gdot", "s-1", "shear-rate norm sqrt(0.5 gdot:gdot)"),
    "stress_norm": (None, "Pa", "viscous stress norm sqrt(0.5 tau:tau)"),
    "tau_zz": ("tzz", "Pa", "bed-normal viscous normal stress"),
    "yield_ratio": (None, "1", "viscous stress norm over the phase's yield stress "
                    "|tau|/tau_y (> 1: yielded; NaN for a phase without yield stress)"),
    "mu_eff": ("mu", "Pa s", "effective viscosity"),
}

STATE_UNITS = {
    "x": ("m", "position along the channel"), "z": ("m", "position normal to the channel"),
    "u": ("m s-1", "velocity along the channel"), "w": ("m s-1", "velocity normal to the channel"),
    "rho": ("kg m-3", "density"), "p": ("Pa", "pressure"),
    "mass": ("kg m-1", "mass per unit width"),
    "wnx": ("1", "wall inward normal, x"), "wnz": ("1", "wall inward normal, z"),
    "wd": ("m", "wall particle depth behind the wall surface"),
    "txx": ("Pa", "viscous stress xx"), "txz": ("Pa", "viscous stress xz"),
    "tzz": ("Pa", "viscous stress zz"), "gdot": ("s-1", "shear-rate norm"),
    "mu": ("Pa s", "effective viscosity"), "ax": ("m s-2", "acceleration along x"),
    "az": ("m s-2", "acceleration along z"), "drho": ("kg m-3 s-1", "density rate"),
    "avx": ("m s-2", "viscous acceleration of the last solve along x"),
    "avz": ("m s-2", "viscous acceleration of the last solve along z"),
    "x0": ("m", "x at the start of the step"), "z0": ("m", "z at the start of the step"),
    "u0": ("m s-1", "u at the start of the step"), "w0": ("m s-1", "w at the start of the step"),
    "rho_n": ("kg m-3", "density at the start of the step"),
    "binv": ("1", "inverse lattice normalisation factor of the gradient pass"),
    "muw": ("Pa s", "viscosity of the wall ghosts seen by the particle"),
    "kind": ("1", "particle kind"), "phase": ("1", "material phase index"),
    "pid": ("1", "particle id"),
    "xref": ("m", "x when the neighbour list was built"),
    "zref": ("m", "z when the neighbour list was built"),
}


def code_version() -> str:
    """Package version, plus the git commit when run from a checkout."""
    here = Path(__file__).resolve().parent
    try:
        rev = subprocess.run(["git", "-C", str(here), "describe", "--always", "--dirty"],
                             capture_output=True, text=True, timeout=5)
        if rev.returncode == 0 and rev.stdout.strip():
            return f"{__version__}+g{rev.stdout.strip()}"
    except (OSError, subprocess.SubprocessError):
        pass
    return __version__


@functools.lru_cache(maxsize=1)
def source_digest() -> str:
    """SHA-256 (16 hex digits) of the ``sph`` package's files (its Python source and
    schema; caches left out).

    A checkpoint's numbers depend on its run file and on this source, not on the rest of
    the checkout: a commit that changes only the README or the workflow changes
    `code_version` but not this, and a long run may then resume over it.
    """
    here = Path(__file__).resolve().parent
    h = hashlib.sha256()
    for f in sorted(here.rglob("*")):
        if f.is_file() and "__pycache__" not in f.parts and f.suffix != ".pyc":
            h.update(f.relative_to(here).as_posix().encode() + b"\0" + f.read_bytes() + b"\0")
    return h.hexdigest()[:16]


def same_solver(attrs) -> bool:
    """Whether a file or record with these ``code_version`` and ``source_digest`` (a
    netCDF file's attributes, a ``run.json``) came from this solver, so that its numbers
    repeat: the same `source_digest` where it has one (whatever its code version; two
    trees that are both ``-dirty`` at one commit differ here), else, written before the
    digest was recorded, the same code version."""
    digest = attrs.get("source_digest")
    if digest is not None:
        return digest == source_digest()
    return attrs.get("code_version") == code_version()


def global_attrs(config: dict, title: str) -> dict:
    now = _dt.datetime.now(_dt.UTC).isoformat(timespec="seconds")
    return {
        "Conventions": "CF-1.10",
        "title": title,
        "source": f"sph {code_version()}",
        "code_version": code_version(),
        "source_digest": source_digest(),
        "history": f"{now} created by sph run",
        "date_created": now,
        "run_config": json.dumps(config, sort_keys=True),
    }


@contextlib.contextmanager
def atomic_path(path: str | Path):
    """Yield a temporary path beside ``path``; rename it onto ``path`` on success."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_json(path: str | Path, record: dict) -> None:
    with atomic_path(path) as tmp:
        tmp.write_text(json.dumps(record, indent=2, sort_keys=True, default=float) + "\n")


def finished_run(folder: str | Path, config: dict) -> dict | None:
    """The record of a completed run of ``config`` (a resolved run file) by this solver
    (`same_solver`) in ``folder``, or None: its numbers are the ones a new run would give."""
    folder = Path(folder)
    try:
        rec = json.loads((folder / "run.json").read_text())
    except (OSError, ValueError):
        return None
    same = rec.get("config") == json.loads(json.dumps(config))
    if (rec.get("status") == "completed" and same and (folder / "frames.nc").exists()
            and (folder / "state.nc").exists() and same_solver(rec)):
        return rec
    return None


def adopt_run(src: str | Path, dst: str | Path, rec: dict) -> dict:
    """Make the completed run in ``src`` (its record ``rec``, from `finished_run`) the
    run of ``dst`` as well: ``state.nc`` and ``frames.nc`` hard-linked (copied across
    file systems), each under a temporary name and renamed, then ``run.json`` with
    ``adopted_from``; returns that record. A rewrite of ``src`` later replaces its own
    names and leaves ``dst``'s files as they are."""
    src, dst = Path(src), Path(dst)
    dst.mkdir(parents=True, exist_ok=True)
    for name in ("state.nc", "frames.nc"):
        with atomic_path(dst / name) as tmp:
            try:
                os.link(src / name, tmp)
            except OSError:
                shutil.copy2(src / name, tmp)
    rec = {**rec, "adopted_from": str(src)}
    write_json(dst / "run.json", rec)
    return rec


def stress_norm(txx, txz, tzz):
    return np.sqrt(0.5 * (txx * txx + tzz * tzz) + txz * txz)


class FrameWriter:
    """Appends frames to ``frames.nc`` (under a temporary name until `close`)."""

    def __init__(self, path: str | Path, pa: Particles, phases, config: dict,
                 segment_start: float, resume_at: int | None = None,
                 extra_attrs: dict | None = None):
        self.path = Path(path)
        self.part = self.path.with_name(self.path.name + ".part")
        fluid_ids = np.sort(pa.pid[pa.kind != KIND_WALL])
        self.ids = fluid_ids
        self.segment_start = segment_start
        tau_y = phases.tau_y[pa.by_pid("phase")[fluid_ids]]
        self.inv_tau_y = np.where(tau_y > 0.0, 1.0 / np.where(tau_y > 0.0, tau_y, 1.0), np.nan)
        self.snapshot_path = self.path.with_name(self.path.name + ".ckpt")
        if resume_at is not None and (self.snapshot_path.exists() or self.part.exists()):
            # the copy taken with the checkpoint: a kill may have left the live file
            # half-written
            if self.snapshot_path.exists():
                shutil.copyfile(self.snapshot_path, self.part)
            self.ds = netCDF4.Dataset(self.part, "a")
            self.index = int(resume_at)
            return
        ds = netCDF4.Dataset(self.part, "w", format="NETCDF4")
        self.ds = ds
        self.index = 0
        ds.setncatts({**global_attrs(config, "SPH particle frames"), "featureType": "trajectory",
                      **(extra_attrs or {})})
        ds.createDimension("time", None)
        ds.createDimension("particle", len(fluid_ids))
        v = ds.createVariable("time", "f8", ("time",))
        v.setncatts({"units": "s", "long_name": "time since the start of the simulation",
                     "standard_name": "time"})
        v = ds.createVariable("t_segment", "f8", ("time",))
        v.setncatts({"units": "s", "long_name": "time since the start of this segment",
                     "segment_start": float(segment_start)})
        v = ds.createVariable("particle", "i4", ("particle",))
        v.setncatts({"long_name": "particle id", "cf_role": "trajectory_id", "units": "1"})
        v[:] = fluid_ids
        v = ds.createVariable("phase", "i1", ("particle",))
        v.setncatts({"long_name": "material phase", "units": "1",
                     "flag_values": np.arange(len(phases.names), dtype=np.int8),
                     "flag_meanings": " ".join(phases.names)})
        v[:] = pa.by_pid("phase")[fluid_ids]
        v = ds.createVariable("mass", "f8", ("particle",))
        v.setncatts({"long_name": "particle mass per unit width", "units": "kg m-1"})
        v[:] = pa.by_pid("mass")[fluid_ids]
        for name, (_, units, long_name) in FRAME_VARS.items():
            v = ds.createVariable(name, "f4", ("time", "particle"), zlib=True, complevel=4,
                                  fill_value=np.float32(np.nan),
                                  chunksizes=(1, len(fluid_ids)))
            v.setncatts({"units": units, "long_name": long_name, "coordinates": "t_segment"})
        for name, units, long_name in (("dt", "s", "time step"),
                                       ("step", "1", "steps taken")):
            v = ds.createVariable(name, "f8" if name == "dt" else "i8", ("time",))
            v.setncatts({"units": units, "long_name": long_name})

    def write(self, t: float, pa: Particles, dt: float, step: int) -> None:
        ds, k, ids = self.ds, self.index, self.ids
        ds["time"][k] = t
        ds["t_segment"][k] = t - self.segment_start
        ds["dt"][k] = dt
        ds["step"][k] = step
        gone = pa.by_pid("kind")[ids] == KIND_OUT
        tau = stress_norm(pa.by_pid("txx"), pa.by_pid("txz"), pa.by_pid("tzz"))[ids]
        for name, (src, _, _) in FRAME_VARS.items():
            if name == "stress_norm":
                a = tau
            elif name == "yield_ratio":
                a = tau * self.inv_tau_y
            else:
                a = pa.by_pid(src)[ids]
            a = a.astype(np.float32)
            a[gone] = np.nan
            ds[name][k, :] = a
        self.index += 1

    def sync(self) -> None:
        self.ds.sync()

    def snapshot(self) -> None:
        """Flush and keep a copy of the frames so far (taken with each checkpoint), from
        which `--resume` continues whatever state a kill left the live file in."""
        self.ds.sync()
        with atomic_path(self.snapshot_path) as tmp:
            shutil.copyfile(self.part, tmp)

    def close(self, finalise: bool = True) -> None:
        self.ds.close()
        if finalise:
            os.replace(self.part, self.path)
            if self.snapshot_path.exists():
                self.snapshot_path.unlink()


def write_state(path: str | Path, pa: Particles, t: float, steps: int, config: dict,
                extra: dict | None = None, slot_order: bool = False) -> None:
    """Write the full state (every particle) atomically to ``path``.

    In particle-id order, or with ``slot_order`` (checkpoints) in the solver's current
    slot order together with the neighbour-list reference positions, which lets a
    resumed run rebuild the very same neighbour list and repeat the numbers exactly.
    """
    order = np.arange(pa.n) if slot_order else np.argsort(pa.pid)
    names = PERSISTENT_FLOAT + PERSISTENT_INT + (("xref", "zref") if slot_order else ())
    with atomic_path(path) as tmp:
        ds = netCDF4.Dataset(tmp, "w", format="NETCDF4")
        try:
            ds.setncatts({**global_attrs(config, "SPH restartable state"), "time": float(t),
                          "steps": int(steps), **(extra or {})})
            ds.createDimension("particle", pa.n)
            for name in names:
                a = getattr(pa, name)[order]
                v = ds.createVariable(name, a.dtype, ("particle",), zlib=True, complevel=1)
                units, long_name = STATE_UNITS[name]
                v.setncatts({"units": units, "long_name": long_name})
                if name == "kind":
                    v.setncatts({"flag_values": np.array(list(KIND_NAMES), dtype=np.int32),
                                 "flag_meanings": " ".join(KIND_NAMES.values())})
                v[:] = a
        finally:
            ds.close()


def read_state(path: str | Path) -> tuple[Particles, float, int, dict]:
    """Read a state file: particles (slots in id order), time, steps, global attributes."""
    with netCDF4.Dataset(path) as ds:
        ds.set_auto_mask(False)
        arrays = {name: ds[name][:] for name in PERSISTENT_FLOAT + PERSISTENT_INT
                  if name in ds.variables or name not in PERSISTENT_DEFAULTS}
        for name, value in PERSISTENT_DEFAULTS.items():
            arrays.setdefault(name, np.full(ds.dimensions["particle"].size, value))
        ref = {name: ds[name][:] for name in ("xref", "zref") if name in ds.variables}
        attrs = {k: ds.getncattr(k) for k in ds.ncattrs()}
    pa = Particles.from_arrays(**arrays)
    for name, a in ref.items():
        getattr(pa, name)[:] = a
    return pa, float(attrs["time"]), int(attrs["steps"]), attrs

