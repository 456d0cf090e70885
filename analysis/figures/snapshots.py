"""Snapshot panels of the particles near the bed: phase, ``U_x``, the bed-normal total
normal stress ``tau_zz - P`` and the proximity to yielding ``|tau|/tau_y`` of the
particle's own phase, for several runs at several times (segment clock)."""
from __future__ import annotations

import matplotlib.colors as mcolors
import numpy as np
import xarray as xr

from ..frames import run_meta
from . import PHASE_COLOURS, SNAPSHOT_TIMES, finish, new_figure

FIELDS = {
    # name: (colour-bar label, colormap)
    "phase": ("phase (surge / bed)", None),
    "u": ("U_x [mm/s]", "viridis"),
    "normal_stress": ("tau_zz - P [Pa]", "RdBu_r"),
    "yield_ratio": ("|tau| / tau_y", "coolwarm"),
}
VIEW_X = (-0.10, 0.35)
VIEW_Z_TOP = 0.06


def field_values(frames: xr.Dataset, field: str, k: int) -> np.ndarray:
    """One frame's values of a snapshot field."""
    if field == "phase":
        return frames["phase"].values.astype(float)
    if field == "u":
        return 1000.0 * frames["u"].values[k].astype(float)
    if field == "normal_stress":
        return (frames["tau_zz"].values[k] - frames["p"].values[k]).astype(float)
    if field == "yield_ratio":
        return frames["yield_ratio"].values[k].astype(float)
    raise ValueError(f"snapshot field {field!r}: one of {sorted(FIELDS)}")


def norm_for(field: str, values: list[np.ndarray]):
    if field == "phase":
        return mcolors.BoundaryNorm([-0.5, 0.5, 1.5], 2)
    v = np.concatenate([a[np.isfinite(a)] for a in values]) if values else np.array([0.0])
    if field == "yield_ratio":
        return mcolors.LogNorm(vmin=0.25, vmax=4.0, clip=True)
    if field == "normal_stress":
        lim = float(np.nanpercentile(np.abs(v), 99)) if v.size else 1.0
        return mcolors.TwoSlopeNorm(vmin=-lim if lim > 0 else -1, vcenter=0.0,
                                    vmax=lim if lim > 0 else 1)
    hi = float(np.nanpercentile(v, 99.5)) if v.size else 1.0
    return mcolors.Normalize(vmin=min(0.0, float(np.nanmin(v))) if v.size else 0.0,
                             vmax=hi if hi > 0 else 1.0)


def marker_size(ax, fig, dp: float) -> float:
    """Scatter size [points^2] of a particle of diameter ``dp`` in data units."""
    bbox = ax.get_window_extent().transformed(fig.dpi_scale_trans.inverted())
    x0, x1 = ax.get_xlim()
    pts_per_m = bbox.width * 72.0 / (x1 - x0)
    return max((pts_per_m * dp) ** 2, 0.05)


def cmap_for(field: str):
    if field == "phase":
        return mcolors.ListedColormap(PHASE_COLOURS)
    return FIELDS[field][1]


def snapshot_figure(runs: list[tuple[str, xr.Dataset]], field: str, times=SNAPSHOT_TIMES,
                    resolution: str | None = None):
    """Rows: the runs (label, frames); columns: the times. One colour scale per figure."""
    if field not in FIELDS:
        raise ValueError(f"snapshot field {field!r}: one of {sorted(FIELDS)}")
    if not runs:
        raise ValueError("snapshots: no runs")
    metas = [run_meta(f) for _, f in runs]
    zlo = -max(m.h_b for m in metas) - 0.005
    picks, values = [], []
    for _, fr in runs:
        t = fr["t_segment"].values
        ks = [int(np.argmin(np.abs(t - when))) for when in times]
        picks.append(ks)
        values += [field_values(fr, field, k) for k in ks]
    norm = norm_for(field, values)
    cmap = cmap_for(field)
    fig, axes = new_figure(len(runs), len(times),
                           figsize=(3.4 * len(times), 0.2 + 1.25 * len(runs)),
                           squeeze=False, sharex=True, sharey=True, constrained_layout=True)
    sc = None
    for i, ((label, fr), ks, meta) in enumerate(zip(runs, picks, metas, strict=True)):
        for j, k in enumerate(ks):
            ax = axes[i, j]
            ax.set_xlim(1000 * VIEW_X[0], 1000 * VIEW_X[1])
            ax.set_ylim(1000 * zlo, 1000 * VIEW_Z_TOP)
            ax.set_aspect("equal")
            ax.grid(False)
            x, z = fr["x"].values[k], fr["z"].values[k]
            v = field_values(fr, field, k)
            ok = np.isfinite(x) & np.isfinite(v)
            sc = ax.scatter(1000 * x[ok], 1000 * z[ok], c=v[ok], s=marker_size(
                ax, fig, 1000 * meta.dp), cmap=cmap, norm=norm, linewidths=0,
                rasterized=True)
            ax.plot([0, 1000 * meta.bed_length], [0, 0], color="k", lw=0.4)
            if i == 0:
                ax.set_title(f"t = {float(fr['t_segment'][k]):.3g} s")
            if j == 0:
                ax.set_ylabel(f"{label}\nz [mm]", fontsize=7)
            if i == len(runs) - 1:
                ax.set_xlabel("x [mm]")
    cb = fig.colorbar(sc, ax=axes, shrink=0.8, label=FIELDS[field][0])
    if field == "phase":
        cb.set_ticks([0, 1], labels=["surge", "bed"])
    m = metas[0]
    return finish(fig, f"Snapshots: {FIELDS[field][0]}",
                  {"dp": m.dp, "c0": m.c0, "mu_reg_surge": m.mu_reg[0]}, resolution)
