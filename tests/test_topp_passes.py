"""The compiled TOPP-RA passes (optim/topp/passes.py, each stage LP by eliminating u) against
toppra's seidel LPs (solvers.reachability_passes, bit-identical to toppra's own passes): the same
status, controllable sets and speeds to rounding, durations within 1e-9 s."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid5.kinematics import Design, Robot, compiled
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.limits import MotionLimits as Limits
from hybrid5.optim.paths import JointPath, line, standard_cycle, waypoint_path
from hybrid5.optim.status import Status
from hybrid5.optim.topp import make_grid, path_constraints
from hybrid5.optim.topp.passes import PASSES_SOURCE, load_passes
from hybrid5.optim.topp.solvers import solve_toppra

pytestmark = pytest.mark.skipif(compiled.compiler() is None, reason="no C compiler")

ZIGZAG = [[-0.15, 0, -0.85, 0, 0], [-0.05, 0.08, -0.80, 0.3, 0.5], [0.05, -0.08, -0.9, -0.3, -0.5],
          [0.15, 0, -0.85, 0, 0]]
#: A corner without a blend: the path stops there (a zero-width controllable set).
CORNER = [[-0.1, 0, -0.85, 0, 0], [0, 0.1, -0.85, 0, 0], [0.1, 0, -0.85, 0, 0]]


def _duration(s, x):
    sd = np.sqrt(np.maximum(x, 0.0))
    return float(np.sum(2.0 * np.diff(s) / (sd[1:] + sd[:-1])))


@pytest.fixture(scope="module")
def cases():
    design = Design.load("wu2017")
    robot = Robot(design)
    dyn = Dynamics(robot)
    limits = Limits.from_design(design)
    cycle = JointPath(robot, standard_cycle())
    zigzag = JointPath(robot, waypoint_path(np.array(ZIGZAG), blend="smooth"))
    corner = JointPath(robot, waypoint_path(np.array(CORNER), blend_radius=0.0))
    straight = JointPath(robot, line([-0.1, 0.0, -0.85, 0.0, 0.0], [0.1, 0.0, -0.85, 0.0, 0.0]))
    return [
        (path_constraints(cycle, make_grid(cycle, 1000), limits, dyn), 0.0, 0.0, True),
        (path_constraints(cycle, make_grid(cycle, 50), limits, dyn), 0.0, 0.0, True),
        (path_constraints(zigzag, make_grid(zigzag, 400), limits, dyn), 0.0, 0.0, True),
        (path_constraints(corner, make_grid(corner, 300), limits, dyn), 0.0, 0.0, True),
        (path_constraints(straight, make_grid(straight, 200),
                          Limits(tool_speed=0.5, tool_acceleration=5.0)), 0.3, 0.1, True),
        # stopping from 0.5 m/s needs 0.25 m of the 0.2 m: not controllable
        (path_constraints(straight, make_grid(straight, 200),
                          Limits(tool_speed=0.5, tool_acceleration=0.5)), 0.5, 0.0, False),
        # cannot hold the arms against gravity: an empty stage
        (path_constraints(cycle, make_grid(cycle, 100), Limits(joint_torque=[1.0] * 5), dyn),
         0.0, 0.0, False),
    ]


def test_compiled_passes_agree_with_the_seidel_lps(cases):
    for cons, sd0, sd1, feasible in cases:
        ours = solve_toppra(cons, sd0, sd1, compiled=True)
        seidel = solve_toppra(cons, sd0, sd1)
        assert ours.status is seidel.status
        assert ours.status.is_success is feasible
        if not feasible:
            # the same failing stage (NaN) or the same sets with the start outside
            np.testing.assert_array_equal(np.isnan(ours.controllable),
                                          np.isnan(seidel.controllable))
            continue
        assert ours.status is Status.OPTIMAL
        np.testing.assert_allclose(ours.controllable, seidel.controllable, rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(ours.x, seidel.x, rtol=1e-9, atol=1e-12)
        assert abs(_duration(cons.s, ours.x) - _duration(cons.s, seidel.x)) <= 1e-9


def test_every_stage_meets_its_rows_and_the_next_set(cases):
    """Independently of toppra's code: x_i in K_i, and every row a u + b x + c <= 0 at each
    stage of the compiled profile, to the forward pass's rounding guards (1e-6 of the unit
    limit), as closely as with the seidel LPs."""
    for cons, sd0, sd1, feasible in cases:
        if not feasible:
            continue
        worst = []
        for flag in (True, False):
            prof = solve_toppra(cons, sd0, sd1, compiled=flag)
            x, K = prof.x, prof.controllable
            u = np.diff(x) / (2.0 * np.diff(cons.s))
            assert np.all(x >= K[:, 0] - 1e-12)
            assert np.all(x <= K[:, 1] * (1 + 1e-12) + 1e-15)
            rows = cons.a[:-1] * u[:, None] + cons.b[:-1] * x[:-1, None] + cons.c[:-1]
            worst.append(rows.max())
        assert worst[0] <= 1e-6
        assert worst[0] <= worst[1] + 1e-9


def test_without_a_compiler_the_seidel_passes_run(monkeypatch, cases):
    monkeypatch.setenv("HYBRID5_COMPILE", "0")
    assert load_passes(False) is None
    cons, sd0, sd1, _ = cases[1]
    assert np.array_equal(solve_toppra(cons, sd0, sd1, compiled=True).x,
                          solve_toppra(cons, sd0, sd1).x)
    assert "hybrid5_topp_passes" in PASSES_SOURCE
