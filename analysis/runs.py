"""The run table: one row per simulation of a campaign, from the runs' ``run.json`` and,
when given, the campaign dataset's numbers and regimes.

Failed runs are listed with their guard, time and message, not dropped.
"""
from __future__ import annotations

import html
import json
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

COLUMNS = ["run_id", "resolution", "dp_mm", "h_b_mm", "tau_y_b_Pa", "status", "reason",
           "t_start_s", "t_end_s", "steps", "particles", "wall_s", "particle_steps_per_s",
           "cg_iterations_mean"]


def failure_reason(rec: dict) -> str:
    """'guard at t = T s: message' of a failed run's record, '' for a completed one."""
    fail = rec.get("failure") or {}
    if not fail:
        return ""
    return f"{fail.get('guard')} at t = {fail.get('time'):.4g} s: {fail.get('message')}"


def run_row(path: str | Path, run_id: str | None = None,
            resolution: str | None = None) -> dict:
    """One table row from a ``run.json``."""
    rec = json.loads(Path(path).read_text())
    cfg = rec["config"]
    phases = cfg["phases"]
    reason = failure_reason(rec) or rec.get("event", "")
    return {
        "run_id": run_id or cfg.get("name", Path(path).parent.name),
        "resolution": resolution or "",
        "dp_mm": 1000.0 * float(cfg["numerics"]["dp"]),
        "h_b_mm": 1000.0 * cfg["scene"].get("bed_depth", 0.0),
        "tau_y_b_Pa": phases[1]["tau_y"] if len(phases) > 1 else float("nan"),
        "status": rec["status"],
        "reason": reason,
        "t_start_s": rec.get("segment_start", 0.0),
        "t_end_s": rec.get("time"),
        "steps": rec.get("steps"),
        "particles": rec.get("particles"),
        "wall_s": rec.get("wall_seconds"),
        "particle_steps_per_s": rec.get("particle_steps_per_second"),
        "cg_iterations_mean": (rec.get("viscous_solver") or {}).get("iterations_mean"),
    }


CAMPAIGN_COLUMNS = ["G_s", "G_d", "Gamma", "reach_ratio", "bed_momentum_fraction_mean",
                    "regime", "regime_confidence"]


def campaign_columns(campaign: str | Path) -> pd.DataFrame:
    """Numbers and regime of each run from ``campaign.nc``, indexed by run id."""
    with xr.open_dataset(campaign, decode_timedelta=False) as ds:
        names = ds["regime"].attrs["flag_meanings"].split()
        values = ds["regime"].attrs["flag_values"]
        label = dict(zip(np.asarray(values).tolist(), names, strict=True))
        df = ds[CAMPAIGN_COLUMNS].to_dataframe()[CAMPAIGN_COLUMNS]
    df["regime"] = [label[int(v)] for v in df["regime"]]
    return df


def read_error_table(path: str | Path) -> pd.DataFrame:
    """The estimated discretisation errors (config/discretisation_errors.tsv, written by
    ``python -m analysis convergence``): relative error per quantity and preset."""
    df = pd.read_csv(path, sep="\t", comment="#")
    need = {"quantity", "preset", "relative_error"}
    if not need <= set(df.columns):
        raise ValueError(f"{path}: columns must include {', '.join(sorted(need))}")
    return df


def error_columns(df: pd.DataFrame, errors: pd.DataFrame) -> pd.DataFrame:
    """``<q>_error`` for each campaign number ``q`` with an estimate for the run's preset:
    the relative error of the convergence study times the number (NaN where none); where
    the table has ``lower_bound``, ``errors_lower_bound`` names the numbers whose error
    at the run's preset is only a lower bound (not converged at the study's presets)."""
    rel = {(r.quantity, r.preset): float(r.relative_error) for r in errors.itertuples()}
    quoted = []
    for q in CAMPAIGN_COLUMNS:
        if q not in df or not any(k[0] == q for k in rel):
            continue
        quoted.append(q)
        df[f"{q}_error"] = [abs(v) * rel.get((q, res), np.nan) if isinstance(v, float)
                            else np.nan for v, res in zip(df[q], df["resolution"],
                                                          strict=True)]
    if "lower_bound" in errors:
        low = {(r.quantity, r.preset) for r in errors.itertuples() if r.lower_bound == 1}
        df["errors_lower_bound"] = [
            ", ".join(q for q in quoted if (q, row["resolution"]) in low
                      and np.isfinite(row[f"{q}_error"]))
            for _, row in df.iterrows()]
    return df


def run_table(dambreaks: str | Path | list, runs: list[str | Path],
              campaign: str | Path | None = None, labels: list[str] | None = None,
              resolutions: list[str] | None = None,
              errors: str | Path | None = None) -> pd.DataFrame:
    """The dam-break segment(s) (one per preset) and every downstream run, in plan order,
    with each run's preset and, when ``campaign`` is given, the campaign's numbers and
    regimes (``labels``: the campaign's run names; default the run folders'); with
    ``errors`` (a discretisation-error table) each number's estimated error."""
    dambreaks = [dambreaks] if isinstance(dambreaks, (str, Path)) else list(dambreaks)
    labels = labels or [Path(p).parent.name for p in runs]
    resolutions = resolutions or [None] * len(runs)
    db_res = [Path(d).parent.parent.name if resolutions[0] else None for d in dambreaks]
    rows = [run_row(d, "dambreak" if k == 0 else f"dambreak_{r}", r)
            for k, (d, r) in enumerate(zip(dambreaks, db_res, strict=True))]
    rows += [run_row(p, label, r) for p, label, r in zip(runs, labels, resolutions,
                                                          strict=True)]
    df = pd.DataFrame(rows, columns=COLUMNS)
    if campaign is not None:
        df = df.join(campaign_columns(campaign), on="run_id")
        if errors is not None and Path(errors).exists():
            df = error_columns(df, read_error_table(errors))
    return df


def write_run_table(dambreaks, runs, html_path, tsv_path, campaign=None, labels=None,
                    resolutions=None, errors=None) -> pd.DataFrame:
    """Write the run table as TSV and as a small self-contained HTML page."""
    df = run_table(dambreaks, runs, campaign, labels, resolutions, errors)
    df.to_csv(tsv_path, sep="\t", index=False)
    n_failed = int((df["status"] != "completed").sum())
    body = df.to_html(index=False, na_rep="", float_format=lambda v: f"{v:.4g}",
                      classes="runs", border=0)
    note = ("Failed runs keep their row: the reason column names the guard. resolution: "
            "the preset each number came from; <q>_error: its estimated discretisation "
            "error at that preset (README \"Convergence\"; empty where not estimated).")
    Path(html_path).write_text(
        "<!doctype html><html><head><meta charset='utf-8'><title>Runs</title>"
        "<style>table.runs{border-collapse:collapse;font:12px sans-serif}"
        "table.runs td,table.runs th{padding:2px 6px;border-bottom:1px solid #ccc}</style>"
        f"</head><body><p>{len(df)} runs, {n_failed} failed.</p>{body}"
        f"<p>{html.escape(note)}</p></body></html>\n")
    return df
