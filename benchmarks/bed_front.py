"""Where a bed run's reach fails to converge: its bed front over time on a ladder of runs.

A research measurement (issue 17: README *Convergence*, "The thin bed's run-out"), not
part of the package. It reads one bed run's ``frames.nc`` per level (coarse to fine, dp
halving) and prints, per level, with the observed order and the Richardson estimate of
`analysis.convergence.richardson` over the finest three:

* the bed front (`analysis.diagnostics.fronts`: the largest x of a bed particle whose
  centre is above z = 0) at whole segment seconds, and when it first passes fixed marks;
* its speed, a least-squares line through the frames over 8-10 s, and the advance from
  6 s to 10 s;
* the surge front, and the bulge's crest (the highest bed particle's top ahead of the
  surge front) at the same times;
* the bed's proximity to yielding ``|tau| / tau_y`` near the surge's front (bed particles
  from 20 mm behind it to 30 mm ahead of it): its largest value and 90th percentile at the
  early times, when the bulge forms;
* the mobile bed (``|U| >= 1 mm/s``): its volume per width, its mass-weighted mean
  ``U_x`` and its deepest particle at 10 s.

Usage (from the repository root; seconds per level, a minute at ``fine``)::

    python benchmarks/bed_front.py results/{xcoarse,coarse,medium,fine}/runs/hb12_tau058
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

from analysis.diagnostics import fronts
from analysis.frames import BED, open_frames, particle_mass, run_meta

sys.path.insert(0, str(Path(__file__).resolve().parent))
from body_convergence import ladder_line  # noqa: E402

TIMES = (4.0, 5.0, 6.0, 8.0, 10.0)
EARLY = (3.0, 4.0, 5.0)
NEAR_FRONT = (-0.02, 0.03)  # m about the surge front: where the surge's nose loads the bed
MARKS = (0.05, 0.10, 0.15)
MOBILE_SPEED = 1e-3  # m/s, the moving volume's threshold (science.md section 4)


def level(run_dir: Path) -> dict:
    """The measures of one bed run (module docstring), as a dict of named numbers."""
    f = open_frames(run_dir / "frames.nc")
    meta = run_meta(f)
    dp = meta.dp
    mass = particle_mass(f, meta)
    phase = f["phase"].values
    t = f["t_segment"].values.astype(float)
    X, Z = f["x"].values.astype(float), f["z"].values.astype(float)
    xs, xb = np.full(t.size, np.nan), np.full(t.size, np.nan)
    for k in range(t.size):
        xs[k], xb[k], _ = fronts(X[k], Z[k], phase)
    out = {"dp": dp}
    for when in TIMES:
        k = int(np.argmin(np.abs(t - when)))
        out[f"bed front at {when:g} s [mm]"] = 1e3 * xb[k]
    for when in TIMES:
        k = int(np.argmin(np.abs(t - when)))
        out[f"surge front at {when:g} s [mm]"] = 1e3 * xs[k]
    for mark in MARKS:
        past = np.flatnonzero(np.nan_to_num(xb, nan=-np.inf) >= mark)
        out[f"bed front passes {mark * 1e3:g} mm at [s]"] = (
            float(t[past[0]]) if past.size else np.nan)
    w = (t >= 8.0 - 1e-9) & (t <= 10.0 + 1e-9) & np.isfinite(xb)
    out["bed front's speed over 8-10 s [mm/s]"] = 1e3 * np.polyfit(t[w], xb[w], 1)[0]
    k6, k10 = (int(np.argmin(np.abs(t - when))) for when in (6.0, 10.0))
    out["bed front's advance from 6 s to 10 s [mm]"] = 1e3 * (xb[k10] - xb[k6])
    for when in TIMES:
        k = int(np.argmin(np.abs(t - when)))
        ahead = (phase == BED) & np.isfinite(X[k]) & (X[k] > xs[k])
        out[f"crest ahead of the surge at {when:g} s [mm]"] = (
            1e3 * (Z[k][ahead].max() + dp / 2) if ahead.any() else np.nan)
    for when in EARLY:
        k = int(np.argmin(np.abs(t - when)))
        yr = f["yield_ratio"].values[k].astype(float)
        near = ((phase == BED) & np.isfinite(X[k]) & (X[k] > xs[k] + NEAR_FRONT[0])
                & (X[k] < xs[k] + NEAR_FRONT[1]))
        out[f"bed's |tau|/tau_y near the surge front at {when:g} s, largest"] = (
            float(yr[near].max()) if near.any() else np.nan)
        out[f"bed's |tau|/tau_y near the surge front at {when:g} s, 90th pct"] = (
            float(np.percentile(yr[near], 90)) if near.any() else np.nan)
    k = k10
    u, w_ = f["u"].values[k].astype(float), f["w"].values[k].astype(float)
    mob = (phase == BED) & np.isfinite(X[k]) & (np.hypot(u, w_) >= MOBILE_SPEED)
    out["mobile bed at 10 s, volume per width [mm^2]"] = 1e6 * float(
        (mass[mob] / meta.rho0[BED]).sum())
    out["mobile bed at 10 s, mean U_x [mm/s]"] = 1e3 * float(
        (mass[mob] * u[mob]).sum() / mass[mob].sum()) if mob.any() else np.nan
    out["mobile bed at 10 s, deepest centre [mm]"] = (
        1e3 * float(Z[k][mob].min()) if mob.any() else np.nan)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="one bed run's folders, coarse to fine")
    args = ap.parse_args(argv)
    levels = [level(d) for d in args.runs]
    dp = np.array([lv["dp"] for lv in levels])
    print("dp [mm]: " + " / ".join(f"{d * 1e3:g}" for d in dp))
    for name in levels[0]:
        if name == "dp":
            continue
        vals = np.array([lv[name] for lv in levels], float)
        print(ladder_line(name, vals, dp, width=48))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
