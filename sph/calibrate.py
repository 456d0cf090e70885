"""Calibration of the flume's gate position ``x_gate`` (geometry.md), as a command.

The study's dam-break segment ends when the surge front is 83 mm upstream of the bed,
about 2.4 s after release; our flume's dimensions are our choice, so ``x_gate`` is chosen
to reproduce that arrival at the resolution a campaign runs (`sph calibrate`). The
observation comes from the table ``config/observations.tsv`` (row ``dambreak_arrival``).

Upstream of the bed the dam-break flume is a plain floor (the dam-break run has
``bed_depth: 0``), so the front's path measured from the gate, ``D(t) = x_f(t) - x_gate``
(``x_f`` the frontmost surge particle, as ``time.stop_at_front_x`` reads it), does not
depend on where the gate is; only the lattice does, since ``x_gate`` is rounded to ``dp``.
One trial run from the run file's own ``x_gate`` therefore gives the gate at which the
front reaches ``x_target`` at ``t_target``::

    x_gate = x_target - D(t_target),   rounded to the lattice (dp).

The rounding leaves ``dp / 2`` of travel, i.e. ``dp / (2 u_f)`` of arrival time at the
front's speed ``u_f`` there (reported). The arrival of this decelerating front is also
chaotic at the particle level (README: a few per cent between runs that differ by
round-off), which is why ``verify`` reruns the dam break from the new gate and reports
the arrival it gives.
"""
from __future__ import annotations

import copy
import csv
import hashlib
import json
import logging
import math
from pathlib import Path

import numpy as np
import xarray as xr

from .io import code_version, finished_run, write_json
from .scenes.flume import snap_to_lattice

log = logging.getLogger("sph")


class CalibrationError(ValueError):
    """The run file or the observations table cannot be calibrated (the message says why)."""


class CalibrationRunFailed(CalibrationError):
    """The trial or the verification run went unstable (the message names the guard)."""


def read_observations(path: str | Path) -> list[dict]:
    """Rows of the observations table (tab-separated, ``#`` comments): each a dict with
    ``quantity``, ``clock``, ``t_s``, ``x_m``, ``t_tolerance_s`` (floats, NaN where
    empty) and ``source``."""
    path = Path(path)
    try:
        lines = [ln for ln in path.read_text().splitlines() if ln.strip() and
                 not ln.lstrip().startswith("#")]
    except OSError as exc:
        raise CalibrationError(f"cannot read observations {path}: {exc.strerror}") from None
    rows = list(csv.DictReader(lines, delimiter="\t"))
    need = {"quantity", "clock", "t_s", "x_m", "t_tolerance_s", "source"}
    if not rows or not need <= set(rows[0]):
        raise CalibrationError(f"observations {path}: columns must include "
                               f"{', '.join(sorted(need))}")
    out = []
    for r in rows:
        if r["clock"] not in ("gate", "segment"):
            raise CalibrationError(f"observations {path}: clock {r['clock']!r} of "
                                   f"{r['quantity']}: allowed gate, segment")
        out.append({**r, **{k: float(r[k]) if (r[k] or "").strip() else math.nan
                            for k in ("t_s", "x_m", "t_tolerance_s")}})
    return out


def arrival_observation(rows: list[dict]) -> dict:
    """The ``dambreak_arrival`` row (gate clock) of `read_observations`'s table."""
    hits = [r for r in rows if r["quantity"] == "dambreak_arrival"]
    if len(hits) != 1 or hits[0]["clock"] != "gate":
        raise CalibrationError("the observations need exactly one dambreak_arrival row "
                               "on the gate clock")
    return hits[0]


def front_path(frames: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """``(time, x_f)`` of a run's frames: the frontmost surge (phase 0) particle [s, m]."""
    with xr.open_dataset(frames) as fr:
        t = fr["time"].values.astype(float)
        x = fr["x"].values.astype(float)
        surge = fr["phase"].values == 0
    xf = np.array([np.nanmax(np.where(surge, xk, np.nan)) for xk in x])
    return t, xf


def crossing_time(t: np.ndarray, x: np.ndarray, x_target: float) -> float:
    """First time ``x`` reaches ``x_target`` (linear between frames); NaN if it never does."""
    k = np.flatnonzero(x >= x_target)
    if k.size == 0:
        return math.nan
    k = int(k[0])
    if k == 0:
        return float(t[0])
    return float(t[k - 1] + (x_target - x[k - 1]) * (t[k] - t[k - 1]) / (x[k] - x[k - 1]))


def gate_for_arrival(t: np.ndarray, travel: np.ndarray, t_target: float, x_target: float,
                     dp: float) -> tuple[float, float, float]:
    """``(x_gate, travel at t_target, front speed there)`` from a trial's travel
    ``D(t) = x_f(t) - x_gate`` (module docstring); ``x_gate`` rounded to ``dp``."""
    if not t[0] <= t_target <= t[-1]:
        raise CalibrationError(f"the trial's frames cover {t[0]:g}-{t[-1]:g} s, not the "
                               f"target time {t_target:g} s")
    d = float(np.interp(t_target, t, travel))
    k = min(max(int(np.searchsorted(t, t_target)), 1), len(t) - 1)
    speed = float((travel[k] - travel[k - 1]) / (t[k] - t[k - 1]))
    # rounded to 1e-12 m: the gate as a user would type it (-1.128, not the lattice
    # product -1.1280000000000001), which a restart's run file must repeat exactly
    return round(snap_to_lattice(x_target - d, dp), 12), d, speed


def calibrate(config: dict, outdir: str | Path, observations: str | Path,
              threads: int | None = None, verify: bool = True,
              progress: str = "none", resume: bool = False) -> dict:
    """Calibrate ``scene.x_gate`` of the dam-break run ``config`` (resolved run file)
    against the ``dambreak_arrival`` observation; returns (and writes to
    ``outdir/calibration.json``) the record. Runs the trial into ``outdir/trial`` and,
    with ``verify``, the dam break from the calibrated gate into ``outdir/verify``.

    With ``resume`` a killed calibration goes on where it stopped: a run already
    completed there (same run file, same solver source) is reused, a killed one resumes
    from its checkpoint (`sph.simulation.run_simulation`, ``resume``)."""
    from .simulation import run_simulation

    def run(cfg: dict, folder: Path) -> dict:
        done = finished_run(folder, cfg) if resume else None
        if done is not None:
            log.info("calibration: reusing the completed run in %s", folder)
            return done
        return run_simulation(cfg, folder, progress=progress, threads=threads,
                              resume=resume)

    scene = config["scene"]
    if scene.get("type") != "flume" or float(scene.get("bed_depth", 0.0)) != 0.0:
        raise CalibrationError("sph calibrate needs a dam-break flume run file (scene.type "
                               "flume, bed_depth 0): the front path from the gate must not "
                               "depend on where the gate is")
    obs = arrival_observation(read_observations(observations))
    t_target, x_target = obs["t_s"], obs["x_m"]
    outdir = Path(outdir)
    dp = float(config["numerics"]["dp"])
    trial = copy.deepcopy(config)
    trial["time"].pop("stop_at_front_x", None)
    trial["time"].update(t_end=t_target + 0.5, output_interval=0.02)
    rec = run(trial, outdir / "trial")
    if rec["status"] != "completed":
        raise CalibrationRunFailed(f"the trial run failed: {rec['failure']['message']}")
    x_trial = float(rec["scene"]["x_gate"])     # as the flume laid it out (on the lattice)
    t, xf = front_path(outdir / "trial" / "frames.nc")
    x_gate, travel, speed = gate_for_arrival(t, xf - x_trial, t_target, x_target, dp)
    out = {
        "code_version": code_version(),
        "observation": {k: obs[k] for k in ("quantity", "t_s", "x_m", "t_tolerance_s",
                                            "source")},
        "observations_file": str(observations),
        "x_gate": x_gate,
        "x_gate_trial": x_trial,
        "travel_at_target_m": travel,
        "front_speed_at_target_m_per_s": speed,
        "rounding_uncertainty_s": 0.5 * dp / speed if speed > 0 else math.inf,
        "trial_arrival_s": crossing_time(t, xf, x_target),
        "trial_wall_seconds": rec["wall_seconds"],
        "config": trial,
    }
    if verify:
        check = copy.deepcopy(config)
        check["scene"]["x_gate"] = x_gate
        # the run file's own t_end where it is long enough: the verification is then
        # the dam break of that run file, which the workflow's dambreak job adopts
        # instead of running it again (workflow/scripts/simulate.py)
        check["time"].update(stop_at_front_x=x_target, t_end=max(
            float(check["time"].get("t_end", 0.0)), t_target + 2.0))
        vrec = run(check, outdir / "verify")
        if vrec["status"] != "completed":
            raise CalibrationRunFailed("the verification run failed: "
                                       f"{vrec['failure']['message']}")
        arr = vrec.get("event_time")
        out["verified_arrival_s"] = float(arr) if arr is not None else math.nan
        out["verified_within_tolerance"] = bool(
            arr is not None and abs(arr - t_target) <= obs["t_tolerance_s"])
    outdir.mkdir(parents=True, exist_ok=True)
    write_json(outdir / "calibration.json", out)
    return out


# The calibrated gates, one row per resolution preset and numerics override
# (config/calibration.tsv): the campaign workflow reads its preset's row (config
# flume.x_gate: calibrated) for its `numerics` override (none: the preset's own), and
# `sph calibrate --record TSV --preset NAME [--numerics YAML]` writes it, so no gate is
# copied by hand.
TABLE_COLUMNS = ("preset", "x_gate", "t_target_s", "x_target_m", "trial_arrival_s",
                 "verified_arrival_s", "rounding_uncertainty_s", "dp", "dambreak_digest",
                 "code_version", "date", "numerics")
TABLE_HEADER = """\
# The flume's gate x_gate per resolution preset, calibrated against the study's dam-break
# arrival (config/observations.tsv, row dambreak_arrival) by
#   sph calibrate RUN_FILE -o OUTDIR --record config/calibration.tsv --preset PRESET
# (README "Calibration"), which writes its preset's row. The workflow reads the row of the
# preset each run uses (config/config.yaml: flume.x_gate: calibrated; a number there
# overrides every preset). numerics: the campaign's numerics override (config key
# numerics; sph calibrate --numerics) the gate was calibrated under, as JSON, empty for the
# preset's own numerics; each (preset, numerics) has one row. trial_arrival_s: when the
# trial run's front reached x_target (from the trial's gate); verified_arrival_s: from
# the calibrated gate (empty without the verification run); rounding_uncertainty_s:
# dp / 2 of travel at the front's speed; dambreak_digest: what the gate was calibrated
# for (the dam break's material, gravity, numerics and flume but its gate; the workflow
# warns when its preset's differs).
"""


def numerics_key(numerics: dict | None) -> str:
    """The calibration table's ``numerics`` cell of an override: canonical JSON (sorted
    keys), empty for none (the preset's own numerics)."""
    return json.dumps(numerics, sort_keys=True) if numerics else ""


def dambreak_digest(config: dict) -> str:
    """A short digest of what a calibrated gate depends on: the resolved dam-break run
    file's phases, gravity, numerics and scene, less ``scene.x_gate`` (the front's travel
    from the gate does not depend on it) and less ``time`` and ``name`` (when it stops and
    what it writes do not change the front's path)."""
    scene = {k: v for k, v in config["scene"].items() if k != "x_gate"}
    key = {"scene": scene, **{k: config[k] for k in ("phases", "gravity", "numerics")}}
    text = json.dumps(key, sort_keys=True, default=str)
    return hashlib.sha256(text.encode()).hexdigest()[:12]


def _table_rows(path: Path) -> list[dict]:
    """Every row of the calibration table, ``x_gate`` as a float and ``numerics`` as its
    canonical cell ('' in a table without the column)."""
    try:
        lines = [ln for ln in path.read_text().splitlines()
                 if ln.strip() and not ln.lstrip().startswith("#")]
    except OSError as exc:
        raise CalibrationError(f"cannot read the calibration table {path}: "
                               f"{exc.strerror}") from None
    rows = list(csv.DictReader(lines, delimiter="\t"))
    if rows and not {"preset", "x_gate"} <= set(rows[0]):
        raise CalibrationError(f"calibration table {path}: columns must include preset, "
                               "x_gate")
    out, seen = [], set()
    for r in rows:
        try:
            over = json.loads(r.get("numerics") or "null")
        except ValueError:
            over = "not JSON"
        if over is not None and not isinstance(over, dict):
            raise CalibrationError(f"calibration table {path}: preset {r['preset']!r} has "
                                   f"numerics {r.get('numerics')!r}, not a JSON mapping")
        try:
            row = {**r, "x_gate": float(r["x_gate"]), "numerics": numerics_key(over)}
        except (TypeError, ValueError):
            raise CalibrationError(f"calibration table {path}: preset {r['preset']!r} has "
                                   f"x_gate {r['x_gate']!r}, not a number") from None
        key = (row["preset"], row["numerics"])
        if key in seen:
            raise CalibrationError(f"calibration table {path}: two rows of preset "
                                   f"{key[0]!r} with numerics {key[1] or '(none)'}")
        seen.add(key)
        out.append(row)
    return out


def read_calibration_table(path: str | Path, numerics: dict | None = None) -> dict[str, dict]:
    """The calibration table's rows by preset name (``x_gate`` and the times as floats)
    for the numerics override ``numerics`` (None: the presets' own numerics)."""
    key = numerics_key(numerics)
    return {r["preset"]: r for r in _table_rows(Path(path)) if r["numerics"] == key}


def calibrated_gate(path: str | Path, preset: str, numerics: dict | None = None) -> float:
    """``x_gate`` of ``preset`` (under the numerics override ``numerics``) from the
    calibration table; a clear error if it has none."""
    rows = read_calibration_table(path, numerics)
    if preset not in rows:
        under = f" under numerics {numerics_key(numerics)}" if numerics else ""
        flag = f" --numerics '{numerics_key(numerics)}'" if numerics else ""
        raise CalibrationError(
            f"no calibrated x_gate for preset {preset!r}{under} in {path} (calibrated: "
            f"{', '.join(sorted(rows)) or 'none'}): run `sph calibrate RUN_FILE -o OUTDIR "
            f"--record {path} --preset {preset}{flag}` with the preset's dam-break run "
            "file, or give flume.x_gate a number")
    return rows[preset]["x_gate"]


def gate_mismatch(path: str | Path, preset: str, config: dict,
                  numerics: dict | None = None) -> str | None:
    """Why ``preset``'s calibrated gate (its row for the numerics override ``numerics``)
    may not fit the dam break ``config`` (resolved run file): its row was calibrated for
    another material, gravity, flume or numerics (a changed preset, say a shifting
    scheme, moves the front's arrival); None when the digests agree or the row has none
    (a row of an older table)."""
    row = read_calibration_table(path, numerics).get(preset)
    recorded = (row or {}).get("dambreak_digest") or ""
    if not recorded or recorded == dambreak_digest(config):
        return None
    return (f"the x_gate of preset {preset!r} in {path} was calibrated for another dam "
            "break (its material, gravity, numerics or flume differ from this one's), so "
            "the front may not arrive when the study's did; recalibrate it")


def record_calibration(path: str | Path, preset: str, rec: dict,
                       date: str | None = None, numerics: dict | None = None) -> None:
    """Write (or replace) ``preset``'s row for the numerics override ``numerics`` (None:
    the preset's own numerics) of the calibration table from a `calibrate` record,
    atomically; the other rows are kept as they were, and so is the table's comment
    header (its notes), `TABLE_HEADER` for a new table."""
    import datetime

    from .io import atomic_path

    path = Path(path)
    key = numerics_key(numerics)
    rows = {(r["preset"], r["numerics"]): r
            for r in (_table_rows(path) if path.exists() else [])}
    header = TABLE_HEADER
    if path.exists():
        lines = path.read_text().splitlines(keepends=True)
        n = next((k for k, ln in enumerate(lines) if not ln.lstrip().startswith("#")),
                 len(lines))
        header = "".join(lines[:n]) or TABLE_HEADER
    obs = rec["observation"]

    def fmt(v):
        return "" if v is None or (isinstance(v, float) and not math.isfinite(v)) \
            else f"{v:.6g}"

    rows[(preset, key)] = {
        "preset": preset, "numerics": key, "x_gate": fmt(rec["x_gate"]),
        "t_target_s": fmt(obs["t_s"]), "x_target_m": fmt(obs["x_m"]),
        "trial_arrival_s": fmt(rec["trial_arrival_s"]),
        "verified_arrival_s": fmt(rec.get("verified_arrival_s")),
        "rounding_uncertainty_s": fmt(rec["rounding_uncertainty_s"]),
        "dp": fmt(float(rec["config"]["numerics"]["dp"])),
        "dambreak_digest": dambreak_digest(rec["config"]),
        "code_version": rec["code_version"],
        "date": date or datetime.date.today().isoformat()}
    body = "\t".join(TABLE_COLUMNS) + "\n" + "".join(
        "\t".join(str(r.get(c, "")) if not isinstance(r.get(c), float) else fmt(r[c])
                  for c in TABLE_COLUMNS) + "\n" for _, r in sorted(rows.items()))
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_text(header + body)
