"""As-built designs: the [as_built] table, its validation and round trip, and exact IK/FK of the
built robot (round trips, an independent numerical solve, CasADi against numpy)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import scipy.optimize
from typer.testing import CliRunner

from hybrid5.kinematics import Design, DesignError, Dynamics, Robot
from hybrid5.kinematics import as_built as ab
from hybrid5.kinematics.as_built import AsBuilt
from hybrid5.optim.calibration import candidate_joints
from hybrid5.studies.calibration import simulate_as_built
from hybrid5.studies.cli import app


@pytest.fixture(scope="module")
def built(design) -> Design:
    return simulate_as_built(design, np.random.default_rng(7))


@pytest.fixture(scope="module")
def joints(robot) -> np.ndarray:
    return candidate_joints(robot, 300, np.random.default_rng(3))


def test_ideal_design_has_no_table_and_the_same_toml(design):
    assert design.as_built is None
    assert "[as_built]" not in design.to_toml()
    assert design.with_as_built(None) == design


def test_zero_deviations_give_the_ideal_kinematics(design, robot, joints):
    same = Robot(design.with_as_built(AsBuilt.ideal(design.geometry, design.limits)))
    np.testing.assert_allclose(same.fk(joints), robot.fk(joints), rtol=0, atol=1e-14)
    poses = robot.fk(joints)
    np.testing.assert_allclose(same.ik(poses), robot.ik(poses), rtol=0, atol=1e-12)


def test_toml_round_trip(built, tmp_path):
    again = Design.load(built.save(tmp_path / "built.toml"))
    assert again == built
    assert again.digest == built.digest
    assert again.digest != built.with_as_built(None).digest
    np.testing.assert_array_equal(again.as_built.vector, built.as_built.vector)


@pytest.mark.parametrize(("key", "value", "message"), [
    ("L7", [1, 2, 3], r"unknown key\(s\) \['L7'\]"),
    ("L1", [0.35, 0.35], r"L1 = \[0\.35, 0\.35\]: expected a list of 3 numbers"),
    ("L1", [0.35, "a", 0.35], r"L1\[2\] = 'a': expected a number"),
    ("encoder_offset", [0, 0, 0, 0.5, 0], r"encoder_offset\[alpha\] = 0\.5 rad: more than"),
    ("L2", [0.7, 0.7, 0.9], r"L2\[3\] = 0\.9 m: more than"),
    ("tool_length", [0.08], "tool_length = \\[0.08\\]: expected a number"),
    ("swing_centre", [0.0, float("nan"), -0.14], r"swing_centre\[y\] = nan: must be finite"),
])
def test_bad_tables_are_refused(built, key, value, message):
    data = built.to_dict()
    data["as_built"][key] = value
    with pytest.raises(DesignError, match=message):
        Design.from_dict(data)


def test_missing_key_is_refused(built):
    data = built.to_dict()
    del data["as_built"]["L2"]
    with pytest.raises(DesignError, match=r"missing key\(s\) \['L2'\]"):
        Design.from_dict(data)


def test_round_trips_on_the_built_robot(built, joints):
    robot = Robot(built)
    poses = robot.fk(joints)
    ok = np.isfinite(poses[:, 0])
    assert ok.mean() > 0.95  # the nominal's poses off its cone limit by tolerances
    reason = robot.joint_reachability(joints[~ok]).reason
    assert set(reason.tolist()) <= {4}  # CONE
    joints, poses = joints[ok], poses[ok]
    np.testing.assert_allclose(robot.ik(poses), joints, rtol=0, atol=1e-11)
    np.testing.assert_allclose(robot.fk(robot.ik(poses)), poses, rtol=0, atol=1e-12)
    offsets = built.as_built.vector[21:23]
    np.testing.assert_allclose(poses[:, 3:] - joints[:, 3:], np.broadcast_to(offsets, poses[:, 3:].shape),
                               atol=1e-15)


@pytest.mark.parametrize("seed", [11, 12, 13])
def test_round_trips_on_more_robots(design, robot, seed):
    built = simulate_as_built(design, np.random.default_rng(seed), length_tolerance=3e-3,
                              angle_tolerance=math.radians(1.0))
    other = Robot(built)
    q = candidate_joints(robot, 200, np.random.default_rng(seed))
    poses = other.fk(q)
    ok = np.isfinite(poses[:, 0])
    assert ok.mean() > 0.9
    np.testing.assert_allclose(other.ik(poses[ok]), q[ok], rtol=0, atol=1e-10)
    # the other branch: its drive angles leave the drive range, the assembly still closes
    platform = np.column_stack(ab.platform_from_tip(tuple(poses[ok, :3].T), poses[ok, 3],
                                                    built.as_built.vector))
    inner = other.ik_platform(platform, branch="elbow_in")
    assert np.isfinite(inner).all()
    assert (np.abs(inner - q[ok, :3]) > 1e-3).all()
    np.testing.assert_allclose(other.fk_platform(q[ok, :3]), platform, rtol=0, atol=1e-12)


def _points(built: Design, q):
    """Hinges, elbows and platform joints from the table's values (rotations, not the kernels)."""
    t = built.as_built.to_dict()
    theta = q[:3] + np.array(t["encoder_offset"][:3])
    out = []
    for i in range(3):
        phi, psi = t["base_azimuth"][i], t["platform_azimuth"][i]
        rot = np.array([[math.cos(phi), -math.sin(phi), 0], [math.sin(phi), math.cos(phi), 0],
                        [0, 0, 1]])
        hinge = rot @ [t["base_radius"][i], 0, 0]
        elbow = hinge + rot @ [t["L1"][i] * math.cos(theta[i]), 0, -t["L1"][i] * math.sin(theta[i])]
        joint = t["platform_radius"][i] * np.array([math.cos(psi), math.sin(psi), 0])
        out.append((elbow, joint, t["L2"][i]))
    return t, out


def test_fk_against_a_numerical_solve_of_the_loop_closures(built, joints):
    robot = Robot(built)
    for q in joints[robot.joint_reachability(joints).reachable][:20]:
        t, arms = _points(built, q)

        def closures(p, arms=arms):
            return [np.linalg.norm(p + joint - elbow) - length for elbow, joint, length in arms]

        p = scipy.optimize.least_squares(closures, [0.0, 0.0, -0.7], xtol=1e-15, ftol=1e-15,
                                         gtol=1e-15).x
        alpha = q[3] + t["encoder_offset"][3]
        axis = np.array([-math.sin(alpha), 0.0, -math.cos(alpha)])
        tip = p + np.array(t["swing_centre"]) + t["tool_length"] * axis
        np.testing.assert_allclose(robot.fk(q)[:3], tip, rtol=0, atol=1e-11)


def test_ik_closes_every_loop(built, joints):
    robot = Robot(built)
    poses = robot.fk(joints)
    poses = poses[np.isfinite(poses[:, 0])]
    q = robot.ik(poses)
    platform = np.column_stack(ab.platform_from_tip(tuple(poses[:, :3].T), poses[:, 3],
                                                    built.as_built.vector))
    for row in range(0, len(q), 15):
        _, arms = _points(built, q[row])
        for elbow, joint, length in arms:
            assert np.linalg.norm(platform[row] + joint - elbow) == pytest.approx(length, abs=1e-12)


def test_casadi_matches_numpy(built, joints):
    robot = Robot(built)
    sym = robot.symbolic
    poses = robot.fk(joints[:40])
    np.testing.assert_allclose(np.asarray(sym.fk.map(40)(joints[:40].T)).T, poses, atol=1e-13)
    np.testing.assert_allclose(np.asarray(sym.ik.map(40)(poses.T)).T, joints[:40], atol=1e-11)
    margins = np.asarray(sym.margins.map(40)(poses.T)).T
    assert (margins >= -1e-12).all()


def test_unequal_radii_trilateration_against_a_solve():
    rng = np.random.default_rng(0)
    centres = [tuple(rng.normal(0, 0.1, 3) + 0.3 * np.array([math.cos(a), math.sin(a), 0]))
               for a in (0.0, 2.1, 4.2)]
    radii = (0.70, 0.71, 0.69)
    from hybrid5.kinematics import delta

    p, disc = delta.trilaterate(*centres, radii)
    assert disc > 0
    for c, r in zip(centres, radii, strict=True):
        assert np.linalg.norm(np.subtract(p, c)) == pytest.approx(r, abs=1e-14)
    assert p[2] < min(c[2] for c in centres)


def test_reachability_and_studies_accept_a_built_design(built, tmp_path):
    robot = Robot(built)
    verdict = robot.reachability([[0.0, 0.0, -0.5, 0.0, 0.0], [0.0, 0.0, -0.9, 0.0, 0.0]])
    assert verdict.reachable.tolist() == [False, True]
    Dynamics(robot)  # the dynamics take the drawing's geometry
    path = built.save(tmp_path / "built.toml")
    done = CliRunner().invoke(app, ["ik", "0", "0", "-0.9", "0", "0", "--design", str(path)])
    assert done.exit_code == 0, done.output
    assert "theta1" in done.output
