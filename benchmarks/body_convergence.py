"""Why the control's depth and interface stress converge slowly when they average the head:
the body's numbers at fixed times and away from the front, over a ladder of controls.

A research measurement (issue 17: README *Convergence*, "The body, not the head"), not
part of the package. It reads each level's control ``frames.nc`` (coarse to fine, dp
halving) and prints, per level, with the observed order and the Richardson estimate of
`analysis.convergence.richardson` over the finest three:

* the surge's thickness ``max z - min z + dp`` in the body window (the diagnostics' own
  window, widened to two spacings) at fixed segment times, and its mean over time windows;
  the first frame whose front is ``body_lag`` past the window (where the former ``h_s``
  began to average);
* the volume per length ``sum(m / rho) / 25 mm`` of the surge just upstream of the bed,
  a depth that does not count the top particle's position;
* the mean stress norm of the surge's floor layer ``0 <= z < dp`` over the bed zone
  ``0 < x < L_b``, all of it and only the part at least 30, 50, 80 mm behind the front;
* the stress under the surge's nose: the largest stress norm and the 90th percentile of
  the surge's floor layer (``z < max(dp, 4 mm)``) within 20 mm of the front, at 3, 5 and
  8 s;
* where the surge's volume is at 10 s, per 5 cm along the channel.

Usage (from the repository root; a few seconds per level)::

    python benchmarks/body_convergence.py results/{xcoarse,coarse,medium,fine}/runs/control
"""
from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

from analysis.convergence import richardson
from analysis.diagnostics import DiagnosticOptions, widened
from analysis.frames import SURGE, open_frames, particle_mass, run_meta

TIMES = (6.0, 8.0, 10.0)
WINDOWS = ((5.0, 10.0), (6.0, 10.0), (8.0, 10.0))
LAGS = (0.0, 0.03, 0.05, 0.08)
NOSE_TIMES = (3.0, 5.0, 8.0)
NOSE_LENGTH = 0.02  # m behind the front
NOSE_LAYER = 0.004  # m, the floor layer's least height (one coarse spacing)


def level(run_dir: Path) -> dict:
    """The measures of one control (module docstring), as a dict of named numbers."""
    opt = DiagnosticOptions()
    f = open_frames(run_dir / "frames.nc")
    meta = run_meta(f)
    dp = meta.dp
    mass = particle_mass(f, meta)
    surge = f["phase"].values == SURGE
    t = f["t_segment"].values.astype(float)
    X, Z = f["x"].values.astype(float), f["z"].values.astype(float)
    R, S = f["rho"].values.astype(float), f["stress_norm"].values.astype(float)
    bw = widened(opt.body_window, opt.profile_min_width_dp * dp)
    top, vdep, xf = (np.full(t.size, np.nan) for _ in range(3))
    layers = {lag: [] for lag in LAGS}
    for k in range(t.size):
        ok = np.isfinite(X[k]) & surge
        x, z = X[k], Z[k]
        xf[k] = x[ok].max()
        s = ok & (x >= bw[0]) & (x < bw[1])
        if s.any():
            top[k] = z[s].max() - z[s].min() + dp
        s = ok & (x >= -0.025) & (x < 0.0)
        vdep[k] = (mass[s] / R[k][s]).sum() / 0.025
        if opt.interface_times[0] - 1e-9 <= t[k] <= opt.interface_times[1] + 1e-9:
            for lag in LAGS:
                # lag 0: the whole layer, the former |tau|_i's (front particle included)
                end = min(meta.bed_length, xf[k] - lag) if lag > 0 else meta.bed_length
                lay = ok & (z >= 0.0) & (z < dp) & (x > 0.0) & (x < end)
                layers[lag].append(S[k][lay])
    out = {"dp": dp}
    after = np.isfinite(xf) & (xf >= bw[1] + opt.body_lag)
    out["first frame with the front body_lag past the window [s]"] = (
        float(t[after][0]) if after.any() else np.nan)
    out["thickness, every frame after that (the former h_s) [mm]"] = 1e3 * np.nanmean(top[after])
    for when in TIMES:
        out[f"thickness at {when:g} s [mm]"] = 1e3 * top[np.argmin(np.abs(t - when))]
    for a, b in WINDOWS:
        w = (t >= a - 1e-9) & (t <= b + 1e-9) & after
        out[f"thickness, mean over {a:g}-{b:g} s [mm]"] = 1e3 * np.nanmean(top[w])
        out[f"volume per length, mean over {a:g}-{b:g} s [mm]"] = 1e3 * np.nanmean(vdep[w])
    for lag in LAGS:
        samples = np.concatenate(layers[lag]) if layers[lag] else np.empty(0)
        name = ("all of it (the former |tau|_i)" if lag == 0
                else f">= {lag * 1e3:g} mm behind the front")
        out[f"floor-layer stress, {name} [Pa]"] = float(samples.mean()) if samples.size else np.nan
    for when in NOSE_TIMES:
        k = int(np.argmin(np.abs(t - when)))
        nose = (np.isfinite(X[k]) & surge & (X[k] > xf[k] - NOSE_LENGTH)
                & (Z[k] < max(dp, NOSE_LAYER)))
        out[f"stress under the nose at {when:g} s, largest [Pa]"] = float(S[k][nose].max())
        out[f"stress under the nose at {when:g} s, 90th percentile [Pa]"] = float(
            np.percentile(S[k][nose], 90))
    k = int(np.argmin(np.abs(t - 10.0)))
    ok = np.isfinite(X[k]) & surge
    edges = np.arange(-1.20, 0.151, 0.05)
    prof, _ = np.histogram(X[k][ok], bins=edges, weights=(mass / R[k])[ok])
    out["profile"] = (edges[:-1], 1e3 * prof / 0.05)
    return out


def ladder_line(name: str, vals: np.ndarray, dp: np.ndarray, width: int = 58,
                skip_order: bool = False) -> str:
    """One printed row: ``name``, its value at each level, and where the finest three
    converge monotonically the observed order, the Richardson estimate and each level's
    error (`analysis.convergence.richardson`); "no order observed" where they do not."""
    line = f"{name:{width}s} " + " / ".join(f"{v:7.2f}" for v in vals)
    if skip_order or len(vals) < 3 or not np.isfinite(vals[-3:]).all():
        return line
    fr, p = richardson(vals, dp)
    if not np.isfinite(p):
        return line + "   no order observed"
    err = np.abs(vals - fr) / abs(fr) * 100
    return line + f"   p {float(p):5.2f}  f_R {float(fr):7.2f}  errors " + " / ".join(
        f"{e:.1f}" for e in err) + " %"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("runs", nargs="+", type=Path, help="control run folders, coarse to fine")
    args = ap.parse_args(argv)
    levels = [level(d) for d in args.runs]
    dp = np.array([lv["dp"] for lv in levels])
    print("dp [mm]: " + " / ".join(f"{d * 1e3:g}" for d in dp))
    for name in levels[0]:
        if name in ("dp", "profile"):
            continue
        vals = np.array([lv[name] for lv in levels], float)
        print(ladder_line(name, vals, dp, skip_order="first frame" in name))
    print("\nsurge volume per length [mm] at 10 s, per 5 cm from x:")
    for i, x0 in enumerate(levels[0]["profile"][0]):
        print(f"  {x0:+.2f} m  " + " / ".join(f"{lv['profile'][1][i]:6.2f}" for lv in levels))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
