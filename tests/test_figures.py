"""The figure functions render from small synthetic datasets with the expected axes and
artists; the phase-diagram interpolation is NaN outside the runs' hull and exact for a
linear field; the catalogue skips what a plan cannot draw, with the reason."""
import numpy as np
import pandas as pd
import pytest
import xarray as xr

from analysis.__main__ import main
from analysis.figures import catalogue, make
from analysis.figures.catalogue import showcase_runs
from analysis.figures.fronts import flow_front_figure, surge_flow_fronts_figure
from analysis.figures.phase_diagrams import interpolate_plane, phase_diagram_figure
from analysis.figures.profiles import profile_development, profiles_figure
from analysis.figures.rheology import rheology_figure
from analysis.figures.snapshots import snapshot_figure
from analysis.figures.transfer import entrainment_figure, momentum_figure
from tests._synthetic import body_run, write_run

RUNS = [  # run_id, front, h_b, tau_y_b, status
    ("control", 0.20, 0.0, 1000.0, "completed"),
    ("hb03_tau018", 0.23, 0.003, 18.0, "completed"),
    ("hb06_tau058", 0.19, 0.006, 58.0, "completed"),
    ("hb12_tau098", 0.17, 0.012, 98.0, "completed"),
    ("hb30_tau098", 0.15, 0.030, 98.0, "completed"),
    ("hb30_tau218", 0.21, 0.030, 218.0, "failed"),
]
PLAN = pd.DataFrame([{"run_id": r, "h_b_mm": 1000 * h, "tau_y_b": t}
                     for r, _, h, t, _ in RUNS])


@pytest.fixture(scope="module")
def camp(tmp_path_factory):
    root = tmp_path_factory.mktemp("figs")
    dirs = [write_run(root, r, body_run(f, h, t, bed_x=None if h == 0 else 0.05), status=s)
            for r, f, h, t, s in RUNS]
    assert main(["diagnostics", *map(str, dirs)]) == 0
    assert main(["campaign", *map(str, dirs), "-o", str(root / "campaign.nc")]) == 0
    return root, xr.load_dataset(root / "campaign.nc", decode_timedelta=False)


def lines(ax):
    return [ln for ln in ax.get_lines() if len(ln.get_xdata()) > 2]


def test_rheology_curve_has_both_laws_and_a_viscosity_axis():
    ph = {"name": "surge", "tau_y": 58.0, "k": 35.0, "n": 0.33, "mu_reg": 1e4}
    fig = rheology_figure([ph], {"dp": 0.004, "c0": 20.0, "mu_reg_surge": 1e4}, "coarse")
    ax, ax2 = fig.axes
    styles = [ln.get_linestyle() for ln in lines(ax)]
    assert styles.count("-") == 1 and styles.count(":") == 1
    assert "mu_eff" in ax2.get_ylabel() and "shear rate" in ax.get_xlabel()
    reg, unreg = (ln.get_ydata() for ln in lines(ax))
    assert reg[0] < unreg[0] and reg[-1] == pytest.approx(unreg[-1])   # cap bites at low rate
    assert "coarse preset" in fig._suptitle.get_text() and "mu_reg = 10 kPa s" in \
        fig._suptitle.get_text()


def test_front_figures(camp):
    _, ds = camp
    fig = flow_front_figure(ds, resolution="smoke")
    ax = fig.axes[0]
    assert len(lines(ax)) == 2                      # control + the 6 mm run
    assert "x_front,flow" in ax.get_ylabel()
    fig = surge_flow_fronts_figure(ds)
    assert len(fig.axes) == 1                       # 6 mm present, 18 mm absent
    assert len(lines(fig.axes[0])) == 1 + 2         # control, surge + flow front


def test_profile_figures(camp):
    root, ds = camp
    fig = profiles_figure(ds, depths=(0.003, 0.012, 0.030))
    assert len(fig.axes) == 3 * 2
    assert fig.axes[0].get_title().startswith("h_b = 3 mm, t = 4 s")
    fr = xr.load_dataset(root / "control" / "frames.nc")
    fig = profile_development(fr, times=(0.0, 1.0), window=(-0.004, -0.001))
    assert len(lines(fig.axes[0])) == 2 and len(lines(fig.axes[1])) == 2
    assert max(lines(fig.axes[1])[0].get_xdata()) == pytest.approx(1.0)   # the shape


def test_transfer_figures_mark_failed_runs(camp):
    _, ds = camp
    fig = momentum_figure(ds)
    assert len(fig.axes) == 2 and "G_d" in fig.axes[0].get_xlabel()
    labels = [ln.get_label() for ln in fig.axes[0].get_lines()]
    assert "failed run (no result)" in labels
    fig = entrainment_figure(ds)
    assert len(fig.axes) == 2
    assert fig.axes[0].get_xscale() == "log"


def test_snapshot_panel_rows_are_runs_and_columns_times(camp):
    root, _ = camp
    runs = [(r, xr.load_dataset(root / r / "frames.nc")) for r in ("control", "hb06_tau058")]
    for field in ("phase", "u", "normal_stress", "yield_ratio"):
        fig = snapshot_figure(runs, field, times=(2.0, 5.0, 10.0))
        panels = [a for a in fig.axes if a.get_label() != "<colorbar>"]
        assert len(panels) == 6
        assert all(len(a.collections) == 1 for a in panels)
    with pytest.raises(ValueError, match="snapshot field"):
        snapshot_figure(runs, "nope")


def test_interpolation_is_nan_outside_the_hull_and_exact_for_a_linear_field():
    rng = np.random.default_rng(3)
    x = 10 ** rng.uniform(-0.5, 1.0, 25)
    y = 10 ** rng.uniform(-1.0, 0.5, 25)
    v = 2.0 + 3.0 * np.log10(x) - 1.5 * np.log10(y)
    xi, yi, vi = interpolate_plane(x, y, v, n=60)
    X, Y = np.meshgrid(xi, yi)
    inside = np.isfinite(vi)
    assert inside.mean() > 0.3 and (~inside).any()          # the grid's corners are outside
    exact = 2.0 + 3.0 * np.log10(X) - 1.5 * np.log10(Y)
    assert vi[inside] == pytest.approx(exact[inside], abs=1e-9)
    # a point far outside the hull is NaN, whatever the method
    _, _, vn = interpolate_plane([1, 2, 1, 50], [1, 1, 2, 0.01], [0, 1, 2, 3], n=40,
                                 method="nearest")
    assert np.isnan(vn[-1, -1]) and np.isfinite(vn).any()
    with pytest.raises(ValueError, match="at least 3"):
        interpolate_plane([1, 2], [1, 2], [0, 1])


def test_phase_diagrams_mark_every_run(camp):
    _, ds = camp
    for q in ("regime", "reach", "bed_momentum", "moving_volume"):
        fig = phase_diagram_figure(ds, q)
        panels = fig.axes[:3]
        for ax in panels:
            assert ax.get_xscale() == "log"
            fails = [ln for ln in ax.get_lines() if ln.get_marker() == "x"]
            assert len(fails[0].get_xdata()) == 1           # the failed run, as a cross
            assert sum(len(c.get_offsets()) for c in ax.collections
                       if hasattr(c, "get_offsets")) >= 3  # completed bed runs marked


def test_phase_diagrams_mark_each_preset_with_its_own_shape(camp):
    # resolution: auto mixes presets: the 3 mm bed at medium (a square), the rest at
    # coarse (circles); the legend names both
    _, ds = camp
    ds = ds.copy()
    res = np.array(["coarse"] * ds.sizes["run"], dtype=object)
    res[list(ds["run"].values).index("hb03_tau018")] = "medium"
    ds["resolution"] = ("run", res)
    ds["dp"] = ("run", np.where(res == "medium", 0.002, 0.004))
    fig = phase_diagram_figure(ds, "reach")
    ax = fig.axes[0]
    counts = sorted(len(c.get_offsets()) for c in ax.collections
                    if type(c).__name__ == "PathCollection" and len(c.get_offsets()))
    assert counts == [1, 3]          # one medium bed, three completed coarse beds
    labels = [t.get_text() for t in fig.legends[0].get_texts()]
    assert "coarse preset" in labels and "medium preset" in labels


def test_catalogue_skips_what_the_plan_cannot_draw():
    specs, skipped = catalogue(PLAN)
    names = {s.name for s in specs}
    assert {"rheology", "flow_front", "profiles", "phase_regime", "snapshots_u",
            "animation_control"} <= names
    assert "sensitivity" in skipped
    small = PLAN[PLAN["run_id"].isin(["control", "hb06_tau058"])]
    specs, skipped = catalogue(small)
    assert "phase_reach" in skipped and "at least 3" in skipped["phase_reach"]
    assert "profiles" in skipped and "3, 12, 30 mm" in skipped["profiles"]
    assert showcase_runs(PLAN) == ["control", "hb06_tau058", "hb30_tau098"]


def test_make_writes_every_catalogued_figure(camp, tmp_path):
    root, _ = camp
    specs, _ = catalogue(PLAN)
    frames = {r: root / r / "frames.nc" for r, *_ in RUNS}
    records = {r: root / r / "run.json" for r, *_ in RUNS}
    for spec in specs:
        out = make(spec, tmp_path / f"{spec.name}.{spec.ext}", campaign=root / "campaign.nc",
                   frames=frames, records=records, plan=PLAN, resolution="smoke")
        head = out.read_bytes()[:6]
        assert head[:4] == b"\x89PNG" if spec.ext == "png" else head[:3] == b"GIF", spec.name
    assert not list(tmp_path.glob(".*"))


def test_sensitivity_labels_name_the_shifting_scheme():
    from analysis.figures.sensitivity import label

    ds = xr.Dataset({
        "dp": ("run", [0.004] * 3), "c0": ("run", [10.0] * 3),
        "h_over_dp": ("run", [1.3] * 3), "cfl": ("run", [0.2] * 3),
        "viscosity": ("run", np.array(["implicit"] * 3, dtype=object)),
        "shifting": ("run", np.array(["on", "off", "delta-plus"], dtype=object)),
        "density_diffusion": ("run", [0.1] * 3),
        "time_stepping": ("run", np.array(["acoustic"] * 3, dtype=object)),
    })
    assert [label(ds, i) for i in range(3)] == ["dp4 c10", "dp4 c10 noshift",
                                                "dp4 c10 delta+"]
