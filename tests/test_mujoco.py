"""The MJCF model against our dynamics: MuJoCo's rigid-body algorithms as a third formulation.

* Inverse dynamics: MuJoCo's ``mj_inverse`` on the open tree (constraints off) gives the
  generalised forces :math:`Q = M\\ddot x + b` in its 17 coordinates; with the loop-closure
  Jacobian :math:`J_c` (9 x 17, from the ``connect`` constraints) and the actuated-dof selector
  :math:`S`, :math:`Q = S^T\\tau + J_c^T\\lambda` is solved for :math:`(\\tau, \\lambda)`. Both sides
  are exact rigid-body computations, so they must agree to rounding: asserted at 1e-9 relative
  (observed about 1e-14).
* Forward simulation: MuJoCo integrates the constrained model (RK4, 0.1 ms, soft constraints
  with a 1 ms time constant and impedance 0.9999) driven by our torques as pure feed-forward
  along a 0.3 s rest-to-rest pick-and-place move; it must track the planned joints.
"""

from __future__ import annotations

import mujoco
import numpy as np
import pytest
from helpers import random_states

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.mjcf import MujocoModel, simulate_feedforward

SEED = 11


@pytest.fixture(scope="module")
def design():
    return Design.load("wu2017")


@pytest.fixture(scope="module")
def robot(design):
    return Robot(design)


@pytest.fixture(scope="module")
def dyn(robot):
    return Dynamics(robot)


@pytest.fixture(scope="module")
def mj(design):
    return MujocoModel(design)


@pytest.mark.parametrize("lengths", [{}, {"L2": 0.8, "r": 0.04}])
def test_model_compiles_assembled(design, lengths):
    d = design.with_geometry(**lengths) if lengths else design
    mj = MujocoModel(d)
    m = mj.model
    assert (m.nq, m.nv, m.neq, m.nu) == (20, 17, 3, 5)
    data = mujoco.MjData(m)
    mujoco.mj_forward(m, data)
    assert np.abs(data.efc_pos).max() < 1e-12  # loops closed at qpos0
    b = d.body
    total = (3 * (b.arm_mass + b.elbow_mass + b.forearm_mass) + b.platform_mass + b.swing_mass
             + b.tool_mass + b.payload_mass)
    assert m.body_subtreemass[0] == pytest.approx(total, rel=1e-14)
    np.testing.assert_allclose(m.dof_armature[mj.actuated_dofs],
                               d.drives.gear_ratio**2 * d.drives.rotor_inertia, rtol=1e-14)


def test_state_map_is_consistent(robot, mj):
    """Mapped states satisfy MuJoCo's loop constraints and put every point where ours are."""
    q, qd, qdd = random_states(robot, 30, SEED)
    st = mj.state(q, qd, qdd)
    m, data = mj.model, mujoco.MjData(mj.model)
    points = robot.points(q)
    for k in range(len(q)):
        data.qpos[:], data.qvel[:] = st.qpos[k], st.qvel[k]
        mujoco.mj_forward(m, data)
        assert np.abs(data.efc_pos).max() < 1e-12
        assert np.abs(data.efc_vel).max() < 1e-12
        np.testing.assert_allclose(data.site("tip").xpos, points["P"][k], atol=1e-13)
        for i in range(3):
            np.testing.assert_allclose(data.body(f"forearm{i + 1}").xpos, points["B"][k, i],
                                       atol=1e-13)
        back = mj.joints(data.qpos, data.qvel)
        np.testing.assert_allclose(back[0], q[k], atol=1e-15)
        np.testing.assert_allclose(back[1], qd[k], atol=1e-15)
    with pytest.raises(InvalidInputError, match="expected 30 row"):
        mj.state(q, qd[:3])


def test_inverse_dynamics_matches_mujoco(robot, dyn, mj):
    q, qd, qdd = random_states(robot, 60, seed=12)
    st = mj.state(q, qd, qdd)
    ours = dyn.inverse_dynamics(q, qd, qdd)
    m, data = mj.model, mujoco.MjData(mj.model)
    select = np.zeros((m.nv, 5))
    select[mj.actuated_dofs, np.arange(5)] = 1.0
    flags = m.opt.disableflags
    worst = 0.0
    for k in range(len(q)):
        data.qpos[:], data.qvel[:] = st.qpos[k], st.qvel[k]
        mujoco.mj_forward(m, data)
        jac = data.efc_J.reshape(data.nefc, m.nv).copy()
        data.qacc[:] = st.qacc[k]
        m.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
        mujoco.mj_inverse(m, data)
        m.opt.disableflags = flags
        system = np.hstack([select, jac.T])
        sol = np.linalg.lstsq(system, data.qfrc_inverse, rcond=None)[0]
        # 17 equations, 14 unknowns: the 3 forearm spins must need no force (consistent qacc)
        assert np.abs(system @ sol - data.qfrc_inverse).max() < 1e-9 * np.abs(ours[k]).max()
        worst = max(worst, np.abs(sol[:5] - ours[k]).max() / np.abs(ours[k]).max())
    assert worst < 1e-9


def move(t, duration=0.3):
    """A pick-and-place-like rest-to-rest move: 305 mm along x with a 25 mm lift, beta 0 -> 90 deg.

    Time law: the 7th-order polynomial with zero rate, acceleration and jerk at both ends.
    """
    u = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
    s = 35 * u**4 - 84 * u**5 + 70 * u**6 - 20 * u**7
    sd = (140 * u**3 - 420 * u**4 + 420 * u**5 - 140 * u**6) / duration
    sdd = (420 * u**2 - 1680 * u**3 + 2100 * u**4 - 840 * u**5) / duration**2
    start, delta = np.array([-0.1525, 0.0, -0.85, 0.0, 0.0]), np.array([0.305, 0, 0, 0, np.pi / 2])
    x, xd, xdd = (start + s[:, None] * delta, sd[:, None] * delta, sdd[:, None] * delta)
    lift, c, sn = 0.025, np.cos(np.pi * s), np.sin(np.pi * s)
    x[:, 2] += lift * sn
    xd[:, 2] += lift * np.pi * c * sd
    xdd[:, 2] += lift * np.pi * (c * sdd - np.pi * sn * sd**2)
    return x, xd, xdd


def test_feedforward_tracking(robot, dyn, mj):
    """MuJoCo driven by our torques alone follows the plan: joints to 1e-6 rad, tip to 1 um."""

    def plan(t):
        state = dyn.task_inverse_dynamics(*move(t))
        return state.q, state.qd, state.qdd

    run = simulate_feedforward(mj, plan, 0.3, dyn)
    ctrl = dyn.inverse_dynamics(*plan(run.t))
    assert np.abs(ctrl[:, :3]).max() > 10.0  # a real dynamic move, tens of N·m
    assert run.joint_error.max() < 1e-6
    assert run.tool_error.max() < 1e-6


def test_model_for_real_use(design, robot, mj):
    """Joint ranges, drives (gear, ctrlrange, forcerange, joint-side saturation), a home keyframe."""
    m = mj.model
    lim, dr = design.limits, design.drives
    ranges = {f"theta{i}": (lim.theta_min, lim.theta_max) for i in (1, 2, 3)}
    ranges["alpha"] = (lim.alpha_min, lim.alpha_max)
    for name, (low, high) in ranges.items():
        joint = m.joint(name)
        assert joint.limited[0] == 1
        np.testing.assert_array_equal(joint.range, [low, high])
    assert m.joint("beta").limited[0] == 0
    for j, name in enumerate(("theta1", "theta2", "theta3", "alpha", "beta")):
        act = m.actuator(name)
        assert act.gear[0] == dr.gear_ratio[j]
        np.testing.assert_array_equal(act.ctrlrange, [-dr.motor_peak_torque[j],
                                                      dr.motor_peak_torque[j]])
        np.testing.assert_array_equal(act.forcerange, act.ctrlrange)
        np.testing.assert_allclose(m.jnt_actfrcrange[m.joint(name).id],
                                   [-dr.peak_torque[j], dr.peak_torque[j]], rtol=1e-15)
    data = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, data, m.key("home").id)
    mujoco.mj_forward(m, data)
    assert np.abs(data.efc_pos).max() < 1e-12  # the loops are closed at home
    np.testing.assert_allclose(mj.joints(data.qpos, data.qvel)[0], mj.q_ref, atol=1e-15)
    np.testing.assert_allclose(data.site("tip").xpos, robot.fk(mj.q_ref)[:3], atol=1e-13)
    # a command beyond the drives' range is saturated at the motor's peak torque, like the drive
    data.ctrl[:] = 10 * mj.ctrl(dr.peak_torque)
    mujoco.mj_forward(m, data)
    np.testing.assert_allclose(data.qfrc_actuator[mj.actuated_dofs], dr.peak_torque, rtol=1e-12)


def test_joint_range_acts_outside_it(design, mj):
    """Inside its range a joint meets no limit constraint; past theta_max one acts against it."""
    m, data = mj.model, mujoco.MjData(mj.model)
    mujoco.mj_resetDataKeyframe(m, data, m.key("home").id)
    mujoco.mj_forward(m, data)
    assert not (data.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT).any()
    data.qpos[mj.addresses["theta1"][0]] = design.limits.theta_max + 0.01
    mujoco.mj_forward(m, data)
    assert (data.efc_type == mujoco.mjtConstraint.mjCNSTR_LIMIT_JOINT).sum() == 1


def test_floor_contacts(design, robot, mj):
    """Contacts are off by default; with a floor, the tool touches it and nothing else does."""
    tip_z = robot.fk(mj.q_ref)[2]
    assert mj.model.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_CONTACT
    with pytest.raises(InvalidInputError, match="floor"):
        MujocoModel(design, floor=float("nan"))
    for floor, touching in ((tip_z + 0.01, True), (tip_z - 0.01, False)):
        m = MujocoModel(design, floor=floor).model
        data = mujoco.MjData(m)
        mujoco.mj_resetDataKeyframe(m, data, m.key("home").id)
        mujoco.mj_forward(m, data)
        bodies = {m.body(m.geom_bodyid[g]).name for c in data.contact[:data.ncon]
                  for g in (c.geom1, c.geom2)}
        assert (data.ncon > 0) == touching
        if touching:
            assert bodies == {"world", "tool"}
