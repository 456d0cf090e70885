"""The sensitivity campaign (analysis/sensitivity.py, analysis/figures/sensitivity.py,
workflow/rules/sensitivity.smk): measures on synthetic data, the charts, the dry runs of
both plans, and one pinned unstable / stable setting per failure mode the campaign maps."""
import copy
import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import xarray as xr
import yaml

from analysis.sensitivity import (
    PLAN_COLUMNS,
    TENSILE_DP,
    pair_measures,
    pareto_front,
    profile_l2,
    recommend,
    reduce_runs,
    table,
)
from tests.test_workflow import REPO, jobs, snakemake

BASE = yaml.safe_load((REPO / "config/sensitivity/base.yaml").read_text())


# -- measures -----------------------------------------------------------------------
def test_pareto_front_of_known_points():
    cost = [1.0, 2.0, 3.0, 4.0, 2.5, np.nan, 10.0]
    err = [0.5, 0.2, 0.3, 0.1, 0.2, 0.01, 0.1]
    # 0 (cheapest), 1, 3 are non-dominated; 2 dominated by 1; 4 ties 1 in error at a
    # higher cost; 5 has no cost; 6 ties 3 at a higher cost
    assert pareto_front(cost, err).tolist() == [True, True, False, True, False, False, False]


def test_profile_l2_of_a_known_pair():
    z = np.linspace(0, 1, 11)
    ref = z.copy()
    u = 1.1 * z                       # 10 % everywhere
    assert profile_l2(u, ref) == pytest.approx(0.1)
    u_nan = u.copy()
    u_nan[-3:] = np.nan                # only the common points count
    assert profile_l2(u_nan, ref) == pytest.approx(0.1)
    assert profile_l2(ref, ref) == 0.0
    assert np.isnan(profile_l2(np.full(3, np.nan), np.ones(3)))


def test_pair_measures_on_a_lattice_with_one_clumped_pair():
    dp = 0.004
    gx, gz = np.meshgrid(np.arange(10) * dp, np.arange(10) * dp)
    x, z = gx.ravel().copy(), gz.ravel().copy()
    m, f = pair_measures(x, z, dp)
    assert m == pytest.approx(1.0) and f == 0.0
    x[55] = x[54] + 0.3 * dp           # particle 55 moved to 0.3 dp from particle 54
    x = np.append(x, np.nan)           # an outflowed particle is ignored
    z = np.append(z, np.nan)
    m, f = pair_measures(x, z, dp)
    assert m == pytest.approx(0.3)
    assert f == pytest.approx(2 / 100)


# -- the reduction and the charts on synthetic run folders ---------------------------
def _fake_run(folder: Path, rid, dp, mu, c0, u_scale=1.0, status="completed", wall=10.0,
              guard=None, clump=False):
    """A run folder with a run.json and a frames.nc of a layer sheared as u = u_scale z."""
    folder.mkdir(parents=True)
    cfg = copy.deepcopy(BASE)
    cfg["numerics"].update(dp=dp, c0=c0)
    cfg["phases"][0]["mu_reg"] = mu
    times = np.round(np.arange(0, 0.81, 0.05), 6)
    gx, gz = np.meshgrid(np.arange(-0.1, 0.1, dp) + dp / 2, np.arange(0, 0.05, dp) + dp / 2)
    x, z = gx.ravel(), gz.ravel()
    if clump:
        x = x.copy()
        x[1] = x[0] + 0.2 * dp
    n = x.size
    X = np.tile(x, (len(times), 1)) + np.outer(times, np.full(n, 0.01))
    Z = np.tile(z, (len(times), 1))
    U = np.tile(u_scale * z * 10, (len(times), 1))
    ds = xr.Dataset({"x": (("time", "particle"), X), "z": (("time", "particle"), Z),
                     "u": (("time", "particle"), U),
                     "phase": ("particle", np.zeros(n, "i1")),
                     "mass": ("particle", np.full(n, 1000 * dp * dp))},
                    coords={"time": times, "t_segment": ("time", times)})
    ds.attrs["run_config"] = json.dumps(cfg)
    ds.to_netcdf(folder / "frames.nc")
    rec = {"status": status, "steps": int(1000 * 0.004 / dp), "wall_seconds": wall,
           "threads": 1, "particles": n, "fluid_particles": n, "time": 0.8,
           "dt_active_limit_counts": {"acoustic": 5, "viscous": 1},
           "viscous_solver": {"iterations_mean": 2.0}}
    if guard:
        rec["failure"] = {"guard": guard, "time": 0.3, "particle": 1, "message": guard}
    (folder / "run.json").write_text(json.dumps(rec))
    return {"run_id": rid, "c0": c0, "mu_reg": mu, "dp": dp, "h_over_dp": 1.3, "cfl": 0.2,
            "viscosity": "implicit", "shifting": "on", "density_diffusion": 0.1,
            "time_stepping": "acoustic"}


@pytest.fixture(scope="module")
def synthetic(tmp_path_factory):
    root = tmp_path_factory.mktemp("sens")
    rows = [_fake_run(root / "ref", "ref", 0.002, 1e4, 10.0, wall=100.0),
            _fake_run(root / "fine", "fine", 0.004, 1e4, 10.0, u_scale=1.02, wall=10.0),
            _fake_run(root / "cheap", "cheap", 0.004, 1e4, 1.0, u_scale=1.3, wall=5.0),
            _fake_run(root / "bad", "bad", 0.004, 1e4, 100.0, u_scale=1.01, wall=50.0),
            _fake_run(root / "boom", "boom", 0.004, 1e4, 1.0, status="failed", wall=1.0,
                      guard="density out of range", clump=True)]
    plan = pd.DataFrame(rows)[list(PLAN_COLUMNS)]
    return reduce_runs(plan, {r: root / r for r in plan["run_id"]})


def test_reduction_errors_reference_pareto_and_recommendation(synthetic):
    t = table(synthetic).set_index("run_id")
    assert (t["reference"] == "ref").all()
    assert t.loc["ref", "profile_l2"] == 0.0
    assert t.loc["fine", "profile_l2"] == pytest.approx(0.02, rel=0.05)
    assert t.loc["cheap", "profile_l2"] == pytest.approx(0.3, rel=0.05)
    assert np.isnan(t.loc["boom", "profile_l2"])
    assert t.loc["boom", "guard"] == "density out of range"
    assert t.loc["boom", "tensile"] == 1 and t.loc["ref", "tensile"] == 0
    assert t.loc["boom", "min_pair_dp"] == pytest.approx(0.2, abs=1e-6)
    # cheap (5 s, 30 %), fine (10 s, 2 %), ref (100 s, 0): "bad" (50 s, 1 %) is also on it
    assert set(t.index[t["pareto"] == 1]) == {"cheap", "fine", "bad", "ref"}
    assert t.loc["ref", "core_seconds"] == 100.0
    assert t.loc["fine", "particle_steps"] == t.loc["fine", "particles"] * t.loc["fine", "steps"]
    assert recommend(synthetic)["run_id"] == "fine"
    for v in synthetic.data_vars:
        assert "units" in synthetic[v].attrs and "long_name" in synthetic[v].attrs


def test_charts_render_with_the_expected_artists(synthetic, tmp_path):
    from matplotlib.collections import PathCollection

    from analysis.figures.sensitivity import cost_error, stability_map

    fig = cost_error(synthetic)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"
    texts = [t.get_text() for t in ax.texts]
    assert {"dp4 c10", "dp4 c1", "dp4 c100", "dp2 c10"} <= set(texts)   # every run labelled
    steps = [ln for ln in ax.lines if ln.get_drawstyle().startswith("steps")]
    assert len(steps) == 1 and len(steps[0].get_xdata()) == 4           # the Pareto front
    assert sum(isinstance(c, PathCollection) for c in ax.collections) >= 2
    fig.savefig(tmp_path / "ce.png")
    fig = stability_map(synthetic)
    assert [a.get_title() for a in fig.axes][:2] == ["dp = 2 mm", "dp = 4 mm"]
    assert any(t.get_text() == "rho at 0.30 s" for t in fig.axes[1].texts)   # guard, time
    assert len(fig.axes[1].collections) >= 4       # 3 runs + the tensile ring of "boom"
    fig.savefig(tmp_path / "sm.png")


FILM = yaml.safe_load((REPO / "config/sensitivity/film.yaml").read_text())


def _fake_film(folder: Path, rid, dp, scale=1.0, c0="auto", c0_used=3.4):
    """A film run folder whose last frame is the exact steady film times ``scale``."""
    from sph.exact import capped_film_profile

    folder.mkdir(parents=True)
    cfg = copy.deepcopy(FILM)
    cfg["numerics"].update(dp=dp, c0=c0)
    ph, depth = cfg["phases"][0], cfg["scene"]["depth"]
    gx, gz = np.meshgrid(np.arange(12) * dp + dp / 2, np.arange(round(depth / dp)) * dp
                         + dp / 2)
    x, z = gx.ravel(), gz.ravel()
    u = scale * capped_film_profile(z, depth, 24.0, ph["tau_y"], ph["k"], ph["n"],
                                    ph["mu_reg"], 1000.0)
    times = np.array([0.0, 1.2])
    ds = xr.Dataset({"x": (("time", "particle"), np.tile(x, (2, 1))),
                     "z": (("time", "particle"), np.tile(z, (2, 1))),
                     "u": (("time", "particle"), np.vstack([0 * u, u])),
                     "phase": ("particle", np.zeros(x.size, "i1")),
                     "mass": ("particle", np.full(x.size, 1000 * dp * dp))},
                    coords={"time": times, "t_segment": ("time", times)})
    ds.attrs.update(run_config=json.dumps(cfg), c0=c0_used)
    ds.to_netcdf(folder / "frames.nc")
    (folder / "run.json").write_text(json.dumps(
        {"status": "completed", "steps": 100, "wall_seconds": 4.0 / dp * 1e-3, "threads": 1,
         "particles": x.size, "time": 1.2, "sound_speed": {"c0": c0_used}}))
    return {"run_id": rid, "c0": c0, "mu_reg": 1e4, "dp": dp, "h_over_dp": 1.3,
            "cfl": 0.2, "viscosity": "implicit", "shifting": "off", "density_diffusion": 0.1,
            "time_stepping": "acoustic"}


def test_film_errors_against_the_exact_solution_and_auto_c0(tmp_path):
    from analysis.figures.sensitivity import cost_error
    from analysis.sensitivity import film_table, reduce_film

    rows = [_fake_film(tmp_path / "exact", "exact", 0.002),
            _fake_film(tmp_path / "fast", "fast", 0.004, scale=1.1, c0=10.0, c0_used=10.0)]
    ds = reduce_film(pd.DataFrame(rows), {r["run_id"]: tmp_path / r["run_id"] for r in rows})
    t = film_table(ds).set_index("run_id")
    # the exact profile, binned at the lattice's own heights, has no error; 10 % faster
    # everywhere is 10 % in L2 and at the surface
    assert t.loc["exact", "profile_l2"] == pytest.approx(0.0, abs=1e-12)
    assert t.loc["exact", "surface_error"] == pytest.approx(0.0, abs=1e-12)
    assert t.loc["fast", "profile_l2"] == pytest.approx(0.1, rel=1e-6)
    assert t.loc["fast", "surface_error"] == pytest.approx(0.1, rel=1e-6)
    # c0 as used: run.json's choice for c0 = auto, the plan's value otherwise
    assert t.loc["exact", "c0"] == 3.4 and t.loc["exact", "c0_auto"] == 1
    assert t.loc["fast", "c0"] == 10.0 and t.loc["fast", "c0_auto"] == 0
    merged = xr.merge([table_ds_stub(), ds], combine_attrs="override")
    fig = cost_error(merged)
    assert len(fig.axes) == 2 and fig.axes[1].get_yscale() == "log"
    assert {"dp2 c-auto(3.4)", "dp4 c10"} <= {x.get_text() for x in fig.axes[1].texts}


def table_ds_stub():
    """A main-group dataset of one completed reference run (for the two-panel chart)."""
    return xr.Dataset({k: ("run", np.array([v])) for k, v in {
        "core_seconds": 1.0, "profile_l2": 0.0, "status": "completed", "mu_reg": 1e4,
        "pareto": 1, "dp": 0.002, "c0": 10.0, "h_over_dp": 1.3, "cfl": 0.2,
        "viscosity": "implicit", "shifting": "on", "density_diffusion": 0.1,
        "time_stepping": "acoustic"}.items()},
        coords={"run": ["ref"]})


# -- the workflow -------------------------------------------------------------------
@pytest.mark.parametrize("plan,n", [("config/plans/sensitivity.tsv", None),
                                    ("config/plans/sensitivity_full.tsv", None)])
def test_dry_run_of_the_plans(tmp_path, plan, n):
    rows = pd.read_csv(REPO / plan, sep="\t", comment="#")
    res = snakemake(tmp_path, "-n", "--cores", "2", "sensitivity",
                    extra_config={"sensitivity_plan": plan})
    assert res.returncode == 0, res.stderr + res.stdout
    counts = jobs(res.stdout)
    assert counts["sensitivity_run"] == len(rows)
    film = pd.read_csv(REPO / "config/plans/sensitivity_film.tsv", sep="\t", comment="#")
    assert counts["sensitivity_film_run"] == len(film)
    assert counts["sensitivity_reduce"] == 1
    assert counts["sensitivity_cost_error"] == 1 and counts["sensitivity_stability_map"] == 1


def test_plan_rows_become_valid_run_files():
    from sph.config import validate

    for plan, base in (("sensitivity.tsv", BASE), ("sensitivity_full.tsv", BASE),
                       ("sensitivity_film.tsv", FILM)):
        rows = pd.read_csv(REPO / "config/plans" / plan, sep="\t", comment="#")
        assert list(rows.columns) == list(PLAN_COLUMNS)
        assert set(rows["viscosity"]) <= {"implicit", "explicit"}
        assert set(rows["shifting"]) <= {"on", "off", "delta-plus"}
        assert set(rows["time_stepping"]) <= {"acoustic", "dual"}
        for r in rows.itertuples():
            cfg = _run_file(r, base=base)
            if base is FILM:         # as sensitivity.smk makes it: periodic, 12 dp long
                cfg["scene"]["length"] = 12 * float(r.dp)
            validate(cfg, source=f"{plan}:{r.run_id}")


def _run_file(r, base=BASE, **time):
    cfg = copy.deepcopy(base)
    c0 = str(r.c0).strip()
    cfg["numerics"].update(c0=c0 if c0 == "auto" else float(c0), dp=float(r.dp),
                           h_over_dp=float(r.h_over_dp),
                           cfl=float(r.cfl), viscosity=r.viscosity,
                           density_diffusion=float(r.density_diffusion),
                           time_stepping=r.time_stepping)
    cfg["numerics"]["shifting"] = {"enabled": r.shifting != "off"}
    if r.shifting == "delta-plus":     # as sensitivity.smk reads the plans
        cfg["numerics"]["shifting"]["scheme"] = "delta-plus"
    if "consistent" in r:              # the tests' consistent pin (not a plan column)
        cfg["numerics"]["shifting"]["consistent"] = bool(r.consistent)
    if "wall_pressure" in r:           # the tests' wall pin (the plans keep the default)
        cfg["numerics"]["wall_pressure"] = r.wall_pressure
    cfg["phases"][0]["mu_reg"] = float(r.mu_reg)
    cfg["time"].update(time)
    return cfg


# -- pinned stability boundaries (the campaign's scene at dp = 8 mm, a few seconds) ---
def _flume(tmp_path, name, t_end, **row):
    from sph.config import validate
    from sph.simulation import run_simulation

    r = dict(c0=10.0, dp=0.008, h_over_dp=1.3, cfl=0.2, viscosity="implicit",
             density_diffusion=0.1, shifting="on", mu_reg=1e4, time_stepping="acoustic")
    r.update(row)
    cfg = validate(_run_file(pd.Series(r), t_end=t_end, output_interval=0.1))
    return run_simulation(cfg, tmp_path / name, progress="none", threads=1)


# One known-unstable and one known-stable setting per guarded failure mode (measured
# in the campaign's scene at dp = 8 mm):
# * too small a speed of sound (Mach ~ 1 in the dam break): c0 = 1 m/s trips "density
#   out of range" at 0.11 s on both schemes (the reservoir's top corner particle at the
#   back wall, which the wall no longer holds, rarefies below 500 kg/m3; with the walls'
#   pull, before 2026-12-18: 0.53 s acoustic, "time step collapse" at 0.105 s dual);
#   c0 = 10 m/s completes;
# * walls that pull: at the study's h/dp = 2.8 Adami's extrapolated wall pressure goes
#   negative beside the draining reservoir's free surface (down to -616 Pa) and pulls a
#   particle through the back wall, "particle through a wall" at 0.44 s acoustic, 0.41 s
#   dual (0.22 s at dp = 4 mm); the same pressure floored at zero (`wall_pressure:
#   clipped`, the default, sph/walls.py) completes 0.8 s at dp = 8 and 4 mm on both
#   schemes (2026-12-18).
# Both time-stepping schemes. The dual scheme's own parameters, the acoustic sub-step's
# CFL up to 1 and advection_cfl up to 1, tripped no guard in this scene: its failures
# are of accuracy, which the cost-error chart shows.
@pytest.mark.parametrize("key, unstable, stable, fixed, guards, t_end", [
    ("c0", 1.0, 10.0, {}, {"acoustic": "density out of range", "dual": "density out of range"},
     0.7),
    ("wall_pressure", "extrapolated", "clipped", {"h_over_dp": 2.8},
     {"acoustic": "particle through a wall", "dual": "particle through a wall"}, 0.6),
])
def test_guarded_failure_mode_boundary(tmp_path, key, unstable, stable, fixed, guards, t_end,
                                       scheme):
    bad = _flume(tmp_path, "bad", t_end, time_stepping=scheme, **fixed, **{key: unstable})
    assert bad["status"] == "failed"
    assert bad["failure"]["guard"] == guards[scheme]
    good = _flume(tmp_path, "good", t_end, time_stepping=scheme, **fixed, **{key: stable})
    assert good["status"] == "completed"


def _min_pair(run_dir, dp):
    with xr.open_dataset(run_dir / "frames.nc") as fr:
        return min(pair_measures(fr.x.values[k], fr.z.values[k], dp)[0]
                   for k in range(fr.sizes["time"]))


def test_tensile_pairing_with_and_without_shifting(tmp_path):
    # failure mode: tensile pairing (validation.md section 6.1: a pair closer than 0.5 dp).
    # Measured 2026-12-18 in the campaign's scene at dp = 8 mm over 0.4 s (acoustic, walls
    # `clipped`): with (lind) shifting the closest pair reaches 0.18 dp (20 pairs below
    # 0.5 dp at 0.4 s, at negative pressure), without it 0.38 dp: both flagged; with
    # delta-plus 0.66 dp (frames every 0.01 s; its close-pair weight on pairs closer than
    # 0.7 dp, sph/shifting.py; its first form, 0.40 dp, left a surface pair at the
    # draining reservoir's back wall). The collapse at the gate does it: the same
    # material at rest in a tank keeps its lattice (1.0 dp). The bounds leave about 10 %
    # to a change of round-off.
    on = _flume(tmp_path, "on", 0.4, shifting="on")
    assert on["status"] == "completed" and _min_pair(tmp_path / "on", 0.008) < 0.22
    off = _flume(tmp_path, "off", 0.4, shifting="off")
    assert off["status"] == "completed"
    assert 0.3 < _min_pair(tmp_path / "off", 0.008) < TENSILE_DP
    dplus = _flume(tmp_path, "dplus", 0.4, shifting="delta-plus")
    assert dplus["status"] == "completed"
    assert _min_pair(tmp_path / "dplus", 0.008) > 0.6
    from sph.config import validate
    from sph.simulation import run_simulation
    tank = validate({"scene": {"type": "still_tank", "width": 0.2, "depth": 0.1},
                     "phases": [dict(BASE["phases"][0])], "gravity": {"g": 9.81},
                     "numerics": {"dp": 0.008, "c0": 10.0},
                     "time": {"t_end": 0.4, "output_interval": 0.1}})
    assert run_simulation(tank, tmp_path / "tank", progress="none",
                          threads=1)["status"] == "completed"
    assert _min_pair(tmp_path / "tank", 0.008) > 0.9


def _behind_gate_and_front(run_dir):
    with xr.open_dataset(run_dir / "frames.nc") as fr:
        x = fr.x.values[-1]
        ok = np.isfinite(x)
        return float(np.mean(x[ok] < BASE["scene"]["x_gate"])), float(x[ok].max())


def test_delta_plus_shifting_keeps_the_flow_of_lind(tmp_path):
    # The clean scheme must not change the answer (README 'Tensile clumping'). Measured
    # 2026-12-18 in the campaign's scene at dp = 8 mm, 0.8 s (acoustic): the material left
    # behind the gate 22.1 % under lind, 22.6 % under delta-plus; fronts 0.132 and
    # 0.125 m. Weighting every pair inside the lattice spacing (the first form) kept
    # 27.7 % behind, front 0.102 m, the same offset at dp 4 and 2 mm. Bounds: 2 points of
    # material (the first form's offset is 5.6), 15 mm of front (its offset 30 mm).
    lind = _flume(tmp_path, "lind", 0.8, shifting="on")
    dplus = _flume(tmp_path, "dplus", 0.8, shifting="delta-plus")
    assert lind["status"] == dplus["status"] == "completed"
    behind_l, front_l = _behind_gate_and_front(tmp_path / "lind")
    behind_d, front_d = _behind_gate_and_front(tmp_path / "dplus")
    assert abs(behind_d - behind_l) < 0.02
    assert abs(front_d - front_l) < 0.015


@pytest.mark.xfail(strict=True, reason="open (issue 17 item 1): numerics.shifting."
                   "consistent changes a flowing run's answer. The density following the "
                   "shift rarefies on average (tests/test_shifting.py), the flow fills it "
                   "by converging, and the surge is shorter: at dp 8 mm (dual) 26.4 % of "
                   "the material behind the gate against 22.6 %, the front 35 mm short; "
                   "at 4 and 2 mm 2.4 and 6.7 points, 30 and 32 mm. The film and the "
                   "sealed channel show that the plain shift is the one that gains volume "
                   "(test_validation_layer, test_validation_channel); this scene has no "
                   "exact answer")
def test_consistent_shifting_keeps_the_flow(tmp_path):
    # The two settings must agree on a flowing run's answer before either is trusted
    # there; the same bounds as the delta-plus test above. Measured 2026-12-18 (dual, dp
    # 8 mm, 0.8 s): delta-plus 22.6 % behind, front 0.127 m, 4 128 sub-steps; with
    # consistent 26.4 %, 0.092 m, 18 890 sub-steps (the density-rate bound).
    plain = _flume(tmp_path, "plain", 0.8, shifting="delta-plus", time_stepping="dual")
    cons = _flume(tmp_path, "consistent", 0.8, shifting="delta-plus", time_stepping="dual",
                  consistent=True)
    assert plain["status"] == cons["status"] == "completed"
    behind_p, front_p = _behind_gate_and_front(tmp_path / "plain")
    behind_c, front_c = _behind_gate_and_front(tmp_path / "consistent")
    assert abs(behind_c - behind_p) < 0.02
    assert abs(front_c - front_p) < 0.015


# Explicit viscosity above its bound being caught by a guard while implicit at the same
# step is stable is pinned in tests/test_guards.py (test_explicit_viscosity_above_its_
# bound_blows_up_and_is_caught, test_implicit_viscosity_at_the_acoustic_step_is_stable_
# and_right); in the flume at dp = 8 mm, mu_reg = 1e4, explicit at cfl = 1 stayed stable.
