"""Velocity profiles: their development at the start of the downstream segment (from the
control's frames) and the slice-averaged profiles ``U_x(z)`` for given bed depths at given
times (from the campaign dataset)."""
from __future__ import annotations

import numpy as np
import xarray as xr

from ..diagnostics import binned_mean, profile_edges, widened
from ..frames import particle_mass, run_meta
from . import PROFILE_TIMES, colours, finish, new_figure, no_data


def profile_development(frames: xr.Dataset, times=(0.0, 0.25, 0.5, 1.0, 2.0),
                        window: tuple[float, float] = (-0.155, -0.145),
                        resolution: str | None = None):
    """Profiles in the surge body behind the front at the segment's start.

    The paper rebuilt the surge with a uniform velocity and let its profile re-develop;
    this project restarts from the saved state, so the profile should be developed from
    ``t = 0``: the curves should lie on each other.
    """
    meta = run_meta(frames)
    dp = meta.dp
    lo, hi = widened(window, 2 * dp)
    t = frames["t_segment"].values
    mass = particle_mass(frames, meta)
    fig, (ax, axn) = new_figure(1, 2, figsize=(8.0, 4.0), constrained_layout=True,
                                sharey=True)
    zmax = float(np.nanmax(frames["z"].values))
    edges = profile_edges(-meta.h_b, zmax, dp)
    zc = 0.5 * (edges[1:] + edges[:-1])
    drawn = 0
    for when, col in zip(times, colours(len(times), "plasma"), strict=True):
        k = int(np.argmin(np.abs(t - when)))
        if abs(t[k] - when) > 0.5 * (t[1] - t[0] if t.size > 1 else 1.0) + 1e-9:
            continue
        x, z, u = (frames[v].values[k].astype(float) for v in ("x", "z", "u"))
        sel = np.isfinite(x) & (x >= lo) & (x < hi)
        mean, _ = binned_mean(z[sel], u[sel], edges, mass[sel])
        ok = np.isfinite(mean)
        ax.plot(1000 * mean[ok], 1000 * zc[ok], "o-", ms=3, color=col,
                label=f"t = {t[k]:.2f} s")
        top = np.nanmax(np.abs(mean[ok])) if ok.any() else np.nan
        if top > 0:
            axn.plot(mean[ok] / top, 1000 * zc[ok], "o-", ms=3, color=col)
        drawn += 1
    if not drawn:
        raise ValueError("profile development: no frame at the requested times")
    ax.set_xlabel("U_x [mm/s]")
    ax.set_ylabel("z [mm]")
    ax.legend(title=f"{1000 * lo:.0f} < x < {1000 * hi:.0f} mm")
    axn.set_xlabel("U_x / max U_x (the profile's shape)")
    return finish(fig, "Velocity profile at the start of the downstream segment",
                  {"dp": dp, "c0": meta.c0, "mu_reg_surge": meta.mu_reg[0]}, resolution)


def _profile(ds: xr.Dataset, run: str, when: float):
    p = ds["u_profile"].sel(run=run).sel(t_segment=when, method="nearest")
    if abs(float(p["t_segment"]) - when) > 0.06:
        return None
    ok = np.isfinite(p.values)
    return p.values[ok], ds["z"].values[ok]


def profiles_figure(ds: xr.Dataset, depths=(0.003, 0.012, 0.030), times=PROFILE_TIMES,
                    resolution: str | None = None):
    """``U_x(z)`` in the profile window, one row per bed depth, one column per time;
    each bed's yield stresses as curves, the control dashed. Depths without runs are left
    out (the caller checks that at least one is present)."""
    h_b = ds["h_b"].values
    present = [d for d in depths if np.isclose(h_b, d).any()]
    if not present:
        raise ValueError(f"profiles: no runs with h_b in {depths}")
    ctrl = ds.attrs.get("control", "none")
    fig, axes = new_figure(len(present), len(times), figsize=(3.2 * len(times),
                                                              2.8 * len(present)),
                           squeeze=False, constrained_layout=True, sharey="row")
    for i, d in enumerate(present):
        runs = [r for r, h in zip(ds["run"].values, h_b, strict=True) if np.isclose(h, d)]
        for j, when in enumerate(times):
            ax = axes[i, j]
            drawn = 0
            if ctrl in ds["run"].values:
                got = _profile(ds, ctrl, when)
                if got is not None and got[0].size:
                    ax.plot(1000 * got[0], 1000 * got[1], "k--", lw=1, label="control")
                    drawn += 1
            for r, col in zip(runs, colours(len(runs)), strict=True):
                got = _profile(ds, r, when)
                status = str(ds["status"].sel(run=r).values)
                if got is None or got[0].size == 0:
                    continue
                lab = f"tau_y,b = {float(ds['tau_y_b'].sel(run=r)):.3g} Pa"
                if status != "completed":
                    lab += " (failed)"
                ax.plot(1000 * got[0], 1000 * got[1], "o-", ms=2.5, color=col, label=lab)
                drawn += 1
            ax.set_title(f"h_b = {1000 * d:.3g} mm, t = {when:g} s")
            ax.set_xlabel("U_x [mm/s]")
            if j == 0:
                ax.set_ylabel("z [mm]")
            if not drawn:
                no_data(ax, f"no run reached t = {when:g} s")
                continue
            ax.axhline(0, color="0.5", lw=0.6)
            ax.axhline(-1000 * d, color="0.5", lw=0.6, ls=":")
            ax.legend(loc="upper left")
    w = ds["u_profile"].attrs.get("window")
    where = f" in {1000 * w[0]:.1f} < x < {1000 * w[1]:.1f} mm" if w is not None else ""
    return finish(fig, f"Velocity profiles{where}", ds.attrs, resolution)


__all__ = ["profile_development", "profiles_figure"]
