"""The convergence analysis (analysis/convergence.py) on numbers with a known limit: the
observed order and Richardson estimate exact for f = f0 + C dp^p, the two-preset
first-order estimate, the error table and the command line."""
import matplotlib.pyplot as plt
import numpy as np
import pandas as pd
import pytest
import xarray as xr

from analysis.__main__ import main
from analysis.convergence import (
    QUANTITIES,
    error_table,
    estimate,
    richardson,
    stack,
    write_error_table,
)
from analysis.figures.convergence import FIGURE_QUANTITIES, convergence_figure

DP = {"xcoarse": 0.008, "coarse": 0.004, "medium": 0.002, "fine": 0.001}


def test_richardson_recovers_order_and_limit_of_a_power_law():
    dp = np.array([4.0, 2.0, 1.0])
    for p in (1.0, 2.0, 1.5):
        f = 2.0 + 3.0 * dp ** p
        fr, order = richardson(f, dp)
        assert order == pytest.approx(p, rel=1e-12) and fr == pytest.approx(2.0, rel=1e-12)


def test_an_order_above_the_formal_one_is_reported_but_not_extrapolated_with():
    # f = 2 + 3 dp^4: the observed order 4 is reported, the limit is extrapolated at the
    # formal order 2 (analysis.convergence.MAX_ORDER), so the error estimate at the finest
    # level is the last difference / 3, not / 15
    dp = np.array([4.0, 2.0, 1.0])
    f = 2.0 + 3.0 * dp ** 4
    fr, order = richardson(f, dp)
    assert order == pytest.approx(4.0, rel=1e-12)
    assert fr == pytest.approx(f[2] + (f[2] - f[1]) / 3.0, rel=1e-12)


def test_an_order_below_a_half_is_reported_but_extrapolated_at_a_half():
    # f = 2 + 3 dp^0.2: the differences barely shrink (by 2^-0.2 per halving); the observed
    # order 0.2 is reported, but extrapolating with it would put the limit 6.7 x the last
    # difference beyond the finest value (and at infinity as p -> 0): the limit is
    # extrapolated at analysis.convergence.MIN_ORDER = 0.5, the last difference / 0.414,
    # nearer than the true limit, so the error it gives is a lower bound
    dp = np.array([4.0, 2.0, 1.0])
    f = 2.0 + 3.0 * dp ** 0.2
    fr, order = richardson(f, dp)
    assert order == pytest.approx(0.2, rel=1e-12)
    assert fr == pytest.approx(f[2] + (f[2] - f[1]) / (2 ** 0.5 - 1.0), rel=1e-12)
    assert abs(f[2] - fr) < abs(f[2] - 2.0)


def test_two_presets_assume_first_order():
    dp = np.array([4.0, 2.0])
    fr, order = richardson(2.0 + 3.0 * dp, dp)
    assert fr == pytest.approx(2.0) and order == 1.0


def test_oscillating_sequence_has_no_order():
    # no monotone convergence: no order, the finest value stands, with the last difference
    # as its error (estimate())
    fr, order = richardson(np.array([1.0, 2.0, 1.5]), np.array([4.0, 2.0, 1.0]))
    assert np.isnan(order) and fr == 1.5


def test_four_presets_take_the_order_from_the_finest_three():
    # the xcoarse-to-fine ladder (8 / 4 / 2 / 1 mm) whose coarsest level is off the
    # asymptotic line f = 2 + 3 dp (its value 5 too high, as the control's U_s was at
    # 8 mm): the order and the limit come from the finest three, exactly, and the
    # coarsest level's error is its distance to that limit
    dp = np.array([8.0, 4.0, 2.0, 1.0])
    f = 2.0 + 3.0 * dp
    f[0] += 5.0
    fr, order = richardson(f, dp)
    assert order == pytest.approx(1.0, rel=1e-12) and fr == pytest.approx(2.0, rel=1e-12)
    ds = estimate(stack({p: fake_campaign(p, 0.05 * 1000 * DP[p] + (0.5 if p == "xcoarse"
                                                                    else 0.0))
                         for p in ("fine", "xcoarse", "medium", "coarse")}))
    assert list(ds["resolution"].values) == ["xcoarse", "coarse", "medium", "fine"]
    g = ds.sel(run="hb12_tau058")
    assert float(g["Gamma_order"]) == pytest.approx(1.0, rel=1e-9)
    assert g["Gamma_relative_error"].values == pytest.approx([0.9, 0.2, 0.1, 0.05])
    table = error_table(ds)
    assert set(table["preset"]) == {"xcoarse", "coarse", "medium", "fine"}
    assert (table["lower_bound"] == 0).all()
    # the order over 8 / 4 / 2 mm sees the coarsest level off the line: relative values
    # 1.9, 1.2, 1.1, differences 0.7 and 0.1, order log2(7), not 1
    oc = float(g["Gamma_order_coarser"])
    d1 = float(g["Gamma"][1] - g["Gamma"][0])
    d2 = float(g["Gamma"][2] - g["Gamma"][1])
    assert oc == pytest.approx(np.log2(d1 / d2), rel=1e-9) and oc > 1.5
    assert (table["order_coarser"] > 1.5).all()


def test_order_over_the_coarser_presets_on_a_power_law():
    # on f = base (1 + 0.05 dp[mm]^0.8) the order is 0.8 over every triple: both agree
    ds = estimate(stack({p: fake_campaign(p, 0.05 * (1000 * DP[p]) ** 0.8)
                         for p in ("xcoarse", "coarse", "medium", "fine")}))
    g = ds.sel(run="hb30_tau098")
    assert float(g["G_d_order"]) == pytest.approx(0.8, rel=1e-9)
    assert float(g["G_d_order_coarser"]) == pytest.approx(0.8, rel=1e-9)
    # three presets: no order over coarser ones
    three = estimate(stack({p: fake_campaign(p, 0.05 * 1000 * DP[p])
                            for p in ("coarse", "medium", "fine")}))
    assert "G_d_order_coarser" not in three
    assert error_table(three)["order_coarser"].isna().all()


def fake_campaign(preset, scale):
    """A campaign dataset whose numbers are ``base * (1 + scale)`` (scale ~ dp)."""
    runs = ["control", "hb30_tau098", "hb12_tau058"]
    n = len(runs)
    ds = xr.Dataset(coords={"run": ("run", runs), "threshold": [0.0005, 0.001],
                            "window": [2.5, 7.5], "t_segment": [0.0, 2.0, 4.0, 8.0, 10.0]})
    ds = ds.assign_coords(h_b=("run", [0.0, 0.03, 0.012]),
                          tau_y_b=("run", [1000.0, 98.0, 58.0]))
    ds["dp"] = ("run", np.full(n, DP[preset]))
    for k, q in enumerate(QUANTITIES):
        base = 1.0 + k
        if q == "moving_volume_at_reach":
            ds[q] = (("run", "threshold"), np.full((n, 2), base * (1 + scale)))
        elif q == "entrainment_rate_window":
            ds[q] = (("run", "threshold", "window"), np.full((n, 2, 2), base * (1 + scale)))
        else:
            ds[q] = ("run", np.full(n, base * (1 + scale)))
        ds[q].attrs.update(units="1", long_name=q)
    ds["x_front_flow"] = (("run", "t_segment"),
                          np.tile([-0.08, 0.0, 0.1, 0.3, 0.4], (n, 1)) * (1 + scale))
    ds["regime"] = ("run", np.array([0, 2, 2 if preset == "coarse" else 3], np.int8),
                    {"flag_values": np.arange(-1, 5, dtype=np.int8), "long_name": "regime"})
    ds["status"] = ("run", np.array(["completed"] * n, dtype=object))
    ds.attrs["code_version"] = "test"
    return ds


def test_two_presets_error_is_twice_the_difference_at_coarse(tmp_path):
    ds = estimate(stack({"medium": fake_campaign("medium", 0.1),
                         "coarse": fake_campaign("coarse", 0.2)},
                        {"coarse": 2.39, "medium": 2.40}))
    assert list(ds["resolution"].values) == ["coarse", "medium"]      # coarse to fine
    # f = base (1 + 0.05 dp[mm]): the limit is base, the errors 0.2 and 0.1 of it
    g = ds.sel(run="hb30_tau098")
    base = 1.0 + QUANTITIES.index("G_d")
    assert float(g["G_d_richardson"]) == pytest.approx(base)
    assert g["G_d_relative_error"].values == pytest.approx([0.2, 0.1])
    assert g["G_d_error"].values == pytest.approx([0.2 * base, 0.1 * base])
    assert ds["entrainment_rate_window_relative_error"].dims == (
        "run", "threshold", "window", "resolution")
    # the front's travel by t = 4 s: (0.1 + 0.08) (1 + 0.05 dp[mm]) -> 0.18
    assert float(ds["front_travel_4s_richardson"].sel(run="control")) == pytest.approx(0.18)
    assert np.isnan(ds["G_d"].sel(run="control")).all()        # a bed number: NaN there
    assert list(ds["regime_agrees"].values) == [1, 1, 0]
    assert float(ds["dambreak_arrival_richardson"]) == pytest.approx(2.41)
    table = error_table(ds)
    row = table[(table["quantity"] == "G_d") & (table["preset"] == "medium")].iloc[0]
    assert row["relative_error"] == pytest.approx(0.1) and row["order"] == 1.0
    assert set(table["preset"]) == {"coarse", "medium"}
    for q in FIGURE_QUANTITIES:
        fig = convergence_figure(ds, q)
        assert fig is not None
        plt.close(fig)


def test_command_writes_dataset_and_error_table(tmp_path):
    paths = []
    for preset, scale in (("coarse", 0.4), ("medium", 0.2), ("fine", 0.1)):
        p = tmp_path / f"{preset}.nc"
        fake_campaign(preset, scale).to_netcdf(p)
        paths.append(f"{preset}={p}")
    out, errors = tmp_path / "convergence.nc", tmp_path / "errors.tsv"
    assert main(["convergence", *paths, "-o", str(out), "--errors", str(errors)]) == 0
    with xr.open_dataset(out) as ds:
        # first-order data: the observed order is 1 and the limit the base value
        assert np.allclose(ds["reach_order"], 1.0)
        assert np.allclose(ds["reach_richardson"], 1.0 + QUANTITIES.index("reach"))
        assert "assumed_order_two_presets" in ds.attrs
    df = pd.read_csv(errors, sep="\t", comment="#")
    assert set(df["preset"]) == {"coarse", "medium", "fine"}
    assert df.loc[(df["quantity"] == "reach") & (df["preset"] == "fine"),
                  "relative_error"].iloc[0] == pytest.approx(0.1, rel=1e-3)
    assert main(["convergence", paths[0], "-o", str(out)]) == 2     # one preset: refused


def test_error_table_flags_a_slowly_converging_number_as_a_lower_bound(tmp_path):
    # every number goes as base (1 + 0.4 (dp / 4 mm)^0.2) (observed order 0.2): the table
    # says its errors are lower bounds; first-order data (above) are not flagged
    ds = estimate(stack({p: fake_campaign(p, 0.4 * 2.0 ** (-0.2 * k)) for k, p in
                         enumerate(("coarse", "medium", "fine"))}))
    assert float(ds["reach_order"].sel(run="control")) == pytest.approx(0.2, rel=1e-6)
    table = error_table(ds)
    assert (table.loc[table["quantity"] == "reach", "lower_bound"] == 1).all()
    first = estimate(stack({p: fake_campaign(p, 0.4 * 2.0 ** -k) for k, p in
                            enumerate(("coarse", "medium", "fine"))}))
    assert (error_table(first)["lower_bound"] == 0).all()
    # differences that grow (no observed order): the last difference, a lower bound too
    grow = estimate(stack({p: fake_campaign(p, s) for p, s in
                           (("coarse", 0.3), ("medium", 0.2), ("fine", 0.0))}))
    assert np.isnan(grow["reach_order"]).all()
    t = error_table(grow)
    assert (t.loc[t["quantity"] == "reach", "lower_bound"] == 1).all()
    # the figure's legend says so too
    fig = convergence_figure(ds, "reach")
    labels = [t.get_text() for t in fig.axes[0].get_legend().get_texts()]
    plt.close(fig)
    assert labels and all("lower bound" in lab for lab in labels)
    path = tmp_path / "errors.tsv"
    write_error_table(table, path, ds)
    assert "lower_bound 1" in path.read_text()
