"""The ``sph`` command line: ``sph run``, ``sph scene``, ``sph export-vtk``, ``sph bench``,
``sph info``."""
from __future__ import annotations

import argparse
import json
import logging
import re
import sys
from pathlib import Path

from .errors import EXIT_INTERNAL, guarded

EXIT_FAILED_RUN = 1
EXIT_BAD_CONFIG = 2
__all__ = ["EXIT_FAILED_RUN", "EXIT_BAD_CONFIG", "EXIT_INTERNAL", "build_parser", "main"]


def _bad_numbers(prog: str, args) -> bool:
    """Refuse (print, True) command-line numbers out of range: ``--threads`` beyond what
    numba can start, ``--steps`` below 1, and the like."""
    import numba
    limits = {"threads": (1, numba.config.NUMBA_NUM_THREADS), "steps": (1, None),
              "warmup": (0, None), "film_seconds": (None, None),
              "explicit_window": (None, None)}
    bad = []
    for name, (lo, hi) in limits.items():
        v = getattr(args, name, None)
        if v is None:
            continue
        flag = "--" + name.replace("_", "-")
        if isinstance(v, float) and not (v > 0 and v < float("inf")):
            bad.append(f"{flag} {v}: allowed: a finite number > 0")
        elif (lo is not None and v < lo) or (hi is not None and v > hi):
            bad.append(f"{flag} {v}: allowed: {lo} to {hi}" if hi is not None
                       else f"{flag} {v}: allowed: >= {lo}")
    for b in bad:
        print(f"{prog}: {b}", file=sys.stderr)
    return bool(bad)


def _cmd_run(args) -> int:
    from .config import ConfigError, load
    if _bad_numbers("sph run", args):
        return EXIT_BAD_CONFIG
    try:
        cfg = load(args.run_file)
    except ConfigError as exc:
        print(f"sph run: {exc}", file=sys.stderr)
        return EXIT_BAD_CONFIG
    from .cuda import BackendUnavailable
    from .restart import RestartError
    from .simulation import ResumeError, run_simulation
    from .soundspeed import SoundSpeedError
    try:
        rec = run_simulation(cfg, args.output, progress=args.progress, resume=args.resume,
                             threads=args.threads, restart_from=args.restart_from)
    except (ConfigError, ResumeError, RestartError, SoundSpeedError,
            BackendUnavailable) as exc:
        print(f"sph run: {exc}", file=sys.stderr)
        return EXIT_BAD_CONFIG
    if rec["status"] != "completed":
        print(f"sph run: FAILED: {rec['failure']['message']}", file=sys.stderr)
        return EXIT_FAILED_RUN
    print(f"sph run: completed t = {rec['time']:.6g} s in {rec['steps']} steps, "
          f"{rec['wall_seconds']:.1f} s ({rec['particle_steps_per_second'] / 1e6:.2f} M "
          f"particle-steps/s); outputs in {args.output}")
    return 0


def _cmd_calibrate(args) -> int:
    import yaml

    from .calibrate import (
        CalibrationError,
        CalibrationRunFailed,
        calibrate,
        record_calibration,
    )
    from .config import ConfigError, load, merge, validate
    if _bad_numbers("sph calibrate", args):
        return EXIT_BAD_CONFIG
    if (args.record is None) != (args.preset is None):
        print("sph calibrate: --record and --preset go together (the table row is the "
              "preset's)", file=sys.stderr)
        return EXIT_BAD_CONFIG
    if args.preset is not None and not re.fullmatch(r"[a-z]+", args.preset):
        print(f"sph calibrate: --preset {args.preset!r}: a preset name is lower-case letters "
              "(config/presets/<name>.yaml)", file=sys.stderr)
        return EXIT_BAD_CONFIG
    numerics = None
    if args.numerics is not None:
        try:
            numerics = yaml.safe_load(args.numerics)
        except yaml.YAMLError as exc:
            numerics = exc
        if not isinstance(numerics, dict) or not numerics:
            print(f"sph calibrate: --numerics {args.numerics!r}: give a non-empty YAML "
                  "mapping of numerics keys, e.g. '{density_diffusion_scheme: antuono}'",
                  file=sys.stderr)
            return EXIT_BAD_CONFIG
    try:
        cfg = load(args.run_file)
        if numerics is not None:   # the campaign's override, as the workflow applies it
            cfg = validate(merge(cfg, {"numerics": numerics}),
                           source=f"{args.run_file} with --numerics {args.numerics}")
        rec = calibrate(cfg, args.output, args.observations, threads=args.threads,
                        verify=not args.no_verify, progress=args.progress,
                        resume=args.resume)
        if args.record is not None:
            record_calibration(args.record, args.preset, rec, numerics=numerics)
    except (ConfigError, CalibrationError) as exc:
        print(f"sph calibrate: {exc}", file=sys.stderr)
        return EXIT_FAILED_RUN if isinstance(exc, CalibrationRunFailed) else EXIT_BAD_CONFIG
    obs = rec["observation"]
    print(f"sph calibrate: x_gate = {rec['x_gate']:.6g} m (trial from {rec['x_gate_trial']:.6g} m:"
          f" travel {rec['travel_at_target_m']:.4f} m from the gate at t = {obs['t_s']:g} s,"
          f" front {rec['front_speed_at_target_m_per_s']:.3f} m/s there, so the lattice"
          f" rounding is worth {rec['rounding_uncertainty_s']:.3f} s)")
    if "verified_arrival_s" in rec:
        ok = "inside" if rec["verified_within_tolerance"] else "OUTSIDE"
        print(f"sph calibrate: verified: the front reaches x = {obs['x_m']:g} m at "
              f"{rec['verified_arrival_s']:.4g} s ({ok} {obs['t_s']:g} +- "
              f"{obs['t_tolerance_s']:g} s)")
    if args.record is not None:
        print(f"sph calibrate: record in {Path(args.output) / 'calibration.json'}; preset "
              f"{args.preset}'s row of {args.record} written (the workflow reads it)")
    else:
        print(f"sph calibrate: record in {Path(args.output) / 'calibration.json'}; set "
              "scene.x_gate (config/config.yaml: flume.x_gate) to use it, or rerun with "
              "--record config/calibration.tsv --preset PRESET")
    return 0


def _cmd_bench(args) -> int:
    import numba

    from .bench import (
        DEFAULT_SCENES,
        DOWNSTREAM_SCENES,
        FILM_SCENES,
        SCENES,
        BenchError,
        run_bench,
    )
    if _bad_numbers("sph bench", args):
        return EXIT_BAD_CONFIG
    if args.threads:
        numba.set_num_threads(args.threads)
    known = [*SCENES, *FILM_SCENES, *DOWNSTREAM_SCENES]
    scenes = args.scene or [*DEFAULT_SCENES, *FILM_SCENES]
    for s in scenes:
        if s not in known:
            print(f"sph bench: unknown scene {s!r}; allowed: {', '.join(known)}",
                  file=sys.stderr)
            return EXIT_BAD_CONFIG
    from .cuda import BackendUnavailable
    try:
        run_bench(scenes, steps=args.steps, as_json=args.json,
                  film_seconds=args.film_seconds, explicit_window=args.explicit_window,
                  backend=args.backend, warmup=args.warmup,
                  segment_seconds=args.segment_seconds, config_dir=args.config_dir,
                  state=args.state)
    except (BackendUnavailable, BenchError) as exc:
        print(f"sph bench: {exc}", file=sys.stderr)
        return EXIT_BAD_CONFIG
    return 0


def _cmd_scene(args) -> int:
    from .config import ConfigError, Run, load
    from .resources import check_memory
    try:
        cfg = load(args.run_file)
        check_memory(cfg, args.run_file)
        run = Run.from_config(cfg)
    except ConfigError as exc:
        print(f"sph scene: {exc}", file=sys.stderr)
        return EXIT_BAD_CONFIG
    from .scenes import build_scene
    from .soundspeed import resolve
    try:
        run, sound = resolve(run.config, run, lambda r: build_scene(
            r.config["scene"], r.phases, r.numerics).particles)
        scene = build_scene(run.config["scene"], run.phases, run.numerics)
    except ValueError as exc:
        print(f"sph scene: {exc}", file=sys.stderr)
        return EXIT_BAD_CONFIG
    facts = {"particles": scene.particles.n, "dp": run.numerics.dp, "c0": run.numerics.c0,
             "sound_speed": sound, **scene.info}
    print(json.dumps(facts, indent=2, default=float))
    if args.png:
        from .draw import draw_scene
        title = (f"{run.config.get('name', args.run_file)}: {run.config['scene']['type']}, "
                 f"dp = {run.numerics.dp * 1e3:g} mm, {scene.particles.n} particles, "
                 f"slope {run.numerics.slope_deg:g} deg")
        draw_scene(scene, run.phases, args.png, title)
        print(f"sph scene: wrote {args.png}")
    return 0


def _cmd_export_vtk(args) -> int:
    from .vtk import UnreadableFrames, export_vtk
    try:
        pvd = export_vtk(args.outdir)
    except (FileNotFoundError, UnreadableFrames) as exc:
        print(f"sph export-vtk: {exc}", file=sys.stderr)
        return EXIT_BAD_CONFIG
    print(f"sph export-vtk: wrote {pvd} (open it in ParaView)")
    return 0


def _cmd_info(args) -> int:
    import numba
    import numpy

    from .io import code_version
    info = {"sph": code_version(), "numba": numba.__version__, "numpy": numpy.__version__,
            "python": sys.version.split()[0], "threads": numba.get_num_threads(),
            "NUMBA_NUM_THREADS": numba.config.NUMBA_NUM_THREADS}
    from .cuda import BackendUnavailable, device_name
    try:
        info["cuda"] = device_name()
    except BackendUnavailable as exc:
        info["cuda"] = f"unavailable: {exc}"
    print(json.dumps(info, indent=2))
    return 0


def build_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="sph", description="2D SPH solver for regularised Herschel-Bulkley flows. "
        "Exit codes: 0 done, 1 a failed run, 2 a refused input, 3 an internal error (one "
        "line naming it and the log file with its traceback).")
    p.add_argument("--debug", action="store_true",
                   help="let an internal error raise its Python traceback (also SPH_DEBUG=1)")
    sub = p.add_subparsers(dest="command", required=True)

    r = sub.add_parser("run", help="run one simulation from a YAML run file",
                       description="Run one simulation. Writes OUTDIR/frames.nc, state.nc "
                       "and run.json atomically. Exit codes: 0 completed, 1 the run went "
                       "unstable (recorded as failed in run.json), 2 invalid run file or a "
                       "scene too large for memory (nothing written), 3 internal error "
                       "(one line; the traceback in OUTDIR/sph-run-error.log).")
    r.add_argument("run_file", help="YAML run file (see config/scenes/ for examples)")
    r.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    r.add_argument("--resume", action="store_true",
                   help="continue from OUTDIR/checkpoint.nc of a killed run; one of another "
                   "run file or of another sph source (a commit to the README or the "
                   "workflow alone keeps it), or a corrupt one, is renamed "
                   "checkpoint.stale-<UTC time>.nc and the run starts afresh")
    r.add_argument("--restart-from", metavar="STATE", default=None,
                   help="continue from STATE (a state.nc of a finished run of the same "
                   "flume) as a downstream segment: the bed of this run file is added, "
                   "the surge is left as it was, and time.t_end counts from the restart")
    r.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    r.add_argument("--progress", choices=["auto", "bar", "log", "none"], default="auto",
                   help="progress display: bar on a terminal, log lines otherwise (auto)")
    r.set_defaults(func=_cmd_run)

    b = sub.add_parser("bench", help="time the stepping loop on fixed scenes",
                       description="Time the stepping loop (compile excluded) on fixed "
                       "scenes: two 25 k-particle dam breaks, and the HB film at the "
                       "study's cap with explicit against implicit viscosity (the "
                       "default list); on request paper-downstream (250 k particles, "
                       "the paper preset's downstream segment: a GPU job) and "
                       "downstream-coarse / downstream-medium (the first simulated "
                       "second of the control segment restarted from that preset's "
                       "dam-break state, made on first use and cached, under acoustic "
                       "and dual time stepping, with the differences of the results); "
                       "see `sph.bench`.")
    b.add_argument("--json", action="store_true", help="one JSON line per scene")
    b.add_argument("--scene", action="append", help="scene to run (repeatable; default all)")
    b.add_argument("--steps", type=int, default=200, help="timed steps per scene")
    b.add_argument("--warmup", type=int, default=20,
                   help="untimed steps before the timed ones (compilation; default 20)")
    b.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    b.add_argument("--backend", choices=["cpu", "cuda"], default="cpu",
                   help="cpu (numba threads) or cuda (an NVIDIA GPU, numba-cuda); "
                   "default cpu")
    b.add_argument("--film-seconds", type=float, default=1.0,
                   help="film-cap: simulated seconds for the implicit run (default 1)")
    b.add_argument("--explicit-window", type=float, default=0.01,
                   help="film-cap: simulated seconds timed for the explicit run, scaled "
                   "per simulated second (default 0.01)")
    b.add_argument("--segment-seconds", type=float, default=1.0,
                   help="downstream-*: simulated seconds timed per scheme (default 1)")
    b.add_argument("--state", default=None, metavar="STATE",
                   help="downstream-*: restart from this dam-break state.nc instead of "
                   "the cached one")
    b.add_argument("--config-dir", default=None, metavar="DIR",
                   help="downstream-*: the repository's config/ folder (default: next "
                   "to the installed package)")
    b.set_defaults(func=_cmd_bench)

    k = sub.add_parser("calibrate", help="calibrate the flume's x_gate against the study's "
                       "dam-break arrival",
                       description="Calibrate scene.x_gate of a dam-break run file (flume, "
                       "bed_depth 0) so that the surge front reaches the observed position "
                       "at the observed time (config/observations.tsv, row "
                       "dambreak_arrival: x = -0.083 m at 2.4 s): one trial run from the "
                       "run file's gate gives the front's travel from the gate, which does "
                       "not depend on the gate's position (`sph.calibrate`); a second run "
                       "from the new gate checks the arrival (--no-verify skips it). "
                       "Writes OUTDIR/calibration.json, OUTDIR/trial/ and OUTDIR/verify/; "
                       "with --record and --preset also the preset's row of the gate table "
                       "the workflow reads (config/calibration.tsv). "
                       "Exit codes: 0 calibrated, 1 a run went unstable, 2 an invalid run "
                       "file or observations table.")
    k.add_argument("run_file", help="the dam-break run file (config/flume/dambreak.yaml)")
    k.add_argument("-o", "--output", required=True, metavar="OUTDIR", help="output folder")
    k.add_argument("--observations", default="config/observations.tsv", metavar="TSV",
                   help="the observations table (default config/observations.tsv)")
    k.add_argument("--no-verify", action="store_true",
                   help="skip the run that checks the arrival from the calibrated gate")
    k.add_argument("--resume", action="store_true",
                   help="go on with a killed calibration in OUTDIR: reuse its completed "
                   "runs (same run file and code version), resume the killed one from its "
                   "checkpoint")
    k.add_argument("--record", metavar="TSV", default=None,
                   help="write the calibrated gate as PRESET's row of this table "
                   "(config/calibration.tsv, which the workflow reads); with --preset")
    k.add_argument("--preset", metavar="NAME", default=None,
                   help="the resolution preset the run file uses (its row of --record)")
    k.add_argument("--numerics", metavar="YAML", default=None,
                   help="numerics keys merged over the run file's, as the campaign "
                   "config's numerics override does, e.g. '{density_diffusion_scheme: "
                   "antuono}'; the row of --record is the preset's for that override")
    k.add_argument("--threads", type=int, default=None, help="numba threads (default: all)")
    k.add_argument("--progress", choices=["auto", "bar", "log", "none"], default="none",
                   help="progress display of the runs (default none)")
    k.set_defaults(func=_cmd_calibrate)

    c = sub.add_parser("scene", help="build a run's initial scene and describe or draw it",
                       description="Build the initial particles of a run file without "
                       "running it: print the scene's facts (particle counts, the "
                       "dimensions as rounded to the lattice) and, with --png, draw the "
                       "layout coloured by phase with a scale. Exit code 2: invalid run "
                       "file or impossible scene.")
    c.add_argument("run_file", help="YAML run file")
    c.add_argument("--png", metavar="FILE", help="write the layout as a PNG image")
    c.set_defaults(func=_cmd_scene)

    v = sub.add_parser("export-vtk", help="write a run's frames as a ParaView series",
                       description="Write OUTDIR/frames.nc as OUTDIR/vtk/frame_*.vtu "
                       "(points with every frame variable) and OUTDIR/vtk/frames.pvd, "
                       "the time series ParaView opens.")
    v.add_argument("outdir", help="output folder of `sph run`")
    v.set_defaults(func=_cmd_export_vtk)

    i = sub.add_parser("info", help="versions and threading")
    i.set_defaults(func=_cmd_info)
    return p


def main(argv=None) -> int:
    """The ``sph`` command. No Python traceback reaches the user (`sph.errors.guarded`):
    an internal error is one line, its traceback in ``OUTDIR/sph-run-error.log`` for
    ``sph run`` and ``sph export-vtk``, else in a file in the temporary folder."""
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(name)s %(levelname)s %(message)s")
    argv = sys.argv[1:] if argv is None else list(argv)
    args = build_parser().parse_args(argv)
    prog = f"sph {args.command}"
    log_dir = {"run": getattr(args, "output", None),
               "export-vtk": getattr(args, "outdir", None)}.get(args.command)
    hint = ""
    if args.command == "run":
        hint = (f"; `sph run --resume` goes on from {Path(args.output) / 'checkpoint.nc'} "
                "if one was written")
    return guarded(prog, lambda: args.func(args), argv,
                   log_dir=Path(log_dir) if log_dir else None, debug=args.debug,
                   on_interrupt=hint)


if __name__ == "__main__":
    sys.exit(main())
