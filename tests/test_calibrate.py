"""`sph calibrate` (sph/calibrate.py): x_gate from one trial run of the dam break.

The physical claim it rests on: upstream of the bed the flume is a plain floor, so the
front's travel from the gate does not depend on where the gate is. The end-to-end test
checks it (two trials from gates 0.16 m apart calibrate to the same gate) and that the
calibrated gate gives the observed arrival (the verification run)."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from sph.calibrate import (
    TABLE_COLUMNS,
    TABLE_HEADER,
    CalibrationError,
    arrival_observation,
    calibrated_gate,
    crossing_time,
    dambreak_digest,
    gate_for_arrival,
    gate_mismatch,
    read_calibration_table,
    read_observations,
    record_calibration,
)
from sph.cli import main

REPO = Path(__file__).resolve().parents[1]


def test_the_study_arrival_is_read_from_the_observations_table():
    rows = read_observations(REPO / "config" / "observations.tsv")
    obs = arrival_observation(rows)
    assert (obs["t_s"], obs["x_m"], obs["t_tolerance_s"]) == (2.4, -0.083, 0.1)
    control = [r for r in rows if r["quantity"] == "control_front"]
    assert [r["t_s"] for r in control] == [2.0, 4.0, 8.0]
    assert all(r["clock"] == "segment" for r in control)


def test_bad_observations_are_refused_with_the_reason(tmp_path):
    p = tmp_path / "obs.tsv"
    p.write_text("quantity\tclock\tt_s\tx_m\tt_tolerance_s\tsource\n"
                 "dambreak_arrival\tsegment\t2.4\t-0.083\t0.1\tx\n")
    with pytest.raises(CalibrationError, match="gate clock"):
        arrival_observation(read_observations(p))
    p.write_text("quantity\tclock\tt_s\n")
    with pytest.raises(CalibrationError, match="columns must include"):
        read_observations(p)
    p.write_text("quantity\tclock\tt_s\tx_m\tt_tolerance_s\tsource\n"
                 "dambreak_arrival\twall\t2.4\t-0.083\t0.1\tx\n")
    with pytest.raises(CalibrationError, match="allowed gate, segment"):
        read_observations(p)


def test_gate_from_a_known_front_path():
    # front travelling D = 0.3 t from the gate: at 2 s it is 0.6 m downstream, so the
    # gate for x = -0.083 m at 2 s is -0.683 m, rounded to the 4 mm lattice: -0.684 m
    t = np.linspace(0.0, 3.0, 151)
    gate, travel, speed = gate_for_arrival(t, 0.3 * t, 2.0, -0.083, 0.004)
    assert gate == pytest.approx(-0.684, abs=1e-12)
    assert travel == pytest.approx(0.6) and speed == pytest.approx(0.3)
    assert crossing_time(t, -0.684 + 0.3 * t, -0.083) == pytest.approx(2.00333, abs=1e-4)
    assert np.isnan(crossing_time(t, 0.0 * t - 1.0, -0.083))
    with pytest.raises(CalibrationError, match="not the target time"):
        gate_for_arrival(t, 0.3 * t, 3.5, -0.083, 0.004)
    # the gate as it is written down (a restart's run file must repeat it exactly):
    # -282 x 0.004 is -1.1280000000000001 in floating point, the gate -1.128
    assert -282 * 0.004 != -1.128
    gate, _, _ = gate_for_arrival(t, 1.045 / 2.0 * t, 2.0, -0.083, 0.004)
    assert gate == -1.128


def _dambreak(tmp_path, x_gate, stop=-0.083):
    f = tmp_path / f"db{x_gate}.yaml"
    f.write_text(f"preset: {REPO / 'config/presets/smoke.yaml'}\n"
                 f"scene: {{type: flume, x_gate: {x_gate}, bed_depth: 0.0}}\n"
                 "phases:\n  - {name: surge, rho0: 1000.0, tau_y: 58.0, k: 35.0, n: 0.33, "
                 "mu_reg: 10000.0}\n"
                 "gravity: {g: 9.81, slope_deg: 20.0}\n"
                 f"time: {{t_end: 5.0, output_interval: 0.05, stop_at_front_x: {stop}}}\n")
    return f


def test_calibrate_end_to_end_on_the_smoke_flume(tmp_path, capsys):
    # the smoke preset (dp = 8 mm), an observation early in the dam break (the front at
    # x = -0.9 m 0.4 s after release, moving 1.4 m/s: the lattice rounding is 3 ms)
    obs = tmp_path / "obs.tsv"
    obs.write_text("quantity\tclock\tt_s\tx_m\tt_tolerance_s\tsource\n"
                   "dambreak_arrival\tgate\t0.4\t-0.9\t0.02\ttest\n")
    assert main(["calibrate", str(_dambreak(tmp_path, -1.26)), "-o", str(tmp_path / "a"),
                 "--observations", str(obs), "--threads", "1"]) == 0
    a = json.loads((tmp_path / "a" / "calibration.json").read_text())
    assert "verified" in capsys.readouterr().out
    assert a["verified_within_tolerance"] and abs(a["verified_arrival_s"] - 0.4) < 0.02
    assert a["x_gate"] < a["x_gate_trial"]          # the front was early: move the gate up
    # the verification is the dam break of the run file with the calibrated gate and the
    # observation's stop (its own t_end kept), so a dam-break job of that run file adopts
    # it instead of running it again (workflow/scripts/simulate.py); any other run file
    # (another stop, another gate) does not
    from sph.config import load
    from sph.io import adopt_run, finished_run
    verify = tmp_path / "a" / "verify"
    same = load(_dambreak(tmp_path, a["x_gate"], stop=-0.9))
    rec = finished_run(verify, same)
    assert rec is not None and rec["event_time"] == a["verified_arrival_s"]
    assert finished_run(verify, load(_dambreak(tmp_path, a["x_gate"]))) is None
    assert finished_run(verify, load(_dambreak(tmp_path, a["x_gate_trial"], stop=-0.9))) is None
    adopted = adopt_run(verify, tmp_path / "db", rec)
    assert adopted["adopted_from"] == str(verify)
    for f in ("frames.nc", "state.nc"):       # linked, not copied
        assert (tmp_path / "db" / f).stat().st_ino == (verify / f).stat().st_ino
    assert finished_run(tmp_path / "db", same)["config"] == rec["config"]
    # the same calibration from a gate 0.16 m further downstream: the travel from the
    # gate is the same, so the calibrated gate is too (within one lattice step)
    # (and recorded as the preset's row of a calibration table, which keeps other rows)
    table = tmp_path / "calibration.tsv"
    table.write_text(TABLE_HEADER + "\t".join(TABLE_COLUMNS) + "\n" + "coarse\t-1.26" +
                     "\t" * (len(TABLE_COLUMNS) - 2) + "\n")
    assert main(["calibrate", str(_dambreak(tmp_path, -1.10)), "-o", str(tmp_path / "b"),
                 "--observations", str(obs), "--threads", "1", "--no-verify",
                 "--record", str(table), "--preset", "smoke"]) == 0
    b = json.loads((tmp_path / "b" / "calibration.json").read_text())
    assert abs(b["x_gate"] - a["x_gate"]) <= 0.008 + 1e-12
    assert "verified_arrival_s" not in b
    assert calibrated_gate(table, "smoke") == b["x_gate"]
    assert calibrated_gate(table, "coarse") == -1.26
    rows = read_calibration_table(table)
    assert rows["smoke"]["verified_arrival_s"] == "" and rows["smoke"]["dp"] == "0.008"
    with pytest.raises(CalibrationError, match="no calibrated x_gate for preset 'medium'"):
        calibrated_gate(table, "medium")
    # --record needs --preset (the row it writes)
    assert main(["calibrate", str(_dambreak(tmp_path, -1.10)), "-o", str(tmp_path / "c"),
                 "--record", str(table)]) == 2


def test_calibrate_refuses_a_flume_with_a_bed(tmp_path, capsys):
    f = _dambreak(tmp_path, -1.26)
    f.write_text(f.read_text().replace("bed_depth: 0.0", "bed_depth: 0.012").replace(
        "mu_reg: 10000.0}\n", "mu_reg: 10000.0}\n  - {name: bed, rho0: 1000.0, tau_y: 98.0, "
        "k: 35.0, n: 0.33, mu_reg: 10000.0}\n"))
    assert main(["calibrate", str(f), "-o", str(tmp_path / "c")]) == 2
    assert "bed_depth 0" in capsys.readouterr().err


def test_a_killed_calibration_resumes_and_reuses_its_completed_runs(tmp_path, monkeypatch):
    # `--resume` (and the workflow's rule): the trial run completed before the kill is
    # reused, not rerun, and gives the same gate; a run file changed since is run afresh,
    # and every run goes through run_simulation's own checkpoint resume
    import sph.simulation
    from sph.calibrate import calibrate
    from sph.config import load
    obs = tmp_path / "obs.tsv"
    obs.write_text("quantity\tclock\tt_s\tx_m\tt_tolerance_s\tsource\n"
                   "dambreak_arrival\tgate\t0.4\t-0.9\t0.02\ttest\n")
    cfg = load(_dambreak(tmp_path, -1.26))
    real = sph.simulation.run_simulation
    calls = []

    def counted(config, outdir, **kw):
        calls.append((Path(outdir).name, kw.get("resume")))
        return real(config, outdir, **kw)

    monkeypatch.setattr(sph.simulation, "run_simulation", counted)
    a = calibrate(cfg, tmp_path / "cal", obs, threads=1, verify=False, resume=True)
    assert calls == [("trial", True)]
    b = calibrate(cfg, tmp_path / "cal", obs, threads=1, verify=False, resume=True)
    assert calls == [("trial", True)]                  # reused
    assert b["x_gate"] == a["x_gate"] and b["trial_arrival_s"] == a["trial_arrival_s"]
    # a commit that left the sph package alone (another code version, the same source
    # digest) keeps the trial; another solver source runs it again
    record = tmp_path / "cal" / "trial" / "run.json"
    rec = json.loads(record.read_text())
    record.write_text(json.dumps({**rec, "code_version": "0.0.1+gdeadbee"}))
    calibrate(cfg, tmp_path / "cal", obs, threads=1, verify=False, resume=True)
    assert calls == [("trial", True)]
    record.write_text(json.dumps({**rec, "code_version": "0.0.1+gdeadbee",
                                  "source_digest": "0" * 16}))
    calibrate(cfg, tmp_path / "cal", obs, threads=1, verify=False, resume=True)
    assert calls == [("trial", True)] * 2
    cfg2 = load(_dambreak(tmp_path, -1.10))
    calibrate(cfg2, tmp_path / "cal", obs, threads=1, verify=False, resume=True)
    assert calls == [("trial", True)] * 3               # another gate: run again


def test_a_gate_calibrated_for_another_dam_break_is_named(tmp_path):
    # the row records what its gate was calibrated for (material, gravity, numerics,
    # flume less the gate): the same dam break from another gate, or with other output
    # times, matches; another shifting scheme in the preset does not (it moves the
    # arrival, README 'Gates per preset'); a row without a digest is not judged
    from sph.config import load
    cfg = load(_dambreak(tmp_path, -1.26))
    rec = {"x_gate": -1.2, "trial_arrival_s": 2.3, "rounding_uncertainty_s": 0.05,
           "code_version": "test", "config": cfg,
           "observation": {"t_s": 2.4, "x_m": -0.083}}
    table = tmp_path / "calibration.tsv"
    record_calibration(table, "smoke", rec)
    assert read_calibration_table(table)["smoke"]["dambreak_digest"] == dambreak_digest(cfg)
    assert gate_mismatch(table, "smoke", load(_dambreak(tmp_path, -1.10))) is None
    later = load(_dambreak(tmp_path, -1.26))
    later["time"]["output_interval"] = 0.25
    assert gate_mismatch(table, "smoke", later) is None
    other = load(_dambreak(tmp_path, -1.26))
    other["numerics"]["shifting"]["scheme"] = "delta-plus"
    why = gate_mismatch(table, "smoke", other)
    assert why is not None and "preset 'smoke'" in why and "recalibrate" in why
    heavier = load(_dambreak(tmp_path, -1.26))
    heavier["phases"][0]["tau_y"] = 60.0
    assert gate_mismatch(table, "smoke", heavier) is not None
    assert gate_mismatch(table, "coarse", other) is None           # no row: not judged
    table.write_text(TABLE_HEADER + "preset\tx_gate\nsmoke\t-1.2\n")   # an older table
    assert gate_mismatch(table, "smoke", other) is None
    # a new row keeps the table's notes and its other rows
    table.write_text("# a note of the team's\n" + TABLE_HEADER + "preset\tx_gate\n"
                     "smoke\t-1.2\n")
    record_calibration(table, "coarse", rec)
    assert table.read_text().startswith("# a note of the team's\n" + TABLE_HEADER + "preset")
    assert read_calibration_table(table)["smoke"]["x_gate"] == -1.2


def test_a_numerics_override_has_its_own_row(tmp_path):
    # the campaign's numerics override (config numerics; sph calibrate --numerics) moves
    # the dam break's front (Antuono's diffusion: one lattice step of gate at 8, 4, 2 mm),
    # so its gate is a row of its own beside the preset's; the key is canonical JSON, the
    # same whatever the order of the override's keys
    from sph.calibrate import numerics_key
    from sph.config import load
    cfg = load(_dambreak(tmp_path, -1.26))
    rec = {"x_gate": -1.2, "trial_arrival_s": 2.3, "rounding_uncertainty_s": 0.05,
           "code_version": "test", "config": cfg,
           "observation": {"t_s": 2.4, "x_m": -0.083}}
    over = {"density_diffusion_scheme": "antuono", "wall_hold": 2.0}
    assert numerics_key(over) == numerics_key(dict(reversed(over.items())))
    assert numerics_key(None) == numerics_key({}) == ""
    table = tmp_path / "calibration.tsv"
    record_calibration(table, "smoke", rec)
    record_calibration(table, "smoke", {**rec, "x_gate": -1.21}, numerics=over)
    assert calibrated_gate(table, "smoke") == -1.2
    assert calibrated_gate(table, "smoke", dict(reversed(over.items()))) == -1.21
    record_calibration(table, "smoke", {**rec, "x_gate": -1.22}, numerics=over)  # replaced
    assert calibrated_gate(table, "smoke", over) == -1.22
    assert calibrated_gate(table, "smoke") == -1.2
    assert len(table.read_text().splitlines()) - TABLE_HEADER.count("\n") == 3
    with pytest.raises(CalibrationError, match="preset 'smoke' under numerics .*antuono.*"
                       "--numerics"):
        calibrated_gate(table, "smoke", {"density_diffusion_scheme": "antuono"})
    # a table of before the column reads as the presets' own rows
    table.write_text("preset\tx_gate\nsmoke\t-1.2\n")
    assert calibrated_gate(table, "smoke") == -1.2
    assert read_calibration_table(table, over) == {}
    for cells, why in ((("smoke", "", "-1.2"), ("smoke", "", "-1.3")), "two rows"), \
                      ((("smoke", "[1, 2]", "-1.2"),), "not a JSON mapping"):
        table.write_text("preset\tnumerics\tx_gate\n" + "".join("\t".join(c) + "\n"
                                                                for c in cells))
        with pytest.raises(CalibrationError, match=why):
            read_calibration_table(table)


def test_sph_calibrate_applies_and_records_its_numerics_override(tmp_path, monkeypatch,
                                                                capsys):
    # --numerics merges the keys over the run file's numerics (as the workflow's config
    # numerics does) before calibrating, and writes the row of that override, its digest
    # the merged dam break's; a bad override is refused before any run
    import sph.calibrate
    seen = []

    def fake(cfg, outdir, observations, **kw):
        seen.append(cfg)
        return {"x_gate": -1.25, "x_gate_trial": -1.26, "travel_at_target_m": 1.1,
                "front_speed_at_target_m_per_s": 0.05, "rounding_uncertainty_s": 0.04,
                "trial_arrival_s": 2.3, "code_version": "test", "config": cfg,
                "observation": {"t_s": 2.4, "x_m": -0.083}}

    monkeypatch.setattr(sph.calibrate, "calibrate", fake)
    table = tmp_path / "calibration.tsv"
    run_file = str(_dambreak(tmp_path, -1.26))
    assert main(["calibrate", run_file, "-o", str(tmp_path / "a"), "--record", str(table),
                 "--preset", "smoke", "--numerics",
                 "{density_diffusion_scheme: antuono}"]) == 0
    (cfg,) = seen
    assert cfg["numerics"]["density_diffusion_scheme"] == "antuono"
    assert cfg["numerics"]["dp"] == 0.008                 # the rest of the run file's kept
    over = {"density_diffusion_scheme": "antuono"}
    assert calibrated_gate(table, "smoke", over) == -1.25
    assert read_calibration_table(table) == {}
    assert read_calibration_table(table, over)["smoke"]["dambreak_digest"] == \
        dambreak_digest(cfg)
    for bad, why in (("[antuono]", "YAML mapping"),
                     ("{density_diffusion_scheme: bogus}", "density_diffusion_scheme")):
        assert main(["calibrate", run_file, "-o", str(tmp_path / "b"),
                     "--numerics", bad]) == 2
        assert why in capsys.readouterr().err
    assert len(seen) == 1
