"""The trajectory commands' front door: topp and mintime write the trajectory format, torques
reads and writes it; outputs checked before work, sizes before allocation, implausible values
refused, option names in messages."""

from __future__ import annotations

import json
import time

import numpy as np
import pytest
from typer.testing import CliRunner

from hybrid5.studies.cli import app
from hybrid5.studies.trajectory_file import read_trajectory

#: A waypoint file with two waypoints 1 mm apart: both corners get smaller blends.
NEAR_DUPLICATES = ("x,y,z,alpha,beta\n-0.15,0,-0.85,0,0\n0,0,-0.85,0,0\n0.001,0.0005,-0.85,0,0\n"
                   "0.15,0.05,-0.85,0,0\n")


@pytest.fixture(scope="module")
def runner():
    return CliRunner()


@pytest.fixture(scope="module")
def cycle_file(tmp_path_factory, runner):
    """``hybrid5 topp --cycle --motor`` on 120 gridpoints: the file, its summary, the wall time."""
    folder = tmp_path_factory.mktemp("topp")
    out = folder / "cycle.csv"
    t0 = time.perf_counter()
    res = runner.invoke(app, ["topp", "--cycle", "--gridpoints", "120", "--motor", "--out",
                              str(out)])
    wall = time.perf_counter() - t0
    assert res.exit_code == 0, res.output
    return out, json.loads(out.with_suffix(".json").read_text()), wall


@pytest.mark.slow  # one topp solve and a dynamics build each (~15-30 s)
def test_topp_file_is_controller_ready(cycle_file, design):
    out, info, wall = cycle_file
    traj = read_trajectory(out, need=("q", "qd", "qdd", "tau", "motor"))
    k = np.arange(traj.t.shape[0])
    assert np.array_equal(traj.t, k / 1000.0)  # exactly uniform, t_k = k / rate
    assert traj.rate == 1000.0
    assert traj.t[-1] >= info["duration_s"] > traj.t[-2]
    np.testing.assert_allclose(traj.qd[-1], 0.0, atol=1e-9)  # the end held at rest
    np.testing.assert_array_equal(traj.qdd[-1], 0.0)
    meta = traj.metadata
    assert meta["design"] == "wu2017"
    assert meta["design_digest"] == design.digest == info["design_digest"]
    assert meta["limits"]["joint_torque"] == design.drives.peak_torque.tolist()
    assert meta["command"] == "hybrid5 topp"
    assert meta["options"]["gridpoints"] == 120
    np.testing.assert_array_equal(traj.motor.speed, traj.qd * design.drives.gear_ratio)
    assert info["samples"] == traj.t.shape[0]
    # the command's times: phases and a total that is the whole command, not a remainder
    times = info["times_s"]
    assert times["total"] >= times["setup"] + times["solve"] + times["sampling"]
    assert times["total"] <= wall
    assert times["solve"] >= info["stats"]["times_s"]["total"] * (1 - 1e-9)


@pytest.mark.slow  # one topp solve and a dynamics build each (~15-30 s)
def test_torques_reads_topp_file_without_loss(cycle_file, runner, tmp_path, design):
    out, _, _ = cycle_file
    again = tmp_path / "tau.csv"
    res = runner.invoke(app, ["torques", "--in", str(out), "--out", str(again), "--motor"])
    assert res.exit_code == 0, res.output
    first = read_trajectory(out, need=("q", "qd", "qdd", "tau", "motor"))
    second = read_trajectory(again, need=("q", "qd", "qdd", "tau", "motor"))
    for name in ("t", "q", "qd", "qdd"):
        assert np.array_equal(getattr(first, name), getattr(second, name)), name
    # the planner's torques and the ones recomputed from the file: one model, same numbers
    np.testing.assert_allclose(second.tau, first.tau, rtol=1e-12, atol=1e-12)
    np.testing.assert_allclose(second.motor.torque, second.tau / design.drives.gear_ratio,
                               rtol=1e-15)
    assert second.metadata["limits"] == first.metadata["limits"]
    assert second.metadata["command"] == "hybrid5 torques"
    assert "options" not in second.metadata
    # a file in the wrong unit is refused, naming the column
    wrong = tmp_path / "deg.csv"
    wrong.write_text(out.read_text().replace("theta2_rad", "theta2_deg"))
    res = runner.invoke(app, ["torques", "--in", str(wrong), "--out", str(tmp_path / "x.csv")])
    assert res.exit_code == 2
    assert "'theta2_deg'" in res.output
    assert "expected 'theta2_rad'" in res.output
    assert not (tmp_path / "x.csv").exists()


def _write_rows(path, rows):
    header = ["t_s", *(f"{n}_rad" for n in ("theta1", "theta2", "theta3", "alpha", "beta")),
              *(f"{n}_dot_rad_s" for n in ("theta1", "theta2", "theta3", "alpha", "beta")),
              *(f"{n}_ddot_rad_s2" for n in ("theta1", "theta2", "theta3", "alpha", "beta"))]
    path.write_text(",".join(header) + "\n" + "".join(",".join(repr(float(v)) for v in r) + "\n"
                                                      for r in rows))
    return path


def test_torques_refuses_implausible_motion_and_design(runner, tmp_path, design):
    rest = [0.0, 0.3, 0.3, 0.3, 0.0, 0.0] + [0.0] * 10
    src = _write_rows(tmp_path / "fast.csv", [rest, [0.001, 0.3, 0.3, 0.3, 0.0, 0.0, 1e308]
                                              + [0.0] * 9])
    out = tmp_path / "tau.csv"
    out.write_text("before")
    res = runner.invoke(app, ["torques", "--in", str(src), "--out", str(out)])
    assert res.exit_code == 2
    assert "theta1_dot = 1e+308 rad/s" in res.output
    assert f"plausible range +-{10 * design.drives.max_speed[0]:.6g} rad/s" in res.output
    assert out.read_text() == "before"
    heavy = tmp_path / "heavy.toml"  # refused by the design loader's plausible ranges
    heavy.write_text(design.to_toml().replace("platform_mass = 1.8", "platform_mass = 1e308"))
    src = _write_rows(tmp_path / "rest.csv", [rest, [0.001, *rest[1:]]])
    res = runner.invoke(app, ["torques", "--in", str(src), "--out", str(out), "--design",
                              str(heavy)])
    assert res.exit_code == 2
    assert "platform_mass = 1e+308 kg" in res.output
    assert "plausible range" in res.output
    assert out.read_text() == "before"


def test_outputs_checked_before_work_and_kept_on_late_failure(runner, tmp_path, monkeypatch):
    t0 = time.perf_counter()
    res = runner.invoke(app, ["topp", "--cycle", "--out", str(tmp_path / "a.csv"), "--summary",
                              str(tmp_path / "nofolder" / "s.json")])
    assert res.exit_code == 2
    assert "--summary" in res.output
    assert "does not exist" in res.output
    assert time.perf_counter() - t0 < 5.0  # refused before the solve (tens of seconds)
    assert list(tmp_path.iterdir()) == []
    res = runner.invoke(app, ["mintime", "--from", "-0.15", "0", "-0.85", "0", "0", "--to",
                              "0.15", "0", "-0.85", "0", "0", "--out", str(tmp_path),
                              "--intervals", "8"])
    assert res.exit_code == 2
    assert "is a folder" in res.output
    res = runner.invoke(app, ["torques", "--in", "x.csv", "--out", str(tmp_path / "n" / "t.csv")])
    assert res.exit_code == 2
    assert "--out" in res.output


@pytest.mark.slow  # one topp solve (~25 s)
def test_late_failure_keeps_both_targets(runner, tmp_path, monkeypatch):
    """A failure while writing the second file leaves both targets as they were."""
    import hybrid5.studies.cli.topp as topp_cli

    out, summary = tmp_path / "b.csv", tmp_path / "b.json"
    out.write_text("old csv")
    summary.write_text("old json")

    def full_disk(_):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(topp_cli, "json_text", full_disk)
    res = runner.invoke(app, ["topp", "--cycle", "--gridpoints", "60", "--out", str(out)])
    assert res.exit_code == 2
    assert "No space left" in res.output
    assert out.read_text() == "old csv"
    assert summary.read_text() == "old json"
    assert sorted(p.name for p in tmp_path.iterdir()) == ["b.csv", "b.json"]


def test_sizes_refused_before_allocating(runner, tmp_path):
    out = tmp_path / "a.csv"
    res = runner.invoke(app, ["topp", "--cycle", "--gridpoints", str(10**12), "--out", str(out)])
    assert res.exit_code == 2
    assert "--gridpoints 1000000000000: needs about" in res.output
    assert "GB of memory" in res.output
    for bad in ("0", "1", "-3"):
        res = runner.invoke(app, ["topp", "--cycle", "--gridpoints", bad, "--out", str(out)])
        assert res.exit_code == 2
        assert f"--gridpoints {bad}: must be >= 2" in res.output
    for bad in ("0", "-5", "inf", "nan"):
        res = runner.invoke(app, ["topp", "--cycle", "--rate", bad, "--out", str(out)])
        assert res.exit_code == 2
        assert "--rate" in res.output
    assert not out.exists()


@pytest.mark.slow  # one topp solve (~20 s)
def test_rate_beyond_the_machine_is_refused_after_the_solve(runner, tmp_path):
    out = tmp_path / "a.csv"
    res = runner.invoke(app, ["topp", "--cycle", "--gridpoints", "60", "--rate", "1e308",
                              "--out", str(out)])
    assert res.exit_code == 2
    assert "--rate 1e+308 Hz over" in res.output
    assert "needs about" in res.output
    assert not out.exists()


def test_mintime_names_the_option_and_exits_as_documented(runner, tmp_path):
    out = tmp_path / "a.csv"
    res = runner.invoke(app, ["mintime", "--from", "0", "0", "-2", "0", "0", "--to", "0.15", "0",
                              "-0.85", "0", "0", "--out", str(out)])
    assert res.exit_code == 2  # the help: 2 for unreachable poses
    assert "--from 0 0 -2 0 0: unreachable pose" in res.output
    assert "row 0" not in res.output
    res = runner.invoke(app, ["mintime", "--from", "-0.15", "0", "-0.85", "0", "0", "--to", "0",
                              "0", "-0.85", "2", "0", "--out", str(out)])
    assert res.exit_code == 2
    assert "--to 0 0 -0.85 2 0: unreachable pose: wrist: swing angle above alpha_max" in res.output
    help_text = runner.invoke(app, ["mintime", "--help"]).output
    assert "2 bad input (unreachable" in " ".join(help_text.split())
    assert not out.exists()


@pytest.mark.slow  # one topp solve and a dynamics build each (~15-30 s)
def test_shrunk_blends_are_reported(runner, tmp_path):
    wp = tmp_path / "wp.csv"
    wp.write_text(NEAR_DUPLICATES)
    out = tmp_path / "a.csv"
    res = runner.invoke(app, ["topp", "--waypoints", str(wp), "--gridpoints", "80", "--out",
                              str(out)])
    assert res.exit_code == 0, res.output
    assert "note: corner at waypoint 1: blend radius reduced from 0.01 to" in res.output
    info = json.loads(out.with_suffix(".json").read_text())
    assert info["blends_reduced"] == 2
    assert any("blend radius reduced" in n for n in info["path_notes"])


@pytest.mark.slow  # one IPOPT solve and two dynamics builds (~30 s)
def test_mintime_file_is_read_by_torques_without_loss(runner, tmp_path, design):
    out, again = tmp_path / "m.csv", tmp_path / "m_tau.csv"
    res = runner.invoke(app, ["mintime", "--from", "-0.1", "0", "-0.85", "0", "0", "--to", "0.1",
                              "0", "-0.85", "0", "0", "--intervals", "12", "--rate", "500",
                              "--out", str(out)])
    assert res.exit_code == 0, res.output
    traj = read_trajectory(out, need=("q", "qd", "qdd", "tau"))
    assert np.array_equal(traj.t, np.arange(traj.t.shape[0]) / 500.0)
    assert traj.metadata["command"] == "hybrid5 mintime"
    assert traj.metadata["design_digest"] == design.digest
    res = runner.invoke(app, ["torques", "--in", str(out), "--out", str(again)])
    assert res.exit_code == 0, res.output
    back = read_trajectory(again, need=("q", "qd", "qdd", "tau"))
    assert np.array_equal(back.q, traj.q)
    np.testing.assert_allclose(back.tau, traj.tau, rtol=1e-12, atol=1e-12)


@pytest.mark.slow  # one jerk-limited solve (~30 s)
def test_jerk_limited_file_holds_every_limit_to_a_tenth_of_a_percent(runner, tmp_path, design):
    from hybrid5.kinematics import Robot
    from hybrid5.kinematics.dynamics import Dynamics

    out = tmp_path / "j.csv"
    res = runner.invoke(app, ["topp", "--cycle", "--jerk-limited", "--rate", "5000", "--out",
                              str(out)])
    assert res.exit_code == 0, res.output
    traj = read_trajectory(out, need=("q", "qd", "qdd", "qddd", "tau"))
    tau = Dynamics(Robot(design)).inverse_dynamics(traj.q, traj.qd, traj.qdd)
    drives = design.drives
    assert np.abs(tau / drives.peak_torque).max() <= 1.001
    assert np.abs(traj.qd / drives.max_speed).max() <= 1.001
    assert np.abs(traj.qddd / drives.max_jerk).max() <= 1.001
    assert json.loads(out.with_suffix(".json").read_text())["verification"]["tol"] == 1e-3
