"""Closed-loop execution in MuJoCo (hybrid5.studies.execution, ``hybrid5 simulate``).

The standard-cycle TOPP trajectory (torque-limited: the drive arms ride their peak torques)
goes through the trajectory file format and is executed under computed torque plus PD at 1 kHz:
the issue's bounds (tool-tip error <= 0.5 mm during the motion, <= 0.05 mm 50 ms after it) are
asserted on the nominal plant; a +0.5 kg payload the controller does not know must make the
error larger, and the summary must say so. Saturation is counted against the commanded torques
themselves. Bad input exits 2 with the key, value and limit named.
"""

from __future__ import annotations

import numpy as np
import pytest
from typer.testing import CliRunner

from hybrid5.kinematics import Design, InvalidInputError
from hybrid5.studies.cli import app
from hybrid5.studies.execution import (
    ControllerConfig,
    EncoderConfig,
    MismatchConfig,
    SimulationConfig,
    simulate,
)
from hybrid5.studies.execution.video import gl_unavailable, render_frames, write_video
from hybrid5.studies.report_base import shared_dynamics
from hybrid5.studies.trajectory_file import Trajectory, read_trajectory, write_trajectory

NO_GL = gl_unavailable()


@pytest.fixture(scope="module")
def dyn(design):
    """The process's one compiled model of the design, as the command line uses it."""
    return shared_dynamics(design)


@pytest.fixture(scope="module")
def cycle_file(tmp_path_factory):
    """The issue's input: ``hybrid5 topp --cycle --out traj.csv`` (torque-only, 1 kHz)."""
    path = tmp_path_factory.mktemp("sim") / "traj.csv"
    res = CliRunner().invoke(app, ["topp", "--cycle", "--out", str(path)])
    assert res.exit_code == 0, res.output
    return path


@pytest.fixture(scope="module")
def nominal(cycle_file, design, dyn):
    return simulate(design, read_trajectory(cycle_file), dynamics=dyn)


def test_standard_cycle_meets_the_bounds(nominal, cycle_file, design):
    tr, ds = nominal.tracking, nominal.dataset
    assert nominal.success
    assert tr.law == "computed_torque"
    assert tr.rate_hz == 1000.0
    assert tr.timestep_s == 1e-4
    assert tr.motion_end_s == pytest.approx(read_trajectory(cycle_file).t[-1])
    assert tr.max_error_m <= 0.5e-3
    assert tr.settle_s == 0.05
    assert tr.settled_error_m <= 0.05e-3
    assert tr.rms_error_m <= tr.max_error_m
    assert tr.end_error_m <= tr.max_error_m
    # the error is measured, not assumed: MuJoCo's tip moves with the plan, off by a little
    assert np.ptp(ds["tip"].values[:, 0]) == pytest.approx(0.305, abs=1e-3)
    assert tr.max_error_m > 1e-7
    assert tr.max_loop_gap_m < 1e-6


def test_saturation_is_accounted(nominal, design):
    """The torque-limited plan asks for the drives' peak torques: the law clips, and the
    summary's saturation time and torque use come from the clipped commands."""
    ds, tr = nominal.dataset, nominal.tracking
    tau, sat = ds["tau"].values, ds["saturated"].values
    peak = design.drives.peak_torque
    assert (np.abs(tau) <= peak + 1e-12).all()
    assert sat.any(axis=1).sum() > 10
    np.testing.assert_allclose(np.abs(tau[sat]), np.broadcast_to(peak, tau.shape)[sat])
    assert tr.saturation_time_s == pytest.approx(sat.any(axis=1).sum() * 1e-3)
    np.testing.assert_allclose(tr.saturation_time_per_joint_s, sat.sum(axis=0) * 1e-3)
    np.testing.assert_allclose(tr.peak_torque_use, np.abs(tau).max(axis=0) / peak)
    assert max(tr.peak_torque_use[:3]) == pytest.approx(1.0)


def test_payload_mismatch_is_reported(nominal, cycle_file, design, dyn):
    heavy = simulate(design, read_trajectory(cycle_file),
                     SimulationConfig(mismatch=MismatchConfig(payload_mass=0.5)), dynamics=dyn)
    plant = Design.from_toml(heavy.dataset.attrs["plant"])
    assert plant.body.payload_mass == pytest.approx(design.body.payload_mass + 0.5)
    assert heavy.tracking.max_error_m > 10 * nominal.tracking.max_error_m
    assert heavy.tracking.settled_error_m > 10 * nominal.tracking.settled_error_m
    assert heavy.tracking.saturation_time_s > nominal.tracking.saturation_time_s
    summary = heavy.summary()
    assert summary["config"]["mismatch"]["payload_mass"] == 0.5
    assert summary["tracking"]["max_error_m"] == heavy.tracking.max_error_m


def test_encoders_and_plain_pd(cycle_file, design, dyn):
    """Encoder readings are rounded to 2 pi / (counts N) and noisy; plain PD tracks worse."""
    counts = 4096
    run = simulate(design, read_trajectory(cycle_file), SimulationConfig(
        encoder=EncoderConfig(counts_per_rev=counts), controller=ControllerConfig(law="pd"),
        hold_s=0.02, settle_s=0.01), dynamics=dyn)
    step = 2 * np.pi / (counts * design.drives.gear_ratio)
    readings = run.dataset["q_measured"].values
    np.testing.assert_allclose(readings / step, np.round(readings / step), atol=1e-6)
    assert np.abs(readings - run.dataset["q"].values).max() <= step.max() / 2 + 1e-15
    assert not run.dataset["tau_ff"].values.any()
    assert run.tracking.max_error_m > 1e-3  # no model: millimetres
    noisy = SimulationConfig(encoder=EncoderConfig(noise_rad=1e-5, seed=3), hold_s=0.02,
                             settle_s=0.01)
    a, b = (simulate(design, read_trajectory(cycle_file), noisy, dynamics=dyn) for _ in range(2))
    np.testing.assert_array_equal(a.dataset["tau"].values, b.dataset["tau"].values)  # seeded
    spread = (a.dataset["q_measured"] - a.dataset["q"]).values.std()
    assert spread == pytest.approx(1e-5, rel=0.1)


def test_config_validation():
    good = SimulationConfig.from_toml("hold_s = 0.2\n[controller]\nlaw = 'pd'\nrate_hz = 2000\n"
                                      "[mismatch]\nviscous_friction = [0.1, 0.1, 0.1, 0, 0]\n")
    assert good.controller.law == "pd"
    assert good.controller.timestep == pytest.approx(5e-5)
    assert good.mismatch.viscous_friction[0] == 0.1
    assert SimulationConfig.from_dict(good.as_dict()) == good
    for text, match in [
        ("[controller]\ngain = 3\n", r"\[controller\] unknown key\(s\) \['gain'\]"),
        ("[controller]\nbandwidth_hz = nan\n", r"bandwidth_hz = nan: must be a finite"),
        ("[mismatch]\npayload_mass = inf\n", r"payload_mass = inf: must be a finite"),
        ("[mismatch]\ncoulomb_friction = [1, 2]\n", r"coulomb_friction = \[1, 2\]: expected"),
        ("[encoder]\ncounts_per_rev = -1\n", r"counts_per_rev = -1: expected an integer >= 0"),
        ("settle_s = 0.3\n", r"settle_s = 0.3 s: must be <= hold_s = 0.1 s"),
        ("[controller]\nkp = [1, 1, 1, 1, 1]\n", "kp and kd: give both or neither"),
        ("speed = 1\n", r"unknown key\(s\) \['speed'\]"),
    ]:
        with pytest.raises(InvalidInputError, match=match):
            SimulationConfig.from_toml(text, source="sim.toml")
    design = Design.load("wu2017")
    with pytest.raises(InvalidInputError, match="removes more than"):
        MismatchConfig(payload_mass=-1.0).plant(design)
    plant = MismatchConfig(payload_mass=0.5, mass_scale=1.1, viscous_friction=0.3,
                           coulomb_friction=(1, 1, 1, 0, 0)).plant(design)
    assert plant.body.arm_mass == pytest.approx(1.1 * design.body.arm_mass)
    assert plant.body.tool_inertia_axial == pytest.approx(1.1 * design.body.tool_inertia_axial)
    assert plant.body.payload_mass == pytest.approx(1.1 * design.body.payload_mass + 0.5)
    assert plant.body.arm_com == design.body.arm_com
    np.testing.assert_array_equal(plant.drives.viscous_friction, [0.3] * 5)
    np.testing.assert_array_equal(plant.drives.coulomb_friction, [1, 1, 1, 0, 0])
    np.testing.assert_array_equal(plant.drives.rotor_inertia, design.drives.rotor_inertia)


def test_bad_trajectories(design, dyn, cycle_file):
    traj = read_trajectory(cycle_file)
    q = traj.q.copy()
    q[5, 0] = design.limits.theta_max + 0.1
    with pytest.raises(InvalidInputError, match=r"sample 5 \(t = 0.005 s\) is outside the "
                                                r"design's joint ranges.*theta_max"):
        simulate(design, Trajectory(traj.t, q, qd=traj.qd), dynamics=dyn)
    other = design.with_geometry(L2=0.72)
    with pytest.raises(InvalidInputError, match="planned for design 'wu2017'"):
        simulate(other, traj)
    with pytest.raises(InvalidInputError, match="dynamics: a model of design"):
        simulate(other, Trajectory(traj.t, traj.q, qd=traj.qd), dynamics=dyn)
    with pytest.raises(InvalidInputError, match="raise substeps to at least 2"):
        simulate(design, traj, SimulationConfig(controller=ControllerConfig(substeps=1)),
                 dynamics=dyn)


@pytest.mark.skipif(NO_GL is not None, reason=f"no offscreen OpenGL: {NO_GL}")
def test_video_frames_show_the_robot_and_path(nominal, tmp_path):
    start, middle = render_frames(nominal, [0.0, 0.09], width=160, height=120)
    assert start.shape == (120, 160, 3)
    assert start.dtype == np.uint8
    moved = np.abs(start.astype(int) - middle.astype(int)).sum(axis=2) > 30
    assert moved.mean() > 0.005  # the arms moved between the frames
    red = (start[..., 0] > 150) & (start[..., 1] < 80) & (start[..., 2] < 80)
    assert red.sum() > 20  # the planned path is drawn
    for name in ("run.gif", "run.mp4"):
        info = write_video(nominal, tmp_path / name, fps=10, slowdown=1.0, width=160,
                           height=120)
        assert info.frames == 3
        assert (tmp_path / name).stat().st_size > 1000
    from PIL import Image

    with Image.open(tmp_path / "run.gif") as gif:
        assert gif.n_frames == 3
        assert gif.size == (160, 120)
    with pytest.raises(InvalidInputError, match="even number"):
        next(render_frames(nominal, [0.0], width=161))


def test_cli_simulate(cycle_file, tmp_path):
    runner = CliRunner()
    out = tmp_path / "sim.csv"
    args = ["simulate", "--in", str(cycle_file), "--out", str(out), "--figure",
            str(tmp_path / "err.png"), "--hold", "0.06"]
    if NO_GL is None:
        args += ["--video", str(tmp_path / "sim.gif"), "--slowdown", "0.3"]
    res = runner.invoke(app, args)
    assert res.exit_code == 0, res.output
    assert "tool-tip error: max" in res.output
    sim = read_trajectory(out, need=("q", "qd", "tau"))
    assert sim.metadata["design"] == "wu2017"
    assert sim.rate == 1000.0
    header = next(line for line in out.read_text().splitlines() if not line.startswith("#"))
    assert header.endswith(",tau5_Nm,x_m,y_m,z_m")
    import json

    summary = json.loads(out.with_suffix(".json").read_text())
    assert summary["tracking"]["max_error_m"] <= 0.5e-3
    assert (tmp_path / "err.png").stat().st_size > 10_000
    # the options override the TOML
    (tmp_path / "sim.toml").write_text("hold_s = 0.06\n[mismatch]\npayload_mass = 0.5\n"
                                       "viscous_friction = 0.2\n")
    res = runner.invoke(app, ["simulate", "--in", str(cycle_file), "--out", str(out),
                              "--config", str(tmp_path / "sim.toml"), "--payload", "0.2"])
    assert res.exit_code == 0, res.output
    config = json.loads(out.with_suffix(".json").read_text())["config"]
    assert config["mismatch"]["payload_mass"] == 0.2
    assert config["mismatch"]["viscous_friction"] == [0.2] * 5
    assert config["hold_s"] == 0.06
    traj = read_trajectory(cycle_file)
    q = traj.q.copy()
    q[3:, 3] = 2.0  # the swing beyond alpha_max = 100 deg
    write_trajectory(tmp_path / "out_of_range.csv", Trajectory(traj.t, q, qd=traj.qd))
    for extra, match in [
        (["--in", str(tmp_path / "out_of_range.csv")], "sample 3 (t = 0.003 s) is outside the "
                                                       "design's joint ranges"),
        (["--law", "lqr"], "law = 'lqr': expected one of"),
        (["--bandwidth", "nan"], "'--bandwidth': 'nan': must be a finite number"),
        (["--config", str(tmp_path / "bad.toml")], "payload_mass = nan"),
        (["--frobnicate"], "No such option"),
        (["--video", str(tmp_path / "x.avi")], "expected a name ending in .mp4 or .gif"),
    ]:
        (tmp_path / "bad.toml").write_text("[mismatch]\npayload_mass = nan\n")
        target = tmp_path / "no.csv"
        res = runner.invoke(app, ["simulate", "--in", str(cycle_file), "--out", str(target),
                                  *extra])
        assert res.exit_code == 2, (extra, res.output)
        assert match in res.output, res.output
        assert not target.exists()


def test_report_section_is_registered_after_smoothness():
    from hybrid5.studies.report import SECTIONS

    keys = list(SECTIONS)
    assert keys.index("execution") == keys.index("smoothness") + 1


@pytest.mark.slow
def test_report_section_writes_its_files(tmp_path):
    from hybrid5.studies.report import ReportConfig, run_report, write_report

    report = run_report(ReportConfig(quick=True), only=("execution",))
    (section,) = report.sections
    n = section.numbers
    assert n.motions[:2] == ["torque only", "jerk-limited"]
    assert n.max_error_m[0] <= 0.5e-3
    assert n.settled_error_m[0] <= 0.05e-3
    assert n.max_error_m[1] < n.max_error_m[0] < n.max_error_m[2]  # jerk < torque < +payload
    assert set(section.figures) == ({"execution_tracking", "execution_still"} if n.still
                                    else {"execution_tracking"})
    md = write_report(report, tmp_path)
    assert "execution_tracking.png" in md.read_text()
    assert (tmp_path / "execution_torque_only.nc").is_file()


def test_divergence_raises(cycle_file, design, dyn, monkeypatch):
    """A state that blows up (here: made so after 50 steps) is a SolverError naming the time."""
    import mujoco

    from hybrid5.optim.status import SolverError, Status

    step, calls = mujoco.mj_step, []

    def blowing_up(m, data, nstep=1):
        step(m, data, nstep=nstep)
        calls.append(1)
        if len(calls) == 50:
            data.qvel[0] = np.inf

    monkeypatch.setattr(mujoco, "mj_step", blowing_up)
    with pytest.raises(SolverError, match=r"MuJoCo diverged before t = 0.05 s") as err:
        simulate(design, read_trajectory(cycle_file), dynamics=dyn)
    assert err.value.status is Status.NUMERICAL_ERROR
