r"""Joint paths: a tool path through the closed-form IK, or a straight line in joint space.

:class:`JointPath` gives :math:`q(s) = \mathrm{IK}(X(s))` and its path derivatives by CasADi's
forward-mode AD of the closed form (see the package docstring); :class:`JointLine` is the seed
paper's joint interpolation.
"""

from __future__ import annotations

import math
from functools import cached_property

import casadi as ca
import numpy as np

from hybrid5.kinematics import compiled
from hybrid5.kinematics.derivatives import chain_derivatives, chain_derivatives3
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.kinematics.robot import POSE_NAMES, Robot

from ..status import InfeasibleError
from .segments import GEOMETRIC_TOL
from .tool import ToolPath

__all__ = ["WORKSPACE_CHECK_STEP", "JointLine", "JointPath", "joint_line", "path_chain_rule"]

#: Sampling step (m of s) of the workspace check done when a JointPath is built.
WORKSPACE_CHECK_STEP = 5e-4
#: Rows :meth:`JointPath.evaluate` takes uncompiled before the compiled function is built (about
#: a second; the interpreted one costs ~3 us a row more), unless the disk cache has it already.
COMPILE_AFTER_ROWS = 300_000


def path_chain_rule(dq: np.ndarray, ddq: np.ndarray, sd, sdd) -> tuple[np.ndarray, np.ndarray]:
    r"""Joint rates and accelerations along a path: :math:`\dot q = q'\dot s`,
    :math:`\ddot q = q'\ddot s + q''\dot s^2` (the chain rule along :math:`q(s(t))`).

    Parameters
    ----------
    dq, ddq : (n, 5) arrays
        :math:`q'` (rad/m) and :math:`q''` (rad/m²).
    sd, sdd : (n,) arrays
        Path speed (m/s) and acceleration (m/s²).

    Returns
    -------
    qd, qdd : (n, 5) arrays
        rad/s and rad/s².
    """
    sd = np.asarray(sd, dtype=float)[:, None]
    sdd = np.asarray(sdd, dtype=float)[:, None]
    return dq * sd, dq * sdd + ddq * sd**2


def _ik_derivatives(robot: Robot) -> ca.Function:
    """CasADi ``(X, X', X'') -> (q, q', q'')`` by forward AD of the closed-form IK, built once."""
    X, dX, ddX = (ca.SX.sym(n, 5) for n in ("X", "dX", "ddX"))
    q = robot.symbolic.ik(X)
    dq, ddq = chain_derivatives(q, X, dX, ddX)
    return ca.Function("ik_path", [X, dX, ddX], [q, dq, ddq])


def _ik_derivatives3(robot: Robot) -> ca.Function:
    """CasADi ``(X, X', X'', X''') -> (q, q', q'', q''')``, the same AD one order further."""
    X, dX, ddX, dddX = (ca.SX.sym(n, 5) for n in ("X", "dX", "ddX", "dddX"))
    q = robot.symbolic.ik(X)
    dq, ddq, dddq = chain_derivatives3(q, X, dX, ddX, dddX)
    return ca.Function("ik_path3", [X, dX, ddX, dddX], [q, dq, ddq, dddq])


class JointPath:
    r"""A tool path seen in joint space: :math:`q(s)` and its first three derivatives exactly.

    :meth:`evaluate` gives :math:`(q, q', q'')`; :meth:`evaluate3` adds
    :math:`q''' = \mathrm{IK}^{(3)}[X', X', X'] + 3\,\mathrm{IK}^{(2)}[X', X''] +
    \mathrm{IK}^{(1)} X'''` (:func:`~hybrid5.kinematics.derivatives.chain_derivatives3`), from a
    second CasADi function built on first use. :math:`q''` is continuous along the path when the
    tool path is (:attr:`curvature_jumps` empty, e.g. ``blend="smooth"``).

    Parameters
    ----------
    robot : Robot
    tool_path : ToolPath

    Raises
    ------
    InfeasibleError
        When a pose of the path is outside the workspace: ``where`` is the first failing ``s``
        (sampled every ``WORKSPACE_CHECK_STEP`` m and at every breakpoint), ``which`` names the arm
        and the condition.
    """

    def __init__(self, robot: Robot, tool_path: ToolPath):
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot: expected a Robot, got {type(robot).__name__}")
        if not isinstance(tool_path, ToolPath):
            raise InvalidInputError(f"tool_path: expected a ToolPath, got "
                                    f"{type(tool_path).__name__}")
        self.robot = robot
        self.tool_path = tool_path
        self._function = _ik_derivatives(robot)
        self._compiled = compiled.HotFunction(self._function, robot.design.digest,
                                              self._interpreted,
                                              build_after=COMPILE_AFTER_ROWS)
        n = max(2, math.ceil(tool_path.length / WORKSPACE_CHECK_STEP) + 1)
        self.check_workspace(np.union1d(np.linspace(0.0, tool_path.length, n),
                                        tool_path.breakpoints))

    #: Unit of the path parameter ``s``: the tool path's arc length.
    s_unit = "m"

    @property
    def length(self) -> float:
        return self.tool_path.length

    @property
    def breakpoints(self) -> np.ndarray:
        return self.tool_path.breakpoints

    @property
    def stops(self) -> tuple[float, ...]:
        return self.tool_path.stops

    @property
    def curvature_jumps(self) -> tuple[float, ...]:
        """Path positions where ``q''`` jumps: the tool path's ``curvature_jumps``."""
        return self.tool_path.curvature_jumps

    def require_curvature_continuity(self, what: str = "joint path", *,
                                     except_stops: bool = False) -> None:
        """Raise :class:`InvalidInputError` naming the positions where ``q''`` jumps, if any
        (``except_stops``: not at the path's stops)."""
        self.tool_path.require_curvature_continuity(what, except_stops=except_stops)

    @cached_property
    def _function3(self) -> ca.Function:
        return _ik_derivatives3(self.robot)

    def check_workspace(self, s: np.ndarray) -> None:
        """Raise :class:`InfeasibleError` at the first ``s`` whose pose is unreachable."""
        verdict = self.robot.reachability(self.tool_path(s))
        if not verdict.reachable.all():
            r = int(np.argmin(verdict.reachable))
            which = f"workspace ({verdict.describe(r)})"
            pose = ", ".join(f"{n}={v:.6g}" for n, v in zip(POSE_NAMES, self.tool_path(s[r]),
                                                             strict=True))
            raise InfeasibleError(f"path leaves the workspace at s = {s[r]:.6g} m of "
                                  f"{self.length:.6g} m ({pose}): {which}", where=float(s[r]),
                                  which=which, index=r)

    def evaluate(self, s, *, side: str = "right") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q', q'')`` at ``s`` (n,), each (n, 5): rad, rad/m, rad/m².

        One vectorised CasADi call for all ``s``; ``side`` picks the one-sided derivatives at
        breakpoints.
        """
        return self.derivatives(s, side=side)[:3]

    def derivatives(self, s, *, side: str = "right") -> tuple[np.ndarray, ...]:
        """``(q, q', q'', p', p'')`` at ``s`` (n,): the joint path as :meth:`evaluate` and the
        tool-tip path derivatives ``p', p''`` (n, 3) (m/m, 1/m) of ``tool_path.tip``, from one
        evaluation of the tool path (its first three pose components are the tip)."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        X, dX, ddX = (self.tool_path(ss, k, side=side) for k in (0, 1, 2))
        q, dq, ddq = self._compiled(X, dX, ddX)
        return q, dq, ddq, dX[:, :3], ddX[:, :3]

    def _interpreted(self, X, dX, ddX):
        f = self._function.map(X.shape[0])
        return [np.asarray(v).T for v in f(X.T, dX.T, ddX.T)]

    def evaluate3(self, s, *, side: str = "right"):
        """``(q, q', q'', q''')`` at ``s`` (n,), each (n, 5): rad, rad/m, rad/m², rad/m³.

        Like :meth:`evaluate`, one order further, by a second CasADi function built on the first
        call; ``side`` picks the one-sided values at breakpoints (``q'''`` jumps at every
        breakpoint, also where a line meets a quintic blend).
        """
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        X, dX, ddX, dddX = (self.tool_path(ss, k, side=side) for k in (0, 1, 2, 3))
        f = self._function3.map(ss.shape[0])
        q, dq, ddq, dddq = (np.asarray(v).T for v in f(X.T, dX.T, ddX.T, dddX.T))
        return q, dq, ddq, dddq

    def motion(self, s, sd, sdd, sddd=None, *, side: str = "right"):
        r"""Joint motion ``(q, qd, qdd)`` (n, 5) at path positions ``s``, speeds ``sd`` and
        accelerations ``sdd`` (n,): :math:`\dot q = q'\dot s`,
        :math:`\ddot q = q'\ddot s + q''\dot s^2` (the chain rule along the path); given the
        path jerk ``sddd``, also the joint jerk
        :math:`\dddot q = q'\dddot s + 3q''\dot s\ddot s + q'''\dot s^3` (a fourth output)."""
        if sddd is None:
            q, dq, ddq = self.evaluate(s, side=side)
            return (q, *path_chain_rule(dq, ddq, sd, sdd))
        q, dq, ddq, dddq = self.evaluate3(s, side=side)
        qd, qdd = path_chain_rule(dq, ddq, sd, sdd)
        sd = np.asarray(sd, dtype=float)[:, None]
        sdd = np.asarray(sdd, dtype=float)[:, None]
        jerk = dq * np.asarray(sddd, dtype=float)[:, None] + 3.0 * ddq * sd * sdd + dddq * sd**3
        return q, qd, qdd, jerk

    def __call__(self, s, order: int = 0, *, side: str = "right") -> np.ndarray:
        """``q`` (order 0), ``q'`` (1), ``q''`` (2) or ``q'''`` (3) at ``s``, (5,) or (n, 5)."""
        if order not in (0, 1, 2, 3):
            raise InvalidInputError(f"order = {order!r}: expected 0, 1, 2 or 3")
        out = (self.evaluate3 if order == 3 else self.evaluate)(s, side=side)[order]
        return out[0] if np.ndim(s) == 0 else out


class _TipOfJointLine:
    """Tool-tip position and its ``s``-derivatives along a joint-space line (by AD of the FK).

    Orders 0 to 2 come from one CasADi function, order 3 from a second one built on first use.
    """

    def __init__(self, robot: Robot, start: np.ndarray, direction: np.ndarray, length: float):
        q, dq = ca.SX.sym("q", 5), ca.SX.sym("dq", 5)
        tip = robot.symbolic.fk(q)[:3]
        first, second = chain_derivatives(tip, q, dq)
        self._function = ca.Function("joint_line_tip", [q, dq], [tip, first, second])
        self.robot = robot
        self.start, self.direction, self.length = start, direction, length
        self.breakpoints = np.array([0.0, length])
        self.stops: tuple[float, ...] = ()
        #: A line in joint space has q'' = 0 throughout: nothing jumps.
        self.curvature_jumps: tuple[float, ...] = ()

    def require_curvature_continuity(self, what: str = "joint path", *,
                                     except_stops: bool = False) -> None:
        """Nothing to refuse (no :attr:`curvature_jumps`)."""

    @cached_property
    def _function3(self) -> ca.Function:
        q, dq = ca.SX.sym("q", 5), ca.SX.sym("dq", 5)
        _, _, third = chain_derivatives3(self.robot.symbolic.fk(q)[:3], q, dq)
        return ca.Function("joint_line_tip3", [q, dq], [third])

    def tip(self, s, order: int = 0, *, side: str = "right") -> np.ndarray:
        if order not in (0, 1, 2, 3):
            raise InvalidInputError(f"order = {order!r}: expected 0, 1, 2 or 3")
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        q = self.start + ss[:, None] * self.direction
        args = (q.T, np.tile(self.direction, (ss.shape[0], 1)).T)
        if order == 3:
            value = np.asarray(self._function3.map(ss.shape[0])(*args)).T
        else:
            value = np.asarray(self._function.map(ss.shape[0])(*args)[order]).T
        return value[0] if np.ndim(s) == 0 else value


class JointLine(JointPath):
    r"""A straight line in joint space, :math:`q(s) = q_0 + s\,\hat d`, :math:`s \in [0, |q_1 - q_0|]`.

    The path the seed paper's controller follows between two poses (joint interpolation, its
    Fig. 9). The parameter is the joint-space arc length (rad, all five joints in one Euclidean
    metric); :math:`q' = \hat d = (q_1 - q_0)/|q_1 - q_0|`, :math:`q'' = q''' = 0`. The tool tip
    and its derivatives (orders 0 to 3) come from the closed-form FK by CasADi AD
    (``tool_path.tip``), so the TOPP layer's tool limits apply unchanged.

    Raises
    ------
    InvalidInputError
        Non-finite or wrongly shaped joints, or ``q_start == q_end``.
    InfeasibleError
        When the line leaves the workspace (checked every ``WORKSPACE_CHECK_STEP`` rad of ``s``).
    """

    s_unit = "rad"

    def __init__(self, robot: Robot, q_start, q_end):
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot: expected a Robot, got {type(robot).__name__}")
        ends = []
        for name, value in (("q_start", q_start), ("q_end", q_end)):
            arr = np.asarray(value, dtype=float)
            if arr.shape != (5,) or not np.isfinite(arr).all():
                raise InvalidInputError(f"{name} = {value!r}: expected 5 finite joint values (rad)")
            ends.append(arr)
        span = ends[1] - ends[0]
        length = float(np.linalg.norm(span))
        if length <= GEOMETRIC_TOL:
            raise InvalidInputError(f"q_start and q_end coincide (|q_end - q_start| = {length:.3g} rad)")
        self.robot = robot
        self.q_start, self.q_end = ends
        self._direction = span / length
        self.tool_path = _TipOfJointLine(robot, self.q_start, self._direction, length)
        n = max(2, math.ceil(length / WORKSPACE_CHECK_STEP) + 1)
        self.check_workspace(np.linspace(0.0, length, n))

    @property
    def length(self) -> float:
        return self.tool_path.length

    def check_workspace(self, s: np.ndarray) -> None:
        """Raise :class:`InfeasibleError` at the first ``s`` whose joints are unreachable."""
        verdict = self.robot.joint_reachability(self.q_start + s[:, None] * self._direction)
        if not verdict.reachable.all():
            r = int(np.argmin(verdict.reachable))
            which = f"workspace ({verdict.describe(r)})"
            raise InfeasibleError(f"joint line leaves the workspace at s = {s[r]:.6g} rad of "
                                  f"{self.length:.6g} rad: {which}", where=float(s[r]),
                                  which=which, index=r)

    def evaluate(self, s, *, side: str = "right") -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q', q'')`` at ``s`` (n,), each (n, 5): rad, rad/rad, rad/rad²."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        q = self.q_start + ss[:, None] * self._direction
        return q, np.tile(self._direction, (ss.shape[0], 1)), np.zeros_like(q)

    def derivatives(self, s, *, side: str = "right") -> tuple[np.ndarray, ...]:
        """``(q, q', q'', p', p'')`` at ``s`` (n,), the tip derivatives by AD of the FK."""
        ss = np.atleast_1d(np.asarray(s, dtype=float))
        return (*self.evaluate(ss, side=side), self.tool_path.tip(ss, 1, side=side),
                self.tool_path.tip(ss, 2, side=side))

    def evaluate3(self, s, *, side: str = "right"):
        """``(q, q', q'', q''')`` at ``s`` (n,), each (n, 5); ``q'' = q''' = 0``."""
        q, dq, ddq = self.evaluate(s, side=side)
        return q, dq, ddq, np.zeros_like(q)


def joint_line(robot: Robot, q_start, q_end) -> JointLine:
    """The straight joint-space path from ``q_start`` to ``q_end`` (see :class:`JointLine`)."""
    return JointLine(robot, q_start, q_end)
