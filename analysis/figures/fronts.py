"""Front positions against time on the segment clock: the combined-flow front on mobile
beds of one depth against the control's, and the surge and flow fronts of given depths."""
from __future__ import annotations

import numpy as np
import xarray as xr

from . import colours, finish, new_figure

STUDY_DEPTHS = (0.006, 0.018)


def depths_to_show(ds: xr.Dataset, wanted=STUDY_DEPTHS, most: int = 2) -> list[float]:
    """The study's depths that the campaign has; if none, its own bed depths with the
    most runs (up to ``most``)."""
    h = ds["h_b"].values
    have = [d for d in wanted if np.isclose(h, d).any()]
    if have:
        return have
    beds, counts = np.unique(h[h > 0], return_counts=True)
    order = np.argsort(-counts, kind="stable")
    return [float(beds[i]) for i in order[:most]]


def _runs_at(ds, d):
    return [r for r, h in zip(ds["run"].values, ds["h_b"].values, strict=True)
            if np.isclose(h, d)]


def _control(ds, ax, var="x_front_flow", **kw):
    ctrl = ds.attrs.get("control", "none")
    if ctrl in ds["run"].values:
        c = ds[var].sel(run=ctrl)
        ax.plot(c["t_segment"], 1000 * c, "k--", lw=1.2, label="control (rigid bed)", **kw)


def _label(ds, r):
    lab = f"tau_y,b = {float(ds['tau_y_b'].sel(run=r)):.3g} Pa"
    if str(ds["status"].sel(run=r).values) != "completed":
        lab += " (failed)"
    return lab


def _bed_zone(ax, ds):
    ax.axhspan(0, 1000 * float(ds.attrs.get("bed_length", 0.3)), color="0.92", zorder=0,
               label="bed zone")


def flow_front_figure(ds: xr.Dataset, depth: float | None = None,
                      resolution: str | None = None):
    """``x_front_flow(t)`` over beds of ``depth`` (default 6 mm, the study's, or the
    campaign's best-populated depth), one curve per yield stress, the control dashed."""
    depth = depth if depth is not None else depths_to_show(ds, (0.006,), 1)[0]
    runs = _runs_at(ds, depth)
    if not runs:
        raise ValueError(f"flow front: no runs with h_b = {1000 * depth:g} mm")
    fig, ax = new_figure(figsize=(5.5, 4.0), constrained_layout=True)
    _bed_zone(ax, ds)
    _control(ds, ax)
    for r, col in zip(runs, colours(len(runs)), strict=True):
        f = ds["x_front_flow"].sel(run=r)
        ax.plot(f["t_segment"], 1000 * f, color=col, label=_label(ds, r))
    ax.set_xlabel("t (segment clock) [s]")
    ax.set_ylabel("x_front,flow [mm]")
    ax.legend(title=f"h_b = {1000 * depth:.3g} mm")
    return finish(fig, "Combined-flow front on a mobile bed against the control",
                  ds.attrs, resolution)


def surge_flow_fronts_figure(ds: xr.Dataset, depths=None, resolution: str | None = None):
    """Surge front (solid) and combined-flow front (dotted) for each depth (a panel each,
    default 6 and 18 mm, the study's), each run against the control (dashed)."""
    depths = list(depths) if depths is not None else depths_to_show(ds)
    if not depths:
        raise ValueError("surge and flow fronts: no bed runs")
    fig, axes = new_figure(1, len(depths), figsize=(5.0 * len(depths), 4.0), squeeze=False,
                           constrained_layout=True, sharey=True)
    for ax, d in zip(axes[0], depths, strict=True):
        _bed_zone(ax, ds)
        _control(ds, ax)
        runs = _runs_at(ds, d)
        for r, col in zip(runs, colours(len(runs)), strict=True):
            s = ds["x_front_surge"].sel(run=r)
            f = ds["x_front_flow"].sel(run=r)
            ax.plot(s["t_segment"], 1000 * s, color=col, label=_label(ds, r))
            ax.plot(f["t_segment"], 1000 * f, color=col, ls=":")
        ax.set_title(f"h_b = {1000 * d:.3g} mm (solid: surge front, dotted: flow front)")
        ax.set_xlabel("t (segment clock) [s]")
        ax.legend()
    axes[0, 0].set_ylabel("front position x [mm]")
    return finish(fig, "Surge and combined-flow fronts against the control", ds.attrs,
                  resolution)
