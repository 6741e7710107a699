r"""The joint-torque regressor of the closed chain: :math:`\tau = Y(q, \dot q, \ddot q)\,\pi`.

The inverse dynamics of :mod:`.dynamics` is linear in the inertial parameters of its body model
once those are written as masses, first moments and inertias about the joint axes (the
*standard parameters* :math:`\pi`, :data:`PARAMETER_NAMES`):

.. math::
    \tau(q, \dot q, \ddot q) = \sum_k Y_k(q, \dot q, \ddot q)\,\pi_k, \qquad
    \pi = (J_a, h_a, m_e, m_f, m_p, m_s, h_s, K_s, m_t, h_t, K_t, I_{t\parallel}, m_L,
    N_j^2 J_j, f_{v,j}, f_{c,j}),

with the arm inertia about its hinge :math:`J_a = I_a + m_a c_a^2` and first moment
:math:`h_a = m_a c_a`, the swing body's and tool's first moments :math:`h = m c` and inertias
about the swing axis :math:`K_s = I_s + m_s c_s^2`, :math:`K_t = I_{t\perp} + m_t c_t^2`
(each a point mass at distance :math:`c` along the tool axis and an inertia about its centre),
the reflected rotor inertias and the viscous and Coulomb friction per joint.

One source: :math:`Y` is not a second formula but the derivative of the torques of
:func:`.dynamics.energies` and :func:`.dynamics.lagrange_torques` with the body values as CasADi
symbols. A point mass :math:`m` at distance :math:`c` enters the torques as
:math:`m(f_0 + c f_1 + c^2 f_2)` (its position is affine in :math:`c`, the energy quadratic in
the velocity), so

.. math::
    Y_m = \left.\frac{\partial\tau}{\partial m}\right|_{c=0}, \quad
    Y_h = \left.\frac{\partial^2\tau}{\partial m\,\partial c}\right|_{c=0}, \quad
    Y_K = \frac{\partial\tau}{\partial I},

and :math:`f_2 = Y_K` (the point mass's :math:`c^2` term has the inertia's velocity
dependence), which :func:`tests.test_regressor` checks as :math:`Y\pi = \tau` to 1e-10 on random
states. Friction is the one model of :class:`.dynamics.Dynamics`,
:math:`\tau_f = f_v\dot q + f_c\,\mathrm{sign}(\dot q)`. Pinocchio's joint-torque regressor
(Carpentier et al. 2019) is the serial-robot counterpart; here the loop constraints are already
eliminated in the Lagrangian, so no projection is needed.
"""

from __future__ import annotations

from dataclasses import fields
from functools import cached_property

import casadi as ca
import numpy as np

from .design import JOINT_NAMES, Body, Design, Drives
from .dynamics import Dynamics, body_values, compile_function, energies, lagrange_torques
from .errors import InvalidInputError
from .robot import as_rows

#: Inertial parameters of the body model (kg, kg·m, kg·m²), in the order of :math:`\pi`.
INERTIAL_NAMES = (
    "arm_inertia", "arm_moment", "elbow_mass", "forearm_mass", "platform_mass",
    "swing_mass", "swing_moment", "swing_inertia", "tool_mass", "tool_moment",
    "tool_inertia_transverse", "tool_inertia_axial", "payload_mass",
)
#: Every standard parameter: inertial, reflected rotor inertias, viscous and Coulomb friction.
PARAMETER_NAMES = (
    INERTIAL_NAMES
    + tuple(f"reflected_inertia_{n}" for n in JOINT_NAMES)
    + tuple(f"viscous_{n}" for n in JOINT_NAMES)
    + tuple(f"coulomb_{n}" for n in JOINT_NAMES)
)
#: Unit of each standard parameter.
PARAMETER_UNITS = {
    **dict.fromkeys(PARAMETER_NAMES, "kg"),
    **{n: "kg·m²" for n in ("arm_inertia", "swing_inertia", "tool_inertia_transverse",
                            "tool_inertia_axial")},
    **{n: "kg·m" for n in ("arm_moment", "swing_moment", "tool_moment")},
    **{f"reflected_inertia_{n}": "kg·m²" for n in JOINT_NAMES},
    **{f"viscous_{n}": "N·m·s/rad" for n in JOINT_NAMES},
    **{f"coulomb_{n}": "N·m" for n in JOINT_NAMES},
}
N_PARAMETERS = len(PARAMETER_NAMES)

# (parameter, body mass, distance): first moments; (parameter, body key): linear columns
_MOMENTS = {"arm_moment": ("arm_mass", "arm_com"), "swing_moment": ("swing_mass", "swing_com"),
            "tool_moment": ("tool_mass", "tool_com")}
_LINEAR = {"arm_inertia": "arm_inertia_com", "elbow_mass": "elbow_mass",
           "forearm_mass": "forearm_mass", "platform_mass": "platform_mass",
           "swing_mass": "swing_mass", "swing_inertia": "swing_inertia_com",
           "tool_mass": "tool_mass", "tool_inertia_transverse": "tool_inertia_transverse",
           "tool_inertia_axial": "tool_inertia_axial", "payload_mass": "payload_mass"}


def standard_parameters(design: Design) -> np.ndarray:
    r"""The standard parameters :math:`\pi` (28,) of a design's body model and drives.

    :math:`J_a = I_a + m_a c_a^2`, :math:`h = m c`, :math:`K_s = I_s + m_s c_s^2`,
    :math:`K_t = I_{t\perp} + m_t c_t^2`, :math:`N_j^2 J_j`, :math:`f_v`, :math:`f_c`; units in
    :data:`PARAMETER_UNITS`.
    """
    b, dr = design.body, design.drives
    inertial = [b.arm_inertia_com + b.arm_mass * b.arm_com**2, b.arm_mass * b.arm_com,
                b.elbow_mass, b.forearm_mass, b.platform_mass,
                b.swing_mass, b.swing_mass * b.swing_com,
                b.swing_inertia_com + b.swing_mass * b.swing_com**2,
                b.tool_mass, b.tool_mass * b.tool_com,
                b.tool_inertia_transverse + b.tool_mass * b.tool_com**2,
                b.tool_inertia_axial, b.payload_mass]
    return np.concatenate([inertial, dr.gear_ratio**2 * dr.rotor_inertia,
                           dr.viscous_friction, dr.coulomb_friction]).astype(float)


def design_from_parameters(template: Design, pi, *, arm_mass: float, name: str | None = None
                           ) -> Design:
    r"""A design with ``template``'s geometry, limits and motors and the body model of ``pi``.

    The inverse of :func:`standard_parameters`: :math:`c = h/m`, :math:`I_a = J_a - m_a c_a^2`,
    :math:`I_s = K_s - m_s c_s^2`, :math:`I_{t\perp} = K_t - m_t c_t^2`,
    :math:`J_j = (N_j^2 J_j)/N_j^2`. The arm's mass alone never enters the torques (only its
    first moment and inertia do), so it is given (``arm_mass``, kg). The result is validated as
    a loaded file would be (:class:`.errors.DesignError` names a negative value).
    """
    pi = _parameter_vector(pi)
    p = dict(zip(PARAMETER_NAMES, pi, strict=True))
    arm_com = p["arm_moment"] / arm_mass
    swing_com = p["swing_moment"] / p["swing_mass"]
    tool_com = p["tool_moment"] / p["tool_mass"]
    body = {
        "arm_mass": arm_mass, "arm_com": arm_com,
        "arm_inertia_com": p["arm_inertia"] - arm_mass * arm_com**2,
        "elbow_mass": p["elbow_mass"], "forearm_mass": p["forearm_mass"],
        "platform_mass": p["platform_mass"], "swing_mass": p["swing_mass"], "swing_com": swing_com,
        "swing_inertia_com": p["swing_inertia"] - p["swing_mass"] * swing_com**2,
        "tool_mass": p["tool_mass"], "tool_com": tool_com,
        "tool_inertia_axial": p["tool_inertia_axial"],
        "tool_inertia_transverse": p["tool_inertia_transverse"] - p["tool_mass"] * tool_com**2,
        "payload_mass": p["payload_mass"],
    }
    data = template.to_dict()
    data["name"] = name or f"{template.name}-identified"
    # clip rounding below zero of quantities that are zero (a centre of mass on its axis)
    data["body"] = {k: (0.0 if abs(v) < 1e-15 else float(v)) for k, v in body.items()}
    gear = np.asarray(template.drives.gear_ratio)
    data["drives"]["rotor_inertia"] = [float(v) for v in pi[13:18] / gear**2]
    data["drives"]["viscous_friction"] = [float(v) for v in pi[18:23]]
    data["drives"]["coulomb_friction"] = [float(v) for v in pi[23:28]]
    return Design.from_dict(data, source=f"{data['name']} (identified)")


def _parameter_vector(pi) -> np.ndarray:
    pi = np.asarray(pi, dtype=float)
    if pi.shape != (N_PARAMETERS,) or not np.isfinite(pi).all():
        raise InvalidInputError(f"standard parameters: expected {N_PARAMETERS} finite values "
                                f"(PARAMETER_NAMES), got shape {pi.shape}")
    return pi


def symbolic_regressor(design: Design, *, variant: str = "exact") -> ca.Function:
    r"""``(q, qd, qdd) -> Y`` (5 x 28): the regressor of :func:`.dynamics.energies` by AD.

    The body values of ``design`` are replaced by CasADi symbols; the derivatives of the
    Lagrange torques with respect to them (see the module notes) are evaluated at zero body
    values, which leaves a function of the state and the geometry only. Friction columns are
    :math:`\mathrm{diag}(\dot q)` and :math:`\mathrm{diag}(\mathrm{sign}\,\dot q)`.
    """
    q, qd, qdd = (ca.SX.sym(n, 5) for n in ("q", "qd", "qdd"))
    v = body_values(design)
    body = {f.name: ca.SX.sym(f.name) for f in fields(Body)}
    reflected = ca.SX.sym("reflected", 5)
    vars(v).update(body)
    v.reflected_inertia = tuple(reflected[j] for j in range(5))
    kinetic, potential = energies(q, qd, v, variant=variant)
    _, _, tau = lagrange_torques(kinetic, potential, q, qd, qdd)

    columns = []
    for name in INERTIAL_NAMES:
        if name in _MOMENTS:
            mass, distance = _MOMENTS[name]
            columns.append(ca.jacobian(ca.jacobian(tau, body[mass]), body[distance]))
        else:
            columns.append(ca.jacobian(tau, body[_LINEAR[name]]))
    columns.append(ca.jacobian(tau, reflected))
    columns += [ca.diag(qd), ca.diag(ca.sign(qd))]
    symbols = ca.vertcat(*body.values(), reflected)
    Y = ca.substitute(ca.horzcat(*columns), symbols, ca.DM.zeros(symbols.shape))
    return ca.Function("regressor", [q, qd, qdd], [Y], ["q", "qd", "qdd"], ["Y"])


class Regressor:
    r"""The regressor :math:`Y(q, \dot q, \ddot q)` of one design's geometry, for batches.

    Parameters
    ----------
    dynamics : Dynamics
        Supplies the robot (geometry, joint validation) and the model variant.

    Notes
    -----
    :math:`Y` depends on the geometry only, never on the body values: one object serves every
    body model of the same geometry. The CasADi function is built once and JIT-compiled like
    the inverse dynamics (:func:`.dynamics.compile_function`).
    """

    def __init__(self, dynamics: Dynamics):
        if not isinstance(dynamics, Dynamics):
            raise InvalidInputError(f"dynamics: expected a Dynamics, got {type(dynamics).__name__}")
        self.dynamics = dynamics
        self.design = dynamics.design

    def __repr__(self) -> str:
        return f"Regressor(design={self.design.name!r}, variant={self.dynamics.variant!r})"

    @cached_property
    def symbolic(self) -> ca.Function:
        """``(q, qd, qdd) -> Y`` (5 x 28) as a CasADi function (SX graph)."""
        return symbolic_regressor(self.design, variant=self.dynamics.variant)

    @cached_property
    def _fn(self) -> ca.Function:
        return compile_function(self.symbolic, self.dynamics.jit)

    def __call__(self, q, qd, qdd) -> np.ndarray:
        r"""The regressor at a batch of states.

        Parameters
        ----------
        q, qd, qdd : (5,) or (N, 5) arrays
            Joints (rad), rates (rad/s), accelerations (rad/s²); validated as
            :meth:`Dynamics.inverse_dynamics` does (joints must assemble, within limits).

        Returns
        -------
        (5, 28) or (N, 5, 28) array
            :math:`\partial\tau_j/\partial\pi_k`, columns in :data:`PARAMETER_NAMES` order.
        """
        rows, single = as_rows(q, 5, "joints", JOINT_NAMES)
        self.dynamics.robot.fk(rows, strict=True)
        n = rows.shape[0]
        rates, accs = (as_rows(v, 5, what, tuple(f"{j}_{suffix}" for j in JOINT_NAMES))[0]
                       for v, what, suffix in ((qd, "qd", "dot"), (qdd, "qdd", "ddot")))
        for what, v in (("qd", rates), ("qdd", accs)):
            if v.shape[0] != n:
                raise InvalidInputError(f"{what}: {v.shape[0]} row(s), but the joints have {n}; "
                                        f"give one row per state")
        flat = np.asarray(self._fn.map(n).call([ca.DM(c.T) for c in (rows, rates, accs)])[0])
        out = flat.reshape(5, n, N_PARAMETERS).transpose(1, 0, 2)
        return out[0] if single else out

    def torques(self, q, qd, qdd, pi) -> np.ndarray:
        r""":math:`\tau = Y\pi` (N·m), (5,) or (N, 5), for standard parameters ``pi`` (28,)."""
        return self(q, qd, qdd) @ _parameter_vector(pi)


def with_drives(design: Design, **values) -> Design:
    """A copy of ``design`` with some ``[drives]`` arrays replaced (e.g. friction), validated."""
    data = design.to_dict()
    unknown = sorted(set(values) - {f.name for f in fields(Drives)})
    if unknown:
        raise InvalidInputError(f"unknown drive key(s) {unknown}")
    data["drives"].update({k: [float(x) for x in v] for k, v in values.items()})
    return Design.from_dict(data, source=f"{design.name} (modified)")


def with_body(design: Design, **values) -> Design:
    """A copy of ``design`` with some ``[body]`` values replaced, validated like a loaded file."""
    data = design.to_dict()
    unknown = sorted(set(values) - set(data["body"]))
    if unknown:
        raise InvalidInputError(f"unknown body key(s) {unknown}")
    data["body"].update({k: float(v) for k, v in values.items()})
    return Design.from_dict(data, source=f"{design.name} (modified)")
