"""Time-optimal path parameterisation: closed forms, two solvers agreeing, grid convergence,
verification between gridpoints, the robustness suite (tests/data/topp_robustness.yaml), export."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
import yaml

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.optim.convex import convex_topp
from hybrid5.optim.paths import JointPath, line, standard_cycle, waypoint_path
from hybrid5.optim.status import InaccurateSolutionWarning, InfeasibleError, Status
from hybrid5.optim.topp import (
    TOOL_ACC_SIDES,
    Limits,
    make_grid,
    path_constraints,
    plot_phase_plane,
    plot_tool_speed,
    plot_torques,
    topp,
)
from hybrid5.optim.topp import solve as topp_solve
from hybrid5.optim.topp.solvers import Profile, solve_toppra
from hybrid5.optim.verify import PATH_VERIFY_DENSITY, VERIFY_PATH_SAMPLES, path_sample_counts
from hybrid5.studies.trajectory_file import Trajectory, read_trajectory, write_trajectory

SUITE = yaml.safe_load((Path(__file__).parent / "data" / "topp_robustness.yaml").read_text())


@pytest.fixture(scope="module")
def dynamics(robot):
    return Dynamics(robot)


@pytest.fixture(scope="module")
def cycle(robot):
    return JointPath(robot, standard_cycle())


@pytest.fixture(scope="module")
def limits(design):
    return Limits.from_design(design)


@pytest.fixture(scope="module")
def cycle_result(cycle, limits, dynamics):
    return topp(cycle, limits, dynamics=dynamics, n_gridpoints=500)


# --- limits and inputs ------------------------------------------------------------------------

@pytest.mark.parametrize(("kwargs", "match"), [
    ({"joint_speed": [1, 1, 0, 1, 1]}, r"joint_speed\[theta3\] = 0\.0: must be finite and > 0"),
    ({"joint_torque": [1, 1, 1, 1, -2]}, r"joint_torque\[beta\] = -2\.0"),
    ({"joint_acceleration": [1, np.nan, 1, 1, 1]}, r"joint_acceleration\[theta2\] = nan"),
    ({"joint_speed": [1, 1, 1]}, r"expected 5 values"),
    ({"tool_speed": 0.0}, r"limits\.tool_speed = 0\.0"),
    ({"tool_acceleration": -1.0}, r"limits\.tool_acceleration = -1\.0"),
])
def test_bad_limits_name_the_key_and_joint(kwargs, match):
    with pytest.raises(InvalidInputError, match=match):
        Limits(**kwargs)


def test_bad_solve_inputs(cycle, limits, dynamics):
    with pytest.raises(InvalidInputError, match="no dynamics model"):
        topp(cycle, limits, n_gridpoints=50)
    with pytest.raises(InvalidInputError, match=r"sd_start = -1"):
        topp(cycle, limits, dynamics=dynamics, sd_start=-1.0)
    with pytest.raises(InvalidInputError, match="must contain every breakpoint"):
        topp(cycle, limits, dynamics=dynamics, gridpoints=np.linspace(0, cycle.length, 100))
    with pytest.raises(InvalidInputError, match="not strictly increasing"):
        topp(cycle, limits, dynamics=dynamics,
             gridpoints=np.concatenate([[0.0, 0.0], cycle.breakpoints[1:]]))
    with pytest.raises(InvalidInputError, match="scheme"):
        topp(cycle, limits, dynamics=dynamics, scheme="magic")


# --- closed forms -------------------------------------------------------------------------------

def test_straight_line_bang_bang_closed_form(robot):
    """Tool speed v and acceleration a on a straight line: T = L/v + v/a_eff, a_eff = a cos(pi/M)
    (the inscribed polygon; along the line only the row facing the motion binds)."""
    jp = JointPath(robot, line([-0.1, 0.0, -0.85, 0.0, 0.0], [0.1, 0.0, -0.85, 0.0, 0.0]))
    v, a = 0.5, 5.0
    res = topp(jp, Limits(tool_speed=v, tool_acceleration=a), n_gridpoints=2001)
    a_eff = a * math.cos(math.pi / TOOL_ACC_SIDES)
    assert res.status is Status.OPTIMAL
    assert res.duration == pytest.approx(0.2 / v + v / a_eff, rel=2e-4)
    smp = res.sample(2000.0)
    assert smp.tool_speed.max() == pytest.approx(v, rel=1e-6)
    assert res.verification.passed


def test_joint_speed_only_closed_form(robot, design):
    """Only joint speed limits: the optimum rides the limit curve, T = integral of
    max_j |q'_j| / qdot_max_j ds (plus nothing: infinite acceleration is allowed)."""
    jp = JointPath(robot, standard_cycle())
    lim = Limits.from_design(design, torque=False)
    res = topp(jp, lim, n_gridpoints=2000, sd_start=0.0, sd_end=0.0)
    s = np.linspace(0, jp.length, 40_001)
    rate = np.max(np.abs(jp(s, 1)) / lim.joint_speed, axis=1)
    exact = np.sum(0.5 * (rate[1:] + rate[:-1]) * np.diff(s))
    # rest-to-rest with unbounded acceleration: the first and last intervals ramp the speed
    assert res.duration == pytest.approx(exact, rel=2e-3)
    assert res.duration > exact


# --- the standard cycle ---------------------------------------------------------------------------

def test_standard_cycle_duration_and_binding_limits(cycle_result, cycle):
    res = cycle_result
    assert res.success
    assert res.status is Status.OPTIMAL
    # one way A -> B with wu2017 (joint torque and speed limits); recorded in docs/topp.md
    assert 0.17 < res.duration < 0.20
    assert res.t[-1] == pytest.approx(res.duration)
    assert res.s[0] == 0.0
    assert res.s[-1] == cycle.length
    assert set(cycle.breakpoints) <= set(res.s)
    # torque or speed limit active (ratio ~ 1) on almost every interval of a time-optimal motion
    assert np.mean(res.binding_ratio > 0.99) > 0.9
    assert {b.split(" (")[0] for b in res.binding} <= {
        f"joint {k} {n}" for k in ("torque", "speed")
        for n in ("theta1", "theta2", "theta3", "alpha", "beta")}


def test_smooth_cycle_is_timed_and_verified_like_the_arc_cycle(cycle_result, robot, limits,
                                                                dynamics):
    """The curvature-continuous cycle (quintic blends, 0.5 % longer) takes about as long:
    0.18616 s against 0.18645 s for the arcs at 500 gridpoints (recorded in docs/topp.md)."""
    smooth = JointPath(robot, standard_cycle(blend="smooth"))
    res = topp(smooth, limits, dynamics=dynamics, n_gridpoints=500)
    assert res.success
    assert res.status is Status.OPTIMAL
    assert res.verification.passed
    assert res.verification.max_violation <= 0.01
    assert set(smooth.breakpoints) <= set(res.s)
    assert res.duration == pytest.approx(cycle_result.duration, rel=0.02)
    assert res.duration == pytest.approx(0.18616, abs=5e-5)
    assert cycle_result.duration == pytest.approx(0.18645, abs=5e-5)


def test_every_default_trajectory_passes_its_verification(cycle_result):
    ver = cycle_result.verification
    assert ver.passed
    assert ver.max_violation <= 0.01
    counts = path_sample_counts(cycle_result.s)  # the ends and the midpoint, step <= L / 1500
    assert ver.samples == counts.sum()
    assert counts.min() >= PATH_VERIFY_DENSITY == 3
    assert counts.sum() - counts.size >= VERIFY_PATH_SAMPLES  # sub-intervals along the path
    names = {c.name for c in ver.checks}
    assert "joint torque theta1" in names
    assert "joint speed beta" in names


def test_convex_and_toppra_agree_on_the_same_grid(cycle, limits, dynamics):
    grid = make_grid(cycle, 300)
    ra = topp(cycle, limits, dynamics=dynamics, gridpoints=grid, refine=False, warn=False)
    cx = convex_topp(cycle, limits, dynamics=dynamics, gridpoints=grid)
    assert cx.status is Status.OPTIMAL
    assert cx.solution["duration"] == pytest.approx(ra.duration, rel=5e-3)
    # TOPP-RA is exactly optimal for this discretisation: the SOCP cannot beat it
    assert cx.solution["duration"] >= ra.duration * (1 - 1e-4)
    # the SOCP's profile is feasible for the same rows
    cons = path_constraints(cycle, grid, limits, dynamics)
    x = cx.solution["x"]
    u = np.append(cx.solution["u"], cx.solution["u"][-1])
    assert cons.row_values(u, x)[:-1].max() <= 1 + 1e-5
    assert np.all(x <= cons.xmax * (1 + 1e-6))


def test_duration_converges_with_the_grid(cycle, limits, dynamics):
    d500 = topp(cycle, limits, dynamics=dynamics, n_gridpoints=500).duration
    d2000 = topp(cycle, limits, dynamics=dynamics, n_gridpoints=2000).duration
    assert abs(d500 / d2000 - 1) <= 5e-3


def test_path_coefficients_reproduce_inverse_dynamics_at_gridpoints(cycle_result, dynamics):
    """The TOPP rows (A u + B x + C from the path coefficients) equal the torques recomputed by
    inverse dynamics along the solved motion, at every gridpoint."""
    res = cycle_result
    cons = path_constraints(res.joint_path, res.s, res.limits, dynamics)
    x, u = res.sd**2, res.sdd
    q, dq, ddq = res.joint_path.evaluate(res.s[:-1])
    tau = dynamics.inverse_dynamics(q, dq * res.sd[:-1, None],
                                    dq * u[:, None] + ddq * x[:-1, None])
    rows = cons.row_values(np.append(u, u[-1]), x)[:-1]
    idx = [cons.labels.index(f"joint torque {n} (+) at s_i")
           for n in ("theta1", "theta2", "theta3", "alpha", "beta")]
    np.testing.assert_allclose(rows[:, idx] * res.limits.joint_torque, tau, atol=1e-9)


def test_collocation_violates_between_gridpoints_and_refinement_repairs_it(cycle, limits,
                                                                          dynamics):
    with pytest.warns(InaccurateSolutionWarning, match="check between gridpoints failed"):
        bad = topp(cycle, limits, dynamics=dynamics, n_gridpoints=200, scheme="collocation",
                   refine=False)
    assert bad.status is Status.OPTIMAL_INACCURATE
    assert bad.success
    assert bad.verification.worst.name.startswith("joint torque")
    assert bad.verification.worst.ratio > 1.3
    good = topp(cycle, limits, dynamics=dynamics, n_gridpoints=200, scheme="collocation")
    assert good.verification.passed
    assert good.s.shape[0] > bad.s.shape[0]
    assert any("split" in n for n in good.stats.notes)


def test_seidel_failure_falls_back_to_the_socp(cycle, limits, dynamics, monkeypatch):
    grid = make_grid(cycle, 200)
    ref = topp(cycle, limits, dynamics=dynamics, gridpoints=grid, refine=False, warn=False)

    def broken(cons, sd_start, sd_end):
        return Profile(np.full(cons.s.shape, np.nan), Status.NUMERICAL_ERROR,
                       "TOPP-RA (seidel): forced failure", "toppra-seidel", 0)

    monkeypatch.setattr(topp_solve, "solve_toppra", broken)
    res = topp(cycle, limits, dynamics=dynamics, gridpoints=grid, refine=False, warn=False)
    assert res.success
    assert res.stats.solver == "clarabel-socp"
    assert res.stats.attempts == 2
    assert any("retried with the SOCP" in n for n in res.stats.notes)
    assert res.duration == pytest.approx(ref.duration, rel=5e-3)


def test_boundary_speeds(robot):
    jp = JointPath(robot, line([-0.1, 0.0, -0.85, 0.0, 0.0], [0.1, 0.0, -0.85, 0.0, 0.0]))
    lim = Limits(tool_speed=0.5, tool_acceleration=5.0)
    res = topp(jp, lim, n_gridpoints=500, sd_start=0.3, sd_end=0.1)
    assert res.sd[0] == pytest.approx(0.3)
    assert res.sd[-1] == pytest.approx(0.1)
    assert res.duration < topp(jp, lim, n_gridpoints=500).duration


# --- trajectory, export, plots ------------------------------------------------------------------

def test_trajectory_samples_are_consistent(cycle_result, robot):
    res = cycle_result
    smp = res.sample(20_000.0)
    assert smp.t[0] == 0.0
    assert res.duration <= smp.t[-1] < res.duration + 1 / 20_000.0  # t_k = k / rate
    assert np.all(np.diff(smp.t) > 0)
    np.testing.assert_allclose(robot.fk(smp.q[[0, -1]]), res.joint_path.tool_path(
        np.array([0.0, res.s[-1]])), atol=1e-12)
    # qd and qdd are the time derivatives of q (central differences, 20 kHz)
    dt = np.diff(smp.t)[1:-1].mean()
    fd = (smp.q[2:] - smp.q[:-2]) / (2 * dt)
    np.testing.assert_allclose(smp.qd[1:-2], fd[:-1], atol=2e-3 * np.abs(smp.qd).max())
    # sampled torques at 20 kHz stay within 1 % of the limits
    assert np.max(np.abs(smp.tau) / res.limits.joint_torque) <= 1.01
    q, qd, _ = res(np.array([0.0, res.duration / 2]))
    assert q.shape == (2, 5)
    np.testing.assert_allclose(qd[0], 0.0, atol=1e-12)


def test_csv_and_json_export(cycle_result, tmp_path):
    """The samples written as a trajectory file read back exactly: uniform t_k = k/rate to the
    end held, the joints and torques of the result."""
    samples = cycle_result.sample(1000.0)
    out = write_trajectory(tmp_path / "traj.csv", Trajectory.from_samples(samples))
    back = read_trajectory(out, need=("q", "qd", "qdd", "tau"))
    assert back.t.size == math.ceil(cycle_result.duration * 1000) + 1
    np.testing.assert_array_equal(back.t, np.arange(back.t.size) / 1000.0)
    for name in ("q", "qd", "qdd", "tau"):
        np.testing.assert_array_equal(getattr(back, name), getattr(samples, name))
    assert back.rate == 1000.0
    summary = json.loads(cycle_result.write_summary(tmp_path / "s.json").read_text())
    assert summary["success"] is True
    assert summary["duration_s"] == pytest.approx(cycle_result.duration)
    assert summary["verification"]["passed"] is True


def test_plots_return_axes(cycle_result):
    from matplotlib.figure import Figure

    for fn in (plot_phase_plane, plot_torques, plot_tool_speed):
        ax = fn(cycle_result)
        assert ax.lines
    fig = Figure()
    ax = fig.add_subplot()
    assert plot_phase_plane(cycle_result, ax) is ax


# --- robustness suite (data) ----------------------------------------------------------------------

def _case_params():
    for case in SUITE["cases"]:
        for n in case["grids"]:
            yield pytest.param(case, n, id=f"{case['name']}-{n}")


def _build_path(spec):
    spec = dict(spec)
    kind = spec.pop("kind")
    if kind == "cycle":
        return standard_cycle(**spec)
    poses = spec.pop("poses")
    return waypoint_path(poses, **spec)


@pytest.fixture(scope="module")
def heavy_dynamics(design):
    data = design.to_dict()
    data["body"]["payload_mass"] = 100.0
    return Dynamics(Robot(Design.from_dict(data)))


@pytest.mark.parametrize(("case", "n"), list(_case_params()))
def test_robustness_suite(case, n, design, robot, dynamics, heavy_dynamics):
    if "design" in case:
        assert case["design"] == {"body": {"payload_mass": 100.0}}
        dyn = heavy_dynamics
    else:
        dyn = dynamics
    extra = case.get("limits", {})
    lim = Limits.from_design(design, **extra)
    kwargs = {"sd_end": case.get("sd_end", 0.0)}

    def run():
        jp = JointPath(dyn.robot, _build_path(case["path"]))
        if "grid_offsets" in case:
            grid = make_grid(jp, n)
            inner = jp.breakpoints[1:-1]
            grid = np.union1d(grid, np.concatenate([inner + d for d in case["grid_offsets"]]))
            return topp(jp, lim, dynamics=dyn, gridpoints=grid, **kwargs)
        return topp(jp, lim, dynamics=dyn, n_gridpoints=n, **kwargs)

    if case["expect"] == "feasible":
        res = run()
        assert res.status is Status.OPTIMAL, res.message
        assert res.verification.passed, res.verification.worst
        assert math.isfinite(res.duration)
        assert res.duration > 0
        assert np.all(np.isfinite(res.sd))
    else:
        with pytest.raises(InfeasibleError) as info:
            run()
        assert case["which"] in info.value.which
        assert math.isfinite(info.value.where)


def test_cli_cycle_and_exit_codes(tmp_path):
    from typer.testing import CliRunner

    import hybrid5.studies.cli.topp  # noqa: F401  (registers the command)
    from hybrid5.studies.cli import app

    runner = CliRunner()
    out = tmp_path / "traj.csv"
    res = runner.invoke(app, ["topp", "--cycle", "--out", str(out), "--gridpoints", "200"])
    assert res.exit_code == 0, res.output
    assert out.exists()
    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["verification"]["passed"] is True
    res = runner.invoke(app, ["topp", "--cycle", "--center", "0", "0", "-1.5", "--out",
                              str(tmp_path / "bad.csv")])
    assert res.exit_code == 3
    assert not (tmp_path / "bad.csv").exists()
    assert runner.invoke(app, ["topp", "--out", str(out)]).exit_code == 2


# --- our passes of TOPP-RA against toppra's own ------------------------------------------------


def test_reachability_passes_are_bit_identical_to_toppra(cycle, limits, dynamics, robot, design):
    """solve_toppra runs the TOPP-RA passes itself (solvers.reachability_passes) on toppra's
    seidel wrapper; toppra's compute_parameterization is the cross-check: same speeds, same
    controllable sets, same status, bit for bit, on feasible, boundary-speed, uncontrollable
    and infeasible grids."""
    jp = JointPath(robot, line([-0.1, 0.0, -0.85, 0.0, 0.0], [0.1, 0.0, -0.85, 0.0, 0.0]))
    weak = Limits(joint_torque=[1.0] * 5)  # cannot hold the arms against gravity
    cases = [
        (path_constraints(cycle, make_grid(cycle, 300), limits, dynamics), 0.0, 0.0),
        (path_constraints(jp, make_grid(jp, 200), Limits(tool_speed=0.5, tool_acceleration=5.0)),
         0.3, 0.1),
        (path_constraints(jp, make_grid(jp, 200), Limits(tool_speed=0.5, tool_acceleration=0.5)),
         0.5, 0.0),  # stopping from 0.5 m/s needs 0.25 m of the 0.2 m: not controllable
        (path_constraints(cycle, make_grid(cycle, 100), weak, dynamics), 0.0, 0.0),
    ]
    statuses = []
    for cons, sd0, sd1 in cases:
        ours = solve_toppra(cons, sd0, sd1)
        stock = solve_toppra(cons, sd0, sd1, stock=True)
        assert ours.status is stock.status
        assert np.array_equal(ours.x, stock.x, equal_nan=True)
        assert np.array_equal(ours.controllable, stock.controllable, equal_nan=True)
        statuses.append(ours.status)
    assert statuses[:2] == [Status.OPTIMAL, Status.OPTIMAL]
    assert not statuses[2].is_success
    assert not statuses[3].is_success
