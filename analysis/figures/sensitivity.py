"""The sensitivity campaign's charts (science.md section 6), from ``sensitivity.nc``.

* `cost_error` -- error against cost, log-log: the profile L2 error against core-seconds,
  every completed run a point labelled by its settings, one colour per ``mu_reg`` group,
  the Pareto front of each group drawn as a step line, the 5 % tolerance dashed; the
  references (error 0) sit on the bottom axis as open markers, dual time stepping runs
  are triangles.
* `stability_map` -- the runs at default numerics over (c0, mu_reg), one panel per dp,
  and the runs with other numerics (h/dp, CFL, explicit viscosity, shifting or density
  diffusion off, dual time stepping) in a last panel against their minimum pair
  distance; squares are explicit viscosity, triangles dual time stepping, the fill the
  clumped fraction; guard stops (red cross, the guard
  and time written beside) and tensile instability (orange ring: minimum pair distance
  below 0.5 dp) marked.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
import xarray as xr

from ..sensitivity import TENSILE_DP
from . import finish, new_figure

GROUP_COLOURS = ("#1b9e77", "#d95f02", "#7570b3", "#e7298a", "#66a61e", "#e6ab02")
GUARD_SHORT = {"density out of range": "rho", "non-finite state": "NaN",
               "particle through a wall": "wall", "particle escaped the domain": "escaped",
               "time step below dt_min": "dt"}


def label(ds: xr.Dataset, i: int) -> str:
    """Short settings label: 'dp4 c10' plus what differs from the defaults."""
    g = lambda k: ds[k].values[i]  # noqa: E731
    auto = "c0_auto" in ds and bool(g("c0_auto"))
    parts = [f"dp{1000 * float(g('dp')):g}",
             f"c-auto({float(g('c0')):.3g})" if auto else f"c{float(g('c0')):g}"]
    if not np.isclose(float(g("h_over_dp")), 1.3):
        parts.append(f"h{float(g('h_over_dp')):g}")
    if not np.isclose(float(g("cfl")), 0.2):
        parts.append(f"cfl{float(g('cfl')):g}")
    if str(g("viscosity")) != "implicit":
        parts.append(str(g("viscosity"))[:2])
    if str(g("shifting")) == "off":
        parts.append("noshift")
    elif str(g("shifting")) == "delta-plus":
        parts.append("delta+")
    if float(g("density_diffusion")) != 0.1:
        parts.append(f"dd{float(g('density_diffusion')):g}")
    if "time_stepping" in ds and str(g("time_stepping")) == "dual":
        parts.append("dual")
    return " ".join(parts)


def _attrs(ds):
    return {}  # no subtitle: the runs differ in every numerics key


def _film_label(ds: xr.Dataset, i: int) -> str:
    """The film run's label, as `label` gives it for the main group."""
    sub = xr.Dataset({k.removeprefix("film_"): ("run", ds[k].values)
                      for k in ds.data_vars if ds[k].dims == ("film_run",)})
    lab = label(sub, i)
    shift = {"on": "shift", "delta-plus": "delta+"}.get(str(ds["film_shifting"].values[i]), "")
    return " ".join(p for p in lab.split() if p not in ("noshift", "delta+")) + (
        f" {shift}" if shift else "")


def _film_panel(ax, ds: xr.Dataset) -> None:
    """Error against the exact steady film against cost, one colour per mu_reg."""
    cost = ds["film_core_seconds"].values.astype(float)
    err = ds["film_profile_l2"].values.astype(float)
    mus = np.unique(ds["film_mu_reg"].values)
    for j, mu in enumerate(mus):
        col = GROUP_COLOURS[(j + 3) % len(GROUP_COLOURS)]
        grp = np.flatnonzero(np.isclose(ds["film_mu_reg"].values, mu) & np.isfinite(err))
        if not grp.size:
            continue
        ax.scatter(cost[grp], err[grp], color=col, s=28, zorder=3,
                   label=f"film, mu_reg = {mu:g} Pa s")
        for i in grp:
            ax.annotate(_film_label(ds, i), (cost[i], err[i]), fontsize=6, xytext=(3, 2),
                        textcoords="offset points", color="0.2")
        front = grp[ds["film_pareto"].values[grp] == 1]
        if front.size:
            o = np.argsort(cost[front])
            ax.step(cost[front][o], err[front][o], where="post", color=col, lw=1.0,
                    alpha=0.8, zorder=2, label=f"Pareto front (mu_reg = {mu:g})")
    for i in np.flatnonzero(ds["film_status"].values != "completed"):
        ax.annotate(f"{_film_label(ds, i)}: {ds['film_guard'].values[i] or 'failed'}",
                    (0.02, 0.02), xycoords="axes fraction", fontsize=6, color="#c0392b")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cost [core-seconds]")
    ax.set_ylabel("u(z) L2 error against the exact steady film [-]")
    ax.set_title("exact solution: capped HB film (40 mm, 24 deg)", fontsize=9)
    ax.legend(loc="best", fontsize=6)


def cost_error(ds: xr.Dataset):
    film = "film_run" in ds.dims and ds.sizes["film_run"] > 0
    if film:
        fig, (ax, fax) = new_figure(1, 2, figsize=(13.0, 5.2))
        _film_panel(fax, ds)
    else:
        fig, ax = new_figure(figsize=(7.5, 5.2))
    cost = ds["core_seconds"].values.astype(float)
    err = ds["profile_l2"].values.astype(float)
    done = ds["status"].values == "completed"
    mus = np.unique(ds["mu_reg"].values)
    pos = err[np.isfinite(err) & (err > 0)]
    floor = 0.5 * pos.min() if pos.size else 1e-3
    for j, mu in enumerate(mus):
        col = GROUP_COLOURS[j % len(GROUP_COLOURS)]
        grp = np.flatnonzero(np.isclose(ds["mu_reg"].values, mu) & done & np.isfinite(err))
        if not grp.size:
            continue
        e = np.where(err[grp] > 0, err[grp], floor)
        ref = err[grp] == 0
        dual = _dual(ds)[grp]
        ax.scatter(cost[grp][~ref & ~dual], e[~ref & ~dual], color=col, s=28, zorder=3,
                   label=f"mu_reg = {mu:g} Pa s")
        if (dual & ~ref).any():
            ax.scatter(cost[grp][dual & ~ref], e[dual & ~ref], color=col, marker="^", s=40,
                       zorder=3, label=f"dual time stepping (mu_reg = {mu:g})")
        ax.scatter(cost[grp][ref], e[ref], facecolors="none", edgecolors=col, s=60,
                   zorder=3, label=f"reference (mu_reg = {mu:g})")
        for k, i in enumerate(grp):
            ax.annotate(label(ds, i), (cost[i], e[k]), fontsize=6, xytext=(3, 2),
                        textcoords="offset points", color="0.2")
        front = grp[ds["pareto"].values[grp] == 1]
        if front.size:
            o = np.argsort(cost[front])
            fx, fy = cost[front][o], np.where(err[front][o] > 0, err[front][o], floor)
            ax.step(fx, fy, where="post", color=col, lw=1.2, alpha=0.8, zorder=2,
                    label=f"Pareto front (mu_reg = {mu:g})")
    ax.axhline(float(ds.attrs.get("tolerance", 0.05)), color="0.4", ls="--", lw=0.8,
               label="5 % of the reference")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("cost [core-seconds]")
    ax.set_ylabel("velocity-profile L2 error against the finest run [-]")
    if film:
        ax.set_title("dam break: against the finest run", fontsize=9)
    ax.legend(loc="best", fontsize=6, ncol=2)
    fig.tight_layout(rect=(0, 0, 1, 0.93))
    return finish(fig, "Error against cost (profile at 0.4 s, 250 mm downstream of the gate)",
                  _attrs(ds))


def _dual(ds) -> np.ndarray:
    """Which runs used dual time stepping (none in a dataset without the column)."""
    if "time_stepping" not in ds:
        return np.zeros(ds.sizes["run"], bool)
    return ds["time_stepping"].values.astype(str) == "dual"


def _is_default(ds, i) -> bool:
    return (not _dual(ds)[i] and np.isclose(float(ds["h_over_dp"].values[i]), 1.3)
            and np.isclose(float(ds["cfl"].values[i]), 0.2)
            and str(ds["viscosity"].values[i]) == "implicit"
            and str(ds["shifting"].values[i]) == "on"
            and np.isclose(float(ds["density_diffusion"].values[i]), 0.1))


def _mark(ax, x, y, ds, i, cmap, norm, size=70):
    """One run: filled by its clumped fraction, square if explicit, a triangle if dual
    time stepping, a red cross and the guard if a guard stopped it, an orange ring if
    tensile."""
    explicit = str(ds["viscosity"].values[i]) == "explicit"
    frac = float(ds["clumped_fraction"].values[i])
    colour = cmap(norm(frac)) if np.isfinite(frac) else "#dddddd"
    marker = "s" if explicit else ("^" if _dual(ds)[i] else "o")
    ax.scatter([x], [y], marker=marker, s=size, color=colour,
               edgecolors="0.3", linewidths=0.5, zorder=3)
    if bool(ds["tensile"].values[i]):
        ax.scatter([x], [y], marker="o", s=size + 90, facecolors="none",
                   edgecolors="#fd8d3c", linewidths=1.4, zorder=4)
    if str(ds["status"].values[i]) != "completed":
        ax.scatter([x], [y], marker="x", s=size + 40, color="#d7191c", linewidths=2, zorder=5)
        g = GUARD_SHORT.get(str(ds["guard"].values[i]), str(ds["guard"].values[i]))
        ax.annotate(f"{g} at {float(ds['failure_time'].values[i]):.2f} s", (x, y),
                    fontsize=6.5, xytext=(6, -9), textcoords="offset points",
                    color="#d7191c")


def stability_map(ds: xr.Dataset):
    """Left panels: the (c0, mu_reg) grid at default numerics, one per dp; right panel:
    every run with other numerics (h/dp, CFL, viscosity, shifting, diffusion) against its
    minimum pair distance."""
    import matplotlib as mpl

    n = ds.sizes["run"]
    dps = np.unique(ds["dp"].values)
    variants = [i for i in range(n) if not _is_default(ds, i)]
    ncol = len(dps) + (1 if variants else 0)
    widths = [1.0] * len(dps) + ([2.2] if variants else [])
    fig, axes = new_figure(1, ncol, figsize=(2.6 * len(dps) + (5.0 if variants else 0), 4.4),
                           squeeze=False, gridspec_kw={"width_ratios": widths})
    axes = axes[0]
    cmap = mpl.colormaps["viridis"]
    fr = ds["clumped_fraction"].values.astype(float)
    norm = mpl.colors.Normalize(0.0, max(0.05, float(np.nanmax(fr)) if np.isfinite(fr).any()
                                         else 0.05))
    c0s, mus = np.unique(ds["c0"].values), np.unique(ds["mu_reg"].values)
    for ax, dp in zip(axes[:len(dps)], dps, strict=True):
        for i in range(n):
            if np.isclose(ds["dp"].values[i], dp) and _is_default(ds, i):
                _mark(ax, float(ds["c0"].values[i]), float(ds["mu_reg"].values[i]), ds, i,
                      cmap, norm)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlim(c0s.min() / 2, c0s.max() * 2)
        ax.set_ylim(mus.min() / 3, mus.max() * 3)
        ax.set_title(f"dp = {1000 * dp:g} mm")
        ax.set_xlabel("c0 [m/s]")
    axes[0].set_ylabel("mu_reg [Pa s]")
    if variants:
        ax = axes[-1]
        for k, i in enumerate(variants):
            y = float(ds["min_pair_dp"].values[i])
            _mark(ax, k, y if np.isfinite(y) else 1.0, ds, i, cmap, norm)
        ax.set_xticks(range(len(variants)))
        ax.set_xticklabels([f"{label(ds, i)}\nmu {float(ds['mu_reg'].values[i]):g}"
                            for i in variants], rotation=60, ha="right", fontsize=6.5)
        ax.axhline(TENSILE_DP, color="#fd8d3c", ls="--", lw=0.8)
        ax.set_yscale("log")
        ys = ds["min_pair_dp"].values[variants].astype(float)
        lo = float(np.nanmin(ys)) if np.isfinite(ys).any() else 0.1
        ax.set_ylim(lo / 2, 1.5)
        ax.set_xlim(-0.6, len(variants) - 0.4)
        ax.set_ylabel("minimum pair distance [dp]")
        ax.set_title("other numerics")
    sm = mpl.cm.ScalarMappable(norm=norm, cmap=cmap)
    fig.subplots_adjust(bottom=0.36 if variants else 0.2, top=0.82, wspace=0.35, left=0.06,
                        right=0.9)
    cax = fig.add_axes((0.92, 0.36 if variants else 0.2, 0.012, 0.46))
    fig.colorbar(sm, cax=cax, label="clumped fraction\n(neighbour < 0.5 dp)")
    h = [axes[0].scatter([], [], marker="o", color="0.6", s=40, label="implicit"),
         axes[0].scatter([], [], marker="s", color="0.6", s=40, label="explicit"),
         axes[0].scatter([], [], marker="^", color="0.6", s=40, label="dual time stepping"),
         axes[0].scatter([], [], marker="x", color="#d7191c", s=50, label="stopped by a guard"),
         axes[0].scatter([], [], marker="o", facecolors="none", edgecolors="#fd8d3c", s=90,
                         label=f"tensile: min pair < {TENSILE_DP:g} dp")]
    fig.legend(handles=h, loc="lower left", ncol=4, fontsize=7, bbox_to_anchor=(0.0, 0.0))
    return finish(fig, "Stability map: guard stops and tensile instability", _attrs(ds))


FIGURES = {"sensitivity_cost_error": cost_error, "sensitivity_stability_map": stability_map}


def draw(name: str, nc_path, out_path) -> None:
    import matplotlib.pyplot as plt

    with xr.open_dataset(nc_path) as ds:
        fig = FIGURES[name](ds.load())
    Path(out_path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(out_path)
    plt.close(fig)
