"""Modified D-H chains and the seed's Table 1 leg chain against the closed-form kinematics.

Also checks, with numbers from the toolkit, the seed's kinematics equations that
``docs/seed-notes.md`` discusses: which hold as printed, which hold after a stated correction.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st

from hybrid5.kinematics import Design, InvalidInputError, Reason, Robot, dh
from hybrid5.kinematics.delta import ARM_AZIMUTHS

DESIGN = Design.load("wu2017")
ROBOT = Robot(DESIGN)
GEO = DESIGN.geometry
LIM = DESIGN.limits
TOOL = GEO.L4 + GEO.L5
TOL = 1e-12  # m, and dimensionless for rotation entries


def random_joints(n: int, seed: int) -> np.ndarray:
    """Joint vectors drawn uniformly in the design's ranges (roll in [-pi, pi])."""
    rng = np.random.default_rng(seed)
    return np.column_stack([
        rng.uniform(LIM.theta_min, LIM.theta_max, (n, 3)),
        rng.uniform(LIM.alpha_min, LIM.alpha_max, n),
        rng.uniform(-math.pi, math.pi, n),
    ])


def reachable_joints(n: int, seed: int) -> np.ndarray:
    q = random_joints(n, seed)
    return q[ROBOT.joint_reachability(q).reachable]


def rot_x(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[1.0, 0, 0], [0, c, -s], [0, s, c]])


def rot_y(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, 0, s], [0, 1.0, 0], [-s, 0, c]])


def rot_z(t):
    c, s = np.cos(t), np.sin(t)
    return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])


def homogeneous(rot=None, trans=(0.0, 0.0, 0.0)):
    out = np.eye(4)
    out[:3, :3] = np.eye(3) if rot is None else rot
    out[:3, 3] = trans
    return out


def leg_frame(points, arm):
    """World points (..., 3) in the seed's leg frame of ``arm`` (x = u_i, y = -h_i, z down)."""
    base = dh.leg_base(arm)
    return points @ base[:3, :3]  # base translation is zero


# --- the generic chain -------------------------------------------------------------------------


def test_link_transform_is_rotx_transx_rotz_transz():
    rng = np.random.default_rng(1)
    a, alpha, d, theta = rng.uniform(-2, 2, (4, 50))
    got = dh.link_transform(a, alpha, d, theta)
    assert got.shape == (50, 4, 4)
    for k in range(50):
        expected = (homogeneous(rot_x(alpha[k])) @ homogeneous(trans=(a[k], 0, 0))
                    @ homogeneous(rot_z(theta[k])) @ homogeneous(trans=(0, 0, d[k])))
        np.testing.assert_allclose(got[k], expected, rtol=0, atol=1e-15)


def test_seed_eq1_printed_element_32_is_not_a_rotation():
    """Eq. (1) prints c(theta)c(alpha) at (3, 2): with Table 1's twist of 90° the third row,
    (s theta, 0, 0), is then not a unit vector and the matrix is not a rotation."""
    alpha, theta = math.pi / 2, 0.4
    good = dh.link_transform(0.0, alpha, 0.0, theta)[:3, :3]
    printed = good.copy()
    printed[2, 1] = math.cos(theta) * math.cos(alpha)
    np.testing.assert_allclose(good @ good.T, np.eye(3), atol=1e-15)
    assert abs(np.linalg.norm(printed[2]) - 1.0) > 0.5


def test_link_transform_casadi_matches_numpy():
    sym = ca.SX.sym("v", 4)
    f = ca.Function("T", [sym], [dh.link_transform(sym[0], sym[1], sym[2], sym[3])])
    rng = np.random.default_rng(2)
    for v in rng.uniform(-2, 2, (10, 4)):
        np.testing.assert_allclose(np.array(f(v)), dh.link_transform(*v), atol=1e-15)


def test_chain_symbolic_matches_numpy():
    chain = dh.seed_leg_chain(DESIGN, 2)
    q = ca.SX.sym("q", len(chain.joints))
    f = ca.Function("chain", [q], chain.symbolic_transforms(q))
    values = np.random.default_rng(3).uniform(-2, 2, (5, 7))
    numeric = chain.transforms(values)
    for n, v in enumerate(values):
        for k, frame in enumerate(f(v)):
            np.testing.assert_allclose(np.array(frame), numeric[n, k], atol=1e-14)


def test_chain_shapes_and_base():
    chain = dh.DHChain([dh.DHRow(1.0, 0.0, 0.0, joint="t"), dh.DHRow(0.5, 0.0, 0.0)],
                       base=homogeneous(rot_z(0.3), (0.0, 0.0, 2.0)))
    assert chain.joints == ("t",)
    assert chain.transforms([0.2]).shape == (2, 4, 4)
    out = chain.transforms(np.array([[0.2], [0.0]]))
    assert out.shape == (2, 2, 4, 4)
    # planar: a0 = 1 along the base's x (turned by 0.3), then a1 = 0.5 along x1 (turned by 0.3 + t)
    for row, t in enumerate((0.2, 0.0)):
        tip = (math.cos(0.3) + 0.5 * math.cos(0.3 + t), math.sin(0.3) + 0.5 * math.sin(0.3 + t), 2.0)
        np.testing.assert_allclose(out[row, 1, :3, 3], tip, atol=1e-15)


@pytest.mark.parametrize(("make", "match"), [
    (lambda: dh.DHRow(float("nan"), 0.0, 0.0), r"DHRow\.a = nan"),
    (lambda: dh.DHRow(0.0, "x", 0.0), r"DHRow\.alpha = 'x'"),
    (lambda: dh.DHRow(0.0, 0.0, 0.0, joint=""), r"DHRow\.joint = ''"),
    (lambda: dh.DHChain([]), "non-empty sequence of DHRow"),
    (lambda: dh.DHChain([dh.DHRow(0, 0, 0, joint="t"), dh.DHRow(0, 0, 0, joint="t")]),
     "must be unique"),
    (lambda: dh.DHChain([dh.DHRow(0, 0, 0)], base=np.eye(3)), r"shape \(3, 3\)"),
    (lambda: dh.DHChain([dh.DHRow(0, 0, 0)], base=np.diag([1.0, 1.0, -1.0, 1.0])),
     "det R = -1"),
    (lambda: dh.seed_leg_chain(DESIGN, 4), "arm = 4: expected 1, 2 or 3"),
    (lambda: dh.seed_leg_chain(DESIGN, 2).transforms(np.zeros(6)), r"shape \(7,\)"),
    (lambda: dh.seed_leg_chain(DESIGN).transforms([0, 0, np.inf, 0, 0, 0, 0]),
     "theta4 = inf"),
    (lambda: dh.seed_leg_joints(ROBOT, np.zeros(5), 0), "arm = 0"),
])
def test_bad_input_is_named(make, match):
    with pytest.raises(InvalidInputError, match=match):
        make()


# --- the seed's leg chain against the closed form ----------------------------------------------


def check_leg_against_closed_form(q, arm, *, literal=False):
    """Frame origins and orientations of one leg chain minus the closed form's, as a dict."""
    chain = dh.seed_leg_chain(DESIGN, arm, literal=literal)
    frames = chain.transforms(dh.seed_leg_joints(ROBOT, q, arm))
    pts = ROBOT.points(q)
    i = arm - 1
    origin = frames[:, :, :3, 3]
    platform_from_c = origin[:, 5] + GEO.r * frames[:, 5, :3, 0]  # O3 = C + r x6
    platform_from_g = origin[:, 6] - GEO.L3 * frames[:, 6, :3, 2]  # O3 = G - L3 z7
    hub = pts["G"] + GEO.L4 * np.column_stack([-np.sin(q[:, 3]), 0 * q[:, 3], -np.cos(q[:, 3])])
    return {
        "A": origin[:, 0] - pts["A"][:, i],
        "B": origin[:, 2] - pts["B"][:, i],
        "C": origin[:, 4] - pts["C"][:, i],
        "O3 (C + r x6)": platform_from_c - pts["O3"],
        "O3 (G - L3 z7)": platform_from_g - pts["O3"],
        "G": origin[:, 6] - pts["G"],
        "H": origin[:, 8] - hub,
        "P": origin[:, 9] - pts["P"],
        "platform orientation": frames[:, 6, :3, :3] - rot_x(math.pi),
        "tool orientation": frames[:, 9, :3, :3] - pts["R_tool"],
    }


def assert_small(diffs, tol=TOL):
    worst = {k: float(np.abs(v).max()) for k, v in diffs.items()}
    assert all(v <= tol for v in worst.values()), worst


@settings(max_examples=150, derandomize=True, deadline=None)
@given(
    st.floats(LIM.theta_min, LIM.theta_max), st.floats(LIM.theta_min, LIM.theta_max),
    st.floats(LIM.theta_min, LIM.theta_max), st.floats(LIM.alpha_min, LIM.alpha_max),
    st.floats(-math.pi, math.pi),
)
def test_corrected_table_reproduces_closed_form(t1, t2, t3, alpha, beta):
    q = np.array([[t1, t2, t3, alpha, beta]])
    assume(ROBOT.joint_reachability(q).reachable[0])
    for arm in (1, 2, 3):
        assert_small(check_leg_against_closed_form(q, arm))


def test_corrected_table_reproduces_closed_form_batch():
    q = reachable_joints(3000, seed=4)
    assert q.shape[0] > 1000
    for arm in (1, 2, 3):
        assert_small(check_leg_against_closed_form(q, arm))


def test_literal_table_is_right_for_arm_1_only():
    """theta7 = pi turns the wrist of arms 2, 3 by phi_i: the tip moves by sqrt(3)(L4+L5)|sin a|."""
    q = reachable_joints(2000, seed=5)
    seed = dh.seed_leg_joints(ROBOT, q, 1)
    np.testing.assert_array_equal(dh.seed_leg_chain(DESIGN, 1, literal=True).transforms(seed),
                                  dh.seed_leg_chain(DESIGN, 1).transforms(seed))
    for arm in (2, 3):
        diffs = check_leg_against_closed_form(q, arm, literal=True)
        assert_small({k: diffs[k] for k in ("A", "B", "C", "O3 (C + r x6)", "G")})
        tip_error = np.linalg.norm(diffs["P"], axis=1)
        predicted = 2.0 * math.sin(ARM_AZIMUTHS[arm - 1] / 2) * TOOL * np.abs(np.sin(q[:, 3]))
        np.testing.assert_allclose(tip_error, predicted, rtol=0, atol=TOL)
        assert tip_error.max() > 0.1


def test_leg_base_axes():
    """Leg frame: x = u_i, y = -h_i, z down; the drive hinge z2 = h_i; theta2 > 0 lowers B."""
    for arm in (1, 2, 3):
        phi = ARM_AZIMUTHS[arm - 1]
        u = np.array([math.cos(phi), math.sin(phi), 0.0])
        h = np.array([-math.sin(phi), math.cos(phi), 0.0])
        base = dh.leg_base(arm)
        np.testing.assert_allclose(base[:3, :3], np.column_stack([u, -h, [0, 0, -1.0]]),
                                   atol=1e-15)
        frames = dh.seed_leg_chain(DESIGN, arm).transforms(np.array([[0.0] * 7, [0.3] + [0.0] * 6]))
        np.testing.assert_allclose(frames[0, 1, :3, 2], h, atol=1e-15)
        assert frames[1, 2, 2, 3] == pytest.approx(-GEO.L1 * math.sin(0.3), abs=1e-15)


# --- the seed's printed equations, checked ------------------------------------------------------


def test_seed_eq11_as_printed():
    """Every entry of eq. (11) holds for arbitrary theta2..theta6 except q: its '+ r n_z' is '- r n_z'."""
    chain = dh.DHChain(dh.seed_leg_chain(DESIGN, 1).rows)  # in the leg frame itself
    values = np.random.default_rng(6).uniform(-3, 3, (200, 7))
    t7 = chain.transforms(values)[:, 6]
    t2, t3, t4, t5, t6 = values[:, :5].T
    s23, c23, s45, c45 = np.sin(t2 + t3), np.cos(t2 + t3), np.sin(t4 + t5), np.cos(t4 + t5)
    s6, c6 = np.sin(t6), np.cos(t6)
    n = (s23 * s6 - c23 * c45 * c6, -s45 * c6, -c23 * s6 - s23 * c45 * c6)
    o = (-c23 * s45, c45, -s23 * s45)
    a = (s23 * c6 + c23 * c45 * s6, s45 * s6, c45 * s23 * s6 - c23 * c6)
    m = GEO.R + GEO.L1 * np.cos(t2) + GEO.L3 * a[0] - GEO.r * n[0] + GEO.L2 * c23 * np.cos(t4)
    n_ = GEO.L2 * np.sin(t4) + GEO.r * s45 * c6 + GEO.L3 * s45 * s6
    q_printed = GEO.L1 * np.sin(t2) + GEO.L3 * a[2] + GEO.r * n[2] + GEO.L2 * s23 * np.cos(t4)
    q_fixed = q_printed - 2.0 * GEO.r * n[2]
    for col, vec in enumerate((n, o, a)):
        for row in range(3):
            np.testing.assert_allclose(vec[row], t7[:, row, col], atol=1e-14)
    np.testing.assert_allclose(m, t7[:, 0, 3], atol=1e-14)
    np.testing.assert_allclose(n_, t7[:, 1, 3], atol=1e-14)
    np.testing.assert_allclose(q_fixed, t7[:, 2, 3], atol=1e-14)
    assert np.abs(q_printed - t7[:, 2, 3]).max() > 0.05


def test_seed_eq13_corrected():
    """Platform fixed iff theta4 + theta5 = 0 and theta2 + theta3 + theta6 = pi (printed: theta4)."""
    q = reachable_joints(500, seed=7)
    for arm in (1, 2, 3):
        s = dh.seed_leg_joints(ROBOT, q, arm)
        np.testing.assert_allclose(s[:, 2] + s[:, 3], 0.0, atol=1e-15)
        np.testing.assert_allclose(s[:, 0] + s[:, 1] + s[:, 4], math.pi, atol=1e-14)
        assert np.median(np.abs(s[:, 0] + s[:, 1] + s[:, 2] - math.pi)) > 0.1  # printed: no identity


def test_seed_eq5_with_33_sign_fixed_is_the_tool_frame():
    """Eq. (5) in the leg-1 frame is frame 10's rotation once its (3, 3) entry reads +cos(theta_y)."""
    q = reachable_joints(500, seed=8)
    frames = dh.DHChain(dh.seed_leg_chain(DESIGN, 1).rows).transforms(dh.seed_leg_joints(ROBOT, q, 1))
    ty, th = q[:, 3], q[:, 4]
    cy, sy, c, s = np.cos(ty), np.sin(ty), np.cos(th), np.sin(th)
    printed = np.stack([np.stack([cy * c, -cy * s, -sy], -1),
                        np.stack([s, c, 0 * s], -1),
                        np.stack([sy * c, -sy * s, -cy], -1)], -2)
    fixed = printed.copy()
    fixed[:, 2, 2] = cy
    np.testing.assert_allclose(fixed, frames[:, 9, :3, :3], atol=TOL)
    gram = np.einsum("nki,nkj->nij", printed, printed)
    assert np.abs(gram - np.eye(3)).max() > 0.5  # as printed: columns 1 and 3 not orthogonal


def test_seed_eq10_reads_theta8_from_the_horizontal():
    """In the leg-1 frame P = G + (L4+L5)(-sin a, 0, cos a): eq. (10) holds with theta8 = pi/2 - a."""
    q = reachable_joints(500, seed=9)
    pts = ROBOT.points(q)
    p, g = leg_frame(pts["P"], 1), leg_frame(pts["G"], 1)
    for theta8, holds in ((math.pi / 2 - q[:, 3], True), (q[:, 3], False)):
        eq10 = np.column_stack([g[:, 0] - TOOL * np.cos(theta8), g[:, 1],
                                g[:, 2] + TOOL * np.sin(theta8)])
        assert bool(np.abs(eq10 - p).max() <= TOL) is holds


def seed_eq15_inputs(q):
    """Leg-1 quantities of eqs. (14)-(15) with theta8 = pi/2 - alpha (see the eq. (10) test)."""
    pose = ROBOT.fk(q)
    tip = leg_frame(pose[:, :3], 1)
    theta8 = math.pi / 2 - q[:, 3]
    t1 = tip[:, 0] + TOOL * np.cos(theta8) - GEO.R + GEO.r  # printed: + R - r
    t2 = tip[:, 2] - TOOL * np.sin(theta8) - GEO.L3
    return tip, theta8, t1, t2


def test_seed_eq14_holds():
    q = reachable_joints(1000, seed=10)
    tip, theta8, _, _ = seed_eq15_inputs(q)
    t2, _, t4, _, t6, _, _ = dh.seed_leg_joints(ROBOT, q, 1).T
    lhs = np.column_stack([
        GEO.R + GEO.L1 * np.cos(t2) - GEO.r - GEO.L2 * np.cos(t6) * np.cos(t4),
        GEO.L2 * np.sin(t4),
        GEO.L3 + GEO.L1 * np.sin(t2) + GEO.L2 * np.sin(t6) * np.cos(t4)])
    rhs = np.column_stack([tip[:, 0] + TOOL * np.cos(theta8), tip[:, 1],
                           tip[:, 2] - TOOL * np.sin(theta8)])
    np.testing.assert_allclose(lhs, rhs, rtol=0, atol=TOL)


def test_seed_eq15_printed_fails_and_corrected_form_agrees():
    """Printed eq. (15) misses theta1; with t = k (eliminating theta6) and t*t2 it is exact."""
    q = reachable_joints(3000, seed=11)
    _, _, t1, t2 = seed_eq15_inputs(q)
    t6 = dh.seed_leg_joints(ROBOT, q, 1)[:, 4]
    t1_printed = t1 + 2.0 * (GEO.R - GEO.r)
    t = t1_printed * np.cos(t6) - t2 * np.sin(t6)
    rho2p = t1_printed**2 + t2**2
    with np.errstate(invalid="ignore"):
        printed = np.arcsin((t * t1_printed + np.sqrt((t * t1_printed) ** 2 - rho2p * (t**2 - t1_printed**2)))
                            / rho2p)
    close = np.abs(printed - q[:, 0]) < 1e-6
    assert close.mean() < 0.01  # NaN (no real root) or wrong almost everywhere

    cos4 = np.sqrt(1.0 - (leg_frame(ROBOT.fk(q)[:, :3], 1)[:, 1] / GEO.L2) ** 2)
    k = (t1**2 + t2**2 + GEO.L1**2 - (GEO.L2 * cos4) ** 2) / (2.0 * GEO.L1)
    rho2 = t1**2 + t2**2
    w = np.sqrt(rho2 - k**2)
    theta = np.arctan2(k * t2 - t1 * w, k * t1 + t2 * w)  # elbow-out: the larger cos theta
    np.testing.assert_allclose(theta, q[:, 0], rtol=0, atol=1e-13)
    plus_root = (k * t2 + np.abs(t1) * w) / rho2  # eq. (15)'s '+' root, corrected
    assert np.abs(plus_root - np.sin(q[:, 0]))[t1 < 0].max() < 1e-13
    assert np.abs(plus_root - np.sin(q[:, 0]))[t1 > 0].min() > 1e-6


# --- the seed's geometric forward kinematics (after Figure 3) ----------------------------------


def pyramid_base(q):
    """The seed's B, C, D: elbows moved by C_i O3 = -r u_i (the seed prints A_i O = -R u_i)."""
    elbows = ROBOT.points(q)["B"]
    u = np.array([[math.cos(p), math.sin(p), 0.0] for p in ARM_AZIMUTHS])
    return tuple(elbows[:, i] - GEO.r * u[i] for i in range(3))


def seed_pyramid_fk(q, *, signed=True, printed_norms=False):
    """Platform centre by the seed's circumcentre construction (corrections as flags)."""
    b, c, d = pyramid_base(q)
    bc, cd, bd = c - b, d - c, d - b
    la, lb, lc = (np.linalg.norm(v, axis=1) for v in (bc, cd, bd))
    normal = np.cross(bc, cd)
    in_plane = np.cross(normal, bc)  # (BC x CD) x BC
    if printed_norms:
        n_ef = in_plane / (la * lb * la * math.sin(math.pi / 3))[:, None]
        n_fo = normal / (la * lb * math.sin(math.pi / 3))[:, None]
    else:
        n_ef = in_plane / np.linalg.norm(in_plane, axis=1)[:, None]
        n_fo = normal / np.linalg.norm(normal, axis=1)[:, None]
    p = (la + lb + lc) / 2
    bf = la * lb * lc / (4.0 * np.sqrt(p * (p - la) * (p - lb) * (p - lc)))  # (p - |BD|)
    ef = np.sqrt(bf**2 - (la / 2) ** 2)
    if signed:  # F lies beyond BC when the angle at D is obtuse
        ef = ef * np.sign(np.einsum("ij,ij->i", b - d, c - d))
    f = (b + c) / 2 + ef[:, None] * n_ef
    return f - np.sqrt(GEO.L2**2 - bf**2)[:, None] * n_fo  # platform below: along -BC x CD


def test_seed_pyramid_fk_agrees_with_trilateration():
    q = reachable_joints(20000, seed=12)
    exact = ROBOT.points(q)["O3"]
    np.testing.assert_allclose(seed_pyramid_fk(q), exact, rtol=0, atol=TOL)
    b, c, d = pyramid_base(q)
    obtuse_d = np.einsum("ij,ij->i", b - d, c - d) < 0
    assert obtuse_d.any()
    unsigned_error = np.linalg.norm(seed_pyramid_fk(q, signed=False) - exact, axis=1)
    assert (unsigned_error[~obtuse_d] <= TOL).all()
    assert (unsigned_error[obtuse_d] > TOL).all()


def test_seed_pyramid_fk_sin_pi_3_only_for_symmetric_postures():
    t = np.linspace(LIM.theta_min, LIM.theta_max, 7)
    symmetric = np.column_stack([t, t, t, 0 * t, 0 * t])
    np.testing.assert_allclose(seed_pyramid_fk(symmetric, printed_norms=True),
                               ROBOT.points(symmetric)["O3"], rtol=0, atol=TOL)
    q = reachable_joints(2000, seed=13)
    error = np.linalg.norm(seed_pyramid_fk(q, printed_norms=True) - ROBOT.points(q)["O3"], axis=1)
    assert np.median(error) > 1e-3


# --- the experiment's points --------------------------------------------------------------------

P1 = np.array([0.0, 0.0, -0.5, 0.0, 0.0])
P2 = np.array([0.05, 0.2, -0.8, math.pi / 2, math.pi / 4])


def highest_axis_tip_closed_form():
    """On the axis with alpha = 0 the drive angle falls as the platform rises; the top is theta_min."""
    t = LIM.theta_min
    radial = GEO.delta_offset + GEO.L1 * math.cos(t)
    return -GEO.L1 * math.sin(t) - math.sqrt(GEO.L2**2 - radial**2) - GEO.L3 - TOOL


def test_experiment_p1_is_outside_p2_inside():
    verdict = ROBOT.reachability(P1)
    assert not verdict.reachable[0]
    assert verdict.reason[0] == Reason.ASSEMBLY
    assert verdict.arm[0] == 1
    assert verdict.excess[0] > 0.1
    assert P1[2] > highest_axis_tip_closed_form()
    q2 = ROBOT.ik(P2, strict=True)
    np.testing.assert_allclose(ROBOT.fk(q2), P2, atol=1e-12)


def test_highest_tip_on_axis_bisection_matches_closed_form():
    low, high = -0.9, -0.5  # reachable, unreachable
    assert ROBOT.reachability([0, 0, low, 0, 0]).reachable[0]
    for _ in range(60):
        mid = 0.5 * (low + high)
        low, high = (mid, high) if ROBOT.reachability([0, 0, mid, 0, 0]).reachable[0] else (low, mid)
    assert low == pytest.approx(highest_axis_tip_closed_form(), abs=1e-12)
    above = ROBOT.reachability([0, 0, high + 1e-9, 0, 0])
    assert above.reason[0] == Reason.DRIVE_MIN


# --- the seed's dynamics section: Euler-angle matrices -----------------------------------------


def euler_zxz(psi, theta, phi):
    return rot_z(psi) @ rot_x(theta) @ rot_z(phi)


def test_seed_eq16_is_zxz_euler_with_entry_12_fixed():
    """Eq. (16) is Rz(psi)Rx(theta)Rz(phi) once its (1, 2) entry reads -c(psi)s(phi)."""
    for psi, theta, phi in np.random.default_rng(14).uniform(-3, 3, (20, 3)):
        cps, sps, cth, sth, cph, sph = (np.cos(psi), np.sin(psi), np.cos(theta), np.sin(theta),
                                        np.cos(phi), np.sin(phi))
        printed = np.array([
            [cps * cph - sps * cth * sph, -cps * sps - sps * cth * cph, sps * sth],
            [sps * cph + cps * cth * sph, -sps * sph + cps * cth * cph, -cps * sth],
            [sth * sph, sth * cph, cth]])
        fixed = printed.copy()
        fixed[0, 1] = -cps * sph - sps * cth * cph
        np.testing.assert_allclose(fixed, euler_zxz(psi, theta, phi), atol=1e-15)
        assert np.abs(printed[0, 1] - fixed[0, 1]) > 1e-6


def test_seed_eq17_is_not_the_euler_rate_matrix():
    """Body angular velocity of ZXZ angles is B(theta, phi) rates; eq. (17) garbles columns 2, 3."""
    angles, rates = ca.SX.sym("e", 3), ca.SX.sym("de", 3)
    c, s = ca.cos, ca.sin

    def rz(t):
        return ca.vertcat(ca.horzcat(c(t), -s(t), 0), ca.horzcat(s(t), c(t), 0), ca.horzcat(0, 0, 1))

    def rx(t):
        return ca.vertcat(ca.horzcat(1, 0, 0), ca.horzcat(0, c(t), -s(t)), ca.horzcat(0, s(t), c(t)))

    rot = rz(angles[0]) @ rx(angles[1]) @ rz(angles[2])
    spin = rot.T @ ca.reshape(ca.jtimes(ca.vec(rot), angles, rates), 3, 3)
    omega = ca.Function("w", [angles, rates], [ca.vertcat(spin[2, 1], spin[0, 2], spin[1, 0])])
    rng = np.random.default_rng(15)
    for (psi, theta, phi), dot in zip(rng.uniform(-3, 3, (20, 3)), rng.uniform(-2, 2, (20, 3)),
                                      strict=True):
        st_, ct_, sp, cp = np.sin(theta), np.cos(theta), np.sin(phi), np.cos(phi)
        rate_matrix = np.array([[st_ * sp, cp, 0.0], [st_ * cp, -sp, 0.0], [ct_, 0.0, 1.0]])
        printed = np.array([[st_ * sp, 0.0, ct_], [st_ * cp, 0.0, -st_], [ct_, 1.0, 0.0]])
        body = np.array(omega([psi, theta, phi], dot)).ravel()
        np.testing.assert_allclose(rate_matrix @ dot, body, atol=1e-14)
        assert np.abs(printed @ dot - body).max() > 1e-6
