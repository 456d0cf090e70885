"""The control surge against the study's timeline (issue 17 item 4; geometry.md).

The study's control front, on the segment clock, reaches the bed at about t = 2 s,
passes the 100-105 mm profile window at about t = 4 s and is near the end of the bed
zone, x = 0.3 m, at t = 8 s. Those observations are the ``control_front`` rows of
``config/observations.tsv`` (`sph.calibrate.read_observations`), so a comparison reruns
against whatever the table holds. For each, `control_timeline` gives the run's combined
front (``x_front_flow`` of the run's ``diagnostics.nc``) at that time, the difference,
and the run's travel since the segment started as a fraction of the study's (1 = on
time; the travel, not the position, because both start 83 mm upstream of the bed).
"""
from __future__ import annotations

import numpy as np
import pandas as pd
import xarray as xr

from sph.calibrate import read_observations


def front_at(t_segment: np.ndarray, x_front: np.ndarray, t: float) -> float:
    """A front series (``x_front_flow`` against ``t_segment``) at segment time ``t``,
    linear between frames; NaN where ``t`` is outside its finite frames."""
    ts, xf = np.asarray(t_segment, float), np.asarray(x_front, float)
    ok = np.isfinite(xf)
    ts, xf = ts[ok], xf[ok]
    return float(np.interp(t, ts, xf)) if ts.size and ts[0] <= t <= ts[-1] else np.nan


def control_timeline(diagnostics: xr.Dataset, observations: list[dict]) -> pd.DataFrame:
    """One row per ``control_front`` observation: ``t_s``, ``x_study_m``, ``x_run_m``,
    ``diff_m`` (run - study) and ``travel_ratio`` (run's travel / study's, both from the
    run's front at t = 0 on the segment clock)."""
    ts = diagnostics["t_segment"].values
    xf = diagnostics["x_front_flow"].values
    x0 = front_at(ts, xf, 0.0)
    rows = []
    for r in observations:
        if r["quantity"] != "control_front" or r["clock"] != "segment":
            continue
        t = r["t_s"]
        x = front_at(ts, xf, t)
        rows.append({"t_s": t, "x_study_m": r["x_m"], "x_run_m": x,
                     "diff_m": x - r["x_m"], "travel_ratio": (x - x0) / (r["x_m"] - x0)})
    if not rows:
        raise ValueError("the observations have no control_front row on the segment clock")
    return pd.DataFrame(rows)


def read_timeline(diagnostics_path, observations_path) -> pd.DataFrame:
    """`control_timeline` of a run's ``diagnostics.nc`` against an observations table."""
    with xr.open_dataset(diagnostics_path) as ds:
        return control_timeline(ds, read_observations(observations_path))
