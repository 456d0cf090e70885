"""The campaign dataset and the `python -m analysis` command line, on synthetic runs: the
dimensionless numbers against hand computation, failed runs kept but not used."""
import subprocess
import sys

import numpy as np
import pytest
import xarray as xr

from analysis.__main__ import main
from tests._synthetic import body_run, write_run

G, SLOPE = 9.81, np.radians(20.0)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    root = tmp_path_factory.mktemp("campaign")
    dirs = [write_run(root, "control", body_run(0.20)),
            write_run(root, "hb06_tau048", body_run(0.22, 0.006, 48.0, bed_x=0.05)),
            write_run(root, "hb12_tau098", body_run(0.18, 0.012, 98.0, bed_x=0.05),
                      status="failed")]
    assert main(["diagnostics", *map(str, dirs)]) == 0
    out = root / "campaign.nc"
    assert main(["campaign", *map(str, dirs), "-o", str(out)]) == 0
    return root, xr.open_dataset(out, decode_timedelta=False)


def test_numbers_against_hand_computation(runs):
    _, ds = runs
    assert ds.attrs["control"] == "control"
    # every run is measured against its resolution's control (one here)
    assert set(ds["control_run"].values) == {"control"}
    assert np.allclose(ds["h_s"], 0.010) and np.allclose(ds["tau_interface"], 80.0)
    r = ds.sel(run="hb06_tau048")
    assert float(r["G_s"]) == pytest.approx(48.0 / (1000.0 * G * 0.006 * np.sin(SLOPE)))
    assert float(r["G_d"]) == pytest.approx(48.0 / 80.0)
    assert float(r["Gamma"]) == pytest.approx(0.006 / 0.010)
    assert float(r["Fr"]) == pytest.approx(0.05 / np.sqrt(G * 0.010 * np.cos(SLOPE)))
    assert float(r["reach_ratio"]) == pytest.approx(0.22 / 0.20, rel=1e-6)
    assert np.isnan(float(ds["G_s"].sel(run="control")))          # no bed: undefined
    assert float(ds["h_b"].sel(run="hb12_tau098")) == 0.012
    assert ds["regime_name"].values.tolist()[0] == "rigid"


def test_failed_run_is_kept_but_not_a_result(runs):
    _, ds = runs
    r = ds.sel(run="hb12_tau098")
    assert str(r["status"].values) == "failed"
    assert "density out of range at t = 5.25 s" in str(r["failure_reason"].values)
    assert int(r["regime"]) == -1 and "run failed" in str(r["regime_reason"].values)
    assert np.isnan(float(r["reach"])) and np.isnan(float(r["reach_ratio"]))
    assert np.isfinite(float(r["G_d"]))                   # its parameters still locate it
    assert np.isfinite(r["x_front_flow"].values).all()    # and its time series are kept


def test_time_series_are_stacked_on_run_and_segment_clock(runs):
    _, ds = runs
    assert ds["x_front_flow"].dims == ("run", "t_segment")
    assert ds["u_profile"].dims == ("run", "t_segment", "z")
    assert ds["moving_volume"].dims == ("run", "threshold", "t_segment")
    assert ds["t_segment"].values[0] == 0.0 and ds["t_segment"].values[-1] == 10.0
    assert float(ds["x_front_flow"].sel(run="control", t_segment=10.0)) == pytest.approx(0.2)


def test_every_variable_carries_cf_attributes(runs):
    _, ds = runs
    for name, var in ds.variables.items():
        assert "long_name" in var.attrs, name
        if var.dtype.kind in "fiu" and name != "regime_index":
            assert "units" in var.attrs, name
    for key in ("Conventions", "history", "code_version", "dp", "c0", "mu_reg_surge"):
        assert key in ds.attrs


def test_campaign_of_runs_from_several_commits_names_every_version(runs, tmp_path):
    # a campaign reduced from runs of two code versions (the convergence target's levels
    # ran over several commits) names both, in run order, not only its first run's
    root, _ = runs
    src = root / "hb06_tau048" / "diagnostics.nc"
    other = tmp_path / "hb06_tau048"
    other.mkdir()
    for f in (root / "hb06_tau048").iterdir():
        if f.name != "diagnostics.nc":
            (other / f.name).write_bytes(f.read_bytes())
    d = xr.load_dataset(src, decode_timedelta=False)
    d.attrs["code_version"] = "0.0.1+gdeadbee"
    d.to_netcdf(other / "diagnostics.nc")
    out = tmp_path / "c.nc"
    assert main(["campaign", str(root / "control"), str(other), "-o", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["code_version"] == "test, 0.0.1+gdeadbee"
        assert "0.0.1+gdeadbee" in ds.attrs["source"]


def test_campaign_without_control_says_so(runs, tmp_path):
    root, _ = runs
    out = tmp_path / "c.nc"
    assert main(["campaign", str(root / "hb06_tau048"), "-o", str(out)]) == 0
    with xr.open_dataset(out) as ds:
        assert ds.attrs["control"] == "none" and "no control" in ds.attrs["warning"]
        assert np.isnan(ds["G_d"].values).all()


def test_command_line_errors_and_summary(runs, tmp_path, capsys):
    root, _ = runs
    assert main(["diagnostics", str(tmp_path)]) == 2
    assert "frames.nc does not exist" in capsys.readouterr().err
    assert main(["campaign", str(root / "control"), "-o", str(tmp_path / "x.nc"),
                 "--control", "nope"]) == 2
    assert "control run 'nope'" in capsys.readouterr().err
    assert main(["summary", str(root / "campaign.nc")]) == 0
    out = capsys.readouterr().out
    assert "hb06_tau048" in out and "unclassified" in out
    r = subprocess.run([sys.executable, "-m", "analysis", "--help"], capture_output=True,
                       text=True)
    assert r.returncode == 0 and "diagnostics" in r.stdout and "campaign" in r.stdout


def test_each_resolution_is_measured_against_its_own_control(runs, tmp_path):
    # resolution: auto runs beds at several presets, with a control at each: a run's
    # reach ratio (and G_d, Gamma, Fr) uses the control of its own preset
    from analysis.campaign import RunFiles, campaign
    root, _ = runs
    dirs = [write_run(tmp_path, "control_medium", body_run(0.25)),
            write_run(tmp_path, "hb03_tau018", body_run(0.30, 0.003, 18.0, bed_x=0.05))]
    assert main(["diagnostics", *map(str, dirs)]) == 0
    files = [RunFiles(d.name, d / "diagnostics.nc", d / "run.json", res) for d, res in (
        (root / "control", "coarse"), (root / "hb06_tau048", "coarse"),
        (dirs[0], "medium"), (dirs[1], "medium"))]
    ds = campaign(files)
    assert list(ds["control_run"].values) == ["control", "control", "control_medium",
                                              "control_medium"]
    assert list(ds["resolution"].values) == ["coarse", "coarse", "medium", "medium"]
    assert float(ds["reach_ratio"].sel(run="hb06_tau048")) == pytest.approx(0.22 / 0.20)
    assert float(ds["reach_ratio"].sel(run="hb03_tau018")) == pytest.approx(0.30 / 0.25)
    assert ds.attrs["controls"] == "coarse: control, medium: control_medium"
    with pytest.raises(ValueError, match="several resolutions"):
        campaign(files, control="control")


def test_run_table_quotes_each_numbers_error_at_its_preset(runs, tmp_path):
    # the run table's <q>_error: the convergence study's relative error for the run's
    # preset times the number (README "Convergence"); NaN where none was estimated
    from analysis.runs import run_table
    root, _ = runs
    errors = tmp_path / "errors.tsv"
    errors.write_text("# test\nquantity\tpreset\trelative_error\nG_d\tcoarse\t0.1\n"
                      "G_d\tmedium\t0.05\nGamma\tmedium\t0.2\n")
    ids = ["control", "hb06_tau048", "hb12_tau098"]
    df = run_table([root / "control" / "run.json"], [root / i / "run.json" for i in ids],
                   root / "campaign.nc", labels=ids, resolutions=["coarse"] * 3,
                   errors=errors).set_index("run_id")
    assert list(df.index) == ["dambreak", *ids]
    assert df.loc["hb06_tau048", "resolution"] == "coarse"
    assert df.loc["hb06_tau048", "G_d_error"] == pytest.approx(0.1 * 48.0 / 80.0)
    assert np.isnan(df.loc["hb06_tau048", "Gamma_error"])      # no coarse estimate
    assert "reach_ratio_error" not in df                          # none at all
    assert "errors_lower_bound" not in df               # the table has no such column
    # a table whose Gamma error at coarse is a lower bound (not converged): named per run
    errors.write_text("# test\nquantity\tpreset\trelative_error\tlower_bound\n"
                      "G_d\tcoarse\t0.1\t0\nGamma\tcoarse\t0.2\t1\n")
    df = run_table([root / "control" / "run.json"], [root / i / "run.json" for i in ids],
                   root / "campaign.nc", labels=ids, resolutions=["coarse"] * 3,
                   errors=errors).set_index("run_id")
    assert df.loc["hb06_tau048", "errors_lower_bound"] == "Gamma"
    assert df.loc["dambreak", "errors_lower_bound"] == ""
