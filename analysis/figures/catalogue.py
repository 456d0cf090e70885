"""Which of the study's figures a campaign plan can draw, what each needs, and `make`.

A plan is a table with ``run_id``, ``h_b_mm``, ``tau_y_b`` (config/plans/*.tsv, the
control included). A figure whose runs are absent from the plan is not drawn: it is listed
with the reason (`skipped`), so the report can say so, never drawn empty.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

# the study's showcase cases (science.md section 7), as (h_b [mm], tau_y_b [Pa])
SHOWCASE = ((0.0, None), (6.0, 18.0), (6.0, 58.0), (18.0, 118.0), (30.0, 98.0),
            (30.0, 118.0))
PROFILE_DEPTHS_MM = (3.0, 12.0, 30.0)
SNAPSHOT_FIELDS = ("phase", "u", "normal_stress", "yield_ratio")
PHASE_QUANTITIES = ("regime", "reach", "bed_momentum", "moving_volume")


@dataclass(frozen=True)
class FigureSpec:
    """One figure: its name (file stem), caption family, report category, and inputs.

    ``inputs`` maps a role to run ids: ``campaign`` (no runs: the campaign dataset),
    ``frames`` (runs whose frames.nc it reads), ``record`` (runs whose run.json it reads).
    """

    name: str
    family: str
    category: str
    inputs: dict = field(default_factory=dict)
    ext: str = "png"
    options: dict = field(default_factory=dict)


def _control(plan: pd.DataFrame) -> str | None:
    zero = plan[plan["h_b_mm"] == 0]["run_id"].tolist()
    if not zero:
        return None
    return "control" if "control" in zero else zero[0]


def showcase_runs(plan: pd.DataFrame, most: int = 6) -> list[str]:
    """The plan's runs among the study's showcase cases, else its first ``most`` runs."""
    picked = []
    for h, tau in SHOWCASE:
        m = plan[np.isclose(plan["h_b_mm"], h)
                 & (True if tau is None else np.isclose(plan["tau_y_b"], tau))]
        if len(m):
            picked.append(m["run_id"].iloc[0])
    picked = list(dict.fromkeys(picked))
    if len(picked) <= (1 if _control(plan) else 0):
        picked = plan["run_id"].tolist()[:most]
    return picked


def catalogue(plan: pd.DataFrame, sensitivity: bool = False
              ) -> tuple[list[FigureSpec], dict[str, str]]:
    """The figures ``plan`` can draw, and the skipped ones with the reason.

    Parameters
    ----------
    plan
        The campaign plan (control included).
    sensitivity
        Whether sensitivity-study runs (science.md section 6) are part of the campaign.
    """
    plan = plan.reset_index(drop=True)
    ctrl = _control(plan)
    beds = plan[plan["h_b_mm"] > 0]
    specs: list[FigureSpec] = []
    skipped: dict[str, str] = {}
    if ctrl is not None:
        specs.append(FigureSpec("rheology", "rheology", "Material",
                                {"record": [ctrl]}))
        specs.append(FigureSpec("profile_development", "profile_development", "Profiles",
                                {"frames": [ctrl]}))
    else:
        for name in ("rheology", "profile_development"):
            skipped[name] = "the plan has no control run (h_b = 0)"
    if len(beds):
        specs += [FigureSpec("flow_front", "flow_front", "Fronts", {"campaign": []}),
                  FigureSpec("fronts", "fronts", "Fronts", {"campaign": []}),
                  FigureSpec("momentum", "momentum", "Momentum and entrainment",
                             {"campaign": []}),
                  FigureSpec("entrainment", "entrainment", "Momentum and entrainment",
                             {"campaign": []})]
    else:
        for name in ("flow_front", "fronts", "momentum", "entrainment"):
            skipped[name] = "the plan has no mobile-bed run (h_b > 0)"
    depths = [d for d in PROFILE_DEPTHS_MM if np.isclose(beds["h_b_mm"], d).any()]
    if depths:
        specs.append(FigureSpec("profiles", "profiles", "Profiles", {"campaign": []},
                                options={"depths": [d / 1000 for d in depths]}))
    else:
        skipped["profiles"] = ("the plan has no bed of the study's profile depths "
                               f"{', '.join(f'{d:g}' for d in PROFILE_DEPTHS_MM)} mm")
    shows = showcase_runs(plan)
    for f in SNAPSHOT_FIELDS:
        specs.append(FigureSpec(f"snapshots_{f}", "snapshots", "Snapshots",
                                {"frames": shows}, options={"field": f}))
    for r in shows:
        specs.append(FigureSpec(f"animation_{r}", "animation", "Animations",
                                {"frames": [r]}, ext="gif"))
    if len(beds) >= 3:
        for q in PHASE_QUANTITIES:
            specs.append(FigureSpec(f"phase_{q}", "phase_diagram", "Phase diagrams",
                                    {"campaign": []}, options={"quantity": q}))
    else:
        for q in PHASE_QUANTITIES:
            skipped[f"phase_{q}"] = (f"{len(beds)} mobile-bed run(s) in the plan: a phase "
                                     "diagram needs at least 3 to interpolate")
    if not sensitivity:
        skipped["sensitivity"] = ("the sensitivity study (science.md section 6) is its "
                                  "own target: snakemake --workflow-profile "
                                  "workflow/profiles/default --cores 2 sensitivity, then "
                                  "snakemake --report results/sensitivity.html sensitivity")
    return specs, skipped


def _label(frames: xr.Dataset) -> str:
    cfg = json.loads(frames.attrs["run_config"])
    h = float(cfg["scene"].get("bed_depth", 0.0))
    if h == 0:
        return "control"
    return f"h_b {1000 * h:.3g} mm, tau {cfg['phases'][1]['tau_y']:.3g} Pa"


def make(spec: FigureSpec, out: str | Path, campaign: str | Path | None = None,
         frames: dict[str, str | Path] | None = None,
         records: dict[str, str | Path] | None = None, plan: pd.DataFrame | None = None,
         resolution: str | None = None) -> Path:
    """Draw ``spec`` from its input files and save it to ``out`` (written atomically)."""
    from . import (
        animations,
        fronts,
        phase_diagrams,
        profiles,
        rheology,
        save_figure,
        snapshots,
        transfer,
    )

    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    frames = frames or {}
    if spec.family == "animation":
        (run,) = spec.inputs["frames"]
        with xr.open_dataset(frames[run], decode_timedelta=False) as fr:
            animations.animate_run(fr.load(), out, label=f"{run} ({_label(fr)})",
                                   resolution=resolution)
        return out
    fig = None
    if spec.family == "rheology":
        (run,) = spec.inputs["record"]
        rec = json.loads(Path(records[run]).read_text())
        phases = [dict(rec["config"]["phases"][0])]
        bed = dict(rec["config"]["phases"][1]) if len(rec["config"]["phases"]) > 1 else None
        taus = sorted(plan.loc[plan["h_b_mm"] > 0, "tau_y_b"]) if plan is not None else []
        if bed is not None and taus:
            for tau in sorted({taus[0], taus[-1]}):
                phases.append({**bed, "tau_y": float(tau), "name": "bed"})
        c0 = (rec.get("sound_speed") or {}).get("c0", rec["config"]["numerics"]["c0"])
        attrs = {"dp": rec["config"]["numerics"]["dp"], "c0": c0,
                 "mu_reg_surge": phases[0]["mu_reg"]}
        fig = rheology.rheology_figure(phases, attrs, resolution)
    elif spec.family == "profile_development":
        (run,) = spec.inputs["frames"]
        with xr.open_dataset(frames[run], decode_timedelta=False) as fr:
            fig = profiles.profile_development(fr.load(), resolution=resolution)
    elif spec.family == "snapshots":
        runs = []
        for r in spec.inputs["frames"]:
            fr = xr.load_dataset(frames[r], decode_timedelta=False)
            runs.append((f"{r}\n{_label(fr)}", fr))
        fig = snapshots.snapshot_figure(runs, spec.options["field"], resolution=resolution)
    else:
        with xr.open_dataset(campaign, decode_timedelta=False) as c:
            ds = c.load()
        if spec.family == "flow_front":
            fig = fronts.flow_front_figure(ds, resolution=resolution)
        elif spec.family == "fronts":
            fig = fronts.surge_flow_fronts_figure(ds, resolution=resolution)
        elif spec.family == "profiles":
            fig = profiles.profiles_figure(ds, depths=spec.options["depths"],
                                           resolution=resolution)
        elif spec.family == "momentum":
            fig = transfer.momentum_figure(ds, resolution=resolution)
        elif spec.family == "entrainment":
            fig = transfer.entrainment_figure(ds, resolution=resolution)
        elif spec.family == "phase_diagram":
            fig = phase_diagrams.phase_diagram_figure(ds, spec.options["quantity"],
                                                      resolution=resolution)
        else:
            raise ValueError(f"unknown figure family {spec.family!r}")
    save_figure(fig, out)
    return out


def skipped_html(skipped: dict[str, str], path: str | Path) -> None:
    """A short page listing the figures the plan cannot draw and why."""
    import html
    rows = "".join(f"<li><b>{html.escape(k)}</b>: {html.escape(v)}</li>"
                   for k, v in skipped.items())
    body = (f"<ul>{rows}</ul>" if rows else "<p>Every figure of the study was drawn.</p>")
    Path(path).write_text("<!doctype html><html><head><meta charset='utf-8'>"
                          "<title>Figures not drawn</title></head><body>"
                          "<p>Figures of the study this campaign's plan cannot draw (their "
                          f"runs are not in the plan):</p>{body}</body></html>\n")
