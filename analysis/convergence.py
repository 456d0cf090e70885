"""Convergence of the campaign's numbers with the particle spacing (issue 17 item 3).

The same plan (config/plans/convergence.tsv: the control and two beds) is run at several
resolution presets, each with its own dam break and calibrated gate; each preset's
campaign dataset (`analysis.campaign`) gives every number the campaign reports. This
module stacks them on a ``resolution`` dimension (coordinate ``dp``) and estimates each
number's discretisation error:

* three presets with a constant refinement ratio ``r`` (dp halved each time: coarse 4,
  medium 2, fine 1 mm): the observed order ``p = ln(|f1 - f2| / |f2 - f3|) / ln r`` and
  the Richardson estimate ``f_R = f3 + (f3 - f2) / (r^p - 1)`` (Roache 1998; the order is
  only reported where the differences do not change sign, i.e. the sequence is monotone,
  else NaN and ``f_R`` is the finest value with the last difference as its error); the
  extrapolation takes ``p`` bounded to ``[MIN_ORDER, MAX_ORDER]`` (0.5 to 2: a larger
  observed order than 2, the formal one, comes from a pre-asymptotic coarsest level; a
  smaller one than 0.5 means the differences barely shrink, where ``f_R`` runs off to
  infinity as ``p -> 0``, and the ladder is not in the asymptotic range either: Eça &
  Hoekstra 2014 trust no observed order below 0.5), the reported order is the observed
  one; below 0.5 the error estimate is therefore a lower bound, not an estimate;
* two presets: the order cannot be observed; first order is assumed (``p = 1``: SPH at a
  fixed h/dp is no better than first order at free surfaces and walls, so this is the
  conservative choice), giving ``f_R = f2 + (f2 - f1) / (r - 1)``; with ``r = 2`` the error
  estimate is twice the difference at the coarser preset and the difference at the
  finer.

With four presets or more (a constant ratio) the order is also observed over the three
below the finest (``order_coarser``: at 8 / 4 / 2 mm for an 8 / 4 / 2 / 1 mm ladder). It
does not enter the estimate; in the asymptotic range the two orders agree, so where they
do not, the coarsest level is pre-asymptotic and the estimate rests on the last halving
(Eça & Hoekstra 2014 ask for the order to be stable before it is trusted).

The error estimate of a number at a preset is ``|f - f_R|`` (``error``) and that over
``|f_R|`` (``relative_error``). Categorical results (the regime) are compared, not
extrapolated: ``regime_agrees`` says whether every preset gives the same one.

`error_table` reduces the relative errors to one per (quantity, preset), the largest over
the runs (and thresholds, windows), which the README and the run table quote.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr

from .ncio import code_versions, provenance, write_dataset
from .timeline import front_at

# the campaign's numbers whose convergence is measured (those of a bed run are NaN for
# the control where undefined, e.g. G_d); G_s is exact (no discretisation) and left out
QUANTITIES = ("h_s", "U_s", "Fr", "tau_interface", "G_d", "Gamma", "reach", "reach_ratio",
              "bed_momentum_fraction_mean", "mean_velocity_ratio_mean",
              "moving_volume_at_reach", "entrainment_rate_window")
# numbers of a bed run only (the control's are NaN here: its G_d, say, is a placeholder
# bed strength over its own stress)
BED_ONLY = ("G_d", "Gamma", "reach_ratio", "bed_momentum_fraction_mean",
            "mean_velocity_ratio_mean", "entrainment_rate_window")
# the combined front's travel since the segment began, at the study's observation times
# and the end (the travel, not the position: the position passes through 0 at the bed's
# edge about t = 2 s, where a relative error means nothing)
FRONT_TIMES = (2.0, 4.0, 8.0, 10.0)
ASSUMED_ORDER = 1.0
# the order the extrapolation uses at most: the kernel interpolation's formal order (SPH
# at fixed h/dp is no better; walls and free surfaces make it less). A larger observed
# order means the coarsest level is pre-asymptotic (its difference to the next is
# "too" large), and extrapolating with it would claim an error far below the last
# difference; capped, as Roache's GCI practice does, the estimate stays conservative
MAX_ORDER = 2.0
# the order the extrapolation uses at least. An observed order below it says the
# differences shrink by less than 1/sqrt(2) per halving of dp: the ladder is not in the
# asymptotic range (Eça & Hoekstra 2014, J. Comput. Phys. 262, 104, take no observed
# order below 0.5), and f_R = f3 + d2 / (r^p - 1) would run off to infinity as p -> 0
# (an order of 0.004 put the control's travel by 4 s at 3.4 m). Extrapolated at 0.5, the
# error is the least the ladder allows: what the README and the table call a lower bound
MIN_ORDER = 0.5


def is_lower_bound(order: float) -> bool:
    """Whether an error estimated at this observed order is only a lower bound: the order
    is below `MIN_ORDER`, or none was observed (NaN: the sequence is not monotone, or its
    differences grow, and the last difference stands). Two presets' assumed order is not."""
    return not order >= MIN_ORDER


def front_travel(ds: xr.Dataset, t: float) -> np.ndarray:
    """Each run's combined front ``x_front_flow`` at segment time ``t`` less its position
    at t = 0 (linear between frames; NaN where the run has no frame that late)."""
    ts = ds["t_segment"].values
    return np.array([front_at(ts, xf, t) - front_at(ts, xf, 0.0)
                     for xf in (ds["x_front_flow"].sel(run=run).values
                                for run in ds["run"].values)])


def stack(campaigns: dict[str, xr.Dataset], arrivals: dict[str, float] | None = None
          ) -> xr.Dataset:
    """The campaigns' numbers on ``(run, resolution, ...)``, presets ordered coarse to
    fine by dp. ``arrivals``: each preset's dam-break arrival time at its stop position
    [s] (run.json ``event_time``), stacked as ``dambreak_arrival``."""
    names = sorted(campaigns, key=lambda k: -float(np.max(campaigns[k]["dp"].values)))
    runs = list(campaigns[names[0]]["run"].values)
    for k in names:
        if list(campaigns[k]["run"].values) != runs:
            raise ValueError(f"convergence: preset {k} has runs "
                             f"{list(campaigns[k]['run'].values)}, not {runs}")
        if not np.allclose(campaigns[k]["dp"].values, campaigns[k]["dp"].values[0]):
            raise ValueError(f"convergence: the campaign of preset {k} mixes resolutions")
    dp = np.array([float(campaigns[k]["dp"].values[0]) for k in names])
    out = xr.Dataset(coords={
        "run": ("run", np.array(runs, dtype=object), {"long_name": "run id"}),
        "resolution": ("resolution", np.array(names, dtype=object),
                       {"long_name": "resolution preset (config/presets/<name>.yaml)"}),
        "dp": ("resolution", dp, {"units": "m", "long_name": "particle spacing"}),
    })
    c0 = campaigns[names[0]]
    out = out.assign_coords(h_b=("run", c0["h_b"].values, c0["h_b"].attrs),
                            tau_y_b=("run", c0["tau_y_b"].values, c0["tau_y_b"].attrs))
    for q in QUANTITIES:
        var = xr.concat([campaigns[k][q] for k in names], dim="resolution",
                        coords="minimal", compat="override", join="override")
        out[q] = var.transpose("run", "resolution", ...).assign_coords(
            resolution=out["resolution"]).reset_coords(drop=True)
        if q in BED_ONLY:
            out[q] = out[q].where(out["h_b"] > 0)
        out[q].attrs = dict(campaigns[names[0]][q].attrs)
        out[q].attrs.pop("sampling", None)
    for t in FRONT_TIMES:
        name = f"front_travel_{t:g}s"
        out[name] = (("run", "resolution"),
                     np.stack([front_travel(campaigns[k], t) for k in names], axis=1),
                     {"units": "m", "long_name": f"combined flow front's travel from t = 0 "
                      f"to t = {t:g} s on the segment clock"})
    out["regime"] = (("run", "resolution"),
                     np.stack([campaigns[k]["regime"].values for k in names], axis=1),
                     {k: v for k, v in c0["regime"].attrs.items()})
    out["regime_agrees"] = ("run", np.all(out["regime"].values == out["regime"].values[:, :1],
                                          axis=1).astype(np.int8),
                            {"units": "1", "long_name": "1 where every preset gives the "
                             "same regime", "flag_values": np.array([0, 1], np.int8),
                             "flag_meanings": "differs agrees"})
    out["status"] = (("run", "resolution"),
                     np.stack([campaigns[k]["status"].values.astype(str) for k in names],
                              axis=1).astype(object), {"long_name": "run status"})
    if arrivals is not None:
        out["dambreak_arrival"] = ("resolution", [float(arrivals.get(k, np.nan))
                                                  for k in names],
                                   {"units": "s", "long_name": "dam-break front's arrival "
                                    "at the segment's stop position, since gate opening"})
    return out


def _ratio(dp: np.ndarray) -> tuple[np.ndarray, bool]:
    r = dp[:-1] / dp[1:]
    return r, bool(np.allclose(r, r[0], rtol=0.01))


def richardson(f: np.ndarray, dp: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(f_R, p)`` along the last axis of ``f`` (coarse to fine at spacings ``dp``): the
    module docstring's estimates (``p`` NaN where it is not observed; with two presets,
    ``p`` is the assumed first order)."""
    f = np.asarray(f, float)
    n = f.shape[-1]
    if n < 2:
        raise ValueError("convergence needs at least two resolutions")
    r, constant = _ratio(np.asarray(dp, float))
    if n == 2 or not constant:
        # two presets (or an irregular ladder: the finest pair) at the assumed order
        rr = r[-1] ** ASSUMED_ORDER
        fr = f[..., -1] + (f[..., -1] - f[..., -2]) / (rr - 1.0)
        return fr, np.full(fr.shape, ASSUMED_ORDER if n == 2 else np.nan)
    d1, d2 = f[..., -2] - f[..., -3], f[..., -1] - f[..., -2]
    with np.errstate(invalid="ignore", divide="ignore"):
        monotone = (d1 * d2 > 0) & (np.abs(d2) < np.abs(d1))
        p = np.where(monotone, np.log(np.abs(d1) / np.abs(d2)) / math.log(r[0]), np.nan)
        pe = np.clip(p, MIN_ORDER, MAX_ORDER)
        fr = np.where(monotone, f[..., -1] + d2 / (r[0] ** pe - 1.0), f[..., -1])
    # no monotone convergence: the finest value, its error at least the last difference
    exact = d2 == 0
    fr = np.where(exact, f[..., -1], fr)
    return fr, p


def estimate(ds: xr.Dataset) -> xr.Dataset:
    """Add ``<q>_richardson``, ``<q>_order``, ``<q>_error`` and ``<q>_relative_error`` for
    every number of `stack`'s dataset (module docstring)."""
    dp = ds["dp"].values.astype(float)
    out = ds.copy()
    numbers = [q for q in ds.data_vars if ds[q].dtype.kind == "f" and "resolution" in ds[q].dims]
    for q in numbers:
        var = ds[q].transpose(..., "resolution")
        fr, p = richardson(var.values, dp)
        dims = var.dims[:-1]
        units = ds[q].attrs.get("units", "1")
        long_name = ds[q].attrs.get("long_name", q)
        out[f"{q}_richardson"] = (dims, fr, {"units": units, "long_name":
                                            f"{long_name}: extrapolated to dp = 0"})
        out[f"{q}_order"] = (dims, p, {"units": "1", "long_name": f"{long_name}: observed "
                                       "order of convergence (assumed 1 with two presets)"})
        if len(dp) >= 4 and _ratio(dp)[1]:
            _, pc = richardson(var.values[..., :-1], dp[:-1])
            out[f"{q}_order_coarser"] = (dims, pc, {
                "units": "1", "long_name": f"{long_name}: observed order over the three "
                "presets below the finest (not used in the estimate)"})
        err = np.abs(var.values - fr[..., None])
        if len(dp) > 2 and _ratio(dp)[1]:
            # no monotone sequence: at least the last difference at the finest preset
            last = np.abs(var.values[..., -1] - var.values[..., -2])
            err[..., -1] = np.where(np.isfinite(p), err[..., -1], last)
        out[f"{q}_error"] = (var.dims, err, {"units": units, "long_name":
                                             f"{long_name}: estimated discretisation error"})
        with np.errstate(invalid="ignore", divide="ignore"):
            rel = err / np.abs(fr[..., None])
        out[f"{q}_relative_error"] = (var.dims, rel, {
            "units": "1", "long_name": f"{long_name}: estimated relative discretisation "
            "error"})
    return out


def convergence(campaigns: dict[str, str | Path], arrivals: dict[str, float] | None = None,
                ) -> xr.Dataset:
    """The convergence dataset of the campaigns (``{preset: campaign.nc}``)."""
    opened = {k: xr.load_dataset(p, decode_timedelta=False) for k, p in campaigns.items()}
    ds = estimate(stack(opened, arrivals))
    ds.attrs.update(provenance(
        "Convergence of the campaign's numbers with the particle spacing",
        code_version=code_versions(c.attrs.get("code_version", "") for c in opened.values()),
        inputs=[str(p) for p in campaigns.values()]))
    ds.attrs.update(assumed_order_two_presets=ASSUMED_ORDER,
                    comment=__doc__.split("\n\n", 1)[1])
    return ds


def error_table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per (quantity, preset): the largest relative error estimate over the runs
    (and thresholds, windows), the run it comes from, the largest absolute error (in the
    quantity's units: the one to read where a value is near zero), the median observed
    order, how many values it is over, ``lower_bound`` (1 where the largest error's
    observed order is below `MIN_ORDER` or not observed, so that error is a lower
    bound) and, with four presets or more, ``order_coarser``, the median order over the
    three presets below the finest (NaN otherwise)."""
    rows = []
    for q in list(QUANTITIES) + [f"front_travel_{t:g}s" for t in FRONT_TIMES] + \
            ["dambreak_arrival"]:
        if f"{q}_relative_error" not in ds:
            continue
        rel = ds[f"{q}_relative_error"]
        order = ds[f"{q}_order"]
        oc = ds[f"{q}_order_coarser"].values.ravel() if f"{q}_order_coarser" in ds else \
            np.array([np.nan])
        order_coarser = float(np.nanmedian(oc)) if np.isfinite(oc).any() else np.nan
        for res in ds["resolution"].values:
            v = rel.sel(resolution=res)
            vals = v.values.ravel()
            ok = np.isfinite(vals)
            if not ok.any():
                continue
            k = int(np.nanargmax(np.where(ok, vals, -np.inf)))
            idx = np.unravel_index(k, v.shape)
            run = str(v["run"].values[idx[0]]) if "run" in v.dims else ""
            o = order.values.ravel()
            worst_order = float(order.values[idx]) if order.ndim else float(order.values)
            rows.append({"quantity": q, "preset": str(res),
                         "relative_error": float(vals[k]), "worst_run": run,
                         "error_max": float(np.nanmax(ds[f"{q}_error"].sel(
                             resolution=res).values)),
                         "units": ds[q].attrs.get("units", ""),
                         "order": float(np.nanmedian(o)) if np.isfinite(o).any()
                         else np.nan, "values": int(ok.sum()),
                         "lower_bound": int(is_lower_bound(worst_order)),
                         "order_coarser": order_coarser})
    return pd.DataFrame(rows, columns=["quantity", "preset", "relative_error", "worst_run",
                                       "error_max", "units", "order", "values",
                                       "lower_bound", "order_coarser"])


def write_convergence(campaigns: dict[str, str | Path], out_nc: str | Path,
                      errors_tsv: str | Path | None = None,
                      arrivals: dict[str, float] | None = None) -> xr.Dataset:
    """Write convergence.nc (atomically) and, with ``errors_tsv``, `error_table`."""
    ds = convergence(campaigns, arrivals)
    write_dataset(ds, out_nc)
    if errors_tsv is not None:
        write_error_table(error_table(ds), errors_tsv, ds)
    return ds


def write_error_table(df: pd.DataFrame, path: str | Path, ds: xr.Dataset) -> None:
    """The error table as TSV with a header saying where it came from."""
    from sph.io import atomic_path
    presets = ", ".join(f"{r} (dp {1000 * d:g} mm)" for r, d in
                        zip(ds["resolution"].values, ds["dp"].values, strict=True))
    head = ("# Estimated discretisation error of each campaign number per preset: the "
            "largest relative error\n# |f - f_R| / |f_R| over the runs "
            f"{', '.join(map(str, ds['run'].values))} (analysis/convergence.py), from\n# "
            f"python -m analysis convergence ({ds.attrs.get('date_created', '')}; presets "
            f"{presets};\n# code "
            f"{ds.attrs.get('code_version', '')}). With two presets the order is assumed "
            "1 (module docstring);\n# lower_bound 1: the worst value's observed order is below "
            f"{MIN_ORDER:g} (extrapolated at {MIN_ORDER:g}) or not observed (the last "
            "difference), so its error is a lower bound;\n# order_coarser: with four presets "
            "or more, the median order over the three below the finest (where it differs "
            "from order,\n# the coarsest level is pre-asymptotic and the estimate rests on "
            "the last halving).\n")
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_path(path) as tmp:
        tmp.write_text(head + df.to_csv(sep="\t", index=False, float_format="%.4g"))
