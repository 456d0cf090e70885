"""Small synthetic datasets shaped like the files `sph run` writes, with known answers."""
from __future__ import annotations

import json

import numpy as np
import xarray as xr

from analysis.diagnostics import VARS


def run_config(dp=0.001, h_b=0.0, tau_y_b=58.0, slope_deg=20.0, g=9.81, rho_b=1000.0,
               bed_length=0.3, name="synthetic"):
    return {
        "name": name,
        "numerics": {"dp": dp, "c0": 20.0},
        "gravity": {"g": g, "slope_deg": slope_deg},
        "phases": [{"name": "surge", "rho0": 1000.0, "tau_y": 58.0, "k": 35.0, "n": 0.33,
                    "mu_reg": 1e4},
                   {"name": "bed", "rho0": rho_b, "tau_y": tau_y_b, "k": 35.0, "n": 0.33,
                    "mu_reg": 1e4}],
        "scene": {"type": "flume", "bed_depth": h_b, "bed_length": bed_length},
    }


def frames(t, x, z, u, phase, w=None, rho=None, mass=None, stress=None,
           segment_start=2.0, **cfg) -> xr.Dataset:
    """A frames dataset: ``t`` on the segment clock, ``x, z, u, w, rho, stress`` of shape
    (time, particle) (or (particle,) for constant in time), ``phase`` per particle."""
    t = np.asarray(t, float)
    nt = t.size
    phase = np.asarray(phase, np.int8)
    npart = phase.size

    def full(a, default):
        a = np.full(npart, default, float) if a is None else np.asarray(a, float)
        return np.broadcast_to(a, (nt, npart)).astype(np.float32)

    config = run_config(**cfg)
    dp = config["numerics"]["dp"]
    rho = full(rho, 1000.0)
    mass = np.full(npart, 1000.0 * dp**2) if mass is None else np.asarray(mass, float)
    ds = xr.Dataset(
        {
            "x": (("time", "particle"), full(x, 0.0)),
            "z": (("time", "particle"), full(z, 0.0)),
            "u": (("time", "particle"), full(u, 0.0)),
            "w": (("time", "particle"), full(w, 0.0)),
            "rho": (("time", "particle"), rho),
            "stress_norm": (("time", "particle"), full(stress, 0.0)),
            "p": (("time", "particle"), full(None, 100.0)),
            "tau_zz": (("time", "particle"), full(None, -5.0)),
            "yield_ratio": (("time", "particle"), full(stress, 0.0) / 58.0),
            "phase": ("particle", phase, {"flag_values": [0, 1],
                                          "flag_meanings": "surge bed"}),
            "mass": ("particle", mass),
        },
        coords={"time": ("time", t + segment_start),
                "t_segment": ("time", t, {"segment_start": segment_start}),
                "particle": np.arange(npart)},
        attrs={"run_config": json.dumps(config), "code_version": "test"},
    )
    return ds


def diagnostics_like(t, *, h_b=0.006, reach=0.3, bed_momentum_fraction=0.0,
                     displaced=0.0, penetration=0.0, bed_leads=0.0, profile=None,
                     z=None, x_front_surge=None) -> xr.Dataset:
    """A diagnostics dataset with the features the regime classifier reads set directly."""
    t = np.asarray(t, float)
    nt = t.size
    z = np.arange(-h_b + 0.0005, 0.03, 0.001) if z is None else np.asarray(z, float)
    prof = np.zeros((nt, z.size)) if profile is None else np.broadcast_to(profile,
                                                                         (nt, z.size))
    xs = np.linspace(-0.08, 0.3, nt) if x_front_surge is None else x_front_surge
    ds = xr.Dataset(
        {
            "x_front_surge": ("time", np.broadcast_to(xs, (nt,)).astype(float)),
            "bed_displaced_fraction": ("time", np.full(nt, displaced)),
            "surge_penetration": ("time", np.full(nt, penetration)),
            "bed_leads": ("time", np.where(np.arange(nt) >= (1.0 - bed_leads) * nt, 1.0, 0.0)),
            "u_profile": (("time", "z"), np.array(prof, float)),
            "reach": reach,
            "bed_momentum_fraction_mean": bed_momentum_fraction,
        },
        coords={"time": t + 2.0, "t_segment": ("time", t), "z": z},
        attrs={"h_b": h_b},
    )
    for name in ds.data_vars:
        ds[name].attrs.update(units=VARS[name][0], long_name=VARS[name][1])
    return ds


DP = 0.001


def body_run(front, h_b=0.0, tau_y_b=1000.0, bed_x=None):
    """The body column of test_diagnostics (h_s = 10 mm, U_s = 5 cm/s, |tau|_i = 80 Pa)
    with its front at ``front``; optionally a bed particle at ``bed_x``."""
    zs = DP * (np.arange(10) + 0.5)
    xz = 0.1 + DP * np.arange(5)
    x = np.concatenate([np.full(10, -0.0025), xz, [front]])
    z = np.concatenate([zs, np.full(5, 0.5 * DP), [0.0005]])
    stress = np.concatenate([np.zeros(10), np.full(5, 80.0), [80.0]])
    phase = np.zeros(x.size, int)
    if bed_x is not None:
        x, z = np.append(x, bed_x), np.append(z, -0.0005)
        stress, phase = np.append(stress, 0.0), np.append(phase, 1)
    return frames(np.arange(0.0, 10.01, 0.5), x, z, 0.05, phase, stress=stress, dp=DP,
                  h_b=h_b, tau_y_b=tau_y_b)


def write_run(root, run_id, ds, status="completed"):
    d = root / run_id
    d.mkdir()
    ds.to_netcdf(d / "frames.nc")
    rec = {"status": status, "config": json.loads(ds.attrs["run_config"])}
    if status == "failed":
        rec["failure"] = {"guard": "density out of range", "time": 5.25, "particle": 3,
                          "message": "rho = 2.1 rho0"}
    (d / "run.json").write_text(json.dumps(rec))
    return d
