"""Tool paths (lines, arcs, blended waypoints, the standard cycle) and exact joint paths."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.optim.paths import (
    JointPath,
    arc,
    joint_line,
    line,
    standard_cycle,
    waypoint_path,
)
from hybrid5.optim.status import InfeasibleError


def _arc_length(path, n=200_001):
    """Polygonal length of the tip + scaled-angle curve, by dense sampling."""
    s = np.linspace(0.0, path.length, n)
    return s, path(s)


def test_standard_cycle_geometry():
    p = standard_cycle()
    r, h, w = 0.0125, 0.025, 0.1525
    expected = [0.0, h - r, h - r + math.pi * r / 2, h - r + math.pi * r / 2 + 2 * (w - r),
                h - r + math.pi * r + 2 * (w - r), 2 * (h - r) + math.pi * r + 2 * (w - r)]
    np.testing.assert_allclose(p.breakpoints, expected, atol=1e-15)
    X = p(p.breakpoints)
    np.testing.assert_allclose(X[0], [-w, 0, -0.85, 0, 0], atol=1e-15)
    np.testing.assert_allclose(X[-1], [w, 0, -0.85, 0, math.pi / 2], atol=1e-15)
    # the straight pieces: vertical 12.5 mm, horizontal 280 mm at the top height
    np.testing.assert_allclose(X[1, :3], [-w, 0, -0.85 + r], atol=1e-15)
    np.testing.assert_allclose(X[2, :3], [-w + r, 0, -0.85 + h], atol=1e-15)
    np.testing.assert_allclose(X[3, :3], [w - r, 0, -0.85 + h], atol=1e-15)
    # roll in proportion to the arc length, swing constant
    s = np.linspace(0, p.length, 101)
    np.testing.assert_allclose(p(s)[:, 4], s / p.length * math.pi / 2, atol=1e-15)
    np.testing.assert_allclose(p(s)[:, 3], 0.0)


def test_cycle_is_exactly_arc_length_parameterised_and_tangent_continuous():
    p = standard_cycle(centre=(0.02, -0.03, -0.8))
    s = np.linspace(0, p.length, 5001)
    np.testing.assert_allclose(np.linalg.norm(p.tip(s, 1), axis=1), 1.0, atol=1e-14)
    # total length by dense polygon agrees with the closed form
    _, X = _arc_length(p)
    assert np.sum(np.linalg.norm(np.diff(X[:, :3], axis=0), axis=1)) == pytest.approx(
        p.length, rel=1e-9)
    for b in p.breakpoints[1:-1]:
        np.testing.assert_allclose(p(b, 1, side="left"), p(b, 1, side="right"), atol=1e-14)
    # curvature 1/r in the arcs, 0 on the lines; it jumps at the breakpoints (one-sided values)
    b = p.breakpoints
    assert np.linalg.norm(p.tip(b[1], 2, side="left")) == 0.0
    assert np.linalg.norm(p.tip(b[1], 2, side="right")) == pytest.approx(1 / 0.0125)


@pytest.mark.parametrize("order", [1, 2])
def test_tool_path_derivatives_match_finite_differences(order):
    poses = [[-0.1, 0.05, -0.85, 0.0, 0.0], [0.05, 0.05, -0.80, 0.3, 0.2],
             [0.1, -0.08, -0.9, -0.2, 1.0], [0.0, 0.0, -0.88, 0.0, 0.5]]
    p = waypoint_path(poses, blend_radius=0.02)
    b = p.breakpoints
    s = (0.5 * (b[:-1] + b[1:]))  # one point inside each segment
    h = 1e-6
    fd = (p(s + h, order - 1) - p(s - h, order - 1)) / (2 * h)
    np.testing.assert_allclose(p(s, order), fd, atol=1e-6 * max(1.0, np.abs(fd).max()))


def test_waypoints_pass_near_corners_and_hit_the_ends():
    poses = np.array([[-0.1, 0.0, -0.85, 0.0, 0.0], [0.0, 0.0, -0.80, 0.0, 0.0],
                      [0.1, 0.0, -0.85, 0.0, 0.0]])
    p = waypoint_path(poses, blend_radius=0.01)
    np.testing.assert_allclose(p(0.0), poses[0], atol=1e-15)
    np.testing.assert_allclose(p(p.length), poses[-1], atol=1e-15)
    # one blend: line, arc, line; the arc stays within r (1/cos(phi/2) - 1) of the corner
    assert [type(s).__name__ for s in p.segments] == ["Line", "Arc", "Line"]
    d_in, d_out = np.diff(poses[:, :3], axis=0)
    phi = math.acos(np.dot(d_in, d_out) / np.linalg.norm(d_in) / np.linalg.norm(d_out))
    s = np.linspace(0, p.length, 20001)
    gap = np.min(np.linalg.norm(p.tip(s) - poses[1, :3], axis=1))
    assert gap == pytest.approx(0.01 * (1 / math.cos(phi / 2) - 1), rel=1e-6)


def test_degenerate_waypoints():
    base = [0.0, 0.0, -0.85, 0.0, 0.0]
    # near-duplicates are merged (and said so)
    p = waypoint_path([base, [1e-12, 0, -0.85, 0, 0], [0.05, 0, -0.85, 0, 0]])
    assert p.notes
    assert "duplicate" in p.notes[0]
    assert p.length == pytest.approx(0.05)
    # collinear: no arc, no stop
    p = waypoint_path([base, [0.02, 0, -0.85, 0, 0], [0.05, 0, -0.85, 0, 0]])
    assert all(type(s).__name__ == "Line" for s in p.segments)
    assert p.stops == ()
    # a reversal cannot be blended: the path stops there
    p = waypoint_path([base, [0.05, 0, -0.85, 0, 0], [0.01, 0, -0.85, 0, 0]])
    assert p.stops == pytest.approx((0.05,))
    # a blend too big for short legs is shrunk to fit
    p = waypoint_path([base, [0.01, 0, -0.85, 0, 0], [0.01, 0.01, -0.85, 0, 0],
                       [0.05, 0.01, -0.85, 0, 0]], blend_radius=0.05)
    assert any("reduced" in n for n in p.notes)
    assert all(seg.length > 0 for seg in p.segments)
    # pure wrist move: length is rho * angle
    p = line(base, [0.0, 0.0, -0.85, 0.0, 1.0], angle_scale=0.1)
    assert p.length == pytest.approx(0.1)
    np.testing.assert_allclose(p(p.length), [0, 0, -0.85, 0, 1.0], atol=1e-15)


def test_arc_path():
    p = arc((0.0, 0.0, -0.85), (0.05, 0.0, -0.85), (0, 0, 1), math.pi / 2, beta=(0.0, 1.0))
    assert p.length == pytest.approx(0.05 * math.pi / 2)
    np.testing.assert_allclose(p(p.length), [0.0, 0.05, -0.85, 0.0, 1.0], atol=1e-15)


@pytest.mark.parametrize(("poses", "match"), [
    ([[0, 0, -0.85, 0, 0], [0, 0, -0.85, 0, 0]], "zero length"),
    ([[0, 0, -0.85, 0, 0], [0.1, np.nan, -0.85, 0, 0]], r"row 1, y = nan"),
    ([[0, 0, -0.85, 0, 0]], "zero length"),
    ([[0, 0, -0.85, 0]], "shape"),
])
def test_bad_waypoints(poses, match):
    with pytest.raises(InvalidInputError, match=match):
        waypoint_path(poses)


def test_bad_parameters():
    with pytest.raises(InvalidInputError, match=r"blend_radius = -0\.1"):
        waypoint_path([[0, 0, -0.85, 0, 0], [0.1, 0, -0.85, 0, 0]], blend_radius=-0.1)
    with pytest.raises(InvalidInputError, match="angle_scale = 0"):
        waypoint_path([[0, 0, -0.85, 0, 0], [0.1, 0, -0.85, 0, 0]], angle_scale=0)
    with pytest.raises(InvalidInputError, match="leave the path interval"):
        standard_cycle()(0.5)
    with pytest.raises(InvalidInputError, match="cz"):
        standard_cycle(centre=(0, 0, np.inf))


@pytest.fixture(scope="module")
def cycle_joint_path(robot):
    return JointPath(robot, standard_cycle())


def test_joint_path_is_the_ik_of_the_tool_path(robot, cycle_joint_path):
    s = np.linspace(0, cycle_joint_path.length, 777)
    np.testing.assert_allclose(cycle_joint_path(s), robot.ik(cycle_joint_path.tool_path(s)),
                               atol=1e-13)
    # and its forward kinematics gives the tool path back
    np.testing.assert_allclose(robot.fk(cycle_joint_path(s)), cycle_joint_path.tool_path(s),
                               atol=1e-12)


def test_joint_path_derivatives(robot, cycle_joint_path):
    jp = cycle_joint_path
    b = jp.breakpoints
    # inside every segment: central differences of q and q'
    s = np.concatenate([np.linspace(b[k] + 1e-4, b[k + 1] - 1e-4, 7) for k in range(len(b) - 1)])
    h = 1e-6
    for order in (1, 2):
        fd = (jp(s + h, order - 1) - jp(s - h, order - 1)) / (2 * h)
        np.testing.assert_allclose(jp(s, order), fd, atol=1e-6 * np.abs(fd).max())
    # q' = J^-1 X' (the tool Jacobian, an independent formula)
    J = robot.tool_jacobian(jp(s))
    np.testing.assert_allclose(np.einsum("nij,nj->ni", J, jp(s, 1)), jp.tool_path(s, 1),
                               atol=1e-12)
    # one-sided second derivatives at the breakpoints match one-sided differences
    for k in range(1, len(b) - 1):
        right = (jp(b[k] + 2 * h, 1) - jp(b[k] + h, 1)) / h
        left = (jp(b[k] - h, 1) - jp(b[k] - 2 * h, 1)) / h
        np.testing.assert_allclose(jp(b[k], 2, side="right"), right, atol=1e-3 * np.abs(right).max())
        np.testing.assert_allclose(jp(b[k], 2, side="left"), left, atol=1e-3 * np.abs(left).max())
        assert np.abs(jp(b[k], 2, side="right") - jp(b[k], 2, side="left")).max() > 1.0


def test_path_leaving_the_workspace_raises_naming_where(robot):
    p = waypoint_path([[0.0, 0.0, -0.85, 0, 0], [0.0, 0.0, -1.4, 0, 0]], blend_radius=0.0)
    with pytest.raises(InfeasibleError, match="leaves the workspace") as info:
        JointPath(robot, p)
    err = info.value
    assert 0.0 < err.where < p.length
    assert err.which.startswith("workspace")
    # the reported point is unreachable and a point 1 mm before it is reachable
    assert not robot.reachability(p(err.where)).reachable[0]
    assert robot.reachability(p(err.where - 1e-3)).reachable[0]


# --- the joint-space line (the seed's joint interpolation) ----------------------------------------


def test_joint_line_tip_derivatives_match_finite_differences():

    robot = Robot(Design.load("wu2017"))
    q0 = robot.ik(np.array([0.0, 0.0, -0.72, 0.0, 0.0]))
    q1 = robot.ik(np.array([0.05, 0.2, -0.8, np.pi / 2, np.pi / 4]))
    path = joint_line(robot, q0, q1)
    s = np.linspace(0.01, path.length - 0.01, 7)
    q, dq, ddq = path.evaluate(s)
    np.testing.assert_allclose(q[0] + (s - s[0])[:, None] * dq[0], q, atol=1e-15)
    assert np.all(ddq == 0.0)
    np.testing.assert_allclose(path.tool_path.tip(s), robot.fk(q)[:, :3], atol=1e-15)
    h = 1e-5
    for order in (1, 2):
        fd = (path.tool_path.tip(s + h, order - 1) - path.tool_path.tip(s - h, order - 1)) / (2 * h)
        np.testing.assert_allclose(path.tool_path.tip(s, order), fd, rtol=0, atol=1e-8)


def test_joint_line_topp_matches_the_trapezoid_closed_form():
    # With joint speed and acceleration limits only, the time-optimal motion along a joint line is
    # a trapezoid in s: V = min_j v_j/|d_j|, A = min_j a_j/|d_j|, T = L/V + V/A when L >= V^2/A,
    # else a triangle, T = 2 sqrt(L/A). Both cases are run.
    from hybrid5.optim.topp import Limits, topp

    robot = Robot(Design.load("wu2017"))
    q0 = robot.ik(np.array([-0.1, 0.05, -0.85, -0.3, 0.0]))
    q1 = robot.ik(np.array([0.15, -0.1, -0.9, 0.4, 1.0]))
    path = joint_line(robot, q0, q1)
    speed = robot.design.drives.max_speed
    d = np.abs(q1 - q0) / path.length
    shapes = []
    for acc in (np.array([40.0, 40.0, 40.0, 60.0, 60.0]), np.array([150.0] * 3 + [200.0] * 2)):
        v, a = np.min(speed / d), np.min(acc / d)
        trapezoid = path.length >= v**2 / a
        shapes.append(trapezoid)
        expected = path.length / v + v / a if trapezoid else 2.0 * math.sqrt(path.length / a)
        result = topp(path, Limits(joint_speed=speed, joint_acceleration=acc), n_gridpoints=2000)
        assert result.duration == pytest.approx(expected, rel=1e-6)
    assert shapes == [False, True]


def test_joint_line_rejects_bad_ends():

    robot = Robot(Design.load("wu2017"))
    q0 = robot.ik(np.array([0.0, 0.0, -0.9, 0.0, 0.0]))
    with pytest.raises(InvalidInputError, match="coincide"):
        joint_line(robot, q0, q0)
    with pytest.raises(InvalidInputError, match="q_end"):
        joint_line(robot, q0, [0.0, np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(InfeasibleError, match="joint line leaves the workspace"):
        joint_line(robot, q0, q0 + np.array([2.0, 0.0, 0.0, 0.0, 0.0]))
