"""Command line: reprocess runs without Snakemake.

    python -m analysis diagnostics RUN_DIR [RUN_DIR ...]
    python -m analysis campaign RUN_DIR [RUN_DIR ...] -o results/campaign.nc
    python -m analysis summary results/campaign.nc
    python -m analysis timeline results/coarse/runs/control [--observations TSV]
    python -m analysis convergence coarse=results/convergence/coarse/campaign.nc \
        medium=results/convergence/medium/campaign.nc -o convergence.nc \
        [--errors config/discretisation_errors.tsv]

Exit codes: 0 done, 2 a missing or unreadable input (the message names it), 3 an
internal error: one line naming it and the log file with its traceback
(`sph.errors.guarded`; ``--debug`` or ``SPH_DEBUG=1`` shows the traceback instead).
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

from sph.errors import guarded

from .diagnostics import DiagnosticOptions


def _options(args: argparse.Namespace) -> DiagnosticOptions:
    kw = {}
    if args.profile_window:
        kw["profile_window"] = tuple(args.profile_window)
    if args.body_window:
        kw["body_window"] = tuple(args.body_window)
    if args.body_times:
        kw["body_times"] = tuple(args.body_times)
    if args.thresholds:
        kw["thresholds"] = tuple(args.thresholds)
    if args.reach_time is not None:
        kw["reach_time"] = args.reach_time
    return DiagnosticOptions(**kw)


def cmd_diagnostics(args: argparse.Namespace) -> int:
    from .diagnostics import write_diagnostics
    opt = _options(args)
    for d in args.run_dirs:
        d = Path(d)
        src = d / "frames.nc"
        if not src.exists():
            print(f"error: {src} does not exist", file=sys.stderr)
            return 2
        ds = write_diagnostics(src, d / "diagnostics.nc", opt)
        print(f"{d / 'diagnostics.nc'}: {ds.sizes['time']} frames, reach "
              f"{float(ds['reach']):.4g} m, h_s {float(ds['h_s']):.4g} m, "
              f"|tau|_i {float(ds['tau_interface']):.4g} Pa")
    return 0


def cmd_campaign(args: argparse.Namespace) -> int:
    from .campaign import run_files, write_campaign
    runs = [run_files(d) for d in args.run_dirs]
    for r in runs:
        for p in (r.diagnostics, r.record):
            if not p.exists():
                print(f"error: {p} does not exist (run `python -m analysis diagnostics` "
                      "first)" if p.name == "diagnostics.nc" else f"error: {p} does not "
                      "exist", file=sys.stderr)
                return 2
    try:
        ds = write_campaign(runs, args.output, control=args.control,
                            reach_time=args.reach_time if args.reach_time is not None else 10.0)
    except ValueError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(f"{args.output}: {ds.sizes['run']} runs, control {ds.attrs['control']}")
    _print_summary(ds)
    return 0


def _print_summary(ds) -> None:
    cols = ["h_b", "tau_y_b", "G_s", "G_d", "Gamma", "reach_ratio", "regime",
            "regime_confidence", "status"]
    df = ds[cols].to_dataframe()[cols]
    names = {i - 1: n for i, n in enumerate(ds["regime"].attrs["flag_meanings"].split())}
    df["regime"] = [names[int(v)] for v in df["regime"]]
    df["h_b"] = 1000 * df["h_b"]
    df = df.rename(columns={"h_b": "h_b_mm", "regime_confidence": "confidence"})
    print(df.to_string(float_format=lambda v: f"{v:.3g}"))


def cmd_summary(args: argparse.Namespace) -> int:
    import xarray as xr
    with xr.open_dataset(args.campaign, decode_timedelta=False) as ds:
        _print_summary(ds)
    return 0


def cmd_timeline(args: argparse.Namespace) -> int:
    from sph.calibrate import CalibrationError

    from .timeline import read_timeline
    src = Path(args.run_dir) / "diagnostics.nc"
    if not src.exists():
        print(f"error: {src} does not exist (run `python -m analysis diagnostics` first)",
              file=sys.stderr)
        return 2
    try:
        df = read_timeline(src, args.observations)
    except CalibrationError as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    print(df.to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    return 0


def cmd_convergence(args: argparse.Namespace) -> int:
    from .convergence import error_table, write_convergence
    campaigns = {}
    for item in args.campaigns:
        name, sep, path = item.partition("=")
        if not sep or not name or not path:
            print(f"error: {item!r}: give each campaign as PRESET=CAMPAIGN.nc",
                  file=sys.stderr)
            return 2
        if not Path(path).exists():
            print(f"error: {path} does not exist", file=sys.stderr)
            return 2
        campaigns[name] = path
    if len(campaigns) < 2:
        print("error: convergence needs the campaigns of at least two presets",
              file=sys.stderr)
        return 2
    ds = write_convergence(campaigns, args.output, args.errors)
    print(error_table(ds).to_string(index=False, float_format=lambda v: f"{v:.3g}"))
    return 0


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(
        prog="python -m analysis",
        description="Post-process sph runs: per-run diagnostics (frames.nc -> "
                    "diagnostics.nc), the campaign dataset and regimes (campaign.nc).")
    p.add_argument("--debug", action="store_true",
                   help="let an internal error raise its Python traceback (also SPH_DEBUG=1)")
    sub = p.add_subparsers(dest="command", required=True)
    for name, helptext in (("diagnostics", "write RUN_DIR/diagnostics.nc from "
                            "RUN_DIR/frames.nc"),
                           ("campaign", "combine the runs' diagnostics.nc and run.json "
                            "into a campaign dataset")):
        s = sub.add_parser(name, help=helptext, description=helptext)
        s.add_argument("run_dirs", nargs="+", metavar="RUN_DIR")
        s.add_argument("--reach-time", type=float, default=None, metavar="S",
                       help="segment-clock time of the flow reach [s] (default 10)")
        if name == "diagnostics":
            s.add_argument("--profile-window", type=float, nargs=2, metavar=("X0", "X1"),
                           help="x range of the velocity profiles [m] (default 0.100 0.105)")
            s.add_argument("--body-window", type=float, nargs=2, metavar=("X0", "X1"),
                           help="x range where h_s and U_s are measured [m] "
                                "(default -0.005 0)")
            s.add_argument("--body-times", type=float, nargs=2, metavar=("T0", "T1"),
                           help="segment times whose body frames enter h_s and U_s [s] "
                                "(default 8 10)")
            s.add_argument("--thresholds", type=float, nargs="+", metavar="U",
                           help="moving-volume speed thresholds [m/s] "
                                "(default 0.0005 0.001 0.002)")
            s.set_defaults(func=cmd_diagnostics)
        else:
            s.add_argument("-o", "--output", required=True, help="campaign.nc to write")
            s.add_argument("--control", default=None,
                           help="run id of the control (default: the run with h_b = 0)")
            s.set_defaults(func=cmd_campaign)
    s = sub.add_parser("timeline", help="the control's front against the study's timeline",
                       description="Print the run's combined front on the segment clock at "
                       "each control_front observation of the table (analysis/timeline.py)")
    s.add_argument("run_dir", metavar="RUN_DIR", help="a run folder with diagnostics.nc")
    s.add_argument("--observations", default="config/observations.tsv", metavar="TSV",
                   help="the observations table (default config/observations.tsv)")
    s.set_defaults(func=cmd_timeline)
    s = sub.add_parser("convergence", help="each campaign number against the resolution",
                       description="Stack the campaigns of one plan at several presets into "
                       "a convergence dataset: each number's observed order (three presets "
                       "halving dp), Richardson estimate and error (analysis/convergence.py)"
                       "; print the error table")
    s.add_argument("campaigns", nargs="+", metavar="PRESET=CAMPAIGN.nc")
    s.add_argument("-o", "--output", required=True, help="convergence.nc to write")
    s.add_argument("--errors", default=None, metavar="TSV",
                   help="also write the error table (config/discretisation_errors.tsv is "
                   "the one the run table quotes)")
    s.set_defaults(func=cmd_convergence)
    s = sub.add_parser("summary", help="print a campaign's table of numbers and regimes")
    s.add_argument("campaign")
    s.set_defaults(func=cmd_summary)
    argv = sys.argv[1:] if argv is None else list(argv)
    args = p.parse_args(argv)

    def command() -> int:
        try:
            return args.func(args)
        except ValueError as e:
            print(f"error: {e}", file=sys.stderr)
            return 2
        except OSError as e:        # an unreadable or corrupt netCDF file, a full disk
            print(f"error: {e}", file=sys.stderr)
            return 2

    # the traceback of an internal error goes beside the outputs
    log_dir = (Path(args.output).parent if getattr(args, "output", None)
               else Path(args.run_dirs[0]) if getattr(args, "run_dirs", None)
               else Path(args.run_dir) if getattr(args, "run_dir", None) else None)
    return guarded(f"python -m analysis {args.command}", command, argv, log_dir=log_dir,
                   debug=args.debug)


if __name__ == "__main__":
    sys.exit(main())
