r"""The check of a minimum-time trajectory between its nodes.

The NLP imposes its constraints at the nodes and interval midpoints only
(:mod:`hybrid5.optim.mintime.transcription`); :func:`verify_trajectory` samples every interval
at ``VERIFY_DENSITY`` points on the exact polynomial :math:`q_k + \tau\dot q_k +
\tfrac12\tau^2\ddot q_k` and checks every limit of the trajectory's
:class:`~hybrid5.optim.limits.MotionLimits` there with the limit model's own
:meth:`~hybrid5.optim.limits.Limit.ratios`: torques from the numpy inverse dynamics, tool speed from
the analytic tool Jacobian, tool acceleration by central differences of the forward kinematics,
independently of the NLP's CasADi graph; floor and box clearances from the forward kinematics.
The record is the project's one :class:`~hybrid5.optim.verify.Verification`.
"""

from __future__ import annotations

import numpy as np

from ..limits import MotionState
from ..verify import VERIFY_DENSITY, VERIFY_TOL, Verification, check_motion, sample_grid
from .result import MinTimeResult, polynomial_state, tip_motion
from .scene import BODY_NAMES, body_segments, capsule_lowest

__all__ = ["CLEARANCE_TOL", "verify_trajectory"]

#: Allowed penetration (m) of the floor or a box between the constrained points.
CLEARANCE_TOL = 1e-4


def verify_trajectory(result: MinTimeResult, *, density: int = VERIFY_DENSITY,
                      tol: float = VERIFY_TOL,
                      clearance_tol: float = CLEARANCE_TOL) -> Verification:
    r"""Resample a minimum-time trajectory inside every interval and recompute every limit.

    Each interval is sampled at ``density`` points, both ends included (the right end with that
    interval's acceleration), on the exact polynomial :math:`q_k + \tau\dot q_k +
    \tfrac12\tau^2\ddot q_k`; every limit is checked by :func:`hybrid5.optim.verify.check_motion`,
    the floor and the boxes by the forward kinematics (:meth:`KeepOutBox.depth`), and with
    bodies the tool and wrist capsules exactly (:meth:`KeepOutBox.capsule_depth`, the floor by
    :func:`~hybrid5.optim.mintime.scene.capsule_lowest`); record names ``floor (tool)``,
    ``keep-out NAME (wrist)``, ...

    Returns
    -------
    Verification
        With times ``t`` of the worst samples (no path position: the path is free).
    """
    t, interval, _ = sample_grid(result.t, max(int(density), 2))
    k = interval
    q, qd, qdd = polynomial_state(result.q[k], result.qd[k], result.qdd[k], t - result.t[k])
    vel, acc = tip_motion(result.robot, q, qd, qdd)
    state = MotionState(q, qd, qdd, tip_velocity=vel, tip_acceleration=acc,
                        dynamics=result.dynamics)
    pose = result.robot.fk(q)
    tip = pose[:, :3]
    depths = []
    if result.floor is not None:
        depths.append(("floor", result.floor - tip[:, 2]))
    depths += [(f"keep-out {b.name}", b.depth(tip)) for b in result.boxes]
    if result.bodies is not None:
        segs = body_segments(pose.T, result.robot.design.geometry, result.bodies.tool_radius)
        bodies = list(zip(segs, BODY_NAMES, result.bodies.radii, strict=True))
        if result.floor is not None:
            depths += [(f"floor ({name})", result.floor - capsule_lowest(seg, r))
                       for seg, name, r in bodies]
        depths += [(f"keep-out {b.name} ({name})",
                    b.capsule_depth(np.array(a).T, np.array(e).T, r))
                   for (a, e), name, r in bodies for b in result.boxes]
    return check_motion(result.limits, state, t=t, interval=k, tol=tol, depths=depths,
                        clearance_tol=clearance_tol)
