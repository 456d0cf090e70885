"""How a control surge's particles pack: the first row over the floor, and the body's
thickness against its volume.

A research measurement (issue 17: README *Convergence*, "How the surge packs", and
*Tensile clumping*, At the study's kernel size), not part of the package. It reads a
control run's ``frames.nc`` (the control's floor is the plane z = 0 of the slope frame)
and, every ``--every`` seconds of segment time:

* **the first row**: the fluid particles with z < dp past ``--x-min`` (the channel, not
  the draining reservoir). The walls' hold (`numerics.wall_hold`) acts on those closer
  than dp/2, the first row's lattice height, where the wall mirror floors their
  distance. Over the frames from 1 s on it prints the row's mean height, the share of it
  below dp/2, its mean sink ``(dp/2 - z)+`` in dp and in micrometres, the lowest
  particle, the row's mean pressure and its particle count.
* **the packing**: in bins ``--bin`` wide (at least 5 dp) between ``--x-min`` and
  ``--x-max`` (the body upstream of the bed) that hold at least 20 particles and reach
  15 mm, the bin's thickness from its centroid, ``2 mean(z)`` (a layer of uniform number
  density on z = 0 has ``mean z = H/2``; a lattice gives H exactly), over its volume per
  length ``sum(m / rho) / bin``, weighted by the volume. 1 is a surge whose particles fill
  the space their carried densities say; below 1 they pack closer than that, and the
  surge is thinner than its volume by that fraction. Also the bins' mean carried density
  over rho0.

Usage (from the repository root; seconds per file)::

    python benchmarks/surge_packing.py results/{xcoarse,coarse,medium,fine}/runs/control/frames.nc
"""
from __future__ import annotations

import argparse
import json

import numpy as np
import xarray as xr


def _packing(x: np.ndarray, z: np.ndarray, vol: np.ndarray, rho_rel: np.ndarray, dp: float,
             x_min: float, x_max: float, width: float) -> tuple[float, float, float]:
    """(2 mean z / volume per length, mean thickness [m], mean rho/rho0) over the bins."""
    w = max(width, 5.0 * dp)
    ratio, weight, rho = [], [], []
    for x0 in np.arange(x_min, x_max - 0.5 * w, w):
        s = (x >= x0) & (x < x0 + w)
        if s.sum() < 20 or z[s].max() < 0.015:
            continue
        per_length = vol[s].sum() / w
        ratio.append(2.0 * z[s].mean() / per_length)
        weight.append(per_length)
        rho.append(rho_rel[s].mean())
    if not ratio:
        return np.nan, np.nan, np.nan
    return (float(np.average(ratio, weights=weight)), float(np.mean(weight)),
            float(np.average(rho, weights=weight)))


def surge_packing(path: str, every: float = 1.0, x_min: float = -0.9, x_max: float = -0.1,
                  width: float = 0.02) -> dict:
    """The first row's and the packing's measures over a run's frames (module docstring)."""
    with xr.open_dataset(path) as ds:
        cfg = json.loads(ds.attrs["run_config"])
        num = cfg["numerics"]
        dp = num["dp"]
        rho0 = {i: ph["rho0"] for i, ph in enumerate(cfg["phases"])}
        mass = ds["mass"].values
        rho0_p = np.vectorize(rho0.get)(ds["phase"].values)
        t = ds["t_segment"].values
        stride = max(1, int(round(every / float(t[1] - t[0]))))
        frames = []
        for k in range(0, ds.sizes["time"], stride):
            x, z = ds.x[k].values, ds.z[k].values
            p, rho = ds.p[k].values, ds.rho[k].values
            row = (z < dp) & (x > x_min)
            zr = z[row] / dp
            pack, thick, rho_rel = _packing(x, z, mass / rho, rho / rho0_p, dp, x_min, x_max,
                                            width)
            frames.append({"t": float(t[k]), "mean_z": zr.mean(), "below": (zr < 0.5).mean(),
                           "sink": np.clip(0.5 - zr, 0.0, None).mean(), "lowest": zr.min(),
                           "p": float(p[row].mean()), "n": int(row.sum()), "packing": pack,
                           "thickness": thick, "rho": rho_rel})
    # the segment starts from the dam break's state, not this run's: the row from 1 s on
    later = [f for f in frames if f["t"] > 0.5 * every] or frames
    out = {k: float(np.mean([f[k] for f in later])) for k in ("mean_z", "below", "sink", "p", "n")}
    out.update(lowest=min(f["lowest"] for f in later), dp=dp,
               wall_hold=num.get("wall_hold", 0.0), frames=frames)
    return out


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("frames", nargs="+", help="control runs' frames.nc")
    p.add_argument("--every", type=float, default=1.0, help="[s] of segment time")
    p.add_argument("--x-min", type=float, default=-0.9, help="[m] slope-frame x")
    p.add_argument("--x-max", type=float, default=-0.1, help="[m] slope-frame x")
    p.add_argument("--bin", type=float, default=0.02, help="[m], at least 5 dp")
    a = p.parse_args()
    for path in a.frames:
        r = surge_packing(path, a.every, a.x_min, a.x_max, a.bin)
        print(f"{path}: dp {r['dp'] * 1e3:g} mm, wall_hold {r['wall_hold']:g}")
        print(f"  first row: mean z {r['mean_z']:.3f} dp, below dp/2 {r['below']:.3f}, sink "
              f"{r['sink']:.4f} dp ({r['sink'] * r['dp'] * 1e6:.0f} um), lowest "
              f"{r['lowest']:.3f} dp, p {r['p']:.0f} Pa, {r['n']:.0f} particles")
        print("  packing 2 mean z / volume (thickness, rho/rho0): " + "  ".join(
            f"{f['t']:.0f} s {f['packing']:.4f} ({f['thickness'] * 1e3:.1f} mm, {f['rho']:.4f})"
            for f in r["frames"]))


if __name__ == "__main__":
    main()
