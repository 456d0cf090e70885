"""The Snakemake campaign: dry runs of every plan, config validation, and the smoke plan
end to end (dam break reused, failed runs kept, report built)."""
from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from analysis.figures import catalogue

REPO = Path(__file__).parents[1]
# the campaign plans (the sensitivity plans have their own columns and their own dry-run
# test in tests/test_sensitivity.py)
PLANS = sorted(p for p in (REPO / "config" / "plans").glob("*.tsv")
               if not p.name.startswith("sensitivity"))


def snakemake(workdir: Path, *args: str, extra_config: dict | None = None):
    cmd = [sys.executable, "-m", "snakemake", "-s", str(REPO / "Snakefile"),
           "--directory", str(workdir), "--configfile", str(REPO / "config" / "config.yaml")]
    if extra_config:
        f = workdir / "extra.yaml"
        f.write_text(yaml.safe_dump(extra_config))
        cmd.append(str(f))
    return subprocess.run(cmd + list(args), capture_output=True, text=True, cwd=REPO)


def jobs(out: str) -> dict[str, int]:
    """Job counts from the 'Job stats' table of a (dry) run."""
    lines = out.split("Job stats:")[1].splitlines()
    counts = {}
    for line in lines[3:]:
        parts = line.split()
        if len(parts) != 2 or parts[0] == "total":
            break
        counts[parts[0]] = int(parts[1])
    return counts


def plan_with_control(rows):
    if (rows["h_b_mm"] == 0).any():
        return rows
    return pd.concat([pd.DataFrame([{"run_id": "control", "h_b_mm": 0.0, "tau_y_b": 1000.0}]),
                      rows], ignore_index=True)


@pytest.mark.parametrize("plan", PLANS, ids=[p.stem for p in PLANS])
def test_dry_run_of_every_plan(tmp_path, plan):
    rows = pd.read_csv(plan, sep="\t", comment="#")
    # a plan without a control gets one (the campaign's numbers are measured against it)
    n = len(rows) + int(not (rows["h_b_mm"] == 0).any())
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={"plan": str(plan)})
    assert r.returncode == 0, r.stderr + r.stdout
    counts = jobs(r.stdout)
    figures = {k: v for k, v in counts.items() if k.startswith("figure")}
    assert {k: v for k, v in counts.items() if k not in figures} == {
        "dambreak": 1, "downstream": n, "diagnostics": n, "campaign": 1, "run_table": 1,
        "all": 1}
    full = catalogue(plan_with_control(rows))[0]
    assert set(figures) == {f"figure_{s.name}" for s in full} | {"figures_skipped"}
    if n > len(rows):
        assert "adding run 'control'" in r.stderr


def test_table_b2_is_the_whole_plan():
    plan = pd.read_csv(REPO / "config" / "plans" / "table_b2.tsv", sep="\t", comment="#")
    assert len(plan) == 81 and plan["run_id"].is_unique
    assert set(plan["h_b_mm"]) == {0, 3, 4, 5, 6, 9, 12, 18, 24, 30, 42}


@pytest.mark.parametrize("bad, key", [({"resolution": "ultra"}, "resolution"),
                                      ({"surge": {"name": "s", "tau_y": 58, "k": -1,
                                                  "n": 0.33, "mu_reg": 1e4}}, "k"),
                                      ({"colour": "red"}, "colour")])
def test_bad_config_stops_before_any_job(tmp_path, bad, key):
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config=bad)
    assert r.returncode != 0
    assert key in (r.stdout + r.stderr)


def test_bad_plan_row_stops_before_any_job(tmp_path):
    plan = tmp_path / "plan.tsv"
    plan.write_text("run_id\th_b_mm\ttau_y_b\nbad\t-3\t58\n")
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={"plan": str(plan)})
    assert r.returncode != 0 and "h_b_mm" in (r.stdout + r.stderr)


SMOKE = {"plan": str(REPO / "config" / "plans" / "smoke.tsv"), "resolution": "smoke",
         "dambreak": {"stop_at_front_x": -0.083, "t_end": 0.1}, "downstream": {"t_end": 0.05}}


@pytest.fixture(scope="module")
def smoke(tmp_path_factory):
    wd = tmp_path_factory.mktemp("smoke")
    r = snakemake(wd, "--workflow-profile", str(REPO / "workflow/profiles/default"),
                  "--cores", "2", extra_config=SMOKE)
    assert r.returncode == 0, r.stderr[-3000:]
    return wd


def test_smoke_outputs_exist_and_open(smoke):
    res = smoke / "results" / "smoke"
    (db,) = res.glob("dambreak-*")
    for d in (db, res / "runs" / "control", res / "runs" / "hb12_tau098"):
        rec = json.loads((d / "run.json").read_text())
        assert rec["status"] == "completed"
        for f in ("frames.nc", "state.nc"):
            with xr.open_dataset(d / f) as ds:
                assert ds.sizes["particle"] > 0
    table = pd.read_csv(res / "run_table.tsv", sep="\t")
    assert list(table["run_id"]) == ["dambreak", "control", "hb12_tau098"]
    with xr.open_dataset(res / "runs" / "hb12_tau098" / "frames.nc") as ds:
        assert (ds["phase"] == 1).sum() > 0              # the bed was added
        assert float(ds["t_segment"][0]) == 0.0
    for run_id in ("control", "hb12_tau098"):
        with xr.open_dataset(res / "runs" / run_id / "diagnostics.nc",
                             decode_timedelta=False) as ds:
            assert ds.sizes["time"] >= 2 and float(ds["x_front_flow"][0]) < 0.0
    with xr.open_dataset(res / "campaign.nc", decode_timedelta=False) as ds:
        assert list(ds["run"].values) == ["control", "hb12_tau098"]
        assert ds.attrs["control"] == "control"
        assert np.isfinite(float(ds["G_s"].sel(run="hb12_tau098")))
        assert set(ds["status"].values) == {"completed"}
    assert {"G_s", "G_d", "Gamma", "regime", "regime_confidence"} <= set(table.columns)
    figs = res / "figures"
    for spec in catalogue(pd.read_csv(SMOKE["plan"], sep="\t", comment="#"))[0]:
        f = figs / f"{spec.name}.{spec.ext}"
        assert f.stat().st_size > 5_000, f
    notes = (figs / "skipped.html").read_text()
    assert "phase_regime" in notes and "at least 3" in notes


def test_bed_changes_and_new_rows_reuse_the_dam_break(smoke):
    plan = smoke / "plan2.tsv"
    plan.write_text("run_id\th_b_mm\ttau_y_b\ncontrol\t0\t1000\nhb12_tau098\t12\t98\n"
                    "hb30_tau118\t30\t118\n")
    bed = {"name": "bed", "rho0": 1000.0, "k": 20.0, "n": 0.33, "mu_reg": 1e4}
    r = snakemake(smoke, "-n", "--cores", "2", extra_config={**SMOKE, "plan": str(plan),
                                                             "bed": bed})
    assert r.returncode == 0, r.stderr
    counts = jobs(r.stdout)
    assert "dambreak" not in counts and counts["downstream"] == 3
    assert counts["diagnostics"] == 3 and counts["campaign"] == 1


def test_the_dam_break_adopts_its_calibrations_verification_run(smoke, tmp_path):
    # rule calibrate's verification run is the dam break of the run file with the
    # calibrated gate: the dambreak job of that run file takes it (linked) instead of
    # running it again; here the smoke campaign's own dam break stands in for it
    import shutil
    (db,) = (smoke / "results" / "smoke").glob("dambreak-*")
    verify = tmp_path / "results" / "smoke" / "calibration" / "verify"
    verify.mkdir(parents=True)
    for f in ("run.json", "state.nc", "frames.nc"):
        shutil.copy2(db / f, verify / f)
    r = snakemake(tmp_path, "--cores", "2", f"results/smoke/{db.name}/state.nc",
                  extra_config=SMOKE)
    assert r.returncode == 0, r.stderr[-3000:]
    out = tmp_path / "results" / "smoke" / db.name
    rec = json.loads((out / "run.json").read_text())
    assert rec["adopted_from"] == "results/smoke/calibration/verify"
    assert rec["status"] == "completed"
    assert (out / "frames.nc").stat().st_ino == (verify / "frames.nc").stat().st_ino
    assert "adopted" in (tmp_path / "results" / "logs" / "smoke" / f"{db.name}.log").read_text()


def test_failed_run_is_kept_in_the_table(smoke, tmp_path):
    # a run whose time step collapses (dt_min above any step) is recorded as failed and
    # listed with its guard; the campaign completes
    from analysis.runs import run_table
    res = smoke / "results" / "smoke"
    (db,) = res.glob("dambreak-*")
    rec = json.loads((res / "runs" / "control" / "run.json").read_text())
    rec.update(status="failed", failure={"guard": "time step collapse", "time": 0.12,
                                         "particle": -1, "message": "dt below dt_min"})
    bad = tmp_path / "bad" / "run.json"
    bad.parent.mkdir()
    bad.write_text(json.dumps(rec))
    table = run_table(db / "run.json", [res / "runs" / "control" / "run.json", bad])
    row = table.iloc[-1]
    assert row["status"] == "failed" and "time step collapse at t = 0.12 s" in row["reason"]


def test_edited_config_reruns_over_a_stale_checkpoint(smoke, tmp_path):
    """A downstream job killed with a checkpoint, then the config edited: rerunning
    Snakemake sets the checkpoint aside (renamed, the reason in the job's log and in
    run.json) and runs the job afresh; no checkpoint has to be found and deleted."""
    import shutil

    from sph.io import read_state, write_state
    wd = tmp_path / "wd"
    shutil.copytree(smoke, wd, symlinks=True)        # the other tests keep their results
    run = wd / "results" / "smoke" / "runs" / "control"
    old = json.loads((run / "run.json").read_text())["config"]
    pa, t, steps, _ = read_state(run / "state.nc")
    write_state(run / "checkpoint.nc", pa, t, steps, old, {"frames_written": 1},
                slot_order=True)
    edited = {**SMOKE, "downstream": {"t_end": 0.04}}
    r = snakemake(wd, "--workflow-profile", str(REPO / "workflow/profiles/default"),
                  "--cores", "1", "results/smoke/runs/control/run.json", extra_config=edited)
    assert r.returncode == 0, r.stderr[-3000:]
    rec = json.loads((run / "run.json").read_text())
    assert rec["status"] == "completed" and rec["resumed_at"] is None
    assert rec["time"] - rec["segment_start"] == pytest.approx(0.04)
    reason = rec["checkpoint_set_aside"]["reason"]
    assert "another run file" in reason and "time.t_end (0.05 in the checkpoint" in reason
    assert not (run / "checkpoint.nc").exists() and len(list(run.glob("checkpoint.stale-*")))
    log = (wd / "results" / "logs" / "smoke" / "control.log").read_text()
    assert "set aside as checkpoint.stale-" in log


def test_report_builds(smoke):
    r = snakemake(smoke, "--report", str(smoke / "results" / "report.html"), extra_config=SMOKE)
    assert r.returncode == 0, r.stderr[-3000:]
    html = (smoke / "results" / "report.html").read_text(errors="replace")
    assert len(html) > 10_000
    for item in ("rheology.png", "snapshots_phase.png", "animation_control.gif",
                 "skipped.html", "run_table.html"):
        assert item in html, item


def test_backend_reaches_every_simulation_rule(tmp_path):
    """``--config backend=cuda``: one GPU per simulation job (dry run), and the run files
    carry ``backend: cuda``; here (no GPU) the dam break then stops at once with the
    reason, and its run file is kept (``--keep-incomplete``) to be read. The default
    (cpu) requests no GPU and leaves the run files as they were."""
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={**SMOKE})
    assert r.returncode == 0, r.stderr + r.stdout
    assert "gpu=1" not in r.stdout and "gpu=0" in r.stdout
    r = snakemake(tmp_path, "-n", "--cores", "2", "sensitivity",
                  extra_config={**SMOKE, "backend": "cuda"})
    assert r.returncode == 0, r.stderr + r.stdout
    blocks = r.stdout.split("\nrule ")[1:]
    sims = [b for b in blocks if b.split(":")[0] in ("dambreak", "downstream",
                                                      "sensitivity_run",
                                                      "sensitivity_film_run")]
    assert sims and all("gpu=1" in b for b in sims)
    assert all("gpu=1" not in b for b in blocks if b not in sims)
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={**SMOKE, "backend": "cuda"})
    assert {"dambreak", "downstream"} <= set(jobs(r.stdout))
    assert all("gpu=1" in b for b in r.stdout.split("\nrule ")[1:]
               if b.split(":")[0] in ("dambreak", "downstream"))
    from sph.cuda import BackendUnavailable, require
    try:
        require()
        pytest.skip("a CUDA GPU is available here: the dam break would run")
    except BackendUnavailable:
        pass
    r = snakemake(tmp_path, "--cores", "1", "--keep-incomplete", "--until", "dambreak",
                  extra_config={**SMOKE, "backend": "cuda"})
    assert r.returncode != 0
    (runfile,) = (tmp_path / "results" / "smoke").glob("dambreak-*/run.yaml")
    assert yaml.safe_load(runfile.read_text())["backend"] == "cuda"
    (log,) = (tmp_path / "results" / "logs" / "smoke").glob("dambreak-*.log")
    log = log.read_text()
    assert "backend 'cuda'" in r.stderr + log


def _table(tmp_path, presets=("coarse", "medium", "fine")):
    """A calibration table with a gate for each of ``presets``."""
    from sph.calibrate import TABLE_COLUMNS, TABLE_HEADER
    f = tmp_path / "calibration.tsv"
    f.write_text(TABLE_HEADER + "\t".join(TABLE_COLUMNS) + "\n" + "".join(
        f"{p}\t{-1.26 - 0.01 * k}" + "\t" * (len(TABLE_COLUMNS) - 2) + "\n"
        for k, p in enumerate(presets)))
    return str(f)


def _priorities(out: str, rule: str) -> dict[str, float]:
    """The priority of each of a dry run's jobs of ``rule``, by output folder."""
    found = {}
    for b in out.split("\nrule ")[1:]:
        if b.split(":")[0] == rule:
            lines = [ln.strip() for ln in b.splitlines()]
            out_line = next(ln for ln in lines if ln.startswith("output:"))
            pri = [ln for ln in lines if ln.startswith("priority:")]
            found[out_line.split("output:")[1].split(",")[0].strip().rsplit("/", 1)[0]] = (
                float(pri[0].split(":")[1]) if pri else 0.0)
    return found


def _folders(out: str, rule: str) -> list[str]:
    """The output folders of a dry run's jobs of ``rule``."""
    return sorted(_priorities(out, rule))


def test_dam_breaks_start_first_then_the_longest_downstream_jobs(tmp_path):
    # on one machine every dam break (two threads) runs before any downstream job, and the
    # downstream jobs start longest first (finer preset, then deeper bed), so the
    # one-thread jobs fill both cores to the end instead of a dam break waiting for two
    # free cores while one bed runs alone (common.smk, SIMULATION_PRIORITY)
    r = snakemake(tmp_path, "-n", "--cores", "2", "convergence",
                  extra_config={"calibration": _table(tmp_path, ("xcoarse", "coarse",
                                                                 "medium"))})
    assert r.returncode == 0, r.stderr + r.stdout
    dambreaks = _priorities(r.stdout, "dambreak")
    runs = _priorities(r.stdout, "downstream")
    assert len(dambreaks) == 3 and len(runs) == 9
    # above the sum of any two downstream jobs: a dam break wins two free cores
    assert min(dambreaks.values()) > 2 * max(runs.values())
    order = sorted(runs, key=runs.get, reverse=True)
    assert order == [f"results/{p}/runs/{i}" for p in ("medium", "coarse", "xcoarse")
                     for i in ("hb30_tau098", "hb12_tau058", "control")]
    # the estimate is the measured cost ratio: medium's control 8 x coarse's (dp^-3)
    assert runs["results/medium/runs/control"] == pytest.approx(
        8 * runs["results/coarse/runs/control"])
    # the calibration, too, runs before downstream jobs
    r = snakemake(tmp_path, "-n", "--cores", "2", "results/medium/calibration/calibration.json")
    assert r.returncode == 0, r.stderr + r.stdout
    assert _priorities(r.stdout, "calibrate")["results/medium/calibration"] == max(
        dambreaks.values())


def test_resolution_auto_resolves_every_bed(tmp_path):
    # auto: each row at the coarsest preset with >= 3 particles across its bed (3 mm at
    # fine, 6 mm at medium, 12 mm at coarse), one dam break and one control per preset
    # used, each preset with its own gate; a row's own resolution column wins
    plan = tmp_path / "plan.tsv"
    plan.write_text("run_id\th_b_mm\ttau_y_b\tresolution\ncontrol\t0\t1000\t\n"
                    "hb03_tau018\t3\t18\t\nhb06_tau058\t6\t58\t\nhb12_tau098\t12\t98\t\n"
                    "hb30_tau098\t30\t98\tmedium\n")
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={
        "plan": str(plan), "resolution": "auto", "calibration": _table(tmp_path)})
    assert r.returncode == 0, r.stderr + r.stdout
    counts = jobs(r.stdout)
    assert counts["dambreak"] == 3 and counts["downstream"] == 7 and counts["campaign"] == 1
    assert _folders(r.stdout, "downstream") == sorted([
        "results/coarse/runs/control", "results/coarse/runs/hb12_tau098",
        "results/medium/runs/control", "results/medium/runs/hb06_tau058",
        "results/medium/runs/hb30_tau098", "results/fine/runs/control",
        "results/fine/runs/hb03_tau018"])
    assert "results/auto/campaign.nc" in r.stdout
    # each preset's gate from the table: the fine dam break starts from its own
    (fine,) = [b for b in r.stdout.split("\nrule ")[1:] if b.startswith("dambreak:")
               and "results/fine/" in b]
    assert "res=fine" in fine


def test_a_gate_calibrated_for_another_dam_break_is_warned_of(tmp_path):
    # a row whose dam-break digest is not the preset's (its numerics edited since the
    # calibration): the campaign still runs, with a warning naming the preset and the
    # rule that recalibrates it; the repository's own table matches its presets
    from sph.calibrate import TABLE_COLUMNS, TABLE_HEADER
    f = tmp_path / "calibration.tsv"
    cells = {"preset": "coarse", "x_gate": "-1.116", "dambreak_digest": "0123456789ab"}
    f.write_text(TABLE_HEADER + "\t".join(TABLE_COLUMNS) + "\n" +
                 "\t".join(cells.get(c, "") for c in TABLE_COLUMNS) + "\n")
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={"calibration": str(f)})
    assert r.returncode == 0, r.stderr + r.stdout
    assert "warning: the x_gate of preset 'coarse'" in r.stderr
    assert "results/coarse/calibration/calibration.json" in r.stderr
    r = snakemake(tmp_path, "-n", "--cores", "2")
    assert r.returncode == 0, r.stderr + r.stdout
    assert "warning: the x_gate" not in r.stderr


def test_every_gate_of_the_repository_fits_its_presets_dam_break(tmp_path):
    # each row of config/calibration.tsv with a digest was calibrated for the dam break
    # its preset runs now: an edited preset, or a new numerics key that enters every
    # resolved run file (numerics.wall_hold did, 2026-12-24), fails here rather than as a
    # warning in a user's campaign; the convergence target's presets are checked too,
    # the stale row of one of them warned of
    # (and so does each numerics override's row, under its override)
    from sph.calibrate import _table_rows, read_calibration_table
    table = REPO / "config" / "calibration.tsv"
    presets = sorted(p for p, r in read_calibration_table(table).items()
                     if r.get("dambreak_digest"))
    assert {"xcoarse", "coarse", "medium", "fine"} <= set(presets)
    conv = {"plan": "config/plans/convergence.tsv", "presets": presets}
    r = snakemake(tmp_path, "-n", "--cores", "2", "convergence",
                  extra_config={"convergence": conv})
    assert r.returncode == 0, r.stderr + r.stdout
    assert "warning: the x_gate" not in r.stderr
    for key in sorted({r["numerics"] for r in _table_rows(table)} - {""}):
        over = json.loads(key)
        rows = read_calibration_table(table, over)
        if "coarse" not in rows:   # the default campaign's preset needs its gate
            continue
        conv = {"plan": "config/plans/convergence.tsv",
                "presets": sorted(p for p, r in rows.items() if r.get("dambreak_digest"))}
        r = snakemake(tmp_path, "-n", "--cores", "2", "convergence",
                      extra_config={"convergence": conv, "numerics": over})
        assert r.returncode == 0, r.stderr + r.stdout
        assert "warning: the x_gate" not in r.stderr, key
    stale = tmp_path / "calibration.tsv"
    stale.write_text(table.read_text().replace(
        read_calibration_table(table)["medium"]["dambreak_digest"], "0123456789ab"))
    r = snakemake(tmp_path, "-n", "--cores", "2", "convergence",
                  extra_config={"convergence": conv, "calibration": str(stale)})
    assert r.returncode == 0, r.stderr + r.stdout
    assert "warning: the x_gate of preset 'medium'" in r.stderr
    assert r.stderr.count("warning: the x_gate") == 1


def test_a_preset_without_a_gate_is_refused_with_the_way_to_calibrate(tmp_path):
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={
        "resolution": "medium", "calibration": _table(tmp_path, ("coarse",))})
    assert r.returncode != 0
    err = r.stdout + r.stderr
    assert "no calibrated x_gate for preset 'medium'" in err
    assert "results/medium/calibration/calibration.json" in err
    # a number for x_gate needs no table
    flume = {"x_gate": -1.26, "reservoir_length": 0.40, "reservoir_area": 0.05,
             "bed_length": 0.30, "runout_length": 0.30}
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={
        "resolution": "medium", "calibration": _table(tmp_path, ("coarse",)),
        "flume": flume})
    assert r.returncode == 0, r.stderr


def test_a_numerics_override_reaches_the_dam_break_with_its_own_gate(tmp_path):
    # config numerics (config/numerics/antuono.yaml): merged over the preset's numerics
    # in the dam break's run file, which starts from the preset's calibration row for
    # that override, not from the preset's own; without such a row the campaign is
    # refused with the way to calibrate, while the calibration target itself builds; a
    # bad key is refused before any job
    from sph.calibrate import TABLE_COLUMNS, TABLE_HEADER, numerics_key
    over = {"density_diffusion_scheme": "antuono"}
    table = tmp_path / "calibration.tsv"

    def write(rows):
        table.write_text(TABLE_HEADER + "\t".join(TABLE_COLUMNS) + "\n" + "".join(
            "\t".join({"preset": "smoke", "numerics": k, "x_gate": g}.get(c, "")
                      for c in TABLE_COLUMNS) + "\n" for k, g in rows))

    write([("", "-1.28"), (numerics_key(over), "-1.304")])
    cfg = {**SMOKE, "dambreak": {"stop_at_front_x": -0.083, "t_end": 0.01},
           "numerics": over, "calibration": str(table)}
    r = snakemake(tmp_path, "--cores", "1", "--until", "dambreak", extra_config=cfg)
    assert r.returncode == 0, r.stderr[-3000:]
    (runfile,) = (tmp_path / "results" / "smoke").glob("dambreak-*/run.yaml")
    run = yaml.safe_load(runfile.read_text())
    assert run["numerics"]["density_diffusion_scheme"] == "antuono"
    assert run["numerics"]["dp"] == 0.008 and run["scene"]["x_gate"] == -1.304
    write([("", "-1.28")])
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config=cfg)
    assert r.returncode != 0
    err = r.stdout + r.stderr
    assert "no calibrated x_gate for preset 'smoke' under numerics" in err
    assert "results/smoke/calibration/calibration.json" in err
    r = snakemake(tmp_path, "-n", "--cores", "2", "results/smoke/calibration/calibration.json",
                  extra_config=cfg)
    assert r.returncode == 0, r.stderr + r.stdout
    assert jobs(r.stdout) == {"calibrate": 1}
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={
        **cfg, "numerics": {"density_diffusion_scheme": "bogus"}})
    assert r.returncode != 0 and "density_diffusion_scheme" in r.stdout + r.stderr


def test_auto_refuses_a_bed_no_preset_resolves(tmp_path):
    plan = tmp_path / "plan.tsv"
    plan.write_text("run_id\th_b_mm\ttau_y_b\nhb02_tau018\t2\t18\n")
    r = snakemake(tmp_path, "-n", "--cores", "2", extra_config={
        "plan": str(plan), "resolution": "auto", "calibration": _table(tmp_path)})
    assert r.returncode != 0
    assert "hb02_tau018" in r.stderr + r.stdout and "3 particles across" in r.stderr + r.stdout


def test_convergence_target_runs_its_plan_at_each_preset(tmp_path):
    from analysis.figures.convergence import FIGURE_QUANTITIES
    # the default presets: xcoarse, coarse, medium (dp 8, 4, 2 mm: an observed order)
    r = snakemake(tmp_path, "-n", "--cores", "2", "convergence",
                  extra_config={"calibration": _table(tmp_path, ("xcoarse", "coarse",
                                                                 "medium"))})
    assert r.returncode == 0, r.stderr + r.stdout
    counts = jobs(r.stdout)
    assert counts["dambreak"] == 3 and counts["downstream"] == 9
    assert counts["convergence_campaign"] == 3 and counts["convergence_dataset"] == 1
    assert counts["convergence_figure"] == len(FIGURE_QUANTITIES)
    assert _folders(r.stdout, "downstream") == sorted(
        f"results/{p}/runs/{i}" for p in ("xcoarse", "coarse", "medium")
        for i in ("control", "hb30_tau098", "hb12_tau058"))
