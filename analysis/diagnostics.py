"""Per-run diagnostics (science.md section 4): frames.nc -> diagnostics.nc.

Every quantity is computed from the particle frames alone, frame by frame, and written with
``units``, ``long_name`` and a ``sampling`` attribute that says where, when and how it was
sampled. Times: ``time`` is time since gate opening (as in frames.nc); ``t_segment`` (a
coordinate on ``time``) is the downstream-segment clock on which the study's times
(t = 4, 10 s; windows at 2.5 and 7.5 s) are given. Positions: ``x`` along the channel from
the upstream edge of the bed recess, ``z`` normal to it, ``z = 0`` the channel floor (the
bed's surface), the recess ``-h_b < z < 0``, ``0 < x < L_b``.

Definitions, all from science.md section 4 unless marked as ours:

* **fronts**: ``x_front_surge`` the largest ``x`` of any surge particle; ``x_front_bed``
  the largest ``x`` of a bed particle with ``z > 0`` (NaN while none is); ``x_front_flow``
  the larger of the two.
* **velocity profile** ``u_profile(time, z)``: mean ``u`` of the particles whose ``x`` lies
  in the profile window, binned in ``z`` by bins one ``dp`` high with edges at whole
  multiples of ``dp`` (so every particle layer sits mid-bin and runs at one resolution
  share the grid). The window is ``options.profile_window`` (100-105 mm), widened about its
  centre to ``options.profile_min_width_dp`` particle spacings when narrower (at
  ``dp = 4 mm`` a 5 mm window holds one particle column); the window used is stored.
* **momentum**: ``sum(m u)`` over all surge and all bed particles in the domain (``u`` the
  down-slope velocity), their mass-weighted means, the bed fraction
  ``sum_b / (sum_s + sum_b)`` and the mean ratio ``mean_b / mean_s``.
* **moving volume** ``V(t)``: the volume ``m / rho`` of the particles with
  ``sqrt(u^2 + w^2) >= threshold``, for 0.5, 1 and 2 mm/s; also of the bed alone.
* **entrainment rate**: the instantaneous ``100 dV/dt / V`` (% per s, central differences
  in time) and its average over each 3 s window centred on 2.5 and 7.5 s, which is exactly
  ``100 ln(V(t_b) / V(t_a)) / (t_b - t_a)`` (V linearly interpolated to the window ends).
* **surge body** (``h_s``, ``U_s``, ``Fr``): in the body window (``options.body_window``,
  by default the 5 mm just upstream of the bed, widened like the profile window), at every
  frame whose combined front lies at least ``options.body_lag`` (50 mm) downstream of the
  window (the body, not the head, is passing) the surge thickness ``max z - min z + dp``
  of the surge particles there and their mean ``u`` (``surge_depth``,
  ``surge_velocity``); ``h_s`` and ``U_s`` are their means over those frames within
  ``options.body_times`` (by default the segment's last 2 s, 8-10 s: the quasi-steady
  body, science.md section 4). ``Fr = U_s / sqrt(g h_s cos(theta))``. The fixed times
  matter: the depth at the window is still rising for seconds after the head has passed,
  and the head passes later at a coarser spacing, so a mean over every frame after it
  would average a different part of that rise at each spacing (README *Convergence*, "The
  body, not the head").
* **interface stress** ``|tau|_i``: the mean viscous stress norm of the surge particles in
  the layer ``0 <= z < dp`` over the part of the bed zone ``0 < x < L_b`` that lies at
  least ``options.body_lag`` behind the combined front (under the body, not the head),
  over every frame with ``options.interface_times[0] <= t_segment <=
  options.interface_times[1]``. In the control run (rigid floor) this is the stress the
  surge's body puts on the bed's surface.
* ours, for the regime classifier: the bed's displaced fraction (mass fraction of bed
  particles more than ``options.displaced_dp`` spacings from where they started, or gone),
  its lifted fraction (``z > 0``), the surge's penetration depth into the recess (``-min z``
  of surge particles over the bed zone), the surge's plunge speed there (``-min w`` of surge
  particles below ``z = 0``), and whether a bed particle leads the combined front.
"""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from .frames import BED, SURGE, open_frames, particle_mass, run_meta
from .ncio import provenance, write_dataset


@dataclass(frozen=True)
class DiagnosticOptions:
    """Where and when the diagnostics sample (SI units; times on the segment clock)."""

    profile_window: tuple[float, float] = (0.100, 0.105)
    profile_min_width_dp: float = 2.0
    thresholds: tuple[float, ...] = (0.5e-3, 1.0e-3, 2.0e-3)
    rate_windows: tuple[float, ...] = (2.5, 7.5)
    rate_window_width: float = 3.0
    body_window: tuple[float, float] = (-0.005, 0.0)
    body_lag: float = 0.05
    body_times: tuple[float, float] = (8.0, 10.0)
    interface_times: tuple[float, float] = (2.0, 10.0)
    momentum_times: tuple[float, float] = (2.0, 10.0)
    reach_time: float = 10.0
    displaced_dp: float = 1.0

    def __post_init__(self):
        for name in ("profile_window", "body_window", "body_times", "interface_times",
                     "momentum_times"):
            lo, hi = getattr(self, name)
            if not hi > lo:
                raise ValueError(f"diagnostic option {name}: need lower < upper, got "
                                 f"({lo}, {hi})")
        if not self.thresholds or min(self.thresholds) <= 0:
            raise ValueError("diagnostic option thresholds: need positive speeds [m/s]")
        if self.rate_window_width <= 0:
            raise ValueError("diagnostic option rate_window_width: must be > 0 [s]")


def widened(window: tuple[float, float], min_width: float) -> tuple[float, float]:
    """``window`` widened symmetrically about its centre to at least ``min_width``."""
    lo, hi = window
    if hi - lo >= min_width:
        return float(lo), float(hi)
    c = 0.5 * (lo + hi)
    return c - 0.5 * min_width, c + 0.5 * min_width


def _nanmax(a: np.ndarray) -> float:
    return float(np.max(a)) if a.size else np.nan


def fronts(x: np.ndarray, z: np.ndarray, phase: np.ndarray) -> tuple[float, float, float]:
    """Surge, bed and combined fronts of one frame (NaN-masked particles ignored)."""
    ok = np.isfinite(x)
    xs = _nanmax(x[ok & (phase == SURGE)])
    xb = _nanmax(x[ok & (phase == BED) & (z > 0.0)])
    return xs, xb, float(np.fmax(xs, xb))


def profile_edges(zmin: float, zmax: float, dp: float) -> np.ndarray:
    """Bin edges one ``dp`` apart at whole multiples of ``dp`` covering [zmin, zmax]."""
    k0 = int(np.floor(zmin / dp + 1e-9))
    k1 = int(np.ceil(zmax / dp - 1e-9))
    k1 = max(k1, k0 + 1)
    return dp * np.arange(k0, k1 + 1, dtype=float)


def binned_mean(z: np.ndarray, values: np.ndarray, edges: np.ndarray,
                weights: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """Mean of ``values`` in each ``z`` bin (NaN where empty) and the count per bin."""
    w = np.ones_like(values) if weights is None else weights
    idx = np.searchsorted(edges, z, side="right") - 1
    ok = (idx >= 0) & (idx < len(edges) - 1) & np.isfinite(values)
    nb = len(edges) - 1
    cnt = np.bincount(idx[ok], minlength=nb).astype(float)
    sw = np.bincount(idx[ok], weights=w[ok], minlength=nb)
    swv = np.bincount(idx[ok], weights=(w * values)[ok], minlength=nb)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(sw > 0, swv / np.where(sw > 0, sw, 1.0), np.nan)
    return mean, cnt


def window_rate(t: np.ndarray, v: np.ndarray, centre: float, width: float) -> float:
    """Mean of ``100 dV/dt / V`` over ``[centre - width/2, centre + width/2]`` [% per s]:
    exactly ``100 ln(V(b)/V(a)) / (b - a)``; NaN if the window is not covered or V <= 0."""
    a, b = centre - 0.5 * width, centre + 0.5 * width
    ok = np.isfinite(v)
    t, v = t[ok], v[ok]
    if t.size < 2 or a < t[0] - 1e-9 or b > t[-1] + 1e-9:
        return np.nan
    va, vb = np.interp([a, b], t, v)
    if va <= 0 or vb <= 0:
        return np.nan
    return float(100.0 * np.log(vb / va) / (b - a))


def instantaneous_rate(t: np.ndarray, v: np.ndarray) -> np.ndarray:
    """``100 dV/dt / V`` [% per s] by central differences (one-sided at the ends)."""
    if t.size < 2:
        return np.full_like(v, np.nan)
    dv = np.gradient(v, t)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(v > 0, 100.0 * dv / np.where(v > 0, v, 1.0), np.nan)


# one catalogue of what diagnostics.nc holds: name -> (units, long_name, sampling)
VARS = {
    "x_front_surge": ("m", "surge front: largest x of a surge particle", "every frame"),
    "x_front_bed": ("m", "bed front: largest x of a bed particle above z = 0",
                    "every frame; NaN while no bed particle is above z = 0"),
    "x_front_flow": ("m", "combined flow front: the further downstream of the two",
                     "every frame"),
    "u_profile": ("m s-1", "slice-averaged down-slope velocity U_x(z)",
                  "particles in the profile window, bins of height dp"),
    "profile_count": ("1", "particles in each profile bin", "as u_profile"),
    "profile_bed_fraction": ("1", "mass fraction of bed material in each profile bin",
                             "as u_profile"),
    "momentum_surge": ("kg s-1", "down-slope momentum of the surge, sum(m u), per unit width",
                       "all surge particles in the domain, every frame"),
    "momentum_bed": ("kg s-1", "down-slope momentum of the bed, sum(m u), per unit width",
                     "all bed particles in the domain, every frame"),
    "mean_u_surge": ("m s-1", "mass-weighted mean down-slope velocity of the surge",
                     "all surge particles, every frame"),
    "mean_u_bed": ("m s-1", "mass-weighted mean down-slope velocity of the bed",
                   "all bed particles, every frame"),
    "bed_momentum_fraction": ("1", "bed share of down-slope momentum sum_b/(sum_s + sum_b)",
                              "every frame"),
    "mean_velocity_ratio": ("1", "mean velocity ratio mean_u_bed / mean_u_surge",
                            "every frame"),
    "kinetic_energy": ("J m-1", "kinetic energy per unit width", "all particles"),
    "mass_in_domain": ("kg m-1", "mass of the particles in the domain per unit width",
                       "all particles"),
    "moving_volume": ("m2", "moving volume per unit width: sum of m/rho where |U| >= threshold",
                      "all particles, every frame, per threshold"),
    "moving_volume_bed": ("m2", "moving volume of bed material per unit width",
                          "bed particles, every frame, per threshold"),
    "entrainment_rate": ("percent s-1", "instantaneous entrainment rate 100 dV/dt / V",
                         "central differences of moving_volume in time"),
    "entrainment_rate_window": ("percent s-1", "entrainment rate averaged over a window",
                                "100 ln(V(b)/V(a))/(b - a) over [centre -+ width/2], "
                                "segment clock"),
    "surge_depth": ("m", "surge thickness max z - min z + dp in the body window",
                    "surge particles in the body window, every frame with the combined "
                    "front body_lag past it"),
    "surge_velocity": ("m s-1", "mean down-slope velocity of the surge in the body window",
                       "surge particles in the body window, every frame with the combined "
                       "front body_lag past it"),
    "interface_stress_series": ("Pa", "mean viscous stress norm of surge particles in "
                                "0 <= z < dp over the bed zone under the body",
                                "every frame; 0 < x < min(L_b, x_front_flow - body_lag)"),
    "bed_displaced_fraction": ("1", "mass fraction of bed material displaced by more "
                               "than displaced_dp particle spacings (or gone)",
                               "every frame, against the first frame"),
    "bed_lifted_fraction": ("1", "mass fraction of bed material above z = 0", "every frame"),
    "surge_penetration": ("m", "depth of surge material below z = 0 over the bed zone",
                          "-min z of surge particles with 0 < x < L_b, 0 if none below"),
    "surge_plunge_speed": ("m s-1", "largest bed-normal downward speed of surge below z = 0",
                           "-min w of surge particles with z < 0, 0 if none"),
    "bed_leads": ("1", "1 where a bed particle leads the combined front, else 0",
                  "x_front_bed > x_front_surge"),
    "h_s": ("m", "surge body depth h_s", "mean surge_depth over the body frames"),
    "U_s": ("m s-1", "surge body velocity U_x,s", "mean surge_velocity over the body frames"),
    "Fr": ("1", "Froude number of the surge body U_s / sqrt(g h_s cos theta)", "from h_s, U_s"),
    "body_frames": ("1", "frames that entered h_s and U_s",
                    "body window, body_lag, body_times"),
    "tau_interface": ("Pa", "mean stress norm at the surge/bed interface |tau|_i",
                      "surge particles in 0 <= z < dp, 0 < x < min(L_b, x_front_flow - "
                      "body_lag), interface_times"),
    "reach": ("m", "combined-front position x_front_flow at reach_time (segment clock)",
              "linear interpolation between frames; NaN if the run ended before"),
    "bed_momentum_fraction_mean": ("1", "time mean of bed_momentum_fraction",
                                   "frames within momentum_times (segment clock)"),
    "mean_velocity_ratio_mean": ("1", "time mean of mean_velocity_ratio",
                                 "frames within momentum_times (segment clock)"),
    "moving_volume_at_reach": ("m2", "moving volume at reach_time",
                               "linear interpolation between frames, per threshold"),
}


def _masked_mean(values: np.ndarray, weights: np.ndarray) -> float:
    sw = weights.sum()
    return float((weights * values).sum() / sw) if sw > 0 else np.nan


def _at(t: np.ndarray, v: np.ndarray, when: float) -> float:
    ok = np.isfinite(v)
    if not ok.any() or when < t[ok][0] - 1e-9 or when > t[ok][-1] + 1e-9:
        return np.nan
    return float(np.interp(when, t[ok], v[ok]))


def diagnostics(frames: xr.Dataset, options: DiagnosticOptions | None = None) -> xr.Dataset:
    """Reduce a run's frames to its diagnostics (module docstring for the definitions).

    Parameters
    ----------
    frames
        A ``frames.nc`` dataset as written by ``sph run`` (dims ``time``, ``particle``).
    options
        Sampling windows and thresholds; the defaults follow science.md section 4.

    Returns
    -------
    xarray.Dataset
        Dims ``time``, ``z`` (profile bin centres), ``threshold`` and ``window``; 0-d
        scalars for the run-level numbers; every variable with ``units``, ``long_name``
        and ``sampling``; the options and the run's config as global attributes.
    """
    opt = options or DiagnosticOptions()
    meta = run_meta(frames)
    dp = meta.dp
    t_abs = np.asarray(frames["time"].values, dtype=float)
    t = np.asarray(frames["t_segment"].values, dtype=float)
    nt = t.size
    phase = frames["phase"].values.astype(int)
    mass = particle_mass(frames, meta)
    surge, bed = phase == SURGE, phase == BED
    X = frames["x"].values.astype(float)
    Z = frames["z"].values.astype(float)
    U = frames["u"].values.astype(float)
    W = frames["w"].values.astype(float)
    R = frames["rho"].values.astype(float)
    S = frames["stress_norm"].values.astype(float)
    pw = widened(opt.profile_window, opt.profile_min_width_dp * dp)
    bw = widened(opt.body_window, opt.profile_min_width_dp * dp)
    thr = np.asarray(opt.thresholds, dtype=float)

    in_pw = (X >= pw[0]) & (X < pw[1])
    zin = Z[in_pw]
    zmin = min(-meta.h_b, float(np.nanmin(zin))) if zin.size else -meta.h_b
    zmax = float(np.nanmax(zin)) if zin.size else dp
    edges = profile_edges(zmin, max(zmax, 0.0) + 1e-12, dp)
    nz = edges.size - 1

    out = {k: np.full(nt, np.nan) for k in (
        "x_front_surge", "x_front_bed", "x_front_flow", "momentum_surge", "momentum_bed",
        "mean_u_surge", "mean_u_bed", "kinetic_energy", "mass_in_domain", "surge_depth",
        "surge_velocity", "interface_stress_series", "bed_displaced_fraction",
        "bed_lifted_fraction", "surge_penetration", "surge_plunge_speed", "bed_leads")}
    prof = np.full((nt, nz), np.nan)
    pcount = np.zeros((nt, nz))
    pbed = np.full((nt, nz), np.nan)
    mv = np.zeros((thr.size, nt))
    mvb = np.zeros((thr.size, nt))
    x0, z0 = X[0], Z[0]
    bed_mass = mass[bed].sum()
    in_ti = (t >= opt.interface_times[0] - 1e-9) & (t <= opt.interface_times[1] + 1e-9)
    in_bt = (t >= opt.body_times[0] - 1e-9) & (t <= opt.body_times[1] + 1e-9)
    interface_samples = []

    for k in range(nt):
        x, z, u, w, rho = X[k], Z[k], U[k], W[k], R[k]
        ok = np.isfinite(x)
        xs, xb, xf = fronts(x, z, phase)
        out["x_front_surge"][k], out["x_front_bed"][k], out["x_front_flow"][k] = xs, xb, xf
        ms, mb = mass * (ok & surge), mass * (ok & bed)
        uu = np.where(ok, u, 0.0)
        out["momentum_surge"][k] = float((ms * uu).sum())
        out["momentum_bed"][k] = float((mb * uu).sum())
        out["mean_u_surge"][k] = _masked_mean(uu, ms)
        out["mean_u_bed"][k] = _masked_mean(uu, mb)
        speed = np.where(ok, np.hypot(u, w), 0.0)
        out["kinetic_energy"][k] = float((0.5 * mass * speed**2).sum())
        out["mass_in_domain"][k] = float(mass[ok].sum())
        vol = np.where(ok, mass / np.where(ok, rho, 1.0), 0.0)
        moving = speed[None, :] >= thr[:, None]
        mv[:, k] = (moving * vol).sum(axis=1)
        mvb[:, k] = (moving * vol * bed).sum(axis=1)

        sel = ok & in_pw[k]
        prof[k], pcount[k] = binned_mean(z[sel], u[sel], edges, mass[sel])
        pbed[k], _ = binned_mean(z[sel], bed[sel].astype(float), edges, mass[sel])

        body = ok & surge & (x >= bw[0]) & (x < bw[1])
        if body.any() and np.isfinite(xf) and xf >= bw[1] + opt.body_lag:
            out["surge_depth"][k] = float(z[body].max() - z[body].min() + dp)
            out["surge_velocity"][k] = _masked_mean(u[body], mass[body])
        zone = ok & (x > 0.0) & (x < meta.bed_length)
        layer = zone & surge & (z >= 0.0) & (z < dp) & (x < xf - opt.body_lag)
        if layer.any():
            out["interface_stress_series"][k] = float(S[k][layer].mean())
            if in_ti[k]:
                interface_samples.append(S[k][layer])
        if bed_mass > 0:
            moved = np.where(ok, np.hypot(x - x0, z - z0), np.inf) > opt.displaced_dp * dp
            out["bed_displaced_fraction"][k] = float(mass[bed & moved].sum() / bed_mass)
            out["bed_lifted_fraction"][k] = float(mass[bed & ok & (z > 0.0)].sum() / bed_mass)
        below = zone & surge & (z < 0.0)
        out["surge_penetration"][k] = float(-z[below].min()) if below.any() else 0.0
        deep = ok & surge & (z < 0.0)
        out["surge_plunge_speed"][k] = float(max(0.0, -w[deep].min())) if deep.any() else 0.0
        out["bed_leads"][k] = float(np.isfinite(xb) and xb > xs)

    with np.errstate(invalid="ignore", divide="ignore"):
        tot = out["momentum_surge"] + out["momentum_bed"]
        bmf = np.where(tot != 0, out["momentum_bed"] / np.where(tot != 0, tot, 1.0), np.nan)
        mvr = out["mean_u_bed"] / out["mean_u_surge"]
    if bed_mass == 0:
        bmf[:] = 0.0

    body_ok = np.isfinite(out["surge_depth"]) & in_bt
    h_s = float(out["surge_depth"][body_ok].mean()) if body_ok.any() else np.nan
    U_s = float(out["surge_velocity"][body_ok].mean()) if body_ok.any() else np.nan
    Fr = U_s / np.sqrt(meta.g * h_s * np.cos(meta.slope)) if body_ok.any() else np.nan
    # the mean over every (particle, frame) sample of the floor layer, not a mean of means
    tau_i = (float(np.concatenate(interface_samples).mean()) if interface_samples
             else np.nan)
    tm = (t >= opt.momentum_times[0] - 1e-9) & (t <= opt.momentum_times[1] + 1e-9)

    def tmean(a):
        a = a[tm & np.isfinite(a)]
        return float(a.mean()) if a.size else np.nan

    rates = np.array([instantaneous_rate(t, mv[i]) for i in range(thr.size)])
    wrates = np.array([[window_rate(t, mv[i], c, opt.rate_window_width)
                        for c in opt.rate_windows] for i in range(thr.size)])

    zc = 0.5 * (edges[:-1] + edges[1:])
    ds = xr.Dataset(
        coords={
            "time": ("time", t_abs, {"units": "s", "long_name": "time since gate opening"}),
            "t_segment": ("time", t, {"units": "s", "long_name":
                                      "time since the downstream segment began",
                                      "segment_start": meta.segment_start}),
            "z": ("z", zc, {"units": "m", "long_name":
                            "height above the channel floor (profile bin centre)",
                            "bin_height": dp}),
            "threshold": ("threshold", thr, {"units": "m s-1", "long_name":
                                             "speed threshold of the moving volume"}),
            "window": ("window", np.asarray(opt.rate_windows, float),
                       {"units": "s", "long_name": "entrainment window centre (segment clock)",
                        "width": opt.rate_window_width}),
        })
    for name, a in out.items():
        ds[name] = ("time", a)
    ds["bed_momentum_fraction"] = ("time", bmf)
    ds["mean_velocity_ratio"] = ("time", mvr)
    ds["u_profile"] = (("time", "z"), prof)
    ds["profile_count"] = (("time", "z"), pcount)
    ds["profile_bed_fraction"] = (("time", "z"), pbed)
    ds["moving_volume"] = (("threshold", "time"), mv)
    ds["moving_volume_bed"] = (("threshold", "time"), mvb)
    ds["entrainment_rate"] = (("threshold", "time"), rates)
    ds["entrainment_rate_window"] = (("threshold", "window"), wrates)
    ds["h_s"] = h_s
    ds["U_s"] = U_s
    ds["Fr"] = Fr
    ds["body_frames"] = int(body_ok.sum())
    ds["tau_interface"] = tau_i
    ds["reach"] = _at(t, out["x_front_flow"], opt.reach_time)
    ds["bed_momentum_fraction_mean"] = tmean(bmf)
    ds["mean_velocity_ratio_mean"] = tmean(mvr)
    ds["moving_volume_at_reach"] = ("threshold", [_at(t, mv[i], opt.reach_time)
                                                  for i in range(thr.size)])
    for name, (units, long_name, sampling) in VARS.items():
        ds[name].attrs.update(units=units, long_name=long_name, sampling=sampling)
    ds["u_profile"].attrs["window"] = list(pw)
    ds["profile_count"].attrs["window"] = list(pw)
    ds["surge_depth"].attrs["window"] = list(bw)
    ds["bed_leads"].attrs.update(flag_values=[0, 1], flag_meanings="surge_leads bed_leads")
    ds.attrs.update(provenance(
        "Per-run diagnostics of an SPH surge/bed run (science.md section 4)",
        source_config=meta.config, code_version=meta.code_version))
    ds.attrs.update(
        run_name=meta.name, h_b=meta.h_b, tau_y_b=meta.tau_y[BED] if len(meta.tau_y) > 1
        else np.nan, dp=dp, c0=meta.c0, mu_reg_surge=meta.mu_reg[SURGE],
        slope_deg=meta.slope_deg, g=meta.g, bed_length=meta.bed_length,
        rho0_bed=meta.rho0[BED] if len(meta.rho0) > 1 else meta.rho0[SURGE],
        profile_window=list(pw), body_window=list(bw),
        diagnostic_options=json.dumps(asdict(opt)),
        comment=__doc__.split("\n\n", 1)[1])
    return ds


def write_diagnostics(frames_path: str | Path, out_path: str | Path,
                      options: DiagnosticOptions | None = None) -> xr.Dataset:
    """Compute the diagnostics of ``frames_path`` and write them atomically to ``out_path``."""
    with open_frames(frames_path) as frames:
        ds = diagnostics(frames, options)
    write_dataset(ds, out_path)
    return ds
