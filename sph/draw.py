"""`sph scene --png`: the initial layout of a run, coloured by phase, with a scale.

For checking a scene before spending hours on it: walls grey, each fluid phase its own
colour, channel frame (x along the floor, z normal to it), equal axes, a scale bar and
the scene's facts in the title.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from .particles import KIND_FLUID, KIND_WALL


def draw_scene(scene, phases, path: str | Path, title: str = "") -> None:
    """Write a PNG of ``scene``'s particles to ``path``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.lines import Line2D

    pa = scene.particles
    x, z = pa.x, pa.z
    span_x = float(np.ptp(x)) or 1.0
    span_z = float(np.ptp(z)) or 1.0
    width = 12.0
    height = max(2.5, min(10.0, width * span_z / span_x + 1.5))
    fig, ax = plt.subplots(figsize=(width, height), dpi=150)
    # marker area ~ one particle spacing at this figure scale
    dp_pts = 72.0 * width * 0.8 / span_x * float(scene.info.get("dp", _spacing(pa)))
    s = max(0.05, dp_pts**2)
    handles = []
    wall = pa.kind == KIND_WALL
    ax.scatter(x[wall], z[wall], s=s, c="0.6", marker="s", linewidths=0)
    handles.append(Line2D([], [], marker="s", ls="", color="0.6", label=f"wall ({wall.sum()})"))
    colours = plt.get_cmap("tab10")
    for k, name in enumerate(phases.names):
        m = (pa.kind == KIND_FLUID) & (pa.phase == k)
        if not m.any():
            continue
        ax.scatter(x[m], z[m], s=s, color=colours(k), marker="s", linewidths=0)
        handles.append(Line2D([], [], marker="s", ls="", color=colours(k),
                              label=f"{name} ({m.sum()})"))
    ax.set_aspect("equal")
    ax.set_xlabel("x along the floor [m]")
    ax.set_ylabel("z normal to the floor [m]")
    # scale bar: a round length about a fifth of the width
    bar = 10.0 ** np.floor(np.log10(span_x / 5.0))
    x0, z0 = float(x.min()), float(z.max()) + 0.05 * span_z
    ax.plot([x0, x0 + bar], [z0, z0], "k-", lw=2)
    ax.text(x0 + bar / 2, z0 + 0.02 * span_z, f"{bar:g} m", ha="center", va="bottom")
    ax.legend(handles=handles, loc="upper right", fontsize=8)
    ax.set_title(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)


def _spacing(pa) -> float:
    """The lattice spacing, from the particle mass and density (``m = rho dp^2``)."""
    return float(np.sqrt(np.median(pa.mass / pa.rho)))
