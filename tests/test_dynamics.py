"""Inverse dynamics: checked against a second formulation, energy, gradients and closed cases.

The second formulation (:func:`virtual_work_torques`) is written here independently of the
Lagrangian in ``kinematics/dynamics.py``: d'Alembert's principle (virtual work of the inertia and
gravity forces, the seed's eq. (18)) with hand-derived accelerations (the platform acceleration
from the twice-differentiated loop closure) and body Jacobians; nothing is differentiated by
CasADi there.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import random_states

from hybrid5.kinematics import (
    Design,
    DesignError,
    InvalidInputError,
    Robot,
    UnreachablePoseError,
    delta,
    wrist,
)
from hybrid5.kinematics.dynamics import GRAVITY, Dynamics

RNG_SEED = 20240611


@pytest.fixture(scope="module")
def robot():
    return Robot(Design.load("wu2017"))


@pytest.fixture(scope="module")
def dyn(robot):
    return Dynamics(robot)


@pytest.fixture(scope="module")
def dyn_simplified(robot):
    return Dynamics(robot, variant="simplified", jit=False)


# --- the second formulation -----------------------------------------------------------------------


def virtual_work_torques(design, q, qd, qdd, *, rod=(1 / 3, 1 / 6, 1 / 3), rod_gravity=(0.5, 0.5)):
    r"""Torques by d'Alembert / virtual work: :math:`\tau_k = \sum (m a - m g)\cdot\partial r/\partial q_k
    + (\text{rotational terms})`, in numpy.

    ``rod`` gives the forearm's inertia weights :math:`(w_{BB}, w_{BC}, w_{CC})` in
    :math:`m\,[w_{BB} a_B\cdot J_B + w_{BC}(a_B\cdot J_C + a_C\cdot J_B) + w_{CC} a_C\cdot J_C]`
    (a uniform rod: 1/3, 1/6, 1/3 from :math:`\int_0^1 ((1-s)a_B + s a_C)\cdot((1-s)J_B + s J_C)ds`;
    the simplified model: 2/3, 0, 1/3), ``rod_gravity`` its weights of :math:`z_B, z_C` in the
    potential.
    """
    g, b, dr = design.geometry, design.body, design.drives
    n = q.shape[0]
    th, thd, thdd = q[:, :3].T, qd[:, :3].T, qdd[:, :3].T
    alpha, alphad, alphadd = q[:, 3], qd[:, 3], qdd[:, 3]
    p, _ = delta.platform_fk(*th, g.delta_offset, g.L1, g.L2)
    p = np.column_stack(p)
    jp_rows, _, _ = delta.platform_jacobian(tuple(p.T), tuple(th), g.delta_offset, g.L1)
    jp = np.stack([np.stack(r, axis=-1) for r in jp_rows], axis=-2)  # (N, 3, 3)
    pd = np.einsum("nij,nj->ni", jp, qd[:, :3])
    # loop closure |p - S_i|^2 = L2^2 differentiated twice:
    # w.pdd = (w.t) thdd + (wd.t + w.td) thd - wd.pd with wd = pd - t thd, td = dt/dθ thd
    rows, rhs = np.empty((n, 3, 3)), np.empty((n, 3))
    tangents, curvatures = [], []
    for i in range(3):
        c, s = delta.ARM_DIRECTIONS[i]
        u = np.array([c, s, 0.0])
        ez = np.array([0.0, 0.0, 1.0])
        st, ct = np.sin(th[i])[:, None], np.cos(th[i])[:, None]
        t = g.L1 * (-st * u - ct * ez)  # dB/dθ
        tt = g.L1 * (-ct * u + st * ez)  # d²B/dθ²
        tangents.append(t)
        curvatures.append(tt)
        sv = np.column_stack(delta.virtual_elbow(th[i], i, g.delta_offset, g.L1))
        w = p - sv
        wd = pd - t * thd[i][:, None]
        td = tt * thd[i][:, None]
        rows[:, i] = w
        rhs[:, i] = (np.sum(w * t, 1) * thdd[i] + (np.sum(wd * t, 1) + np.sum(w * td, 1)) * thd[i]
                     - np.sum(wd * pd, 1))
    pdd = np.linalg.solve(rows, rhs[..., None])[..., 0]

    jac_p = np.zeros((n, 3, 5))
    jac_p[:, :, :3] = jp
    tau = np.zeros((n, 5))
    gvec = np.array([0.0, 0.0, -GRAVITY])

    def point(mass, acc, jac):
        return mass * np.einsum("ni,nik->nk", acc - gvec, jac)

    tau += point(b.platform_mass, pdd, jac_p)
    for i in range(3):
        jb = np.zeros((n, 3, 5))
        jb[:, :, i] = tangents[i]
        ab = tangents[i] * thdd[i][:, None] + curvatures[i] * thd[i][:, None] ** 2
        ratio = b.arm_com / g.L1  # the arm's centre of mass moves like the elbow, scaled
        tau += point(b.arm_mass, ratio * ab, ratio * jb) + point(b.elbow_mass, ab, jb)
        tau[:, i] += b.arm_inertia_com * thdd[i]
        m = b.forearm_mass
        w_bb, w_bc, w_cc = rod
        tau += m * (w_bb * np.einsum("ni,nik->nk", ab, jb)
                    + w_bc * (np.einsum("ni,nik->nk", ab, jac_p)
                              + np.einsum("ni,nik->nk", pdd, jb))
                    + w_cc * np.einsum("ni,nik->nk", pdd, jac_p))
        tau += m * GRAVITY * (rod_gravity[0] * jb[:, 2] + rod_gravity[1] * jac_p[:, 2])
    axis = np.column_stack(wrist.tool_axis(alpha))
    daxis = np.column_stack(wrist.tool_axis_derivative(alpha))
    for mass, dist in ((b.swing_mass, b.swing_com), (b.tool_mass, b.tool_com),
                       (b.payload_mass, g.tool_length)):
        jac = jac_p.copy()
        jac[:, :, 3] = dist * daxis
        acc = pdd + dist * (daxis * alphadd[:, None] - axis * alphad[:, None] ** 2)
        tau += point(mass, acc, jac)
    # rotations: swing about y; tool: H = I_t α̇ e_y + I_a β̇ a, dH/dt projected on e_y and a
    tau[:, 3] += (b.swing_inertia_com + b.tool_inertia_transverse) * alphadd
    tau[:, 4] += b.tool_inertia_axial * qdd[:, 4]
    tau += np.asarray(dr.gear_ratio) ** 2 * np.asarray(dr.rotor_inertia) * qdd
    return tau


# --- tests ---------------------------------------------------------------------------------------


def test_rest_symmetric_posture(robot, dyn):
    """At rest at O3 = (0, 0, -0.8) m, alpha = beta = 0: equal drive torques, zero wrist torques."""
    thetas = robot.ik_platform([0.0, 0.0, -0.8])
    q = np.array([*thetas, 0.0, 0.0])
    tau = dyn.inverse_dynamics(q, np.zeros(5), np.zeros(5))
    assert tau.shape == (5,)
    assert tau[0] < 0  # holding the arms up against gravity (theta positive downward)
    np.testing.assert_allclose(tau[1:3], tau[0], rtol=1e-12)
    np.testing.assert_allclose(tau[3:], 0.0, atol=1e-12)
    np.testing.assert_allclose(dyn.gravity_torques(q), tau, rtol=1e-12, atol=1e-14)


def test_rest_symmetric_static_balance(robot, dyn):
    """The same posture by hand: virtual power of gravity with the platform moving along z only."""
    thetas = robot.ik_platform([0.0, 0.0, -0.8])
    q = np.array([*thetas, 0.0, 0.0])
    b, g = robot.design.body, robot.design.geometry
    # equal drive rates move the platform straight down: dz/dθ (all three) = sum of a Jacobian row
    dz = robot.platform_jacobian(q)[2].sum()
    th = thetas[0]
    moving = (b.platform_mass + b.swing_mass + b.tool_mass + b.payload_mass
              + 3 * b.forearm_mass / 2)
    dz_elbow = -g.L1 * np.cos(th)
    power = GRAVITY * (moving * dz + 3 * (b.forearm_mass / 2 + b.elbow_mass) * dz_elbow
                       + 3 * b.arm_mass * (-b.arm_com * np.cos(th)))
    tau = dyn.gravity_torques(q)
    np.testing.assert_allclose(tau[:3].sum(), power, rtol=1e-12)


@pytest.mark.parametrize("variant", ["exact", "simplified"])
def test_two_formulations_agree(robot, dyn, dyn_simplified, variant):
    """Lagrange (CasADi) and virtual work (numpy) agree to 1e-9 relative on 400 random states."""
    q, qd, qdd = random_states(robot, 400, RNG_SEED)
    if variant == "exact":
        ours, weights = dyn, {}
    else:
        ours, weights = dyn_simplified, {"rod": (2 / 3, 0.0, 1 / 3), "rod_gravity": (2 / 3, 1 / 3)}
    tau = ours.inverse_dynamics(q, qd, qdd)
    ref = virtual_work_torques(robot.design, q, qd, qdd, **weights)
    scale = np.abs(ref).max(axis=1, keepdims=True)
    assert np.all(np.abs(tau - ref) <= 1e-9 * scale)
    # and the two variants really differ
    if variant == "simplified":
        assert np.abs(tau - dyn.inverse_dynamics(q, qd, qdd)).max() > 1e-3


def test_gravity_is_gradient_of_potential(robot, dyn):
    q, _, _ = random_states(robot, 50, seed=1)
    zero = np.zeros_like(q)
    h = 1e-6
    grad = np.empty_like(q)
    for k in range(5):
        step = np.zeros(5)
        step[k] = h
        grad[:, k] = (dyn.energy(q + step, zero)[1] - dyn.energy(q - step, zero)[1]) / (2 * h)
    tau = dyn.gravity_torques(q)
    # central difference: truncation ~ h² V''' / 6 ~ 1e-12, rounding ~ eps |V| / h ~ 1e-9
    np.testing.assert_allclose(grad, tau, rtol=0, atol=1e-7)
    np.testing.assert_allclose(dyn.inverse_dynamics(q, zero, zero), tau, rtol=1e-12, atol=1e-13)


def test_mass_matrix_is_energy_hessian(robot, dyn):
    q, qd, qdd = random_states(robot, 60, seed=2)
    m = dyn.mass_matrix(q)
    assert m.shape == (60, 5, 5)
    np.testing.assert_allclose(m, m.transpose(0, 2, 1), rtol=0, atol=1e-15)
    assert np.linalg.eigvalsh(m).min() > 0
    kinetic, _ = dyn.energy(q, qd)
    np.testing.assert_allclose(kinetic, 0.5 * np.einsum("ni,nij,nj->n", qd, m, qd), rtol=1e-12)
    # tau(q, 0, qdd) - g(q) = M qdd (no velocity terms at rest)
    tau = dyn.inverse_dynamics(q, np.zeros_like(qd), qdd) - dyn.gravity_torques(q)
    np.testing.assert_allclose(tau, np.einsum("nij,nj->ni", m, qdd), rtol=1e-10, atol=1e-12)
    # the beta axis: tool axial inertia plus reflected rotor inertia, nothing else
    d = robot.design
    np.testing.assert_allclose(
        m[:, 4, 4], d.body.tool_inertia_axial + d.drives.gear_ratio[4] ** 2
        * d.drives.rotor_inertia[4], rtol=1e-12)


def smooth_trajectory(robot, n, t_end, seed):
    """q(t) = q0 + sum_k a_k sin(w_k t + phi_k) with exact rates and accelerations."""
    rng = np.random.default_rng(seed)
    q0 = robot.ik([0.02, -0.03, -0.9, 0.3, 0.2])
    amp = rng.uniform(0.02, 0.08, (3, 5))
    w = rng.uniform(2.0, 9.0, (3, 5))
    phi = rng.uniform(0, 2 * np.pi, (3, 5))

    def at(t):
        arg = w[None] * t[:, None, None] + phi[None]
        return (q0 + (amp * np.sin(arg)).sum(1), (amp * w * np.cos(arg)).sum(1),
                -(amp * w**2 * np.sin(arg)).sum(1))
    return at


def test_energy_balance(robot, dyn):
    """int tau.qd dt = Delta(T + V) along a random smooth trajectory, composite Gauss-Legendre."""
    traj = smooth_trajectory(robot, 5, 1.0, seed=3)
    nodes, weights = np.polynomial.legendre.leggauss(6)
    panels = np.linspace(0.0, 1.0, 201)
    mid, half = (panels[1:] + panels[:-1]) / 2, (panels[1:] - panels[:-1]) / 2
    t = (mid[:, None] + half[:, None] * nodes[None]).ravel()
    wt = (half[:, None] * weights[None]).ravel()
    q, qd, qdd = traj(t)
    power = np.sum(dyn.inverse_dynamics(q, qd, qdd) * qd, axis=1)
    work = np.sum(wt * power)
    (q_a, qd_a, _), (q_b, qd_b, _) = traj(np.array([0.0])), traj(np.array([1.0]))
    e_a, e_b = (sum(dyn.energy(a, b)) for a, b in ((q_a, qd_a), (q_b, qd_b)))
    scale = np.sum(wt * np.abs(power))
    assert scale > 1.0  # a real exchange of energy, not a trivial one
    assert abs(work - (e_b - e_a)[0]) <= 1e-6 * scale


def friction_design():
    data = Design.load("wu2017").to_dict()
    data["drives"]["viscous_friction"] = [0.05, 0.05, 0.05, 0.01, 0.01]
    data["drives"]["coulomb_friction"] = [0.3, 0.3, 0.3, 0.05, 0.05]
    return Design.from_dict(data)


def test_path_coefficients(robot, dyn):
    """tau(q, q' s', q' s'' + q'' s'^2) = A s'' + B s'^2 + C, for random s', s''."""
    q, dq, ddq = random_states(robot, 300, seed=4)
    rng = np.random.default_rng(5)
    sd, sdd = rng.uniform(0.1, 3.0, (300, 1)), rng.normal(0, 5.0, (300, 1))
    pc = dyn.path_coefficients(q, dq, ddq)
    assert pc.A.shape == pc.B.shape == pc.C.shape == pc.D.shape == (300, 5)
    np.testing.assert_array_equal(pc.D, 0.0)
    tau = dyn.inverse_dynamics(q, dq * sd, dq * sdd + ddq * sd**2)
    np.testing.assert_allclose(pc.A * sdd + pc.B * sd**2 + pc.C, tau, rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(pc.C, dyn.gravity_torques(q), rtol=1e-12)
    np.testing.assert_allclose(pc.A, np.einsum("nij,nj->ni", dyn.mass_matrix(q), dq), rtol=1e-11,
                               atol=1e-13)


def test_friction_in_torques_and_path_form():
    robot = Robot(friction_design())
    dyn = Dynamics(robot, jit=False)
    q, dq, ddq = random_states(robot, 100, seed=6)
    drives = robot.design.drives
    sd, sdd = 1.7, -2.3
    qd, qdd = dq * sd, dq * sdd + ddq * sd**2
    tau = dyn.inverse_dynamics(q, qd, qdd)
    bare = dyn.inverse_dynamics(q, qd, qdd, friction=False)
    np.testing.assert_allclose(
        tau - bare, drives.viscous_friction * qd + drives.coulomb_friction * np.sign(qd),
        rtol=1e-12, atol=1e-13)
    pc = dyn.path_coefficients(q, dq, ddq)
    np.testing.assert_allclose(pc.A * sdd + pc.B * sd**2 + pc.C + pc.D * sd, tau,
                               rtol=1e-10, atol=1e-10)
    np.testing.assert_allclose(pc.D, drives.viscous_friction * dq, rtol=1e-15)


def test_task_form(robot, dyn):
    """The tool-space form: q = IK(X); J(q) qd = Xd; qdd by finite differences of IK; same tau."""
    rng = np.random.default_rng(7)
    x = np.array([[0.05, -0.1, -0.9, 0.4, 0.1], [-0.1, 0.12, -0.85, -0.7, 2.0]])
    xd, xdd = rng.normal(0, 0.5, (2, 5)), rng.normal(0, 5.0, (2, 5))
    out = dyn.task_inverse_dynamics(x, xd, xdd)
    np.testing.assert_allclose(out.q, robot.ik(x), rtol=1e-13)
    np.testing.assert_allclose(np.einsum("nij,nj->ni", robot.tool_jacobian(out.q), out.qd), xd,
                               rtol=1e-10, atol=1e-12)
    h = 1e-4  # X(t) = X + Xd t + Xdd t²/2; second central difference error ~ h² q'''' ~ 1e-8
    qp, qm = robot.ik(x + xd * h + xdd * h**2 / 2), robot.ik(x - xd * h + xdd * h**2 / 2)
    np.testing.assert_allclose((qp - 2 * out.q + qm) / h**2, out.qdd, rtol=0, atol=1e-5)
    np.testing.assert_allclose((qp - qm) / (2 * h), out.qd, rtol=0, atol=1e-7)
    np.testing.assert_allclose(out.tau, dyn.inverse_dynamics(out.q, out.qd, out.qdd), rtol=1e-11,
                               atol=1e-12)
    single = dyn.task_inverse_dynamics(x[0], xd[0], xdd[0])
    assert single.tau.shape == (5,)
    np.testing.assert_allclose(single.tau, out.tau[0], rtol=1e-14)


def test_motor_load(robot, dyn):
    q, qd, qdd = random_states(robot, 20, seed=8)
    load = dyn.motor_load(q, qd, qdd)
    gear = robot.design.drives.gear_ratio
    np.testing.assert_allclose(load.torque * gear, load.joint_torque, rtol=1e-15)
    np.testing.assert_allclose(load.speed, gear * qd, rtol=1e-15)
    np.testing.assert_allclose(load.power, load.torque * load.speed, rtol=1e-12)


def test_shapes_and_jit_equivalence(robot, dyn):
    q, qd, qdd = random_states(robot, 7, seed=9)
    plain = Dynamics(robot, jit=False)
    batch = dyn.inverse_dynamics(q, qd, qdd)
    assert batch.shape == (7, 5)
    assert dyn.inverse_dynamics(q[:1], qd[:1], qdd[:1]).shape == (1, 5)
    np.testing.assert_allclose(dyn.inverse_dynamics(q[3], qd[3], qdd[3]), batch[3], rtol=1e-14)
    np.testing.assert_allclose(plain.inverse_dynamics(q, qd, qdd), batch, rtol=1e-13, atol=1e-14)
    assert dyn.mass_matrix(q[0]).shape == (5, 5)
    assert dyn.gravity_torques(q[0]).shape == (5,)
    kinetic, potential = dyn.energy(q[0], qd[0])
    assert np.ndim(kinetic) == np.ndim(potential) == 0


def test_bad_input(robot, dyn):
    q, qd, qdd = random_states(robot, 3, seed=10)
    bad = qd.copy()
    bad[1, 2] = np.nan
    with pytest.raises(InvalidInputError, match=r"qd: row 1, theta3_dot = nan"):
        dyn.inverse_dynamics(q, bad, qdd)
    bad_q = q.copy()
    bad_q[2, 4] = np.inf
    with pytest.raises(InvalidInputError, match=r"row 2, beta = inf"):
        dyn.inverse_dynamics(bad_q, qd, qdd)
    with pytest.raises(InvalidInputError, match=r"got shape \(3, 4\)"):
        dyn.inverse_dynamics(q, qd[:, :4], qdd)
    with pytest.raises(InvalidInputError, match=r"2 row\(s\), but the joints have 3"):
        dyn.inverse_dynamics(q, qd[:2], qdd)
    outside = q.copy()
    outside[0, 0] = robot.design.limits.theta_max + 0.3
    with pytest.raises(UnreachablePoseError, match=r"row 0"):
        dyn.inverse_dynamics(outside, qd, qdd)
    swing = q.copy()
    swing[1, 3] = 2.0
    with pytest.raises(UnreachablePoseError, match=r"swing angle above alpha_max"):
        dyn.mass_matrix(swing)
    with pytest.raises(UnreachablePoseError, match=r"pose row 0 .* forearm cannot close the loop"):
        dyn.task_inverse_dynamics([0.0, 0.0, -2.0, 0.0, 0.0], np.zeros(5), np.zeros(5))
    with pytest.raises(InvalidInputError, match=r"variant = 'lumped'"):
        Dynamics(robot, variant="lumped")
    data = robot.design.to_dict()
    data["body"]["arm_mass"] = -0.6
    with pytest.raises(DesignError, match=r"arm_mass = -0.6: must be > 0"):
        Design.from_dict(data)


def test_cli_torques_and_mjcf(robot, dyn, tmp_path):
    import mujoco
    from typer.testing import CliRunner

    from hybrid5.studies.cli import app
    from hybrid5.studies.trajectory_file import column_names, read_trajectory

    # the former header (t, q1..q5, qd1..qd5, qdd1..qdd5) is still read
    TRAJECTORY_COLUMNS = ("t", *(f"{p}{j}" for p in ("q", "qd", "qdd") for j in range(1, 6)))
    q, qd, qdd = random_states(robot, 4, seed=13)
    rows = np.hstack([np.arange(4.0)[:, None] * 0.01, q, qd, qdd])
    src = tmp_path / "traj.csv"
    src.write_text(",".join(TRAJECTORY_COLUMNS) + "\n"
                   + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    out = tmp_path / "tau.csv"
    runner = CliRunner()
    res = runner.invoke(app, ["torques", "--in", str(src), "--out", str(out)])
    assert res.exit_code == 0, res.output
    back = read_trajectory(out, need=("q", "qd", "qdd", "tau"))
    assert "tau1_Nm" in out.read_text()
    assert column_names("tau")[4] == "tau5_Nm"
    assert np.array_equal(back.q, q)
    np.testing.assert_allclose(back.tau, dyn.inverse_dynamics(q, qd, qdd), rtol=1e-15)
    rows[2, 1] = 2.0  # theta1 beyond theta_max
    src.write_text(",".join(TRAJECTORY_COLUMNS) + "\n"
                   + "".join(",".join(repr(float(v)) for v in r) + "\n" for r in rows))
    res = runner.invoke(app, ["torques", "--in", str(src), "--out", str(tmp_path / "no.csv")])
    assert res.exit_code == 3
    assert not (tmp_path / "no.csv").exists()
    src.write_text("t,q1\n0,0\n")
    res = runner.invoke(app, ["torques", "--in", str(src), "--out", str(out)])
    assert res.exit_code == 2
    assert "missing column(s) ['theta2_rad'" in res.output
    xml = tmp_path / "robot.xml"
    res = runner.invoke(app, ["mjcf", "--design", "wu2017", "--out", str(xml)])
    assert res.exit_code == 0, res.output
    assert mujoco.MjModel.from_xml_path(str(xml)).nu == 5
