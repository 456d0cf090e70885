"""``numerics.c0: auto`` (sph/soundspeed.py): the rule, its scene estimates, bitwise
equality with the same value given by hand, restarts that change c0, and the record."""
from __future__ import annotations

import copy
import json
import math

import netCDF4
import numpy as np
import pytest

from sph.config import ConfigError, Run, validate
from sph.eos import tait_density, tait_pressure
from sph.io import write_state
from sph.particles import KIND_FLUID
from sph.restart import restart_particles, restart_sound_speed
from sph.scenes import build_scene
from sph.simulation import run_simulation
from sph.soundspeed import choose_c0, film_speed, remap_density, resolve

from .test_flume import _to_event, flume_cfg


def _auto(cfg, **num):
    cfg = copy.deepcopy(cfg)
    cfg["numerics"]["c0"] = "auto"
    cfg["numerics"].update(num)
    return validate(cfg)


def _resolve(cfg):
    run = Run.from_config(cfg)
    return resolve(cfg, run, lambda r: build_scene(cfg["scene"], r.phases, r.numerics).particles)


def test_rule_takes_the_binding_limit_and_meets_both():
    # Mach binds: U = 2 m/s, shallow -> c0 = U / 0.1 = 20
    assert choose_c0(2.0, 100.0, 1000.0, 0.1, 0.03) == pytest.approx(20.0)
    # depth binds: at rest, p = 3000 Pa -> c0 = sqrt(3000 / (1000 * 0.03)) = 10
    assert choose_c0(0.0, 3000.0, 1000.0, 0.1, 0.03) == pytest.approx(10.0)
    for u, p in ((0.3, 5000.0), (1.0, 200.0), (0.05, 428.0)):
        c0 = choose_c0(u, p, 1000.0, 0.1, 0.03)
        assert u / c0 <= 0.1 + 1e-12
        # the Tait law (gamma = 7) at that c0 keeps the density within 3 % at p
        assert tait_density(p, 1000.0, c0, 7.0) / 1000.0 - 1.0 <= 0.03 + 1e-12
        # and it is the smallest such value: one of the two is met with equality
        assert max(u / c0 / 0.1, p / (1000.0 * c0**2) / 0.03) == pytest.approx(1.0)


def test_flume_estimate_is_free_fall_from_the_reservoir_surface():
    cfg = _auto(flume_cfg())
    run, choice = _resolve(cfg)
    assert choice["rule"] == "auto"
    # H from the deepest particle's hydrostatic pressure: the lab-vertical depth at the
    # gate less half a spacing (the lowest particle centre), within a spacing
    d = build_scene(cfg["scene"], run.phases, run.numerics).info["depth_at_gate"]
    h = choice["expected_pressure"] / (1000.0 * 9.81)
    assert abs(h - d * math.cos(math.radians(20.0))) < 0.008
    assert choice["expected_velocity"] == pytest.approx(math.sqrt(2 * 9.81 * h))
    assert run.numerics.c0 == pytest.approx(choice["expected_velocity"] / 0.1)


def test_auto_runs_bitwise_as_the_same_c0_given_by_hand(tmp_path):
    cfg = _auto(flume_cfg())
    cfg["time"]["t_end"] = 0.1
    cfg["time"]["output_interval"] = 0.05
    rec = run_simulation(cfg, tmp_path / "auto", progress="none")
    fixed = copy.deepcopy(cfg)
    fixed["numerics"]["c0"] = rec["sound_speed"]["c0"]
    rec2 = run_simulation(validate(fixed), tmp_path / "fixed", progress="none")
    assert rec["steps"] == rec2["steps"]
    for name in ("x", "z", "u", "w", "rho"):
        with netCDF4.Dataset(tmp_path / "auto" / "state.nc") as a, \
                netCDF4.Dataset(tmp_path / "fixed" / "state.nc") as b:
            assert np.array_equal(a[name][:], b[name][:]), name
            assert a.getncattr("c0") == b.getncattr("c0") == rec["sound_speed"]["c0"]
    with netCDF4.Dataset(tmp_path / "auto" / "frames.nc") as ds:
        assert ds.getncattr("c0") == rec["sound_speed"]["c0"]
    assert rec2["sound_speed"]["rule"].startswith("fixed")
    s = rec["sound_speed"]
    assert 0.0 < s["measured_peak_mach"] <= 0.1
    assert s["measured_peak_density_variation"] < 0.005 + 1e-3
    assert "warning" not in s


def test_restart_chooses_a_slower_c0_and_keeps_pressures(tmp_path):
    dam = flume_cfg()                                   # the dam break at a fixed 20 m/s
    st = _to_event(dam)
    write_state(tmp_path / "state.nc", st.pa, st.t, st.steps, dam)   # no c0 attr: config's
    down = _auto(flume_cfg(bed_depth=0.024))
    run, choice = restart_sound_speed(tmp_path / "state.nc", down, Run.from_config(down))
    fl = st.pa.kind == KIND_FLUID
    u_state = float(np.hypot(st.pa.u[fl], st.pa.w[fl]).max())
    p_state = float(st.pa.p[fl].max())
    depth = p_state / (1000.0 * 9.81 * math.cos(math.radians(20.0)))
    u_film = min(film_speed(run.phases, depth, 20.0, 9.81), math.sqrt(2 * p_state / 1000.0))
    assert choice["expected_velocity"] == pytest.approx(max(u_state, u_film))
    bed_p = 1000.0 * 9.81 * math.cos(math.radians(20.0)) * 0.024
    assert choice["expected_pressure"] == pytest.approx(p_state + bed_p)
    assert run.numerics.c0 < 20.0
    pa, *_ = restart_particles(tmp_path / "state.nc", down, run)
    # the surge keeps its pressures (to round-off of the Tait law and its inverse) while
    # its densities follow the softer law
    surge = (pa.by_pid("kind") == KIND_FLUID) & (pa.by_pid("phase") == 0)
    old_p = st.pa.by_pid("p")[surge[: st.pa.n]]
    np.testing.assert_allclose(pa.by_pid("p")[surge], old_p, rtol=0, atol=1e-9 * p_state)
    new_d = pa.by_pid("rho")[surge] - 1000.0
    old_d = st.pa.by_pid("rho")[surge[: st.pa.n]] - 1000.0
    assert np.all(np.abs(new_d) >= np.abs(old_d) - 1e-9) and np.all(new_d * old_d >= 0.0)
    down["time"]["t_end"] = 0.02
    rec = run_simulation(down, tmp_path / "down", progress="none",
                         restart_from=tmp_path / "state.nc")
    assert rec["status"] == "completed"
    assert rec["sound_speed"]["c0"] == run.numerics.c0
    with netCDF4.Dataset(tmp_path / "down" / "state.nc") as ds:
        assert ds.getncattr("c0") == run.numerics.c0


def test_remap_is_the_identity_for_the_same_c0_and_round_trips():
    cfg = flume_cfg()
    run = Run.from_config(cfg)
    pa = build_scene(cfg["scene"], run.phases, run.numerics).particles
    rho = pa.rho.copy()
    remap_density(pa, run.phases, 20.0, 20.0, 7.0, 500.0, 3000.0)
    assert np.array_equal(pa.rho, rho)
    remap_density(pa, run.phases, 20.0, 5.0, 7.0, 500.0, 3000.0)
    fl = pa.kind == KIND_FLUID
    p = np.array([tait_pressure(r, 1000.0, 5.0, 7.0, 500.0, 3000.0) for r in pa.rho[fl]])
    np.testing.assert_allclose(p, pa.p[fl], rtol=1e-12, atol=1e-9)
    remap_density(pa, run.phases, 5.0, 20.0, 7.0, 500.0, 3000.0)
    np.testing.assert_allclose(pa.rho, rho, rtol=1e-13)


def test_channel_needs_an_expected_velocity_and_override_wins():
    base = {"scene": {"type": "channel", "length": 0.02, "gap": 0.01},
            "phases": [{"name": "w", "tau_y": 0.0, "k": 1.0, "n": 1.0, "mu_reg": 1.0}],
            "numerics": {"dp": 0.001, "c0": "auto"}, "time": {"t_end": 0.01}}
    with pytest.raises(ConfigError, match="numerics.c0"):
        validate(base)
    cfg = copy.deepcopy(base)
    cfg["numerics"]["expected_velocity"] = 0.05
    run, choice = _resolve(validate(cfg))
    assert choice["velocity_rule"] == "numerics.expected_velocity"
    assert run.numerics.c0 == pytest.approx(max(0.5, math.sqrt(choice["expected_pressure"]
                                                               / (1000.0 * 0.005))))
    with pytest.raises(ConfigError, match="numerics.c0"):
        validate({**base, "numerics": {"dp": 0.001, "c0": "fast"}})


def test_an_underestimate_is_reported(tmp_path):
    # a dam break told to expect 1 mm/s (and 3 % density): c0 comes from the depth alone
    # and the collapsing column's Mach number exceeds 0.1 within 0.05 s
    cfg = {"scene": {"type": "dambreak", "column_width": 0.1, "column_height": 0.2,
                     "tank_length": 0.4, "tank_height": 0.3},
           "phases": [{"name": "water", "tau_y": 0.0, "k": 1e-3, "n": 1.0, "mu_reg": 1e-3}],
           "gravity": {"g": 9.81, "slope_deg": 0.0},
           "numerics": {"dp": 0.01, "c0": "auto", "expected_velocity": 0.001,
                        "density_variation_max": 0.03,
                        "viscosity": "none", "artificial_viscosity": 0.1},
           "time": {"t_end": 0.1, "output_interval": 0.02}}
    rec = run_simulation(validate(cfg), tmp_path, progress="none")
    s = rec["sound_speed"]
    assert s["measured_peak_mach"] > 0.1
    assert "under-estimated" in s["warning"]
    assert json.loads((tmp_path / "run.json").read_text())["sound_speed"]["warning"]
