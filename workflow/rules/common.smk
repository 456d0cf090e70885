# Configuration, the plan and the run files built from them (wiring only). Before any
# job starts, the config, every plan row and every run file built from them are checked
# with sph's validator (finite numbers, ranges, every offending key named; Snakemake's
# own `validate` lets NaN and infinities through): `check_campaign` at the end.
import hashlib
import json
import sys
from pathlib import Path
from types import SimpleNamespace

import pandas as pd
import yaml
from snakemake.exceptions import WorkflowError

from sph.config import ConfigError, merge, validate_document, validate_plan_rows
from sph.config import validate as validate_run_file

REPO = Path(workflow.basedir)
_SCHEMAS = REPO / "workflow" / "schemas"


def refuse(exc):
    """Stop Snakemake before any job with the refusal's message (no traceback)."""
    raise WorkflowError(str(exc)) from None


try:
    config.update(validate_document(
        config, yaml.safe_load((_SCHEMAS / "config.schema.yaml").read_text()),
        "config (config/config.yaml, --configfile, --config)", "campaign config"))
except ConfigError as exc:
    refuse(exc)


def repo_path(p):
    """A path from the config: absolute, or relative to the repository."""
    p = Path(p)
    return p if p.is_absolute() else REPO / p


from sph.calibrate import CalibrationError, calibrated_gate, gate_mismatch

RES = config["resolution"]
# `resolution: auto` (and a plan row's `resolution: auto`): the coarsest preset of this
# ladder that puts at least MIN_BED_LAYERS particles across the row's bed (science.md:
# a bed thinner than 3 dp is not resolved); the control runs at every preset used
AUTO_PRESETS = list(config["auto_presets"])
MIN_BED_LAYERS = 3
CALIBRATION_TABLE = repo_path(config["calibration"])
# numerics keys merged over every preset's for the flume campaign's runs (dam breaks,
# calibrations, downstream segments; not the sensitivity campaign's own plan rows), e.g.
# --configfile config/numerics/antuono.yaml; each preset's gate is then its
# calibration-table row for this override. None: the presets' own numerics
NUMERICS = dict(config.get("numerics") or {}) or None
_PRESET_CACHE = {}


def preset(name):
    """The resolution preset ``config/presets/<name>.yaml`` (parsed once)."""
    if name not in _PRESET_CACHE:
        f = repo_path(f"config/presets/{name}.yaml")
        if not f.exists():
            refuse(ConfigError("resolution presets", [
                f"preset {name!r}: no config/presets/{name}.yaml"], "resolution"))
        _PRESET_CACHE[name] = yaml.safe_load(f.read_text())
    return _PRESET_CACHE[name]


def auto_preset(h_b_mm, run_id="?"):
    """The coarsest of AUTO_PRESETS with at least MIN_BED_LAYERS particles across a bed of
    ``h_b_mm`` (the first preset for the control)."""
    for name in AUTO_PRESETS:
        if h_b_mm == 0 or h_b_mm / 1000.0 >= MIN_BED_LAYERS * float(
                preset(name)["numerics"]["dp"]) * (1 - 1e-9):
            return name
    finest = AUTO_PRESETS[-1]
    refuse(ConfigError(f"plan {config['plan']}", [
        f"run_id {run_id}: resolution auto: no preset of auto_presets {AUTO_PRESETS} puts "
        f"{MIN_BED_LAYERS} particles across its {h_b_mm:g} mm bed (the finest, {finest}, "
        f"has dp = {1000 * float(preset(finest)['numerics']['dp']):g} mm)"], "plan"))


def read_plan(plan_file):
    """A campaign plan (run_id, h_b_mm, tau_y_b and optional resolution), checked, with a
    control added where it has none, indexed by run_id."""
    plan = pd.read_csv(repo_path(plan_file), sep="\t", comment="#",
                       dtype={"run_id": str, "resolution": str})
    records = [{k: v for k, v in r.items() if not (k == "resolution" and pd.isna(v))}
               for r in plan.to_dict("records")]
    try:
        validate_plan_rows(records, yaml.safe_load((_SCHEMAS / "plan.schema.yaml").read_text()),
                           f"plan {plan_file}")
    except ConfigError as exc:
        refuse(exc)
    if plan["run_id"].duplicated().any():
        raise ValueError(f"plan {plan_file}: duplicate run_id "
                         f"{sorted(set(plan['run_id'][plan['run_id'].duplicated()]))}")
    # every campaign is measured against its control (G_d, Gamma, Fr and the reach come
    # from it): a plan without an immobile-bed row gets one
    if not (plan["h_b_mm"] == 0).any():
        if "control" in set(plan["run_id"]):
            raise ValueError(f"plan {plan_file}: run_id 'control' must have h_b_mm = 0")
        print(f"plan {plan_file} has no control (h_b_mm = 0): adding run 'control'",
              file=sys.stderr)
        plan = pd.concat([pd.DataFrame([{"run_id": "control", "h_b_mm": 0.0,
                                         "tau_y_b": 1000.0}]), plan], ignore_index=True)
    if "resolution" not in plan:
        plan["resolution"] = None
    return plan.set_index("run_id", drop=False)


def control_id(plan):
    """The plan's control run: its h_b = 0 row (the one named control among several)."""
    zero = plan[plan["h_b_mm"] == 0]["run_id"].tolist()
    return "control" if "control" in zero else zero[0]


def campaign_runs(plan, default_res):
    """``[(preset, run_id)]`` of a campaign: each row at its preset (its resolution
    column, else ``default_res``; ``auto`` chosen by bed depth), and the control at every
    preset used, so each run is measured against a control of its own resolution."""
    runs = []
    for r in plan.to_dict("records"):
        res = r["resolution"] if isinstance(r["resolution"], str) else default_res
        runs.append((auto_preset(float(r["h_b_mm"]), r["run_id"]) if res == "auto" else res,
                     r["run_id"]))
    ctrl = control_id(plan)
    for res in dict.fromkeys(res for res, _ in runs):
        if (res, ctrl) not in runs:
            runs.append((res, ctrl))
    return runs


PLAN = read_plan(config["plan"])
RUNS = campaign_runs(PLAN, RES)
# the campaign's run folders by run id (its first preset's for the control)
RUN_DIR = {}
for _res, _rid in RUNS:
    RUN_DIR.setdefault(_rid, f"results/{_res}/runs/{_rid}")
# the convergence target (README "Convergence"): its plan's runs at each of its presets
CONV = config["convergence"]
CONV_PLAN = read_plan(CONV["plan"])
CONV_PRESETS = list(CONV["presets"])
# every run id names one bed in all plans (run folders are shared by run id)
RUN_ROWS = {}
for _plan, _file in ((PLAN, config["plan"]), (CONV_PLAN, CONV["plan"])):
    for _r in _plan.to_dict("records"):
        _old = RUN_ROWS.setdefault(_r["run_id"], _r)
        if (float(_old["h_b_mm"]), float(_old["tau_y_b"])) != (float(_r["h_b_mm"]),
                                                                float(_r["tau_y_b"])):
            raise ValueError(f"run_id {_r['run_id']} of {_file} has another bed than in "
                             f"the other plan: run ids name their bed")
# downstream jobs share the cores: one thread each when there are at least as many runs
# as cores (two one-thread jobs beat one two-thread job after another by 1.2 x, README),
# all cores for a single run
try:
    _CORES = max(1, int(workflow.cores))
except Exception:  # no --cores given (e.g. --report): threads do not matter then
    _CORES = 1
DOWNSTREAM_THREADS = max(1, _CORES // max(1, min(len(RUNS), _CORES)))

# The order jobs start in on one machine (Snakemake's `priority`; on SLURM only the
# order of submission). Every dam break and calibration (two threads) runs before any
# downstream job, then the downstream jobs longest first, so that the one-thread jobs
# fill both cores to the end: otherwise a preset's dam break waits for two free cores
# while a single bed runs on one (27 of the 74 min of the three-preset convergence
# target, 2026-12-25; 53.6 min in this order, the cores 95 % busy against 77 %).
# SIMULATION_PRIORITY is far above any downstream job's: their sum over the cores is
# what a dam break competes with.
SIMULATION_PRIORITY = 1_000_000


def downstream_cost(wildcards):
    """A downstream job's priority: its estimated cost in coarse controls,
    (4 mm / dp)^3 (1 + h_b / 60 mm). Measured 2026-12-25 on one thread (the Antuono
    convergence run): the control 19 / 161 / 1289 s at dp 8 / 4 / 2 mm (0.12 / 1 / 8.0 x
    coarse, as dp^-3), the 12 and 30 mm beds 1.06-1.18 and 1.21-1.65 x their control."""
    dp_mm = 1000.0 * float(preset(wildcards.res)["numerics"]["dp"])
    h_b_mm = float(RUN_ROWS[wildcards.run_id]["h_b_mm"])
    return (4.0 / dp_mm) ** 3 * (1.0 + h_b_mm / 60.0)

wildcard_constraints:
    run_id=r"[A-Za-z0-9_-]+",
    res=r"[a-z]+",
    key=r"[0-9a-f]{8}",


def backend_key():
    """``{"backend": "cuda"}`` for the GPU backend; nothing for the default cpu, so that
    cpu run files (and the dam break's hash) are those of before the key existed."""
    return {"backend": config["backend"]} if config.get("backend", "cpu") != "cpu" else {}


def gpus(wildcards=None):
    """GPUs a simulation job needs: 1 with ``backend: cuda`` (the SLURM profile turns
    the resource ``gpu`` into ``--gpus``), else 0."""
    return 1 if config.get("backend", "cpu") == "cuda" else 0


# the calibration's trial gate where a preset has none yet (any gate will do: the front's
# travel from the gate does not depend on it, sph/calibrate.py)
TRIAL_GATE = -1.26


def flume(res, trial=False):
    """The config's flume keys with the gate of preset ``res``: config/calibration.tsv's
    row for the config's numerics override when ``x_gate: calibrated`` (sph calibrate
    --record writes it), else the number; ``trial``: the calibration's trial gate (the
    row's, else the preset's own row's, else TRIAL_GATE)."""
    f = dict(config["flume"])
    if f.get("x_gate", "calibrated") == "calibrated":
        try:
            f["x_gate"] = calibrated_gate(CALIBRATION_TABLE, res, NUMERICS)
        except CalibrationError as exc:
            if not trial:
                refuse(CalibrationError(f"{exc}; or as a rule: snakemake --cores 2 "
                                        f"results/{res}/calibration/calibration.json "
                                        "with the same config"))
            try:      # a nearby start: the gate of the preset's own numerics
                f["x_gate"] = calibrated_gate(CALIBRATION_TABLE, res)
            except CalibrationError:
                f["x_gate"] = TRIAL_GATE
    return f


def _base_run(name, res, bed_depth, phases, time, trial=False):
    return {
        **backend_key(),
        "name": name,
        "scene": {"type": "flume", **flume(res, trial), "bed_depth": bed_depth},
        "phases": phases,
        "gravity": dict(config["gravity"]),
        "numerics": merge(preset(res)["numerics"], NUMERICS or {}),
        "time": {"output_interval": config["output_interval"], **time},
    }


def dambreak_run(res, trial=False):
    """The dam-break segment's run file at preset ``res``: surge, geometry, resolution;
    no bed (``trial``: from the calibration's trial gate, `flume`)."""
    return _base_run(f"dambreak-{res}", res, 0.0, [dict(config["surge"])],
                     dict(config["dambreak"]), trial)


# one dam break per (resolution, surge material, geometry, numerics): its folder is
# named by a hash of its run file, so bed parameters and plan rows never touch it
_DAMBREAK = {}


def dambreak_dir(res):
    """``results/<res>/dambreak-<hash of its run file>``."""
    if res not in _DAMBREAK:
        _DAMBREAK[res] = (f"results/{res}/dambreak-" + hashlib.sha1(json.dumps(
            dambreak_run(res), sort_keys=True).encode()).hexdigest()[:8])
    return _DAMBREAK[res]


def downstream_run(wildcards, trial=False):
    """A downstream segment's run file: the dam break's plus the plan row's bed
    (``trial``: from the calibration's trial gate, `flume`)."""
    row = RUN_ROWS[wildcards.run_id]
    bed = {**config["bed"], "tau_y": float(row["tau_y_b"])}
    bed.setdefault("name", "bed")
    time = dict(config["downstream"])
    restart = time.pop("restart", None)     # the run file's own key, not time's
    run = _base_run(f"{wildcards.run_id}-{wildcards.res}", wildcards.res,
                    float(row["h_b_mm"]) / 1000.0, [dict(config["surge"]), bed], time,
                    trial)
    if restart:
        run["restart"] = dict(restart)
    return run


def check_run_files(plan_file, rows, run_file):
    """Every plan row's run file must pass sph's run-file checks (``run_file(row)``
    builds it): a bad row is named before any job starts, not when its job runs."""
    problems = []
    for row in rows:
        try:
            validate_run_file(run_file(row), f"the run file of {row['run_id']}")
        except ConfigError as exc:
            problems += [f"run_id {row['run_id']}: {p}" for p in exc.problems]
        except ValueError as exc:   # a cell the run file cannot take (float("abc"))
            problems.append(f"run_id {row['run_id']}: cannot build its run file ({exc})")
    if problems:
        refuse(ConfigError(f"plan {plan_file}", problems, "plan (its run files)"))


def warn_of_gate_mismatch(res):
    """Warn when preset ``res``'s calibrated gate was calibrated for another dam break
    (its numerics edited since, or a new numerics key): `sph.calibrate.gate_mismatch`."""
    if config["flume"].get("x_gate", "calibrated") == "calibrated":
        why = gate_mismatch(CALIBRATION_TABLE, res,
                            validate_run_file(dambreak_run(res, trial=True)), NUMERICS)
        if why:
            under = (f" (its row for numerics {json.dumps(NUMERICS, sort_keys=True)}; "
                     "with the same config)") if NUMERICS else ""
            print(f"warning: {why}: snakemake --cores 2 --force "
                  f"results/{res}/calibration/calibration.json{under}", file=sys.stderr)


# (checked from the trial gate where a preset has no calibrated one: its calibration
# target must still build; a job that needs the gate is refused, `flume`)
for _res in dict.fromkeys(res for res, _ in RUNS):
    try:
        validate_run_file(dambreak_run(_res, trial=True), "the dam-break segment's run "
                          "file (scene: the config's flume; phases: surge; numerics: "
                          f"config/presets/{_res}.yaml and the config's numerics; time: "
                          "dambreak)")
    except ConfigError as exc:
        refuse(exc)
    warn_of_gate_mismatch(_res)
# the convergence target's presets too (one without a gate is refused only when the
# target is built, by its dam break's run file; gate_mismatch: None without a row)
for _res in dict.fromkeys(CONV_PRESETS):
    if _res not in {res for res, _ in RUNS}:
        warn_of_gate_mismatch(_res)
# (scene.bed_depth: h_b_mm; phases.1: the config's bed with tau_y_b; time: downstream)
_RUN_RES = dict((rid, res) for res, rid in reversed(RUNS))
check_run_files(config["plan"], PLAN.to_dict("records"),
                lambda row: downstream_run(SimpleNamespace(run_id=row["run_id"],
                                                           res=_RUN_RES[row["run_id"]]),
                                           trial=True))
