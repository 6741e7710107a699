r"""The per-node fields of a workspace map and the evaluator that computes them.

At a tool-tip position :math:`P = (x, y, z)` with the wrist at the map's fixed
:math:`(\alpha, \beta)`, :class:`PointEvaluator` computes

``reachable``, ``reason``
    whether the pose :math:`(x, y, z, \alpha, \beta)` is reachable, and if not the first failing
    condition (:class:`hybrid5.kinematics.Reason`: assembly, drive range, ball-joint cone, swing
    range), from :meth:`Robot.reachability <hybrid5.kinematics.Robot.reachability>`.
``inverse_condition``
    :math:`1/\kappa(J_p) = \sigma_\min/\sigma_\max` of the delta's platform Jacobian
    :math:`J_p = \partial O_3/\partial\theta`
    (:meth:`Robot.inverse_condition <hybrid5.kinematics.Robot.inverse_condition>`).
``accel_capability``
    :math:`a_\max`, the radius of the largest ball of tool-tip accelerations that the drives can
    produce from rest within their peak joint torques, gravity included, the wrist held:
    :math:`a_\max = \min_j (\tau_{\max,j} - |g_j(q)|)/\lVert K_j\rVert` with
    :math:`K = M_{:, 1:3}(q) J_p^{-1}`, from :class:`hybrid5.kinematics.AccelerationCapability`
    (derivation in :mod:`hybrid5.kinematics.capability`; exact Lagrangian :math:`M`, :math:`g`,
    compiled once).
``swing_min``, ``swing_max``
    the interval of swing angles containing the map's :math:`\alpha` over which the pose stays
    reachable with the tool tip held at the node (:func:`swing_range`): a march outward from
    :math:`\alpha` in steps of ``swing_step`` (default 0.1 rad) until a pose fails or the swing
    limit is met, then bisection of the last step to ``swing_tol`` (default 1e-6 rad), for all
    nodes at once. A gap in the reachable swing angles narrower than ``swing_step`` can be
    stepped over.
``torque_margin``
    the static margin :math:`\min_j (\tau_{\max,j} - |g_j(q)|)/\tau_{\max,j}` (1 with no load,
    negative where the robot cannot hold itself;
    :func:`hybrid5.kinematics.capability.torque_margin`).

Optional fields (``WorkspaceConfig.stiffness``), from :class:`hybrid5.kinematics.stiffness.Stiffness`
with the design's ``[stiffness]`` table:

``first_frequency``
    the first natural frequency :math:`f_1` (Hz) of the rigid bodies on the elastic elements,
    :math:`K_q v = (2\pi f)^2 M v`.
``min_stiffness``
    the smallest eigenvalue of the tool tip's translational stiffness under a pure force (N/m).

Unreachable nodes get NaN in every float field.
"""

from __future__ import annotations

import numpy as np

from hybrid5.kinematics import AccelerationCapability, Design, Reason, Robot
from hybrid5.kinematics.capability import acceleration_capability, torque_margin
from hybrid5.kinematics.stiffness import Stiffness

from .grid import DEFAULT_SWING_STEP, DEFAULT_SWING_TOL

#: The variables of a map, in order: ``reachable`` (bool), ``reason`` (int8), then the float
#: fields (SI units).
FIELDS = ("reachable", "reason", "inverse_condition", "accel_capability", "swing_min",
          "swing_max", "torque_margin")
_FLOAT_FIELDS = FIELDS[2:]
#: Optional float fields, computed with ``stiffness=True``.
STIFFNESS_FIELDS = ("first_frequency", "min_stiffness")

#: netCDF attributes (``long_name``, ``units``, CF flags) of each variable.
VARIABLE_ATTRS = {
    "reachable": {"long_name": "pose reachable (1) or not (0)", "units": "1"},
    "reason": {
        "long_name": "first failing reachability condition (0 = reachable)", "units": "1",
        "flag_values": np.array([int(r) for r in Reason], dtype=np.int8),
        "flag_meanings": " ".join(r.name.lower() for r in Reason),
    },
    "inverse_condition": {"long_name": "inverse condition number of the delta Jacobian",
                          "units": "1"},
    "accel_capability": {
        "long_name": "radius of the ball of tool-tip accelerations reachable from rest within "
                     "the peak joint torques, gravity included, wrist held", "units": "m s-2"},
    "swing_min": {"long_name": "lower end of the reachable swing interval with the tool tip "
                               "held", "units": "rad"},
    "swing_max": {"long_name": "upper end of the reachable swing interval with the tool tip "
                               "held", "units": "rad"},
    "torque_margin": {"long_name": "static torque margin min_j (tau_max_j - |g_j|) / tau_max_j",
                      "units": "1"},
    "first_frequency": {"long_name": "first natural frequency of the compliant structure",
                        "units": "Hz"},
    "min_stiffness": {"long_name": "smallest translational stiffness of the tool tip under a "
                                   "pure force", "units": "N m-1"},
}


class PointEvaluator:
    r"""Evaluates every field of the map at tool-tip positions, for one design.

    Parameters
    ----------
    design : Design
    jit : bool
        Compile the gravity and coupling function (and, for the stiffness fields, the stiffness
        function) with the system C compiler (CasADi JIT, about a second each, once per object;
        same values).

    Attributes
    ----------
    robot : Robot
    design : Design
    capability : AccelerationCapability
        :math:`g(q)` and :math:`K(q)` of the design, compiled.
    peak_torque : (5,) array
        Joint-side torque limits (N·m).

    Notes
    -----
    :meth:`fields` is vectorised: one call of the closed-form kernels and one call of the
    compiled CasADi function :math:`q \mapsto (g(q), K(q))` per batch.
    """

    def __init__(self, design: Design, *, jit: bool = True):
        self.robot = Robot(design)
        self.design = design
        self.capability = AccelerationCapability(self.robot, jit=jit)
        self.peak_torque = self.capability.peak_torque
        self._stiffness: Stiffness | None = None
        self._jit = jit

    def gravity_and_coupling(self, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``g(q)`` (N, 5) in N·m and ``K = M[:, :3] J_p^-1`` (N, 5, 3) in N·m/(m/s²).

        :meth:`hybrid5.kinematics.AccelerationCapability.gravity_and_coupling`; ``joints`` must
        be reachable (N, 5) rows.
        """
        return self.capability.gravity_and_coupling(joints)

    def fields(self, tips: np.ndarray, alpha: float, beta: float, *,
               swing_step: float = DEFAULT_SWING_STEP,
               swing_tol: float = DEFAULT_SWING_TOL,
               stiffness: bool = False) -> dict[str, np.ndarray]:
        """Every field of the map at tool tips ``(N, 3)`` (m) with the wrist at ``(alpha, beta)``.

        Returns
        -------
        dict of (N,) arrays
            The :data:`FIELDS` (and :data:`STIFFNESS_FIELDS` with ``stiffness``): ``reachable``
            (bool), ``reason`` (int8), and float fields in SI units, NaN where unreachable.
        """
        n = tips.shape[0]
        poses = np.column_stack([tips, np.full(n, alpha), np.full(n, beta)])
        verdict = self.robot.reachability(poses)
        ok = verdict.reachable
        out = {"reachable": ok, "reason": verdict.reason.astype(np.int8)}
        for name in _FLOAT_FIELDS + (STIFFNESS_FIELDS if stiffness else ()):
            out[name] = np.full(n, np.nan)
        if not ok.any():
            return out
        joints = self.robot.ik(poses[ok])
        out["inverse_condition"][ok] = self.robot.inverse_condition(joints)
        g, coupling = self.gravity_and_coupling(joints)
        out["accel_capability"][ok] = acceleration_capability(coupling, g, self.peak_torque)
        out["torque_margin"][ok] = torque_margin(g, self.peak_torque)
        lo, hi = swing_range(self.robot, tips[ok], alpha, beta, step=swing_step, tol=swing_tol)
        out["swing_min"][ok] = lo
        out["swing_max"][ok] = hi
        if stiffness:
            if self._stiffness is None:
                self._stiffness = Stiffness(self.robot, jit=self._jit)
            out["first_frequency"][ok] = self._stiffness.frequencies(joints)[:, 0]
            out["min_stiffness"][ok] = np.linalg.eigvalsh(
                self._stiffness.translational(joints))[:, 0]
        return out


def swing_range(robot: Robot, tips: np.ndarray, alpha: float, beta: float, *,
                step: float = DEFAULT_SWING_STEP,
                tol: float = DEFAULT_SWING_TOL) -> tuple[np.ndarray, np.ndarray]:
    """Reachable swing interval ``[swing_min, swing_max]`` containing ``alpha``, tool tips held.

    For each tool tip (reachable at ``alpha``) and each direction, march from ``alpha`` in steps
    of ``step`` (the last one clipped to the swing limit) while the pose
    ``(tip, alpha', beta)`` stays reachable; then bisect the step in which it failed until it is
    shorter than ``tol``. All tips and both directions advance together, one reachability call
    per step.

    Parameters
    ----------
    tips : (N, 3) array
        Tool tips (m), each reachable at ``alpha``.
    alpha, beta : float
        Start swing and roll (rad).
    step, tol : float
        March step and final bracket width (rad).

    Returns
    -------
    swing_min, swing_max : (N,) arrays
        Reachable ends (rad): the swing limit itself where it is reached, otherwise within
        ``tol`` inside the first failing angle.
    """
    lim = robot.design.limits
    n = tips.shape[0]
    sign = np.concatenate([np.full(n, -1.0), np.full(n, 1.0)])
    limit = np.where(sign > 0, lim.alpha_max, lim.alpha_min)
    rays = np.concatenate([tips, tips])
    good = np.full(2 * n, float(alpha))
    bad = np.full(2 * n, np.nan)

    def reachable(idx, angles):
        poses = np.column_stack([rays[idx], angles, np.full(idx.size, beta)])
        return robot.reachability(poses).reachable

    active = np.flatnonzero(good != limit)
    while active.size:
        trial = good[active] + sign[active] * step
        trial = np.where(sign[active] > 0, np.minimum(trial, limit[active]),
                         np.maximum(trial, limit[active]))
        ok = reachable(active, trial)
        good[active[ok]] = trial[ok]
        bad[active[~ok]] = trial[~ok]
        active = active[ok & (trial != limit[active])]
    open_ = np.flatnonzero(~np.isnan(bad))
    while open_.size:
        mid = 0.5 * (good[open_] + bad[open_])
        ok = reachable(open_, mid)
        good[open_[ok]] = mid[ok]
        bad[open_[~ok]] = mid[~ok]
        open_ = open_[np.abs(bad[open_] - good[open_]) > tol]
    return good[:n], good[n:]

