"""Payload curves: the static limit against TOPP just below and above it, a monotone and
continuous curve, the datasheet convention."""

from __future__ import annotations

import math

import numpy as np
import pytest

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.optim.cycle import CycleTimer
from hybrid5.optim.paths import JointPath, standard_cycle
from hybrid5.optim.status import InfeasibleError
from hybrid5.studies import payload as pl

WU = Design.load("wu2017")


@pytest.fixture(scope="module")
def limit():
    return pl.payload_limit(WU)


def _with(mass):
    data = WU.to_dict()
    data["body"]["payload_mass"] = mass
    return Design.from_dict(data)


def test_largest_payload_is_where_topp_stops(limit):
    """TOPP finds a motion at 0.99 m_max and none at 1.01 m_max; the binding joint's gravity
    torque at the binding point is its limit there."""
    assert limit.joint in ("theta1", "theta2", "theta3")
    res = CycleTimer(_with(0.99 * limit.mass)).time(pl.CYCLE_CENTRE, n_gridpoints=100,
                                                   warn=False)
    assert math.isfinite(res.one_way)
    with pytest.raises(InfeasibleError):
        CycleTimer(_with(1.01 * limit.mass)).time(pl.CYCLE_CENTRE, n_gridpoints=100, warn=False)
    robot = Robot(_with(limit.mass))
    q, dq, ddq = JointPath(robot, standard_cycle(pl.CYCLE_CENTRE)).evaluate(np.array([limit.s]))
    c = Dynamics(robot).path_coefficients(q, dq, ddq, friction=False).C
    j = ("theta1", "theta2", "theta3", "alpha", "beta").index(limit.joint)
    assert abs(c[0, j]) == pytest.approx(limit.torque_limit, rel=1e-9)
    assert "holds the payload still" in limit.describe()


def test_curve_is_monotone_and_continuous():
    ds = pl.payload_curve(pl.PayloadConfig(n_masses=4, n_gridpoints=60, jerk=False))
    one = ds["one_way"].values
    assert np.isfinite(one).all()
    assert np.all(np.diff(one) > 0)
    np.testing.assert_allclose(ds["cycle"].values, 2 * one + 2 * ds.attrs["dwell_s"])
    np.testing.assert_allclose(ds["picks_per_minute"].values, 60 / ds["cycle"].values)
    # continuity: a mass between two of the curve's lies between their times
    m = ds["payload"].values
    mid = 0.5 * (m[1] + m[2])
    t = CycleTimer(_with(mid)).time(pl.CYCLE_CENTRE, n_gridpoints=60, warn=False).one_way
    assert one[1] < t < one[2]
    assert ds.attrs["last_payload_kg"] == pytest.approx(0.98 * ds.attrs["limit_mass"])


def test_config_refuses_bad_values():
    with pytest.raises(InvalidInputError, match="n_masses"):
        pl.PayloadConfig(n_masses=2)
    with pytest.raises(InvalidInputError, match="margin"):
        pl.PayloadConfig(margin=0.0)


def test_cli_refuses_bad_input(tmp_path):
    from typer.testing import CliRunner

    from hybrid5.studies.cli import app

    done = CliRunner().invoke(app, ["payload", "--masses", "2", "--out", str(tmp_path / "p")])
    assert done.exit_code == 2
    assert "n_masses = 2" in done.output
    assert not (tmp_path / "p").exists()
