"""TOPP delivers motions that hold every limit to 0.1 % between gridpoints (optim/topp/solve.py:
refinement where the check fails, then a uniform slow-down), checked on dense samples."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.limits import MotionLimits
from hybrid5.optim.paths import JointPath, waypoint_path
from hybrid5.optim.status import Status
from hybrid5.optim.topp import TOPP_TOL, topp

#: Waypoint paths with quintic blends; at the former 1 % check they exceed the torque limit.
ZIGZAG = [[-0.15, 0, -0.85, 0, 0], [-0.05, 0.08, -0.80, 0.3, 0.5], [0.05, -0.08, -0.9, -0.3, -0.5],
          [0.15, 0, -0.85, 0, 0]]
SQUARE = [[-0.1, -0.1, -0.85, 0, 0], [0.1, -0.1, -0.85, 0, 0], [0.1, 0.1, -0.85, 0, 1],
          [-0.1, 0.1, -0.85, 0, 0], [-0.1, -0.1, -0.80, 0, 0]]
DENSE_RATE = 50_000.0


@pytest.fixture(scope="module")
def model():
    design = Design.load("wu2017")
    robot = Robot(design)
    return design, robot, Dynamics(robot), MotionLimits.from_design(design)


def _dense_excess(result, design) -> float:
    """Worst torque or speed ratio - 1 over samples at 50 kHz (recomputed, not the check's)."""
    smp = result.sample(DENSE_RATE)
    torque = np.abs(smp.tau) / design.drives.peak_torque
    speed = np.abs(smp.qd) / design.drives.max_speed
    return float(max(torque.max(), speed.max()) - 1.0)


def test_waypoint_path_holds_every_limit_to_a_tenth_of_a_percent(model):
    design, robot, dyn, limits = model
    path = JointPath(robot, waypoint_path(np.array(ZIGZAG), blend="smooth"))
    former = topp(path, limits, dynamics=dyn, verify_tol=0.01, warn=False)
    assert former.status is Status.OPTIMAL
    assert _dense_excess(former, design) > 2 * TOPP_TOL  # the excess the former check let by
    res = topp(path, limits, dynamics=dyn)
    assert res.status is Status.OPTIMAL
    assert res.verification.tol == TOPP_TOL == 1e-3
    assert res.verification.passed
    assert _dense_excess(res, design) <= TOPP_TOL
    assert res.duration == pytest.approx(former.duration, rel=0.01)  # a refined grid, no slower


@pytest.mark.slow  # two solves with up to nine rounds (~20 s)
def test_slow_down_when_refinement_is_not_enough(model):
    design, robot, dyn, limits = model
    path = JointPath(robot, waypoint_path(np.array(SQUARE), blend="smooth"))
    refined_only = topp(path, limits, dynamics=dyn)  # 8 refinements are not enough here
    assert refined_only.verification.passed
    assert any("scaled by" in n for n in refined_only.stats.notes)
    assert _dense_excess(refined_only, design) <= TOPP_TOL
    free = topp(path, limits, dynamics=dyn, refine=False, warn=False)
    assert not free.verification.passed  # the same path unrefined exceeds 0.1 %
    assert refined_only.duration >= free.duration
    assert refined_only.duration <= free.duration * (1 + 5 * TOPP_TOL)
