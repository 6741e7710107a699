r"""Exact inverse dynamics of the hybrid robot (Lagrange), written once with CasADi.

Body model (``docs/dynamics.md``): three drive arms turning about their hinges, a point mass at
each elbow, three forearms (each parallelogram seen as uniform slender rods from :math:`B_i` to
:math:`C_i`, no inertia about their own axis), the translating platform, the swing body (turns
with :math:`\alpha` about :math:`y`), the tool body (turns with :math:`\alpha` and :math:`\beta`,
axisymmetric), a point payload at the tool tip and the reflected rotor inertias.

With joints :math:`q = (\theta_1, \theta_2, \theta_3, \alpha, \beta)` the platform position
:math:`p(\theta)` is the closed-form three-sphere intersection (:func:`.delta.platform_fk`), so
every body point is an explicit function of :math:`q` and the Lagrangian needs no multipliers
(the seed's eqs. (18)-(19) with the loop constraints :math:`\Phi` eliminated):

.. math::
    T(q, \dot q) = \sum_i \Big[\tfrac12 (I_a + m_a c_a^2)\dot\theta_i^2
        + \tfrac12 m_e |v_{B_i}|^2
        + \tfrac{m_f}{6}(|v_{B_i}|^2 + v_{B_i}\cdot v_{C_i} + |v_{C_i}|^2)\Big]
        + \tfrac12 m_p |\dot p|^2 + \tfrac12 m_s |v_s|^2 + \tfrac12 I_s\dot\alpha^2
        + \tfrac12 m_t |v_t|^2 + \tfrac12\omega_t^T I_t \omega_t + \tfrac12 m_L |v_P|^2
        + \sum_j \tfrac12 N_j^2 J_j \dot q_j^2,

    V(q) = g \sum_k m_k z_k, \qquad
    \tau = \frac{d}{dt}\frac{\partial T}{\partial \dot q} - \frac{\partial T}{\partial q}
        + \frac{\partial V}{\partial q}
        = M(q)\ddot q + \frac{\partial (M\dot q)}{\partial q}\dot q - \frac{\partial T}{\partial q}
        + \frac{\partial V}{\partial q}.

Velocities are forward derivatives (``casadi.jtimes``) of the positions, the forces reverse
derivatives of :math:`T` and :math:`V`: exact to rounding, no finite differences. The CasADi
functions are built once per :class:`Dynamics` and, by default, compiled with the system C
compiler (:mod:`.compiled`, cached on disk) so that a batch of :math:`10^5` states takes a
fraction of a second.
"""

from __future__ import annotations

import os
import tempfile
import warnings
from dataclasses import dataclass
from functools import cached_property, partial
from types import SimpleNamespace

import casadi as ca
import numpy as np

from . import compiled, delta, wrist
from .derivatives import chain_derivatives
from .design import JOINT_NAMES
from .errors import InvalidInputError
from .robot import POSE_NAMES, Robot, as_rows

#: Standard gravity (m/s²); gravity points along -z.
GRAVITY = 9.80665

#: Model variants: the exact body model, and the usual simplified one (each forearm's mass
#: lumped 2/3 at its elbow and 1/3 at the platform, forearm rotation neglected).
VARIANTS = ("exact", "simplified")

_RATE_NAMES = tuple(f"{n}_dot" for n in JOINT_NAMES)
_ACC_NAMES = tuple(f"{n}_ddot" for n in JOINT_NAMES)


def body_values(design) -> SimpleNamespace:
    """Geometry, body and rotor values of a design as one namespace of floats."""
    values = {**vars(design.geometry), **vars(design.body)}
    values["reflected_inertia"] = tuple(
        float(n) ** 2 * float(j)
        for n, j in zip(design.drives.gear_ratio, design.drives.rotor_inertia, strict=True))
    return SimpleNamespace(**values)


def energies(q, qd, v, *, variant: str = "exact", free_platform: bool = False):
    r"""Kinetic and potential energy of the body model, as CasADi expressions.

    Parameters
    ----------
    q, qd : casadi.SX (5, 1), or (8, 1) with ``free_platform``
        Joints (rad) and joint rates (rad/s); with ``free_platform`` followed by the platform
        centre :math:`p` (m) and its velocity, taken as coordinates of their own (the closed
        chain cut at the forearms, for its constraint forces: :mod:`.struts`).
    v : namespace
        Geometry (``R, r, L1 ... L5``), body values (the ``[body]`` keys) and
        ``reflected_inertia`` (5 values :math:`N_j^2 J_j`, kg·m²). Values may be floats or CasADi
        symbols (for synthesis).
    variant : {"exact", "simplified"}

    Returns
    -------
    T, V : casadi.SX
        Kinetic energy (J) and potential energy (J, zero at z = 0).

    Notes
    -----
    The tool's angular velocity is read off the tool rotation of :func:`.wrist.tool_rotation`,
    :math:`[\omega_t]_\times = R^T\dot R` (body frame), where its inertia is
    :math:`\mathrm{diag}(I_\perp, I_\perp, I_\parallel)`. The forearm term
    :math:`\tfrac{m}{6}(|v_B|^2 + v_B\cdot v_C + |v_C|^2)` is :math:`\int_0^1 \tfrac12 m
    |(1-s)v_B + s v_C|^2 ds`, a rigid rod with no axial inertia; the simplified variant uses
    :math:`\tfrac12\tfrac{2m}{3}|v_B|^2 + \tfrac12\tfrac{m}{3}|v_C|^2` and the matching
    potential :math:`m g(\tfrac23 z_B + \tfrac13 z_C)`.
    """
    if variant not in VARIANTS:
        raise InvalidInputError(f"variant = {variant!r}: expected one of {list(VARIANTS)}")
    offset = v.R - v.r
    thetas = (q[0], q[1], q[2])
    alpha = q[3]

    def vel(point):
        return ca.jtimes(ca.vertcat(*point), q, qd)

    if free_platform:
        p = (q[5], q[6], q[7])
    else:
        p, _ = delta.platform_fk(*thetas, offset, v.L1, v.L2)
    vp = vel(p)
    kinetic = 0.5 * v.platform_mass * ca.dot(vp, vp)
    mass_height = v.platform_mass * p[2]
    for i in range(3):
        b = delta.elbow(thetas[i], i, v.R, v.L1)
        arm_com = delta.elbow(thetas[i], i, v.R, v.arm_com)
        vb = vel(b)
        kinetic += 0.5 * (v.arm_inertia_com + v.arm_mass * v.arm_com**2) * qd[i] ** 2
        kinetic += 0.5 * v.elbow_mass * ca.dot(vb, vb)
        mass_height += v.arm_mass * arm_com[2] + v.elbow_mass * b[2]
        if variant == "exact":
            kinetic += v.forearm_mass / 6.0 * (ca.dot(vb, vb) + ca.dot(vb, vp) + ca.dot(vp, vp))
            mass_height += v.forearm_mass * 0.5 * (b[2] + p[2])
        else:
            kinetic += 0.5 * v.forearm_mass * (2.0 / 3.0 * ca.dot(vb, vb) + 1.0 / 3.0 * ca.dot(vp, vp))
            mass_height += v.forearm_mass * (2.0 / 3.0 * b[2] + 1.0 / 3.0 * p[2])

    for mass, distance in ((v.swing_mass, v.swing_com), (v.tool_mass, v.tool_com),
                           (v.payload_mass, v.L4 + v.L5)):
        point = wrist.tool_tip(p, alpha, v.L3, distance)  # the point at `distance` along a(α)
        vc = vel(point)
        kinetic += 0.5 * mass * ca.dot(vc, vc)
        mass_height += mass * point[2]
    kinetic += 0.5 * v.swing_inertia_com * qd[3] ** 2

    rot = ca.vertcat(*(ca.horzcat(*row) for row in wrist.tool_rotation(alpha, q[4])))
    rot_dot = ca.reshape(ca.jtimes(ca.vec(rot), q, qd), 3, 3)
    spin = rot.T @ rot_dot
    omega = (spin[2, 1], spin[0, 2], spin[1, 0])
    kinetic += 0.5 * (v.tool_inertia_transverse * (omega[0] ** 2 + omega[1] ** 2)
                      + v.tool_inertia_axial * omega[2] ** 2)
    for j in range(5):
        kinetic += 0.5 * v.reflected_inertia[j] * qd[j] ** 2
    return kinetic, GRAVITY * mass_height


@dataclass(frozen=True)
class PathCoefficients:
    r"""Torques along a path :math:`q(s)` as :math:`\tau = A\ddot s + B\dot s^2 + C + D\dot s`.

    Attributes
    ----------
    A, B, C, D : (N, 5) arrays
        Joint-side, N·m per unit of :math:`\ddot s`, :math:`\dot s^2`, 1 and :math:`\dot s`.
        :math:`A = M(q)q'`, :math:`B = M(q)q'' + h(q, q')` (Coriolis and centrifugal terms with
        :math:`\dot q = q'`), :math:`C = g(q) + f_c\,\mathrm{sign}(q')` (gravity and Coulomb
        friction, valid for :math:`\dot s > 0`), :math:`D = f_v q'` (viscous friction, linear in
        :math:`\dot s`, which does not fit the :math:`(\ddot s, \dot s^2)` form: zero unless the
        design has viscous friction).
    """

    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    D: np.ndarray


@dataclass(frozen=True)
class MotorLoad:
    r"""Per-axis load seen at the motors.

    Attributes
    ----------
    joint_torque : (N, 5) or (5,) array
        :math:`\tau_j` (N·m), gear output side.
    torque : same shape
        Motor torque :math:`\tau_j / N_j` (N·m).
    speed : same shape
        Motor speed :math:`N_j \dot q_j` (rad/s).
    power : same shape
        Mechanical power :math:`\tau_j\dot q_j` (W), equal on both sides of an ideal gear.
    """

    joint_torque: np.ndarray
    torque: np.ndarray
    speed: np.ndarray
    power: np.ndarray


@dataclass(frozen=True)
class TaskDynamics:
    """Joint trajectory and torques of a tool-space state (see :meth:`Dynamics.task_inverse_dynamics`).

    Attributes
    ----------
    q, qd, qdd, tau : (N, 5) or (5,) arrays
        Joints (rad), rates (rad/s), accelerations (rad/s²) and joint-side torques (N·m).
    """

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray


def lagrange_torques(kinetic, potential, q, qd, qdd):
    r"""Lagrange's equations by CasADi AD: momentum, gravity and the torques.

    :math:`p = \partial T/\partial\dot q`, :math:`g = \partial V/\partial q` and
    :math:`\tau = \dot p - \partial T/\partial q + g` with
    :math:`\dot p = \frac{\partial p}{\partial\dot q}\ddot q + \frac{\partial p}{\partial q}\dot q`
    (the seed's eq. (19) with the loop constraints eliminated). ``kinetic`` and ``potential``
    are SX expressions of the SX symbols ``q``, ``qd``; ``qdd`` is a symbol too.
    """
    momentum = ca.gradient(kinetic, qd)
    gravity = ca.gradient(potential, q)
    tau = ca.jtimes(momentum, qd, qdd) + ca.jtimes(momentum, q, qd) - ca.gradient(kinetic, q) + gravity
    return momentum, gravity, tau


class SymbolicDynamics:
    """CasADi functions of one design's dynamics (SX graphs, built once).

    Attributes
    ----------
    energy : casadi.Function
        ``(q, qd) -> (T, V)``.
    mass_matrix : casadi.Function
        ``q -> M`` (5 x 5).
    gravity : casadi.Function
        ``q -> g = dV/dq`` (5,).
    inverse_dynamics : casadi.Function
        ``(q, qd, qdd) -> tau`` (5,), friction excluded.
    path_coefficients : casadi.Function
        ``(q, dq, ddq) -> (A, B, C)`` (5,) each, friction excluded.
    task : casadi.Function
        ``(X, Xd, Xdd) -> (q, qd, qdd, tau)``, through the closed-form IK, friction excluded.
    """

    def __init__(self, robot: Robot, variant: str):
        q, qd, qdd = (ca.SX.sym(n, 5) for n in ("q", "qd", "qdd"))
        kinetic, potential = energies(q, qd, body_values(robot.design), variant=variant)
        momentum, gravity, tau = lagrange_torques(kinetic, potential, q, qd, qdd)
        self.energy = ca.Function("energy", [q, qd], [kinetic, potential],
                                  ["q", "qd"], ["T", "V"])
        self.mass_matrix = ca.Function("mass_matrix", [q], [ca.jacobian(momentum, qd)],
                                       ["q"], ["M"])
        self.gravity = ca.Function("gravity", [q], [gravity], ["q"], ["g"])
        self.inverse_dynamics = ca.Function("inverse_dynamics", [q, qd, qdd], [tau],
                                            ["q", "qd", "qdd"], ["tau"])
        # along q(s): qd = q' s', qdd = q' s'' + q'' s'^2, so with (qd, qdd) := (q', q'')
        # tau(q, q', q'') = B + C and M q' (the momentum at qd = q') = A
        self.path_coefficients = ca.Function(
            "path_coefficients", [q, qd, qdd], [momentum, tau - gravity, gravity],
            ["q", "dq", "ddq"], ["A", "B", "C"])
        x, xd, xdd = (ca.SX.sym(n, 5) for n in ("X", "Xd", "Xdd"))
        qx = robot.symbolic.ik(x)
        qdx, qddx = chain_derivatives(qx, x, xd, xdd)
        self.task = ca.Function("task", [x, xd, xdd],
                                [qx, qdx, qddx, self.inverse_dynamics(qx, qdx, qddx)],
                                ["X", "Xd", "Xdd"], ["q", "qd", "qdd", "tau"])


def compile_function(function: ca.Function, jit: bool = True, *, options: dict | None = None,
                     flags: tuple[str, ...] = ("-O1",)) -> ca.Function:
    """``function`` rebuilt with ``options`` and compiled by CasADi's JIT (system C compiler).

    Sources and objects go to the temporary folder, not the working directory. With ``jit``
    off, or if no compiler works (then with a warning), the interpreted function is returned:
    same results, several times slower. Every module that compiles CasADi functions uses this.
    """
    options = dict(options or {})

    def rebuilt(extra: dict) -> ca.Function:
        return ca.Function(function.name(), function.sx_in(),
                           function.call(function.sx_in()), function.name_in(),
                           function.name_out(), {**options, **extra})

    if not jit:
        return rebuilt({}) if options else function
    try:
        return rebuilt({"jit": True, "compiler": "shell",
                        "jit_options": {"flags": list(flags),
                                        "directory": tempfile.gettempdir() + os.sep}})
    except RuntimeError as err:
        warnings.warn(f"CasADi JIT compilation of {function.name()!r} failed ({err}); using the "
                      f"interpreted function (same results, about 15x slower)", RuntimeWarning,
                      stacklevel=3)
        return rebuilt({})


class Dynamics:
    r"""Inverse dynamics of one design: torques, mass matrix, gravity, path coefficients.

    Parameters
    ----------
    robot : Robot
        The robot (its design supplies the body model and drives).
    variant : {"exact", "simplified"}
        ``"exact"`` is the body model as specified; ``"simplified"`` lumps each forearm 2/3 at
        its elbow and 1/3 at the platform and neglects its rotation (the usual delta-robot
        simplification, see ``studies/simplified_dynamics.py`` for its error).
    jit : bool
        Compile the hot functions (inverse dynamics, path coefficients, task form) with the
        system C compiler, cached on disk by design (:mod:`.compiled`: seconds once per design
        and machine, then a cache hit), or through CasADi's JIT where the cache cannot be used.
        Results are identical; without it the interpreted CasADi graph is about 15 times slower.

    Notes
    -----
    Every numeric method takes one ``(5,)`` row or an ``(N, 5)`` batch and returns the matching
    shape. Joints must assemble and satisfy the design's limits and branch (checked with
    :meth:`Robot.fk`, ``strict=True``); rates and accelerations must be finite. Friction, when
    the design has some, is :math:`\tau_f = f_v\dot q + f_c\,\mathrm{sign}(\dot q)` per axis,
    joint side, added by :meth:`inverse_dynamics` and :meth:`task_inverse_dynamics`.
    """

    def __init__(self, robot: Robot, *, variant: str = "exact", jit: bool = True):
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot: expected a Robot, got {type(robot).__name__}")
        if variant not in VARIANTS:
            raise InvalidInputError(f"variant = {variant!r}: expected one of {list(VARIANTS)}")
        self.robot = robot
        self.design = robot.design
        self.variant = variant
        self.jit = bool(jit)
        drives = self.design.drives
        self._gear = np.asarray(drives.gear_ratio, dtype=float)
        self._viscous = np.asarray(drives.viscous_friction, dtype=float)
        self._coulomb = np.asarray(drives.coulomb_friction, dtype=float)

    def __repr__(self) -> str:
        return f"Dynamics(design={self.design.name!r}, variant={self.variant!r})"

    @cached_property
    def symbolic(self) -> SymbolicDynamics:
        """The CasADi functions (built on first use, once per object)."""
        return SymbolicDynamics(self.robot, self.variant)

    def _hot(self, function: ca.Function):
        """Rows in, rows out: the compiled function from the disk cache (:mod:`.compiled`),
        else the CasADi JIT of :func:`compile_function` (or the interpreted graph)."""
        fallback = partial(self._uncompiled, function.name())
        if not self.jit:
            return fallback
        return compiled.HotFunction(function, f"{self.design.digest}:{self.variant}", fallback)

    def _uncompiled(self, name: str, *columns: np.ndarray) -> list[np.ndarray]:
        """The symbolic function ``name`` through the JIT (built on first use) or interpreted."""
        jitted = self.__dict__.setdefault("_jitted", {})
        if name not in jitted:
            jitted[name] = compile_function(getattr(self.symbolic, name), self.jit)
        return self._call(jitted[name], *columns)

    @cached_property
    def _id_fn(self):
        return self._hot(self.symbolic.inverse_dynamics)

    @cached_property
    def _path_fn(self):
        return self._hot(self.symbolic.path_coefficients)

    @cached_property
    def _task_fn(self):
        return self._hot(self.symbolic.task)

    # --- validation ------------------------------------------------------------------------------

    def _joints(self, q) -> tuple[np.ndarray, bool]:
        rows, single = as_rows(q, 5, "joints", JOINT_NAMES)
        self.robot.fk(rows, strict=True)
        return rows, single

    @staticmethod
    def _rows(values, n: int, what: str, names) -> np.ndarray:
        rows, _ = as_rows(values, 5, what, names)
        if rows.shape[0] != n:
            raise InvalidInputError(
                f"{what}: {rows.shape[0]} row(s), but the joints have {n}; give one row per state")
        return rows

    @staticmethod
    def _call(function: ca.Function, *columns: np.ndarray) -> list[np.ndarray]:
        out = function.call([ca.DM(c.T) for c in columns])
        return [np.asarray(o).T for o in out]

    def _friction(self, qd: np.ndarray) -> np.ndarray:
        return self._viscous * qd + self._coulomb * np.sign(qd)

    # --- API ---------------------------------------------------------------------------------------

    def inverse_dynamics(self, q, qd, qdd, *, friction: bool = True) -> np.ndarray:
        r"""Joint-side torques :math:`\tau = M\ddot q + h(q, \dot q) + g(q) + \tau_f(\dot q)`.

        Parameters
        ----------
        q, qd, qdd : (5,) or (N, 5) arrays
            Joints (rad), rates (rad/s), accelerations (rad/s²), all of the same shape.
        friction : bool
            Add the design's viscous and Coulomb friction (zero in ``wu2017``).

        Returns
        -------
        (5,) or (N, 5) array
            Torques (N·m) on ``(theta1, theta2, theta3, alpha, beta)``.

        Raises
        ------
        InvalidInputError
            Wrong shape, non-finite value, mismatched batch sizes.
        UnreachablePoseError
            A joint row that does not assemble or breaks a limit (names row, arm, condition).
        """
        rows, single = self._joints(q)
        rates = self._rows(qd, rows.shape[0], "qd", _RATE_NAMES)
        accs = self._rows(qdd, rows.shape[0], "qdd", _ACC_NAMES)
        (tau,) = self._id_fn(rows, rates, accs)
        if friction:
            tau = tau + self._friction(rates)
        return tau[0] if single else tau

    def mass_matrix(self, q) -> np.ndarray:
        r"""Joint-space mass matrix :math:`M(q) = \partial^2 T/\partial\dot q^2`, (5, 5) or (N, 5, 5).

        Units: kg·m² on the rotational joints (all five are angles). Symmetric positive definite.
        """
        rows, single = self._joints(q)
        flat = np.asarray(self.symbolic.mass_matrix.call([ca.DM(rows.T)])[0])
        mats = flat.reshape(5, rows.shape[0], 5).transpose(1, 0, 2)  # [M_1 M_2 ...] side by side
        return mats[0] if single else mats

    def gravity_torques(self, q) -> np.ndarray:
        r"""Gravity torques :math:`g(q) = \partial V/\partial q` (N·m), (5,) or (N, 5).

        The torque the drives must supply to hold the robot at rest at ``q``.
        """
        rows, single = self._joints(q)
        (out,) = self._call(self.symbolic.gravity, rows)
        return out[0] if single else out

    def energy(self, q, qd) -> tuple[np.ndarray, np.ndarray]:
        """Kinetic and potential energy (J), each of shape () or (N,); ``V = 0`` at ``z = 0``."""
        rows, single = self._joints(q)
        rates = self._rows(qd, rows.shape[0], "qd", _RATE_NAMES)
        kinetic, potential = (o[:, 0] for o in self._call(self.symbolic.energy, rows, rates))
        return (kinetic[0], potential[0]) if single else (kinetic, potential)

    def task_inverse_dynamics(self, X, Xd, Xdd, *, friction: bool = True) -> TaskDynamics:
        r"""Torques for a tool-space state: pose, pose rate and pose acceleration in.

        The joints follow from the closed-form IK :math:`q = q(X)`, their rates and
        accelerations by exact differentiation of it:
        :math:`\dot q = \frac{\partial q}{\partial X}\dot X`,
        :math:`\ddot q = \frac{\partial q}{\partial X}\ddot X
        + \big(\frac{\partial}{\partial X}\frac{\partial q}{\partial X}\dot X\big)\dot X`.

        Parameters
        ----------
        X, Xd, Xdd : (5,) or (N, 5) arrays
            Pose ``(x, y, z, alpha, beta)`` (m, rad), its rate and acceleration.

        Returns
        -------
        TaskDynamics
            ``q, qd, qdd, tau`` of the input's shape.

        Raises
        ------
        InvalidInputError, UnreachablePoseError
            As :meth:`inverse_dynamics`; unreachable poses are named by :meth:`Robot.ik`.
        """
        poses, single = as_rows(X, 5, "poses", POSE_NAMES)
        self.robot.ik(poses, strict=True)
        rates = self._rows(Xd, poses.shape[0], "Xd", tuple(f"{n}_dot" for n in POSE_NAMES))
        accs = self._rows(Xdd, poses.shape[0], "Xdd", tuple(f"{n}_ddot" for n in POSE_NAMES))
        q, qd, qdd, tau = self._task_fn(poses, rates, accs)
        if friction:
            tau = tau + self._friction(qd)
        out = (q, qd, qdd, tau)
        return TaskDynamics(*(o[0] for o in out)) if single else TaskDynamics(*out)

    def motor_load(self, q, qd, qdd, *, friction: bool = True) -> MotorLoad:
        r"""Motor-side torque :math:`\tau_j/N_j`, speed :math:`N_j\dot q_j` and power per axis."""
        tau = self.inverse_dynamics(q, qd, qdd, friction=friction)
        rates = np.asarray(qd, dtype=float)
        return MotorLoad(joint_torque=tau, torque=tau / self._gear, speed=self._gear * rates,
                         power=tau * rates)

    def path_coefficients(self, q, dq, ddq, *, friction: bool = True) -> PathCoefficients:
        r"""Coefficients of :math:`\tau = A\ddot s + B\dot s^2 + C + D\dot s` along a path.

        For a path :math:`q(s)`, :math:`\dot q = q'\dot s` and
        :math:`\ddot q = q'\ddot s + q''\dot s^2`, so the inverse dynamics splits exactly into
        :math:`A = M(q)q'`, :math:`B = M(q)q'' + h(q, q')`, :math:`C = g(q)` (the time-optimal
        path parameterisation form, Bobrow 1985, Pham 2018).

        Friction (``friction=True``): Coulomb friction enters :math:`C` as
        :math:`f_c\,\mathrm{sign}(q')`, exact for a forward motion :math:`\dot s > 0` (the sign of
        :math:`\dot q_j` is the sign of :math:`q'_j`). Viscous friction :math:`f_v q'\dot s` is
        linear in :math:`\dot s`, which has no place in the :math:`(\ddot s, \dot s^2)` form: it
        is returned separately as :math:`D = f_v q'` and is *not* folded into :math:`A, B, C`. A
        time-optimal layer that needs constraints linear in :math:`(\ddot s, \dot s^2)` can bound
        it conservatively, e.g. :math:`|D\dot s| \le |D|\dot s_\max`, or with the tangent bound
        :math:`\dot s \le (\dot s^2 + x_0)/(2\sqrt{x_0})`.

        Parameters
        ----------
        q, dq, ddq : (N, 5) arrays
            Path joints (rad), :math:`q'(s)` and :math:`q''(s)` (per unit of the path parameter).

        Returns
        -------
        PathCoefficients
            ``A, B, C, D`` of shape (N, 5) (or (5,) for a single row).
        """
        rows, single = self._joints(q)
        first = self._rows(dq, rows.shape[0], "dq", _RATE_NAMES)
        second = self._rows(ddq, rows.shape[0], "ddq", _ACC_NAMES)
        a, b, c = self._path_fn(rows, first, second)
        d = np.broadcast_to(self._viscous, first.shape) * first
        if friction:
            c = c + self._coulomb * np.sign(first)
        else:
            d = np.zeros_like(first)
        out = (a, b, c, d)
        return PathCoefficients(*(o[0] for o in out)) if single else PathCoefficients(*out)


#: Order of the symbolic design values of :func:`design_path_coefficients`.
DESIGN_PATH_VALUES = ("R-r", "L1", "L2", "L3", "gear")


def design_path_coefficients(design, *, variant: str = "exact") -> ca.Function:
    r"""Path coefficients and joint limits with the design values as CasADi inputs (synthesis).

    The Lagrangian of :func:`energies` with the geometry :math:`R - r, L_1, L_2, L_3` (m; ``r``,
    ``L4``, ``L5`` and the body stay the design's) and the gear ratio :math:`N` of the three
    delta axes as symbols. :math:`N` enters the reflected rotor inertias
    :math:`N^2 J_j` (:math:`j = 1, 2, 3`) and the joint-side limits
    :math:`|\tau_j| \le N\,\tau^{motor}_{j}`, :math:`|\dot q_j| \le \omega^{motor}_j / N`;
    the wrist axes keep the design's gear ratios. With :math:`\dot q = q'\dot s`,
    :math:`\ddot q = q'\ddot s + q''\dot s^2` (as in :attr:`SymbolicDynamics.path_coefficients`):

    .. math::
        \tau = A\ddot s + B\dot s^2 + C, \quad A = M(q)q', \quad
        B = \tau(q, q', q'') - g(q), \quad C = g(q),

    where :math:`M q'` is the momentum :math:`\partial T/\partial\dot q` at :math:`\dot q = q'`
    and :math:`\tau(q, \dot q, \ddot q) = \tfrac{d}{dt}\partial T/\partial\dot q - \partial T/
    \partial q + \partial V/\partial q` the inverse dynamics (friction excluded).

    Parameters
    ----------
    design : Design
        Supplies every fixed value (body, ``r``, ``L4``, ``L5``, rotor inertias, motor limits,
        the wrist's gear ratios).
    variant : {"exact", "simplified"}

    Returns
    -------
    casadi.Function
        ``(q (5), dq (5), ddq (5), design (5) = (R-r, L1, L2, L3, gear)) -> (A (5), B (5),
        C (5), torque_limit (5), speed_limit (5))``; N·m per unit of :math:`\ddot s`,
        :math:`\dot s^2` and 1, then N·m and rad/s. SX graph; use ``.map(n)`` for batches.
        With the design's own values it equals :attr:`SymbolicDynamics.path_coefficients` and
        :attr:`Design.drives` ``peak_torque`` / ``max_speed``.
    """
    if variant not in VARIANTS:
        raise InvalidInputError(f"variant = {variant!r}: expected one of {list(VARIANTS)}")
    q, dq, ddq = (ca.SX.sym(n, 5) for n in ("q", "dq", "ddq"))
    x = ca.SX.sym("design", len(DESIGN_PATH_VALUES))
    v = body_values(design)
    v.R = v.r + x[0]
    v.L1, v.L2, v.L3 = x[1], x[2], x[3]
    drives = design.drives
    ratio = [x[4]] * 3 + [float(n) for n in drives.gear_ratio[3:]]
    v.reflected_inertia = tuple(n**2 * float(j) for n, j in zip(ratio, drives.rotor_inertia,
                                                                   strict=True))
    kinetic, potential = energies(q, dq, v, variant=variant)
    momentum, gravity, tau = lagrange_torques(kinetic, potential, q, dq, ddq)
    torque_limit = ca.vertcat(*(n * float(t) for n, t in zip(ratio, drives.motor_peak_torque,
                                                              strict=True)))
    speed_limit = ca.vertcat(*(float(w) / n for n, w in zip(ratio, drives.motor_max_speed,
                                                             strict=True)))
    return ca.Function("design_path_coefficients", [q, dq, ddq, x],
                       [momentum, tau - gravity, gravity, torque_limit, speed_limit],
                       ["q", "dq", "ddq", "design"],
                       ["A", "B", "C", "torque_limit", "speed_limit"])
