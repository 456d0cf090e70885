"""Per-run diagnostics on synthetic frames with known answers (science.md section 4)."""
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from analysis.diagnostics import (
    DiagnosticOptions,
    binned_mean,
    diagnostics,
    instantaneous_rate,
    profile_edges,
    widened,
    window_rate,
    write_diagnostics,
)
from tests._synthetic import frames

DP = 0.001


def test_fronts_of_a_known_particle_set():
    # surge at -0.1, 0.05, 0.12 (and one gone, NaN, far ahead); bed particles at
    # (0.20, -2 mm) below the floor (not a front) and (0.15, +1 mm) above it
    x = [[-0.1, 0.05, 0.12, np.nan, 0.20, 0.15],
         [-0.1, 0.05, 0.12, np.nan, 0.20, 0.14]]
    z = [[0.001, 0.001, 0.001, 0.0, -0.002, 0.001],
         [0.001, 0.001, 0.001, 0.0, -0.002, -0.001]]
    ds = diagnostics(frames([0.0, 1.0], x, z, 0.0, [0, 0, 0, 0, 1, 1], h_b=0.003))
    assert ds["x_front_surge"].values == pytest.approx([0.12, 0.12], abs=1e-7)
    assert ds["x_front_bed"].values[0] == pytest.approx(0.15, abs=1e-7)
    assert np.isnan(ds["x_front_bed"].values[1])          # back below z = 0
    assert ds["x_front_flow"].values == pytest.approx([0.15, 0.12], abs=1e-7)
    assert ds["bed_leads"].values.tolist() == [1.0, 0.0]


def test_profile_of_a_known_shear_flow():
    # a lattice in the window: u = 2 z up to z = 10 mm, a plug above; particles outside
    # the window move at 1 m/s and must not count. Lattice layers sit mid-bin, so each
    # bin holds exactly the layer at its centre.
    xs = 0.1 + DP * (np.arange(4) + 0.5)
    zs = DP * (np.arange(20) + 0.5)
    X, Z = np.meshgrid(xs, zs)
    u = 2.0 * np.minimum(Z, 0.010)
    x = np.concatenate([X.ravel(), [0.05, 0.2]])
    z = np.concatenate([Z.ravel(), [0.0055, 0.0055]])
    uu = np.concatenate([u.ravel(), [1.0, 1.0]])
    ds = diagnostics(frames([0.0, 1.0], x, z, uu, np.zeros(x.size, int), dp=DP))
    prof = ds["u_profile"].isel(time=1)
    have = prof.notnull()
    zc = ds["z"].values[have]
    assert zc == pytest.approx(zs)
    assert prof.values[have] == pytest.approx(2.0 * np.minimum(zs, 0.010), rel=1e-6)
    assert (ds["profile_count"].isel(time=1).values[have] == 4).all()
    assert ds["u_profile"].attrs["window"] == pytest.approx([0.100, 0.105])


def test_profile_window_widens_to_two_spacings_and_bins_align_with_dp():
    assert widened((0.100, 0.105), 0.008) == pytest.approx((0.0985, 0.1065))
    assert widened((0.100, 0.105), 0.002) == pytest.approx((0.100, 0.105))
    e = profile_edges(-0.0031, 0.0101, 0.001)
    assert e[0] == pytest.approx(-0.004) and e[-1] == pytest.approx(0.011)
    mean, cnt = binned_mean(np.array([0.5, 0.6, 2.5]), np.array([1.0, 3.0, 5.0]),
                            np.array([0.0, 1.0, 2.0, 3.0]), np.array([1.0, 1.0, 2.0]))
    assert mean[0] == 2.0 and np.isnan(mean[1]) and mean[2] == 5.0
    assert cnt.tolist() == [2, 0, 1]


def test_momentum_of_a_known_field():
    m = np.array([1.0, 2.0, 3.0, 1.0, 4.0])
    u = np.array([0.1, 0.2, 0.3, 0.05, 0.02])
    x = np.array([-0.1, 0.0, 0.1, 0.05, np.nan])              # the last bed particle is gone
    ds = diagnostics(frames([0.0], x, 0.001, u, [0, 0, 0, 1, 1], mass=m, h_b=0.003))
    ms, mb = 0.1 + 0.4 + 0.9, 0.05
    assert float(ds["momentum_surge"][0]) == pytest.approx(ms)
    assert float(ds["momentum_bed"][0]) == pytest.approx(mb)
    assert float(ds["bed_momentum_fraction"][0]) == pytest.approx(mb / (ms + mb))
    assert float(ds["mean_u_surge"][0]) == pytest.approx(ms / 6.0)
    assert float(ds["mean_velocity_ratio"][0]) == pytest.approx(0.05 / (ms / 6.0))
    assert float(ds["mass_in_domain"][0]) == pytest.approx(7.0)


def test_moving_volume_and_entrainment_rate_of_a_known_history():
    # frame k (t = k s): 2**k of 1024 particles move at 1.5 mm/s, the rest at 0.7 mm/s,
    # so V_1mm(t) = 2**t dp**2 and the rate is 100 ln 2 % per s in every window
    n, t = 1024, np.arange(11.0)
    speed = np.where(np.arange(n)[None, :] < 2.0 ** t[:, None], 1.5e-3, 0.7e-3)
    ds = diagnostics(frames(t, np.zeros((11, n)), 0.001, speed, np.zeros(n, int), dp=DP))
    v = ds["moving_volume"]
    assert v.sel(threshold=1e-3).values == pytest.approx(2.0 ** t * DP**2)
    assert v.sel(threshold=5e-4).values == pytest.approx(np.full(11, n * DP**2))
    assert (v.sel(threshold=2e-3).values == 0).all()
    rate = ds["entrainment_rate_window"].sel(threshold=1e-3)
    assert rate.values == pytest.approx([100 * np.log(2.0)] * 2, rel=1e-12)
    assert ds["window"].values.tolist() == [2.5, 7.5]
    assert float(ds["moving_volume_at_reach"].sel(threshold=1e-3)) == pytest.approx(
        1024 * DP**2)


def test_window_rate_is_the_mean_instantaneous_rate():
    t = np.linspace(0.0, 10.0, 201)
    v = 1.0 + 0.2 * t                                        # linear growth
    inst = instantaneous_rate(t, v)
    assert inst == pytest.approx(100 * 0.2 / v, rel=1e-9)   # central differences exact
    inside = (t >= 1.0) & (t <= 4.0)
    trap = np.trapezoid(inst[inside], t[inside]) / 3.0
    assert window_rate(t, v, 2.5, 3.0) == pytest.approx(trap, rel=1e-4)
    assert window_rate(t, v, 2.5, 3.0) == pytest.approx(100 * np.log(1.8 / 1.2) / 3.0)
    assert np.isnan(window_rate(t[:50], v[:50], 7.5, 3.0))  # run ended before the window


def test_surge_body_and_interface_stress():
    # a 10-layer surge column in the body window moving at 5 cm/s, its front 0.2 m
    # downstream; over the bed zone the floor layer carries |tau| = 80 Pa, the layer above 10
    zs = DP * (np.arange(10) + 0.5)
    xb = np.full(10, -0.0025)
    xz = 0.1 + DP * np.arange(5)
    x = np.concatenate([xb, xz, xz, [0.2]])
    z = np.concatenate([zs, np.full(5, 0.5 * DP), np.full(5, 1.5 * DP), [0.0005]])
    stress = np.concatenate([np.zeros(10), np.full(5, 80.0), np.full(5, 10.0), [80.0]])
    n = x.size
    ds = diagnostics(frames(np.arange(0.0, 11.0), x, z, 0.05, np.zeros(n, int),
                            stress=stress, dp=DP))
    assert float(ds["h_s"]) == pytest.approx(0.010)
    assert float(ds["U_s"]) == pytest.approx(0.05)
    assert float(ds["Fr"]) == pytest.approx(0.05 / np.sqrt(9.81 * 0.010
                                                            * np.cos(np.radians(20))))
    assert int(ds["body_frames"]) == 3                     # t = 8, 9, 10 s (body_times)
    assert np.isfinite(ds["surge_depth"].values).all()      # the series at every frame
    assert float(ds["tau_interface"]) == pytest.approx(80.0)
    assert float(ds["reach"]) == pytest.approx(0.2, abs=1e-7)


def test_body_numbers_come_from_the_body_times_only():
    # the column is 6 layers deep and moves at 2 cm/s until t = 7.5 s, then 10 layers at
    # 5 cm/s: h_s and U_s are the late column's (body_times 8-10 s); over every frame
    # after the head (body_times 0-10 s) they would mix the two (6 early, 3 late frames)
    t = np.arange(0.0, 10.01, 1.0)
    late = t >= 7.5
    zs = DP * (np.arange(10) + 0.5)
    x = np.concatenate([np.full(10, -0.0025), [0.2]])
    z = np.broadcast_to(np.concatenate([zs, [0.0005]]), (t.size, 11)).copy()
    z[~late, 6:10] = zs[5]                                  # rows 7-10 sit on row 6: 6 deep
    u = np.where(late[:, None], 0.05, 0.02) * np.ones((t.size, 11))
    f = frames(t, x, z, u, np.zeros(11, int), dp=DP)
    ds = diagnostics(f)
    assert float(ds["h_s"]) == pytest.approx(0.010)
    assert float(ds["U_s"]) == pytest.approx(0.05)
    assert int(ds["body_frames"]) == 3
    every = diagnostics(f, DiagnosticOptions(body_times=(0.0, 10.0)))
    assert float(every["h_s"]) == pytest.approx((8 * 0.006 + 3 * 0.010) / 11)
    assert float(every["U_s"]) == pytest.approx((8 * 0.02 + 3 * 0.05) / 11)


def test_interface_stress_is_taken_under_the_body_not_the_head():
    # the floor layer carries 80 Pa from 0.10 to 0.104 m and 200 Pa in the head, 20-40 mm
    # behind the front at 0.2 m: only the layer at least body_lag (50 mm) behind the front
    # enters |tau|_i; with body_lag 0 the head's samples do too
    xz = 0.1 + DP * np.arange(5)
    xh = 0.16 + 0.005 * np.arange(5)
    x = np.concatenate([xz, xh, [0.2]])
    z = np.full(x.size, 0.5 * DP)
    stress = np.concatenate([np.full(5, 80.0), np.full(5, 200.0), [200.0]])
    f = frames(np.arange(0.0, 11.0), x, z, 0.05, np.zeros(x.size, int), stress=stress,
               dp=DP)
    assert float(diagnostics(f)["tau_interface"]) == pytest.approx(80.0)
    assert float(diagnostics(f, DiagnosticOptions(body_lag=0.0))["tau_interface"]) == \
        pytest.approx((5 * 80.0 + 5 * 200.0) / 10)          # the front itself is at x_f


def test_no_body_while_the_head_passes():
    # the front is only 10 mm past the body window: no body frame, h_s NaN
    x = np.array([-0.0025, 0.01])
    ds = diagnostics(frames([0.0, 1.0], x, 0.0005, 0.05, [0, 0], dp=DP))
    assert int(ds["body_frames"]) == 0 and np.isnan(float(ds["h_s"]))


def test_bed_displacement_penetration_and_plunge():
    # 4 bed particles, 2 move 2 dp; a surge particle dips 4 mm into the recess at 1 cm/s
    x0 = np.array([0.01, 0.02, 0.03, 0.04, 0.1])
    z0 = np.array([-0.0005, -0.0005, -0.0015, -0.0015, 0.0005])
    x1 = x0 + np.array([0.002, 0.002, 0.0, 0.0, 0.0])
    z1 = z0 + np.array([0.002, 0.0, 0.0, 0.0, -0.0045])
    w = np.array([[0, 0, 0, 0, 0], [0, 0, 0, 0, -0.01]], float)
    ds = diagnostics(frames([0.0, 1.0], [x0, x1], [z0, z1], 0.0, [1, 1, 1, 1, 0], w=w,
                            h_b=0.002, dp=DP))
    assert ds["bed_displaced_fraction"].values.tolist() == [0.0, 0.5]
    assert ds["bed_lifted_fraction"].values.tolist() == [0.0, 0.25]
    assert float(ds["surge_penetration"][1]) == pytest.approx(0.004, abs=1e-7)
    assert float(ds["surge_plunge_speed"][1]) == pytest.approx(0.01, abs=1e-7)


def test_written_file_is_cf_and_round_trips(tmp_path):
    n = 30
    rng = np.random.default_rng(1)
    x = rng.uniform(-0.05, 0.3, (5, n))
    z = rng.uniform(-0.003, 0.02, (5, n))
    src = frames(np.arange(5.0), x, z, rng.uniform(0, 0.01, (5, n)),
                 (np.arange(n) % 2), h_b=0.003)
    src.to_netcdf(tmp_path / "frames.nc")
    ds = write_diagnostics(tmp_path / "frames.nc", tmp_path / "diagnostics.nc")
    back = xr.open_dataset(tmp_path / "diagnostics.nc", decode_timedelta=False)
    xr.testing.assert_allclose(ds.reset_coords(drop=False), back.reset_coords(drop=False))
    for name, var in back.variables.items():
        assert "units" in var.attrs and "long_name" in var.attrs, name
    for key in ("Conventions", "run_config", "code_version", "history", "profile_window"):
        assert key in back.attrs
    assert not list(tmp_path.glob(".*tmp*"))                 # no temporary left behind


def test_bad_options_name_the_key():
    with pytest.raises(ValueError, match="profile_window"):
        DiagnosticOptions(profile_window=(0.2, 0.1))
    with pytest.raises(ValueError, match="thresholds"):
        DiagnosticOptions(thresholds=(0.0,))
    with pytest.raises(ValueError, match="body_times"):
        DiagnosticOptions(body_times=(10.0, 8.0))


def test_control_timeline_against_a_known_front(tmp_path, capsys):
    # a front that starts 83 mm upstream of the bed (t_segment = 0) and moves 25 mm/s:
    # at 4 s it is at +0.017 m against the study's 0.1025 m, 100 of its 185.5 mm of travel
    from analysis.__main__ import main
    from analysis.timeline import control_timeline
    from sph.calibrate import read_observations
    ts = np.arange(0.0, 10.01, 0.05)
    ds = xr.Dataset({"x_front_flow": ("time", -0.083 + 0.025 * ts)},
                    coords={"time": 2.4 + ts, "t_segment": ("time", ts)})
    rows = read_observations(Path(__file__).resolve().parents[1] / "config" / "observations.tsv")
    df = control_timeline(ds, rows)
    assert list(df["t_s"]) == [2.0, 4.0, 8.0]
    np.testing.assert_allclose(df["x_run_m"], [-0.033, 0.017, 0.117], atol=1e-12)
    np.testing.assert_allclose(df["diff_m"], [-0.033, -0.0855, -0.183], atol=1e-12)
    np.testing.assert_allclose(df["travel_ratio"], [0.05 / 0.083, 0.1 / 0.1855, 0.2 / 0.383])
    run = tmp_path / "control"
    run.mkdir()
    ds.to_netcdf(run / "diagnostics.nc")
    assert main(["timeline", str(run), "--observations",
                 str(Path(__file__).resolve().parents[1] / "config" / "observations.tsv")]) == 0
    assert "travel_ratio" in capsys.readouterr().out
    assert main(["timeline", str(tmp_path / "missing")]) == 2
