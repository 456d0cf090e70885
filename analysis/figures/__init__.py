"""The study's figures (science.md section 7) from this project's runs.

One module per figure family, each a function from datasets to a matplotlib figure:

* `rheology` -- the regularised law against the unregularised one;
* `profiles` -- the velocity-profile development and the profiles for given bed depths;
* `fronts` -- flow, surge and bed fronts against the control's;
* `snapshots` -- the phase / ``U_x`` / ``tau_zz - P`` / ``|tau|/tau_y`` panels;
* `transfer` -- momentum ratios and entrainment rates against ``G_d``;
* `phase_diagrams` -- regimes, reach, bed momentum and moving volume over the planes of
  ``(G_s, G_d, Gamma)``;
* `animations` -- a GIF of each showcase run.

`analysis.figures.catalogue` says which figures a plan can draw and why the others are
skipped; `analysis.figures.make` draws one by name. Labels use SI units, millimetres where
the study uses them; every figure's subtitle gives the resolution, ``mu_reg`` and ``c0``.
"""
from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

REGIME_COLOURS = {
    "rigid": "#4d4d4d", "surfing": "#1b9e77", "lubrication": "#66a61e",
    "shallow_ploughing": "#e6ab02", "deep_ploughing": "#d95f02", "plunging": "#7570b3",
    "unclassified": "#ffffff",
}
PHASE_COLOURS = ("#c0504d", "#8c6d31")        # surge, bed
SNAPSHOT_TIMES = (2.0, 5.0, 10.0)
PROFILE_TIMES = (4.0, 10.0)

RC = {
    "figure.dpi": 110, "savefig.dpi": 110, "font.size": 9, "axes.titlesize": 9,
    "axes.labelsize": 9, "legend.fontsize": 7.5, "axes.grid": True, "grid.alpha": 0.3,
    "axes.spines.top": False, "axes.spines.right": False,
}


def new_figure(*args, **kwargs):
    """`plt.subplots` under the project's style."""
    with plt.rc_context(RC):
        return plt.subplots(*args, **kwargs)


def subtitle(attrs: dict, resolution: str | None = None) -> str:
    """'coarse preset, dp = 4 mm, c0 = 20 m/s, mu_reg = 10 kPa s' from dataset attrs."""
    parts = []
    if resolution:
        parts.append(f"{resolution} preset")
    if "dp" in attrs:
        dp = attrs["dp"]
        parts.append(f"dp = {1000 * float(dp):.3g} mm" if not isinstance(dp, str) else
                     "dp = " + "-".join(f"{1000 * float(v):.3g}" for v in dp.split("-"))
                     + " mm")
    if "c0" in attrs:
        c0 = attrs["c0"]
        parts.append(f"c0 = {c0:.3g} m/s" if isinstance(c0, (int, float, np.floating))
                     else f"c0 = {c0} m/s")
    if "mu_reg_surge" in attrs:
        parts.append(f"mu_reg = {float(attrs['mu_reg_surge']) / 1000:.3g} kPa s")
    return ", ".join(parts)


def save_figure(fig, out) -> None:
    """Write ``fig`` to ``out`` under a temporary name renamed into place (Snakemake never
    sees half a file), and close it."""
    from pathlib import Path
    out = Path(out)
    tmp = out.with_name(f".{out.stem}.tmp{out.suffix}")
    try:
        fig.savefig(tmp)
        tmp.replace(out)
    finally:
        plt.close(fig)
        if tmp.exists():
            tmp.unlink()


def finish(fig, title: str, attrs: dict, resolution: str | None = None):
    fig.suptitle(f"{title}\n{subtitle(attrs, resolution)}", fontsize=9)
    return fig


def run_label(h_b: float, tau_y_b: float) -> str:
    if h_b == 0:
        return "control (rigid bed)"
    return f"h_b = {1000 * h_b:.3g} mm, tau_y,b = {tau_y_b:.3g} Pa"


def no_data(ax, message: str) -> None:
    """Say in the panel why it holds no curve (instead of leaving it silently empty)."""
    ax.set_xscale("linear")
    ax.set_yscale("linear")
    ax.text(0.5, 0.5, message, transform=ax.transAxes, ha="center", va="center",
            fontsize=8, color="0.3", wrap=True)


def colours(n: int, cmap: str = "viridis"):
    cm = plt.get_cmap(cmap)
    return [cm(v) for v in np.linspace(0.1, 0.9, max(n, 1))]


from .catalogue import FigureSpec, catalogue, make  # noqa: E402

__all__ = ["FigureSpec", "catalogue", "make", "new_figure", "finish", "subtitle"]
