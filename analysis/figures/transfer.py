"""Momentum transfer and entrainment against the dynamic yield number ``G_d``, one curve
per depth ratio ``Gamma`` (one per bed depth)."""
from __future__ import annotations

import numpy as np
import xarray as xr

from . import colours, finish, new_figure, no_data


def _beds(ds: xr.Dataset):
    """Completed and failed bed runs grouped by depth, sorted by ``G_d``."""
    h = ds["h_b"].values
    groups = []
    for d in np.unique(h[h > 0]):
        sel = ds.isel(run=np.flatnonzero(np.isclose(h, d)))
        sel = sel.isel(run=np.argsort(sel["G_d"].values, kind="stable"))
        groups.append((float(d), sel))
    if not groups:
        raise ValueError("no bed runs (h_b > 0) in the campaign")
    return groups


def _gamma_label(sel) -> str:
    g = float(sel["Gamma"].values[0])
    d = float(sel["h_b"].values[0])
    return f"Gamma = {g:.2g} (h_b = {1000 * d:.3g} mm)" if np.isfinite(g) else \
        f"h_b = {1000 * d:.3g} mm (Gamma unknown)"


def _failed(ax, groups):
    """Failed runs as red crosses along the bottom of the panel at their G_d."""
    gd = np.concatenate([sel["G_d"].values[sel["status"].values != "completed"]
                         for _, sel in groups])
    if gd.size:
        ax.plot(gd, np.full(gd.size, 0.03), "x", color="r", ms=6,
                transform=ax.get_xaxis_transform(), label="failed run (no result)")


def momentum_figure(ds: xr.Dataset, resolution: str | None = None):
    """Bed share of momentum ``sum U_b / (sum U_s + sum U_b)`` and the mean velocity
    ratio ``mean U_b / mean U_s`` (time means over the momentum window) against ``G_d``."""
    groups = _beds(ds)
    fig, axes = new_figure(1, 2, figsize=(9.0, 3.8), constrained_layout=True)
    for (_, sel), col in zip(groups, colours(len(groups), "plasma"), strict=True):
        for ax, var in zip(axes, ("bed_momentum_fraction_mean", "mean_velocity_ratio_mean"),
                           strict=True):
            ax.plot(sel["G_d"], sel[var], "o-", color=col, label=_gamma_label(sel))
    for ax, var in zip(axes, ("bed_momentum_fraction_mean", "mean_velocity_ratio_mean"),
                       strict=True):
        ax.set_xlabel("G_d = tau_y,b / |tau|_i")
        if not any(np.isfinite(sel[var].values).any() for _, sel in groups):
            no_data(ax, "no completed run covers the momentum window")
            continue
        _failed(ax, groups)
        ax.set_xscale("log")
    axes[0].set_ylabel("sum U_b / (sum U_s + sum U_b)")
    axes[1].set_ylabel("mean U_b / mean U_s")
    axes[0].legend()
    t = ds["bed_momentum_fraction_mean"].attrs.get("sampling", "")
    axes[1].set_title(t, fontsize=7)
    return finish(fig, "Momentum transfer into the bed", ds.attrs, resolution)


def entrainment_figure(ds: xr.Dataset, resolution: str | None = None,
                       reference: float = 1e-3):
    """Entrainment rate ``100 dV/dt / V`` of the 3 s windows at 2.5 and 7.5 s against
    ``G_d``: solid for the reference threshold (1 mm/s), faint for the others, so one sees
    that the threshold does not change the trends."""
    groups = _beds(ds)
    windows = ds["window"].values
    fig, axes = new_figure(1, len(windows), figsize=(4.5 * len(windows), 3.8),
                           squeeze=False, constrained_layout=True, sharey=True)
    thr = ds["threshold"].values
    for (_, sel), col in zip(groups, colours(len(groups), "plasma"), strict=True):
        for ax, w in zip(axes[0], windows, strict=True):
            for th in thr:
                y = sel["entrainment_rate_window"].sel(threshold=th, window=w)
                ref = np.isclose(th, reference)
                ax.plot(sel["G_d"], y, "o-" if ref else "s--", color=col, ms=6 if ref else 4,
                        alpha=1.0 if ref else 0.35, lw=1.2 if ref else 0.8,
                        label=_gamma_label(sel) if ref else None)
    for ax, w in zip(axes[0], windows, strict=True):
        ax.set_xlabel("G_d = tau_y,b / |tau|_i")
        if not any(np.isfinite(sel["entrainment_rate_window"].sel(window=w).values).any()
                   for _, sel in groups):
            no_data(ax, f"no completed run covers the window at t = {w:g} s")
        else:
            _failed(ax, groups)
            ax.set_xscale("log")
            ax.axhline(0, color="0.5", lw=0.6)
        ax.set_title(f"window centred on t = {w:g} s (width "
                     f"{ds['window'].attrs.get('width', 3.0):g} s)")
    axes[0, 0].set_ylabel("entrainment rate [% / s]")
    others = ", ".join(f"{1000 * t:g}" for t in thr if not np.isclose(t, reference))
    axes[0, 0].legend(title=f"solid: |U| >= {1000 * reference:g} mm/s; faint: {others} mm/s")
    return finish(fig, "Entrainment rate against the dynamic yield number", ds.attrs,
                  resolution)
