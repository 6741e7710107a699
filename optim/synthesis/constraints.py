r"""The synthesis NLPs' constraint rows, written once on symbolic geometry (CasADi).

The constraints are the project's own closed-form kernels (:mod:`hybrid5.kinematics.delta`,
:mod:`hybrid5.kinematics.wrist` and ``Robot``'s margin and IK formulas) evaluated with CasADi
symbols for the geometry, so the NLP and the numpy checks (:mod:`.judge`) are the same formulas.

Kinematic rows, per sample of the prescribed cylinder: every reachability margin of
:meth:`hybrid5.kinematics.Robot.reachability` >= 0 (assembly :math:`1 - |K/\rho|`, drive range,
ball-joint cone :math:`\sin(\text{cone}) - |h_i\cdot p|/L_2`) and the inverse condition number
:math:`\kappa^{-1} = \sigma_\min(J_p)/\sigma_\max(J_p) \ge k`.

Smooth conditioning constraint
------------------------------
The closed-form singular values (:func:`~hybrid5.kinematics.delta.singular_values`) go through an
``arccos`` whose derivative is infinite at a repeated singular value, which is every point of the
robot's axis :math:`x = y = 0`. The NLP therefore uses the equivalent semidefinite form: with
:math:`G = \hat J^T\hat J`, :math:`\hat J = J_p/L_1` (dimensionless), and one auxiliary
:math:`u > 0` per sample,

.. math::
    \kappa^{-1}(J_p) \ge k \iff \exists u > 0:\ uI - G \succeq 0,\ G - k^2 u I \succeq 0,

(the first bounds :math:`\sigma_\max^2 \le u`, the second :math:`\sigma_\min^2 \ge k^2 u`). A
symmetric 3x3 matrix :math:`M` is positive semidefinite exactly when the coefficients of its
characteristic polynomial :math:`\det(tI + M) = t^3 + c_1 t^2 + c_2 t + c_3` are all >= 0
(:math:`c_1 = \operatorname{tr}M`, :math:`c_2` the sum of the principal 2x2 minors,
:math:`c_3 = \det M`): they are the elementary symmetric polynomials of the eigenvalues, and a
cubic with non-negative coefficients has no positive root. The constraints are
:math:`c_1/u \ge 0`, :math:`c_2/u^2 \ge 0`, :math:`c_3/u^3 \ge 0` for both matrices:
polynomials in the entries of :math:`J_p`, smooth everywhere, exact (no margin), and
scale-free. The solution is always rechecked with the numpy
:meth:`~hybrid5.kinematics.Robot.inverse_condition` on a denser sampling (:func:`.judge.recheck`).

The NLPs impose these constraints on the samples of :func:`symmetric_samples` only: by the
delta's :math:`D_3` symmetry, arm 1's margins on a half turn and the conditioning on a 60° wedge
are exactly every constraint on every sample (872 rows instead of 4 412 at level 1).

Cycle rows, per gridpoint of the standard cycle
(:class:`~hybrid5.optim.synthesis.codesign.CycleNLP`): the path coefficients of the joint torques
and speeds (:func:`cycle_coefficient_function`) and the rows formed from them with the path speed
and acceleration (:func:`cycle_rows`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import casadi as ca
import numpy as np

from hybrid5.kinematics import delta, wrist
from hybrid5.kinematics.derivatives import chain_derivatives
from hybrid5.kinematics.design import Design
from hybrid5.kinematics.dynamics import DESIGN_PATH_VALUES, design_path_coefficients
from hybrid5.kinematics.robot import reachability_margins
from hybrid5.kinematics.stiffness import design_frequency_function

from ..limits import JointSpeedLimit, JointTorqueLimit, PathPoint
from .space import PrescribedCylinder

__all__ = [
    "CYCLE_ROW_NAMES",
    "MARGIN_SAFETY",
    "N_CONDITION",
    "N_MARGINS",
    "OFFSET_CLEARANCE",
    "coefficient_blocks",
    "cycle_coefficient_function",
    "cycle_row_function",
    "cycle_rows",
    "frequency_block",
    "frequency_point_function",
    "kinematic_block",
    "nlp_point_functions",
    "one_sided_samples",
    "point_function",
    "symmetric_samples",
]

#: Number of reachability margins per sample (assembly, drive min, drive max, cone; 3 arms).
N_MARGINS = 12
#: Number of conditioning constraints per sample (two 3x3 matrices, three coefficients each).
N_CONDITION = 6
#: Every sampled constraint is imposed with this much to spare, so that IPOPT's residual
#: infeasibility (<= ``constr_viol_tol``) never shows as a violation in the numpy check.
MARGIN_SAFETY = 1e-9
#: Keep the virtual elbows' triangle counter-clockwise (``Design`` requires
#: R - r + L1 cos(theta) > 0 over the drive range): this much (m) is imposed in the NLP.
OFFSET_CLEARANCE = 1e-3


# --- kinematic rows ------------------------------------------------------------------------------


def _psd_coefficients(m, scale):
    r""":math:`(c_1/s, c_2/s^2, c_3/s^3)` of :math:`\det(tI + M)` for a symmetric 3x3 ``m``."""
    c1 = m[0, 0] + m[1, 1] + m[2, 2]
    c2 = (m[0, 0] * m[1, 1] - m[0, 1] ** 2 + m[0, 0] * m[2, 2] - m[0, 2] ** 2
          + m[1, 1] * m[2, 2] - m[1, 2] ** 2)
    c3 = ca.det(m)
    return [c1 / scale, c2 / scale**2, c3 / scale**3]


def _ik_on_geometry(tip, alpha, values: Mapping[str, Any], design: Design):
    """Platform centre and ``delta.arm_angles`` of a tool tip, geometry possibly symbolic.

    The very composition ``Robot`` uses (:func:`.wrist.platform_from_tip`, then
    :func:`.delta.arm_angles`, elbow-out), with ``values["R-r"], ["L1"], ["L2"], ["L3"]`` as
    floats or CasADi symbols; ``L4 + L5`` is the design's.
    """
    p = wrist.platform_from_tip(tip, alpha, values["L3"], design.geometry.tool_length)
    return p, delta.arm_angles(p, values["R-r"], values["L1"], values["L2"])


def _point_expressions(design: Design):
    """Symbols ``tip (3), geo (4) = (R-r, L1, L2, L3), u, k`` and, as SX, the 12 reachability
    margins (arm by arm, as ``Robot``'s; the swing margins are constant at alpha = 0 and left
    out) and the 6 characteristic-polynomial coefficients of ``uI - G`` and ``G - k^2 u I``
    (module docstring) of one sample."""
    tip = ca.SX.sym("tip", 3)
    geo = ca.SX.sym("geo", 4)
    u = ca.SX.sym("u")
    k = ca.SX.sym("k")
    values = dict(zip(("R-r", "L1", "L2", "L3"), (geo[i] for i in range(4)), strict=True))
    p, solved = _ik_on_geometry((tip[0], tip[1], tip[2]), 0.0, values, design)
    thetas = tuple(s[0] for s in solved)
    margins, _ = reachability_margins(p, thetas, tuple(s[1] for s in solved), 0.0, design.limits,
                                      values["L2"])
    rows, _, _ = delta.platform_jacobian(p, thetas, values["R-r"], values["L1"])
    jac = ca.vertcat(*(ca.horzcat(*r) for r in rows)) / values["L1"]
    gram = jac.T @ jac
    eye = ca.SX.eye(3)
    cond = _psd_coefficients(u * eye - gram, u) + _psd_coefficients(gram - k**2 * u * eye, u)
    return (tip, geo, u, k), margins[:N_MARGINS], cond


def point_function(design: Design) -> ca.Function:
    """CasADi function ``(tip (3), geo (4), u, k) -> g (18)`` of one sample: the 12 margins
    (arm by arm: assembly, drive min, drive max, cone), then the 6 conditioning coefficients
    (module docstring); ``geo = (R-r, L1, L2, L3)``. For the checks (:func:`.judge.point_values`)
    and the tests; the NLPs use :func:`nlp_point_functions`."""
    (tip, geo, u, k), margins, cond = _point_expressions(design)
    return ca.Function("synthesis_point", [tip, geo, u, k], [ca.vertcat(*margins, *cond)],
                       ["tip", "geo", "u", "k"], ["g"])


def nlp_point_functions(design: Design) -> tuple[ca.Function, ca.Function]:
    """The NLPs' two per-sample functions: ``(tip, geo) -> arm 1's 4 margins`` and
    ``(tip, geo, u, k) -> 6 conditioning coefficients`` (see :func:`symmetric_samples`)."""
    (tip, geo, u, k), margins, cond = _point_expressions(design)
    arm1 = ca.Function("synthesis_arm1", [tip, geo], [ca.vertcat(*margins[:4])],
                       ["tip", "geo"], ["g"])
    conditioning = ca.Function("synthesis_condition", [tip, geo, u, k], [ca.vertcat(*cond)],
                               ["tip", "geo", "u", "k"], ["g"])
    return arm1, conditioning


def symmetric_samples(workspace: PrescribedCylinder, level: int = 1) -> tuple[np.ndarray, np.ndarray]:
    r"""The samples of ``workspace.samples(level)`` that carry the NLPs' constraints.

    The delta is symmetric under the dihedral group :math:`D_3` (three identical arms at
    :math:`\varphi_i = 0°, 120°, 240°`; reflection in each arm's plane), and so is the
    sampling (azimuths every :math:`15°/\text{level}`). Arm :math:`i`'s margins at a point
    are arm 1's at the point turned by :math:`-\varphi_i`, and arm 1's are even in :math:`y`
    (its drive angle depends on :math:`x`, :math:`y^2`, :math:`z`; its cone margin on
    :math:`|y|`), so arm 1's four margins on the azimuths :math:`[0°, 180°]` are all twelve
    margins on every sample. The singular values of :math:`J_p` are invariant under the whole
    group (:math:`J_p` of the image is :math:`J_p` turned or reflected, rows permuted), so the
    conditioning needs the wedge :math:`[0°, 60°]` only. The reduction is exact; every optimum
    is still checked with numpy on every sample and on the dense sampling.

    Returns
    -------
    reach, conditioning : (N, 5) arrays
        135 and 55 poses at level 1 (of 245).
    """
    return workspace.samples(level, sector=180.0), workspace.samples(level, sector=60.0)


def kinematic_block(workspace: PrescribedCylinder, level: int, values: Mapping[str, Any], u, k,
                    design: Design) -> tuple[Any, list[float], list[float]]:
    """The kinematic constraints ``g`` (MX) with their bounds, for symbolic design values.

    Arm 1's 4 margins on the reach samples of :func:`symmetric_samples` and the 6 conditioning
    coefficients (one ``u`` each, in ``u``) on its conditioning samples, all >=
    :data:`MARGIN_SAFETY`; then ``R - r + L1 cos(theta) >=`` :data:`OFFSET_CLEARANCE` at both
    drive limits (what ``Design`` requires of the virtual elbows).
    """
    arm1, conditioning = nlp_point_functions(design)
    reach, cond = symmetric_samples(workspace, level)
    geo = ca.vertcat(values["R-r"], values["L1"], values["L2"], values["L3"])
    margins = arm1.map(reach.shape[0])(reach[:, :3].T, ca.repmat(geo, 1, reach.shape[0]))
    coefficients = conditioning.map(cond.shape[0])(cond[:, :3].T, ca.repmat(geo, 1, cond.shape[0]),
                                                   ca.vec(u).T, k)
    lim = design.limits
    extra = [values["R-r"] + values["L1"] * math.cos(t) for t in (lim.theta_min, lim.theta_max)]
    n_rows = 4 * reach.shape[0] + N_CONDITION * cond.shape[0]
    lbg = [MARGIN_SAFETY] * n_rows + [OFFSET_CLEARANCE] * 2
    ubg = [math.inf] * (n_rows + 2)
    return ca.vertcat(ca.vec(margins), ca.vec(coefficients), *extra), lbg, ubg


def frequency_point_function(design: Design, f_min: float) -> ca.Function:
    r"""``(pose (5), design (5) = (R-r, L1, L2, L3, gear)) -> rows (5)``, all >= 0 iff the first
    natural frequency at the tool pose is :math:`f_1 \ge f_\min` (Hz).

    The joints come from the closed-form IK on the symbolic geometry (:func:`_ik_on_geometry`),
    the rows from :func:`hybrid5.kinematics.stiffness.design_frequency_function` (the
    characteristic-polynomial coefficients of :math:`D(K_q - (2\pi f_\min)^2 M)D`), with the
    design's ``[stiffness]`` table (or its defaults).
    """
    pose, x = ca.SX.sym("pose", 5), ca.SX.sym("design", len(DESIGN_PATH_VALUES))
    values = dict(zip(("R-r", "L1", "L2", "L3"), (x[i] for i in range(4)), strict=True))
    _, solved = _ik_on_geometry((pose[0], pose[1], pose[2]), pose[3], values, design)
    q = ca.vertcat(*(s[0] for s in solved), pose[3], pose[4])
    rows = design_frequency_function(design, f_min)(q, x)
    return ca.Function("frequency_rows", [pose, x], [rows], ["pose", "design"], ["rows"])


def frequency_block(poses: np.ndarray, values: Mapping[str, Any], design: Design,
                    f_min: float) -> tuple[Any, list[float], list[float]]:
    r"""The rows of :func:`frequency_point_function` at tool poses ``(N, 5)`` for (symbolic)
    design values, with their bounds (>= 0): the constraint :math:`f_1 \ge f_\min` for a
    synthesis NLP. ``values`` holds ``R-r, L1, L2, L3`` and optionally ``gear``.
    """
    gear = values.get("gear", float(design.drives.gear_ratio[0]))
    x = ca.vertcat(values["R-r"], values["L1"], values["L2"], values["L3"], gear)
    n = poses.shape[0]
    rows = frequency_point_function(design, f_min).map(n)(np.asarray(poses, dtype=float).T,
                                                         ca.repmat(x, 1, n))
    return ca.vec(rows), [0.0] * (5 * n), [math.inf] * (5 * n)


# --- cycle rows ------------------------------------------------------------------------------------


def cycle_coefficient_function(design: Design) -> ca.Function:
    r"""CasADi ``(X, X', X'' (5 each), design (5)) -> coefficients (20, 1)`` at one gridpoint.

    The joint path is the closed-form IK with symbolic geometry (the composition ``Robot``
    uses), :math:`q' = \partial q/\partial X\,X'`, :math:`q'' = \partial q'/\partial X\,X' +
    \partial q/\partial X\,X''` by forward AD (``casadi.jtimes``), as in
    :class:`hybrid5.optim.paths.JointPath`; the torque coefficients and limits come from
    :func:`hybrid5.kinematics.dynamics.design_path_coefficients`. Coefficients, stacked:
    :math:`A/\tau_{max}, B/\tau_{max}, C/\tau_{max}, q'/\dot q_{max}` (5 each; split them with
    :func:`coefficient_blocks`). ``design`` holds the values of
    :data:`~hybrid5.kinematics.dynamics.DESIGN_PATH_VALUES`. The path inputs are declared
    non-differentiable (``is_diff_in``): the NLP's path samples are constants, so CasADi's AD
    only seeds the design values.
    """
    X, dX, ddX = (ca.SX.sym(n, 5) for n in ("X", "dX", "ddX"))
    x = ca.SX.sym("design", len(DESIGN_PATH_VALUES))
    values = dict(zip(DESIGN_PATH_VALUES, (x[i] for i in range(x.shape[0])), strict=True))
    _, solved = _ik_on_geometry((X[0], X[1], X[2]), X[3], values, design)
    q = ca.vertcat(*(s[0] for s in solved), X[3], X[4])
    dq, ddq = chain_derivatives(q, X, dX, ddX)
    A, B, C, torque_limit, speed_limit = design_path_coefficients(design)(q, dq, ddq, x)
    coefficients = ca.vertcat(A / torque_limit, B / torque_limit, C / torque_limit,
                              dq / speed_limit)
    return ca.Function("cycle_coefficients", [X, dX, ddX, x], [coefficients],
                       ["X", "dX", "ddX", "design"], ["coefficients"],
                       {"is_diff_in": [False, False, False, True]})


def coefficient_blocks(coefficients) -> tuple[Any, Any, Any, Any]:
    r"""``(A, B, C, q')`` ``(5, m)`` each, divided by their limits, from the ``(20, m)`` output of
    :func:`cycle_coefficient_function` at ``m`` gridpoints (SX, MX or numpy)."""
    return tuple(coefficients[5 * i:5 * i + 5, :] for i in range(4))


#: The limits of the cycle NLP, from the one limit model: the design's torque and speed limits,
#: with unit bounds because the coefficients come divided by the (design-dependent) limits.
CYCLE_LIMITS = (JointTorqueLimit(np.ones(5)), JointSpeedLimit(np.ones(5)))
#: Names of the 10 rows of :func:`cycle_rows`.
CYCLE_ROW_NAMES = tuple(name for term in CYCLE_LIMITS for name in term.labels)


def cycle_rows(A, B, C, dq, sd, sdd) -> tuple[Any, tuple[str, ...]]:
    r"""The cycle NLP's limit rows at ``m`` gridpoints, and their names.

    This is the one place that turns path coefficients into the cycle NLP's torque and speed
    rows: :class:`~hybrid5.optim.synthesis.codesign.CycleNLP` applies it at both ends of every
    interval, :func:`cycle_row_function` wraps it for the checks.

    Parameters
    ----------
    A, B, C : (5, m) SX or MX
        Coefficients of the joint torques :math:`\tau = A\ddot s + B\dot s^2 + C`, each divided
        by the joint torque limit :math:`\tau_{max}` (:func:`coefficient_blocks`).
    dq : (5, m) SX or MX
        :math:`q'`, divided by the joint speed limit :math:`\dot q_{max}`.
    sd, sdd : (1, m) SX or MX
        Path speed :math:`\dot s` and acceleration :math:`\ddot s` at the gridpoints.

    Returns
    -------
    rows : (10, m) SX or MX
        Joint torques :math:`(A\ddot s + B\dot s^2 + C)/\tau_{max}` (5), then joint speeds
        :math:`\dot s\,q'/\dot q_{max}` (5): each within [-1, 1] exactly when its limit holds.
    names : tuple of str
        The name of each row, :data:`CYCLE_ROW_NAMES`.
    """
    point = PathPoint(dq=dq, torque=(A, B, C))
    rows = ca.vertcat(*(term.path_value(point, sd, sdd) for term in CYCLE_LIMITS))
    return rows, CYCLE_ROW_NAMES


def cycle_row_function(design: Design) -> ca.Function:
    r"""CasADi ``(X, X', X'' (5 each), design (5), sd, a) -> rows (10)`` at one gridpoint:
    :func:`cycle_rows` of :func:`cycle_coefficient_function` (for the checks; the NLP maps the
    coefficient function and forms the rows outside it, so that its AD seeds the heavy kinematic
    and dynamic formulas with the design values only)."""
    coefficients = cycle_coefficient_function(design)
    X, dX, ddX, x = coefficients.sx_in()
    sd, a = ca.SX.sym("sd"), ca.SX.sym("a")
    rows, _ = cycle_rows(*coefficient_blocks(coefficients(X, dX, ddX, x)), sd, a)
    return ca.Function("cycle_rows", [X, dX, ddX, x, sd, a], [rows],
                       ["X", "dX", "ddX", "design", "sd", "a"], ["rows"])


def one_sided_samples(path, s: np.ndarray) -> tuple[list[np.ndarray], list[int], list[int]]:
    """Path samples ``X, X', X''`` (each ``(5, n)``) at which the cycle NLP evaluates its
    coefficients, and the columns of the right-sided samples at ``s[:-1]`` and the left-sided at
    ``s[1:]`` (one per interval).

    Every gridpoint is sampled once (right-sided, the last one left-sided), plus once more
    left-sided where the one-sided derivatives differ (a breakpoint where ``X''`` jumps):
    elsewhere both sides are the same numbers, so evaluating them once halves the work
    without changing the NLP.
    """
    n = s.shape[0]
    right = [path(s[:-1], order, side="right") for order in (0, 1, 2)]
    left = [path(s[1:], order, side="left") for order in (0, 1, 2)]
    # left[.][j] is at gridpoint j + 1; compare it with right[.][j + 1] at the interior points.
    differs = np.flatnonzero(np.any([(r[1:] != lft[:-1]).any(axis=1)
                                     for r, lft in zip(right, left, strict=True)], axis=0)) + 1
    samples = [np.vstack([r, lft[-1:], lft[differs - 1]]).T for r, lft in zip(right, left, strict=True)]
    extra = {j: n + i for i, j in enumerate(differs)}
    return samples, list(range(n - 1)), [extra.get(j, j) for j in range(1, n)]
