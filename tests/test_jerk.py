"""Jerk-limited time-optimal motion (third-order TOPP): rest to rest at zero acceleration, every
limit held between gridpoints and in the exported samples, the torque-only limit, the closed form
of a pure roll move (and ruckig), clear errors."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.jerk import topp_jerk
from hybrid5.optim.limits import MotionLimits
from hybrid5.optim.paths import JointPath, standard_cycle, waypoint_path
from hybrid5.optim.scurve import scurve
from hybrid5.optim.status import InfeasibleError, Status
from hybrid5.optim.topp import topp
from hybrid5.studies.trajectory_file import read_trajectory

JERK = np.array([2e4, 2e4, 2e4, 4e4, 4e4])
LINE = [[0.0, 0.0, -0.8, 0.0, 0.0], [0.2, 0.1, -0.85, 0.3, 0.5]]


@pytest.fixture(scope="module")
def setup():
    design = Design.load("wu2017")
    robot = Robot(design)
    return design, robot, Dynamics(robot)


@pytest.fixture(scope="module")
def smooth_cycle(setup):
    return JointPath(setup[1], standard_cycle(blend="smooth"))


def _check_csv_alone(path, design, dynamics, jerk, tol=0.01):
    """The limits from the CSV alone: rest at zero acceleration at both ends, jerk by differences
    of the accelerations, torques recomputed by the inverse dynamics, speeds."""
    traj = read_trajectory(path, need=("q", "qd", "qdd", "qddd", "tau"))
    t, q, qd, qdd = traj.t, traj.q, traj.qd, traj.qdd
    assert np.abs(qd[[0, -1]]).max() < 1e-9
    assert np.abs(qdd[[0, -1]]).max() < 1e-6
    diffs = np.abs(np.diff(qdd, axis=0)) / np.diff(t)[:, None]
    assert np.all(diffs <= jerk * (1.0 + tol)), (diffs / jerk).max(axis=0)
    tau = dynamics.inverse_dynamics(q, qd, qdd)
    assert np.all(np.abs(tau) <= design.drives.peak_torque * (1.0 + tol))
    assert np.all(np.abs(qd) <= design.drives.max_speed * (1.0 + tol))
    return t[-1]


@pytest.mark.parametrize("which", ["line", "cycle"])
def test_cli_jerk_limited_csv_holds_every_limit(which, setup, tmp_path):
    """The two commands of the issue succeed, and their CSVs hold every limit on their own."""
    from typer.testing import CliRunner

    from hybrid5.studies.cli import app

    design, _, dyn = setup
    out = tmp_path / "traj.csv"
    if which == "line":
        wp = tmp_path / "line.csv"
        wp.write_text("x,y,z,alpha,beta\n" + "\n".join(",".join(map(str, r)) for r in LINE) + "\n")
        args = ["topp", "--waypoints", str(wp)]
    else:
        args = ["topp", "--cycle"]
    res = CliRunner().invoke(app, [*args, "--jerk", *map(str, JERK), "--out", str(out)])
    assert res.exit_code == 0, res.output
    duration = _check_csv_alone(out, design, dyn, JERK)
    assert duration > 0.0


def test_rest_to_rest_and_verified(setup, smooth_cycle):
    design, _, dyn = setup
    res = topp_jerk(smooth_cycle, MotionLimits.from_design(design, joint_jerk=JERK), dynamics=dyn)
    assert res.success
    assert res.verification.passed, res.verification.worst
    names = {c.name for c in res.verification.checks}
    assert {f"joint jerk {n}" for n in ("theta1", "beta")} <= names
    smp = res.sample(times=np.array([0.0, res.duration]))
    np.testing.assert_allclose(smp.qd, 0.0, atol=1e-12)
    np.testing.assert_allclose(smp.qdd, 0.0, atol=1e-9)
    # slower than the bang-bang optimum, and its jerk is bounded (the torque-only one is not)
    bang = topp(smooth_cycle, MotionLimits.from_design(design), dynamics=dyn)
    assert res.duration > bang.duration
    peak = np.abs(res.sample(5000.0).qddd).max(axis=0)
    assert np.all(peak <= JERK * (1.0 + res.verification.tol))
    assert np.any(peak >= 0.98 * JERK)  # the jerk limit binds somewhere


def test_very_high_jerk_meets_the_torque_only_optimum(setup, smooth_cycle):
    design, _, dyn = setup
    ref = topp(smooth_cycle, MotionLimits.from_design(design), dynamics=dyn, n_gridpoints=1000)
    res = topp_jerk(smooth_cycle, MotionLimits.from_design(design, joint_jerk=1e4 * JERK),
                    dynamics=dyn)
    assert res.verification.passed
    assert abs(res.duration / ref.duration - 1.0) < 0.005


def test_pure_roll_move_is_the_seven_segment_s_curve(setup):
    """Only beta moves: its torque is inertia times acceleration, so the jerk-limited optimum is
    the closed-form S-curve under (speed, torque / inertia, jerk); ruckig agrees (0.2 %)."""
    design, robot, dyn = setup
    pose = [0.0, 0.0, -0.85, 0.0, 0.0]
    dbeta = 2.0
    jp = JointPath(robot, waypoint_path([pose, [*pose[:4], dbeta]]))
    res = topp_jerk(jp, MotionLimits.from_design(design, joint_jerk=JERK), dynamics=dyn)
    q = robot.ik(pose)
    inertia = dyn.mass_matrix(q)[4, 4]
    v, a, j = design.drives.max_speed[4], design.drives.peak_torque[4] / inertia, JERK[4]
    exact = scurve(dbeta, v, a, j).duration
    assert res.verification.passed
    assert abs(res.duration / exact - 1.0) < 0.002
    ruckig = pytest.importorskip("ruckig")
    otg = ruckig.Ruckig(1)
    inp, traj = ruckig.InputParameter(1), ruckig.Trajectory(1)
    inp.current_position, inp.target_position = [0.0], [dbeta]
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [v], [a], [j]
    otg.calculate(inp, traj)
    assert abs(res.duration / traj.duration - 1.0) < 0.002


def test_nlp_derivatives_are_casadi_ad(setup, smooth_cycle):
    """The Jacobian and Hessian assembled from one interval's derivatives are CasADi's AD of the
    whole NLP (with breakpoint rows and a norm limit)."""
    import casadi as ca

    from hybrid5.optim.jerk import solve as jerk_solve
    from hybrid5.optim.jerk.nlp import IPOPT_OPTIONS, build_nlp
    from hybrid5.optim.status import SolveStats

    design, _, dyn = setup
    limits = MotionLimits.from_design(design, joint_jerk=JERK, tool_acceleration=50.0)
    ref = jerk_solve._reference(smooth_cycle, limits, dyn, 40, SolveStats())
    problem = jerk_solve._grid_problem(smooth_cycle, jerk_solve.jerk_grid(smooth_cycle, ref, 40),
                                       limits, dyn)
    assert problem.breaks.size
    nlp = build_nlp(problem, limits, jerk_solve._start(ref, problem, limits))
    auto = ca.nlpsol("auto", "ipopt", nlp.nlp, IPOPT_OPTIONS)
    rng = np.random.default_rng(1)
    w, lam = rng.random(nlp.w0.size), rng.standard_normal(nlp.lbg.size)
    jac, jac_ref = nlp.jac_g(w, [])[1], auto.get_function("nlp_jac_g")(w, [])[1]
    hess, hess_ref = nlp.hess_lag(w, [], 1.0, lam), auto.get_function("nlp_hess_l")(w, [], 1.0, lam)
    hess_ref = np.triu(np.array(ca.densify(hess_ref)))
    np.testing.assert_allclose(np.array(ca.densify(jac)), np.array(ca.densify(jac_ref)),
                               rtol=0, atol=1e-9)
    np.testing.assert_allclose(np.array(ca.densify(hess)), hess_ref, rtol=0, atol=1e-9)


def test_curvature_jump_is_a_clear_error(setup):
    design, robot, dyn = setup
    jp = JointPath(robot, standard_cycle())  # circular blends
    with pytest.raises(InvalidInputError,
                       match=r"jerk limits: the second path derivative jumps at s = 0\.0125"):
        topp_jerk(jp, MotionLimits.from_design(design, joint_jerk=JERK), dynamics=dyn)


def test_infeasible_at_rest_names_the_limit(setup):
    design = setup[0]
    data = design.to_dict()
    data["body"]["payload_mass"] = 100.0
    heavy = Design.from_dict(data)
    jp = JointPath(Robot(heavy), standard_cycle(blend="smooth"))
    with pytest.raises(InfeasibleError, match="joint torque"):
        topp_jerk(jp, MotionLimits.from_design(heavy, joint_jerk=JERK),
                  dynamics=Dynamics(Robot(heavy)))


# --- the TOPP robustness suite with jerk limits added -----------------------------------------

SUITE = yaml.safe_load((Path(__file__).parent / "data" / "topp_robustness.yaml").read_text())
SMOOTH_CASES = [  # new cases for smooth paths only
    {"name": "smooth cycle with a tool-tip jerk limit", "path": {"kind": "cycle"},
     "limits": {"tool_jerk": 2000.0}, "expect": "feasible"},
    {"name": "smooth loop through six poses with swing and roll",
     "path": {"kind": "waypoints", "blend_radius": 0.02,
              "poses": [[-0.1, -0.1, -0.85, 0.0, 0.0], [0.1, -0.1, -0.82, 0.4, 0.5],
                        [0.1, 0.1, -0.85, 0.0, 1.0], [-0.1, 0.1, -0.82, -0.4, 1.5],
                        [-0.1, -0.05, -0.85, 0.0, 2.0], [0.0, 0.0, -0.80, 0.2, 2.0]]},
     "expect": "feasible"},
]


def _jerk_cases():
    for case in SUITE["cases"] + SMOOTH_CASES:
        if "sd_end" in case:  # the jerk-limited motion is rest to rest
            continue
        yield pytest.param(case, id=case["name"])


@pytest.mark.parametrize("case", list(_jerk_cases()))
def test_robustness_suite_with_jerk_limits(case, setup):
    """Every path of the TOPP suite (corners blended smoothly; sharp corners and reversals stop
    there, at rest) under the design's jerk limits too: feasible cases succeed and pass the check
    between gridpoints, infeasible ones name the limit."""
    design, robot, dyn = setup
    spec = dict(case["path"])
    kind = spec.pop("kind")
    spec["blend"] = "smooth"
    if "design" in case:
        data = design.to_dict()
        data["body"].update(case["design"]["body"])
        design = Design.from_dict(data)
        robot, dyn = Robot(design), Dynamics(Robot(design))
    limits = MotionLimits.from_design(design, jerk=True, **case.get("limits", {}))

    def run():
        tool = standard_cycle(**spec) if kind == "cycle" else waypoint_path(spec.pop("poses"), **spec)
        return topp_jerk(JointPath(robot, tool), limits, dynamics=dyn, n_gridpoints=100)

    if case["expect"] == "feasible":
        res = run()
        assert res.status is Status.OPTIMAL, res.message
        assert res.verification.passed, res.verification.worst
        assert 0.0 < res.duration < np.inf
        smp = res.sample(times=np.array([0.0, res.duration]))
        np.testing.assert_allclose(smp.qdd, 0.0, atol=1e-6)
    else:
        with pytest.raises(InfeasibleError) as info:
            run()
        assert case["which"] in info.value.which


ZIGZAG = [[-0.15, -0.1, -0.85, 0.0, 0.0], [-0.05, 0.1, -0.8, 0.3, 0.5],
          [0.05, -0.1, -0.85, 0.0, 1.0], [0.15, 0.05, -0.82, 0.0, 1.0]]


@pytest.mark.parametrize("which", ["standard cycle", "line", "zigzag with swing and roll"])
def test_second_formulation_agrees(which, setup):
    """A second formulation (time grids, one phase per path segment, free node positions,
    B-spline path coefficients; optim.jerk.timegrid) meets the path-grid optimum within 0.5 %."""
    from hybrid5.optim.jerk.timegrid import time_domain_jerk

    design, robot, dyn = setup
    tool = {"standard cycle": lambda: standard_cycle(blend="smooth"),
            "line": lambda: waypoint_path(LINE),
            "zigzag with swing and roll": lambda: waypoint_path(ZIGZAG, blend_radius=0.02,
                                                                blend="smooth")}[which]()
    jp = JointPath(robot, tool)
    limits = MotionLimits.from_design(design, jerk=True)
    ref = topp_jerk(jp, limits, dynamics=dyn)
    other = time_domain_jerk(jp, limits, dynamics=dyn, n_intervals=300, start=ref.profile)
    assert abs(other.solution["duration"] / ref.duration - 1.0) < 0.005


def test_between_given_boundary_states(setup):
    """Two halves of a line joined at a given path speed (zero acceleration there): each half
    starts and ends in its boundary state and holds every limit; together they take longer than
    the optimal rest-to-rest move over the whole line (which is free to choose that speed);
    an end speed the limits do not admit is named."""
    design, robot, dyn = setup
    a, b = np.array(LINE[0]), np.array(LINE[1])
    mid = 0.5 * (a + b)
    limits = MotionLimits.from_design(design, jerk=True)
    whole = topp_jerk(JointPath(robot, waypoint_path([a, b])), limits, dynamics=dyn)
    v = 0.5 * float(np.max(whole.sd))
    first = topp_jerk(JointPath(robot, waypoint_path([a, mid])), limits, dynamics=dyn, sd_end=v)
    second = topp_jerk(JointPath(robot, waypoint_path([mid, b])), limits, dynamics=dyn, sd_start=v)
    for res, ends in ((first, (0.0, v)), (second, (v, 0.0))):
        assert res.verification.passed, res.verification.worst
        np.testing.assert_allclose([res.sd[0], res.sd[-1]], ends, atol=1e-9)
        np.testing.assert_allclose([res.sdd[0], res.sdd[-1]], 0.0, atol=1e-6)
    assert first.duration + second.duration > whole.duration
    with pytest.raises(InfeasibleError, match="boundary"):
        topp_jerk(JointPath(robot, waypoint_path([a, mid])), limits, dynamics=dyn, sd_end=50.0)


def test_second_formulation_from_its_own_start(setup):
    """Without a start from the path-grid solution (a slow S-shaped move instead), the
    time-grid transcription finds the same optimum."""
    from hybrid5.optim.jerk.timegrid import time_domain_jerk

    design, robot, dyn = setup
    jp = JointPath(robot, waypoint_path(LINE))
    limits = MotionLimits.from_design(design, jerk=True)
    ref = topp_jerk(jp, limits, dynamics=dyn)
    other = time_domain_jerk(jp, limits, dynamics=dyn, n_intervals=200)
    assert abs(other.solution["duration"] / ref.duration - 1.0) < 0.005
