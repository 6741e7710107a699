"""Minimum-time motion (hybrid5.optim.mintime): closed form, relaxation of TOPP, obstacles,
verification between nodes, MuJoCo tracking, bad input, plots."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid5.kinematics import Design, InvalidInputError, Robot, UnreachablePoseError
from hybrid5.optim.mintime import (
    Bodies,
    KeepOutBox,
    MinTimePlanner,
    body_segments,
    plot_mintime_torques,
    plot_tool_path,
    standard_obstacle,
    track_in_mujoco,
    verify_trajectory,
    warm_start_path,
)
from hybrid5.optim.paths import JointPath, line, standard_cycle
from hybrid5.optim.status import InfeasibleError, Status
from hybrid5.optim.topp import Limits, topp
from hybrid5.studies.trajectory_file import Trajectory, read_trajectory, write_trajectory

A = np.array([-0.1525, 0.0, -0.85, 0.0, 0.0])
B = np.array([0.1525, 0.0, -0.85, 0.0, math.pi / 2])
N_FAST = 40


@pytest.fixture(scope="module")
def planner():
    return MinTimePlanner(Robot(Design.load("wu2017")))


@pytest.fixture(scope="module")
def free(planner):
    return planner.solve(A, B, n_intervals=N_FAST)


@pytest.fixture(scope="module")
def obstacle(planner):
    return planner.solve(A, B, n_intervals=N_FAST, floor=-0.85, keep_out=[standard_obstacle()])


def test_pure_roll_matches_bang_coast_bang(planner):
    """Roll only: the tool turns about its own axis with constant inertia N²J + I_axial and no
    gravity, so the optimum is the closed-form bang-coast-bang T = Δ/ω + ω/a."""
    design = planner.robot.design
    start = np.array([0.0, 0.0, -0.85, 0.0, 0.0])
    goal = np.array([0.0, 0.0, -0.85, 0.0, 1.2])
    inertia = (design.drives.gear_ratio[4] ** 2 * design.drives.rotor_inertia[4]
               + design.body.tool_inertia_axial)
    acc = design.drives.peak_torque[4] / inertia
    omega = design.drives.max_speed[4]
    exact = 1.2 / omega + omega / acc
    res = planner.solve(start, goal, n_intervals=N_FAST)
    assert res.status is Status.OPTIMAL
    # the mesh solution is a restriction of the continuous problem: never faster, and close
    assert exact * (1 - 1e-6) <= res.duration <= exact * 1.005
    assert res.verification.passed


def test_free_path_is_never_slower_than_the_straight_line(planner, free):
    """The free-path problem relaxes the straight line (same ends, same roll, same limits)."""
    jp = JointPath(planner.robot, line(A, B))
    along_line = topp(jp, Limits.from_design(planner.robot.design), dynamics=planner.dynamics)
    assert free.status is Status.OPTIMAL
    assert free.duration <= along_line.duration
    assert free.warm_duration == pytest.approx(along_line.duration, rel=0.01)
    assert free.gain > 0.0
    assert free.verification.passed
    assert free.verification.max_violation <= 0.01


def test_obstacle_beats_the_gate_path_and_clears_the_box(planner, obstacle):
    gate = topp(JointPath(planner.robot, standard_cycle()),
                Limits.from_design(planner.robot.design), dynamics=planner.dynamics)
    assert obstacle.status is Status.OPTIMAL
    assert obstacle.duration < gate.duration
    ver = obstacle.verification
    assert ver.passed
    names = {c.name for c in ver.clearances}
    assert names == {f"{what}{body}" for what in ("floor", "keep-out standard obstacle")
                     for body in ("", " (tool)", " (wrist)")}  # the design's bodies by default
    # resampled 20 points per interval, independently of the solver's own points
    t = np.linspace(0.0, obstacle.duration, 20 * N_FAST + 1)
    tip = obstacle.tip(t)
    assert standard_obstacle().depth(tip).max() <= 1e-4
    assert tip[:, 2].min() >= -0.85 - 1e-9


def test_trajectory_is_consistent_and_rest_to_rest(planner, free):
    """Nodes follow the exact integration of the interval accelerations; ends at rest at the
    requested poses; node torques from the numpy dynamics respect the limits."""
    h = np.diff(free.t)
    assert np.allclose(h, free.duration / N_FAST)
    q_next = free.q[:-1] + h[:, None] * free.qd[:-1] + 0.5 * h[:, None] ** 2 * free.qdd
    assert np.allclose(q_next, free.q[1:], atol=1e-9)
    assert np.allclose(free.qd[:-1] + h[:, None] * free.qdd, free.qd[1:], atol=1e-6)
    assert np.allclose(free.qd[[0, -1]], 0.0)
    assert np.allclose(planner.robot.fk(free.q[[0, -1]]), np.vstack([A, B]), atol=1e-9)
    tau = planner.dynamics.inverse_dynamics(free.q[:-1], free.qd[:-1], free.qdd)
    assert (np.abs(tau) <= free.limits.joint_torque * (1 + 1e-6)).all()
    # time-optimal: some torque or speed limit is active on (nearly) every interval
    speed = np.abs(free.qd[:-1]) / free.limits.joint_speed
    active = np.maximum((np.abs(tau) / free.limits.joint_torque).max(1), speed.max(1))
    assert np.mean(active > 0.98) > 0.9


def test_verification_catches_violations(free):
    """Tighten the limits after the fact: the check must report the excess."""
    from dataclasses import replace

    tight = replace(free, limits=Limits(joint_torque=free.limits.joint_torque * 0.5,
                                        joint_speed=free.limits.joint_speed))
    ver = verify_trajectory(tight)
    assert not ver.passed
    assert ver.worst.name.startswith("joint torque")
    assert ver.worst.ratio > 1.5
    boxed = replace(free, boxes=(KeepOutBox([-0.05, -0.05, -0.9], [0.05, 0.05, -0.8], "wall"),))
    ver = verify_trajectory(boxed)
    assert ver.max_penetration > 0.01
    assert not ver.passed


def test_tool_speed_limit(planner):
    """A tool-speed limit gives a singular arc, where the limited-memory Hessian converges slowly:
    the solve may stop as acceptable, and then says so with a warning."""
    import warnings

    from hybrid5.optim.status import InaccurateSolutionWarning

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        res = planner.solve(A, B, n_intervals=N_FAST,
                            limits=Limits.from_design(planner.robot.design, tool_speed=1.5))
    assert res.success
    assert (res.status is Status.OPTIMAL) == (not caught)
    assert all(issubclass(w.category, InaccurateSolutionWarning) for w in caught)
    smp = res.sample(5000.0)
    assert smp.tool_speed.max() <= 1.5 * 1.01
    assert smp.tool_speed.max() >= 1.5 * 0.99


def test_mujoco_tracks_the_trajectory(free):
    """Open loop, driven by its own torques, MuJoCo's model follows the plan: with MuJoCo's steps
    aligned with the plan's nodes (where the torques jump) the tip stays within 1 um over a
    305 mm move and every joint within 1e-5 rad; a step straddling the nodes drifts by mm."""
    tr = track_in_mujoco(free)
    assert free.tracking is tr
    assert tr.t[-1] == pytest.approx(free.duration, abs=tr.timestep)
    assert tr.max_tip_error < 1e-6
    assert (tr.max_joint_error < 1e-5).all()
    straddling = track_in_mujoco(free, timestep=1e-4)
    assert straddling.max_tip_error > 10 * tr.max_tip_error


def test_warm_start_path_goes_over_the_box():
    path = warm_start_path(A, B, [standard_obstacle()])
    tip = path.tip(np.linspace(0.0, path.length, 2000))
    assert standard_obstacle().depth(tip).max() <= 1e-9
    assert warm_start_path(A, B).length == pytest.approx(line(A, B).length)


@pytest.mark.parametrize(("kwargs", "error", "match"), [
    ({"start": [0.0, 0.0, -0.3, 0.0, 0.0]}, UnreachablePoseError, "arm"),
    ({"goal": [0.1525, 0.0, math.nan, 0.0, 0.0]}, InvalidInputError, "z"),
    ({"goal": [0.0, 0.0, -0.84, 0.0, 0.0], "keep_out": [standard_obstacle()]},
     InvalidInputError, "inside keep-out"),
    ({"floor": -0.80}, InvalidInputError, "below the floor"),
    ({"n_intervals": 2}, InvalidInputError, "n_intervals"),
    ({"keep_out": [[0.1, 0.0, 0.0, 0.0, 0.1, 0.1]]}, InvalidInputError, "x_min"),
    ({"clearance": -1.0}, InvalidInputError, "clearance"),
])
def test_bad_input_is_rejected_before_solving(planner, kwargs, error, match):
    args = {"start": A, "goal": B, **kwargs}
    cached = len(planner._cache)
    with pytest.raises(error, match=match):
        planner.solve(args.pop("start"), args.pop("goal"), **args)
    assert len(planner._cache) == cached  # nothing was built or solved


def test_gravity_beyond_the_torque_limit_is_infeasible(planner):
    weak = Limits(joint_torque=np.full(5, 1e-3), joint_speed=planner.qd_scale)
    with pytest.raises(InfeasibleError, match="held at rest") as info:
        planner.solve(A, B, limits=weak, n_intervals=N_FAST)
    assert info.value.which.startswith("joint torque")


def test_plots_return_figures(obstacle):
    ax = plot_tool_path(obstacle)
    assert ax.get_xlabel() == "x (mm)"
    assert len(ax.patches) == 1
    ax = plot_mintime_torques(obstacle)
    assert len(ax.lines) == 7


def test_csv_columns(free, tmp_path):
    """The sampled free-path motion as a trajectory file: SI columns with units, the torques
    within their limits, the last sample at or just past the motion's end."""
    out = write_trajectory(tmp_path / "traj.csv", Trajectory.from_samples(free.sample(2000.0)))
    header = next(line for line in out.read_text().splitlines() if not line.startswith("#"))
    assert header.split(",")[:2] == ["t_s", "theta1_rad"]
    assert "tau5_Nm" in header
    back = read_trajectory(out, need=("q", "qd", "qdd", "tau"))
    assert 0.0 <= back.t[-1] - free.duration < 1 / 2000.0
    assert np.abs(back.tau / free.limits.joint_torque).max() <= 1.01


@pytest.mark.slow
def test_mesh_convergence_and_speed(planner):
    """Durations converge (<= 0.5 % from 100 to 200 intervals), 100 intervals solve fast."""
    r100 = planner.solve(A, B, n_intervals=100, floor=-0.85, keep_out=[standard_obstacle()])
    r100 = planner.solve(A, B, n_intervals=100, floor=-0.85, keep_out=[standard_obstacle()])
    assert r100.stats.times["ipopt"] <= 2.0
    import warnings

    with warnings.catch_warnings():  # an acceptable (inaccurate) stop warns; success is checked
        warnings.simplefilter("ignore")
        r200 = planner.solve(A, B, n_intervals=200, floor=-0.85,
                             keep_out=[standard_obstacle()], warm_start=r100)
    assert r200.success
    assert abs(r200.duration / r100.duration - 1.0) <= 0.005
    assert r200.verification.passed


def test_cli_writes_the_trajectory(tmp_path):
    from typer.testing import CliRunner

    import hybrid5.studies.cli.mintime  # noqa: F401  (registers the command)
    from hybrid5.studies.cli import app
    from hybrid5.studies.trajectory_file import read_trajectory

    out = tmp_path / "traj.csv"
    args = ["mintime", "--from", "-152.5", "0", "-850", "0", "0", "--to", "152.5", "0", "-850",
            "0", "90", "--mm", "--deg", "--floor", "-850", "--standard-obstacle",
            "--intervals", "20", "--out", str(out), "--plots", str(tmp_path),
            "--tip-only"]  # the bodies (2-5x the iterations): test_cli_checks_bodies_by_default
    res = CliRunner().invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "gain" in res.stdout
    assert "wrist alpha moved" in res.stdout
    assert "beta moved 90.000 deg" in res.stdout
    phases = [line.split(" (")[0].removesuffix(" ...") for line in res.stderr.splitlines()]
    assert phases[:4] == ["mintime: building the NLP", "mintime: warm start",
                          "mintime: solving with IPOPT", "mintime: checking between the nodes"]
    assert phases[-1].startswith("mintime: sampling")
    held = ["mintime", "--from", "-0.1525", "0", "-0.85", "0", "0", "--to", "0.1525", "0",
            "-0.85", "0", "0.5", "--wrist", "hold-roll", "--out", str(tmp_path / "h.csv")]
    res = CliRunner().invoke(app, held)
    assert res.exit_code == 2
    assert "beta is held" in res.output
    assert "0 -> 0.5 rad" in res.output
    assert not (tmp_path / "h.csv").exists()
    for extra, needle in ((["--wrist", "loose"], "--wrist 'loose'"),
                          (["--tool-radius", "-5"], "--tool-radius -5.0"),
                          (["--tool-radius", "0.085", "--standard-obstacle"],
                           "tool_radius = 0.085 m must be below the tool length")):
        res = CliRunner().invoke(app, [*held[:12], "0", *extra, "--out", str(tmp_path / "h.csv")])
        assert res.exit_code == 2, res.output
        assert needle in res.output
    assert not (tmp_path / "h.csv").exists()
    traj = read_trajectory(out, need=("q", "qd", "qdd", "tau"))
    assert np.allclose(traj.q[0], Robot(Design.load("wu2017")).ik(A))
    assert traj.rate == 1000.0
    assert (tmp_path / "mintime_path.png").stat().st_size > 0
    assert (tmp_path / "traj.json").exists()
    inside = ["mintime", "--from", "-152.5", "0", "-850", "0", "0", "--to", "0", "0", "-840",
              "0", "0", "--mm", "--deg", "--standard-obstacle", "--out", str(tmp_path / "x.csv")]
    res = CliRunner().invoke(app, inside)
    assert res.exit_code == 2
    assert "inside keep-out" in res.output
    assert not (tmp_path / "x.csv").exists()
    bad_box = ["mintime", "--from", "-0.1525", "0", "-0.85", "0", "0", "--to", "0.1525", "0",
               "-0.85", "0", "0", "--keep-out", "1,2,3", "--out", str(tmp_path / "y.csv")]
    res = CliRunner().invoke(app, bad_box)
    assert res.exit_code == 2
    assert "expected 6" in res.output


def test_public_names_and_former_names():
    """Every public name is importable from the package; the former names are the new objects."""
    import hybrid5.optim.mintime as package

    for name in package.__all__:
        assert getattr(package, name) is not None, name
    assert package.Box is KeepOutBox
    assert package.plot_torques is plot_mintime_torques
    assert package.DEFAULT_INTERVALS == 100


def test_package_modules_import_one_way():
    """Inside hybrid5.optim.mintime the modules import each other without a circle (type-only
    imports included) and never import a private (``_name``) name from one another."""
    import ast
    from pathlib import Path

    import hybrid5.optim.mintime as package

    folder = Path(package.__file__).parent
    graph = {}
    for path in sorted(folder.glob("*.py")):
        if path.stem == "__init__":
            continue
        edges = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 1:
                if node.module is None:
                    raise AssertionError(f"{path.name}: 'from . import' hides the module graph")
                private = [a.name for a in node.names if a.name.startswith("_")]
                assert not private, f"{path.name} imports private {private} from {node.module}"
                edges.add(node.module)
        graph[path.stem] = edges
    assert set().union(*graph.values()) <= set(graph)
    done: set[str] = set()

    def visit(module, stack):
        assert module not in stack, f"import circle: {' -> '.join([*stack, module])}"
        if module not in done:
            for other in graph[module]:
                visit(other, [*stack, module])
            done.add(module)

    for module in graph:
        visit(module, [])


# --- wrist modes -------------------------------------------------------------------------------


def test_held_wrist_stays_at_its_start_value(planner, free):
    """hold-swing fixes alpha (value, rate, acceleration) along the whole motion; the roll still
    turns by 90 deg, and the summary says which angle moved and how far off the straight
    interpolation (recomputed here from the exact polynomial on a fine grid)."""
    held = planner.solve(A, B, n_intervals=N_FAST, wrist="hold-swing")
    assert held.success
    assert held.verification.passed
    t = np.linspace(0.0, held.duration, 997)
    q = held.state(t)[0]
    assert np.array_equal(q[:, 3], np.full(t.size, held.q[0, 3]))
    wrist = held.summary()["wrist"]
    assert wrist["mode"] == "hold-swing"
    assert wrist["alpha"] == {"held": True, "range_rad": 0.0, "max_deviation_rad": 0.0}
    assert wrist["beta"]["held"] is False
    assert wrist["beta"]["range_rad"] == pytest.approx(math.pi / 2, abs=1e-9)
    line = held.q[0, 4] + (held.q[-1, 4] - held.q[0, 4]) * t / held.duration
    fine = np.abs(q[:, 4] - line).max()
    assert wrist["beta"]["max_deviation_rad"] == pytest.approx(fine, rel=0.05)
    # free: the summary reports the swing the optimiser chose, recomputed the same way
    motion = free.wrist_motion()["alpha"]
    q_free = free.state(np.linspace(0.0, free.duration, 997))[0]
    assert motion["range_rad"] == pytest.approx(np.ptp(q_free[:, 3]), rel=0.05, abs=1e-6)


@pytest.mark.parametrize(("wrist", "match"), [("hold-roll", "beta is held"),
                                              ("hold-both", "beta is held"),
                                              ("hold", "wrist = 'hold'")])
def test_held_wrist_angle_must_agree_at_both_ends(planner, wrist, match):
    cached = len(planner._cache)
    with pytest.raises(InvalidInputError, match=match):
        planner.solve(A, B, n_intervals=N_FAST, wrist=wrist)
    assert len(planner._cache) == cached


# --- bodies ------------------------------------------------------------------------------------


def test_capsule_depth_is_exact():
    """The exact capsule-box depth against closed forms (a segment parallel to a face, one
    crossing the box, a segment off a corner) and against a dense sampling of the segment."""
    box = KeepOutBox([0.0, 0.0, 0.0], [1.0, 1.0, 1.0])
    a = np.array([[0.2, 0.5, 1.3], [-0.5, 0.5, 0.5], [1.3, 1.4, 2.0]])
    b = np.array([[0.8, 0.5, 1.3], [1.5, 0.5, 0.5], [1.3, 1.4, 1.5]])
    depth = box.capsule_depth(a, b, 0.05)
    assert depth == pytest.approx([0.05 - 0.3, 0.05 + 0.5, 0.05 - math.hypot(0.3, 0.4, 0.5)],
                                  abs=1e-12)
    rng = np.random.default_rng(3)
    a, b = rng.uniform(-1.0, 2.0, (200, 3)), rng.uniform(-1.0, 2.0, (200, 3))
    s = np.linspace(0.0, 1.0, 20001)
    dense = np.array([box.signed_distance(p + s[:, None] * (q - p)).min()
                      for p, q in zip(a, b, strict=True)])
    exact = 0.02 - box.capsule_depth(a, b, 0.02)
    assert np.all(exact <= dense + 1e-12)  # never misses a closer point
    # and is within the dense grid's reach: the distance is 1-Lipschitz along the segment
    reach = 0.5 * np.linalg.norm(b - a, axis=1) * (s[1] - s[0])
    assert np.all(dense - exact <= reach + 1e-12)


def test_body_function_matches_numpy_and_finite_differences(planner):
    """The NLP's capsule ends (CasADi, from the symbolic forward kinematics) equal the numpy
    ones, and their CasADi Jacobian matches central differences of the numpy formula."""
    import casadi as ca

    robot = planner.robot
    geo = robot.design.geometry
    f = planner.functions.body_function
    q = robot.ik(np.array([[0.05, -0.03, -0.82, 0.4, 0.3], [-0.1, 0.08, -0.9, -0.6, -1.0]]))

    def ends(qv):
        pose = robot.fk(qv[None, :])[0]
        segs = body_segments(pose[:, None], geo, 0.01)
        return np.column_stack([np.array(e)[:, 0] for seg in segs for e in seg]).ravel("F")

    qs, r_t = ca.SX.sym("q", 5), ca.SX.sym("r")
    jac = ca.Function("j", [qs, r_t], [ca.jacobian(ca.vec(f(qs, r_t)), qs)])
    for qv in q:
        assert np.allclose(np.asarray(f(qv, 0.01)).ravel("F"), ends(qv), atol=1e-12)
        h = 1e-6
        fd = np.column_stack([(ends(qv + h * e) - ends(qv - h * e)) / (2 * h) for e in np.eye(5)])
        assert np.allclose(np.asarray(jac(qv, 0.01)), fd, atol=1e-7)


def test_tool_body_crossing_a_bar_is_kept_out(planner):
    """A bar 15 mm above the straight path: the tip passes under it, but the tool above the tip
    crosses it (the exact capsule check finds 27 mm of overlap); with ``bodies`` the motion
    keeps the tool and wrist capsules out, checked between the nodes."""
    from dataclasses import replace

    start, goal = A.copy(), B.copy()
    goal[4] = 0.0
    bar = KeepOutBox([-0.02, -0.04, -0.835], [0.02, 0.04, -0.80], "bar")
    tip_only = planner.solve(start, goal, n_intervals=24, keep_out=[bar], bodies=None)
    assert tip_only.verification.passed
    assert [c.name for c in tip_only.verification.clearances] == ["keep-out bar"]
    check = verify_trajectory(replace(tip_only, bodies=Bodies()))
    depth = {c.name: c.depth for c in check.clearances}
    assert depth["keep-out bar"] <= 0.0 < depth["keep-out bar (tool)"]
    assert not check.passed
    kept = planner.solve(start, goal, n_intervals=24, keep_out=[bar], bodies=Bodies())
    assert kept.success
    assert kept.verification.passed
    depth = {c.name: c.depth for c in kept.verification.clearances}
    assert set(depth) == {"keep-out bar", "keep-out bar (tool)", "keep-out bar (wrist)"}
    assert max(depth.values()) <= kept.verification.clearance_tol
    summary = kept.summary()["bodies"]
    assert summary["checked"] == ["tip", "tool", "wrist"]
    assert (summary["tool_radius_m"], summary["wrist_radius_m"]) == (0.01, 0.03)
    assert summary["clearance_m"]["tool"] == -depth["keep-out bar (tool)"]
    assert tip_only.summary()["bodies"]["checked"] == ["tip"]


def test_bodies_inside_a_box_at_the_start_are_rejected(planner):
    """A box 60 mm above the start's tip, which the tool body reaches: refused before any
    solve, as is a negative radius."""
    box = KeepOutBox([-0.2, -0.05, -0.79], [-0.1, 0.05, -0.75], "shelf")
    cached = len(planner._cache)
    with pytest.raises(InvalidInputError, match=r"the tool body .* inside keep-out shelf"):
        planner.solve(A, B, keep_out=[box], bodies=Bodies())
    with pytest.raises(InvalidInputError, match="tool_radius"):
        Bodies(tool_radius=-1.0)
    assert len(planner._cache) == cached


# --- bodies and the floor, and the design's [bodies] table -----------------------------------

#: A move along y with the tool tilted by 1 rad: the tool capsule's lowest point is 3.7 mm below
#: the tip, and the tip-only optimum dips by a few mm on the way.
TILTED = (np.array([0.0, -0.15, -0.85, 1.0, 0.0]), np.array([0.0, 0.15, -0.85, 1.0, 0.0]))
TILTED_FLOOR = -0.856


def test_floor_the_tip_clears_but_the_tool_crosses(planner):
    """Tip only, the tip stays above the floor (by > 1 mm) but the exact capsule check finds the
    tool below it by more than the tolerance; by default (the design's bodies) the motion keeps
    the lowest point of every capsule above the floor, checked exactly between the nodes."""
    from dataclasses import replace

    tip_only = planner.solve(*TILTED, n_intervals=24, floor=TILTED_FLOOR, bodies=None)
    assert tip_only.verification.passed
    assert [c.name for c in tip_only.verification.clearances] == ["floor"]
    check = verify_trajectory(replace(tip_only, bodies=Bodies()))
    depth = {c.name: c.depth for c in check.clearances}
    assert depth["floor"] < -1e-3
    assert depth["floor (tool)"] > check.clearance_tol
    assert not check.passed
    kept = planner.solve(*TILTED, n_intervals=24, floor=TILTED_FLOOR)
    assert kept.success
    assert kept.verification.passed
    assert kept.bodies == Bodies.from_design(planner.robot.design)
    depth = {c.name: c.depth for c in kept.verification.clearances}
    assert set(depth) == {"floor", "floor (tool)", "floor (wrist)"}
    assert max(depth.values()) <= kept.verification.clearance_tol
    # the record is the exact lowest point: recomputed here from the sampled poses
    t = np.linspace(0.0, kept.duration, 2001)
    segs = body_segments(Robot(planner.robot.design).fk(kept.state(t)[0]).T,
                         planner.robot.design.geometry, 0.01)
    lowest = np.minimum(segs[0][0][2], segs[0][1][2]) - 0.01
    assert TILTED_FLOOR - lowest.min() <= kept.verification.clearance_tol
    assert TILTED_FLOOR - lowest.min() == pytest.approx(depth["floor (tool)"], abs=2e-5)


def test_goal_equal_to_start_is_rejected_before_building(planner):
    cached = len(planner._cache)
    with pytest.raises(InvalidInputError, match="goal: the same pose as the start"):
        planner.solve(A, A + 1e-12, n_intervals=16)
    assert len(planner._cache) == cached


def test_capsule_below_the_floor_at_the_start_is_rejected(planner):
    """At 1 rad of swing the tool reaches 3.7 mm below the tip: a floor 2 mm below the tip is
    refused before any solve, naming the body, unless the tip alone is checked."""
    cached = len(planner._cache)
    with pytest.raises(InvalidInputError, match=r"start: the tool body .* below the floor"):
        planner.solve(*TILTED, n_intervals=24, floor=-0.852)
    assert len(planner._cache) == cached


def test_design_bodies_table_round_trips_and_is_validated():
    """``[bodies]``: defaults when absent (digest unchanged), read back by ``to_toml``, a change
    changes the digest, and implausible radii are refused naming key, value and range."""
    from hybrid5.kinematics import DesignError
    from hybrid5.kinematics.design import BODY_DEFAULTS

    base = Design.load("wu2017")
    assert base.bodies is None
    assert Bodies.from_design(base) == Bodies(BODY_DEFAULTS["tool_radius"],
                                              BODY_DEFAULTS["wrist_radius"])
    text = base.to_toml() + "\n[bodies]\nwrist_radius = 0.045\n"
    custom = Design.from_toml(text)
    assert custom.body_shapes.wrist_radius == 0.045
    assert custom.body_shapes.tool_radius == BODY_DEFAULTS["tool_radius"]
    assert Design.from_toml(custom.to_toml()) == custom
    assert custom.digest != base.digest
    assert Design.from_toml(base.to_toml()).digest == base.digest
    for entry, match in (("tool_radius = 1e308", r"tool_radius = 1e\+308 m: outside the plausible"),
                        ("wrist_radius = -0.01", "wrist_radius = -0.01: must be >= 0"),
                        ("tool_radius = 0.09", "tool_radius = 0.09 m must be below the tool"),
                        ("shoulder = 0.1", r"unknown key\(s\) \['shoulder'\]"),
                        ("tool_radius = nan", "must be finite")):
        with pytest.raises(DesignError, match=match):
            Design.from_toml(base.to_toml() + f"\n[bodies]\n{entry}\n")


#: The tilted move on the command line (mm, deg).
TILTED_CLI = ["mintime", "--from", "0", "-150", "-850", "57.29577951308232", "0", "--to", "0",
              "150", "-850", "57.29577951308232", "0", "--mm", "--deg", "--floor", "-856",
              "--intervals", "24"]


def test_cli_checks_bodies_by_default(tmp_path):
    """``hybrid5 mintime`` on the tilted move: by default the summary lists the three bodies and
    every clearance is within the tolerance; ``--bodies`` is accepted and changes nothing;
    ``--tip-only`` with a radius is exit 2 with nothing written."""
    import json

    from typer.testing import CliRunner

    from hybrid5.studies.cli import app

    move = TILTED_CLI
    res = CliRunner().invoke(app, [*move, "--out", str(tmp_path / "d.csv"), "--bodies"])
    assert res.exit_code == 0, res.output
    assert "clearance tip " in res.stdout
    assert ", wrist " in res.stdout
    info = json.loads((tmp_path / "d.json").read_text())
    assert info["bodies"]["checked"] == ["tip", "tool", "wrist"]
    gaps = info["bodies"]["clearance_m"]
    assert min(gaps.values()) >= -info["verification"]["clearance_tol_m"]
    assert "floor (tool)" in info["verification"]["clearances"]
    res = CliRunner().invoke(app, [*move, "--out", str(tmp_path / "x.csv"), "--tip-only",
                                   "--tool-radius", "5"])
    assert res.exit_code == 2
    assert "--tip-only checks no bodies: --tool-radius would be unused" in res.output
    assert not (tmp_path / "x.csv").exists()


@pytest.mark.slow
def test_cli_tip_only_lets_the_tool_cross_the_floor(tmp_path):
    """``--tip-only``: the summary checks the tip alone, and the written motion, checked again
    here with the capsules, has the tool below the floor (the tip-only optimum above)."""
    import json

    from typer.testing import CliRunner

    from hybrid5.studies.cli import app

    res = CliRunner().invoke(app, [*TILTED_CLI, "--out", str(tmp_path / "t.csv"), "--tip-only"])
    assert res.exit_code == 0, res.output
    info = json.loads((tmp_path / "t.json").read_text())
    assert info["bodies"] == {"checked": ["tip"], "clearance_m": {"tip": pytest.approx(
        -info["verification"]["clearances"]["floor"]["depth_m"])}}
    traj = read_trajectory(tmp_path / "t.csv", need=("q",))
    robot = Robot(Design.load("wu2017"))
    near, g = body_segments(robot.fk(traj.q).T, robot.design.geometry, 0.01)[0]
    assert (np.minimum(near[2], g[2]) - 0.01).min() < TILTED_FLOOR - 1e-4
    assert robot.fk(traj.q)[:, 2].min() > TILTED_FLOOR + 1e-3
