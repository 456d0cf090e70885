"""Animations of a run (phase and ``U_x`` of the particles near the bed), written as GIF
with matplotlib's Pillow writer, like the study's supplementary videos."""
from __future__ import annotations

from pathlib import Path

import matplotlib.colors as mcolors
import numpy as np
import xarray as xr
from matplotlib.animation import FuncAnimation, PillowWriter

from ..frames import run_meta
from . import PHASE_COLOURS, finish, new_figure
from .snapshots import VIEW_X, VIEW_Z_TOP, marker_size


def animate_run(frames: xr.Dataset, path: str | Path, label: str = "",
                every: int = 2, fps: int = 10, resolution: str | None = None) -> int:
    """Write a GIF of the run's frames (every ``every``-th) to ``path``; returns the
    number of frames drawn. The file is written beside ``path`` and renamed into place."""
    meta = run_meta(frames)
    ks = np.arange(0, frames.sizes["time"], max(1, every))
    u_all = 1000.0 * frames["u"].values
    vmax = float(np.nanpercentile(u_all, 99.5)) if np.isfinite(u_all).any() else 1.0
    fig, axes = new_figure(2, 1, figsize=(8.0, 3.6), sharex=True, constrained_layout=True)
    zlo = -meta.h_b - 0.005
    phase = frames["phase"].values
    scs = []
    for ax in axes:
        ax.set_xlim(1000 * VIEW_X[0], 1000 * VIEW_X[1])
        ax.set_ylim(1000 * zlo, 1000 * VIEW_Z_TOP)
        ax.set_aspect("equal")
        ax.grid(False)
        ax.plot([0, 1000 * meta.bed_length], [0, 0], color="k", lw=0.4)
        ax.set_ylabel("z [mm]")
    s = marker_size(axes[0], fig, 1000 * meta.dp)
    x0, z0 = frames["x"].values[0], frames["z"].values[0]
    pts = np.c_[1000 * x0, 1000 * z0]
    scs.append(axes[0].scatter(pts[:, 0], pts[:, 1], c=phase, s=s, linewidths=0,
                               cmap=mcolors.ListedColormap(PHASE_COLOURS), vmin=-0.5,
                               vmax=1.5))
    scs.append(axes[1].scatter(pts[:, 0], pts[:, 1], c=u_all[0], s=s, linewidths=0,
                               cmap="viridis", vmin=0.0, vmax=max(vmax, 1e-6)))
    fig.colorbar(scs[1], ax=axes[1], label="U_x [mm/s]", shrink=0.9)
    axes[1].set_xlabel("x [mm]")
    title = axes[0].set_title("")
    finish(fig, f"{label}: phase (surge red, bed brown) and U_x",
           {"dp": meta.dp, "c0": meta.c0, "mu_reg_surge": meta.mu_reg[0]}, resolution)
    t = frames["t_segment"].values

    def draw(k):
        xy = np.c_[1000 * frames["x"].values[k], 1000 * frames["z"].values[k]]
        for sc in scs:
            sc.set_offsets(xy)
        scs[1].set_array(u_all[k])
        title.set_text(f"t = {t[k]:.2f} s (segment clock)")
        return [*scs, title]

    anim = FuncAnimation(fig, draw, frames=ks, blit=False)
    path = Path(path)
    tmp = path.with_name(f".{path.stem}.tmp{path.suffix}")
    try:
        anim.save(tmp, writer=PillowWriter(fps=fps))
        tmp.replace(path)
    finally:
        if tmp.exists():
            tmp.unlink()
    import matplotlib.pyplot as plt
    plt.close(fig)
    return int(ks.size)
