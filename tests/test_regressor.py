"""The joint-torque regressor against the inverse dynamics, finite differences and round trips."""

from __future__ import annotations

import numpy as np
import pytest
from helpers import random_states

from hybrid5.kinematics import Design, InvalidInputError, Robot, UnreachablePoseError
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.regressor import (
    N_PARAMETERS,
    PARAMETER_NAMES,
    PARAMETER_UNITS,
    Regressor,
    design_from_parameters,
    standard_parameters,
    with_body,
    with_drives,
)


def _other(design):
    """Every body value and the friction different from wu2017 (a centre on each body)."""
    d = with_body(design, arm_mass=0.9, arm_com=0.2, arm_inertia_com=0.004, elbow_mass=0.08,
                  forearm_mass=0.3, platform_mass=2.4, swing_mass=0.5, swing_com=0.035,
                  swing_inertia_com=6e-4, tool_mass=0.3, tool_com=0.045, tool_inertia_axial=8e-5,
                  tool_inertia_transverse=3e-4, payload_mass=0.7)
    return with_drives(d, viscous_friction=[0.5, 0.4, 0.3, 0.2, 0.1],
                       coulomb_friction=[1.0, 2.0, 3.0, 0.5, 0.4],
                       rotor_inertia=[4e-5, 3e-5, 2e-5, 6e-6, 4e-6])


@pytest.fixture(scope="module")
def design():
    return _other(Design.load("wu2017"))


@pytest.fixture(scope="module")
def regressor(design):
    return Regressor(Dynamics(Robot(design), jit=False))


@pytest.fixture(scope="module")
def states(design):
    return random_states(Robot(design), 60, seed=21)


@pytest.mark.parametrize("variant", ["exact", "simplified"])
def test_regressor_times_parameters_is_the_inverse_dynamics(design, states, variant):
    dyn = Dynamics(Robot(design), variant=variant, jit=False)
    Y = Regressor(dyn)(*states)
    tau = dyn.inverse_dynamics(*states)
    assert Y.shape == (60, 5, N_PARAMETERS)
    assert np.abs(tau).max() > 10.0
    np.testing.assert_allclose(Y @ standard_parameters(design), tau, rtol=0, atol=1e-10)


def test_regressor_does_not_depend_on_the_body(design, regressor, states):
    """Y is a function of the geometry and the state only: two body models, one Y."""
    other = Regressor(Dynamics(Robot(Design.load("wu2017")), jit=False))
    np.testing.assert_allclose(other(*states), regressor(*states), rtol=0, atol=1e-12)


def test_columns_are_finite_differences_of_the_torques(design, regressor, states):
    """Each linear column against a central difference of the inverse dynamics in its value."""
    Y = regressor(*states)
    base = Dynamics(Robot(design), jit=False).inverse_dynamics(*states)
    for name, key in (("payload_mass", "payload_mass"), ("forearm_mass", "forearm_mass"),
                      ("tool_inertia_axial", "tool_inertia_axial")):
        h = 1e-3 * getattr(design.body, key)
        taus = [Dynamics(Robot(with_body(design, **{key: getattr(design.body, key) + s * h})),
                         jit=False).inverse_dynamics(*states) for s in (1, -1)]
        fd = (taus[0] - taus[1]) / (2 * h)
        scale = np.abs(base).max()
        np.testing.assert_allclose(Y[..., PARAMETER_NAMES.index(name)], fd, rtol=0,
                                   atol=1e-7 * scale / getattr(design.body, key))


def test_standard_parameters_round_trip(design):
    pi = standard_parameters(design)
    back = design_from_parameters(design, pi, arm_mass=design.body.arm_mass)
    for key, value in vars(design.body).items():
        assert getattr(back.body, key) == pytest.approx(value, rel=1e-12, abs=1e-15), key
    assert back.drives == design.drives or np.allclose(back.drives.rotor_inertia,
                                                       design.drives.rotor_inertia, rtol=1e-12)
    np.testing.assert_allclose(standard_parameters(back), pi, rtol=1e-12)
    assert set(PARAMETER_UNITS) == set(PARAMETER_NAMES)


def test_bad_input_is_named(regressor, states):
    q, qd, qdd = states
    with pytest.raises(InvalidInputError, match="qd"):
        regressor(q, qd[:3], qdd)
    bad = q.copy()
    bad[4, 0] = 3.0  # beyond theta_max
    with pytest.raises(UnreachablePoseError, match="row 4"):
        regressor(bad, qd, qdd)
    with pytest.raises(InvalidInputError, match="28 finite"):
        regressor.torques(q, qd, qdd, np.zeros(3))
    with pytest.raises(InvalidInputError, match="Dynamics"):
        Regressor(Robot(Design.load("wu2017")))
