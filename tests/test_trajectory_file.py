"""Trajectory CSV files (hybrid5.studies.trajectory_file): round trip, former format, units,
metadata, uniform sampling, motor side, hostile input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from hybrid5.kinematics import Design
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.optim.timing import sample_times
from hybrid5.studies.trajectory_file import (
    FORMAT,
    JOINT_NAMES,
    Trajectory,
    TrajectoryFileError,
    column_names,
    motor_side,
    read_trajectory,
    write_trajectory,
)


def _trajectory(n=7, rate=1000.0, seed=3, jerk=False, tau=True) -> Trajectory:
    rng = np.random.default_rng(seed)
    t = np.arange(n) / rate
    block = [rng.normal(size=(n, 5)) * s for s in (0.5, 3.0, 40.0, 900.0, 20.0)]
    return Trajectory(t, block[0], block[1], block[2], block[3] if jerk else None,
                      block[4] if tau else None)


def _arrays(traj: Trajectory) -> dict:
    out = {k: getattr(traj, k) for k in ("t", "q", "qd", "qdd", "qddd", "tau")}
    if traj.motor is not None:
        out.update({f"motor.{k}": getattr(traj.motor, k) for k in ("angle", "speed", "torque")})
    return out


def test_round_trip_is_bit_exact_with_metadata(tmp_path, design):
    traj = _trajectory(n=11, jerk=True)
    path = write_trajectory(tmp_path / "a.csv", traj, design=design,
                            metadata={"limits": {"torque_Nm": [1.5, 2.0]}, "command": "x y"})
    back = read_trajectory(path, need=("q", "qd", "qdd", "qddd", "tau"))
    for name, value in _arrays(traj).items():
        if value is None:
            assert _arrays(back)[name] is None
        else:
            assert np.array_equal(_arrays(back)[name], value), name  # repr floats: bit exact
    meta = back.metadata
    assert meta["format"] == FORMAT
    assert meta["generator"].startswith("hybrid5 ")
    assert meta["design"] == "wu2017"
    assert meta["design_digest"] == design.digest
    assert meta["rate_hz"] == 1000.0
    assert back.rate == 1000.0
    assert meta["limits"] == {"torque_Nm": [1.5, 2.0]}
    assert meta["command"] == "x y"
    lines = path.read_text().splitlines()
    assert [ln.split(":")[0] for ln in lines[:7]] == [
        "# format", "# generator", "# design", "# design_digest", "# rate_hz", "# limits",
        "# command"]
    header = lines[7].split(",")
    assert header[:7] == ["t_s", "theta1_rad", "theta2_rad", "theta3_rad", "alpha_rad",
                          "beta_rad", "theta1_dot_rad_s"]
    assert "theta1_ddot_rad_s2" in header
    assert "beta_dddot_rad_s3" in header
    assert header[-5:] == [f"tau{j}_Nm" for j in range(1, 6)]
    # a file read and written again is the same file
    again = write_trajectory(tmp_path / "b.csv", back)
    assert again.read_text() == path.read_text()


def test_former_format_is_read(tmp_path):
    traj = _trajectory(n=5, jerk=True)
    names = ["t"] + [f"{k}{j}" for k in ("q", "qd", "qdd", "tau", "qddd") for j in range(1, 6)]
    data = np.column_stack([traj.t, traj.q, traj.qd, traj.qdd, traj.tau, traj.qddd])
    path = tmp_path / "old.csv"
    path.write_text(",".join(names) + "\n" + "".join(",".join(repr(v) for v in row) + "\n"
                                                     for row in data.tolist()))
    back = read_trajectory(path, need=("q", "qd", "qdd", "tau", "qddd"))
    for name in ("t", "q", "qd", "qdd", "qddd", "tau"):
        assert np.array_equal(getattr(back, name), getattr(traj, name)), name
    assert back.metadata == {}
    assert back.rate == 1000.0
    # bare new names (SI by convention), other columns ignored, any order, any case
    cols = ["theta1", "extra", "T_S", *column_names("q")[1:], *column_names("qd"),
            *column_names("qdd")]
    data = np.column_stack([traj.q[:, 0], np.zeros(5), traj.t, traj.q[:, 1:], traj.qd, traj.qdd])
    path.write_text(",".join(cols) + "\n" + "".join(",".join(repr(v) for v in row) + "\n"
                                                    for row in data.tolist()))
    back = read_trajectory(path)
    assert np.array_equal(back.q, traj.q)
    assert back.tau is None


def _write_table(path, header, rows, meta=""):
    path.write_text(meta + ",".join(header) + "\n"
                    + "".join(",".join(str(v) for v in r) + "\n" for r in rows))
    return path


@pytest.mark.parametrize(("rename", "needle"), [
    (("theta1_rad", "theta1_deg"), r"column 'theta1_deg' .*expected 'theta1_rad' \(rad, SI\)"),
    (("t_s", "t_ms"), r"column 't_ms' .*expected 't_s' \(s, SI\)"),
    (("alpha_dot_rad_s", "alpha_dot_deg_s"), r"'alpha_dot_deg_s' .*'alpha_dot_rad_s'"),
    (("tau3_Nm", "tau3_Nmm"), r"'tau3_Nmm' .*expected 'tau3_Nm' \(N m, SI\)"),
])
def test_wrong_unit_is_an_error_naming_file_and_column(tmp_path, rename, needle):
    path = write_trajectory(tmp_path / "a.csv", _trajectory())
    path.write_text(path.read_text().replace(*rename))
    with pytest.raises(TrajectoryFileError, match=needle) as info:
        read_trajectory(path)
    assert str(path) in str(info.value)


def test_missing_columns_and_need(tmp_path):
    path = write_trajectory(tmp_path / "a.csv", _trajectory(tau=False))
    with pytest.raises(TrajectoryFileError, match=r"missing column\(s\) \['tau1_Nm'.*\(needed\)"):
        read_trajectory(path, need=("q", "qd", "qdd", "tau"))
    text = path.read_text().replace(",beta_ddot_rad_s2", ",other")
    path.write_text(text)
    with pytest.raises(TrajectoryFileError, match=r"missing column\(s\) \['beta_ddot_rad_s2'\]"):
        read_trajectory(path)
    with pytest.raises(TrajectoryFileError, match=r"\['beta_ddot_rad_s2'\] \(the others of"):
        read_trajectory(path, need=("q",))  # an incomplete group is an error even if not needed
    _write_table(tmp_path / "b.csv", column_names("q"), [[0.0] * 5])
    with pytest.raises(TrajectoryFileError, match="missing column 't_s'"):
        read_trajectory(tmp_path / "b.csv", need=("q",))
    with pytest.raises(InvalidInputError, match="unknown quantity"):
        read_trajectory(path, need=("acceleration",))


def test_incomplete_group_not_needed_is_still_an_error(tmp_path):
    header = ["t_s", *column_names("q"), "tau1_Nm"]
    path = _write_table(tmp_path / "a.csv", header, [[0.0] * 7])
    with pytest.raises(TrajectoryFileError, match=r"missing column\(s\) \['tau2_Nm'.*others of"):
        read_trajectory(path, need=("q",))


@pytest.mark.parametrize(("mutate", "needle"), [
    (lambda s: s.replace("0.0,", "nan,", 1), r"line \d+, column 't_s': 'nan' is not a finite"),
    (lambda s: s.rsplit("\n", 2)[0] + "\n1e400" + ",0" * 15 + "\n",
     r"column 't_s': '1e400' is not a finite"),
    (lambda s: s.rsplit("\n", 2)[0] + "\n0.5,abc" + ",0" * 14 + "\n",
     r"column 'theta1_rad': 'abc' is not a finite"),
    (lambda s: s.rsplit("\n", 2)[0] + "\n0.5,1\n", r"line \d+: 2 field\(s\), the header"),
    (lambda s: s.rsplit("\n", 2)[0] + '\n0.5,"1\n', r"malformed CSV"),
    (lambda s: "# format: \"other 2\"\n" + s, r"format = 'other 2'"),
    (lambda s: "# rate: [1,\n" + s, r"metadata 'rate' = '\[1,': not a JSON value"),
    (lambda s: "# just a comment\n" + s, r"expected '# key: <JSON value>'"),
    (lambda s: s.split("\n")[0] + "\n", r"no data line"),
    (lambda s: "", r"no header line"),
    (lambda s: s.replace("theta2_rad", "q1"), r"column 'theta1_rad' given twice"),
    (lambda s: s.replace("\n0.002,", "\n0.001,"), r"t_s = 0.001 after 0.001: .*strictly"),
])
def test_hostile_files_are_clear_errors(tmp_path, mutate, needle):
    path = write_trajectory(tmp_path / "a.csv", _trajectory(tau=False))
    body = "\n".join(ln for ln in path.read_text().split("\n") if not ln.startswith("#"))
    path.write_text(mutate(body))
    with pytest.raises(TrajectoryFileError, match=needle) as info:
        read_trajectory(path)
    assert str(path) in str(info.value)


def test_binary_and_non_utf8_files(tmp_path):
    path = tmp_path / "a.csv"
    path.write_bytes(b"\x89PNG\r\n\x1a\n\x00\x00\x00\rIHDR")
    with pytest.raises(TrajectoryFileError, match="binary data"):
        read_trajectory(path)
    path.write_bytes("t_s,theta1_rad\n0,\xe9\n".encode("latin-1"))
    with pytest.raises(TrajectoryFileError, match="not UTF-8 text"):
        read_trajectory(path)


def test_rate_metadata_must_match_the_times(tmp_path):
    path = write_trajectory(tmp_path / "a.csv", _trajectory())
    path.write_text(path.read_text().replace("# rate_hz: 1000.0", "# rate_hz: 500.0"))
    with pytest.raises(TrajectoryFileError, match=r"rate_hz = 500.0 but the times"):
        read_trajectory(path)
    uneven = _trajectory()
    t = uneven.t.copy()
    t[-1] += 0.3e-3  # the former last sample: off the grid
    path = write_trajectory(tmp_path / "b.csv", Trajectory(t, uneven.q))
    back = read_trajectory(path, need=("q",))
    assert back.rate is None
    assert "rate_hz" not in back.metadata


@pytest.mark.parametrize("rate", [1000.0, 250.0, 4000.0, 333.0])
@pytest.mark.parametrize("duration", [0.0, 0.3071, 0.5, 1e-4, 1.2345678])
def test_sample_times_are_exactly_uniform_and_cover_the_motion(rate, duration):
    t = sample_times(duration, rate)
    k = np.arange(t.shape[0])
    assert np.array_equal(t, k / rate)  # t_k = k / rate, bit for bit
    assert t[-1] >= duration - 1e-9 / rate
    assert t[-1] - duration < 1.0 / rate
    assert t.shape[0] == 1 or t[-2] < duration
    assert Trajectory(t, np.zeros((t.shape[0], 5))).rate == (rate if t.shape[0] > 1 else None)


def test_motor_columns_follow_the_gear_ratios(tmp_path, design):
    traj = _trajectory()
    path = write_trajectory(tmp_path / "m.csv", traj, design=design, motor=True)
    header = next(ln for ln in path.read_text().splitlines() if not ln.startswith("#"))
    assert {"motor1_angle_rad", "motor5_speed_rad_s", "motor3_torque_Nm"} <= set(header.split(","))
    back = read_trajectory(path, need=("q", "qd", "tau", "motor"))
    n = design.drives.gear_ratio
    np.testing.assert_array_equal(back.motor.angle, traj.q * n)
    np.testing.assert_array_equal(back.motor.speed, traj.qd * n)
    np.testing.assert_array_equal(back.motor.torque, traj.tau / n)
    # independent check: the motor torque limit seen from the joint is the joint torque limit
    peak = motor_side(np.zeros(5), np.zeros(5), design.drives.peak_torque, design.drives)
    np.testing.assert_allclose(peak.torque, design.drives.motor_peak_torque, rtol=1e-15)
    # a design with other gears gives other motor columns, and its own digest
    data = design.to_dict()
    data["drives"]["gear_ratio"] = [2.0 * g for g in data["drives"]["gear_ratio"]]
    other = Design.from_dict(data)
    path2 = write_trajectory(tmp_path / "m2.csv", traj, design=other, motor=True)
    back2 = read_trajectory(path2, need=("motor",))
    np.testing.assert_array_equal(back2.motor.angle, 2.0 * back.motor.angle)
    assert back2.metadata["design_digest"] != back.metadata["design_digest"]
    with pytest.raises(InvalidInputError, match="motor columns need a design"):
        write_trajectory(tmp_path / "m3.csv", traj, motor=True)
    plain = write_trajectory(tmp_path / "m4.csv", traj)
    with pytest.raises(TrajectoryFileError, match=r"missing column\(s\) \['motor1_angle_rad'"):
        read_trajectory(plain, need=("motor",))


def test_write_is_atomic_and_rejects_non_finite(tmp_path):
    path = write_trajectory(tmp_path / "a.csv", _trajectory())
    before = path.read_text()
    bad = _trajectory()
    bad.qd[2, 3] = np.inf
    with pytest.raises(InvalidInputError, match=r"sample 2, column 'alpha_dot_rad_s' = inf"):
        write_trajectory(path, bad)
    assert path.read_text() == before
    assert [p.name for p in tmp_path.iterdir()] == ["a.csv"]
    with pytest.raises(InvalidInputError, match="does not exist"):
        write_trajectory(tmp_path / "no" / "a.csv", _trajectory())
    with pytest.raises(InvalidInputError, match=r"metadata key 'a b'"):
        write_trajectory(path, _trajectory(), metadata={"a b": 1})
    with pytest.raises(InvalidInputError, match=r"Trajectory.qd: expected shape \(3, 5\)"):
        Trajectory(np.arange(3.0), np.zeros((3, 5)), np.zeros((3, 4)))


def test_extra_columns_follow_and_are_ignored_by_readers(tmp_path):
    traj = _trajectory()
    tip = np.linspace(-1.0, 1.0, 7)
    path = write_trajectory(tmp_path / "a.csv", traj, extra={"x_m": tip, "z_m": 2 * tip})
    header = next(line for line in path.read_text().splitlines() if not line.startswith("#"))
    assert header.split(",")[-2:] == ["x_m", "z_m"]
    back = read_trajectory(path, need=("q", "qd", "qdd", "tau"))
    for name, value in _arrays(traj).items():
        if value is not None:
            np.testing.assert_array_equal(_arrays(back)[name], value)
    for bad in ({"theta1_rad": tip}, {"x_m": tip[:3]}):
        with pytest.raises(InvalidInputError, match="extra column"):
            write_trajectory(tmp_path / "b.csv", traj, extra=bad)
    assert not (tmp_path / "b.csv").exists()


def test_joint_names_are_the_kinematics_ones():
    from hybrid5.kinematics import design

    assert JOINT_NAMES is design.JOINT_NAMES
    assert column_names("qdd")[3] == "alpha_ddot_rad_s2"
    assert column_names("motor.speed")[0] == "motor1_speed_rad_s"


_TOKENS = [*"0123456789.,-e+#:\"\n _tqnaf", "t_s", "q1", "theta1_rad", "# rate_hz: ", "nan"]
_TEXT = st.lists(st.sampled_from(_TOKENS), max_size=120).map("".join)


@settings(max_examples=300, deadline=2000)
@given(text=_TEXT, tail=st.binary(max_size=40))
def test_fuzzed_files_give_a_trajectory_or_a_clear_error(tmp_path_factory, text, tail):
    """Any byte string is read into a valid trajectory or rejected with TrajectoryFileError."""
    path = tmp_path_factory.mktemp("fuzz") / "f.csv"
    path.write_bytes(text.encode() + tail)
    error = None
    try:
        traj = read_trajectory(path, need=("q",))
    except TrajectoryFileError as err:
        error = str(err)
    if error is not None:
        assert str(path) in error
        return
    assert traj.q.shape == (traj.t.shape[0], 5)
    assert np.all(np.isfinite(traj.q))
    assert np.all(np.diff(traj.t) > 0)
    json.dumps(traj.metadata)
