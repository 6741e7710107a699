"""Dimensional synthesis: constraint formulas against the numpy Robot, the IPOPT optimum against
a brute-force neighbourhood sweep and a dense recheck, bad input and infeasible problems."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.optim import synthesis as sy
from hybrid5.optim.status import InaccurateSolutionWarning, InfeasibleError, Status
from hybrid5.optim.synthesis import constraints, judge

WU = Design.load("wu2017")
CYLINDER = sy.PrescribedCylinder(0.3, 0.2, -0.70)


@pytest.fixture(scope="module")
def problem():
    return sy.KinematicProblem(WU, CYLINDER, k_min=0.3, vary="R-r,L1,L2")


@pytest.fixture(scope="module")
def optimum(problem):
    return sy.solve_kinematic(problem)


# --- workspace sampling and input checks --------------------------------------------------------


def test_samples_cover_the_cylinder_and_nest():
    coarse, dense = CYLINDER.samples(1), CYLINDER.samples(4)
    assert coarse.shape == (245, 5)
    assert dense.shape == (13073, 5)
    radius = np.hypot(dense[:, 0], dense[:, 1])
    assert radius.max() == pytest.approx(0.3, abs=1e-15)
    assert radius.min() == 0.0
    assert dense[:, 2].min() == pytest.approx(-0.9)
    assert dense[:, 2].max() == pytest.approx(-0.7)
    assert np.all(dense[:, 3:] == 0.0)
    # every coarse point is among the dense ones (level 4 refines level 1)
    dist = np.min(np.linalg.norm(coarse[:, None, :3] - dense[None, :, :3], axis=2), axis=1)
    assert dist.max() < 1e-12
    # the directions toward and between the arms (multiples of 60 deg) are sampled on the rim
    rim = coarse[np.isclose(np.hypot(coarse[:, 0], coarse[:, 1]), 0.3)]
    az = np.degrees(np.arctan2(rim[:, 1], rim[:, 0])) % 360
    for target in range(0, 360, 60):
        assert np.min(np.abs(az - target)) < 1e-9


@pytest.mark.parametrize(("args", "match"), [
    ((0.0, 0.2, -0.7), "radius = 0.0 m: must be > 0"),
    ((0.3, -0.1, -0.7), "height = -0.1 m: must be > 0"),
    ((0.3, 0.2, 0.1), "z_top = 0.1 m: must be < 0"),
    ((math.nan, 0.2, -0.7), "radius = nan: must be finite"),
    ((True, 0.2, -0.7), "radius = True: not a number"),
    ((0.3, "0.2", -0.7), "height = '0.2': not a number"),
])
def test_impossible_workspace_is_refused(args, match):
    with pytest.raises(InvalidInputError, match=match):
        sy.PrescribedCylinder(*args)


def test_bad_variables_and_bounds():
    with pytest.raises(InvalidInputError, match=r"unknown design variable\(s\) \['L7'\]"):
        sy.KinematicProblem(WU, CYLINDER, vary="L1,L7")
    with pytest.raises(InvalidInputError, match="given more than once"):
        sy.parse_vary(["L1", "L1"])
    with pytest.raises(InvalidInputError, match=r"bounds\['L1'\]: min = 0.5 must be < max = 0.5"):
        sy.KinematicProblem(WU, CYLINDER, bounds={"L1": (0.5, 0.5)})
    with pytest.raises(InvalidInputError, match="'gear' has no effect"):
        sy.KinematicProblem(WU, CYLINDER, vary="L1,gear")
    with pytest.raises(InvalidInputError, match=r"k_min = 1.2: must lie in \[0, 1\)"):
        sy.KinematicProblem(WU, CYLINDER, k_min=1.2)
    with pytest.raises(InvalidInputError, match="objective = 'speed'"):
        sy.KinematicProblem(WU, CYLINDER, objective="speed")
    assert sy.parse_vary("L2, R-r ,L1") == ("R-r", "L1", "L2")


def test_design_with_replaces_only_the_variables():
    d = sy.design_with(WU, {"R-r": 0.12, "L1": 0.3, "gear": 25.0})
    assert pytest.approx(WU.geometry.r + 0.12) == d.geometry.R
    assert d.geometry.r == WU.geometry.r
    assert d.geometry.L1 == 0.3
    assert d.geometry.L2 == WU.geometry.L2
    np.testing.assert_array_equal(d.drives.gear_ratio, [25, 25, 25, 50, 50])
    assert d.body == WU.body
    assert d.limits == WU.limits
    assert Design.from_toml(d.to_toml()).to_dict() == d.to_dict()


# --- the NLP's formulas are the verified ones -----------------------------------------------------


def test_point_margins_equal_the_robot_margins():
    poses = CYLINDER.samples(2)
    g = judge.point_values(constraints.point_function(WU), WU, poses)
    reference = np.asarray(Robot(WU).symbolic.margins.map(len(poses))(poses.T)).T
    np.testing.assert_allclose(g[:, :sy.N_MARGINS], reference[:, :sy.N_MARGINS], rtol=0, atol=1e-14)


def _dihedral_images(poses: np.ndarray) -> list[np.ndarray]:
    """The sample positions turned by -120 deg·i (i = 0, 1, 2), then mirrored to y >= 0."""
    out = []
    for i in range(3):
        a = -2.0 * math.pi * i / 3.0
        x = math.cos(a) * poses[:, 0] - math.sin(a) * poses[:, 1]
        y = math.sin(a) * poses[:, 0] + math.cos(a) * poses[:, 1]
        out.append(np.column_stack([x, np.abs(y), poses[:, 2]]))
    return out


def _match(points: np.ndarray, among: np.ndarray) -> np.ndarray:
    """Index in ``among`` of each of ``points`` (positions), asserting an exact-to-rounding hit."""
    dist = np.linalg.norm(points[:, None, :] - among[None, :, :3], axis=2)
    index = np.argmin(dist, axis=1)
    assert dist[np.arange(len(points)), index].max() < 1e-12
    return index


@pytest.mark.parametrize("level", [1, 2])
def test_symmetric_samples_carry_every_constraint(level):
    """Arm i's four margins at every sample are arm 1's at the sample turned by -phi_i (and
    mirrored) in the half turn; the six conditioning coefficients at every sample are those at
    its image in the 60 deg wedge: the NLPs' reduced constraint set is the full one."""
    design = sy.design_with(WU, {"R-r": 0.12, "L1": 0.3, "L2": 0.65, "L3": 0.2})
    g = design.geometry
    geo = np.array([g.delta_offset, g.L1, g.L2, g.L3])
    poses = CYLINDER.samples(level)
    full = judge.point_values(constraints.point_function(design), design, poses)
    assert (full[:, :sy.N_MARGINS] < 0).any()
    assert (full[:, :sy.N_MARGINS] > 0).any()
    reach, cond = sy.symmetric_samples(CYLINDER, level)
    n_z, n_ring = 4 * level + 1, 2 * level  # half turn: 12·level + 1 azimuths, wedge 4·level + 1
    assert reach.shape[0] == n_z * (1 + n_ring * (12 * level + 1))
    assert cond.shape[0] == n_z * (1 + n_ring * (4 * level + 1))
    arm1, conditioning = constraints.nlp_point_functions(design)
    margins = np.asarray(arm1.map(len(reach))(reach[:, :3].T, np.tile(geo[:, None], len(reach)))).T
    for i, image in enumerate(_dihedral_images(poses)):
        np.testing.assert_allclose(full[:, 4 * i:4 * i + 4], margins[_match(image, reach)],
                                   rtol=0, atol=1e-12)
    u, k = 1.7, 0.35
    coefficients = np.asarray(conditioning.map(len(cond))(
        cond[:, :3].T, np.tile(geo[:, None], len(cond)), u, k)).T
    reference = np.asarray(constraints.point_function(design).map(len(poses))(
        poses[:, :3].T, np.tile(geo[:, None], len(poses)), u, k)).T[:, sy.N_MARGINS:]
    images = _dihedral_images(poses)
    # into the wedge [0, 60] deg: of the three turned-and-mirrored images one lies in it
    wedge = np.empty((len(poses), 3))
    for image in images:
        az = np.degrees(np.arctan2(image[:, 1], image[:, 0]))
        inside = (az >= -1e-9) & (az <= 60.0 + 1e-9)
        wedge[inside] = image[inside]
    np.testing.assert_allclose(reference, coefficients[_match(wedge, cond)], rtol=1e-9, atol=1e-12)


def test_characteristic_polynomial_test_is_the_condition_bound():
    """All six coefficients >= 0 exactly when sigma_max^2 <= u and sigma_min^2 >= k^2 u, with the
    singular values from LAPACK, on and off the robot's axis (repeated singular values)."""
    fn = constraints.point_function(WU)
    robot = Robot(WU)
    poses = CYLINDER.samples(1)[::7]
    jac = robot.platform_jacobian(robot.ik(poses)) / WU.geometry.L1
    sv = np.linalg.svd(jac, compute_uv=False)
    rng = np.random.default_rng(7)
    geo = np.array([WU.geometry.delta_offset, WU.geometry.L1, WU.geometry.L2, WU.geometry.L3])
    agree = 0
    for i, k in itertools.product(range(len(poses)), (0.2, 0.35, 0.45)):
        for u in rng.uniform(0.5, 2.0, 6) * sv[i, 0] ** 2:
            g = np.asarray(fn(poses[i, :3], geo, u, k)).ravel()[sy.N_MARGINS:]
            expected = sv[i, 0] ** 2 <= u and sv[i, 2] ** 2 >= k**2 * u
            assert bool(np.all(g >= -1e-12)) == expected
            agree += expected
    assert 0 < agree < len(poses) * 18  # both outcomes occur
    axis = np.flatnonzero(np.hypot(poses[:, 0], poses[:, 1]) == 0.0)
    assert axis.size
    assert np.allclose(sv[axis, 0], sv[axis, 1], rtol=1e-9)


def test_nlp_gradients_are_finite_on_the_axis():
    import casadi as ca

    fn = constraints.point_function(WU)
    tip, geo, u = ca.MX.sym("tip", 3), ca.MX.sym("geo", 4), ca.MX.sym("u")
    jac = ca.Function("j", [tip, geo, u], [ca.jacobian(fn(tip, geo, u, 0.3), ca.vertcat(geo, u))])
    value = np.asarray(jac([0.0, 0.0, -0.8], [0.05, 0.35, 0.7, 0.14], 2.0))
    assert np.isfinite(value).all()


# --- the kinematic problem on wu2017 ------------------------------------------------------------


def test_wu2017_satisfies_the_prescribed_workspace(problem):
    ev = sy.evaluate(WU, CYLINDER.samples(1), 0.3)
    assert ev.feasible
    assert ev.objective == pytest.approx(1.05)
    assert 0.3 < ev.min_condition < 0.4


def test_optimum_is_feasible_shorter_and_rechecked(problem, optimum):
    assert optimum.success
    assert optimum.status is Status.OPTIMAL
    assert optimum.objective == pytest.approx(optimum.values["L1"] + optimum.values["L2"])
    assert optimum.objective < 0.95 * 1.05
    assert optimum.min_condition >= 0.3 - sy.FEASIBILITY_TOL
    assert "inverse condition >= 0.3" in optimum.active
    dense = sy.recheck(problem, optimum.design)
    assert dense.n_points >= 4 * len(problem.workspace.samples(1))
    assert dense.passed, dense.worst
    assert dense.min_condition >= 0.3 - sy.FEASIBILITY_TOL
    # the written design reads back equal and keeps every non-varied value
    back = Design.from_toml(optimum.design.to_toml())
    assert back.to_dict() == optimum.design.to_dict()
    assert back.body == WU.body
    assert back.limits == WU.limits
    assert back.geometry.r == WU.geometry.r


def test_no_design_near_the_optimum_is_better(problem, optimum):
    """Brute force in a +-4 % box around the optimum: no feasible grid design is shorter."""
    poses = problem.workspace.samples(1)
    centre = np.array([optimum.values[n] for n in problem.vary])
    axes = [c * np.linspace(0.96, 1.04, 9) for c in centre]
    best = math.inf
    for row in itertools.product(*axes):
        ev = sy.evaluate_values(problem, dict(zip(problem.vary, row, strict=True)), poses)
        if ev.feasible:
            best = min(best, ev.objective)
    assert math.isfinite(best)
    assert optimum.objective <= best + 1e-9


def test_conditioning_objective_beats_wu2017_at_its_length():
    pb = sy.KinematicProblem(WU, CYLINDER, k_min=0.0, objective="conditioning", total_length=1.05)
    res = sy.solve_kinematic(pb)
    assert res.values["L1"] + res.values["L2"] == pytest.approx(1.05, abs=1e-9)
    wu = sy.evaluate(WU, CYLINDER.samples(1), 0.0).min_condition
    assert res.objective > wu + 0.05
    assert sy.recheck(pb, res.design).min_condition == pytest.approx(res.objective, abs=1e-6)


def test_infeasible_condition_bound_is_reported_as_infeasible():
    pb = sy.KinematicProblem(WU, CYLINDER, k_min=0.9)
    with pytest.raises(InfeasibleError, match="infeasible"):
        sy.solve_kinematic(pb)


def test_workspace_out_of_every_design_is_infeasible():
    pb = sy.KinematicProblem(WU, sy.PrescribedCylinder(2.5, 0.2, -0.7), k_min=0.3,
                             bounds={"L1": (0.1, 0.6), "L2": (0.2, 1.0)})
    with pytest.raises(InfeasibleError, match="none even assembles"):
        sy.solve_kinematic(pb)


def test_start_outside_bounds_is_refused(problem):
    with pytest.raises(InvalidInputError, match=r"start\['L1'\] = 2.0: outside its bounds"):
        sy.solve_kinematic(problem, {"R-r": 0.05, "L1": 2.0, "L2": 0.7})


# --- the study and the command line -------------------------------------------------------------


@pytest.fixture(scope="module")
def cli():
    from typer.testing import CliRunner

    from hybrid5.studies.cli import app
    from hybrid5.studies.cli import synthesis as _synthesis  # noqa: F401  (registers `synth`)

    return lambda *args: CliRunner().invoke(app, ["synth", *args])


def test_cli_writes_a_loadable_design_and_a_summary(cli, tmp_path, optimum):
    import json

    out = tmp_path / "run"
    res = cli("--workspace", "0.3", "0.2", "-0.70", "--kmin", "0.3", "--vary", "L1,L2,R-r",
              "--points", "4", "--starts", "0", "--pareto", "", "--confirm-resolution", "0.1",
              "--out", str(out))
    assert res.exit_code == 0, res.output
    assert "L1 + L2 = 0.8794" in res.output
    design = Design.load(out / "design.toml")
    assert pytest.approx(optimum.objective, rel=1e-9) == design.geometry.L1 + design.geometry.L2
    summary = json.loads((out / "summary.json").read_text())
    assert summary["optimum"]["status"] == "optimal"
    assert summary["recheck"]["passed"]
    assert summary["sweep"]["n_designs"] == 64
    assert summary["workspace_confirmation"]["confirmed"]
    assert (out / "synthesis.png").stat().st_size > 10_000


@pytest.mark.parametrize(("args", "match"), [
    (("--vary", "L1,L9"), "unknown design variable"),
    (("--workspace", "-0.3", "0.2", "-0.7"), "radius = -0.3 m: must be > 0"),
    (("--kmin", "1.5"), "k_min = 1.5"),
    (("--problem", "dynamic"), "--problem = 'dynamic'"),
])
def test_cli_bad_input_exits_2(cli, tmp_path, args, match):
    res = cli(*args, "--out", str(tmp_path / "bad"))
    assert res.exit_code == 2
    assert match in res.output
    assert not (tmp_path / "bad").exists()


def test_cli_infeasible_exits_4_and_writes_no_design(cli, tmp_path):
    res = cli("--workspace", "2.5", "0.2", "-0.7", "--points", "0", "--starts", "0",
              "--pareto", "", "--confirm-resolution", "0", "--out", str(tmp_path / "inf"))
    assert res.exit_code == 4
    assert "infeasible" in res.output
    assert not (tmp_path / "inf" / "design.toml").exists()


def test_study_results_leave_out_the_parts_that_did_not_run():
    """The typed results' ``as_dict()`` is ``summary.json``: a part that did not run leaves no
    key, the others keep their order (the branches a quick CLI run does not reach)."""
    from dataclasses import replace

    from hybrid5.studies import synthesis as study

    none = study.MultiStart(n_asked=2, n_starts=0, n_converged=0, status=(), objective=(),
                            seconds=(), starts=(), note="none of 128 candidate starts ...")
    assert list(none.as_dict()) == ["n_asked", "n_starts", "n_converged", "status", "objective",
                                    "seconds", "starts", "note"]
    ran = study.MultiStart(1, 1, 1, ("optimal",), (0.3,), (1.5,), ((0.35, 40.0),),
                           best=study.MultiStartBest({"L1": 0.35, "gear": 40.0}, 0.3))
    resolved = replace(ran, resolved_here="optimal").as_dict()
    assert list(resolved)[-2:] == ["best", "resolved_here"]
    assert resolved["starts"] == [[0.35, 40.0]]
    failed = study.ParetoPoint(0.9, "infeasible", message="no design")
    assert failed.as_dict() == {"k_min": 0.9, "status": "infeasible", "objective": None,
                                "message": "no design"}
    assert study.CycleParetoPoint(0.5, "infeasible").as_dict() == {
        "max_length": 0.5, "status": "infeasible", "cycle_time": None, "length": None,
        "values": None}
    assert study.SweepComparison(None, None, 2.0, 1.0).as_dict() == {"speedup_cpu": 2.0,
                                                                    "speedup_wall": 1.0}


def test_initial_guess_at_a_start_violating_limits(problem):
    """Where some samples break the drive range (NaN IK rows) the guess stays finite and u
    bounds sigma_max^2 of J_p / L1 at the samples that are reachable."""
    poses = problem.workspace.samples(1)
    start = {"R-r": 0.1, "L1": 0.3, "L2": 0.7}
    assert sy.n_unassembled(problem, start, poses) == 0
    assert sy.evaluate_values(problem, start, poses).n_unreachable > 0
    nlp = sy.KinematicNLP(problem)
    w0 = nlp.initial_guess(start)
    assert np.isfinite(w0).all()
    np.testing.assert_allclose(nlp.design_vector.unscaled(w0), [0.1, 0.3, 0.7], rtol=1e-15)
    widths = [hi - lo for lo, hi in (sy.DEFAULT_BOUNDS[nm] for nm in ("R-r", "L1", "L2"))]
    np.testing.assert_allclose(w0[:3] * widths, [0.1, 0.3, 0.7], rtol=1e-15)
    poses = nlp.condition_poses
    assert sy.evaluate_values(problem, start, poses).n_unreachable > 0
    robot = Robot(sy.design_with(WU, start))
    joints = robot.ik(poses)
    ok = np.isfinite(joints).all(axis=1)
    sv = robot.singular_values(joints[ok]) / 0.3
    np.testing.assert_allclose(w0[3:][ok], 1.2 * sv[:, 0] ** 2, rtol=1e-12)


# --- the cycle (co-design) problem --------------------------------------------------------------

SMALL_CENTRE = ((0.0, 0.0, -0.8125),)


def test_design_path_coefficients_equal_the_dynamics_of_the_written_design():
    """Symbolic design values give the same A, B, C and limits as Dynamics of the design with
    those values written in (another geometry and gear ratio than the base's)."""
    from hybrid5.kinematics.dynamics import Dynamics, design_path_coefficients

    values = {"R-r": 0.12, "L1": 0.3, "L2": 0.65, "L3": 0.2, "gear": 31.0}
    other = sy.design_with(WU, values)
    robot = Robot(other)
    q = robot.ik(np.array([[0.05, 0.1, -0.8, 0.2, 0.3], [0.0, 0.0, -0.85, 0.0, 0.0]]))
    rng = np.random.default_rng(3)
    dq, ddq = rng.normal(size=q.shape), rng.normal(size=q.shape)
    ref = Dynamics(robot, jit=False).path_coefficients(q, dq, ddq)
    x = np.tile([[values[n] for n in sy.VARIABLES]], (2, 1)).T
    out = [np.asarray(v).T for v in design_path_coefficients(WU).map(2)(q.T, dq.T, ddq.T, x)]
    for got, want in zip(out[:3], (ref.A, ref.B, ref.C), strict=True):
        np.testing.assert_allclose(got, want, rtol=1e-12, atol=1e-13)
    np.testing.assert_allclose(out[3][0], other.drives.peak_torque, rtol=1e-15)
    np.testing.assert_allclose(out[4][0], other.drives.max_speed, rtol=1e-15)


def test_cycle_rows_are_the_verified_topp_rows():
    """The NLP's symbolic joint path (IK on symbolic geometry, q', q'' by jtimes) and torque
    rows equal JointPath + Dynamics.path_coefficients of the written design, both sides of the
    breakpoints included."""
    from hybrid5.kinematics.dynamics import Dynamics
    from hybrid5.optim.paths import JointPath, standard_cycle

    values = {"R-r": 0.15, "L1": 0.3, "L2": 0.7, "L3": 0.16, "gear": 40.0}
    other = sy.design_with(WU, values)
    robot = Robot(other)
    path = standard_cycle(SMALL_CENTRE[0])
    jp = JointPath(robot, path)
    s = np.union1d(np.linspace(0.0, path.length, 23), path.breakpoints)
    rng = np.random.default_rng(5)
    sd, acc = rng.uniform(0.1, 2.5, s.size), rng.uniform(-30.0, 30.0, s.size)
    rows = constraints.cycle_row_function(WU).map(s.size)
    dvec = np.tile([[values[n] for n in sy.VARIABLES]], (s.size, 1)).T
    for side in ("left", "right"):
        q, dq, ddq = jp.evaluate(s, side=side)
        c = Dynamics(robot, jit=False).path_coefficients(q, dq, ddq)
        want = np.hstack([(c.A * acc[:, None] + c.B * sd[:, None] ** 2 + c.C)
                          / other.drives.peak_torque, sd[:, None] * dq / other.drives.max_speed])
        X = [path(s, k, side=side).T for k in (0, 1, 2)]
        got = np.asarray(rows(*X, dvec, sd, acc)).T
        np.testing.assert_allclose(got, want, rtol=1e-10, atol=1e-12)


def test_one_sided_samples_are_the_path_at_both_ends_of_each_interval():
    """The cycle NLP samples each gridpoint once, twice only where the one-sided derivatives
    differ, and its columns give exactly the right-sided path at s_i and the left-sided at
    s_{i+1}."""
    from hybrid5.optim.paths import standard_cycle
    from hybrid5.optim.topp import make_grid

    path = standard_cycle(SMALL_CENTRE[0])
    s = make_grid(path, 60)
    samples, right, left = constraints.one_sided_samples(path, s)
    for order, columns in enumerate(samples):
        np.testing.assert_array_equal(columns[:, right].T, path(s[:-1], order, side="right"))
        np.testing.assert_array_equal(columns[:, left].T, path(s[1:], order, side="left"))
    interior = np.isin(s[1:-1], path.breakpoints)
    assert s.size < samples[0].shape[1] <= s.size + interior.sum()


def test_cycle_problem_bad_input():
    with pytest.raises(InvalidInputError, match=r"centres\[0\] = \(0.2, 0.0, -0.8\): the standard "
                       r"cycle there leaves the prescribed cylinder: its ends reach 0.3525 m"):
        sy.CycleProblem(WU, CYLINDER, centres=[(0.2, 0.0, -0.8)])
    with pytest.raises(InvalidInputError, match=r"its top z = -0\.685 m"):
        sy.CycleProblem(WU, CYLINDER, centres=[(0.0, 0.0, -0.71)])
    with pytest.raises(InvalidInputError, match=r"n_gridpoints = 5: expected an integer in \[10, 400\]"):
        sy.CycleProblem(WU, CYLINDER, n_gridpoints=5)
    with pytest.raises(InvalidInputError, match=r"needs radius >= 0\.1525 m"):
        sy.CycleProblem(WU, sy.PrescribedCylinder(0.1, 0.2, -0.7))
    with pytest.raises(InvalidInputError, match=r"unknown design variable\(s\) \['N'\]"):
        sy.CycleProblem(WU, CYLINDER, vary="L1,N")
    with pytest.raises(InvalidInputError, match=r"max_length = -1\.0 m"):
        sy.CycleProblem(WU, CYLINDER, max_length=-1.0)
    centres = sy.default_centres(CYLINDER)
    assert centres[0] == pytest.approx((0.0, 0.0, -0.8125))
    assert np.hypot(0.1525, centres[1][1]) == pytest.approx(0.3)
    assert centres[1][2] == pytest.approx(-0.9)


def test_designs_with_friction_are_refused_by_every_cycle_timer():
    """The standard-cycle time is twice the outward move only without friction: the synthesis
    (cycle_check, the cycle problem) and the cycle map refuse such a design alike."""
    from hybrid5.optim.cycle import CycleTimer
    from hybrid5.studies.cyclemap import CycleSolver

    data = WU.to_dict()
    data["drives"]["coulomb_friction"] = [0.3, 0.3, 0.3, 0.05, 0.05]
    rough = Design.from_dict(data, source="friction test")
    for make in (lambda: sy.cycle_check(rough, SMALL_CENTRE), lambda: CycleTimer(rough),
                 lambda: sy.CycleProblem(rough, CYLINDER, centres=SMALL_CENTRE),
                 lambda: CycleSolver(rough)):
        with pytest.raises(InvalidInputError, match="has friction: the return move B->A"):
            make()


def test_cylinder_keeps_its_former_name():
    assert sy.Cylinder is sy.PrescribedCylinder


@pytest.fixture(scope="module")
def small_cycle():
    pb = sy.CycleProblem(WU, CYLINDER, k_min=0.3, vary="L1,gear", centres=SMALL_CENTRE,
                         n_gridpoints=30)
    return pb, sy.solve_cycle(pb)


def test_cycle_optimum_is_the_discrete_optimum_and_agrees_with_the_verified_topp(small_cycle):
    from hybrid5.kinematics.dynamics import Dynamics
    from hybrid5.optim.paths import JointPath, standard_cycle
    from hybrid5.optim.topp import Limits, path_constraints

    pb, res = small_cycle
    assert res.status is Status.OPTIMAL
    assert res.cycle_time < res.start_cycle_time  # better than wu2017 on the same grid
    design = res.design
    robot = Robot(design)
    jp = JointPath(robot, standard_cycle(SMALL_CENTRE[0]))
    s, sd = res.profiles[0]
    # the NLP's profile meets the verified TOPP's own constraint rows on the same grid ...
    cons = path_constraints(jp, s, Limits.from_design(design), Dynamics(robot, jit=False))
    x = sd**2
    u = np.diff(x) / (2 * np.diff(s))
    assert cons.row_values(np.append(u, u[-1]), x)[:-1].max() <= 1.0 + 1e-7
    assert np.max(x / cons.xmax) <= 1.0 + 1e-7
    # ... and is at least as fast as TOPP-RA there (the NLP is the transcription's optimum)
    with pytest.warns(InaccurateSolutionWarning):  # unrefined on purpose: the coarse grid itself
        same = sy.cycle_check(design, SMALL_CENTRE, gridpoints=[s], refine=False)
    assert res.cycle_time <= same.cycle_time * (1 + 1e-7)
    # warn=False: the same result and status, no warning (the suite turns warnings into errors)
    quiet = sy.cycle_check(design, SMALL_CENTRE, gridpoints=[s], refine=False, warn=False)
    assert not quiet.verified
    assert quiet.results[0].status is Status.OPTIMAL_INACCURATE
    assert quiet.cycle_time == same.cycle_time
    # the verified, refined TOPP on a fine grid is faster: the interpolation scheme imposes
    # every row at both ends of an interval, conservative by O(spacing) (30 gridpoints here;
    # see test_cycle_nlp_agrees_with_the_fine_topp for the 1 % agreement)
    fine = sy.cycle_check(design, SMALL_CENTRE, n_gridpoints=500)
    assert fine.verified
    assert fine.cycle_time < res.cycle_time
    assert "joint speed beta" in res.binding
    assert sy.recheck(pb, design).passed


def test_no_gear_ratio_near_the_cycle_optimum_is_faster(small_cycle):
    """Brute force over the gear ratio around the optimum (L1 at the optimum), every design
    timed with TOPP-RA on the NLP's grid: none beats the NLP's time."""
    _, res = small_cycle
    s = res.profiles[0][0]
    times = []
    for gear in res.values["gear"] * np.linspace(0.9, 1.1, 9):
        design = sy.design_with(WU, {"L1": res.values["L1"], "gear": float(gear)})
        with pytest.warns(InaccurateSolutionWarning):
            times.append(sy.cycle_check(design, SMALL_CENTRE, gridpoints=[s],
                                        refine=False).cycle_time)
    assert res.cycle_time <= min(times) * (1 + 1e-7)


def test_infeasible_cycle_problem_is_reported_as_infeasible():
    pb = sy.CycleProblem(WU, sy.PrescribedCylinder(2.5, 0.2, -0.7), k_min=0.3, vary="L1,L2,gear",
                         bounds={"L1": (0.1, 0.6), "L2": (0.2, 1.0)}, n_gridpoints=10)
    with pytest.raises(InfeasibleError, match="none even assembles"):
        sy.solve_cycle(pb)


@pytest.mark.slow
def test_cycle_nlp_agrees_with_the_fine_topp():
    """At 100 gridpoints the NLP's cycle time is within 1 % of the verified TOPP's on 1000."""
    pb = sy.CycleProblem(WU, CYLINDER, k_min=0.3, vary="L1,gear", centres=SMALL_CENTRE,
                         n_gridpoints=100)
    res = sy.solve_cycle(pb)
    fine = sy.cycle_check(res.design, SMALL_CENTRE)
    assert fine.verified
    assert 0.0 < (res.cycle_time - fine.cycle_time) / fine.cycle_time < 0.01


def test_cycle_multistart_on_dask_finds_the_same_optimum(small_cycle):
    """Multi-start of the cycle problem on a Dask cluster: every start meets the kinematic
    constraints, and each converged run finds the fixture's optimum."""
    from hybrid5.studies import synthesis as study
    from hybrid5.studies.sweep import dask_client

    pb, res = small_cycle
    # worker processes, as in production: warnings.catch_warnings is not thread-safe
    with dask_client(n_workers=2) as client:
        ms = study.run_multistart(pb, 2, 0, client)
    assert ms.n_starts == 2
    assert ms.n_converged >= 1
    poses = pb.workspace.samples(1)
    for start in ms.starts:
        values = dict(zip(pb.vary, start, strict=True))
        assert sy.evaluate(sy.design_with(WU, values), poses, pb.k_min).feasible
    converged = np.isfinite(ms.objective)
    np.testing.assert_allclose(np.asarray(ms.objective)[converged], res.cycle_time, rtol=1e-6)
    assert ms.best.objective == pytest.approx(res.cycle_time, rel=1e-6)


# --- multipliers: the price of each bound and constraint ------------------------------------------


def test_kinematic_prices_match_finite_differences(optimum):
    """lam_p prices k_min, lam_x an imposed bound: each against the re-solved optimum."""
    mult = optimum.multipliers
    assert {p.name for p in mult.active} >= {"inverse condition >= 0.3", "drive_max margin >= 0"}
    assert "inverse condition >= 0.3" in optimum.active[-1]
    h = 1e-4
    up = sy.solve_kinematic(sy.KinematicProblem(WU, CYLINDER, k_min=0.3 + h))
    down = sy.solve_kinematic(sy.KinematicProblem(WU, CYLINDER, k_min=0.3 - h))
    fd = (up.objective - down.objective) / (2 * h)
    assert mult.price("inverse condition >= 0.3").sensitivity == pytest.approx(fd, rel=1e-3)
    # an upper bound on L2 below the optimum's 0.646 m becomes active, with the price of a bound
    cap = 0.62
    pb = sy.KinematicProblem(WU, CYLINDER, k_min=0.3, bounds={"L2": (0.2, cap)})
    res = sy.solve_kinematic(pb)
    price = res.multipliers.price(f"L2 <= {cap:g}")
    assert price.active
    assert price.sensitivity < 0
    assert [p.name for p in res.multipliers.active if p.kind == "bound"] == [f"L2 <= {cap:g}"]
    moved = [sy.solve_kinematic(sy.KinematicProblem(WU, CYLINDER, k_min=0.3,
                                                    bounds={"L2": (0.2, cap + d)})).objective
             for d in (h, -h)]
    assert price.sensitivity == pytest.approx((moved[0] - moved[1]) / (2 * h), rel=1e-3)
    # inactive bounds have no price
    assert all(p.sensitivity == pytest.approx(0.0, abs=1e-8) for p in res.multipliers.prices
               if p.kind == "bound" and not p.active)


def test_cycle_prices_of_a_bound_and_a_torque_limit():
    """The co-design on a coarse grid: an active gear bound and the price of a motion limit row
    (every torque row of theta1 scaled by 1 + d) against finite differences."""
    def solve(design, gear_hi):
        pb = sy.CycleProblem(design, CYLINDER, k_min=0.3, vary=("L1", "gear"),
                             bounds={"gear": (5.0, gear_hi)}, centres=SMALL_CENTRE,
                             n_gridpoints=12)
        return sy.solve_cycle(pb)

    res = solve(WU, 40.0)
    price = res.multipliers.price("gear <= 40")
    assert price.active
    assert price.sensitivity < 0
    h = 0.05
    fd = (solve(WU, 40.0 + h).cycle_time - solve(WU, 40.0 - h).cycle_time) / (2 * h)
    assert price.sensitivity == pytest.approx(fd, rel=2e-2)
    row = res.multipliers.price("joint torque theta1")
    assert row.kind == "limit"
    data = WU.to_dict()
    d = 1e-3
    times = []
    for sign in (1, -1):
        data["drives"]["motor_peak_torque"][0] = WU.drives.motor_peak_torque[0] * (1 + sign * d)
        times.append(solve(Design.from_dict(data), 40.0).cycle_time)
    assert row.sensitivity == pytest.approx((times[0] - times[1]) / (2 * d), rel=2e-2, abs=1e-6)


@pytest.mark.slow
def test_codesign_design_file_reproduces_the_cycle_time(tmp_path):
    """hybrid5 synth --problem cycle names the active bounds, and its design.toml gives the
    reported verified cycle time with hybrid5 topp --cycle --design at every centre (slow: the
    whole study with its rechecks; the report's design section has the fast variant)."""
    import json

    from typer.testing import CliRunner

    from hybrid5.studies.cli import app

    runner = CliRunner()
    out = tmp_path / "cyc"
    res = runner.invoke(app, ["synth", "--problem", "cycle", "--points", "0", "--gridpoints",
                              "15", "--check-gridpoints", "150", "--vary", "R-r,L1,gear",
                              "--out", str(out)], catch_exceptions=False)
    assert res.exit_code == 0, res.output
    assert "active bounds:" in res.output
    assert "d objective / d limit" in res.output
    summary = json.loads((out / "summary.json").read_text())
    assert summary["optimum"]["multipliers"]["active"]
    fine = summary["check"]["fine"]
    for centre, reported in zip(fine["centres"], fine["cycle_times"], strict=True):
        csv = tmp_path / "move.csv"
        res = runner.invoke(app, ["topp", "--cycle", "--design", str(out / "design.toml"),
                                  "--center", *map(str, centre), "--gridpoints", "150",
                                  "--out", str(csv)], catch_exceptions=False)
        assert res.exit_code == 0, res.output
        duration = json.loads(csv.with_suffix(".json").read_text())["duration_s"]
        assert 2 * duration == pytest.approx(reported, rel=1e-9)
