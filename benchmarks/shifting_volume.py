"""What shifting does to the volume of a flowing layer, with and without the density
following the shift (`numerics.shifting.consistent`).

A research measurement (issue 17 item 1, README *Tensile clumping*), not part of the
package. Two scenes:

* ``film``: the steady Herschel-Bulkley film of the validation tests (24 deg, 40 mm,
  `tests/test_validation_layer.py`), its thickness ``2 mean(z)`` [dp], the top row's
  height [dp], the surface speed, the bulk's mean kernel sum and the volume ``sum m/rho``
  (over the period, [dp]) every 0.6 s, per shifting setting; a steady film keeps all
  (shifting off does);
* ``flow``: the sensitivity campaign's scene (`config/sensitivity/base.yaml`: the dam
  break over a slope, mu_reg 1e4 Pa s, c0 10 m/s) to 0.8 s, per dp and setting: the
  share of the material still behind the gate, the front (the furthest particle), the
  steps and sub-steps, and the closest pair at 0.8 s;
* ``dambreak``: the workflow's dam-break file at a preset from a given gate, to the
  front's arrival at -0.083 m: the sub-steps (and how many the density-rate bound set),
  the arrival, the front every 0.5 s, the wall time and the closest pair at the end;
* ``state``: finished dam breaks (their ``frames.nc``): the surge's mean velocity at
  every frame and, at the event, the thickness of its body and of its head (the
  ``dambreak`` scene prints the same for its runs);
* ``body``: a finished segment's surge body (run folders: ``frames.nc``, ``run.json``)
  against the exact steady capped HB film of the body's thickness (`sph.exact`): the
  ratio of their speeds, and how much deeper a steady film moving at the body's speed
  would be, at segment-clock times (README 'Convergence');
* ``segment``: a preset's control segment (after its workflow run:
  ``results/<preset>/runs/control``), restarted from the same dam-break state with each
  setting in the segment only, reduced as the workflow does (`analysis.diagnostics`):
  the incoming surge's depth h_s, its speed U_s, the interface stress and the reach.

Usage (from the repository root; one thread, so never two at once)::

    python benchmarks/shifting_volume.py film --layers 20 --t-end 6 \
        --settings off lind delta-plus
    python benchmarks/shifting_volume.py flow --dp 0.008 0.004 0.002 \
        --time-stepping dual --settings delta-plus delta-plus+consistent
    python benchmarks/shifting_volume.py segment --preset coarse \
        --settings lind off delta-plus delta-plus+consistent
    python benchmarks/shifting_volume.py body results/medium/runs/control
    python benchmarks/shifting_volume.py dambreak --preset coarse --x-gate -1.116 \
        --settings lind delta-plus+consistent delta-plus+consistent-spread
    python benchmarks/shifting_volume.py dambreak --preset coarse --x-gate -1.116 \
        --settings delta-plus+consistent-spread --set numerics.h_over_dp=2.8 \
        --output-interval 0.25 --keep /tmp/dambreaks

(``--set KEY=VALUE`` overrides a run-file key for every setting; README *Convergence*,
What the deceleration depends on, and *Tensile clumping*, At the study's kernel size,
2026-12-24.)

A setting is ``off``, ``lind`` or ``delta-plus``, with ``+consistent`` for the density
following the shift, ``+consistent-spread`` for that change spread over the kernel
(``numerics.shifting.spread``). On the ``coarse`` dam break from -1.116 m (2026-12-18,
README 'Tensile clumping', The density-rate cost) ``delta-plus+consistent`` takes
50 218 sub-steps and ``delta-plus+consistent-spread`` 21 599, their fronts 0.8 mm apart
at 2 s. Measured 2026-12-18 (README *Tensile clumping*): the film thickens
+0.79 dp in 6 s under ``lind`` and +0.96 dp under ``delta-plus`` (top row +0.59 and +0.72
dp, surface speed +23 and +28 %), within 0.02 dp to 5.4 s with shifting off and within
0.03 dp over 6 s under ``delta-plus+consistent``; between 1.2 and 2.4 s the top row
rises under ``lind`` 0.17 mm at 20 layers and 0.56 mm at 40, under ``delta-plus`` 0.40 and
0.54 mm, under ``delta-plus+consistent`` -0.022 mm at 40. On the flow (dual),
``delta-plus+consistent`` leaves 26.4, 26.3 and 31.3 % of the material behind the gate
at dp 8, 4 and 2 mm against ``delta-plus``'s 22.6, 23.9 and 24.6 % (CFL 0.2). On the
control segment (2 threads) shifting off gives U_s 11.7, 12.4 and 13.8 mm/s at
``xcoarse``, ``coarse`` and ``medium`` against ``lind``'s 16.0, 19.1 and 19.9 mm/s
(README *The flume*, *Convergence*).
"""
from __future__ import annotations

import argparse
import copy
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np
import xarray as xr
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

from analysis.sensitivity import pair_measures  # noqa: E402
from sph.config import validate  # noqa: E402
from sph.simulation import run_simulation  # noqa: E402


def _setting(name: str) -> dict:
    """``numerics.shifting`` of a setting name: ``off``, ``lind`` or ``delta-plus``, with
    ``+consistent`` for the density following the shift (its raw per-particle form) or
    ``+consistent-spread`` for that change spread over the kernel (``spread: true``)."""
    scheme, _, extra = name.partition("+")
    if scheme not in ("off", "lind", "delta-plus") or extra not in ("", "consistent",
                                                                      "consistent-spread"):
        raise SystemExit(f"unknown setting {name!r}: off, lind or delta-plus, "
                         "optionally +consistent or +consistent-spread")
    return {"enabled": scheme != "off", "scheme": scheme if scheme != "off" else "lind",
            "consistent": extra != "", "spread": extra == "consistent-spread"}


def _bulk_kernel_sum(st, dp: float, layers: int, lx: float) -> float:
    """Mean kernel sum ``sum_j V_j W_ij`` (the particle itself included) over the film's
    particles 4 dp or more from the wall and the surface: 1.011 on the initial lattice
    (h = 1.3 dp); below it the particles are spread wider than their volumes ``m/rho``."""
    from scipy.spatial import cKDTree

    from sph.kernels import wendland_w

    fl = st.pa.kind == 0
    x, z = st.pa.x[fl], st.pa.z[fl]
    vol = st.pa.mass[fl] / st.pa.rho[fl]
    xs = np.concatenate([x - lx, x, x + lx])             # periodic along the slope
    zs, vs = np.tile(z, 3), np.tile(vol, 3)
    bulk = (z > 4 * dp) & (z < (layers - 4) * dp)
    tree = cKDTree(np.column_stack([xs, zs]))
    h = st.h
    sums = []
    for i in np.flatnonzero(bulk):
        j = tree.query_ball_point((x[i], z[i]), 2 * h)
        sums.append(sum(vs[k] * wendland_w(float(np.hypot(xs[k] - x[i], zs[k] - z[i])), h)
                        for k in j))
    return float(np.mean(sums))


def film(layers: int, t_end: float, settings: list[str], scheme: str) -> None:
    import tests.test_validation_layer as tv

    for name in settings:
        sh = _setting(name)
        st, dp = tv.make_layer(tv.F_DEPTH, layers, tv.F_SLOPE, tv.F_MU_REG, tv.F_C0,
                               shifting=sh["enabled"], consistent=sh["consistent"],
                               time_stepping=scheme, shifting_scheme=sh["scheme"],
                               spread=sh["spread"])
        t0 = time.perf_counter()
        rows = []
        for t in np.arange(0.6, t_end + 1e-9, 0.6):
            tv.run_to(st, t)
            fl = st.pa.kind == 0
            lx = tv.LENGTH_DP * dp
            rows.append((t, tv.layer_thickness(st) / dp, tv.surface_height(st, dp) / dp,
                         tv.surface_speed(st), _bulk_kernel_sum(st, dp, layers, lx),
                         float(np.sum(st.pa.mass[fl] / st.pa.rho[fl])) / (lx * dp)))
        print(f"film, {layers} layers, {name}, {scheme}: {st.steps} steps, "
              f"{time.perf_counter() - t0:.0f} s")
        for t, d, z, u, c, v in rows:
            print(f"  t = {t:4.1f} s  thickness {d:9.4f} dp  top row {z:9.4f} dp  "
                  f"speed {u:.5f} m/s  bulk kernel sum {c:.4f}  sum m/rho {v:.4f} dp")


def flow(dps: list[float], settings: list[str], scheme: str) -> None:
    base = yaml.safe_load((REPO / "config/sensitivity/base.yaml").read_text())
    for dp in dps:
        for name in settings:
            cfg = copy.deepcopy(base)
            cfg["numerics"].update(c0=10.0, dp=dp, h_over_dp=1.3, cfl=0.2,
                                   viscosity="implicit", density_diffusion=0.1,
                                   time_stepping=scheme)
            cfg["numerics"]["shifting"] = _setting(name)
            cfg["phases"][0]["mu_reg"] = 1e4
            cfg["time"].update(t_end=0.8, output_interval=0.1)
            with tempfile.TemporaryDirectory() as tmp:
                rec = run_simulation(validate(cfg), Path(tmp) / "run", progress="none",
                                     threads=1)
                with xr.open_dataset(Path(tmp) / "run" / "frames.nc") as fr:
                    x, z = fr.x.values[-1], fr.z.values[-1]
            ok = np.isfinite(x)
            closest, _ = pair_measures(x, z, dp)
            sub = sum(rec["dt_active_limit_counts"].values())
            print(f"flow, dp {1e3 * dp:g} mm, {name}, {scheme}: {rec['status']}, "
                  f"{100 * np.mean(x[ok] < cfg['scene']['x_gate']):.1f} % behind the gate, "
                  f"front {x[ok].max():.3f} m, {rec['steps']} steps ({sub} sub-steps), "
                  f"closest pair at 0.8 s {closest:.3f} dp")


def segment(preset: str, settings: list[str], threads: int) -> None:
    import json

    from analysis.diagnostics import DiagnosticOptions, write_diagnostics

    control = REPO / "results" / preset / "runs" / "control"
    if not (control / "run.json").exists():
        raise SystemExit(f"{control}/run.json: run the workflow's {preset} control first")
    raw = yaml.safe_load((control / "run.yaml").read_text())
    state = json.loads((control / "run.json").read_text())["restart_from"]
    for name in settings:
        cfg = copy.deepcopy(raw)
        cfg["name"] = f"{raw['name']}-{name}"
        cfg["numerics"]["shifting"] = _setting(name)
        with tempfile.TemporaryDirectory() as tmp:
            out = Path(tmp) / "run"
            t0 = time.perf_counter()
            rec = run_simulation(validate(cfg), out, progress="none", threads=threads,
                                 restart_from=state)
            ds = write_diagnostics(out / "frames.nc", out / "diagnostics.nc",
                                   DiagnosticOptions())
            print(f"segment, {preset} control, {name}: {rec['status']}, "
                  f"h_s {1e3 * float(ds.h_s):.2f} mm, U_s {1e3 * float(ds.U_s):.2f} mm/s, "
                  f"|tau|_i {float(ds.tau_interface):.1f} Pa, reach {float(ds.reach):.4f} m,"
                  f" {rec['steps']} steps, {time.perf_counter() - t0:.0f} s")


def _surge_state(frames: xr.Dataset, dp: float) -> str:
    """The dam-break surge at the last frame and its history: the surge's mass-weighted
    mean velocity along x at every frame [mm/s], and at the last frame the fluid's
    thickness ``max z - min z + dp`` [mm] averaged over 5 cm bins of the body
    (-0.60 <= x < -0.25 m) and in the head's bin -0.15 <= x < -0.10 m."""
    m = frames.mass.values
    mean_u = [(float(t), 1e3 * float((m * frames.u.values[k]).sum() / m.sum()))
              for k, t in enumerate(frames.time.values)]
    x, z = frames.x.values[-1], frames.z.values[-1]

    def thickness(lo: float, hi: float) -> float:
        edges = np.arange(lo, hi - 1e-9, 0.05)
        th = [1e3 * (z[s].max() - z[s].min() + dp)
              for e in edges if (s := (x >= e) & (x < e + 0.05)).any()]
        return float(np.mean(th)) if th else float("nan")

    return (f"  body {thickness(-0.60, -0.25):.1f} mm, head [-0.15, -0.10) "
            f"{thickness(-0.15, -0.10):.1f} mm thick; mean u "
            + ", ".join(f"{t:.2f} s {u:.1f}" for t, u in mean_u[1:]) + " mm/s")


def state(frames_files: list[str]) -> None:
    """`_surge_state` of finished dam breaks (their ``frames.nc``)."""
    import json

    for f in frames_files:
        with xr.open_dataset(f) as fr:
            cfg = json.loads(fr.attrs["run_config"])
            print(f"{f}: dp {cfg['numerics']['dp']}, shifting "
                  f"{cfg['numerics']['shifting']['scheme']}, last frame {float(fr.time[-1]):.3f} s")
            print(_surge_state(fr, cfg["numerics"]["dp"]))


def _set_key(cfg: dict, assignment: str) -> str:
    """Apply one ``--set`` assignment ``a.b.0.c=VALUE`` (VALUE read as YAML, a number
    index into a list) to a run config in place; return it for the run's label."""
    key, sep, value = assignment.partition("=")
    if not sep:
        raise SystemExit(f"--set {assignment!r}: write KEY=VALUE, e.g. numerics.h_over_dp=2.6")
    node, parts = cfg, key.split(".")
    for part in parts[:-1]:
        node = node[int(part)] if isinstance(node, list) else node.setdefault(part, {})
    node[parts[-1]] = yaml.safe_load(value)
    return assignment


def dambreak(preset: str, x_gate: float, settings: list[str], threads: int,
             cfl: float | None, assignments: list[str] | None = None,
             output_interval: float = 0.5, keep: Path | None = None) -> None:
    from sph.config import _read_yaml, merge

    path = REPO / "config" / "flume" / "dambreak.yaml"
    base = merge(_read_yaml(REPO / "config" / "presets" / f"{preset}.yaml", preset),
                 _read_yaml(path, str(path)))
    base.pop("preset")
    for name in settings:
        cfg = copy.deepcopy(base)
        cfg["scene"]["x_gate"] = x_gate
        cfg["numerics"]["shifting"] = _setting(name)
        if cfl is not None:
            cfg["numerics"]["cfl"] = cfl
        label = name + "".join(f" {_set_key(cfg, a)}" for a in assignments or [])
        cfg["time"]["output_interval"] = output_interval
        with tempfile.TemporaryDirectory() as tmp:
            out = (keep / f"{preset}_{label}".replace(" ", "_").replace("=", "-") if keep
                   else Path(tmp) / "run")
            rec = run_simulation(validate(cfg), out, progress="none", threads=threads)
            with xr.open_dataset(out / "frames.nc") as fr:
                fronts = [(float(t), float(np.nanmax(fr.x.values[k])))
                          for k, t in enumerate(fr.time.values)]
                x, z = fr.x.values[-1], fr.z.values[-1]
                surge = _surge_state(fr, cfg["numerics"]["dp"])
        closest, clumped = pair_measures(x, z, cfg["numerics"]["dp"])
        lim = rec["dt_active_limit_counts"]
        print(f"dam break, {preset}, x_gate {x_gate} m, {label}: {rec['status']}, front at "
              f"-0.083 m at {rec.get('event_time', float('nan')):.3f} s, "
              f"{sum(lim.values())} sub-steps ({lim['density']} density-rate bound), "
              f"{rec['wall_seconds']:.0f} s; closest pair {closest:.3f} dp, "
              f"{100 * clumped:.2f} % clumped")
        print("  front " + ", ".join(f"{t:.2f} s {xf:.4f} m" for t, xf in fronts[1:]))
        print(surge)


def body(runs: list[str], times: list[float]) -> None:
    """The surge body's speed against the exact steady capped HB film of its thickness."""
    import json

    from scipy.optimize import brentq

    from analysis.diagnostics import DiagnosticOptions, write_diagnostics
    from sph.exact import capped_film_profile

    for run in runs:
        out = Path(run)
        diag = out / "diagnostics.nc"
        ds = (xr.open_dataset(diag) if diag.exists() else
              write_diagnostics(out / "frames.nc", diag, DiagnosticOptions()))
        cfg = json.loads((out / "run.json").read_text())["config"]    # resolved
        ph = cfg["phases"][0]                                            # the surge
        law = (float(ph["tau_y"]), float(ph["k"]), float(ph["n"]), float(ph["mu_reg"]),
               float(ph["rho0"]))
        slope = float(cfg["gravity"]["slope_deg"])

        def film_mean(h, law=law, slope=slope):
            z = np.linspace(0.0, h, 4001)
            return float(np.trapezoid(capped_film_profile(z, h, slope, *law), z)) / h

        u, h = ds.surge_velocity, ds.surge_depth
        t = u["time"].values - float(u["time"].values[0])
        cells = []
        for tt in times:
            k = int(np.argmin(abs(t - tt)))
            uk, hk = float(u.values[k]), float(h.values[k])
            if not (np.isfinite(uk) and np.isfinite(hk)):
                cells.append(f"t = {tt:g} s: -")
                continue
            h_eq = brentq(lambda x, uk=uk: film_mean(x) - uk, 1.0001 * law[0] / (
                law[4] * 9.81 * np.sin(np.radians(slope))), 0.5)
            cells.append(f"t = {tt:g} s: {uk / film_mean(hk):.2f} x ({1e3 * uk:.1f} against "
                         f"{1e3 * film_mean(hk):.1f} mm/s), film of that speed "
                         f"{1e3 * (h_eq - hk):+.2f} mm deeper")
        print(f"{run}: " + "; ".join(cells))


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = p.add_subparsers(dest="scene", required=True)
    f = sub.add_parser("film", help="the HB film's surface height and speed over time")
    f.add_argument("--layers", type=int, default=20)
    f.add_argument("--t-end", type=float, default=6.0)
    g = sub.add_parser("flow", help="the sensitivity scene at 0.8 s per dp")
    g.add_argument("--dp", type=float, nargs="+", default=[0.008, 0.004])
    c = sub.add_parser("segment", help="a preset's control segment per setting")
    c.add_argument("--preset", default="coarse")
    c.add_argument("--threads", type=int, default=2)
    d = sub.add_parser("dambreak", help="the workflow's dam break at a preset, to the "
                                        "arrival, per setting")
    d.add_argument("--preset", default="xcoarse")
    d.add_argument("--x-gate", type=float, required=True)
    d.add_argument("--threads", type=int, default=2)
    d.add_argument("--cfl", type=float, default=None, help="default: the preset's")
    d.add_argument("--set", dest="assignments", action="append", default=[],
                   metavar="KEY=VALUE", help="override a run-file key for every setting, "
                   "e.g. numerics.h_over_dp=2.6 or phases.0.mu_reg=1e5 (repeatable)")
    d.add_argument("--output-interval", type=float, default=0.5, help="frames every [s]")
    d.add_argument("--keep", type=Path, default=None,
                   help="keep each run's folder under this directory (default: discarded)")
    e = sub.add_parser("state", help="finished dam breaks' surge at the event (their "
                                     "frames.nc): thickness of body and head, mean velocity")
    e.add_argument("frames", nargs="+", help="dam-break frames.nc files")
    for q in (f, g, c, d):
        q.add_argument("--settings", nargs="+", default=["off", "lind", "delta-plus"])
    b = sub.add_parser("body", help="a segment's surge body against the steady film of its "
                                    "thickness (from a run folder)")
    b.add_argument("runs", nargs="+", help="run folders with frames.nc and run.json")
    b.add_argument("--times", type=float, nargs="+", default=[6.0, 8.0, 9.0, 10.0],
                   help="segment-clock times [s]")
    for q in (f, g):
        q.add_argument("--time-stepping", default="acoustic", choices=["acoustic", "dual"])
    a = p.parse_args()
    numba.set_num_threads(1)
    if a.scene == "film":
        film(a.layers, a.t_end, a.settings, a.time_stepping)
    elif a.scene == "flow":
        flow(a.dp, a.settings, a.time_stepping)
    elif a.scene == "dambreak":
        dambreak(a.preset, a.x_gate, a.settings, a.threads, a.cfl, a.assignments,
                 a.output_interval, a.keep)
    elif a.scene == "state":
        state(a.frames)
    elif a.scene == "body":
        body(a.runs, a.times)
    else:
        segment(a.preset, a.settings, a.threads)


if __name__ == "__main__":
    main()
