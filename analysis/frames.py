"""Reading `frames.nc` (the particle snapshots `sph run` writes) for the diagnostics.

Only the file is read, never the solver: the run configuration comes from the file's
``run_config`` attribute, the phases from ``phase``'s ``flag_meanings``. In the flume,
phase 0 is the surge (the reservoir's material) and phase 1 the bed.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

SURGE, BED = 0, 1


@dataclass(frozen=True)
class RunMeta:
    """What the diagnostics need to know about a run, read from its frames."""

    name: str
    dp: float
    g: float
    slope_deg: float
    h_b: float
    bed_length: float
    rho0: tuple[float, ...]
    tau_y: tuple[float, ...]
    mu_reg: tuple[float, ...]
    c0: float
    segment_start: float
    config: dict
    code_version: str

    @property
    def slope(self) -> float:
        return float(np.radians(self.slope_deg))


def open_frames(path: str | Path) -> xr.Dataset:
    """Open a frames file with time kept as float seconds on every xarray version."""
    return xr.open_dataset(path, decode_timedelta=False)


def run_meta(frames: xr.Dataset) -> RunMeta:
    """The run's parameters, from the configuration stored in its frames."""
    try:
        cfg = json.loads(frames.attrs["run_config"])
    except KeyError:
        raise ValueError("frames: no run_config attribute (not written by sph run?)") from None
    phases = cfg["phases"]
    scene = cfg.get("scene", {})
    seg = float(frames["t_segment"].attrs.get(
        "segment_start", float(frames["time"][0] - frames["t_segment"][0])))
    return RunMeta(
        name=cfg.get("name", ""),
        dp=float(cfg["numerics"]["dp"]),
        g=float(cfg["gravity"]["g"]),
        slope_deg=float(cfg["gravity"]["slope_deg"]),
        h_b=float(scene.get("bed_depth", 0.0)),
        bed_length=float(scene.get("bed_length", 0.3)),
        rho0=tuple(float(p.get("rho0", 1000.0)) for p in phases),
        tau_y=tuple(float(p.get("tau_y", 0.0)) for p in phases),
        mu_reg=tuple(float(p["mu_reg"]) for p in phases),
        # the c0 used: sph writes it as an attribute (c0: auto is chosen from the scene)
        c0=float(frames.attrs.get("c0", cfg["numerics"]["c0"])),
        segment_start=seg,
        config=cfg,
        code_version=str(frames.attrs.get("code_version", "")),
    )


def particle_mass(frames: xr.Dataset, meta: RunMeta) -> np.ndarray:
    """Mass per unit width of each particle [kg m-1]: the file's ``mass``, or, for files
    written before ``mass`` was stored, ``rho0 dp**2`` of its phase (within the initial
    hydrostatic compression, under 1 % at c0 = 20 m/s)."""
    if "mass" in frames:
        return np.asarray(frames["mass"].values, dtype=float)
    phase = frames["phase"].values.astype(int)
    return np.asarray(meta.rho0, dtype=float)[phase] * meta.dp**2
