"""Pareto fronts: dominance and its margin on known sets (two and three objectives), the
warm-started epsilon-constraint chains (radius, motor torque) against cold solves, the motor
torque's price against the chain's slope, and the study (IPOPT front on Dask with its NSGA-II
cross-check, two and three objectives)."""

from __future__ import annotations

import numpy as np
import pytest

from hybrid5.kinematics import Design
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.optim import synthesis as sy
from hybrid5.optim.synthesis import pareto as pf

WU = Design.load("wu2017")
SENSES = pf.objective_senses(("cycle_time", "workspace_radius"))


def test_non_dominated_and_margin_on_a_known_set():
    # (time, radius): minimise the time, maximise the radius
    F = np.array([[1.0, 0.3], [1.1, 0.4], [1.05, 0.3], [1.2, 0.35], [np.nan, 0.5]])
    assert pf.non_dominated(F, SENSES).tolist() == [True, True, False, False, False]
    P = np.array([[0.99, 0.302], [1.2, 0.5], [np.nan, 1.0]])
    m = pf.domination_margin(F[:2], P, SENSES)
    # (0.99, 0.302) dominates (1, 0.3) by min(1/0.99 - 1, 0.302/0.3 - 1) = 0.667 %
    assert m[0] == pytest.approx(min(1 / 0.99 - 1, 0.302 / 0.3 - 1), rel=1e-12)
    # nothing dominates (1.1, 0.4): the best is (1.2, 0.5), worse in time
    assert m[1] == pytest.approx(max(min(1.1 / 1.2 - 1, 0.5 / 0.4 - 1),
                                     min(1.1 / 0.99 - 1, 0.302 / 0.4 - 1)), rel=1e-12)
    assert m[1] < 0
    assert pf.domination_margin(F, np.full((1, 2), np.nan), SENSES).tolist() == [-np.inf] * 5
    with pytest.raises(InvalidInputError, match="objective 'speed'"):
        pf.objective_senses(("cycle_time", "speed"))


def test_three_objective_dominance_and_margin():
    """(time, radius, torque): a point better in two objectives and worse in the third is not
    dominated; the margin is the smallest of the three relative improvements."""
    senses = pf.objective_senses(("cycle_time", "workspace_radius", "motor_torque"))
    F = np.array([[1.0, 0.3, 3.0], [0.9, 0.3, 4.0], [1.0, 0.3, 3.5], [1.0, 0.31, 3.0]])
    assert pf.non_dominated(F, senses).tolist() == [False, True, False, True]
    P = np.array([[0.98, 0.303, 2.97]])
    m = pf.domination_margin(F[:1], P, senses)
    assert m[0] == pytest.approx(min(1 / 0.98 - 1, 0.303 / 0.3 - 1, 3.0 / 2.97 - 1), rel=1e-12)


def test_motor_torque_and_frequency_levels():
    """motor_torque replaces the arm motors' peak torque (joint-side limit N tau_m, the wrist
    untouched); first_frequency imposes min_frequency; a bad torque names the value."""
    pb = sy.CycleProblem(WU, sy.PrescribedCylinder(0.3, 0.2, -0.70), n_gridpoints=10)
    small = pf.level_problem(pb, "motor_torque", 2.0)
    drives = small.design.drives
    np.testing.assert_array_equal(drives.motor_peak_torque, [2.0, 2.0, 2.0, 0.95, 0.95])
    np.testing.assert_array_equal(drives.peak_torque[:3], 2.0 * WU.drives.gear_ratio[:3])
    assert pf.level_problem(pb, "first_frequency", 25.0).min_frequency == 25.0
    both = pf.imposed_problem(pb, {"workspace_radius": 0.35, "motor_torque": 2.0})
    assert (both.workspace.radius, both.design.drives.motor_peak_torque[0]) == (0.35, 2.0)
    with pytest.raises(InvalidInputError, match=r"motor_torque = -1\.0 N\*m: must be > 0"):
        pf.level_problem(pb, "motor_torque", -1.0)


def test_motor_torque_chain_is_warm_slower_for_smaller_motors_and_priced():
    """A chain down the arm motors' torque, warm-started: each level reaches the cold solve's
    optimum, a smaller motor is slower, and the slope dT/dtau_m between two close levels
    matches the torque rows' price (d T / d(limit scale), per +100 %: the three arm rows'
    prices sum to tau_m dT/dtau_m, since scaling tau_m scales the three limits)."""
    pb = sy.CycleProblem(WU, sy.PrescribedCylinder(0.3, 0.2, -0.70), vary=("R-r", "L1", "gear"),
                         n_gridpoints=10)
    tau, h = 3.0, 0.03
    chain = pf.epsilon_chain(pb, "motor_torque", [tau + h, tau, tau - h], keep_results=True)
    assert [p.success for p in chain] == [True] * 3
    assert [p.warm for p in chain] == [False, True, True]
    assert [p.motor_torque for p in chain] == [tau + h, tau, tau - h]
    cold = sy.solve_cycle(pf.level_problem(pb, "motor_torque", tau))
    assert chain[1].cycle_time == pytest.approx(cold.cycle_time, rel=1e-6)
    assert chain[0].cycle_time < chain[1].cycle_time < chain[2].cycle_time
    slope = (chain[0].cycle_time - chain[2].cycle_time) / (2 * h)
    price = sum(q.sensitivity for q in chain[1].result.multipliers.prices
                if q.name in ("joint torque theta1", "joint torque theta2", "joint torque theta3"))
    assert price / tau == pytest.approx(slope, rel=2e-3)


def test_level_problem_moves_the_cylinder_and_its_centres():
    pb = sy.CycleProblem(WU, sy.PrescribedCylinder(0.3, 0.2, -0.70), n_gridpoints=10)
    wide = pf.level_problem(pb, "workspace_radius", 0.4)
    assert wide.workspace.radius == 0.4
    assert wide.workspace.z_top == -0.70
    assert wide.centres == sy.default_centres(wide.workspace)
    assert pf.level_problem(pb, "length", 0.95).max_length == 0.95
    with pytest.raises(InvalidInputError, match="cycle_time is the NLP's objective"):
        pf.level_problem(pb, "cycle_time", 0.3)


def test_warm_chain_agrees_with_cold_solves_and_is_monotone():
    """Each level warm-started from its neighbour (primal and dual) reaches the cold solve's
    optimum; a wider cylinder is never faster."""
    pb = sy.CycleProblem(WU, sy.PrescribedCylinder(0.3, 0.2, -0.70), vary=("R-r", "L1", "gear"),
                         n_gridpoints=10)
    chain = pf.epsilon_chain(pb, "workspace_radius", [0.3, 0.32], keep_results=True)
    assert [p.success for p in chain] == [True, True]
    assert [p.warm for p in chain] == [False, True]
    cold = sy.solve_cycle(pf.level_problem(pb, "workspace_radius", 0.32))
    assert chain[1].cycle_time == pytest.approx(cold.cycle_time, rel=1e-6)
    assert chain[1].cycle_time >= chain[0].cycle_time * (1 - 1e-9)
    # the numpy judge confirms the wider cylinder for the warm optimum
    wide = pf.level_problem(pb, "workspace_radius", 0.32)
    assert sy.evaluate(chain[1].result.design, wide.workspace.samples(1), 0.3).feasible
    assert chain[1].iterations < cold.stats.iterations


@pytest.mark.slow
def test_frequency_constraint_binds_on_the_front():
    """min_frequency above the unconstrained optimum's first frequency: every level's optimum
    has f_1 >= f_min by numpy's Stiffness (it binds: within 0.1 %), and costs cycle time."""
    from hybrid5.kinematics import Robot
    from hybrid5.kinematics.stiffness import Stiffness

    def chain(f_min):
        pb = sy.CycleProblem(WU, sy.PrescribedCylinder(0.3, 0.2, -0.70),
                             vary=("R-r", "L1", "gear"), n_gridpoints=10, min_frequency=f_min)
        return pb, pf.epsilon_chain(pb, "workspace_radius", [0.3, 0.32], keep_results=True)

    def first(pb, p):
        robot = Robot(p.result.design)
        poses = pf.level_problem(pb, "workspace_radius", p.level).workspace.samples(1)
        return Stiffness(robot).frequencies(robot.ik(poses))[:, 0].min()

    free_pb, free = chain(None)
    f_min = 1.05 * max(first(free_pb, p) for p in free)
    pb, held = chain(f_min)
    assert [p.success for p in held] == [True, True]
    for p, q in zip(held, free, strict=True):
        assert f_min * (1 - 1e-6) <= first(pb, p) <= f_min * 1.001
        assert p.cycle_time >= q.cycle_time * (1 - 1e-9)


def test_config_refuses_bad_objectives():
    from hybrid5.studies.pareto import ParetoConfig

    with pytest.raises(InvalidInputError, match="expected cycle_time and one or two distinct"):
        ParetoConfig(objectives=("workspace_radius", "cycle_time"))
    with pytest.raises(InvalidInputError, match="expected cycle_time and one or two distinct"):
        ParetoConfig(objectives=("cycle_time", "length", "length"))
    with pytest.raises(InvalidInputError, match="levels2 = "):
        ParetoConfig(levels2=(1.0, 2.0))
    with pytest.raises(InvalidInputError, match="min_frequency = 20 Hz with the objective"):
        ParetoConfig(objectives=("cycle_time", "first_frequency"), min_frequency=20)
    with pytest.raises(InvalidInputError, match="levels"):
        ParetoConfig(levels=(0.3,))
    with pytest.raises(InvalidInputError, match="population_gridpoints = 5"):
        ParetoConfig(population_gridpoints=5)
    with pytest.raises(InvalidInputError, match=r"min_frequency = -3\.0 Hz: must be > 0"):
        ParetoConfig(min_frequency=-3.0).problem()


def _check_study(study, tmp_path, n_min, objectives=("cycle_time", "workspace_radius")):
    from hybrid5.studies.cli.common import write_atomic
    from hybrid5.studies.pareto import write_pareto

    assert len(study.front) >= n_min
    F = study.front_objectives(timed=False)
    assert pf.non_dominated(F, pf.objective_senses(objectives)).all()
    assert study.passed, f"largest domination {np.max(study.margin):.4%}"
    paths = write_pareto(study, tmp_path, write=write_atomic)
    for i, p in enumerate(study.front):
        design = Design.load(tmp_path / "designs" / f"front-{i:02d}.toml")
        assert pytest.approx(p.values["L1"], rel=1e-12) == design.geometry.L1
    import xarray as xr

    with xr.open_dataset(paths["front_nc"]) as ds:
        np.testing.assert_allclose(ds["cycle_time_nlp"].values, F[:, 0])
    assert paths["plot"].stat().st_size > 0


def test_small_three_objective_front_with_its_population_cross_check(tmp_path):
    """A 2 x 2 grid (radius x motor torque) on 2 Dask workers, NSGA-II (tiny) on the same
    cluster: the plumbing of three objectives (the two-objective front is the slow test's)."""
    from hybrid5.studies.pareto import ParetoConfig, run_pareto

    objectives = ("cycle_time", "workspace_radius", "motor_torque")
    config = ParetoConfig(objectives=objectives, levels=(0.3, 0.32), levels2=(3.0, 3.8),
                          vary=("R-r", "L1", "gear"), n_gridpoints=10, evaluation_gridpoints=40,
                          population=4, generations=1)
    study = run_pareto(config)
    assert {tuple(p.imposed.values()) for p in study.levels} == {
        (a, b) for a in (0.3, 0.32) for b in (3.0, 3.8)}
    F = study.front_objectives(timed=False)
    assert F.shape == (len(study.front), 3)
    # a larger motor is faster at each radius, so all four grid points are non-dominated
    _check_study(study, tmp_path, 4, objectives)
    for i, p in enumerate(study.front):
        design = Design.load(tmp_path / "designs" / f"front-{i:02d}.toml")
        assert design.drives.motor_peak_torque[0] == p.imposed["motor_torque"]
    assert study.population["seeded"].sum() >= 2


@pytest.mark.slow
def test_first_frequency_front_holds_and_binds_its_levels(tmp_path):
    """cycle_time against first_frequency: every front design's f1 (numpy Stiffness) is at least
    its level and, above the free optimum's f1, equal to it (it binds); a stiffer design is
    slower."""
    from hybrid5.studies.pareto import ParetoConfig, run_pareto

    objectives = ("cycle_time", "first_frequency")
    config = ParetoConfig(objectives=objectives, levels=(24.0, 26.0), vary=("R-r", "L1", "gear"),
                          n_gridpoints=10, evaluation_gridpoints=40, population=4, generations=1)
    study = run_pareto(config)
    assert [p.success for p in study.levels] == [True, True]
    for p in study.levels:
        assert p.level * (1 - 1e-6) <= p.first_frequency <= p.level * 1.001
    assert study.levels[1].cycle_time > study.levels[0].cycle_time
    _check_study(study, tmp_path, 2, objectives)


@pytest.mark.slow
def test_default_front_has_30_designs_undominated_by_nsga2(tmp_path):
    """The issue's front: >= 30 non-dominated designs for (cycle time, radius), no IPOPT point
    dominated by more than 0.5 % by NSGA-II's population (all timed by the verified TOPP); the
    defaults (32 x 6) took 4 min wall on 2 workers here (docs/pareto.md)."""
    from hybrid5.studies.pareto import ParetoConfig, run_pareto

    _check_study(run_pareto(ParetoConfig()), tmp_path, 30)


def test_report_section_names_the_active_bounds_and_writes_the_codesign(tmp_path):
    """The quick report's design section: active bounds named, the co-design's own design file
    written, and that file gives the reported cycle time."""
    import json

    from hybrid5.studies.report import ReportConfig, run_report, write_report

    report = run_report(ReportConfig(quick=True), only=("design",))
    text = write_report(report, tmp_path).read_text()
    assert "Active design bounds:" in text
    assert "codesign_design.toml" in text
    numbers = json.loads((tmp_path / "summary.json").read_text())["sections"]["design"]["numbers"]
    assert numbers["codesign_active"]
    # hybrid5 topp --cycle --design on the written file gives half the reported cycle time
    from typer.testing import CliRunner

    from hybrid5.studies.cli import app

    csv = tmp_path / "move.csv"
    done = CliRunner().invoke(app, ["topp", "--cycle", "--design",
                                    str(tmp_path / "codesign_design.toml"), "--center", "0", "0",
                                    "-0.8125", "--gridpoints", str(sy.CYCLE_CHECK_GRIDPOINTS),
                                    "--out", str(csv)], catch_exceptions=False)
    assert done.exit_code == 0, done.output
    duration = json.loads(csv.with_suffix(".json").read_text())["duration_s"]
    assert 2 * duration == pytest.approx(numbers["codesign_cycle_time_s"], rel=1e-9)
    assert (tmp_path / "design_payload.png").stat().st_size > 10_000


def test_cli_refuses_bad_input_before_any_work(tmp_path):
    from typer.testing import CliRunner

    from hybrid5.studies.cli import app

    runner = CliRunner()
    out = tmp_path / "front"
    for args, message in ((["--objectives", "cycle_time,torque"], "objective 'torque'"),
                          (["--objectives", "cycle_time,workspace_radius,length,motor_torque"],
                           "expected cycle_time and one or two distinct"),
                          (["--objectives", "cycle_time,first_frequency", "--f-min", "20"],
                           "min_frequency = 20.0 Hz with the objective first_frequency"),
                          (["--levels2", "1:2:3"], "levels2 = "),
                          (["--objectives", "cycle_time,motor_torque", "--levels", "-1,2"],
                           "levels = (-1.0, 2.0)"),
                          (["--levels", "0.2:0.3:x"], "--levels"),
                          (["--f-min", "0"], "min_frequency = 0.0 Hz")):
        done = runner.invoke(app, ["pareto", *args, "--out", str(out)])
        assert done.exit_code == 2, done.output
        assert message in done.output
    assert not out.exists()
