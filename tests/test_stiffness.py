"""The stiffness and natural-frequency model (kinematics/stiffness.py) checked independently.

* Deflection: the exact equilibrium of the compliant model under a small tool load (Newton on
  the elastic energy minus the load's work, nothing linearised, no Jacobian of the pose) against
  the stiffness matrix's ``K^-1 W``, to 1e-6 relative.
* Frequency: MuJoCo free vibration of the rigid-body model on joint springs against the
  generalised eigenproblem, within 5 % (the issue's bound; observed about 1e-6).
* The synthesis rows: >= 0 exactly when f1 >= f_min, numpy and CasADi from one formula.
"""

from __future__ import annotations

import math

import casadi as ca
import numpy as np
import pytest

from hybrid5.kinematics import Design, DesignError, Robot
from hybrid5.kinematics.stiffness import (
    Stiffness,
    design_frequency_function,
    frequency_rows,
    generalized_eigenvalues,
)
from hybrid5.kinematics.stiffness_params import DEFAULTS, StiffnessParameters
from hybrid5.optim.synthesis.constraints import frequency_block

POSES = np.array([[0.0, 0.0, -0.9, 0.0, 0.0],
                  [0.05, 0.1, -0.8, 0.5, 0.3],
                  [0.2, -0.1, -0.75, -0.8, 1.0],
                  [-0.15, 0.2, -1.0, 1.2, -2.0]])


@pytest.fixture(scope="module")
def stiffness(robot):
    return Stiffness(robot)


@pytest.fixture(scope="module")
def joints(robot):
    return robot.ik(POSES)


def test_table_defaults_validation_and_round_trip(design):
    assert design.stiffness is None
    params = StiffnessParameters.default()
    assert list(params.drive) == list(DEFAULTS["drive"])
    data = design.to_dict()
    data["stiffness"] = {"ball_joint": 1e6, "forearm_axial": math.inf}
    loaded = Design.from_dict(data)
    assert loaded.stiffness.ball_joint == 1e6
    assert loaded.stiffness.arm_bending == DEFAULTS["arm_bending"]
    assert Design.from_toml(loaded.to_toml()) == loaded
    for bad, match in (({"ball_join": 1.0}, "unknown key"), ({"arm_bending": 0.0}, "must be > 0"),
                       ({"drive": [1.0] * 4}, "list of 5"), ({"drive": [1, 1, 1, 1, -2]},
                                                              r"drive\[4\]")):
        data["stiffness"] = bad
        with pytest.raises(DesignError, match=match):
            Design.from_dict(data)


def test_stiffness_matrix_symmetric_positive_definite(stiffness, joints):
    k_x, k_q, mass = stiffness.matrices(joints)
    for mat in (k_x, k_q, mass):
        assert np.allclose(mat, np.swapaxes(mat, 1, 2), rtol=0, atol=1e-12 * np.abs(mat).max())
        assert np.linalg.eigvalsh(mat).min() > 0
    # K_q = J^T K_X J with the robot's own tool Jacobian
    jac = stiffness.robot.tool_jacobian(joints)
    assert np.allclose(np.swapaxes(jac, 1, 2) @ k_x @ jac, k_q, rtol=1e-10, atol=1e-6)


@pytest.mark.parametrize("row", range(len(POSES)))
def test_deflection_matches_exact_equilibrium(stiffness, joints, row):
    rng = np.random.default_rng(row)
    load = np.concatenate([rng.normal(size=3) * 1e-2, rng.normal(size=2) * 1e-3])  # N, N·m
    linear = stiffness.deflection(joints[row], load)
    exact = stiffness.equilibrium(joints[row], load)
    assert np.linalg.norm(exact.deflection - linear) <= 1e-6 * np.linalg.norm(linear)
    # the load is small, not zero: the deflection is far above rounding
    assert np.linalg.norm(linear[:3]) > 1e-9


def test_drive_springs_only_give_diagonal_joint_stiffness(robot, joints):
    """With rigid links the joint-space stiffness is the drives' diagonal (an exact property of
    the model that the Jacobian composition must reproduce)."""
    rigid = StiffnessParameters.default().replace(
        arm_bending=math.inf, arm_lateral_bending=math.inf, forearm_axial=math.inf,
        ball_joint=math.inf)
    _, k_q, _ = Stiffness(robot, rigid).matrices(joints)
    assert np.allclose(k_q, np.diag(rigid.drive), rtol=1e-9, atol=1e-6 * rigid.drive.max())


def test_softer_elements_lower_every_frequency(robot, stiffness, joints):
    softer = Stiffness(robot, stiffness.params.replace(ball_joint=0.5 * DEFAULTS["ball_joint"]))
    assert np.all(softer.frequencies(joints)[:, :3] < stiffness.frequencies(joints)[:, :3])


def test_frequencies_solve_the_generalised_eigenproblem(stiffness, joints):
    f, shapes = stiffness.modes(joints[1])
    _, k_q, mass = stiffness.matrices(joints[1])
    omega2 = (2 * math.pi * f) ** 2
    assert np.allclose(k_q @ shapes, mass @ shapes * omega2, rtol=1e-9, atol=1e-9 * k_q.max())
    assert np.allclose(shapes.T @ mass @ shapes, np.eye(5), atol=1e-10)
    assert np.allclose(stiffness.frequencies(joints[1]), f, rtol=1e-12)


def test_frequency_rows_sign_matches_first_frequency(stiffness, joints):
    _, k_q, mass = stiffness.matrices(joints)
    f1 = stiffness.frequencies(joints)[:, 0]
    for i in range(len(joints)):
        for f_min in (0.9 * f1[i], 1.1 * f1[i]):
            rows = frequency_rows(k_q[i], mass[i], f_min)
            assert all(r >= 0 for r in rows) == (f1[i] >= f_min)
            sym = frequency_rows(ca.DM(k_q[i]), ca.DM(mass[i]), f_min)
            assert np.allclose([float(r) for r in sym], rows, rtol=1e-9, atol=1e-12)
    # and the eigenvalues at f_min = f1 vanish: the smallest of K - w^2 M is zero
    lam = generalized_eigenvalues(k_q, mass)
    assert np.allclose(np.sqrt(lam[:, 0]) / (2 * math.pi), f1, rtol=1e-12)


def test_design_function_and_synthesis_block_match_numpy(design, stiffness, joints):
    g = design.geometry
    x = [g.R - g.r, g.L1, g.L2, g.L3, float(design.drives.gear_ratio[0])]
    f1 = stiffness.frequencies(joints)[:, 0]
    f_min = float(np.median(f1))
    _, k_q, mass = stiffness.matrices(joints)
    fn = design_frequency_function(design, f_min)
    for i in range(len(joints)):
        rows = np.asarray(fn(joints[i], x)).ravel()
        assert np.allclose(rows, frequency_rows(k_q[i], mass[i], f_min), rtol=1e-9, atol=1e-12)
    values = {"R-r": x[0], "L1": x[1], "L2": x[2], "L3": x[3]}
    rows, lbg, _ = frequency_block(POSES, values, design, f_min)
    rows = np.asarray(ca.evalf(rows)).reshape(len(POSES), 5)
    assert list((rows >= 0).all(axis=1)) == list(f1 >= f_min)
    assert lbg == [0.0] * rows.size


def test_mujoco_free_vibration_matches_first_frequency(design, joints):
    from hybrid5.kinematics.vibration import free_vibration

    run = free_vibration(design, joints[1])
    assert run.crossings >= 10
    assert abs(run.relative_error) < 0.05


def test_workspace_map_stiffness_fields(design, robot):
    from hybrid5.studies import sweep
    from hybrid5.studies.workspace import WorkspaceConfig, workspace_map

    cfg = WorkspaceConfig.make(robot, lower=(-0.1, -0.1, -0.95), upper=(0.1, 0.1, -0.85),
                               resolution=0.1, stiffness=True)
    with sweep.dask_client(n_workers=1, processes=False) as client:
        ds = workspace_map(design, cfg, client=client, jit=False)
        plain = WorkspaceConfig.make(robot, lower=(-0.1, -0.1, -0.95), upper=(0.1, 0.1, -0.85),
                                     resolution=0.1)
        assert "first_frequency" not in workspace_map(design, plain, client=client, jit=False)
    assert ds["first_frequency"].attrs["units"] == "Hz"
    ok = ds["reachable"].values
    tips = np.stack(np.meshgrid(ds.x, ds.y, ds.z, indexing="ij"), -1)[ok]
    poses = np.column_stack([tips, np.zeros((tips.shape[0], 2))])
    f1 = Stiffness(robot).frequencies(robot.ik(poses))[:, 0]
    assert np.allclose(ds["first_frequency"].values[ok], f1, rtol=1e-12)
    assert np.all(ds["min_stiffness"].values[ok] > 0)


def test_report_section_writes_its_figure_and_numbers(tmp_path):
    import json

    from hybrid5.studies.report import ReportConfig, run_report, write_report

    write_report(run_report(ReportConfig(quick=True), only=("stiffness",)), tmp_path)
    assert (tmp_path / "stiffness_slice.png").stat().st_size > 10_000
    numbers = json.loads((tmp_path / "summary.json").read_text())["sections"]["stiffness"][
        "numbers"]
    assert numbers["equilibrium_error"] < 1e-6
    assert abs(numbers["mujoco_relative_error"]) < 0.05
    assert numbers["min_frequency_hz"] <= numbers["centre_frequencies_hz"][0]


def test_compiled_function_gives_the_same_values(robot, stiffness, joints):
    compiled = Stiffness(robot, jit=True)
    np.testing.assert_allclose(compiled.frequencies(joints), stiffness.frequencies(joints),
                               rtol=1e-12)


def test_kinematic_problem_validates_min_frequency(design):
    from hybrid5.kinematics import InvalidInputError
    from hybrid5.optim import synthesis as sy

    cylinder = sy.PrescribedCylinder(0.3, 0.2, -0.70)
    assert sy.KinematicProblem(design, cylinder, min_frequency=20).as_dict()["min_frequency"] == 20
    for bad in (0.0, -3.0, math.nan):
        with pytest.raises(InvalidInputError, match="min_frequency"):
            sy.KinematicProblem(design, cylinder, min_frequency=bad)


@pytest.mark.slow
def test_synthesis_imposes_the_first_frequency(design):
    """Kinematic synthesis (shortest L1 + L2) without and with f1 >= 1.05 x the unconstrained
    optimum's lowest f1: the constraint binds, the numpy recheck holds, the arms grow."""
    from hybrid5.optim import synthesis as sy

    cylinder = sy.PrescribedCylinder(0.3, 0.2, -0.70)
    poses = cylinder.samples(1)

    def lowest(result):
        robot = Robot(result.design)
        return Stiffness(robot).frequencies(robot.ik(poses))[:, 0].min()

    free = sy.solve_kinematic(sy.KinematicProblem(design, cylinder, vary="R-r,L1,L2"))
    f_min = 1.05 * lowest(free)
    bound = sy.solve_kinematic(sy.KinematicProblem(design, cylinder, vary="R-r,L1,L2",
                                                   min_frequency=f_min))
    assert lowest(bound) >= f_min * (1 - 1e-6)
    assert lowest(bound) <= f_min * (1 + 1e-3)  # active
    assert bound.objective > free.objective


@pytest.mark.slow
@pytest.mark.parametrize("row", [1, 2])
def test_mujoco_with_every_element_compliant(design, joints, row):
    """Every element a MuJoCo spring (slides for the bending and the forearms), released from a
    static load along the first mode: within 5 % (observed +1.5 to +1.8 %: in MuJoCo the arm's
    mass does not follow its bending, the model's massless elements put it on the rigid
    motion)."""
    from hybrid5.kinematics.vibration import free_vibration

    run = free_vibration(design, joints[row], links="compliant")
    assert run.crossings >= 10
    assert abs(run.relative_error) < 0.05
