"""The surge's upper layer against the traction-free surface of an incompressible
viscoplastic layer: its pressure, its normal viscous stress and how far its velocity
field is from divergence-free.

A research measurement (issue 17: README *Convergence*, "What the free surface's
pressure is"), not part of the package. At a free surface the traction vanishes, ``-p +
tau_zz = 0`` and ``tau_xz = 0``. A Herschel-Bulkley layer stretched along the slope at
``eps = du/dx`` is, if incompressible (``dw/dz = -eps``), in pure extension at its
surface: ``|gdot| = 2 eps``, ``tau_zz = -|tau|`` with ``|tau| = tau_y + k (2 eps)^n``
(where that exceeds the regularisation's ``mu_reg 2 eps``, the layer yields), so its
surface pressure is ``p_s = -(tau_y + k (2 eps)^n)``: negative, and at least ``tau_y``
in magnitude however slowly the surge spreads. Below, in a slowly varying layer, the
total normal stress ``-p + tau_zz`` is hydrostatic.

Per 4 mm (or ``dp``, whichever is more) depth bin from the surface
(``surface_pressure.depth_below_surface``), in the body upstream of the bed (``-0.9 < x
< -0.1`` m), averaged over the frames in a window: ``du/dx`` (the slope of a
straight-line fit of ``u`` on ``x`` over the body), ``dw/dz`` (the median of ``tau_zz /
(2 mu_eff)``: the solver's ``tau = mu_eff (G + G^T)``, not made trace-free,
``sph/rheology.py``), their sum over ``du/dx`` (0 for a divergence-free field), ``p``
minus hydrostatic, ``tau_zz``, and the normal traction's residual ``-p + tau_zz + rho0 g
cos(theta) depth``. Then the surface pressure the top bin's ``du/dx`` predicts, against
the top bin's ``p`` minus hydrostatic.

Usage (from the repository root; a few seconds per run)::

    python benchmarks/surface_stress.py results/{coarse,medium,fine}/runs/control
    python benchmarks/surface_stress.py --last results/fine/dambreak-*   # the run's end
"""
from __future__ import annotations

import argparse
import math
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from surface_pressure import BODY, depth_below_surface  # noqa: E402

from analysis.frames import SURGE, open_frames, run_meta  # noqa: E402
from sph.rheology import hb_viscosity_np  # noqa: E402

BIN = 0.004  # m: the depth bins' width (dp where that is more)
BINS = 5  # the top 20 mm
WINDOW = (8.0, 10.0)  # segment seconds: the control's body definitions' window
COLUMNS = ("du/dx [1e-3/s]", "dw/dz [1e-3/s]", "div/(du/dx)", "p - hyd [Pa]",
           "tau_zz [Pa]", "-p + tau_zz + hyd [Pa]")


def traction_free_pressure(eps: float, tau_y: float, k: float, n: float,
                           mu_reg: float) -> float:
    """Surface pressure [Pa] of an incompressible regularised Herschel-Bulkley layer
    stretched at ``eps`` [s^-1] with a traction-free surface: ``tau_zz`` of pure
    extension, ``-mu_eff(2 eps) 2 eps``."""
    gdot = 2.0 * abs(eps)
    return -float(hb_viscosity_np(gdot, tau_y, k, n, mu_reg)) * gdot


def layer_profile(x: np.ndarray, z: np.ndarray, u: np.ndarray, p: np.ndarray,
                  tau_zz: np.ndarray, mu: np.ndarray, dp: float, rho_g_cos: float,
                  body: tuple[float, float] = BODY, bins: int = BINS) -> np.ndarray:
    """One frame's ``(bins, 6)`` profile of `COLUMNS` (rates in s^-1, stresses in Pa;
    NaN where a bin holds fewer than two particles)."""
    s = np.isfinite(x) & (x > body[0]) & (x < body[1])
    x, z, u, p, tau_zz, mu = x[s], z[s], u[s], p[s], tau_zz[s], mu[s]
    depth = depth_below_surface(x, z, dp)
    row = np.floor(depth / max(BIN, dp)).astype(int)
    out = np.full((bins, len(COLUMNS)), np.nan)
    for b in range(bins):
        m = row == b
        if np.count_nonzero(m) < 2 or np.ptp(x[m]) == 0.0:
            continue
        ux = np.polyfit(x[m], u[m], 1)[0]
        wz = float(np.median(tau_zz[m] / (2.0 * mu[m])))
        hyd = rho_g_cos * depth[m]
        out[b] = (ux, wz, (ux + wz) / ux, (p[m] - hyd).mean(), tau_zz[m].mean(),
                  (-p[m] + tau_zz[m] + hyd).mean())
    return out


def run(run_dir: Path, window: tuple[float, float] | None = WINDOW,
        every: int = 2) -> tuple[float, np.ndarray, float]:
    """``dp``, the profile averaged over every ``every``-th frame in ``window`` (segment
    seconds; None: the last frame) and the surface pressure the top bin's ``du/dx``
    predicts."""
    f = open_frames(run_dir / "frames.nc")
    meta = run_meta(f)
    rho_g_cos = meta.rho0[SURGE] * meta.g * math.cos(meta.slope)
    ph = meta.config["phases"][SURGE]
    surge = f["phase"].values == SURGE
    t = f["t_segment"].values.astype(float)
    if window is None:
        frames = [len(t) - 1]
    else:
        frames = [k for k in range(len(t))
                  if window[0] - 1e-6 <= t[k] <= window[1] + 1e-6][::every]
        if not frames:
            raise ValueError(f"{run_dir}: no frame in {window[0]}-{window[1]} s")
    profiles = [layer_profile(*(f[v].values[k].astype(float)[surge]
                                for v in ("x", "z", "u", "p", "tau_zz", "mu_eff")),
                              meta.dp, rho_g_cos) for k in frames]
    mean = np.nanmean(profiles, axis=0)
    p_s = traction_free_pressure(mean[0, 0], meta.tau_y[SURGE], float(ph["k"]),
                                 float(ph["n"]), meta.mu_reg[SURGE])
    return meta.dp, mean, p_s


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="run folders (frames.nc)")
    ap.add_argument("--window", nargs=2, type=float, default=WINDOW, metavar=("T0", "T1"),
                    help="segment seconds to average over (default %(default)s)")
    ap.add_argument("--last", action="store_true", help="the last frame only")
    args = ap.parse_args(argv)
    for d in args.runs:
        dp, prof, p_s = run(d, None if args.last else tuple(args.window))
        print(f"{d}  dp {dp * 1e3:g} mm; rows: depth bins of {max(BIN, dp) * 1e3:g} mm from the "
              "surface")
        scale = (1e3, 1e3, 1.0, 1.0, 1.0, 1.0)
        for j, name in enumerate(COLUMNS):
            print(f"  {name:24s}" + " ".join(f"{v * scale[j]:+8.2f}" for v in prof[:, j]))
        print(f"  traction-free incompressible surface at the top bin's du/dx: p_s "
              f"{p_s:+.1f} Pa; measured p - hyd {prof[0, 3]:+.1f}, tau_zz {prof[0, 4]:+.1f} Pa")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
