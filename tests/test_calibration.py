"""Calibration: the error model's Jacobian against finite differences, identifiability, pose
selection, and ``hybrid5 calibrate`` on simulated as-built robots and on bad measurement files."""

from __future__ import annotations

import re

import numpy as np
import pytest
from typer.testing import CliRunner

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.as_built import PARAMETER_NAMES
from hybrid5.optim.calibration import (
    calibrate,
    candidate_joints,
    identifiability,
    parameter_scales,
    parameter_vector,
    select_poses,
    tip_jacobian,
    tips,
)
from hybrid5.studies.calibration import measurement_csv, simulate_as_built, simulate_measurements
from hybrid5.studies.cli import app

NOISE = 1e-5  # 10 um tracker noise


@pytest.fixture(scope="module")
def poses(robot) -> np.ndarray:
    return candidate_joints(robot, 120, np.random.default_rng(11))


def _fd_jacobian(joints, v, step=1e-7):
    out = np.empty((joints.shape[0], 3, v.size))
    for k in range(v.size):
        up, down = v.copy(), v.copy()
        up[k] += step
        down[k] -= step
        out[:, :, k] = (tips(joints, up) - tips(joints, down)) / (2 * step)
    return out


def test_jacobian_matches_finite_differences(design, poses):
    v = parameter_vector(simulate_as_built(design, np.random.default_rng(1)))
    jac = tip_jacobian(poses, v)
    np.testing.assert_allclose(jac, _fd_jacobian(poses, v), rtol=0, atol=1e-7)


def test_identifiability_matches_the_finite_difference_rank(design, poses):
    v = parameter_vector(design)
    ident = identifiability(poses, v)
    fd = identifiability(poses, v, jacobian=_fd_jacobian(poses, v))
    scaled = _fd_jacobian(poses, v).reshape(-1, v.size) * parameter_scales()
    assert ident.rank == fd.rank == np.linalg.matrix_rank(scaled, tol=1e-6 * np.linalg.norm(scaled, 2))
    assert ident.identifiable == fd.identifiable
    assert ident.rank == 21
    # R_i and r_i act only through R_i - r_i; the roll offset not at all
    for i in (1, 2, 3):
        assert ident.combinations[f"platform_radius[{i}]"] == pytest.approx({f"base_radius[{i}]": -1.0})
    assert ident.combinations["encoder_offset[beta]"] == {}
    # a null direction moves no tool tip
    null = ident.null_space
    assert null.shape == (27, 6)
    assert np.abs(tip_jacobian(poses, v) @ null[:, 0]).max() < 1e-12
    assert "platform_radius[1]: acts as -1 base_radius[1]" in ident.text()


def test_d_optimal_poses_beat_random_ones_on_the_index(design, robot):
    rng = np.random.default_rng(5)
    pool = candidate_joints(robot, 400, rng)
    v = parameter_vector(design)
    ident = identifiability(pool, v)
    jac = tip_jacobian(pool, v)[:, :, ident.free_index] * parameter_scales()[ident.free_index]
    for criterion, index in (("D", "o1"), ("E", "o3")):
        chosen = select_poses(jac, 30, criterion=criterion)
        assert len(set(chosen.tolist())) == 30
        random = rng.choice(400, 30, replace=False)
        assert getattr(identifiability(pool[chosen], v), index) > \
            getattr(identifiability(pool[random], v), index)
    with pytest.raises(InvalidInputError, match="criterion = 'A'"):
        select_poses(jac, 3, criterion="A")


def _held_out(truth, fitted, test):
    miss = tips(test, parameter_vector(truth)) - tips(test, parameter_vector(fitted))
    norms = np.linalg.norm(miss, axis=1)
    return float(np.sqrt(np.mean(norms**2))), float(norms.max())


def _measure(design, seed, n=60):
    rng = np.random.default_rng(seed)
    truth = simulate_as_built(design, rng)
    joints = candidate_joints(Robot(design), n, rng)
    return truth, joints, simulate_measurements(truth, joints, NOISE, rng)


def test_calibrate_command_on_a_simulated_robot(design, robot, tmp_path):
    truth, joints, measured = _measure(design, 101)
    path = tmp_path / "measurements.csv"
    path.write_text("# simulated tracker, 10 um\n" + measurement_csv(joints, measured))
    out = tmp_path / "calibrated.toml"
    done = CliRunner().invoke(app, ["calibrate", "--in", str(path), "--out", str(out)])
    assert done.exit_code == 0, done.output
    assert "held-out (5-fold cross-validation)" in done.output
    fitted = Design.load(out)
    assert fitted.as_built is not None
    assert fitted.name == "wu2017-calibrated"
    test = candidate_joints(robot, 300, np.random.default_rng(102))
    before = _held_out(truth, design, test)
    after = _held_out(truth, fitted, test)
    assert before[0] > 1e-3  # about 2 mm before
    assert after[0] <= 0.03e-3
    assert after[1] <= 0.1e-3
    done = CliRunner().invoke(app, ["fk", "0.1", "0.2", "0.3", "0", "0", "--design", str(out)])
    assert done.exit_code == 0


@pytest.mark.parametrize("seed", [201, 202])
def test_calibration_on_more_random_robots(design, robot, seed):
    truth, joints, measured = _measure(design, seed)
    fit = calibrate(design, joints, measured, noise=NOISE)
    test = candidate_joints(robot, 300, np.random.default_rng(seed + 1000))
    rms, worst = _held_out(truth, fit.design, test)
    assert rms <= 0.03e-3
    assert worst <= 0.1e-3
    assert fit.rms_before > 1e-3
    assert not fit.outliers.any()
    assert fit.std_error.shape == (21,)
    assert np.all(fit.std_error > 0)
    assert fit.sigma == pytest.approx(NOISE, rel=0.3)
    # the estimates of the identifiable parameters fall near the truth within a few std errors
    free = [PARAMETER_NAMES.index(n) for n in fit.names if n.startswith(("L1", "encoder"))]
    truth_v = parameter_vector(truth)
    est = parameter_vector(fit.design)
    assert np.all(np.abs(est[free] - truth_v[free]) < 1e-4)


def test_gross_outlier_is_flagged_and_does_not_spoil_the_fit(design, robot):
    truth, joints, measured = _measure(design, 301)
    measured[7] += [0.004, -0.003, 0.002]
    measured[30] += [0.0, 0.0, 2e-4]  # a 0.2 mm slip: 20 noise standard deviations
    fit = calibrate(design, joints, measured, noise=NOISE)
    assert np.flatnonzero(fit.outliers).tolist() == [7, 30]
    rms, worst = _held_out(truth, fit.design, candidate_joints(robot, 200, np.random.default_rng(9)))
    assert rms <= 0.03e-3
    assert worst <= 0.1e-3


def _write(tmp_path, header, rows, name="m.csv"):
    path = tmp_path / name
    path.write_text(",".join(header) + "\n" + "\n".join(",".join(map(str, r)) for r in rows) + "\n")
    return path


HEADER = ["theta1", "theta2", "theta3", "alpha", "beta", "x", "y", "z"]


@pytest.mark.parametrize(("case", "message"), [
    ("missing", "column 'z' missing"),
    ("nan", "must be a finite number"),
    ("mm", "column 'x_mm' is in another unit"),
    ("unreachable", "measurement row 3: joints .* are not reachable by the nominal robot"),
    ("few", "10 poses: at least 21"),
])
def test_bad_measurement_files_exit_2(design, tmp_path, case, message):
    _, joints, measured = _measure(design, 401, n=30 if case != "few" else 10)
    rows = np.column_stack([joints, measured]).tolist()
    header = list(HEADER)
    if case == "missing":
        header, rows = header[:-1], [r[:-1] for r in rows]
    elif case == "nan":
        rows[4][6] = "nan"
    elif case == "mm":
        header[5] = "x_mm"
    elif case == "unreachable":
        rows[3][0] = 3.0  # drive angle beyond theta_max
    path = _write(tmp_path, header, rows)
    out = tmp_path / "out.toml"
    done = CliRunner().invoke(app, ["calibrate", "--in", str(path), "--out", str(out)])
    assert done.exit_code == 2, done.output
    assert re.search(message, done.output), done.output
    assert not out.exists()


def test_too_many_folds_for_the_poses_is_refused(design, tmp_path):
    _, joints, measured = _measure(design, 402, n=25)
    path = tmp_path / "m.csv"
    path.write_text(measurement_csv(joints, measured))
    done = CliRunner().invoke(app, ["calibrate", "--in", str(path), "--out", str(tmp_path / "o.toml")])
    assert done.exit_code == 2
    assert "5-fold cross-validation of 25 good poses fits on 20 poses" in done.output
    done = CliRunner().invoke(app, ["calibrate", "--in", str(path), "--out", str(tmp_path / "o.toml"),
                                    "--folds", "2"])
    assert done.exit_code == 2  # 12 poses per fit
    done = CliRunner().invoke(app, ["calibrate", "--in", str(path), "--out", str(tmp_path / "o.toml"),
                                    "--folds", "1"])
    assert "folds = 1" in done.output


def test_poses_that_cannot_identify_the_model_are_refused(design, robot):
    # 30 poses, all with the drive arms at one posture: the swing alone varies
    _, joints, measured = _measure(design, 403, n=30)
    joints[:, :3] = joints[0, :3]
    measured = tips(joints, parameter_vector(design))
    with pytest.raises(InvalidInputError, match=r"identify only \d+ of 21 parameter combinations"):
        calibrate(design, joints, measured, structural_rank=21)
    with pytest.raises(InvalidInputError, match="loss = 'l3'"):
        calibrate(design, joints, measured, loss="l3")


def test_measurements_that_do_not_fit_the_model_are_refused(design):
    _, joints, measured = _measure(design, 404, n=40)
    with pytest.raises(InvalidInputError, match=r"m \(median\) from the nominal model's"):
        calibrate(design, joints, measured * 1e3)  # in mm
    noisy = measured + np.random.default_rng(1).normal(0.0, 1e-4, measured.shape)
    with pytest.raises(InvalidInputError, match="times the stated tracker noise"):
        calibrate(design, joints, noisy, noise=NOISE)
    assert calibrate(design, joints, noisy, noise=1e-4).sigma == pytest.approx(1e-4, rel=0.3)


def test_planned_poses_feed_the_calibration(design, tmp_path):
    out = tmp_path / "poses.csv"
    done = CliRunner().invoke(app, ["calibration-poses", "--n", "30", "--candidates", "300",
                                    "--out", str(out)])
    assert done.exit_code == 0, done.output
    planned = np.loadtxt(out, delimiter=",", comments="#", skiprows=3)
    assert planned.shape == (30, 5)
    assert Robot(design).joint_reachability(planned).reachable.all()
    rng = np.random.default_rng(7)
    truth = simulate_as_built(design, rng)
    fit = calibrate(design, planned, simulate_measurements(truth, planned, NOISE, rng))
    test = candidate_joints(Robot(design), 200, rng)
    assert _held_out(truth, fit.design, test)[0] <= 0.03e-3
    bad = CliRunner().invoke(app, ["calibration-poses", "--n", "10", "--out", str(out)])
    assert bad.exit_code == 2
    assert "at least the 21 identifiable parameters" in bad.output


def test_output_folder_is_checked_before_work(tmp_path):
    done = CliRunner().invoke(app, ["calibrate", "--in", str(tmp_path / "none.csv"), "--out",
                                    str(tmp_path / "no" / "out.toml")])
    assert done.exit_code == 2
    assert "output folder" in done.output


def test_report_section_has_its_figures_data_and_numbers():
    from hybrid5.studies.report import ReportConfig, run_report

    (section,) = run_report(ReportConfig(quick=True), only=("calibration",)).sections
    assert section.title == "Calibration and tolerances"
    assert set(section.figures) == {"calibration_errors", "calibration_residuals", "tolerance_map",
                                    "tolerance_ranking"}
    assert section.data["calibrated"].as_built is not None
    assert "p95_error" in section.data["tolerance"]
    numbers = section.numbers.as_dict()
    assert numbers["rank"] == 21
    assert numbers["held_out_rms"] <= 0.03e-3 < 1e-3 < numbers["rms_before"]
