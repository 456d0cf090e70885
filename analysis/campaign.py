"""The campaign dataset (science.md sections 4-5): every run's diagnostics -> campaign.nc.

Dim ``run`` (the run ids) with coordinates ``h_b`` and ``tau_y_b``; the control run is the
one with ``h_b = 0`` (named ``control`` if several are). From the control come the surge
body depth ``h_s``, its velocity ``U_s``, ``Fr`` and the interface stress ``|tau|_i``; then
per run:

* ``G_s = tau_y_b / (rho_b g h_b sin(theta))`` (NaN without a bed),
* ``G_d = tau_y_b / |tau|_i`` and ``Gamma = h_b / h_s`` (NaN without a usable control),
* ``reach`` and ``reach_ratio`` (over the control's), the time-mean momentum ratios, the
  moving volume at the reach time and the entrainment rates of the 2.5 and 7.5 s windows,
  per moving-volume threshold,
* the regime (`analysis.regimes`) with its confidence, every regime's score, the features
  and a sentence saying what decided,
* ``status`` and ``failure_reason`` from run.json. A failed run keeps its parameters and
  time series (up to the failure) but no results: its measured scalars are NaN and its
  regime is ``unclassified``, so it is shown as failed, never as a result.

Time series are stacked on ``(run, t_segment)`` (the segment clock, shared by every run of
a campaign) and profiles on ``(run, t_segment, z)``, NaN where a run has no value.
"""
from __future__ import annotations

import json
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import xarray as xr

from .diagnostics import VARS
from .ncio import code_versions, provenance, write_dataset
from .regimes import FEATURE_ATTRS, FEATURES, REGIMES, UNCLASSIFIED, classify, features
from .runs import failure_reason

RESULT_SCALARS = ("reach", "bed_momentum_fraction_mean", "mean_velocity_ratio_mean")
RESULT_VECTORS = ("moving_volume_at_reach", "entrainment_rate_window")


@dataclass(frozen=True)
class RunFiles:
    """One run of the campaign: its id, its diagnostics.nc and run.json, and the
    resolution preset it ran at (None: one resolution for the whole campaign)."""

    run_id: str
    diagnostics: Path
    record: Path
    resolution: str | None = None


def run_files(run_dir: str | Path, run_id: str | None = None) -> RunFiles:
    d = Path(run_dir)
    return RunFiles(run_id or d.name, d / "diagnostics.nc", d / "run.json")


def pick_control(ids: list[str], h_b: np.ndarray, control: str | None = None) -> str | None:
    """The control run: ``control`` if given, else the only ``h_b = 0`` run (or the one
    named ``control`` among several)."""
    if control is not None:
        if control not in ids:
            raise ValueError(f"control run {control!r} is not among the runs {ids}")
        return control
    zero = [i for i, h in zip(ids, h_b, strict=True) if h == 0.0]
    if not zero:
        return None
    return "control" if "control" in zero else zero[0]


def _series(diag: xr.Dataset) -> xr.Dataset:
    """The run's time-dependent variables on the segment clock."""
    ts = diag[[v for v in diag.data_vars if "time" in diag[v].dims]]
    ts = ts.assign_coords(t_segment=("time", np.round(diag["t_segment"].values, 6)))
    return ts.swap_dims({"time": "t_segment"}).drop_vars("time")


def campaign(runs: list[RunFiles], control: str | None = None,
             reach_time: float = 10.0) -> xr.Dataset:
    """Build the campaign dataset from the runs' diagnostics and records (module docstring).

    Parameters
    ----------
    runs
        The runs, in plan order.
    control
        Run id of the control; by default the run with ``h_b = 0``.
    reach_time
        Segment-clock time of the reach and of the profile the classifier reads [s].
    """
    if not runs:
        raise ValueError("campaign: no runs given")
    diags = {r.run_id: xr.load_dataset(r.diagnostics, decode_timedelta=False) for r in runs}
    recs = {r.run_id: json.loads(Path(r.record).read_text()) for r in runs}
    ids = [r.run_id for r in runs]
    if len(set(ids)) != len(ids):
        raise ValueError(f"campaign: run ids must be unique, got {ids}")
    res = [r.resolution or "" for r in runs]
    h_b = np.array([float(diags[i].attrs["h_b"]) for i in ids])
    tau_y_b = np.array([float(diags[i].attrs["tau_y_b"]) for i in ids])
    status = [recs[i].get("status", "unknown") for i in ids]
    ok = np.array([s == "completed" for s in status])
    # each run is measured against the control of its own resolution
    groups = list(dict.fromkeys(res))
    if control is not None and len(groups) > 1:
        raise ValueError("campaign: `control` names one run, but the runs have several "
                         f"resolutions {groups}: each resolution's h_b = 0 run is its control")
    ctrl_of = {}
    for g in groups:
        members = [j for j in range(len(ids)) if res[j] == g]
        cid = pick_control([ids[j] for j in members], h_b[members], control)
        ctrl_of[g] = cid
    ctrl_id = ctrl_of[groups[0]]
    ctrl_ok = {g: c is not None and recs[c]["status"] == "completed" for g, c in ctrl_of.items()}
    run_ctrl = [diags[ctrl_of[g]] if ctrl_ok[g] else None for g in res]

    def cval(name):
        return np.array([float(c[name]) if c is not None else np.nan for c in run_ctrl])

    h_s, U_s, Fr, tau_i = cval("h_s"), cval("U_s"), cval("Fr"), cval("tau_interface")
    a0 = diags[ids[0]].attrs
    g, slope = float(a0["g"]), np.radians(float(a0["slope_deg"]))
    rho_b = np.array([float(diags[i].attrs["rho0_bed"]) for i in ids])
    with np.errstate(invalid="ignore", divide="ignore"):
        G_s = np.where(h_b > 0, tau_y_b / (rho_b * g * np.where(h_b > 0, h_b, 1.0)
                                           * np.sin(slope)), np.nan)
        G_d = np.where(tau_i > 0, tau_y_b / tau_i, np.nan)
        Gamma = np.where(h_s > 0, h_b / h_s, np.nan)

    feats = {k: np.full(len(ids), np.nan) for k in FEATURES}
    regime = np.full(len(ids), UNCLASSIFIED, dtype=np.int8)
    conf = np.full(len(ids), np.nan)
    scores = np.full((len(ids), len(REGIMES)), np.nan)
    reasons = []
    for j, i in enumerate(ids):
        f = features(diags[i], run_ctrl[j], reach_time)
        for k in FEATURES:
            feats[k][j] = f[k]
        if not ok[j]:
            reasons.append(f"run failed: {failure_reason(recs[i])}")
            continue
        c = classify(f)
        regime[j], conf[j], scores[j] = c.regime, c.confidence, c.scores
        reasons.append(c.reason)

    ds = xr.Dataset(coords={
        "run": ("run", np.array(ids, dtype=object), {"long_name": "run id"}),
        "h_b": ("run", h_b, {"units": "m", "long_name": "mobile bed depth h_b"}),
        "tau_y_b": ("run", tau_y_b, {"units": "Pa", "long_name": "bed yield stress tau_y,b"}),
        "regime_name": ("regime_index", np.array(REGIMES, dtype=object),
                        {"long_name": "regime names, in the order of regime's flag_values"}),
    })
    ds["status"] = ("run", np.array(status, dtype=object), {"long_name": "run status"})
    ds["failure_reason"] = ("run", np.array([failure_reason(recs[i]) for i in ids], dtype=object),
                            {"long_name": "guard, time and message of a failed run"})
    ds["resolution"] = ("run", np.array(res, dtype=object), {
        "long_name": "resolution preset the run used (config/presets/<name>.yaml; empty: "
                     "one for the campaign)"})
    ds["dp"] = ("run", np.array([float(diags[i].attrs["dp"]) for i in ids]),
                {"units": "m", "long_name": "particle spacing of the run"})
    ds["control_run"] = ("run", np.array([ctrl_of[g] or "" for g in res], dtype=object),
                         {"long_name": "the control (h_b = 0) run this run is measured "
                                       "against: the one of its resolution"})
    ds["segment_start"] = ("run", [float(diags[i]["t_segment"].attrs["segment_start"])
                                   for i in ids],
                           {"units": "s", "long_name": "segment start since gate opening"})
    for name, val, units, long_name in (
            ("h_s", h_s, "m", "surge body depth h_s of the run's control"),
            ("U_s", U_s, "m s-1", "surge body velocity U_x,s of the run's control"),
            ("tau_interface", tau_i, "Pa", "interface stress |tau|_i of the run's control")):
        ds[name] = ("run", val, {"units": units, "long_name": long_name})
    ds["Fr"] = ("run", Fr,
                {"units": "1", "long_name": "Froude number of the incoming surge body "
                 "U_s / sqrt(g h_s cos theta), from the control run"})
    ds["G_s"] = ("run", G_s, {"units": "1", "long_name":
                              "static yield number tau_y,b / (rho_b g h_b sin theta)"})
    ds["G_d"] = ("run", G_d, {"units": "1", "long_name":
                              "dynamic yield number tau_y,b / |tau|_i"})
    ds["Gamma"] = ("run", Gamma, {"units": "1", "long_name": "depth ratio h_b / h_s"})
    # c0: auto gives each segment its own speed of sound (deeper beds, stiffer law)
    ds["c0"] = ("run", np.array([float(diags[i].attrs["c0"]) for i in ids]),
                {"units": "m s-1", "long_name": "numerical speed of sound the run used"})

    def result(name):
        vals = np.stack([diags[i][name].values for i in ids]).astype(float)
        vals[~ok] = np.nan
        return vals

    for name in RESULT_SCALARS:
        units, long_name, sampling = VARS[name]
        ds[name] = ("run", result(name), {"units": units, "long_name": long_name,
                                          "sampling": sampling})
    ds = ds.assign_coords(
        threshold=diags[ids[0]]["threshold"], window=diags[ids[0]]["window"])
    ds["moving_volume_at_reach"] = (("run", "threshold"), result("moving_volume_at_reach"))
    ds["entrainment_rate_window"] = (("run", "threshold", "window"),
                                     result("entrainment_rate_window"))
    for name in RESULT_VECTORS:
        units, long_name, sampling = VARS[name]
        ds[name].attrs.update(units=units, long_name=long_name, sampling=sampling)
    c_reach = np.array([float(ds["reach"].sel(run=ctrl_of[g])) if ctrl_ok[g] else np.nan
                        for g in res])
    with np.errstate(invalid="ignore", divide="ignore"):
        ds["reach_ratio"] = ("run", ds["reach"].values / c_reach,
                             {"units": "1", "long_name": "flow reach over the control's"})
    for k in FEATURES:
        units, long_name = FEATURE_ATTRS[k]
        ds[f"feature_{k}"] = ("run", feats[k], {"units": units, "long_name": long_name})
    ds["regime"] = ("run", regime, {
        "long_name": "interaction regime (science.md section 5)", "units": "1",
        "flag_values": np.arange(-1, len(REGIMES), dtype=np.int8),
        "flag_meanings": "unclassified " + " ".join(REGIMES)})
    ds["regime_confidence"] = ("run", conf, {
        "units": "1", "long_name": "regime confidence: best score minus the runner-up's"})
    ds["regime_score"] = (("run", "regime_index"), scores,
                          {"units": "1", "long_name": "score of each regime"})
    ds["regime_reason"] = ("run", np.array(reasons, dtype=object),
                           {"long_name": "the memberships and features that decided"})

    series = xr.concat([_series(diags[i]) for i in ids], dim="run", join="outer",
                       data_vars="all", coords="minimal", compat="override")
    series = series.assign_coords(run=ds["run"])
    series["t_segment"].attrs.update(units="s", long_name=(
        "time since the downstream segment began (science.md section 3)"))
    series["z"].attrs.update(diags[ids[0]]["z"].attrs)
    ds = xr.merge([ds, series], compat="override", join="outer")
    for name in series.data_vars:
        units, long_name, sampling = VARS[name]
        ds[name].attrs.update(units=units, long_name=long_name, sampling=sampling)
    ds.attrs.update(provenance(
        "Campaign of SPH surge/bed runs: numbers, results and regimes",
        code_version=code_versions(diags[i].attrs.get("code_version", "") for i in ids),
        inputs=[str(r.diagnostics) for r in runs]))
    c0s = ds["c0"].values
    ds.attrs["c0"] = (float(c0s[0]) if np.all(c0s == c0s[0])
                      else f"{c0s.min():.3g}-{c0s.max():.3g}")
    dps = ds["dp"].values
    ds.attrs.update(control=ctrl_id or "none", reach_time=reach_time,
                    dp=float(dps[0]) if np.all(dps == dps[0]) else
                    f"{dps.min():.3g}-{dps.max():.3g}", bed_length=float(a0["bed_length"]),
                    mu_reg_surge=float(a0["mu_reg_surge"]), slope_deg=float(a0["slope_deg"]),
                    comment=__doc__.split("\n\n", 1)[1])
    if len(groups) > 1:
        ds.attrs["controls"] = ", ".join(f"{g}: {c}" for g, c in ctrl_of.items())
    warnings = []
    for g, c in ctrl_of.items():
        at = f" at {g}" if len(groups) > 1 else ""
        if c is None:
            warnings.append(f"no control run (h_b = 0){at}: G_d, Gamma, Fr and reach_ratio "
                            "are NaN")
        elif not ctrl_ok[g]:
            warnings.append(f"the control run {c} failed: G_d, Gamma, Fr and reach_ratio "
                            f"are NaN{at}")
    if warnings:
        ds.attrs["warning"] = "; ".join(warnings)
    return ds


def write_campaign(runs: list[RunFiles], out_path: str | Path, control: str | None = None,
                   reach_time: float = 10.0) -> xr.Dataset:
    """Build the campaign dataset and write it atomically to ``out_path``."""
    ds = campaign(runs, control, reach_time)
    write_dataset(ds, out_path)
    return ds
