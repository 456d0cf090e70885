"""The control surge against the study's timeline under each choice of issue 17 item 4.

A research measurement (README *The flume*, "The control against the study's
timeline"), not part of the package. From a preset's workflow run files (the dam break
``results/<preset>/dambreak-*/run.yaml`` and the control ``results/<preset>/runs/control/
run.yaml``, which carry the preset's numerics written out) it runs, each with the
present code:

* ``base``: the dam break from the preset's gate, then the control's 10 s from its state;
* segment-only changes, restarted from the ``base`` dam-break state: ``wall_beta_max_1``
  (the wall mirror factor capped at 1: the wall particles at the wall's velocity, a
  weaker no-slip), ``c0_20`` (a fixed c0 = 20 m/s instead of ``auto``), ``regenerated_F``
  for F = 1, 1.5, 2 (the study's rebuilt surge: rest density, no stress, F x the mean
  velocity; ``restart.surge: regenerated``);
* ``mu_reg_1e3``: both segments with ``mu_reg`` = 1e3 Pa s instead of the study's 1e4
  (its own dam break from the same gate);
* ``reservoir_L``: the reservoir ``L`` m long at the fixed 0.05 m^2, its gate calibrated by
  ``sph calibrate`` (trial and verification dam breaks), then the control from the
  verification run's state.
* the study's numerics in both segments, each gate calibrated: ``kernel_2.8`` (h/dp 2.8),
  ``lind`` (its shifting, the density not following the shift), ``kernel_2.8_lind``
  (both), ``study_numerics`` (those and c0 25 m/s, symplectic sub-steps at CFL 0.2);
* the walls' hold (``numerics.wall_hold`` 2, the ``paper`` preset's) in both segments,
  each gate calibrated: ``wall_hold_2`` at the preset's kernel, ``kernel_2.8_wall_hold_2``
  at h/dp 2.8; ``wall_hold_2_gate_kept`` from the preset's own gate (its arrival printed);
* segment-only changes to what packs the surge: ``density_diffusion_D`` (delta D = 0,
  0.05, 0.2 instead of 0.1), ``shifting_off`` and ``antuono`` (Antuono's density
  diffusion, ``numerics.density_diffusion_scheme``);
* the step sequence perturbed, nothing else: ``dambreak_output_T`` (the dam break's
  frames every T = 0.1, 0.125, 0.2 s instead of 0.25 s, then the control from it) and
  ``segment_output_T`` (the control's frames every T = 0.025, 0.04 s instead of 0.05 s,
  from the base dam break). Steps are evened to the output times, so these take other
  steps; their spread is the numbers' run-to-run scatter at the preset.

Each control is reduced as the workflow does (``python -m analysis diagnostics``) and
held against the study's timeline (`analysis.timeline`, ``config/observations.tsv``).
It prints one line per variant: the gate, the dam break's arrival at -0.083 m, the
front's speed there, the control's front at t = 2, 4, 8, 10 s on the segment clock, its
travel against the study's at t = 2, 4, 8 s, h_s, U_s, the control's closest pair [dp]
and largest clumped share (nearest neighbour within 0.5 dp) over its frames every 1 s,
its body's packing at 0 and 10 s (``surge_packing.py``: thickness from the centroid over
volume per length), its peak density variation, and the segments' steps and wall
seconds; and writes them to ``OUT/timeline.tsv``.

Dam breaks and calibrations run one after the other on ``--threads`` threads; then the
controls run two at a time on one thread each (the workflow's `downstream` jobs do the
same), so never time anything else beside it. Usage (from the repository root)::

    python benchmarks/control_timeline.py --preset coarse --out /tmp/item4
    python benchmarks/control_timeline.py --preset coarse --out /tmp/item4 \
        --variants base reservoir_0.32

Finished runs in OUT (a ``run.json`` that says ``completed``) are reused, and a killed
run resumes from its last checkpoint (``sph run --resume``), so a killed measurement goes
on where it stopped. To reuse the workflow's own base runs (a ``fine`` dam break and
control cost about an hour each), link them in first::

    mkdir -p OUT/dambreak_base OUT/control_base
    ln -s $PWD/results/fine/dambreak-* OUT/dambreak_base/run
    ln -s $PWD/results/fine/runs/control OUT/control_base/run
    python benchmarks/control_timeline.py --preset fine --out OUT \\
        --variants base wall_hold_2_gate_kept --control-threads 2
"""
from __future__ import annotations

import argparse
import copy
import glob
import json
import subprocess
import sys
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
import yaml

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))
from analysis.sensitivity import pair_measures  # noqa: E402
from analysis.timeline import front_at, read_timeline  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from surge_packing import surge_packing  # noqa: E402

_STUDY_KERNEL = {"h_over_dp": 2.8, "shifting": {"scheme": "lind"}}
_STUDY = {**_STUDY_KERNEL, "c0": 25.0, "cfl": 0.2, "integrator": "symplectic"}
_HOLD = {"wall_hold": 2.0}
# name: (dam break changes or None for the base dam break, calibrate the gate?,
#        segment changes); the changes are merged into the run files' dicts
VARIANTS: dict[str, tuple[dict | None, bool, dict]] = {
    "base": (None, False, {}),
    "wall_beta_max_1": (None, False, {"numerics": {"wall_beta_max": 1.0}}),
    "c0_20": (None, False, {"numerics": {"c0": 20.0}}),
    "regenerated_1": (None, False, {"restart": {"surge": "regenerated", "velocity_factor": 1.0}}),
    "regenerated_1.5": (None, False,
                        {"restart": {"surge": "regenerated", "velocity_factor": 1.5}}),
    "regenerated_2": (None, False, {"restart": {"surge": "regenerated", "velocity_factor": 2.0}}),
    "mu_reg_1e3": ({"phases": {"mu_reg": 1e3}}, False, {"phases": {"mu_reg": 1e3}}),
    "reservoir_0.25": ({"scene": {"reservoir_length": 0.25}}, True,
                       {"scene": {"reservoir_length": 0.25}}),
    "reservoir_0.32": ({"scene": {"reservoir_length": 0.32}}, True,
                       {"scene": {"reservoir_length": 0.32}}),
    "reservoir_0.5": ({"scene": {"reservoir_length": 0.5}}, True,
                      {"scene": {"reservoir_length": 0.5}}),
    # the study's kernel size (h/dp 2.8, about 4.6 x the neighbours), with the preset's
    # shifting and with the study's (lind, the density not following the shift); then
    # the study's numerics too (c0 25 m/s, symplectic sub-steps at CFL 0.2; dual time
    # stepping kept);
    # gates calibrated, since the kernel changes the dam break's front
    "kernel_2.8": ({"numerics": {"h_over_dp": 2.8}}, True, {"numerics": {"h_over_dp": 2.8}}),
    "kernel_2.8_lind": ({"numerics": _STUDY_KERNEL}, True, {"numerics": _STUDY_KERNEL}),
    "lind": ({"numerics": {"shifting": {"scheme": "lind"}}}, True,
             {"numerics": {"shifting": {"scheme": "lind"}}}),
    "study_numerics": ({"numerics": _STUDY}, True, {"numerics": _STUDY}),
    # the walls' hold on the first fluid row (README *Tensile clumping*, At the study's
    # kernel size; on in the paper preset), at the preset's kernel and at the study's;
    # gates calibrated, since the hold speeds the dam break's front
    "wall_hold_2": ({"numerics": _HOLD}, True, {"numerics": _HOLD}),
    "kernel_2.8_wall_hold_2": ({"numerics": {"h_over_dp": 2.8, **_HOLD}}, True,
                               {"numerics": {"h_over_dp": 2.8, **_HOLD}}),
    # the hold from the preset's own gate, not recalibrated: at fine a calibration costs
    # two dam breaks (trial and verification, about 2 h on 2 threads), and the hold's gate
    # shift shrinks with dp (32 / 24 / 10 mm at 8 / 4 / 2 mm); the arrival it gives is
    # printed, to be held against the observation's 2.4 +- 0.1 s
    "wall_hold_2_gate_kept": ({"numerics": _HOLD}, False, {"numerics": _HOLD}),
    # the density diffusion's delta (0.1 in the presets) and the shifting, in the segment
    # only: what packs the surge's particles closer than their volumes (README
    # *Convergence*, "How the surge packs"; the packing columns below)
    "density_diffusion_0": (None, False, {"numerics": {"density_diffusion": 0.0}}),
    "density_diffusion_0.05": (None, False, {"numerics": {"density_diffusion": 0.05}}),
    "density_diffusion_0.2": (None, False, {"numerics": {"density_diffusion": 0.2}}),
    "shifting_off": (None, False, {"numerics": {"shifting": {
        "enabled": False, "consistent": False, "spread": False}}}),
    # Antuono's density diffusion in the segment only (README *Convergence*, "Antuono's
    # density diffusion"): no linear density field diffused
    "antuono": (None, False, {"numerics": {"density_diffusion_scheme": "antuono"}}),
    # the step sequence perturbed, nothing else: the advection steps are evened to the
    # output times (`sph.integrate`), so another output interval takes other steps. In
    # the dam break (its frames are not reduced) this perturbs the surge the control
    # starts from; in the segment, the control alone (its frames are reduced, so finer
    # intervals only: the body's 8-10 s average keeps at least its 41 frames). The
    # spread of these is the numbers' run-to-run scatter at the preset (README
    # *Convergence*, "How far a perturbation moves the numbers")
    **{f"dambreak_output_{dt:g}": ({"time": {"output_interval": dt}}, False, {})
       for dt in (0.1, 0.125, 0.2)},
    **{f"segment_output_{dt:g}": (None, False, {"time": {"output_interval": dt}})
       for dt in (0.025, 0.04)},
}
TIMES = (2.0, 4.0, 8.0, 10.0)


def _merge(run: dict, changes: dict) -> dict:
    """The run file with ``changes`` merged in; a ``phases`` change applies to every phase."""
    out = copy.deepcopy(run)
    for key, val in changes.items():
        if key == "phases":
            for ph in out["phases"]:
                ph.update(val)
        else:
            out[key] = {**out.get(key, {}), **val}
    return out


def _completed(run_dir: Path) -> bool:
    rj = run_dir / "run.json"
    return rj.exists() and json.loads(rj.read_text()).get("status") == "completed"


def _sph(args: list[str], log: Path) -> None:
    with open(log, "w") as fh:
        subprocess.run(["sph", *args, "--progress", "none"], check=True, stdout=fh,
                       stderr=subprocess.STDOUT)


def _dambreak(name: str, run: dict, calibrate: bool, out: Path, threads: int) -> tuple[Path, dict]:
    """Run (or calibrate) one dam break; its state file and a record of it."""
    folder = out / f"dambreak_{name}"
    folder.mkdir(parents=True, exist_ok=True)
    run_file = folder / "dambreak.yaml"
    run_file.write_text(yaml.safe_dump(run, sort_keys=False))
    if calibrate:
        if not (folder / "calibration.json").exists():
            _sph(["calibrate", str(run_file), "-o", str(folder), "--threads", str(threads),
                  "--resume"], folder / "log.txt")
        cal = json.loads((folder / "calibration.json").read_text())
        rj = json.loads((folder / "verify" / "run.json").read_text())
        rec = {"x_gate": cal["x_gate"], "arrival_s": cal["verified_arrival_s"],
               "front_speed_m_s": cal["front_speed_at_target_m_per_s"],
               "dambreak_wall_s": cal["trial_wall_seconds"] + rj["wall_seconds"]}
        return folder / "verify" / "state.nc", rec
    if not _completed(folder / "run"):
        _sph(["run", str(run_file), "-o", str(folder / "run"), "--threads", str(threads),
              "--resume"], folder / "log.txt")
    rj = json.loads((folder / "run" / "run.json").read_text())
    rec = {"x_gate": run["scene"]["x_gate"], "arrival_s": rj["time"],
           "front_speed_m_s": np.nan, "dambreak_wall_s": rj["wall_seconds"]}
    return folder / "run" / "state.nc", rec


def _control(name: str, run: dict, state: Path, out: Path, threads: int = 1) -> Path:
    folder = out / f"control_{name}"
    folder.mkdir(parents=True, exist_ok=True)
    run_file = folder / "control.yaml"
    run_file.write_text(yaml.safe_dump(run, sort_keys=False))
    if not _completed(folder / "run"):
        _sph(["run", str(run_file), "-o", str(folder / "run"), "--restart-from", str(state),
              "--threads", str(threads), "--resume"], folder / "log.txt")
    if not (folder / "run" / "diagnostics.nc").exists():
        subprocess.run([sys.executable, "-m", "analysis", "diagnostics", str(folder / "run")],
                       check=True, cwd=REPO, stdout=subprocess.DEVNULL)
    return folder / "run"


def _row(name: str, dam: dict, run_dir: Path) -> dict:
    tl = read_timeline(run_dir / "diagnostics.nc", REPO / "config" / "observations.tsv")
    rj = json.loads((run_dir / "run.json").read_text())
    with xr.open_dataset(run_dir / "diagnostics.nc") as ds:
        fronts = [front_at(ds["t_segment"].values, ds["x_front_flow"].values, t)
                  for t in TIMES]
        h_s, u_s = 1e3 * float(ds["h_s"]), 1e3 * float(ds["U_s"])
    row = {"variant": name, **dam}
    row.update({f"front_{t:g}s_m": f for t, f in zip(TIMES, fronts, strict=True)})
    row.update({f"travel_ratio_{r.t_s:g}s": r.travel_ratio for r in tl.itertuples()})
    with xr.open_dataset(run_dir / "frames.nc") as fr:
        dp = json.loads(fr.attrs["run_config"])["numerics"]["dp"]
        closest, clumped = zip(*(pair_measures(fr.x.values[k], fr.z.values[k], dp)
                                 for k in range(0, fr.sizes["time"], 20)), strict=True)
    packing = surge_packing(str(run_dir / "frames.nc"), every=2.0)["frames"]
    row.update({"packing_0s": packing[0]["packing"], "packing_10s": packing[-1]["packing"],
                "peak_density_variation": rj["sound_speed"].get(
                    "measured_peak_density_variation", np.nan)})
    row.update({"h_s_mm": h_s, "U_s_mm_s": u_s, "closest_pair_dp": min(closest),
                "clumped_max": max(clumped), "c0_m_s": rj["sound_speed"]["c0"],
                "advection_steps": rj["steps"], "acoustic_substeps": rj["acoustic_substeps"],
                "segment_wall_s": rj["wall_seconds"]})
    return row


def main() -> None:
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--preset", default="coarse")
    p.add_argument("--out", default="/tmp/control_timeline", type=Path)
    p.add_argument("--variants", nargs="+", default=list(VARIANTS), choices=list(VARIANTS))
    p.add_argument("--threads", type=int, default=2, help="threads of each dam break")
    p.add_argument("--control-threads", type=int, default=1,
                   help="threads of each control (two run at a time; give 2 when only one "
                        "control is left to run, as when the base's is reused)")
    a = p.parse_args()
    dam_files = sorted(glob.glob(str(REPO / f"results/{a.preset}/dambreak-*/run.yaml")))
    ctrl_file = REPO / f"results/{a.preset}/runs/control/run.yaml"
    if not dam_files or not ctrl_file.exists():
        sys.exit(f"no workflow run files of preset {a.preset} in results/: run the workflow "
                 f"(or its convergence target) at {a.preset} first")
    dam_run = yaml.safe_load(Path(dam_files[0]).read_text())
    ctrl_run = yaml.safe_load(ctrl_file.read_text())
    a.out.mkdir(parents=True, exist_ok=True)

    variants = ["base", *[v for v in a.variants if v != "base"]]
    dams: dict[str, tuple[Path, dict]] = {}
    for v in variants:  # the dam breaks, one after the other on all threads
        dam_changes, calibrate, _ = VARIANTS[v]
        if v == "base" or dam_changes is not None:
            dams[v] = _dambreak(v, _merge(dam_run, dam_changes or {}), calibrate, a.out,
                                a.threads)
            print(f"dam break {v}: {dams[v][1]}", flush=True)

    def control(v: str) -> Path:
        dam_changes, _, seg_changes = VARIANTS[v]
        state, rec = dams[v] if dam_changes is not None else dams["base"]
        run = _merge(ctrl_run, seg_changes)
        run["scene"]["x_gate"] = rec["x_gate"]
        return _control(v, run, state, a.out, a.control_threads)

    with ThreadPoolExecutor(max_workers=2) as pool:
        run_dirs = dict(zip(variants, pool.map(control, variants), strict=True))
    rows = [_row(v, (dams.get(v) or dams["base"])[1], run_dirs[v]) for v in variants]
    table = pd.DataFrame(rows)
    table.to_csv(a.out / "timeline.tsv", sep="\t", index=False, float_format="%.5g")
    with pd.option_context("display.width", 250, "display.max_columns", 40):
        print(table.to_string(index=False, float_format=lambda x: f"{x:.4g}"))


if __name__ == "__main__":
    main()
