"""The hybrid robot: validated, vectorised kinematics on top of the closed-form kernels.

``Robot(design)`` wraps the formulas of :mod:`.delta` and :mod:`.wrist` with input checks, batch
handling (``(k,)`` in gives ``(k,)`` out, ``(N, k)`` gives ``(N, k)``), reachability with reason
codes, and CasADi functions of the same formulas (:attr:`Robot.symbolic`).
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from . import as_built, delta, wrist
from . import ops as op
from .constants import LIMIT_TOLERANCE
from .design import JOINT_NAMES, Design
from .errors import InvalidInputError, UnreachablePoseError

POSE_NAMES = ("x", "y", "z", "alpha", "beta")
PLATFORM_NAMES = ("x0", "y0", "z0")
BRANCHES = ("elbow_out", "elbow_in")


class Reason(enum.IntEnum):
    """Why a pose or joint vector is unreachable (0 when it is reachable)."""

    OK = 0
    ASSEMBLY = 1  #: the forearm cannot close the loop (no real solution)
    DRIVE_MIN = 2  #: drive angle below theta_min
    DRIVE_MAX = 3  #: drive angle above theta_max
    CONE = 4  #: forearm leans out of the arm plane beyond the ball-joint cone
    SWING_MIN = 5  #: swing angle below alpha_min
    SWING_MAX = 6  #: swing angle above alpha_max
    BRANCH = 7  #: joint vector on the other IK branch than asked for (forward kinematics)

    @property
    def text(self) -> str:
        return _REASON_TEXT[self]


_REASON_TEXT = {
    Reason.OK: "reachable",
    Reason.ASSEMBLY: "forearm cannot close the loop",
    Reason.DRIVE_MIN: "drive angle below theta_min",
    Reason.DRIVE_MAX: "drive angle above theta_max",
    Reason.CONE: "forearm lean beyond the ball-joint cone",
    Reason.SWING_MIN: "swing angle below alpha_min",
    Reason.SWING_MAX: "swing angle above alpha_max",
    Reason.BRANCH: "arm on the other elbow branch",
}


@dataclass(frozen=True)
class Reachability:
    """Per-row verdict of a batch: mask, first failing condition, its arm and its excess.

    Attributes
    ----------
    reachable : (N,) bool
    reason : (N,) int
        :class:`Reason` codes, 0 where reachable.
    arm : (N,) int
        1..3 for an arm condition, 0 for the wrist or the whole delta (three-sphere assembly).
    excess : (N,) float
        By how much the first failing condition fails (rad for angle limits, dimensionless
        ``|K/rho| - 1`` or ``-discriminant / L2^2`` for assembly); 0 where reachable.
    """

    reachable: np.ndarray
    reason: np.ndarray
    arm: np.ndarray
    excess: np.ndarray

    def describe(self, row: int) -> str:
        """A sentence for one row: which arm, which condition, by how much."""
        reason = Reason(int(self.reason[row]))
        if reason is Reason.OK:
            return "reachable"
        where = f"arm {int(self.arm[row])}" if self.arm[row] else (
            "wrist" if reason in (Reason.SWING_MIN, Reason.SWING_MAX) else "delta")
        excess = float(self.excess[row])
        unit = (f"{excess:.6g} (dimensionless)" if reason is Reason.ASSEMBLY else
                f"{excess:.6g} rad ({math.degrees(excess):.4g} deg)")
        if reason is Reason.BRANCH:
            return f"{where}: {reason.text}"
        return f"{where}: {reason.text}, by {unit}"


def as_rows(values, width: int, what: str, names: tuple[str, ...]) -> tuple[np.ndarray, bool]:
    """Validate one row or a batch of rows, the input check of every batch API of the toolkit.

    Parameters
    ----------
    values : array_like
        Shape ``(width,)`` or ``(N, width)``, every value finite.
    width : int
        Number of columns.
    what : str
        The argument's name, for the error message.
    names : tuple of str
        Column names (``width`` of them), for the error message.

    Returns
    -------
    rows : (N, width) float array
    single : bool
        The input was one ``(width,)`` row (callers return one row then).

    Raises
    ------
    InvalidInputError
        Not convertible to floats, a wrong shape, or a NaN/inf (naming the row and column).
    """
    try:
        arr = np.asarray(values, dtype=float)
    except (TypeError, ValueError) as err:
        raise InvalidInputError(f"{what}: cannot convert {values!r} to a float array ({err})") from None
    if arr.ndim == 1 and arr.shape[0] == width:
        single, rows = True, arr[None, :]
    elif arr.ndim == 2 and arr.shape[1] == width:
        single, rows = False, arr
    else:
        raise InvalidInputError(
            f"{what}: expected shape ({width},) or (N, {width}) with columns {list(names)}, "
            f"got shape {arr.shape}")
    if not np.isfinite(rows).all():  # one pass in the usual case
        bad = ~np.isfinite(rows)
        r, c = np.argwhere(bad)[0]
        raise InvalidInputError(
            f"{what}: row {r}, {names[c]} = {float(rows[r, c])!r}: every value must be finite "
            f"({int(bad.sum())} non-finite value(s) in all)")
    return rows, single


def _branch_flag(branch: str) -> bool:
    if branch not in BRANCHES:
        raise InvalidInputError(f"branch = {branch!r}: expected one of {list(BRANCHES)}")
    return branch == "elbow_out"


def reachability_margins(p, thetas, ratios, alpha, limits, L2, *, leans=None):
    """Reachability margins (>= 0 when met) in checking order, with their ``(arm, Reason)``.

    One formula for numpy batches and CasADi (geometry and limits may be symbols). Per arm:
    assembly ``1 - |K/rho|`` (:func:`.delta.arm_ik`), ``theta_i - theta_min``,
    ``theta_max - theta_i`` (rad) and the cone ``sin(cone) - |h_i·p| / L2`` (dimensionless;
    ``Robot._excess`` turns a failing one into rad); then the swing range (rad). An as-built
    robot passes its forearms' ``leans`` (:func:`.as_built.leans`, the sines) instead.

    Parameters
    ----------
    p : 3-tuple
        Platform centre (m).
    thetas, ratios : 3-tuples
        Drive angles (rad) and the arms' ``K/rho`` (:func:`.delta.arm_angles`).
    alpha : like the components
        Swing angle (rad).
    limits : JointLimits
        The design's joint ranges (or an object with the same attributes).
    L2 : float or symbol
        Forearm length (m).
    """
    sin_cone = op.sin(limits.cone)
    margins, labels = [], []
    for i in range(3):
        c, s = delta.ARM_DIRECTIONS[i]
        margins += [
            1.0 - op.fabs(ratios[i]),
            thetas[i] - limits.theta_min,
            limits.theta_max - thetas[i],
            sin_cone - (op.fabs(-s * p[0] + c * p[1]) / L2 if leans is None else leans[i]),
        ]
        labels += [(i + 1, Reason.ASSEMBLY), (i + 1, Reason.DRIVE_MIN),
                   (i + 1, Reason.DRIVE_MAX), (i + 1, Reason.CONE)]
    margins += [alpha - limits.alpha_min, limits.alpha_max - alpha]
    labels += [(0, Reason.SWING_MIN), (0, Reason.SWING_MAX)]
    return margins, labels


class Robot:
    """Kinematics of one design.

    Parameters
    ----------
    design : Design
        A validated design, e.g. ``Design.load("wu2017")``.

    Notes
    -----
    Poses are ``X = (x, y, z, alpha, beta)``: tool tip (m) and the swing and roll angles (rad).
    Joints are ``q = (theta1, theta2, theta3, alpha, beta)`` (rad). Every method takes one
    ``(5,)`` row or an ``(N, 5)`` batch and returns the matching shape.

    On an as-built design (:mod:`.as_built`) IK, FK, reachability and :attr:`symbolic` ``ik``,
    ``fk``, ``margins`` are the built robot's (joints commanded, poses true: they differ by the
    encoder offsets); Jacobians, singularity measures, passive angles and :meth:`points` stay the
    drawing's (they differ by the tolerances' relative size, about 1e-3).
    """

    def __init__(self, design: Design):
        if not isinstance(design, Design):
            raise InvalidInputError(f"design: expected a Design, got {type(design).__name__}")
        self.design = design
        g = design.geometry
        self._offset, self._L1, self._L2 = g.delta_offset, g.L1, g.L2
        self._L3, self._tool_length = g.L3, g.tool_length
        self._built = None if design.as_built is None else design.as_built.vector

    def __repr__(self) -> str:
        return f"Robot(design={self.design.name!r})"

    # --- the formulas, on components (shared by numpy and CasADi) ------------------------------

    def _platform_of_pose(self, pose_cols):
        if self._built is not None:
            return as_built.platform_from_tip(pose_cols[:3], pose_cols[3], self._built)
        return wrist.platform_from_tip(pose_cols[:3], pose_cols[3], self._L3, self._tool_length)

    def _thetas_of_platform(self, p, elbow_out: bool):
        if self._built is not None:
            return as_built.arm_angles(p, self._built, elbow_out=elbow_out)
        return delta.arm_angles(p, self._offset, self._L1, self._L2, elbow_out=elbow_out)

    def _platform_of_joints(self, thetas):
        """Platform centre and discriminant of commanded drive angles (three components)."""
        if self._built is not None:
            return as_built.platform_fk(thetas, self._built)
        return delta.platform_fk(*thetas, self._offset, self._L1, self._L2)

    def _tip_of_platform(self, p, alpha_cmd):
        if self._built is not None:
            return as_built.tool_tip(p, as_built.swing_rotation(alpha_cmd, self._built), self._built)
        return wrist.tool_tip(p, alpha_cmd, self._L3, self._tool_length)

    def _wrist(self, alpha, beta, sign: float):
        """Wrist angles shifted by ``sign`` times the encoder offsets: pose = joints + offsets."""
        if self._built is None:
            return alpha, beta
        d_alpha, d_beta = as_built.wrist_offsets(self._built)
        return alpha + sign * d_alpha, beta + sign * d_beta

    def _margins(self, p, thetas, ratios, alpha):
        leans = None if self._built is None else as_built.leans(p, self._built)
        return reachability_margins(p, thetas, ratios, alpha, self.design.limits, self._L2, leans=leans)

    def _excess(self, reason: int, margin: np.ndarray) -> np.ndarray:
        """How far a failing condition fails, in its unit (rad for angles), from its margin."""
        if reason == Reason.CONE:
            lean = np.minimum(math.sin(self.design.limits.cone) - margin, 1.0)
            return np.arcsin(lean) - self.design.limits.cone
        return -margin

    # --- numpy API -------------------------------------------------------------------------------

    def reachability(self, poses, *, branch: str = "elbow_out") -> Reachability:
        """Reachability of tool poses with the first failing condition per row.

        Parameters
        ----------
        poses : (5,) or (N, 5) array
            ``(x, y, z, alpha, beta)`` in m and rad.
        branch : {"elbow_out", "elbow_in"}

        Returns
        -------
        Reachability
            Arrays of shape (N,) (shape (1,) for a single pose).
        """
        rows, _ = as_rows(poses, 5, "poses", POSE_NAMES)
        return self._pose_reachability(rows, _branch_flag(branch))[0]

    def _pose_reachability(self, rows, elbow_out):
        cols = tuple(rows.T)
        with np.errstate(all="ignore"):  # huge or unreachable rows become NaN margins
            p = self._platform_of_pose(cols)
            solved = self._thetas_of_platform(p, elbow_out)
            thetas = tuple(s[0] for s in solved)
            alpha_cmd = self._wrist(cols[3], cols[4], -1.0)[0]
            margins, labels = self._margins(p, thetas, tuple(s[1] for s in solved), alpha_cmd)
        verdict = self._first_failure(margins, labels)
        return verdict, p, thetas

    def ik(self, poses, *, branch: str = "elbow_out", strict: bool = False) -> np.ndarray:
        """Inverse kinematics: joints ``(theta1, theta2, theta3, alpha, beta)`` of tool poses.

        The wrist is inverted first (:func:`.wrist.platform_from_tip`), then each arm in closed
        form (:func:`.delta.arm_ik`); on an ideal design in blocks (:func:`.delta.ik_blocks`).

        Parameters
        ----------
        poses : (5,) or (N, 5) array
            Tool tip (m) and swing, roll (rad).
        branch : {"elbow_out", "elbow_in"}
            ``elbow_out`` (default, the conventions' branch) has the larger ``cos theta_i``.
        strict : bool
            Raise :class:`UnreachablePoseError` for the first unreachable row, not a NaN row.

        Returns
        -------
        (5,) or (N, 5) array
            Joints in rad; NaN rows where unreachable (see :meth:`reachability`).

        Raises
        ------
        InvalidInputError
            Wrong shape or non-finite values.
        UnreachablePoseError
            With ``strict=True``, naming the row, the arm, the condition and the excess.
        """
        (rows, single), elbow_out = as_rows(poses, 5, "poses", POSE_NAMES), _branch_flag(branch)
        if self._built is None:  # joints and verdict alone; the reasons only for a strict error
            joints, met = delta.ik_blocks(rows, self.design, LIMIT_TOLERANCE, elbow_out=elbow_out)
            if not strict or met.all():
                return joints[0] if single else joints
        verdict, _, thetas = self._pose_reachability(rows, elbow_out)
        joints = np.column_stack([*thetas, *self._wrist(rows[:, 3], rows[:, 4], -1.0)])
        return self._finish(joints, verdict, single, strict, rows, "pose", POSE_NAMES)

    def fk(self, joints, *, branch: str = "elbow_out", strict: bool = False) -> np.ndarray:
        """Forward kinematics: tool poses ``(x, y, z, alpha, beta)`` of joint vectors.

        The platform comes from :func:`.delta.platform_fk` (three-sphere intersection), the tool
        tip from :func:`.wrist.tool_tip`. A joint vector is reachable when it assembles, every
        limit of the conventions holds and every arm is on the requested IK branch (so that
        ``ik(fk(q)) = q``).

        Parameters
        ----------
        joints : (5,) or (N, 5) array
            ``(theta1, theta2, theta3, alpha, beta)`` in rad.
        branch : {"elbow_out", "elbow_in"}
        strict : bool
            Raise for the first unreachable row instead of returning NaN rows.

        Returns
        -------
        (5,) or (N, 5) array
            Poses (m, rad); NaN rows where unreachable (see :meth:`joint_reachability`).
        """
        rows, single = as_rows(joints, 5, "joints", JOINT_NAMES)
        verdict, p = self._joint_reachability(rows, _branch_flag(branch))
        with np.errstate(all="ignore"):
            tip = self._tip_of_platform(p, rows[:, 3])
        poses = np.column_stack([*tip, *self._wrist(rows[:, 3], rows[:, 4], 1.0)])
        return self._finish(poses, verdict, single, strict, rows, "joints", JOINT_NAMES)

    def joint_reachability(self, joints, *, branch: str = "elbow_out") -> Reachability:
        """Reachability of joint vectors (assembly, limits, branch), first failure per row."""
        rows, _ = as_rows(joints, 5, "joints", JOINT_NAMES)
        return self._joint_reachability(rows, _branch_flag(branch))[0]

    def _joint_reachability(self, rows, elbow_out):
        with np.errstate(all="ignore"):  # huge or non-assembling rows become NaN margins
            thetas = (rows[:, 0], rows[:, 1], rows[:, 2])
            sign = 1.0 if elbow_out else -1.0
            if self._built is not None:
                p, disc = as_built.platform_fk(thetas, self._built)
                branch = [sign * b for b in as_built.branch_indicators(p, thetas, self._built)]
            else:
                trig = [(np.cos(t), np.sin(t)) for t in thetas]
                centres = [delta.virtual_elbow_trig(ct, st, i, self._offset, self._L1)
                           for i, (ct, st) in enumerate(trig)]
                p, disc = delta.trilaterate(*centres, self._L2)
                branch = [sign * delta.branch_indicator_trig(p, ct, st, i, self._offset, self._L1)
                          for i, (ct, st) in enumerate(trig)]
            # an assembled delta closes every arm's loop: the IK ratios are within [-1, 1]
            margins, labels = self._margins(p, thetas, (0.0, 0.0, 0.0), rows[:, 3])
        # the delta assembles as a whole or not at all: check it before the per-arm conditions
        margins = [disc / self._L2**2, *margins, *branch]
        labels = [(0, Reason.ASSEMBLY), *labels, *((i + 1, Reason.BRANCH) for i in range(3))]
        return self._first_failure(margins, labels), p

    def _first_failure(self, margins, labels) -> Reachability:
        """First condition (in checking order) whose margin is negative or NaN, per row.

        The mask is one pass over the margins; reasons and excesses are worked out only for
        the failing rows.
        """
        n = np.broadcast_shapes(*(np.shape(m) for m in margins))[0]
        reachable = np.ones(n, dtype=bool)
        for m in margins:
            reachable &= m >= -LIMIT_TOLERANCE
        reason = np.zeros(n, dtype=np.int64)
        arm = np.zeros(n, dtype=np.int64)
        excess = np.zeros(n)
        failed = np.flatnonzero(~reachable)
        if failed.size:
            sub = np.stack([np.broadcast_to(m, (n,))[failed] for m in margins], axis=1)
            first = np.argmax(~(sub >= -LIMIT_TOLERANCE), axis=1)
            arm[failed] = np.array([a for a, _ in labels])[first]
            reason[failed] = np.array([int(r) for _, r in labels])[first]
            chosen = sub[np.arange(failed.size), first]
            amount = np.empty(failed.size)
            for code in np.unique(reason[failed]):
                sel = reason[failed] == code
                amount[sel] = self._excess(int(code), chosen[sel])
            excess[failed] = np.where(np.isnan(amount), np.inf, amount)
        return Reachability(reachable=reachable, reason=reason, arm=arm, excess=excess)

    def _finish(self, out, verdict, single, strict, rows, what, names):
        bad = ~verdict.reachable
        if strict and bad.any():
            r = int(np.argmax(bad))
            values = ", ".join(f"{n}={v:.6g}" for n, v in zip(names, rows[r], strict=True))
            raise UnreachablePoseError(
                f"{what} row {r} ({values}) is unreachable: {verdict.describe(r)}",
                row=r, arm=int(verdict.arm[r]), reason=Reason(int(verdict.reason[r])),
                excess=float(verdict.excess[r]))
        out[bad] = np.nan
        return out[0] if single else out

    def ik_platform(self, platform, *, branch: str = "elbow_out") -> np.ndarray:
        """Drive angles (rad) for platform centres ``(x0, y0, z0)`` (m); NaN where no solution.

        Only the assembly is checked here, not the limits: use :meth:`ik` for poses.
        """
        rows, single = as_rows(platform, 3, "platform", PLATFORM_NAMES)
        with np.errstate(all="ignore"):
            thetas = self._thetas_of_platform(tuple(rows.T), _branch_flag(branch))
        out = np.column_stack([t[0] for t in thetas])
        return out[0] if single else out

    def fk_platform(self, thetas) -> np.ndarray:
        """Platform centres (m) for drive angles ``(theta1, theta2, theta3)`` (rad).

        Only the assembly is checked here (NaN where the forearms cannot meet).
        """
        rows, single = as_rows(thetas, 3, "thetas", JOINT_NAMES[:3])
        with np.errstate(all="ignore"):
            p, _ = self._platform_of_joints(tuple(rows.T))
        out = np.column_stack(p)
        return out[0] if single else out

    def _platform_state(self, joints):
        rows, single = as_rows(joints, 5, "joints", JOINT_NAMES)
        thetas = (rows[:, 0], rows[:, 1], rows[:, 2])
        with np.errstate(all="ignore"):
            p, _ = delta.platform_fk(*thetas, self._offset, self._L1, self._L2)
        return rows, single, p, thetas

    def platform_jacobian(self, joints) -> np.ndarray:
        """``dO3/dtheta`` (m/rad), shape (3, 3) or (N, 3, 3); see :func:`.delta.platform_jacobian`."""
        _, single, p, thetas = self._platform_state(joints)
        rows, _, _ = delta.platform_jacobian(p, thetas, self._offset, self._L1)
        jac = np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)
        return jac[0] if single else jac

    def tool_jacobian(self, joints) -> np.ndarray:
        r"""Pose-rate Jacobian :math:`\partial X/\partial q` (5 x 5), shape (5, 5) or (N, 5, 5).

        .. math::
            \dot X = \begin{pmatrix} J_p & (L_4 + L_5)\,a'(\alpha) & 0 \\
            0 & 1 & 0 \\ 0 & 0 & 1 \end{pmatrix} \dot q,
            \qquad a'(\alpha) = (-\cos\alpha, 0, \sin\alpha).

        Rows ``(x, y, z, alpha, beta)``, columns ``(theta1, theta2, theta3, alpha, beta)``.
        """
        rows, single, p, thetas = self._platform_state(joints)
        jp, _, _ = delta.platform_jacobian(p, thetas, self._offset, self._L1)
        da = wrist.tool_axis_derivative(rows[:, 3])
        n = rows.shape[0]
        jac = np.zeros((n, 5, 5))
        for r in range(3):
            for c in range(3):
                jac[:, r, c] = jp[r][c]
            jac[:, r, 3] = self._tool_length * da[r]
        jac[:, 3, 3] = 1.0
        jac[:, 4, 4] = 1.0
        return jac[0] if single else jac

    def inverse_condition(self, joints) -> np.ndarray:
        """Inverse condition number of the delta Jacobian, in [0, 1]; shape () or (N,)."""
        _, single, p, thetas = self._platform_state(joints)
        jp, _, _ = delta.platform_jacobian(p, thetas, self._offset, self._L1)
        out = delta.inverse_condition(jp)
        return out[0] if single else out

    def singular_values(self, joints) -> np.ndarray:
        """Singular values of the delta Jacobian (m/rad), descending; shape (3,) or (N, 3)."""
        _, single, p, thetas = self._platform_state(joints)
        jp, _, _ = delta.platform_jacobian(p, thetas, self._offset, self._L1)
        out = np.column_stack(delta.singular_values(jp))
        return out[0] if single else out

    def singularity_measures(self, joints) -> tuple[np.ndarray, np.ndarray]:
        """``(inverse, direct)`` distances to singularity in [0, 1] (see
        :func:`.delta.singularity_measures`); each of shape () or (N,)."""
        _, single, p, thetas = self._platform_state(joints)
        serial, parallel = delta.singularity_measures(p, thetas, self._offset, self._L1, self._L2)
        return (serial[0], parallel[0]) if single else (serial, parallel)

    def passive_angles(self, joints) -> np.ndarray:
        r"""Passive angles of each forearm, shape (3, 2) or (N, 3, 2): ``(eta_i, gamma_i)``.

        With the forearm :math:`w_i = C_i - B_i` written in arm ``i``'s frame
        :math:`(u_i, h_i, e_z)`,
        :math:`w_i = L_2(\cos\gamma_i\cos(\theta_i + \eta_i)\,u_i + \sin\gamma_i\,h_i
        - \cos\gamma_i\sin(\theta_i + \eta_i)\,e_z)`: :math:`\eta_i` is the elbow's in-plane
        angle from the drive arm's direction (positive down, like :math:`\theta_i`) and
        :math:`\gamma_i` the lean out of the arm plane (signed, toward :math:`+h_i`).
        """
        _, single, p, thetas = self._platform_state(joints)
        w = delta.forearm_vectors(p, thetas, self._offset, self._L1)
        out = np.empty((p[0].shape[0], 3, 2))
        for i in range(3):
            c, s = delta.ARM_DIRECTIONS[i]
            w_u = c * w[i][0] + s * w[i][1]
            w_h = -s * w[i][0] + c * w[i][1]
            out[:, i, 0] = np.arctan2(-w[i][2], w_u) - thetas[i]
            out[:, i, 1] = np.arcsin(np.clip(w_h / self._L2, -1.0, 1.0))
        return out[0] if single else out

    def points(self, joints) -> dict[str, np.ndarray]:
        """Key points for drawing and checking, each (N, 3) or (N, 3, 3) for per-arm points.

        Keys: ``A`` hinges, ``B`` elbows, ``C`` platform joints (per arm, shape (N, 3, 3) with
        the arm on axis 1), ``O3`` platform centre, ``G`` swing centre, ``P`` tool tip, and
        ``R_tool`` the tool orientation (N, 3, 3). Single rows drop the leading axis.
        """
        rows, single, p, thetas = self._platform_state(joints)
        g = self.design.geometry
        n = rows.shape[0]
        hinge, elbows, joints_c = (np.empty((n, 3, 3)) for _ in range(3))
        for i in range(3):
            c, s = delta.ARM_DIRECTIONS[i]
            hinge[:, i] = (g.R * c, g.R * s, 0.0)
            elbows[:, i] = np.column_stack(delta.elbow(thetas[i], i, g.R, g.L1))
            joints_c[:, i] = np.column_stack((p[0] + g.r * c, p[1] + g.r * s, p[2]))
        out = {
            "A": hinge, "B": elbows, "C": joints_c,
            "O3": np.column_stack(p),
            "G": np.column_stack(wrist.swing_centre(p, g.L3)),
            "P": np.column_stack(wrist.tool_tip(p, rows[:, 3], g.L3, g.tool_length)),
            "R_tool": np.stack([np.stack(np.broadcast_arrays(*r), axis=-1)
                                for r in wrist.tool_rotation(rows[:, 3], rows[:, 4])], axis=-2),
        }
        return {k: v[0] for k, v in out.items()} if single else out

    # --- CasADi ----------------------------------------------------------------------------------

    @cached_property
    def symbolic(self) -> SymbolicKinematics:
        """CasADi functions of the same formulas, built once per robot."""
        return SymbolicKinematics(self)


class SymbolicKinematics:
    """CasADi ``Function`` objects of the robot's kinematics (SX graphs, built once).

    Attributes
    ----------
    ik : casadi.Function
        ``q = ik(X)``, 5 -> 5, elbow-out branch.
    fk : casadi.Function
        ``X = fk(q)``, 5 -> 5.
    platform_jacobian : casadi.Function
        ``J_p = platform_jacobian(q)``, 5 -> 3 x 3.
    tool_jacobian : casadi.Function
        ``dX/dq = tool_jacobian(q)``, 5 -> 5 x 5.
    inverse_condition : casadi.Function
        5 -> 1.
    margins : casadi.Function
        ``m = margins(X)``, 5 -> 14 reachability margins (>= 0 when met), in the order of
        :meth:`Robot.reachability`.

    Use ``f.map(N)`` for batches, or call the kernels of :mod:`.delta` and :mod:`.wrist`
    directly with symbolic geometry for synthesis.
    """

    def __init__(self, robot: Robot):
        X, q = ca.SX.sym("X", 5), ca.SX.sym("q", 5)
        pose, joints = tuple(X[i] for i in range(5)), tuple(q[i] for i in range(5))
        p = robot._platform_of_pose(pose)
        solved = robot._thetas_of_platform(p, True)
        thetas = tuple(s[0] for s in solved)
        wrist_q = robot._wrist(X[3], X[4], -1.0)
        self.ik = ca.Function("ik", [X], [ca.vertcat(*thetas, *wrist_q)], ["X"], ["q"])
        margins, _ = robot._margins(p, thetas, tuple(s[1] for s in solved), wrist_q[0])
        self.margins = ca.Function("margins", [X], [ca.vertcat(*margins)], ["X"], ["m"])
        offset, L1 = robot._offset, robot._L1
        pq, _ = robot._platform_of_joints(joints[:3])
        tip = robot._tip_of_platform(pq, q[3])
        self.fk = ca.Function("fk", [q], [ca.vertcat(*tip, *robot._wrist(q[3], q[4], 1.0))],
                              ["q"], ["X"])
        jp, _, _ = delta.platform_jacobian(pq, joints[:3], offset, L1)
        jp_mx = ca.vertcat(*(ca.horzcat(*r) for r in jp))
        self.platform_jacobian = ca.Function("platform_jacobian", [q], [jp_mx], ["q"], ["J"])
        da = wrist.tool_axis_derivative(q[3])
        top = ca.horzcat(jp_mx, robot._tool_length * ca.vertcat(*da), ca.SX.zeros(3, 1))
        wrist_rows = ca.horzcat(ca.SX.zeros(2, 3), ca.SX.eye(2))
        self.tool_jacobian = ca.Function(
            "tool_jacobian", [q], [ca.vertcat(top, wrist_rows)], ["q"], ["J"])
        self.inverse_condition = ca.Function(
            "inverse_condition", [q], [delta.inverse_condition(jp)], ["q"], ["k"])
