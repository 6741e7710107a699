"""Strut (forearm) forces from the closed chain cut at the forearms: the cut chain gives the
reduced model's torques back (the check of the multipliers), statics, and the strut-force limit
reaching TOPP-RA, the jerk-limited TOPP and the verification from one definition."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid5.kinematics import Design, InvalidInputError, Robot, delta
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.struts import StrutForces
from hybrid5.optim.jerk import topp_jerk
from hybrid5.optim.limits import MotionLimits, StrutForceLimit
from hybrid5.optim.paths import JointPath, standard_cycle
from hybrid5.optim.topp import path_point, topp


@pytest.fixture(scope="module")
def setup():
    design = Design.load("wu2017")
    robot = Robot(design)
    return design, robot, Dynamics(robot, jit=False), StrutForces(robot)


def _states(robot, n, seed):
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-0.12, 0.12, n), rng.uniform(-0.12, 0.12, n),
                             rng.uniform(-0.9, -0.75, n), rng.uniform(-0.6, 0.6, n),
                             rng.uniform(-2.0, 2.0, n)])
    return robot.ik(poses), rng.normal(0.0, 2.0, (n, 5)), rng.normal(0.0, 80.0, (n, 5))


def test_cut_chain_gives_the_reduced_torques(setup):
    """Two formulations of the same dynamics: Lagrange with the loop eliminated (the toolkit's)
    and Lagrange with multipliers on the cut chain agree on every joint torque."""
    _, robot, dyn, struts = setup
    q, qd, qdd = _states(robot, 50, 1)
    reduced = dyn.inverse_dynamics(q, qd, qdd, friction=False)
    np.testing.assert_allclose(struts.torques(q, qd, qdd), reduced, rtol=0,
                               atol=1e-10 * np.abs(reduced).max())


def test_statics_carry_the_hanging_bodies(setup):
    """At rest the three strut forces (along the forearms) carry the weight of what hangs from
    them: the vertical sum lies between the platform, wrist and payload's weight and that plus
    the whole forearm weight (their upper share is carried by the arms)."""
    design, robot, _, struts = setup
    q, _, _ = _states(robot, 10, 2)
    f = struts.forces(q, np.zeros_like(q), np.zeros_like(q))
    body = design.body
    hanging = 9.80665 * (body.platform_mass + body.swing_mass + body.tool_mass + body.payload_mass)
    geo = design.geometry
    vertical = []
    for qi, fi in zip(q, f, strict=True):
        pc, _ = delta.platform_fk(*qi[:3], geo.R - geo.r, geo.L1, geo.L2)
        w = np.array(delta.forearm_vectors(pc, qi[:3], geo.R - geo.r, geo.L1)) / geo.L2
        vertical.append(float(np.sum(fi * -w[:, 2])))  # tension pulls the platform up along -w
    vertical = np.array(vertical)
    assert np.all(vertical > hanging * 0.999)
    assert np.all(vertical < hanging + 9.80665 * 3 * body.forearm_mass)


def test_strut_limit_path_form_equals_state_form(setup):
    _, robot, dyn, struts = setup
    jp = JointPath(robot, standard_cycle())
    rng = np.random.default_rng(3)
    s = np.sort(rng.uniform(0.0, jp.length, 30))
    sd, sdd = rng.uniform(0.0, 2.0, 30), rng.uniform(-30.0, 30.0, 30)
    term = StrutForceLimit(120.0, model=struts)
    along = term.path_value(path_point(jp, s, "right", dyn), sd[:, None], sdd[:, None])
    q, qd, qdd = jp.motion(s, sd, sdd)
    np.testing.assert_allclose(along, struts.forces(q, qd, qdd), rtol=1e-9, atol=1e-9)


def test_strut_limit_reaches_topp_and_the_jerk_limited_topp(setup):
    design, robot, dyn, struts = setup
    free = topp(JointPath(robot, standard_cycle()), MotionLimits.from_design(design), dynamics=dyn)
    smp = free.sample(5000.0)
    peak = np.abs(struts.forces(smp.q, smp.qd, smp.qdd)).max()
    cap = StrutForceLimit(0.7 * peak, model=struts)
    capped = topp(JointPath(robot, standard_cycle()), MotionLimits.from_design(design, extra=(cap,)),
                  dynamics=dyn)
    assert capped.duration > free.duration
    assert capped.verification.passed
    assert any(b.startswith("strut force") for b in capped.binding)
    smp = capped.sample(5000.0)
    assert np.abs(struts.forces(smp.q, smp.qd, smp.qdd)).max() <= 0.7 * peak * 1.01
    jerk = topp_jerk(JointPath(robot, standard_cycle(blend="smooth")),
                     MotionLimits.from_design(design, jerk=True, extra=(cap,)), dynamics=dyn,
                     n_gridpoints=100)
    assert jerk.verification.passed
    smp = jerk.sample(5000.0)
    assert np.abs(struts.forces(smp.q, smp.qd, smp.qdd)).max() <= 0.7 * peak * 1.01


def test_strut_limit_needs_its_model():
    with pytest.raises(InvalidInputError, match="StrutForces"):
        StrutForceLimit(120.0)
    with pytest.raises(InvalidInputError, match=r"strut_force\[arm 2\] = -1\.0"):
        StrutForceLimit([120.0, -1.0, 120.0], model=StrutForces(Robot(Design.load("wu2017"))))


def test_cli_strut_force_limit_held_in_the_csv(setup, tmp_path):
    """``hybrid5 topp --cycle --strut-force 120``: the strut forces recomputed from the CSV's
    joints hold the limit."""
    from typer.testing import CliRunner

    from hybrid5.studies.cli import app
    from hybrid5.studies.trajectory_file import read_trajectory

    _, _, _, struts = setup
    out = tmp_path / "traj.csv"
    res = CliRunner().invoke(app, ["topp", "--cycle", "--strut-force", "120", "--out", str(out)])
    assert res.exit_code == 0, res.output
    traj = read_trajectory(out)
    q, qd, qdd = traj.q, traj.qd, traj.qdd
    assert np.abs(struts.forces(q, qd, qdd)).max() <= 120.0 * 1.01
