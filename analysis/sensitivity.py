"""The sensitivity campaign's reduction (science.md section 6; validation.md section 6).

Reads only what ``sph run`` writes (``frames.nc``, ``run.json``) for each row of a
sensitivity plan (``config/plans/sensitivity*.tsv``: run_id, c0, mu_reg, dp, h_over_dp,
cfl, viscosity, shifting, density_diffusion, time_stepping; ``c0`` may be ``auto``, the
solver's choice from the scene, whose value ``run.json`` records) and gives, per run:

* **cost**: ``wall_seconds`` (the stepping loop, from run.json), ``core_seconds`` =
  wall x numba threads, ``particle_steps`` = particles (walls included) x acoustic steps
  (the sub-steps of ``time_stepping: dual``), ``steps`` (advection steps for dual) and
  ``acoustic_steps``;
* **error against the finest run of the same physics**. Runs of one ``mu_reg`` (the only
  physical parameter the plan varies; ``c0`` and the rest are numerics) form a group; its
  reference is the completed run with the smallest ``dp``, then the largest ``c0``, then
  the smallest ``cfl``, then the defaults (implicit, shifting on, diffusion on, h/dp 1.3,
  acoustic time stepping: the finest step), then the highest cost. Errors:

  - ``profile_l2``: the velocity profile ``u(z)`` at ``PROFILE_TIME`` = 0.4 s in the
    window 250 mm downstream of the gate (10 mm long, widened to two particle spacings
    with `analysis.diagnostics.widened`), mass-weighted means in bins one ``dp`` high
    (`profile_edges`, `binned_mean`), linearly interpolated onto a common grid of the
    plan's finest ``dp``; ``||u - u_ref||_2 / ||u_ref||_2`` over the grid points where
    both are defined;
  - ``front_error``: ``|x_f - x_f,ref| / (x_f,ref - x_gate)`` at ``END_TIME`` = 0.8 s, the
    front (`fronts`: frontmost surge particle) relative to the reference's run-out;
  - ``depth_error``: ``|h - h_ref| / h_ref`` at 0.8 s, ``h`` the surge depth in the
    profile window (highest particle centre + dp/2);

* **stability**: ``status``, the guard that stopped a failed run and when (run.json);
  tensile instability from the frames' positions (`pair_measures`, scipy cKDTree): the
  minimum nearest-neighbour distance over all frames in units of ``dp``
  (``min_pair_dp``; validation.md section 6.1 flags below ``TENSILE_DP`` = 0.5) and the
  clumping measure ``clumped_fraction``, the largest fraction over frames of particles
  whose nearest neighbour is closer than 0.5 dp (0 on a lattice);
* the **Pareto front** of (core-seconds, profile error) over the completed runs of a group
  (`pareto_front`), and the cheapest run within ``TOLERANCE`` = 5 % of the reference
  (`recommend`).

`reduce_runs` returns the dataset (dim ``run``), `write_sensitivity` writes it (CF
attributes, `analysis.ncio`) and a TSV table.
"""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import xarray as xr
from scipy.spatial import cKDTree

from .diagnostics import binned_mean, fronts, profile_edges, widened
from .frames import SURGE, open_frames, particle_mass, run_meta
from .ncio import provenance, write_dataset

PROFILE_TIME = 0.4          # s after the gate opens (science.md section 6)
END_TIME = 0.8              # s: front and surge depth
WINDOW_OFFSET = 0.25        # m downstream of the gate: the window's centre
WINDOW_LENGTH = 0.010       # m
TENSILE_DP = 0.5            # minimum pair distance [dp] below which a run is tensile-unstable
TOLERANCE = 0.05            # "within 5 % of the finest run"
PLAN_COLUMNS = ("run_id", "c0", "mu_reg", "dp", "h_over_dp", "cfl", "viscosity", "shifting",
                "density_diffusion", "time_stepping")


# -- measures on arrays (tested on synthetic data) -------------------------------------
def pair_measures(x: np.ndarray, z: np.ndarray, dp: float,
                  threshold: float = TENSILE_DP) -> tuple[float, float]:
    """Minimum nearest-neighbour distance [dp] and the fraction of particles whose nearest
    neighbour is closer than ``threshold`` dp (NaN positions, outflowed particles, ignored)."""
    ok = np.isfinite(x) & np.isfinite(z)
    pts = np.column_stack([x[ok], z[ok]])
    if len(pts) < 2:
        return math.nan, math.nan
    d, _ = cKDTree(pts).query(pts, k=2)
    nn = d[:, 1] / dp
    return float(nn.min()), float(np.mean(nn < threshold))


def profile_l2(u: np.ndarray, u_ref: np.ndarray) -> float:
    """``||u - u_ref|| / ||u_ref||`` over the points where both profiles are defined."""
    ok = np.isfinite(u) & np.isfinite(u_ref)
    if not ok.any():
        return math.nan
    ref = float(np.sqrt(np.sum(u_ref[ok] ** 2)))
    return float(np.sqrt(np.sum((u[ok] - u_ref[ok]) ** 2)) / ref) if ref > 0 else math.nan


def pareto_front(cost, error) -> np.ndarray:
    """Boolean mask of the non-dominated points (lower cost and lower error are better;
    NaN points are never on the front; of exact ties the first is kept)."""
    cost, error = np.asarray(cost, float), np.asarray(error, float)
    ok = np.isfinite(cost) & np.isfinite(error)
    on = np.zeros(cost.shape, bool)
    best = math.inf
    for i in sorted(np.flatnonzero(ok), key=lambda i: (cost[i], error[i])):
        if error[i] < best:
            on[i] = True
            best = error[i]
    return on


# -- one run --------------------------------------------------------------------------
def _frame_at(times: np.ndarray, t: float) -> int | None:
    i = int(np.argmin(np.abs(times - t)))
    return i if abs(times[i] - t) < 0.26 * (times[1] - times[0] if len(times) > 1 else 1) else None


def _record(run_dir: Path) -> dict:
    """Status, guard and cost of one run, from its run.json."""
    rec = json.loads((run_dir / "run.json").read_text())
    out = {
        "status": rec.get("status", "missing"),
        "guard": (rec.get("failure") or {}).get("guard", ""),
        "failure_time": float((rec.get("failure") or {}).get("time", math.nan)),
        "wall_seconds": float(rec.get("wall_seconds") or math.nan),
        "threads": int(rec.get("threads") or 1),
        "steps": int(rec.get("steps") or 0),
        "acoustic_steps": int(rec.get("acoustic_substeps") or rec.get("steps") or 0),
        "particles": int(rec.get("particles") or 0),
        "fluid_particles": int(rec.get("fluid_particles") or 0),
        "t_reached": float(rec.get("time", math.nan)),
        "cg_iterations_mean": float((rec.get("viscous_solver") or {}).get(
            "iterations_mean", math.nan) or math.nan),
        # the c0 the run used (c0: auto resolves it from the scene, sph/soundspeed.py)
        "c0_used": float((rec.get("sound_speed") or {}).get("c0", math.nan)),
    }
    counts = rec.get("dt_active_limit_counts") or {}
    out["dt_bound"] = max(counts, key=counts.get) if counts else ""
    out["core_seconds"] = out["wall_seconds"] * out["threads"]
    out["particle_steps"] = float(out["particles"]) * out["acoustic_steps"]
    return out


def run_measures(run_dir: str | Path, z_grid: np.ndarray) -> dict:
    """Cost, stability and the raw quantities the errors need, for one run folder."""
    run_dir = Path(run_dir)
    out = _record(run_dir)
    out["profile"] = np.full(z_grid.shape, np.nan)
    out.update(front=math.nan, depth=math.nan, min_pair_dp=math.nan, clumped_fraction=math.nan)
    fpath = run_dir / "frames.nc"
    if not fpath.exists():
        return out
    with open_frames(fpath) as fr:
        meta = run_meta(fr)
        dp = meta.dp
        scene = meta.config["scene"]
        x_gate = float(scene.get("x_gate", -1.26))
        out["x_gate"] = x_gate
        times = fr["time"].values.astype(float)
        phase = fr["phase"].values.astype(int)
        mass = particle_mass(fr, meta)
        x_all, z_all, u_all = fr["x"].values, fr["z"].values, fr["u"].values
        mins, fracs = [], []
        for k in range(len(times)):
            m, f = pair_measures(x_all[k], z_all[k], dp)
            mins.append(m)
            fracs.append(f)
        out["min_pair_dp"] = float(np.nanmin(mins)) if np.isfinite(mins).any() else math.nan
        out["clumped_fraction"] = float(np.nanmax(fracs)) if np.isfinite(fracs).any() else math.nan
        c = x_gate + WINDOW_OFFSET
        lo, hi = widened((c - WINDOW_LENGTH / 2, c + WINDOW_LENGTH / 2), 2 * dp)
        k = _frame_at(times, PROFILE_TIME)
        if k is not None:
            x, z, u = x_all[k], z_all[k], u_all[k]
            sel = np.isfinite(x) & (x >= lo) & (x < hi) & (phase == SURGE)
            if sel.any():
                edges = profile_edges(0.0, float(z[sel].max()) + 0.5 * dp, dp)
                mean, _ = binned_mean(z[sel], u[sel], edges, weights=mass[sel])
                centres = 0.5 * (edges[:-1] + edges[1:])
                good = np.isfinite(mean)
                if good.sum() >= 2:
                    inside = (z_grid >= centres[good][0]) & (z_grid <= centres[good][-1])
                    out["profile"][inside] = np.interp(z_grid[inside], centres[good],
                                                       mean[good])
        k = _frame_at(times, END_TIME)
        if k is not None:
            x, z = x_all[k], z_all[k]
            out["front"] = fronts(x, z, phase)[0]
            sel = np.isfinite(x) & (x >= lo) & (x < hi) & (phase == SURGE)
            if sel.any():
                out["depth"] = float(z[sel].max()) + 0.5 * dp
    return out


# -- the campaign ---------------------------------------------------------------------
def _reference_order(plan: pd.DataFrame) -> pd.Series:
    """Sort key of the reference choice (module docstring): lower is preferred."""
    default = ((plan["viscosity"] == "implicit") & (plan["shifting"] == "on")
               & (plan["density_diffusion"] > 0) & np.isclose(plan["h_over_dp"], 1.3)
               & (plan["time_stepping"] == "acoustic"))
    return pd.Series(list(zip(plan["dp"], -plan["c0"], plan["cfl"], ~default, strict=True)),
                     index=plan.index)


def reduce_runs(plan: pd.DataFrame, run_dirs: dict[str, str | Path],
                plan_file: str = "") -> xr.Dataset:
    """The sensitivity dataset (dim ``run``) from a plan and each run's folder."""
    plan = plan.reset_index(drop=True).copy()
    missing = [c for c in PLAN_COLUMNS if c not in plan.columns]
    if missing:
        raise ValueError(f"sensitivity plan: missing columns {missing}")
    plan["run_id"] = plan["run_id"].astype(str)
    c0_auto = plan["c0"].astype(str).str.strip() == "auto"
    dp_min = float(plan["dp"].min())
    z_grid = dp_min * (np.arange(int(np.ceil(0.2 / dp_min))) + 0.5)
    meas = [run_measures(run_dirs[r], z_grid) for r in plan["run_id"]]
    n = len(plan)
    get = lambda key: np.array([m.get(key, math.nan) for m in meas])  # noqa: E731
    profiles = np.vstack([m["profile"] for m in meas]) if n else np.zeros((0, len(z_grid)))
    completed = get("status") == "completed"
    # c0 as used: the plan's value, or for c0 = auto the one run.json records (NaN if
    # the run never started)
    plan["c0"] = np.where(c0_auto, get("c0_used"), pd.to_numeric(
        plan["c0"].where(~c0_auto), errors="coerce")).astype(float)

    ref_idx = np.full(n, -1)
    order = _reference_order(plan)
    for _mu, grp in plan.groupby("mu_reg"):
        cand = [i for i in grp.index if completed[i] and np.isfinite(profiles[i]).any()]
        if not cand:
            continue
        best = min(cand, key=lambda i: (order[i], -meas[i]["particle_steps"]))
        ref_idx[grp.index] = best
    err_p, err_f, err_h = (np.full(n, math.nan) for _ in range(3))
    for i in range(n):
        r = ref_idx[i]
        if r < 0 or not completed[i]:
            continue
        err_p[i] = profile_l2(profiles[i], profiles[r])
        xg = meas[r].get("x_gate", math.nan)
        err_f[i] = abs(meas[i]["front"] - meas[r]["front"]) / (meas[r]["front"] - xg)
        err_h[i] = abs(meas[i]["depth"] - meas[r]["depth"]) / meas[r]["depth"]
    cost = get("core_seconds").astype(float)
    pareto = np.zeros(n, bool)
    within = np.zeros(n, bool)
    for _mu, grp in plan.groupby("mu_reg"):
        idx = np.asarray(grp.index)
        pareto[idx] = pareto_front(cost[idx], err_p[idx])
    within = np.isfinite(err_p) & (err_p <= TOLERANCE)
    tensile = np.isfinite(get("min_pair_dp")) & (get("min_pair_dp").astype(float) < TENSILE_DP)

    def var(values, units, long_name, **attrs):
        return ("run", np.asarray(values), {"units": units, "long_name": long_name, **attrs})

    s = lambda key: np.array([str(m[key]) for m in meas], dtype=object)  # noqa: E731
    ids = plan["run_id"].to_numpy(dtype=object)
    ds = xr.Dataset(
        {
            "c0": var(plan["c0"], "m s-1", "numerical speed of sound (as used)"),
            "c0_auto": var(c0_auto.to_numpy().astype("i1"), "1",
                           "c0 chosen by the solver from the scene (plan c0 = auto)",
                           flag_values=np.array([0, 1], "i1"), flag_meanings="no yes"),
            "mu_reg": var(plan["mu_reg"], "Pa s", "viscosity cap of the regularised law"),
            "dp": var(plan["dp"], "m", "particle spacing"),
            "h_over_dp": var(plan["h_over_dp"], "1", "smoothing length over spacing"),
            "cfl": var(plan["cfl"], "1", "CFL factor A_CFL"),
            "viscosity": var(plan["viscosity"].astype(str).to_numpy(dtype=object), "1",
                             "viscous treatment (implicit|explicit)"),
            "shifting": var(plan["shifting"].astype(str).to_numpy(dtype=object), "1",
                            "particle shifting (on: lind | delta-plus | off)"),
            "density_diffusion": var(plan["density_diffusion"], "1",
                                     "Fourtakas density-diffusion delta (0 = off)"),
            "time_stepping": var(plan["time_stepping"].astype(str).to_numpy(dtype=object),
                                 "1", "time stepping (acoustic|dual)"),
            "status": var(s("status"), "1", "run status from run.json"),
            "guard": var(s("guard"), "1", "stability guard that stopped the run ('' if none)"),
            "failure_time": var(get("failure_time").astype(float), "s",
                                "time the guard tripped (NaN if none)"),
            "t_reached": var(get("t_reached").astype(float), "s", "simulated time reached"),
            "dt_bound": var(s("dt_bound"), "1", "time-step bound active most often"),
            "wall_seconds": var(get("wall_seconds").astype(float), "s",
                                "wall time of the stepping loop (run.json, compile excluded)"),
            "threads": var(get("threads").astype(int), "1", "numba threads"),
            "core_seconds": var(cost, "s", "wall seconds x threads"),
            "steps": var(get("steps").astype(int), "1", "time steps (advection steps for "
                         "dual time stepping)"),
            "acoustic_steps": var(get("acoustic_steps").astype(int), "1",
                                  "acoustic steps (dual: sub-steps)"),
            "particles": var(get("particles").astype(int), "1", "particles, walls included"),
            "fluid_particles": var(get("fluid_particles").astype(int), "1", "fluid particles"),
            "particle_steps": var(get("particle_steps").astype(float), "1",
                                  "particles x acoustic steps"),
            "cg_iterations_mean": var(get("cg_iterations_mean").astype(float), "1",
                                      "mean viscous-solver iterations per step"),
            "reference": var(np.where(ref_idx >= 0, ids[np.maximum(ref_idx, 0)], ""), "1",
                             "run the errors are measured against (finest of the same mu_reg)"),
            "profile_l2": var(err_p, "1", "relative L2 error of the velocity profile",
                              sampling=f"u(z) at t = {PROFILE_TIME} s, window {WINDOW_LENGTH} m "
                              f"long {WINDOW_OFFSET} m downstream of the gate"),
            "front_error": var(err_f, "1", "front-position error over the reference's run-out",
                               sampling=f"t = {END_TIME} s"),
            "depth_error": var(err_h, "1", "relative surge-depth error in the window",
                               sampling=f"t = {END_TIME} s"),
            "x_front": var(get("front").astype(float), "m", "surge front (frontmost particle)",
                           sampling=f"t = {END_TIME} s"),
            "surge_depth": var(get("depth").astype(float), "m",
                               "surge depth in the profile window (top particle + dp/2)",
                               sampling=f"t = {END_TIME} s"),
            "min_pair_dp": var(get("min_pair_dp").astype(float), "1",
                               "minimum nearest-neighbour distance over all frames, in dp"),
            "clumped_fraction": var(get("clumped_fraction").astype(float), "1",
                                    f"largest fraction over frames of particles with a "
                                    f"neighbour closer than {TENSILE_DP} dp"),
            "tensile": var(tensile.astype("i1"), "1",
                           f"tensile instability: min_pair_dp below {TENSILE_DP}",
                           flag_values=np.array([0, 1], "i1"), flag_meanings="no yes"),
            "pareto": var(pareto.astype("i1"), "1", "on the Pareto front of its mu_reg group "
                          "(core_seconds, profile_l2)", flag_values=np.array([0, 1], "i1"),
                          flag_meanings="no yes"),
            "within_tolerance": var(within.astype("i1"), "1",
                                    f"profile_l2 <= {TOLERANCE}",
                                    flag_values=np.array([0, 1], "i1"), flag_meanings="no yes"),
            "u_profile": (("run", "z"), profiles,
                          {"units": "m s-1", "long_name": "mass-weighted mean u(z)",
                           "sampling": f"t = {PROFILE_TIME} s in the profile window, bins of "
                           "the run's dp interpolated to z"}),
        },
        coords={"run": ("run", ids, {"long_name": "run id (plan row)"}),
                "z": ("z", z_grid, {"units": "m", "long_name": "height above the floor"})},
    )
    code = ""
    for r in plan["run_id"]:
        try:
            code = json.loads((Path(run_dirs[r]) / "run.json").read_text()).get("code_version", "")
            break
        except (OSError, ValueError):
            continue
    ds.attrs.update(provenance("SPH sensitivity campaign: cost, error and stability", None,
                               code, inputs=[str(run_dirs[r]) for r in plan["run_id"]]))
    ds.attrs.update(plan=plan_file, profile_time=PROFILE_TIME, end_time=END_TIME,
                    tolerance=TOLERANCE, tensile_threshold_dp=TENSILE_DP)
    return ds


# -- the exact-solution group: the steady capped-HB film --------------------------------
def film_measures(run_dir: str | Path) -> dict:
    """Cost and the errors against the exact steady film of one film run (its last
    frame): ``film_profile_l2``, the relative L2 error of the mass-weighted ``u(z)`` in
    bins one dp high against `sph.exact.capped_film_profile` at the bins' mean heights,
    and ``film_surface_error``, the top particle row's mean speed over the exact speed at
    that row's mean height (in the plug: the surface speed), minus 1."""
    from sph.exact import capped_film_profile

    run_dir = Path(run_dir)
    out = _record(run_dir)
    out.update(film_profile_l2=math.nan, film_surface_error=math.nan)
    fpath = run_dir / "frames.nc"
    if out["status"] != "completed" or not fpath.exists():
        return out
    with open_frames(fpath) as fr:
        meta = run_meta(fr)
        ph = meta.config["phases"][0]
        depth = float(meta.config["scene"]["depth"])
        x, z, u = (fr[v].values[-1].astype(float) for v in ("x", "z", "u"))
        mass = particle_mass(fr, meta)
    ok = np.isfinite(x)
    z, u, mass = z[ok], u[ok], mass[ok]
    exact = lambda zz: capped_film_profile(  # noqa: E731
        np.clip(zz, 0.0, depth), depth, meta.slope_deg, ph["tau_y"], ph["k"], ph["n"],
        ph["mu_reg"], meta.rho0[0], meta.g)
    edges = profile_edges(0.0, float(z.max()) + 0.5 * meta.dp, meta.dp)
    mean, _ = binned_mean(z, u, edges, weights=mass)
    zc, _ = binned_mean(z, z, edges, weights=mass)
    good = np.isfinite(mean)
    out["film_profile_l2"] = profile_l2(mean[good], exact(zc[good]))
    top = z >= z.max() - 0.5 * meta.dp
    out["film_surface_error"] = float(u[top].mean() / float(exact(z[top].mean())) - 1.0)
    return out


def reduce_film(plan: pd.DataFrame, run_dirs: dict[str, str | Path]) -> xr.Dataset:
    """The exact-solution group's dataset (dim ``film_run``; variables ``film_*``)."""
    plan = plan.reset_index(drop=True).copy()
    c0_auto = plan["c0"].astype(str).str.strip() == "auto"
    meas = [film_measures(run_dirs[r]) for r in plan["run_id"].astype(str)]
    get = lambda key: np.array([m.get(key, math.nan) for m in meas])  # noqa: E731
    c0 = np.where(c0_auto, get("c0_used"), pd.to_numeric(plan["c0"].where(~c0_auto),
                                                         errors="coerce")).astype(float)
    err = get("film_profile_l2").astype(float)
    cost = get("core_seconds").astype(float)
    pareto = np.zeros(len(plan), bool)
    for _mu, grp in plan.groupby("mu_reg"):          # each cap is its own exact solution
        idx = np.asarray(grp.index)
        pareto[idx] = pareto_front(cost[idx], err[idx])

    def var(values, units, long_name, **attrs):
        return ("film_run", np.asarray(values), {"units": units, "long_name": long_name,
                                                 **attrs})

    obj = lambda col: plan[col].astype(str).to_numpy(dtype=object)  # noqa: E731
    return xr.Dataset(
        {
            "film_c0": var(c0, "m s-1", "numerical speed of sound (as used)"),
            "film_c0_auto": var(c0_auto.to_numpy().astype("i1"), "1", "c0 = auto",
                                flag_values=np.array([0, 1], "i1"), flag_meanings="no yes"),
            "film_mu_reg": var(plan["mu_reg"].astype(float), "Pa s", "viscosity cap"),
            "film_dp": var(plan["dp"].astype(float), "m", "particle spacing"),
            "film_h_over_dp": var(plan["h_over_dp"].astype(float), "1", "h / dp"),
            "film_cfl": var(plan["cfl"].astype(float), "1", "CFL factor A_CFL"),
            "film_viscosity": var(obj("viscosity"), "1", "viscous treatment"),
            "film_shifting": var(obj("shifting"), "1",
                                 "particle shifting (on: lind | delta-plus | off)"),
            "film_density_diffusion": var(plan["density_diffusion"].astype(float), "1",
                                          "density-diffusion delta (0 = off)"),
            "film_time_stepping": var(obj("time_stepping"), "1",
                                      "time stepping (acoustic|dual)"),
            "film_status": var(np.array([m["status"] for m in meas], dtype=object), "1",
                               "run status from run.json"),
            "film_guard": var(np.array([m["guard"] for m in meas], dtype=object), "1",
                              "stability guard that stopped the run ('' if none)"),
            "film_core_seconds": var(cost, "s", "wall seconds x threads"),
            "film_steps": var(get("steps").astype(int), "1", "time steps (advection steps "
                              "for dual time stepping)"),
            "film_acoustic_steps": var(get("acoustic_steps").astype(int), "1",
                                       "acoustic steps (dual: sub-steps)"),
            "film_particles": var(get("particles").astype(int), "1",
                                  "particles, walls included"),
            "film_profile_l2": var(err, "1", "relative L2 error of u(z) against the exact "
                                   "steady capped-HB film (sph.exact.capped_film_profile)",
                                   sampling="last frame (t = 1.2 s), bins one dp high"),
            "film_surface_error": var(get("film_surface_error").astype(float), "1",
                                      "surface speed over the exact one, minus 1",
                                      sampling="last frame, top particle row"),
            "film_pareto": var(pareto.astype("i1"), "1", "on the Pareto front of its "
                               "mu_reg group (film_core_seconds, film_profile_l2)",
                               flag_values=np.array([0, 1], "i1"), flag_meanings="no yes"),
        },
        coords={"film_run": ("film_run", plan["run_id"].astype(str).to_numpy(dtype=object),
                             {"long_name": "run id (film plan row)"})},
    )


def table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per run (every per-run variable), for the TSV and the README."""
    cols = [v for v in ds.data_vars if ds[v].dims == ("run",)]
    return pd.DataFrame({"run_id": ds["run"].values, **{c: ds[c].values for c in cols}})


def recommend(ds: xr.Dataset, mu_reg: float | None = None) -> pd.Series | None:
    """The cheapest completed, non-reference run within the tolerance (of one mu_reg)."""
    t = table(ds)
    t = t[(t["status"] == "completed") & (t["within_tolerance"] == 1)
          & (t["run_id"] != t["reference"]) & (t["tensile"] == 0)]
    if mu_reg is not None:
        t = t[np.isclose(t["mu_reg"], mu_reg)]
    return None if t.empty else t.sort_values("core_seconds").iloc[0]


def film_table(ds: xr.Dataset) -> pd.DataFrame:
    """One row per film run (the ``film_*`` variables, prefix dropped)."""
    cols = [v for v in ds.data_vars if ds[v].dims == ("film_run",)]
    return pd.DataFrame({"run_id": ds["film_run"].values,
                         **{c.removeprefix("film_"): ds[c].values for c in cols}})


def _write_tsv(frame: pd.DataFrame, path) -> None:
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    frame.to_csv(tmp, sep="\t", index=False, float_format="%.6g")
    tmp.replace(path)


def write_sensitivity(plan: pd.DataFrame, run_dirs: dict, nc_path, tsv_path,
                      plan_file: str = "", film_plan: pd.DataFrame | None = None,
                      film_dirs: dict | None = None, film_tsv_path=None) -> xr.Dataset:
    """Reduce both groups and write ``sensitivity.nc`` (dims ``run`` and ``film_run``)
    and the TSV tables."""
    ds = reduce_runs(plan, run_dirs, plan_file)
    if film_plan is not None and len(film_plan):
        ds = xr.merge([ds, reduce_film(film_plan, film_dirs)], combine_attrs="override")
    write_dataset(ds, nc_path)
    _write_tsv(table(ds), tsv_path)
    if film_tsv_path is not None and "film_run" in ds.dims:
        _write_tsv(film_table(ds), film_tsv_path)
    return ds
