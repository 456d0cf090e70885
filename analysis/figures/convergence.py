"""One campaign number against the particle spacing dp (the convergence target): a line per
run (and per threshold / window of the vector numbers) through the presets' values, the
Richardson estimate at dp = 0 (hollow marker; with two presets the first-order
extrapolation, analysis/convergence.py), and the estimated error bars."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..convergence import is_lower_bound
from . import colours, new_figure, no_data, save_figure

# the figure per quantity (file stem = the quantity's name)
FIGURE_QUANTITIES = ("h_s", "U_s", "tau_interface", "G_d", "Gamma", "reach", "reach_ratio",
                     "bed_momentum_fraction_mean", "moving_volume_at_reach",
                     "entrainment_rate_window", "fronts", "dambreak_arrival")
FRONTS = ("front_travel_2s", "front_travel_4s", "front_travel_8s", "front_travel_10s")


def _bound(order: float) -> str:
    """The legend's note where a line's error bars are lower bounds
    (`analysis.convergence.is_lower_bound`)."""
    if not is_lower_bound(order):
        return ""
    return (f" (p {order:.2g}: bars a lower bound)" if np.isfinite(order)
            else " (no order: bars a lower bound)")


def _series(ds: xr.Dataset, q: str):
    """``(label, values over resolution, Richardson value)`` for every line of ``q``."""
    var = ds[q]
    extra = [d for d in var.dims if d not in ("run", "resolution")]
    runs = var["run"].values if "run" in var.dims else [None]
    for r in runs:
        v = var.sel(run=r) if r is not None else var
        fr = ds[f"{q}_richardson"].sel(run=r) if r is not None else ds[f"{q}_richardson"]
        p = ds[f"{q}_order"].sel(run=r) if r is not None else ds[f"{q}_order"]
        if not extra:
            yield ((str(r) if r is not None else q) + _bound(float(p)), v.values,
                   float(fr))
            continue
        stacked = v.stack(line=extra).transpose("line", "resolution")
        frs, ps = fr.stack(line=extra), p.stack(line=extra)
        for k, idx in enumerate(stacked["line"].values):
            idx = idx if isinstance(idx, tuple) else (idx,)
            tag = ", ".join(f"{d} {float(i):g}" for d, i in zip(extra, idx, strict=True))
            yield (f"{r}, {tag}" + _bound(float(ps.values[k])), stacked.values[k],
                   float(frs.values[k]))


def convergence_figure(ds: xr.Dataset, quantity: str):
    """The figure of ``quantity`` (one of FIGURE_QUANTITIES; ``fronts``: the combined
    front at t = 2, 4, 8, 10 s)."""
    dp_mm = 1000 * ds["dp"].values.astype(float)
    names = list(FRONTS) if quantity == "fronts" else [quantity]
    fig, ax = new_figure(figsize=(6.0, 4.2))
    lines = [(f"{n[len('front_travel_'):]}: {lab}" if quantity == "fronts" else lab, y, fr)
             for n in names if n in ds for lab, y, fr in _series(ds, n)]
    lines = [ln for ln in lines if np.isfinite(ln[1]).any()]
    if not lines:
        no_data(ax, f"no finite {quantity} at any preset")
    for (lab, y, fr), c in zip(lines, colours(len(lines), "tab10"), strict=True):
        err = np.abs(y - fr) if np.isfinite(fr) else None
        ax.errorbar(dp_mm, y, yerr=err, marker="o", color=c, lw=1.2, ms=4, capsize=2,
                    label=lab)
        if np.isfinite(fr):
            ax.plot([0.0, dp_mm[-1]], [fr, y[-1]], ":", color=c, lw=1)
            ax.plot([0.0], [fr], marker="o", mfc="none", color=c, ms=6)
    ax.set_xlim(left=-0.2)
    ax.set_xlabel("particle spacing dp [mm] (hollow: Richardson estimate at dp = 0)")
    attrs = ds[names[0]].attrs if names[0] in ds else {}
    ax.set_ylabel(f"{attrs.get('long_name', quantity)} [{attrs.get('units', '')}]"
                  if quantity != "fronts" else "combined front's travel since t = 0 [m]",
                  fontsize=8)
    if len(lines) <= 12 and lines:
        ax.legend(fontsize=6, loc="best")
    presets = ", ".join(f"{r} {d:g} mm" for r, d in zip(ds["resolution"].values, dp_mm,
                                                        strict=True))
    order = ("observed order" if ds.sizes["resolution"] > 2 else
             f"order assumed {ds.attrs.get('assumed_order_two_presets', 1):g}")
    fig.suptitle(f"Convergence: {quantity}\npresets {presets}; {order}", fontsize=9)
    return fig


def draw(quantity: str, nc_path, out_path) -> None:
    """Draw `convergence_figure` of ``nc_path`` into ``out_path`` (written atomically)."""
    out = Path(out_path)
    out.parent.mkdir(parents=True, exist_ok=True)
    with xr.open_dataset(nc_path, decode_timedelta=False) as ds:
        fig = convergence_figure(ds.load(), quantity)
    save_figure(fig, out)
