"""How far the surge's free-surface layer is from hydrostatic: its pressure against
``rho0 g cos(theta)`` times each particle's depth, over a control's segment.

A research measurement (issue 17: README *Convergence*, "Antuono's density diffusion"),
not part of the package. In a slowly varying Newtonian layer the pressure is zero at the
free surface and grows hydrostatically with depth. A stretching viscoplastic layer's is
not: its traction-free surface carries its extensional normal stress, ``p = tau_zz``
(``benchmarks/surface_stress.py`` measures that balance). Per frame, in the body
upstream of the bed (``-0.9 < x < -0.1 m`` by default), each surge particle's depth is
measured from the highest particle of its 10 mm column plus ``dp / 2`` (the surface
above the top particle's centre), and the mean of
``p - rho0 g cos(theta) depth`` is taken over the particles less than ``LAYER`` (4 mm)
or ``dp``, whichever is more, below that surface, and over the rest of the body.
Printed at whole segment seconds for each run given.

Usage (from the repository root; seconds per run)::

    python benchmarks/surface_pressure.py results/{xcoarse,coarse,medium,fine}/runs/control
"""
from __future__ import annotations

import argparse
import math
from pathlib import Path

import numpy as np

from analysis.frames import SURGE, open_frames, run_meta

TIMES = (0.0, 1.0, 2.0, 4.0, 6.0, 8.0, 10.0)
BODY = (-0.9, -0.1)  # m along the channel: upstream of the bed, behind the dam-break tail
COLUMN = 0.01  # m, the width of the columns whose highest particle marks the surface
LAYER = 0.004  # m below the surface: the free-surface layer


def depth_below_surface(x: np.ndarray, z: np.ndarray, dp: float) -> np.ndarray:
    """Each particle's depth [m] below the surface of its ``COLUMN``: the highest
    particle's ``z`` there plus ``dp / 2``."""
    col = np.floor(x / COLUMN).astype(int)
    _, inv = np.unique(col, return_inverse=True)
    top = np.full(inv.max() + 1, -np.inf)
    np.maximum.at(top, inv, z)
    return top[inv] + dp / 2 - z


def deviation(x: np.ndarray, z: np.ndarray, p: np.ndarray, dp: float, rho_g_cos: float,
              body: tuple[float, float] = BODY) -> tuple[float, float]:
    """Mean ``p - rho_g_cos * depth`` [Pa] of the surface layer (depth under ``LAYER``
    or ``dp``) and of the rest of the body, the depth below the top particle of each
    ``COLUMN`` plus ``dp / 2``."""
    s = np.isfinite(x) & (x > body[0]) & (x < body[1])
    x, z, p = x[s], z[s], p[s]
    depth = depth_below_surface(x, z, dp)
    dev = p - rho_g_cos * depth
    layer = depth < max(LAYER, dp)
    rest = float(dev[~layer].mean()) if (~layer).any() else np.nan
    return float(dev[layer].mean()), rest


def run(run_dir: Path) -> tuple[float, list[tuple[float, float, float]]]:
    """``dp`` and, at each of TIMES, (time, surface layer's deviation, the rest's)."""
    f = open_frames(run_dir / "frames.nc")
    meta = run_meta(f)
    rho_g_cos = meta.rho0[SURGE] * meta.g * math.cos(meta.slope)
    surge = f["phase"].values == SURGE
    t = f["t_segment"].values.astype(float)
    rows = []
    for when in TIMES:
        k = int(np.argmin(np.abs(t - when)))
        x, z, p = (f[v].values[k].astype(float) for v in ("x", "z", "p"))
        rows.append((float(t[k]), *deviation(x[surge], z[surge], p[surge], meta.dp,
                                             rho_g_cos)))
    return meta.dp, rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="control run folders")
    args = ap.parse_args(argv)
    for d in args.runs:
        dp, rows = run(d)
        print(f"{str(d):40s} dp {dp * 1e3:g} mm: surface layer (rest of the body) p - "
              "hydrostatic [Pa]: " + "  ".join(
                  f"{t:g} s {a:+6.1f} ({b:+5.1f})" for t, a, b in rows))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
