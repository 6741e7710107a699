"""The shared figure style and the TOPP phase plane's torque/acceleration boundary."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.optimize import linprog

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.limits import MotionLimits
from hybrid5.optim.paths import JointPath, standard_cycle
from hybrid5.optim.plotstyle import joint_style, legend_outside, plot_joint_curves
from hybrid5.optim.topp.constraints import path_constraints
from hybrid5.optim.topp.plots import order2_boundary


def test_joint_styles_tell_every_joint_apart():
    styles = [joint_style(j) for j in range(5)]
    assert len({s["color"] for s in styles}) == 5
    # theta2 and theta3 coincide on symmetric moves: wide under, dashed over
    assert styles[1]["lw"] > 2 * styles[2]["lw"]
    assert styles[2]["ls"] != "-"
    assert styles[1]["zorder"] < styles[2]["zorder"]
    with pytest.raises(ValueError, match="joint index 5"):
        joint_style(5)


def test_legend_outside_leaves_the_axes():
    from matplotlib.figure import Figure

    fig = Figure(layout="constrained")
    ax = fig.add_subplot()
    lines = plot_joint_curves(ax, np.arange(3.0), np.zeros((3, 5)))
    assert lines[0].get_label() == "$\\theta_1$"
    for where in ("right", "above", "below"):
        legend = legend_outside(ax, where=where)
        x, y = legend.get_bbox_to_anchor().transformed(ax.transAxes.inverted()).p0
        assert x >= 1.0 or y >= 1.0 or y < 0.0


def test_order2_boundary_matches_a_linear_program():
    robot = Robot(Design.load("wu2017"))
    path = JointPath(robot, standard_cycle())
    s = np.linspace(0.0, path.length, 41)
    s = np.union1d(s, path.breakpoints)
    cons = path_constraints(path, s, MotionLimits.from_design(robot.design),
                            Dynamics(robot, jit=False), scheme="collocation")
    boundary = order2_boundary(cons)
    assert np.count_nonzero(boundary < 1e4) >= 5  # the check below meets real bounds
    for i in range(0, s.size, 4):
        # max x s.t. a u + b x + c <= 0, 0 <= x <= 1e4: a 2-variable LP
        lp = linprog([0.0, -1.0], A_ub=np.column_stack([cons.a[i], cons.b[i]]), b_ub=-cons.c[i],
                     bounds=[(None, None), (0.0, 1e4)], method="highs")
        assert lp.status == 0
        expected = lp.x[1]
        if expected < 1e4 - 1e-6:
            assert boundary[i] == pytest.approx(expected, rel=1e-9, abs=1e-12)
        else:
            assert boundary[i] >= 1e4 - 1e-6
