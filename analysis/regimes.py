"""Regime classifier (science.md section 5): label a run from measured features.

The six regimes form a continuum, so the classifier scores each of them from fuzzy
memberships of measured features and reports the best one, a confidence (its score minus
the runner-up's, 0 = a tie, 1 = only one regime fits) and the features that decided it.
Parameters (h_b, tau_y_b) enter only through the measurements; nothing is looked up.

Features (from a run's diagnostics.nc and its control's):

``reach_ratio``
    combined-front position at the reach time over the control's.
``bed_momentum_fraction``
    time mean of ``sum_b / (sum_s + sum_b)`` over the momentum window.
``bed_entrained``
    mass fraction of bed material displaced by more than a particle spacing, at the reach
    time (or the run's last frame).
``penetration_ratio``
    deepest penetration of surge material into the recess over ``h_b`` (0 without a bed).
``dam_fraction``
    fraction of the frames with the surge over the bed (``x_front_surge >= 0``) in which a
    bed particle leads the combined front: a mobile dam of bed material.
``shear_zones``, ``plugs``, ``inflections``
    shape of the velocity profile at the reach time (`profile_shape`).

Memberships, each a linear ramp between two values (below the first 0, above the second 1;
an unmeasured feature counts 0.5, "no evidence"):

=================  ============================================  ==============
name               feature                                       ramp
=================  ============================================  ==============
mobilised          max of bed_momentum_fraction / bed_entrained  0.005-0.02 / 0.02-0.10
ahead              reach_ratio                                   1.00-1.05
entrained_all      bed_entrained                                 0.60-0.90
entrained_most     bed_entrained                                 0.30-0.60
dam                dam_fraction                                  0.20-0.50
deep               penetration_ratio                             0.30-0.60
bed_momentum       bed_momentum_fraction                         0.10-0.30
two_zones          shear_zones >= 2                              0 or 1
two_plugs          plugs >= 2                                    0 or 1
=================  ============================================  ==============

Scores (products; a profile membership enters as ``0.5 + 0.5 m``, supporting evidence that
cannot veto, because at coarse resolution a profile has few bins):

* rigid: ``1 - mobilised``
* surfing: ``mobilised (1 - entrained_most) (1 - dam) (1 - deep) (1 - ahead)``, one zone
* lubrication: ``mobilised entrained_all ahead (1 - dam) (1 - deep)``, one zone
* shallow ploughing: ``mobilised dam (1 - ahead) (1 - deep) entrained_most``, one zone
* deep ploughing: ``mobilised dam (1 - ahead) (1 - deep) (1 - entrained_most)``, two zones
* plunging: ``mobilised deep``, bed momentum, two zones with two plugs

The thresholds are ours, set from the regime descriptions of science.md section 5 (for
example "entirely entrained", "runs ahead of the control"); they are not the study's.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import xarray as xr
from scipy.signal import find_peaks

REGIMES = ("rigid", "surfing", "lubrication", "shallow_ploughing", "deep_ploughing",
           "plunging")
UNCLASSIFIED = -1
FEATURES = ("reach_ratio", "bed_momentum_fraction", "bed_entrained", "penetration_ratio",
            "dam_fraction", "shear_zones", "plugs", "inflections")
FEATURE_ATTRS = {
    "reach_ratio": ("1", "combined-front reach over the control's"),
    "bed_momentum_fraction": ("1", "time-mean bed share of down-slope momentum"),
    "bed_entrained": ("1", "mass fraction of bed material displaced at the reach time"),
    "penetration_ratio": ("1", "deepest surge penetration into the recess over h_b"),
    "dam_fraction": ("1", "fraction of frames with bed material leading the front"),
    "shear_zones": ("1", "shear zones in the velocity profile at the reach time"),
    "plugs": ("1", "plugs (moving, unsheared layers) in the velocity profile"),
    "inflections": ("1", "gradient dips between shear zones in the velocity profile"),
}


def ramp(x: float, lo: float, hi: float) -> float:
    """0 below ``lo``, 1 above ``hi``, linear between; 0.5 for an unmeasured (NaN) x."""
    if not np.isfinite(x):
        return 0.5
    return float(np.clip((x - lo) / (hi - lo), 0.0, 1.0))


def profile_shape(u: np.ndarray, z: np.ndarray, moving: float = 0.05,
                  peak: float = 0.3, plug: float = 0.15) -> dict:
    """Count shear zones, plugs and inflections of a velocity profile ``u(z)``.

    The profile is cut to its occupied bins; ``g = du/dz`` is normalised by its maximum.
    A shear zone is a peak of ``g`` (boundary peaks included) of height and prominence at
    least ``peak``; a plug is a run of at least two bins moving faster than ``moving`` of
    the top speed with ``g`` below ``plug``; an inflection is a dip of ``g`` between two
    neighbouring shear zones that stays above ``plug`` (a kink, not a plug between them).
    """
    ok = np.isfinite(u)
    u, z = np.asarray(u, float)[ok], np.asarray(z, float)[ok]
    none = {"shear_zones": np.nan, "plugs": np.nan, "inflections": np.nan}
    if u.size < 3 or np.max(np.abs(u)) <= 0:
        return none
    g = np.gradient(u, z)
    gmax = np.max(g)
    if gmax <= 0:
        return none
    gn = g / gmax
    padded = np.concatenate([[-1.0], gn, [-1.0]])
    peaks, _ = find_peaks(padded, height=peak, prominence=peak)
    peaks = peaks - 1
    fast = u > moving * np.max(u)
    calm = fast & (gn < plug)
    plugs, run = 0, 0
    for c in calm:
        run = run + 1 if c else 0
        if run == 2:
            plugs += 1
    inflections = sum(1 for a, b in zip(peaks[:-1], peaks[1:], strict=False)
                      if gn[a:b + 1].min() >= plug)
    return {"shear_zones": float(len(peaks)), "plugs": float(plugs),
            "inflections": float(inflections)}


def _profile_at(diag: xr.Dataset, when: float) -> tuple[np.ndarray, np.ndarray]:
    t = diag["t_segment"].values
    have = np.flatnonzero(t <= when + 1e-9)
    if have.size == 0:
        return np.array([]), np.array([])
    k = int(have[-1])
    return diag["u_profile"].values[k], diag["z"].values


def features(diag: xr.Dataset, control: xr.Dataset | None, reach_time: float = 10.0
             ) -> dict[str, float]:
    """The classifier's features of one run (module docstring), NaN where unmeasurable."""
    h_b = float(diag.attrs.get("h_b", 0.0))
    t = diag["t_segment"].values
    reach = float(diag["reach"])
    c_reach = float(control["reach"]) if control is not None else np.nan
    reach_ratio = reach / c_reach if np.isfinite(c_reach) and c_reach > 0 else np.nan
    disp = diag["bed_displaced_fraction"].values
    k = np.flatnonzero((t <= reach_time + 1e-9) & np.isfinite(disp))
    entrained = float(disp[k[-1]]) if k.size else (0.0 if h_b == 0 else np.nan)
    pen = float(np.nanmax(diag["surge_penetration"].values)) if t.size else np.nan
    on_bed = diag["x_front_surge"].values >= 0.0
    leads = diag["bed_leads"].values
    dam = float(leads[on_bed].mean()) if on_bed.any() else 0.0
    u, z = _profile_at(diag, reach_time)
    shape = profile_shape(u, z) if u.size else profile_shape(np.array([]), np.array([]))
    return {
        "reach_ratio": reach_ratio,
        "bed_momentum_fraction": float(diag["bed_momentum_fraction_mean"]),
        "bed_entrained": entrained,
        "penetration_ratio": pen / h_b if h_b > 0 else 0.0,
        "dam_fraction": dam,
        **shape,
    }


@dataclass(frozen=True)
class Classification:
    """A run's regime: index into `REGIMES`, confidence, every score, and why."""

    regime: int
    confidence: float
    scores: tuple[float, ...]
    reason: str

    @property
    def name(self) -> str:
        return REGIMES[self.regime] if self.regime >= 0 else "unclassified"


def _soft(m: float) -> float:
    return 0.5 + 0.5 * m


def classify(f: dict[str, float]) -> Classification:
    """Score the six regimes from the features ``f`` (module docstring for the rules)."""
    mob = max(ramp(f["bed_momentum_fraction"], 0.005, 0.02), ramp(f["bed_entrained"], 0.02, 0.10))
    m = {
        "mobilised": mob,
        "ahead": ramp(f["reach_ratio"], 1.00, 1.05),
        "entrained_all": ramp(f["bed_entrained"], 0.60, 0.90),
        "entrained_most": ramp(f["bed_entrained"], 0.30, 0.60),
        "dam": ramp(f["dam_fraction"], 0.20, 0.50),
        "deep": ramp(f["penetration_ratio"], 0.30, 0.60),
        "bed_momentum": ramp(f["bed_momentum_fraction"], 0.10, 0.30),
        "two_zones": (0.5 if not np.isfinite(f["shear_zones"])
                      else float(f["shear_zones"] >= 2)),
        "two_plugs": 0.5 if not np.isfinite(f["plugs"]) else float(f["plugs"] >= 2),
    }
    one_zone = _soft(1.0 - m["two_zones"])
    # each rule: the factors (membership name, True for 1 - m) whose product is the score
    rules = {
        "rigid": [("mobilised", True)],
        "surfing": [("mobilised", False), ("entrained_most", True), ("dam", True),
                    ("deep", True), ("ahead", True)],
        "lubrication": [("mobilised", False), ("entrained_all", False), ("ahead", False),
                        ("dam", True), ("deep", True)],
        "shallow_ploughing": [("mobilised", False), ("dam", False), ("ahead", True),
                              ("deep", True), ("entrained_most", False)],
        "deep_ploughing": [("mobilised", False), ("dam", False), ("ahead", True),
                           ("deep", True), ("entrained_most", True)],
        "plunging": [("mobilised", False), ("deep", False)],
    }
    profile = {
        "rigid": 1.0, "surfing": one_zone, "lubrication": one_zone,
        "shallow_ploughing": one_zone, "deep_ploughing": _soft(m["two_zones"]),
        "plunging": _soft(m["two_zones"] * m["two_plugs"]) * _soft(m["bed_momentum"]),
    }
    scores = []
    for name in REGIMES:
        s = profile[name]
        for key, neg in rules[name]:
            s *= (1.0 - m[key]) if neg else m[key]
        scores.append(float(s))
    order = np.argsort(scores)[::-1]
    best, second = int(order[0]), int(order[1])
    conf = float(np.clip(scores[best] - scores[second], 0.0, 1.0))
    parts = [f"{'not ' if neg else ''}{key} {(1 - m[key]) if neg else m[key]:.2f}"
             for key, neg in rules[REGIMES[best]]]
    if profile[REGIMES[best]] != 1.0:
        parts.append(f"profile {profile[REGIMES[best]]:.2f} (shear zones "
                     f"{f['shear_zones']:.0f}, plugs {f['plugs']:.0f})")
    shown = ", ".join(f"{k}={f[k]:.3g}" for k in FEATURES)
    reason = (f"{REGIMES[best]} {scores[best]:.2f} over {REGIMES[second]} "
              f"{scores[second]:.2f}: " + "; ".join(parts) + f" [{shown}]")
    return Classification(best, conf, tuple(scores), reason)
