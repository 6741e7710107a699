"""Closed-form kinematics: reference values, round trips, Jacobians, CasADi agreement, bad input."""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from hybrid5.kinematics import (
    Design,
    InvalidInputError,
    Reason,
    Robot,
    UnreachablePoseError,
    delta,
    wrist,
)

WU = Design.load("wu2017")
LIM = WU.limits
ROBOT = Robot(WU)


def symmetric_height(theta: float, geo=WU.geometry) -> float:
    """Independent closed form: with theta1 = theta2 = theta3 the platform is on the axis at
    z0 = -L1 sin(theta) - sqrt(L2^2 - (R - r + L1 cos(theta))^2)."""
    radial = geo.R - geo.r + geo.L1 * math.cos(theta)
    return -geo.L1 * math.sin(theta) - math.sqrt(geo.L2**2 - radial**2)


# --- reference values ---------------------------------------------------------------------------


def test_reference_ik_at_platform_0_0_minus_0p7():
    theta = ROBOT.ik_platform([0.0, 0.0, -0.7])
    np.testing.assert_allclose(np.degrees(theta), 18.8268, atol=5e-5)
    assert symmetric_height(theta[0]) == pytest.approx(-0.7, abs=1e-14)


@pytest.mark.parametrize(("theta_deg", "z0"), [(0.0, -0.5744563), (30.0, -0.7794122)])
def test_reference_fk_heights(theta_deg, z0):
    p = ROBOT.fk_platform(np.radians([theta_deg] * 3))
    np.testing.assert_allclose(p[:2], 0.0, atol=1e-15)
    assert p[2] == pytest.approx(z0, abs=5e-8)
    assert p[2] == pytest.approx(symmetric_height(math.radians(theta_deg)), abs=1e-15)


def test_reference_singular_values_at_home():
    sv = ROBOT.singular_values(np.zeros(5))
    np.testing.assert_allclose(sv, [0.41041, 0.41041, 0.20207], atol=5e-6)
    # two singular values coincide here: the closed form's arccos costs ~sqrt(eps) (see
    # delta.symmetric_eigenvalues), so LAPACK agrees to ~1e-9, not to eps
    np.testing.assert_allclose(sv, np.linalg.svd(ROBOT.platform_jacobian(np.zeros(5)))[1], rtol=1e-8)
    assert ROBOT.inverse_condition(np.zeros(5)) == pytest.approx(sv[2] / sv[0], rel=1e-14)


def test_symmetric_posture_analytic_jacobian():
    # On the axis, J_p = A^-1 B: the vertical singular value is dz0/dtheta of the symmetric law.
    theta, h = 0.4, 1e-6
    dz = (symmetric_height(theta + h) - symmetric_height(theta - h)) / (2 * h)
    jac = ROBOT.platform_jacobian([theta, theta, theta, 0.0, 0.0])
    assert jac.sum(axis=1)[2] == pytest.approx(dz, rel=1e-8)


# --- round trips --------------------------------------------------------------------------------

joint_vectors = st.tuples(
    st.floats(LIM.theta_min, LIM.theta_max), st.floats(LIM.theta_min, LIM.theta_max),
    st.floats(LIM.theta_min, LIM.theta_max), st.floats(LIM.alpha_min, LIM.alpha_max),
    st.floats(-math.pi, math.pi),
).map(np.array)


@given(joint_vectors)
def test_ik_of_fk_is_identity(q):
    pose = ROBOT.fk(q)
    assume(not np.isnan(pose[0]))
    np.testing.assert_allclose(ROBOT.ik(pose), q, rtol=0, atol=1e-12)
    np.testing.assert_allclose(ROBOT.fk(ROBOT.ik(pose)), pose, rtol=0, atol=1e-12)


# A design on which the elbow-in branch is reachable: the wu2017 drive range never reaches it.
WIDE = Design.from_dict({**WU.to_dict(), "geometry": {**WU.to_dict()["geometry"], "R": 0.45},
                         "limits": {**WU.to_dict()["limits"], "theta_max": 3.0}})
WIDE_ROBOT = Robot(WIDE)


def test_other_branch_round_trip():
    rng = np.random.default_rng(11)
    n = 20_000
    poses = np.column_stack([rng.uniform(-0.4, 0.4, (n, 2)), rng.uniform(-1.2, -0.3, n),
                             rng.uniform(-1.0, 1.0, n), rng.uniform(-3.0, 3.0, n)])
    joints = WIDE_ROBOT.ik(poses, branch="elbow_in")
    ok = ~np.isnan(joints[:, 0])
    assert ok.sum() > 200
    np.testing.assert_allclose(WIDE_ROBOT.fk(joints[ok], branch="elbow_in"), poses[ok], atol=1e-12)
    # the same joints read with the default branch are flagged, not silently mapped elsewhere
    verdict = WIDE_ROBOT.joint_reachability(joints[ok])
    assert (verdict.reason == Reason.BRANCH).all()
    assert np.isnan(WIDE_ROBOT.fk(joints[ok])).all()


def test_round_trips_on_a_large_batch(reachable_joints):
    poses = ROBOT.fk(reachable_joints)
    assert not np.isnan(poses).any()
    joints = ROBOT.ik(poses)
    assert np.abs(joints - reachable_joints).max() <= 1e-12
    assert np.abs(ROBOT.fk(joints) - poses).max() <= 1e-12


def test_fk_image_covers_the_workspace_and_ik_agrees_on_a_pose_grid():
    # poses on a box grid: wherever IK succeeds, FK returns the pose
    x = np.linspace(-0.6, 0.6, 25)
    z = np.linspace(-1.3, -0.5, 17)
    a = np.radians([-90.0, 0.0, 45.0])
    g = np.stack(np.meshgrid(x, x, z, a, [0.3], indexing="ij"), -1).reshape(-1, 5)
    joints = ROBOT.ik(g)
    ok = ~np.isnan(joints[:, 0])
    assert 0.1 < ok.mean() < 0.9
    assert np.abs(ROBOT.fk(joints[ok]) - g[ok]).max() <= 1e-12


def test_elbow_out_is_the_larger_cosine_branch(reachable_joints):
    platforms = ROBOT.points(reachable_joints)["O3"]
    out = ROBOT.ik_platform(platforms)
    inner = ROBOT.ik_platform(platforms, branch="elbow_in")
    assert not np.isnan(inner).any()
    assert (np.cos(out) > np.cos(inner)).all()
    # both close every loop
    for thetas in (out, inner):
        np.testing.assert_allclose(ROBOT.fk_platform(thetas), platforms, atol=1e-12) if thetas is out \
            else np.testing.assert_allclose(_loop_lengths(thetas, platforms), WU.geometry.L2, atol=1e-14)


def _loop_lengths(thetas, platforms):
    geo = WU.geometry
    out = []
    for i in range(3):
        b = np.column_stack(delta.elbow(thetas[:, i], i, geo.R, geo.L1))
        c, s = delta.ARM_DIRECTIONS[i]
        joint = platforms + geo.r * np.array([c, s, 0.0])
        out.append(np.linalg.norm(b - joint, axis=1))
    return np.column_stack(out)


def test_fk_stays_exact_when_the_sphere_centres_are_level():
    # theta1 = theta2 = theta3: the three centres are level, the case the textbook elimination
    # divides by zero on; two level centres too.
    for theta in np.radians([-40.0, 0.0, 10.0, 55.0, 89.0]):
        p = ROBOT.fk_platform([theta] * 3)
        assert p[2] == pytest.approx(symmetric_height(theta), abs=1e-15)
        assert np.hypot(p[0], p[1]) <= 1e-15
    q = np.array([0.2, 0.2, 0.5, 0.0, 0.0])
    np.testing.assert_allclose(ROBOT.ik(ROBOT.fk(q)), q, atol=1e-14)


def test_loop_closure_holds_on_both_branches(reachable_joints):
    pts = ROBOT.points(reachable_joints[:500])
    lengths = np.linalg.norm(pts["B"] - pts["C"], axis=-1)
    np.testing.assert_allclose(lengths, WU.geometry.L2, rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.linalg.norm(pts["A"] - pts["B"], axis=-1), WU.geometry.L1, atol=1e-14)
    # the tool tip is L4 + L5 along the tool axis (third column of R_tool) from G
    tip = pts["G"] + WU.geometry.tool_length * pts["R_tool"][:, :, 2]
    np.testing.assert_allclose(tip, pts["P"], atol=1e-15)
    rot = pts["R_tool"]
    np.testing.assert_allclose(rot @ rot.transpose(0, 2, 1), np.broadcast_to(np.eye(3), rot.shape),
                               atol=1e-14)
    np.testing.assert_allclose(np.linalg.det(rot), 1.0, atol=1e-14)


def test_tool_rotation_at_zero_is_diag_1_m1_m1():
    rot = np.array(wrist.tool_rotation(0.0, 0.0), dtype=float)
    np.testing.assert_array_equal(rot, np.diag([1.0, -1.0, -1.0]))


# --- Jacobians: finite differences and CasADi AD -----------------------------------------------


def central_difference(f, q, h=1e-6):
    cols = []
    for j in range(q.shape[-1]):
        dq = np.zeros_like(q)
        dq[..., j] = h
        cols.append((f(q + dq) - f(q - dq)) / (2 * h))
    return np.stack(cols, axis=-1)


def test_tool_jacobian_matches_finite_differences(reachable_joints):
    q = reachable_joints[:300]
    # keep away from the edges, where the central difference would leave the workspace
    q = q[ROBOT.singularity_measures(q)[0] > 0.05]
    fd = central_difference(lambda x: ROBOT.fk(x, branch="elbow_out"), q)
    jac = ROBOT.tool_jacobian(q)
    ok = ~np.isnan(fd).any(axis=(1, 2))
    assert ok.sum() > 100
    scale = np.abs(jac[ok]).max()
    # central differences: truncation h^2 f''' plus rounding eps/h, both ~1e-10 here
    np.testing.assert_allclose(fd[ok], jac[ok], rtol=0, atol=1e-8 * scale)


def test_platform_jacobian_matches_casadi_ad(reachable_joints):
    q_sym = ca.SX.sym("q", 5)
    fk = ROBOT.symbolic.fk
    ad = ca.Function("fk_jacobian", [q_sym], [ca.jacobian(fk(q_sym), q_sym)])
    q = reachable_joints[:200]
    for row in q[:50]:
        np.testing.assert_allclose(np.array(ad(row)), ROBOT.tool_jacobian(row), rtol=0, atol=1e-13)
    batched = np.array(ROBOT.symbolic.platform_jacobian(q.T)).reshape(3, len(q), 3)
    np.testing.assert_allclose(batched.transpose(1, 0, 2), ROBOT.platform_jacobian(q), atol=1e-14)


def test_ik_derivative_is_the_inverse_tool_jacobian(reachable_joints):
    x_sym = ca.SX.sym("X", 5)
    ik_jac = ca.Function("ik_jacobian", [x_sym], [ca.jacobian(ROBOT.symbolic.ik(x_sym), x_sym)])
    for q in reachable_joints[:30]:
        inv = np.linalg.inv(ROBOT.tool_jacobian(q))
        np.testing.assert_allclose(np.array(ik_jac(ROBOT.fk(q))), inv, rtol=1e-9, atol=1e-9)


def test_casadi_and_numpy_agree(reachable_joints):
    q = reachable_joints[:1000]
    poses = ROBOT.fk(q)
    sym = ROBOT.symbolic
    np.testing.assert_allclose(np.array(sym.fk(q.T)).T, poses, rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.array(sym.ik(poses.T)).T, ROBOT.ik(poses), rtol=0, atol=1e-14)
    np.testing.assert_allclose(np.array(sym.inverse_condition(q.T)).ravel(),
                               ROBOT.inverse_condition(q), rtol=1e-12)
    margins = np.array(sym.margins(poses.T)).T
    assert (margins >= 0).all()


def test_symbolic_margins_agree_with_reasons():
    rng = np.random.default_rng(3)
    poses = np.column_stack([rng.uniform(-0.7, 0.7, (3000, 2)), rng.uniform(-1.4, -0.4, 3000),
                             rng.uniform(-2.0, 2.0, 3000), rng.uniform(-3, 3, 3000)])
    verdict = ROBOT.reachability(poses)
    margins = np.array(ROBOT.symbolic.margins(poses.T)).T
    assert 0.05 < verdict.reachable.mean() < 0.95
    np.testing.assert_array_equal(verdict.reachable, (margins >= 0).all(axis=1))


# --- conditioning and singularities -------------------------------------------------------------


def test_closed_form_singular_values_match_lapack(reachable_joints):
    q = reachable_joints[:5000]
    ours = ROBOT.singular_values(q)
    ref = np.linalg.svd(ROBOT.platform_jacobian(q), compute_uv=False)
    # arccos near a repeated eigenvalue costs ~sqrt(eps) relative: see symmetric_eigenvalues
    np.testing.assert_allclose(ours, ref, rtol=1e-7)
    near_repeated = np.array([[0.3, 0.3, 0.3 + d, 0.0, 0.0] for d in (0.0, 1e-9, 1e-6, 1e-3)])
    np.testing.assert_allclose(ROBOT.singular_values(near_repeated),
                               np.linalg.svd(ROBOT.platform_jacobian(near_repeated), compute_uv=False),
                               rtol=1e-7)


def test_inverse_singularity_measure_vanishes_at_the_reach_boundary():
    # walk down the axis to where the arms are stretched (|K/rho| -> 1): the serial measure -> 0
    top = symmetric_height(math.radians(89.999))  # arms near vertical, forearms below
    deepest = -math.sqrt((WU.geometry.L1 + WU.geometry.L2) ** 2 - WU.geometry.delta_offset**2)
    z = np.linspace(top, deepest + 1e-9, 50)
    thetas = ROBOT.ik_platform(np.column_stack([0 * z, 0 * z, z]))
    q = np.column_stack([thetas, 0 * z, 0 * z])
    serial, _ = ROBOT.singularity_measures(q)
    assert serial[-1] < 1e-3
    assert np.all(np.diff(serial[len(z) // 2:]) < 0)


def test_direct_singularity_measure_in_closed_form():
    # Symmetric posture: w_i = (-rho u_i, -h) with rho = R - r + L1 cos(theta) and h the platform's
    # depth below the virtual elbows, so |det A| / L2^3 = (3 sqrt(3) / 2) h rho^2 / L2^3, which
    # vanishes when the spheres touch (h -> 0, platform in the centres' plane: forearms coplanar).
    short = Robot(WU.with_geometry(L2=0.39))  # rho reaches L2 at theta = acos(0.34 / 0.35)
    geo = short.design.geometry
    theta_touch = math.acos((geo.L2 - geo.delta_offset) / geo.L1)
    thetas = np.linspace(theta_touch + 1e-6, 1.2, 200)
    q = np.column_stack([thetas, thetas, thetas, 0 * thetas, 0 * thetas])
    _, parallel = short.singularity_measures(q)
    rho = geo.delta_offset + geo.L1 * np.cos(thetas)
    h = np.sqrt(geo.L2**2 - rho**2)
    np.testing.assert_allclose(parallel, 1.5 * math.sqrt(3) * h * rho**2 / geo.L2**3, rtol=1e-12)
    assert parallel[0] < 1e-2 * parallel.max()
    assert short.inverse_condition(q)[0] < 1e-2


def test_inverse_condition_is_scale_free_and_bounded(reachable_joints):
    k = ROBOT.inverse_condition(reachable_joints)
    assert ((k > 0) & (k <= 1 + 1e-15)).all()
    bigger = Robot(WU.with_geometry(R=0.2, r=0.1, L1=0.7, L2=1.4))
    np.testing.assert_allclose(bigger.inverse_condition(reachable_joints), k, rtol=1e-12)


# --- reachability and reasons -------------------------------------------------------------------


def test_seed_experiment_points():
    p1 = np.array([0.0, 0.0, -0.5, 0.0, 0.0])
    p2 = np.array([0.05, 0.2, -0.8, math.pi / 2, math.pi / 4])
    verdict = ROBOT.reachability(np.array([p1, p2]))
    assert verdict.reachable.tolist() == [False, True]
    assert verdict.reason[0] == Reason.ASSEMBLY
    with pytest.raises(UnreachablePoseError, match=r"arm 1: forearm cannot close the loop") as err:
        ROBOT.ik(p1, strict=True)
    assert err.value.arm == 1
    assert err.value.reason is Reason.ASSEMBLY
    assert err.value.excess > 0


@pytest.mark.parametrize(
    ("pose", "reason", "arm"),
    [
        ((0.0, 0.0, -0.9, math.radians(101.0), 0.0), Reason.SWING_MAX, 0),
        ((0.0, 0.0, -0.9, math.radians(-101.0), 0.0), Reason.SWING_MIN, 0),
        ((0.0, 0.6, -0.9, 0.0, 0.0), Reason.CONE, 1),
        ((0.0, 0.0, -1.35, 0.0, 0.0), Reason.ASSEMBLY, 1),
    ],
)
def test_reason_codes(pose, reason, arm):
    verdict = ROBOT.reachability(pose)
    assert not verdict.reachable[0]
    assert Reason(int(verdict.reason[0])) is reason
    assert verdict.arm[0] == arm
    assert verdict.excess[0] > 0
    assert reason.text in verdict.describe(0)


def test_cone_excess_is_in_radians():
    pose = (0.0, 0.6, -0.9, 0.0, 0.0)
    verdict = ROBOT.reachability(pose)
    p = wrist.platform_from_tip(pose[:3], 0.0, WU.geometry.L3, WU.geometry.tool_length)
    lean = math.asin(abs(p[1]) / WU.geometry.L2)
    assert verdict.excess[0] == pytest.approx(lean - LIM.cone, rel=1e-12)


def test_drive_limit_reasons_in_fk():
    q = np.array([[LIM.theta_max + 0.01, 0.3, 0.3, 0, 0], [0.3, LIM.theta_min - 0.02, 0.3, 0, 0]])
    verdict = ROBOT.joint_reachability(q)
    assert verdict.reason.tolist() == [Reason.DRIVE_MAX, Reason.DRIVE_MIN]
    assert verdict.arm.tolist() == [1, 2]
    np.testing.assert_allclose(verdict.excess, [0.01, 0.02], rtol=1e-9)
    assert np.isnan(ROBOT.fk(q)).all()


def test_joints_exactly_on_the_limits_round_trip():
    q = np.array([[LIM.theta_max, LIM.theta_max, LIM.theta_max, LIM.alpha_max, 0.0],
                  [0.0, 0.0, 0.0, LIM.alpha_min, 0.0]])
    assert ROBOT.joint_reachability(q).reachable.all()
    np.testing.assert_allclose(ROBOT.ik(ROBOT.fk(q)), q, atol=1e-12)


# --- shapes and bad input -----------------------------------------------------------------------


def test_shapes_follow_the_input():
    q = np.zeros(5)
    assert ROBOT.fk(q).shape == (5,)
    assert ROBOT.fk(q[None]).shape == (1, 5)
    assert ROBOT.fk(np.zeros((0, 5))).shape == (0, 5)
    assert ROBOT.tool_jacobian(q).shape == (5, 5)
    assert ROBOT.tool_jacobian(np.zeros((3, 5))).shape == (3, 5, 5)
    assert ROBOT.platform_jacobian(q).shape == (3, 3)
    assert ROBOT.inverse_condition(q).shape == ()
    assert ROBOT.inverse_condition(np.zeros((4, 5))).shape == (4,)
    assert ROBOT.passive_angles(np.zeros((4, 5))).shape == (4, 3, 2)
    assert ROBOT.points(q)["B"].shape == (3, 3)


def test_batch_unreachable_rows_are_nan_and_the_rest_exact():
    poses = np.array([[0.0, 0.0, -0.9, 0.0, 0.0], [0.0, 0.0, -0.5, 0.0, 0.0], [0.1, 0.0, -0.9, 0.2, 0.1]])
    joints = ROBOT.ik(poses)
    assert np.isnan(joints[1]).all()
    assert not np.isnan(joints[[0, 2]]).any()
    np.testing.assert_allclose(ROBOT.fk(joints[[0, 2]]), poses[[0, 2]], atol=1e-13)


@pytest.mark.parametrize(
    ("value", "message"),
    [
        (np.zeros(4), r"expected shape \(5,\) or \(N, 5\).*got shape \(4,\)"),
        (np.zeros((2, 6)), r"got shape \(2, 6\)"),
        (np.zeros((2, 2, 5)), r"got shape \(2, 2, 5\)"),
        ([0.0, 0.0, float("nan"), 0.0, 0.0], r"row 0, z = nan: every value must be finite"),
        ([[0.0] * 5, [0.0, float("inf"), 0, 0, 0]], r"row 1, y = inf"),
        ("pose", r"cannot convert"),
    ],
)
def test_bad_poses_raise_named_errors(value, message):
    with pytest.raises(InvalidInputError, match=message):
        ROBOT.ik(value)


def test_bad_branch_and_design():
    with pytest.raises(InvalidInputError, match=r"branch = 'up'"):
        ROBOT.ik(np.zeros(5), branch="up")
    with pytest.raises(InvalidInputError, match="expected a Design"):
        Robot("wu2017")
    with pytest.raises(InvalidInputError, match=r"row 0, theta2 = nan"):
        ROBOT.fk([0.0, float("nan"), 0.0, 0.0, 0.0])


@given(hnp.arrays(np.float64, st.tuples(st.integers(0, 4), st.integers(3, 6)),
                  elements=st.floats(allow_nan=True, allow_infinity=True, width=64)))
def test_fuzzed_input_never_crashes_or_lies(values):
    valid = values.shape[1] == 5 and bool(np.isfinite(values).all())
    for name in ("ik", "fk", "reachability"):
        call = getattr(ROBOT, name)
        if not valid:
            with pytest.raises(InvalidInputError, match=r"expected shape|must be finite"):
                call(values)
            continue
        out = call(values)
        if name == "reachability":
            assert out.reachable.shape == (values.shape[0],)
            continue
        ok = ~np.isnan(out).any(axis=1)
        # every row returned as reachable is exact: check it through the other direction
        back = ROBOT.fk(out[ok]) if name == "ik" else ROBOT.ik(out[ok])
        np.testing.assert_allclose(back, values[ok], atol=1e-9 * max(1.0, np.abs(values[ok]).max(initial=1)))


# --- the fast IK path (ideal designs: joints and the verdict alone, in blocks) -------------------


@pytest.mark.parametrize("branch", ["elbow_out", "elbow_in"])
def test_fast_ik_is_bit_identical_to_the_formulas_and_the_full_verdict(reachable_joints, branch):
    """Robot.ik on an ideal design skips the reasons and excesses: its joints must equal the
    closed form of :func:`delta.arm_angles` bit for bit and its NaN rows the rows that
    :meth:`Robot.reachability` rejects, across several blocks, with ~20 % unreachable rows and
    swing angles on either side of the tolerance at the limits."""
    rng = np.random.default_rng(3)
    poses = ROBOT.fk(reachable_joints)
    poses = np.vstack([poses, poses + rng.normal(0.0, 0.05, poses.shape)])
    poses[:4, 3] = LIM.alpha_max + np.array([0.0, 0.5e-12, 2e-12, -2e-12])
    g = WU.geometry
    p = wrist.platform_from_tip(tuple(poses.T[:3]), poses[:, 3], g.L3, g.tool_length)
    with np.errstate(invalid="ignore"):  # |K/rho| > 1 on the unreachable rows
        thetas = delta.arm_angles(p, g.delta_offset, g.L1, g.L2, elbow_out=branch == "elbow_out")
    want = np.column_stack([*(t for t, _ in thetas), poses[:, 3:]])
    verdict = ROBOT.reachability(poses, branch=branch)
    want[~verdict.reachable] = np.nan
    assert 0.05 < np.mean(~verdict.reachable) < 0.9 or branch == "elbow_in"  # all NaN there
    with np.errstate(invalid="ignore"):  # the angles themselves, on every row
        raw, _ = delta.arm_angles_met(p, g.delta_offset, g.L1, g.L2, LIM, 1e-12,
                                      elbow_out=branch == "elbow_out")
    assert np.array_equal(raw, np.array([t for t, _ in thetas]), equal_nan=True)
    assert not verdict.reachable[2]  # beyond the swing tolerance
    assert np.array_equal(ROBOT.ik(poses, branch=branch), want, equal_nan=True)
    assert np.array_equal(ROBOT.ik(poses[7], branch=branch), want[7], equal_nan=True)


def test_fast_ik_strict_still_names_the_reason():
    poses = np.array([[0.0, 0.0, -0.9, 0.0, 0.0], [0.0, 0.0, -0.5, 0.0, 0.0]])
    with pytest.raises(UnreachablePoseError, match="row 1") as err:
        ROBOT.ik(poses, strict=True)
    assert err.value.reason == ROBOT.reachability(poses).reason[1]
    assert not np.isnan(ROBOT.ik(poses[:1], strict=True)).any()
