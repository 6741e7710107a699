"""Workspace maps: fields against direct kinematics and dynamics calls, bounds, derived numbers,
resume, netCDF, bad input."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest
import xarray as xr

from hybrid5.kinematics import InvalidInputError, Reason
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.studies import sweep
from hybrid5.studies import workspace as ws

RESOLUTION = 0.05


@pytest.fixture(scope="module")
def client():
    with sweep.dask_client(n_workers=2, processes=False) as c:
        yield c


@pytest.fixture(scope="module")
def config(robot):
    return ws.WorkspaceConfig.make(robot, alpha=0.3, beta=0.2, resolution=RESOLUTION,
                                   chunk_size=1500)


@pytest.fixture(scope="module")
def wsmap(design, config, client):
    return ws.workspace_map(design, config, client=client)


@pytest.fixture(scope="module")
def dynamics(robot):
    return Dynamics(robot)


def _random_nodes(ds, n, seed, reachable=True):
    rng = np.random.default_rng(seed)
    flat = np.flatnonzero(ds["reachable"].values.ravel() == reachable)
    picked = rng.choice(flat, size=min(n, flat.size), replace=False)
    idx = np.unravel_index(picked, ds["reachable"].shape)
    tips = np.column_stack([ds[a].values[i] for a, i in zip("xyz", idx, strict=True)])
    return idx, tips


def test_grid_has_every_field_with_units(wsmap, config):
    assert wsmap["reachable"].shape == config.grid.shape
    assert config.n_chunks > 2  # the map really was split
    for name in ws.FIELDS:
        assert wsmap[name].dims == ("x", "y", "z")
        assert wsmap[name].attrs["long_name"]
        assert "units" in wsmap[name].attrs
    assert wsmap["accel_capability"].attrs["units"] == "m s-2"
    assert wsmap["swing_min"].attrs["units"] == "rad"
    for axis in "xyz":
        assert wsmap[axis].attrs["units"] == "m"
    assert wsmap.attrs["alpha"] == 0.3
    assert wsmap.attrs["beta"] == 0.2
    assert wsmap.attrs["design"] == "wu2017"
    assert "[geometry]" in wsmap.attrs["design_toml"]
    assert wsmap.attrs["hybrid5_version"]
    reachable = wsmap["reachable"].values
    assert 0.1 < reachable.mean() < 0.9
    for name in ws.FIELDS[2:]:
        values = wsmap[name].values
        assert np.isnan(values[~reachable]).all()
        assert np.isfinite(values[reachable]).all()


def test_reachability_and_reason_match_robot(wsmap, robot, config):
    tips = config.grid.points(0, config.grid.size)
    poses = np.column_stack([tips, np.full(len(tips), 0.3), np.full(len(tips), 0.2)])
    verdict = robot.reachability(poses)
    np.testing.assert_array_equal(wsmap["reachable"].values.ravel(), verdict.reachable)
    np.testing.assert_array_equal(wsmap["reason"].values.ravel(), verdict.reason)
    reasons = set(np.unique(verdict.reason))
    assert {Reason.OK, Reason.ASSEMBLY} <= reasons
    assert len(reasons) >= 3


def test_geometry_matches_direct_calls(wsmap, robot):
    idx, tips = _random_nodes(wsmap, 300, seed=1)
    poses = np.column_stack([tips, np.full(len(tips), 0.3), np.full(len(tips), 0.2)])
    q = robot.ik(poses, strict=True)
    np.testing.assert_allclose(wsmap["inverse_condition"].values[idx],
                               robot.inverse_condition(q), rtol=0, atol=1e-12)


def test_dynamics_fields_match_direct_calls(wsmap, robot, dynamics, design):
    """a_max and the torque margin from Dynamics.mass_matrix, gravity and tool_jacobian."""
    idx, tips = _random_nodes(wsmap, 200, seed=2)
    poses = np.column_stack([tips, np.full(len(tips), 0.3), np.full(len(tips), 0.2)])
    q = robot.ik(poses, strict=True)
    mass = dynamics.mass_matrix(q)
    grav = dynamics.gravity_torques(q)
    coupling = (mass @ np.linalg.inv(robot.tool_jacobian(q)))[:, :, :3]
    peak = design.drives.peak_torque
    norms = np.linalg.norm(coupling, axis=2)
    bound = np.where(norms > 1e-9 * norms.max(), (peak - np.abs(grav)) / np.maximum(norms, 1e-300),
                     np.inf)
    np.testing.assert_allclose(wsmap["accel_capability"].values[idx], bound.min(axis=1),
                               rtol=1e-9)
    np.testing.assert_allclose(wsmap["torque_margin"].values[idx],
                               ((peak - np.abs(grav)) / peak).min(axis=1), rtol=1e-9)


def test_accel_capability_saturates_a_torque(wsmap, robot, dynamics, design):
    """At |a| = a_max the worst direction hits a torque limit; no direction exceeds one.

    Checked with the full inverse dynamics from rest, qdd = J_tool^-1 (a, 0, 0).
    """
    idx, tips = _random_nodes(wsmap, 40, seed=3)
    poses = np.column_stack([tips, np.full(len(tips), 0.3), np.full(len(tips), 0.2)])
    q = robot.ik(poses, strict=True)
    a_max = wsmap["accel_capability"].values[idx]
    inv_jac = np.linalg.inv(robot.tool_jacobian(q))
    zeros = np.zeros_like(q)
    grav = dynamics.inverse_dynamics(q, zeros, zeros)
    peak = design.drives.peak_torque

    def torques(acc):
        qdd = np.einsum("nij,nj->ni", inv_jac, np.column_stack([acc, np.zeros((len(acc), 2))]))
        return dynamics.inverse_dynamics(q, zeros, qdd)

    # the binding joint: gradient of its torque, a = a_max * sign(g_j) K_j / |K_j|
    unit = np.eye(3)
    coupling = np.stack([torques(np.tile(unit[k], (len(q), 1))) - grav for k in range(3)], axis=2)
    norms = np.linalg.norm(coupling, axis=2)
    ratio = np.where(norms > 0, (peak - np.abs(grav)) / np.where(norms > 0, norms, 1.0), np.inf)
    j = np.argmin(ratio, axis=1)
    rows = coupling[np.arange(len(q)), j]
    direction = rows / np.linalg.norm(rows, axis=1)[:, None]
    direction *= np.sign(grav[np.arange(len(q)), j])[:, None]
    tau = torques(a_max[:, None] * direction)
    np.testing.assert_allclose(np.abs(tau[np.arange(len(q)), j]), peak[j], rtol=1e-9)
    rng = np.random.default_rng(4)
    for _ in range(5):
        d = rng.normal(size=(len(q), 3))
        d /= np.linalg.norm(d, axis=1)[:, None]
        assert (np.abs(torques(a_max[:, None] * d)) <= peak * (1 + 1e-9)).all()


def test_swing_range_ends(wsmap, robot, design, config):
    idx, tips = _random_nodes(wsmap, 300, seed=5)
    lim = design.limits
    lo, hi = wsmap["swing_min"].values[idx], wsmap["swing_max"].values[idx]
    assert (lo <= 0.3).all()
    assert (hi >= 0.3).all()

    def ok(angles):
        return robot.reachability(np.column_stack([tips, angles, np.full(len(tips), 0.2)])).reachable

    assert ok(lo).all()
    assert ok(hi).all()
    eps = 2 * config.swing_tol
    at_limit_lo, at_limit_hi = lo == lim.alpha_min, hi == lim.alpha_max
    assert not ok(lo - eps)[~at_limit_lo].any()
    assert not ok(hi + eps)[~at_limit_hi].any()
    assert at_limit_lo.any()
    assert (~at_limit_lo).any()
    # every angle inside is reachable (on a fine sampling)
    for t in np.linspace(0, 1, 41):
        assert ok(lo + t * (hi - lo)).all()


def test_swing_range_agrees_with_a_fine_march(robot, design):
    """Two step sizes, same ends (where no gap narrower than the coarse step exists)."""
    rng = np.random.default_rng(6)
    tips = np.column_stack([rng.uniform(-0.4, 0.4, 3000), rng.uniform(-0.4, 0.4, 3000),
                            rng.uniform(-1.2, -0.6, 3000)])
    tips = tips[robot.reachability(np.column_stack([tips, np.zeros((3000, 2))])).reachable]
    coarse = ws.swing_range(robot, tips, 0.0, 0.0, step=ws.DEFAULT_SWING_STEP, tol=1e-7)
    fine = ws.swing_range(robot, tips, 0.0, 0.0, step=0.004, tol=1e-7)
    for a, b in zip(coarse, fine, strict=True):
        assert np.mean(np.abs(a - b) <= 2e-7) > 0.999


def test_default_bounds_enclose_the_workspace(robot, design):
    for alpha in (0.0, 0.8, -1.5):
        grid = ws.default_bounds(robot, alpha, 0.0, 0.04)
        assert not any(ws.face_reachable(robot, grid, alpha, 0.0))
        # reachable tool tips from random joints all lie inside
        rng = np.random.default_rng(7)
        lim = design.limits
        q = np.column_stack([rng.uniform(lim.theta_min, lim.theta_max, (20000, 3)),
                             np.full(20000, alpha), np.zeros(20000)])
        tips = robot.fk(q)[:, :3]
        tips = tips[~np.isnan(tips[:, 0])]
        assert (tips >= np.array(grid.lower)).all()
        assert (tips <= np.array(grid.upper)).all()


def test_no_reachable_node_on_the_map_faces(wsmap):
    r = wsmap["reachable"].values
    for face in (r[0], r[-1], r[:, 0], r[:, -1], r[:, :, 0], r[:, :, -1]):
        assert not face.any()


def test_resume_after_interruption_equals_uninterrupted(design, config, client, wsmap, tmp_path):
    saved = []

    def stop(index):
        saved.append(index)
        if len(saved) == 2:
            raise KeyboardInterrupt("stopped after 2 chunks")

    with pytest.raises(KeyboardInterrupt):
        ws.workspace_map(design, config, client=client, workdir=tmp_path, on_saved=stop)
    assert len(list(tmp_path.glob("chunk-*.npz"))) == 2
    resumed = ws.workspace_map(design, config, client=client, workdir=tmp_path)
    xr.testing.assert_identical(resumed, wsmap)


def test_netcdf_round_trip(wsmap, tmp_path):
    summary = ws.summarize(wsmap)
    out = ws.write_netcdf(wsmap.assign_attrs(summary.as_attrs()), tmp_path / "map.nc")
    with xr.open_dataset(out) as back:
        back.load()
    for name in ws.FIELDS:
        np.testing.assert_array_equal(back[name].values, wsmap[name].values)
        assert back[name].attrs["units"] == wsmap[name].attrs["units"]
    assert back.attrs["gci"] == summary.gci
    assert back.attrs["k_min"] == ws.DEFAULT_K_MIN
    assert back["reachable"].dtype == bool


def test_summary_numbers(wsmap):
    s = ws.summarize(wsmap, k_min=0.2, a_req=20.0)
    cell = RESOLUTION**3
    reachable = wsmap["reachable"].values
    assert s.reachable_volume == pytest.approx(reachable.sum() * cell, rel=1e-12)
    assert s.gci == pytest.approx(np.nanmean(wsmap["inverse_condition"].values), rel=1e-12)
    mask = ws.region_mask(wsmap, 0.2, 20.0)
    assert s.region_volume == pytest.approx(mask.sum() * cell, rel=1e-12)
    assert s.region_volume <= s.reachable_volume
    # the cylinder and the box are inside the region
    x, y, z = (wsmap[a].values for a in "xyz")
    cyl = s.cylinder
    inside = ((x[:, None, None] - cyl.centre[0]) ** 2 + (y[None, :, None] - cyl.centre[1]) ** 2
              < cyl.radius**2 - 1e-12) & (z[None, None, :] >= cyl.z_min - 1e-12) & (
              z[None, None, :] <= cyl.z_max + 1e-12)
    assert mask[inside].all()
    assert cyl.volume > 0
    box = s.box
    inside = ((x[:, None, None] >= box.lower[0] - 1e-12) & (x[:, None, None] <= box.upper[0] + 1e-12)
              & (y[None, :, None] >= box.lower[1] - 1e-12) & (y[None, :, None] <= box.upper[1] + 1e-12)
              & (z[None, None, :] >= box.lower[2] - 1e-12) & (z[None, None, :] <= box.upper[2] + 1e-12))
    assert mask[inside].all()
    assert box.volume == pytest.approx(math.prod(box.size), rel=1e-12)


def test_package_exports_and_former_names(wsmap):
    import hybrid5.studies.workspace as package

    for name in package.__all__:
        assert getattr(package, name) is not None
    assert ws.Cylinder is ws.InscribedCylinder
    assert ws.Box is ws.InscribedBox
    s = ws.summarize(wsmap, k_min=0.2, a_req=20.0)
    assert isinstance(s.cylinder, ws.InscribedCylinder)
    assert isinstance(s.box, ws.InscribedBox)


def _brute_cylinder(mask, axes):
    x, y, z = axes
    best = 0.0
    for i, j in itertools.product(range(len(x)), range(len(y))):
        for k1, k2 in itertools.combinations_with_replacement(range(len(z)), 2):
            bad = ~mask[:, :, k1:k2 + 1].all(axis=2)
            d2 = (x[:, None] - x[i]) ** 2 + (y[None, :] - y[j]) ** 2
            # the grid's outside fails: distance to the first node beyond each edge
            edge = min(x[i] - x[0], x[-1] - x[i], y[j] - y[0], y[-1] - y[j]) + (x[1] - x[0])
            radius = min(math.sqrt(d2[bad].min()) if bad.any() else math.inf, edge)
            best = max(best, math.pi * radius**2 * (z[k2] - z[k1]))
    return best


def _brute_box(mask, axes):
    x, y, z = axes
    best = 0.0
    rng = [list(itertools.combinations_with_replacement(range(len(a)), 2)) for a in axes]
    for (i1, i2), (j1, j2), (k1, k2) in itertools.product(*rng):
        if mask[i1:i2 + 1, j1:j2 + 1, k1:k2 + 1].all():
            best = max(best, (x[i2] - x[i1]) * (y[j2] - y[j1]) * (z[k2] - z[k1]))
    return best


@pytest.mark.parametrize("seed", range(4))
def test_cylinder_and_box_exact_on_small_grids(seed):
    rng = np.random.default_rng(seed)
    shape = (9, 8, 5)
    axes = tuple(0.1 * np.arange(n) - 0.2 for n in shape)
    # a blob: a smooth random field thresholded, so the region has some size
    xx, yy, zz = np.meshgrid(*axes, indexing="ij")
    c = rng.uniform(-0.1, 0.4, 3)
    mask = ((xx - c[0]) ** 2 + 0.7 * (yy - c[1]) ** 2 + 0.3 * (zz - c[2]) ** 2
            < rng.uniform(0.1, 0.3)) & (rng.random(shape) > 0.05)
    cyl = ws.largest_cylinder(mask, axes)
    box = ws.largest_box(mask, axes)
    assert cyl.volume == pytest.approx(_brute_cylinder(mask, axes), rel=1e-12, abs=1e-15)
    assert box.volume == pytest.approx(_brute_box(mask, axes), rel=1e-12, abs=1e-15)


def test_cylinder_of_a_known_shape():
    axes = tuple(0.01 * np.arange(n) for n in (41, 41, 11))
    xx, yy, _ = np.meshgrid(*axes, indexing="ij")
    mask = (xx - 0.2) ** 2 + (yy - 0.2) ** 2 <= 0.15**2 + 1e-12
    cyl = ws.largest_cylinder(mask, axes)
    assert cyl.centre == pytest.approx((0.2, 0.2))
    assert cyl.height == pytest.approx(0.1)
    # nearest excluded node from the centre: the first node beyond radius 0.15
    d = np.hypot(xx[:, :, 0] - 0.2, yy[:, :, 0] - 0.2)
    assert cyl.radius == pytest.approx(d[~mask[:, :, 0]].min(), rel=1e-12)


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"resolution": 0.0}, "resolution = 0.0 m: must be > 0"),
    ({"resolution": -0.01}, "resolution = -0.01 m: must be > 0"),
    ({"resolution": float("nan")}, "resolution = nan: must be finite"),
    ({"lower": (0, 0, -1), "upper": (0.2, 0.2, -1), "resolution": 0.05}, "empty box: z"),
    ({"lower": (0.3, 0, -1), "upper": (0.2, 0.2, -0.9), "resolution": 0.05}, "empty box: x"),
    ({"lower": (0, 0, -1), "resolution": 0.05}, "give both bounds"),
    ({"resolution": 1e-5}, "more than the limit"),
    ({"alpha": 2.0}, "alpha = 2.0 rad is outside the design's swing range"),
    ({"swing_step": 0.0}, "swing_step"),
    ({"swing_tol": 0.1}, "swing_tol"),
    ({"chunk_size": 0}, "chunk_size"),
])
def test_bad_config(robot, kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        ws.WorkspaceConfig.make(robot, **kwargs)


def test_bad_thresholds(wsmap):
    with pytest.raises(InvalidInputError, match="k_min"):
        ws.summarize(wsmap, k_min=1.5)
    with pytest.raises(InvalidInputError, match="a_req"):
        ws.summarize(wsmap, a_req=-1.0)


def test_bad_scheduler_fails_before_work(design, config, tmp_path):
    with pytest.raises(InvalidInputError, match="scheduler"):
        ws.workspace_map(design, config, scheduler="no such address", workdir=tmp_path)
    assert not list(tmp_path.glob("chunk-*"))


# --- command line --------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def cli():
    from typer.testing import CliRunner

    from hybrid5.studies.cli import app
    from hybrid5.studies.cli import workspace as _registers  # noqa: F401

    runner = CliRunner()
    return lambda *args: runner.invoke(app, [str(a) for a in args])


@pytest.mark.parametrize(("args", "match"), [
    (("--resolution", "0"), "Invalid value for '--resolution': 0 m: outside"),
    (("--resolution", "-0.01"), "Invalid value for '--resolution': -0.01 m"),
    (("--resolution", "1e-300"), "Invalid value for '--resolution': 1e-300 m"),
    (("--resolution", "0.0002"), "needs about"),
    (("--alpha", "3"), "--alpha = 3 rad: outside the plausible range"),
    (("--beta", "1e6"), "--beta = 1e+06 rad: outside the plausible range"),
    (("--k-min", "2"), "Invalid value for '--k-min': 2"),
    (("--workers", "0"), "Invalid value for '--workers': 0"),
    (("--plots", "/proc/plots"), "--plots: cannot write in output folder '/proc'"),
    (("--scheduler", "not an address"), "--scheduler"),
    (("--design", "nope"), "--design"),
])
def test_cli_bad_input_before_work(cli, tmp_path, args, match):
    out = tmp_path / "map.nc"
    result = cli("workspace", *args, "--out", out, "--quiet")
    assert result.exit_code == 2
    assert match in result.output
    assert not out.exists()
    assert not (tmp_path / "map.nc.chunks").exists()


def test_cli_unreachable_scheduler(cli, tmp_path, monkeypatch):
    monkeypatch.setattr(sweep, "CONNECT_TIMEOUT", 1.0)
    result = cli("workspace", "--resolution", "0.1", "--scheduler", "tcp://127.0.0.1:9",
                 "--out", tmp_path / "map.nc", "--quiet")
    assert result.exit_code == 2
    assert "no Dask scheduler answers" in result.output
    assert not (tmp_path / "map.nc.chunks").exists()  # the work folder waits for the cluster


def test_cli_workspace_writes_map_and_plots(cli, tmp_path, robot):
    out = tmp_path / "map.nc"
    result = cli("workspace", "--resolution", "0.08", "--alpha", "10", "--deg", "--workers", "1",
                 "--out", out, "--plots", tmp_path / "plots", "--quiet")
    assert result.exit_code == 0, result.output
    assert "largest cylinder" in result.output
    assert not (tmp_path / "map.nc.chunks").exists()
    with xr.open_dataset(out) as ds:
        ds.load()
    assert ds.attrs["alpha"] == pytest.approx(math.radians(10), rel=1e-15)
    assert ds.attrs["k_min"] == ws.DEFAULT_K_MIN
    assert ds.attrs["a_req"] == ws.DEFAULT_A_REQ
    idx, tips = _random_nodes(ds, 20, seed=8)
    poses = np.column_stack([tips, np.full(20, math.radians(10)), np.zeros(20)])
    np.testing.assert_allclose(ds["inverse_condition"].values[idx],
                               robot.inverse_condition(robot.ik(poses)), atol=1e-12)
    for name in ("slice_xy.png", "slice_xz.png", "region_3d.png"):
        assert (tmp_path / "plots" / name).stat().st_size > 10_000


# --- cycle-time map --------------------------------------------------------------------------------


def distance_solver(design_toml, centres):
    """A cheap stand-in solver: time = distance of the centre from the axis (status ok)."""
    return np.hypot(centres[:, 0], centres[:, 1]), np.zeros(len(centres), dtype=np.int8)


def test_cycle_map_layout_and_resume(robot, design, client, tmp_path):
    from hybrid5.studies import cyclemap as cm

    config = cm.CycleConfig.make(robot, z=-0.85, resolution=0.1, chunk_size=7)
    reference = cm.cycle_map(design, config, solver=distance_solver, client=client)
    x, y = np.meshgrid(config.cx, config.cy, indexing="ij")
    np.testing.assert_array_equal(reference["cycle_time"].values, np.hypot(x, y))
    assert reference["cycle_time"].attrs["units"] == "s"
    assert reference["cx"].attrs["units"] == "m"
    assert reference.attrs["cz"] == -0.85
    saved = []

    def stop(index):
        saved.append(index)
        if len(saved) == 3:
            raise KeyboardInterrupt

    with pytest.raises(KeyboardInterrupt):
        cm.cycle_map(design, config, solver=distance_solver, client=client, workdir=tmp_path,
                     on_saved=stop)
    resumed = cm.cycle_map(design, config, solver=distance_solver, client=client,
                           workdir=tmp_path)
    xr.testing.assert_identical(resumed, reference)


def test_cycle_map_matches_direct_topp(robot, design, client):
    """Map entries equal a direct TOPP call (A->B twice); an outside centre is flagged."""
    from hybrid5.optim import paths, topp
    from hybrid5.studies import cyclemap as cm

    config = cm.CycleConfig.make(robot, z=-0.85, resolution=0.3, lower=(-0.3, 0.0),
                                 upper=(0.6, 0.1))
    ds = cm.cycle_map(design, config, client=client)
    status = ds["status"].values[:, 0]
    assert status[-1] == cm.CycleStatus.OUTSIDE  # the cycle at x = 0.6 m leaves the workspace
    assert np.isnan(ds["cycle_time"].values[-1, 0])
    dynamics = Dynamics(robot)
    limits = topp.Limits.from_design(design)
    for i, cx in enumerate(config.cx):
        if status[i] != cm.CycleStatus.OK:
            continue
        one_way = topp.topp(paths.JointPath(robot, paths.standard_cycle((cx, 0.0, -0.85))),
                            limits, dynamics=dynamics).duration
        assert ds["cycle_time"].values[i, 0] == pytest.approx(2 * one_way, rel=1e-12)
        assert 0.2 < ds["cycle_time"].values[i, 0] < 2.0
    assert (status == cm.CycleStatus.OK).sum() >= 2


@pytest.mark.parametrize(("kwargs", "match"), [
    ({"resolution": 0.0}, "resolution = 0.0 m: must be > 0"),
    ({"z": float("inf")}, "z = inf: must be finite"),
    ({"lower": (0.1, 0.0), "upper": (0.1, 0.2)}, "empty box: x"),
    ({"lower": (0.1, 0.0)}, "give both bounds"),
])
def test_cycle_map_bad_config(robot, kwargs, match):
    from hybrid5.studies import cyclemap as cm

    with pytest.raises(InvalidInputError, match=match):
        cm.CycleConfig.make(robot, **kwargs)


def test_cli_cyclemap_bad_input(cli, tmp_path):
    result = cli("cyclemap", "--resolution", "-1", "--out", tmp_path / "c.nc", "--quiet")
    assert result.exit_code == 2
    assert "--resolution = -1 m: outside the plausible range" in result.output
    result = cli("cyclemap", "--z", "-1e308", "--mm", "--out", tmp_path / "c.nc", "--quiet")
    assert result.exit_code == 2
    assert "--z = -1e+308 mm: outside the plausible range" in result.output
