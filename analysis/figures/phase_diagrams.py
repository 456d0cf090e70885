"""Phase diagrams (science.md section 5): regimes, flow reach, bed-momentum fraction and
moving volume over the planes ``(G_s, Gamma)``, ``(G_d, Gamma)`` and ``(G_s, G_d)``.

Interpolation: scipy's linear ``griddata`` (a Delaunay triangulation of the runs) in the
logarithms of the numbers, which span decades. Linear, not RBF, because it reproduces a
linear field exactly, never overshoots between runs, and is NaN outside the convex hull of
the runs by construction: nothing is extrapolated, and the regions where no run exists
are left blank. The regime map, categorical, takes the nearest run's regime inside the
same hull. Every run is marked; failed runs are red crosses and do not enter the
interpolation; the control (no bed: ``G_s`` undefined, ``Gamma = 0``) is not drawn. A
campaign of several presets (``resolution: auto``) marks each preset's runs with its own
marker shape (circle, square, diamond from coarse to fine), since their numbers carry
different discretisation errors.
"""
from __future__ import annotations

import matplotlib.colors as mcolors
import numpy as np
import xarray as xr
from matplotlib.lines import Line2D
from matplotlib.ticker import FuncFormatter, LogLocator, NullFormatter
from scipy.interpolate import griddata
from scipy.spatial import QhullError

from ..regimes import REGIMES
from . import REGIME_COLOURS, finish, new_figure

PLANES = (("G_s", "Gamma"), ("G_d", "Gamma"), ("G_s", "G_d"))
QUANTITIES = {
    "regime": "regime",
    "reach": "flow reach / control's",
    "bed_momentum": "sum U_b / (sum U_s + sum U_b)",
    "moving_volume": "moving volume at t = 10 s / control's (|U| >= 1 mm/s)",
}
# one marker per preset of a mixed-resolution campaign, coarse to fine
MARKERS = ("o", "s", "D", "^", "v")
LABELS = {"G_s": "G_s (static yield number)", "G_d": "G_d (dynamic yield number)",
          "Gamma": "Gamma = h_b / h_s"}


def interpolate_plane(x, y, v, n: int = 120, log: bool = True, method: str = "linear"):
    """Interpolate scattered ``v(x, y)`` onto an ``n`` x ``n`` grid spanning the points.

    Returns ``(xi, yi, vi)``: grid axes (in the original units) and the values, shape
    ``(n, n)`` indexed ``[y, x]``, NaN outside the convex hull of the points. With ``log``
    the interpolation is linear in ``log10 x`` and ``log10 y``. ``method="nearest"``
    gives the nearest point's value, masked to the same hull.
    """
    x, y, v = (np.asarray(a, float) for a in (x, y, v))
    ok = np.isfinite(x) & np.isfinite(y) & np.isfinite(v) & ((x > 0) & (y > 0) | (not log))
    x, y, v = x[ok], y[ok], v[ok]
    f = np.log10 if log else (lambda a: a)
    px, py = f(x), f(y)
    if x.size < 3:
        raise ValueError("need at least 3 runs to interpolate")
    gx = np.linspace(px.min(), px.max(), n)
    gy = np.linspace(py.min(), py.max(), n)
    GX, GY = np.meshgrid(gx, gy)
    try:
        lin = griddata((px, py), v, (GX, GY), method="linear")
    except QhullError as e:
        raise ValueError("the runs lie on a line in this plane: nothing to interpolate") \
            from e
    vi = lin if method == "linear" else np.where(
        np.isfinite(lin), griddata((px, py), v, (GX, GY), method="nearest"), np.nan)
    back = (lambda a: 10.0 ** a) if log else (lambda a: a)
    return back(gx), back(gy), vi


def _log_axes(ax, x, y, margin: float = 0.08) -> None:
    """Log axes spanning every run (failed ones too) with a margin, plain tick labels."""
    ax.set_xscale("log")
    ax.set_yscale("log")
    for a, setter, axis in ((x, ax.set_xlim, ax.xaxis), (y, ax.set_ylim, ax.yaxis)):
        a = np.log10(a[np.isfinite(a) & (a > 0)])
        if a.size:
            lo, hi = a.min(), a.max()
            pad = margin * max(hi - lo, 0.2)
            setter(10 ** (lo - pad), 10 ** (hi + pad))
        axis.set_major_locator(LogLocator(base=10.0, subs=(1.0, 2.0, 5.0)))
        axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
        axis.set_minor_formatter(NullFormatter())


def _values(ds: xr.Dataset, quantity: str) -> np.ndarray:
    if quantity == "regime":
        return ds["regime"].values.astype(float)
    if quantity == "reach":
        return ds["reach_ratio"].values
    if quantity == "bed_momentum":
        return ds["bed_momentum_fraction_mean"].values
    if quantity == "moving_volume":
        mv = ds["moving_volume_at_reach"].sel(threshold=1e-3, method="nearest")
        # each run over the control of its own preset (campaign.nc control_run)
        ctrl = (ds["control_run"].values if "control_run" in ds
                else np.full(ds.sizes["run"], ds.attrs.get("control", "none")))
        runs = list(ds["run"].values)
        c = np.array([float(mv.sel(run=k)) if k in runs else np.nan for k in ctrl])
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(c > 0, mv.values / c, np.nan)
    raise ValueError(f"phase diagram quantity {quantity!r}: one of {sorted(QUANTITIES)}")


def phase_diagram_figure(ds: xr.Dataset, quantity: str, resolution: str | None = None):
    """One quantity over the three planes, interpolated inside the runs' hull."""
    if quantity not in QUANTITIES:
        raise ValueError(f"phase diagram quantity {quantity!r}: one of {sorted(QUANTITIES)}")
    beds = ds.isel(run=np.flatnonzero(ds["h_b"].values > 0))
    if beds.sizes["run"] == 0:
        raise ValueError("phase diagrams: no bed runs")
    vals = _values(ds, quantity)[ds["h_b"].values > 0]
    done = beds["status"].values == "completed"
    use = done & (beds["regime"].values >= 0 if quantity == "regime" else done)
    res = (beds["resolution"].values.astype(str) if "resolution" in beds
           else np.full(beds.sizes["run"], ""))
    dps = beds["dp"].values if "dp" in beds else np.zeros(beds.sizes["run"])
    presets = sorted(dict.fromkeys(res), key=lambda p: -float(np.max(dps[res == p])))
    if len(presets) > len(MARKERS):
        raise ValueError(f"phase diagrams: at most {len(MARKERS)} presets, got {presets}")
    fig, axes = new_figure(1, 3, figsize=(13.0, 4.0), constrained_layout=True)
    cat = quantity == "regime"
    cmap = (mcolors.ListedColormap([REGIME_COLOURS[r] for r in REGIMES]) if cat
            else "viridis")
    norm = (mcolors.BoundaryNorm(np.arange(-0.5, len(REGIMES)), len(REGIMES)) if cat
            else mcolors.Normalize(*(np.nanpercentile(vals[use], [2, 98])
                                     if np.isfinite(vals[use]).any() else (0, 1))))
    mesh = None
    for ax, (nx, ny) in zip(axes, PLANES, strict=True):
        x, y = beds[nx].values, beds[ny].values
        try:
            xi, yi, vi = interpolate_plane(x[use], y[use], vals[use],
                                           method="nearest" if cat else "linear")
            mesh = ax.pcolormesh(xi, yi, vi, cmap=cmap, norm=norm, shading="auto")
            note = ""
        except ValueError as e:
            note = f" ({e})"
        colours = np.array([REGIME_COLOURS[REGIMES[int(r)]] if r >= 0 else "w"
                            for r in beds["regime"].values], dtype=object)
        for pre, marker in zip(presets, MARKERS, strict=False):
            k = done & (res == pre)
            ax.scatter(x[k], y[k], c=list(colours[k]) if cat else vals[k],
                       cmap=None if cat else cmap, norm=None if cat else norm,
                       marker=marker, edgecolors="k", s=28, zorder=3)
        ax.plot(x[~done], y[~done], "x", color="r", ms=7, mew=1.5, zorder=4)
        _log_axes(ax, x, y)
        ax.set_xlabel(LABELS[nx])
        ax.set_ylabel(LABELS[ny])
        if nx == "G_s":
            ax.axvline(1.0, color="0.3", lw=0.7, ls=":")
        ax.set_title(f"{QUANTITIES[quantity]} over ({nx}, {ny}){note}", fontsize=8)
    handles = [Line2D([], [], marker="x", color="r", ls="", label="failed run")]
    if len(presets) > 1:
        handles += [Line2D([], [], marker=m, color="0.6", mec="k", ls="",
                           label=f"{p} preset") for p, m in zip(presets, MARKERS,
                                                                 strict=False)]
    if cat:
        handles += [Line2D([], [], marker="o", color=REGIME_COLOURS[r], mec="k", ls="",
                           label=r.replace("_", " ")) for r in REGIMES]
    elif mesh is not None:
        fig.colorbar(mesh, ax=axes, shrink=0.85, label=QUANTITIES[quantity])
    fig.legend(handles=handles, loc="outside right upper")
    return finish(fig, f"Phase diagram: {QUANTITIES[quantity]} (blank: no run there)",
                  ds.attrs, resolution)
