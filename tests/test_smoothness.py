"""The price of smoothness: the study's times against the jerk limit, the pick rate, its checks
of the configuration, its figures and the ``hybrid5 smoothness`` command."""

from __future__ import annotations

import math

import numpy as np
import pytest
import xarray as xr
from typer.testing import CliRunner

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.verify import VERIFY_TOL
from hybrid5.studies import smoothness as sm
from hybrid5.studies.cli import app
from hybrid5.studies.cli.smoothness import PLOT_NAMES
from hybrid5.studies.report_base import shared_dynamics

SCALES = (100.0, 1.0, 0.1)
DWELL = 0.1


@pytest.fixture(scope="module")
def runs(design):
    config = sm.SmoothnessConfig(jerk_scales=(1.0, 0.1, 100.0), dwell=DWELL, n_gridpoints=60)
    return sm.run_smoothness(design, config, dynamics=shared_dynamics(design))


def test_cycle_time_falls_as_the_jerk_limit_rises(runs):
    ds = runs.dataset
    np.testing.assert_array_equal(ds["jerk_scale"], SCALES)  # sorted high to low
    order = np.argsort(ds["joint_jerk_limit"].sel(joint="theta1").values)
    assert np.all(np.diff(ds["one_way"].values[order]) < 0)
    assert np.all(np.diff(ds["cycle_time"].values[order]) < 0)
    smooth = ds.attrs["torque_only_smooth_one_way_s"]
    assert abs(float(ds["one_way"].sel(jerk_scale=100.0)) / smooth - 1) < 0.01
    # the design's own limit costs time, and the slowest factor more
    assert ds["one_way"].sel(jerk_scale=1.0) > 1.1 * smooth
    assert ds["verified"].all()
    np.testing.assert_allclose(ds["joint_jerk_limit"].sel(jerk_scale=0.1),
                               0.1 * np.asarray(Design.load("wu2017").drives.max_jerk))
    ratio = ds["peak_jerk"] / ds["joint_jerk_limit"]
    assert float(ratio.max()) <= 1 + 2 * VERIFY_TOL


def test_picks_per_minute_is_sixty_over_the_round_trip_with_dwells(runs):
    ds = runs.dataset
    one_way = ds["one_way"].values
    np.testing.assert_array_equal(ds["picks_per_minute"], 60.0 / (2 * one_way + 2 * DWELL))
    np.testing.assert_array_equal(ds["cycle_time"], 2 * one_way + 2 * DWELL)
    np.testing.assert_array_equal(ds["round_trip"], 2 * one_way)
    for name in ("arc", "smooth"):
        t = ds.attrs[f"torque_only_{name}_one_way_s"]
        assert ds.attrs[f"torque_only_{name}_picks_per_minute"] == 60.0 / (2 * t + 2 * DWELL)
    assert sm.pick_rate(0.2, 0.05) == (0.5, 120.0)
    assert sm.pick_rate(0.25, 0.0) == (0.5, 120.0)
    assert ds.attrs["dwell_s"] == DWELL
    assert runs.jerk_limited[1.0].duration == float(ds["one_way"].sel(jerk_scale=1.0))


@pytest.mark.parametrize(("change", "key"), [
    ({"dwell": -0.05}, "dwell"),
    ({"dwell": math.nan}, "dwell"),
    ({"jerk_scales": (1.0, 0.0)}, "jerk_scales"),
    ({"jerk_scales": ()}, "jerk_scales"),
    ({"centre": (0.0, 0.0, math.nan)}, r"centre\[2\]"),
    ({"centre": (0.0, -0.85)}, "centre"),
    ({"n_gridpoints": 10}, "n_gridpoints"),
    ({"reference_gridpoints": 100.5}, "reference_gridpoints"),
])
def test_bad_config_names_the_key(change, key):
    with pytest.raises(InvalidInputError, match=key):
        sm.SmoothnessConfig(**change)


def test_design_without_max_jerk_and_foreign_dynamics_are_refused(design):
    data = design.to_dict()
    del data["drives"]["max_jerk"]
    with pytest.raises(InvalidInputError, match="max_jerk"):
        sm.run_smoothness(Design.from_dict(data), sm.SmoothnessConfig())
    other = design.with_geometry(L1=design.geometry.L1 * 1.05)
    with pytest.raises(InvalidInputError, match="dynamics"):
        sm.run_smoothness(design, sm.SmoothnessConfig(), dynamics=Dynamics(Robot(other)))


def test_dataset_round_trips_through_netcdf_and_the_figures_are_labelled(runs, tmp_path):
    runs.dataset.to_netcdf(tmp_path / "s.nc")
    with xr.open_dataset(tmp_path / "s.nc") as back:
        xr.testing.assert_identical(back.load(), runs.dataset)
        price = sm.plot_price(back)
    ax = price.axes[0]
    assert "rad/s³" in ax.get_xlabel()
    assert "(ms)" in ax.get_ylabel()
    assert ax.get_title()
    assert len(ax.get_legend().get_texts()) == 4  # jerk-limited, 2 torque-only, design limit
    profiles = sm.plot_profiles(runs.torque_only_arc, runs.jerk_limited[1.0])
    panels = [a for a in profiles.axes if a.get_title()]
    assert len(panels) == 4
    assert all(a.get_xlabel() == "time (ms)" for a in panels[2:])
    assert "(-)" in panels[0].get_ylabel()
    assert "rad/s³" in panels[2].get_ylabel()
    assert len(profiles.legends) == 1


# --- the command line ----------------------------------------------------------------------------


def test_cli_writes_the_netcdf_and_figures(tmp_path):
    out, plots = tmp_path / "s.nc", tmp_path / "figs"
    done = CliRunner().invoke(app, ["smoothness", "--jerk-scales", "100,0.1", "--gridpoints", "60",
                                    "--dwell", "0", "--out", str(out), "--plots", str(plots)])
    assert done.exit_code == 0, done.output
    assert "picks/min" in done.output
    assert "jerk-limited, k = 0.1" in done.output
    with xr.open_dataset(out) as ds:
        np.testing.assert_array_equal(ds["jerk_scale"], [100.0, 0.1])
        assert ds.attrs["dwell_s"] == 0.0
        assert ds.attrs["n_gridpoints"] == 60
    assert sorted(p.name for p in plots.iterdir()) == sorted(PLOT_NAMES)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["figs", "s.nc"]  # no temporary left


@pytest.mark.parametrize(("args", "code", "message"), [
    (["--out", "{tmp}/nope/s.nc"], 2, "output folder"),
    (["--out", "{tmp}/s.csv"], 2, "ending in .nc"),
    (["--plots", "{tmp}/a/b"], 2, "--plots"),
    (["--dwell", "-0.1"], 2, "Invalid value for '--dwell': -0.1 s"),
    (["--jerk-scales", "1,0"], 2, "--jerk-scales factor = 0: outside the plausible range"),
    (["--jerk-scales", "1,x"], 2, "'x': not a number"),
    (["--jerk-scales", "1", "--jerk-scales", "1"], 2, "given twice"),
    (["--center", "0", "0", "nan"], 2, "Invalid value for '--center': 'nan'"),
    (["--gridpoints", "5"], 2, "Invalid value for '--gridpoints': 5"),
    (["--gridpoints", "900000"], 2, "needs about"),
    (["--design", "no-such-design"], 2, "--design"),
    (["--center", "0", "0", "-0.3"], 3, "leaves the workspace"),
])
def test_cli_refuses_bad_options_before_any_work(tmp_path, monkeypatch, args, code, message):
    def no_work(*a, **k):
        raise AssertionError("the study ran")

    monkeypatch.setattr(sm, "run_smoothness", no_work)
    args = [a.replace("{tmp}", str(tmp_path)) for a in args]
    if "--out" not in args:
        args += ["--out", str(tmp_path / "s.nc")]
    done = CliRunner().invoke(app, ["smoothness", *args])
    assert done.exit_code == code, done.output
    assert message in done.output
    assert list(tmp_path.iterdir()) == []
