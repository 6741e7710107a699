r"""The outcome of a minimum-time solve: the exact piecewise-polynomial motion, its samples and
its open-loop run in MuJoCo.

The motion is :math:`q(t_k + \tau) = q_k + \tau\dot q_k + \tfrac12\tau^2\ddot q_k` on interval
:math:`k` (:func:`polynomial_state`); samples recompute the torques with the numpy inverse
dynamics and the tool-tip motion with the analytic tool Jacobian and central differences of the
forward kinematics (:func:`tip_motion`), as the check between nodes does.

MuJoCo: :func:`track_in_mujoco` drives the MuJoCo model (:mod:`hybrid5.kinematics.mjcf`) with
the trajectory's own torques, open loop, and reports the tracking error.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hybrid5.kinematics.design import JOINT_NAMES
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.robot import POSE_NAMES, Robot

from ..limits import MotionLimits
from ..status import SolveResult
from ..topp import ToppResult, TrajectorySamples, sample_times
from ..verify import Verification, finite_or_none
from .scene import BODY_NAMES, Bodies, KeepOutBox

__all__ = ["FD_STEP", "MinTimeResult", "Tracking", "polynomial_state", "tip_motion",
           "track_in_mujoco"]

#: Time step (s) of the central differences used to check the tool acceleration.
FD_STEP = 1e-5


def polynomial_state(q0, qd0, qdd, tau):
    """Exact state ``(q, qd, qdd)`` after ``tau`` (n,) s of constant acceleration ``qdd`` from
    ``(q0, qd0)`` (n, 5); shared by :meth:`MinTimeResult.state` and the check between nodes."""
    tau = np.asarray(tau, dtype=float)[:, None]
    return q0 + tau * qd0 + 0.5 * tau**2 * qdd, qd0 + tau * qdd, np.array(qdd, dtype=float)


def tip_motion(robot: Robot, q, qd, qdd) -> tuple[np.ndarray, np.ndarray]:
    r"""Tip velocity :math:`J_p\dot q` (analytic tool Jacobian) and acceleration (central
    differences of the forward kinematics along the polynomial, step ``FD_STEP``), each (n, 3);
    shared by :meth:`MinTimeResult.sample` and the check between nodes."""
    vel = np.einsum("nij,nj->ni", robot.tool_jacobian(q)[:, :3, :], qd)
    h = FD_STEP
    plus = q + h * qd + 0.5 * h**2 * qdd
    minus = q - h * qd + 0.5 * h**2 * qdd
    tips = robot.fk(np.vstack([plus, q, minus]))[:, :3].reshape(3, -1, 3)
    acc = (tips[0] - 2.0 * tips[1] + tips[2]) / h**2
    return vel, acc


@dataclass(frozen=True)
class Tracking:
    """Open-loop MuJoCo run of a trajectory driven by its own torques.

    Attributes
    ----------
    t : (n,) array
        Simulation times (s).
    q_error : (n, 5) array
        MuJoCo joints minus the planned joints (rad).
    max_joint_error : (5,) array
        Largest absolute joint error per axis (rad).
    max_tip_error : float
        Largest tool-tip position error (m), from the forward kinematics of both.
    timestep : float
        MuJoCo step (s).
    """

    t: np.ndarray
    q_error: np.ndarray
    max_joint_error: np.ndarray
    max_tip_error: float
    timestep: float

    def as_dict(self) -> dict:
        return {"timestep_s": self.timestep,
                "max_joint_error_rad": dict(zip(JOINT_NAMES, self.max_joint_error.tolist(),
                                                strict=True)),
                "max_tip_error_m": self.max_tip_error}


@dataclass
class MinTimeResult(SolveResult):
    """Outcome of a minimum-time solve (never None; ``success`` follows ``status``).

    Attributes
    ----------
    duration : float
        Time of the move :math:`T` (s).
    t : (N+1,) array
        Node times (s).
    q, qd : (N+1, 5) arrays
        Joints (rad) and rates (rad/s) at the nodes.
    qdd : (N, 5) array
        Constant joint acceleration on each interval (rad/s²).
    start, goal : (5,) arrays
        The tool poses (m, rad).
    limits : MotionLimits
    floor : float or None
    boxes : tuple of KeepOutBox
    clearance : float
    warm_start : ToppResult or None
        The TOPP motion the solve started from (None when started from another guess).
    warm_duration : float
        Its duration (s).
    verification : Verification or None
    tracking : Tracking or None
        Filled by :func:`track_in_mujoco`.
    wrist : str
        The wrist mode of the solve (``"free"``, ``"hold-swing"``, ``"hold-roll"``,
        ``"hold-both"``).
    bodies : Bodies or None
        The capsules kept out of the boxes and above the floor besides the tip (None: the tip
        only).
    """

    duration: float = math.nan
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    q: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    qd: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    qdd: np.ndarray = field(default_factory=lambda: np.zeros((0, 5)))
    start: np.ndarray = field(default_factory=lambda: np.zeros(5))
    goal: np.ndarray = field(default_factory=lambda: np.zeros(5))
    limits: MotionLimits | None = None
    floor: float | None = None
    boxes: tuple[KeepOutBox, ...] = ()
    clearance: float = 0.0
    warm_start: ToppResult | None = None
    warm_duration: float = math.nan
    verification: Verification | None = None
    tracking: Tracking | None = None
    robot: Robot | None = None
    dynamics: Dynamics | None = None
    wrist: str = "free"
    bodies: Bodies | None = None

    @property
    def n_intervals(self) -> int:
        return int(self.qdd.shape[0])

    @property
    def gain(self) -> float:
        """Relative time saved over the warm start, ``1 - T / T_warm``."""
        return 1.0 - self.duration / self.warm_duration

    def state(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(q, qd, qdd, interval)`` at times ``t`` (n,) on the exact piecewise polynomial.

        A time on a node belongs to the interval on its right (the last node to the last one).
        """
        tt = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        k = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.n_intervals - 1)
        return (*polynomial_state(self.q[k], self.qd[k], self.qdd[k], tt - self.t[k]), k)

    def sample(self, rate: float = 1000.0, *, times=None) -> TrajectorySamples:
        r"""Samples at ``rate`` Hz, ``t_k = k / rate`` (the last at or after the duration, the
        goal held at rest), or at given ``times``.

        ``tau`` is recomputed with the numpy inverse dynamics. The path quantities of
        :class:`~hybrid5.optim.topp.TrajectorySamples` refer to the tip's own path: ``s`` its arc
        length (trapezoidal rule over the samples, m), ``sd`` = ``tool_speed`` its speed (m/s),
        ``sdd`` its tangential acceleration :math:`v\cdot a/|v|` (m/s², 0 at rest).
        """
        if times is None:
            times = sample_times(self.duration, rate)
        tt = np.atleast_1d(np.asarray(times, dtype=float))
        q, qd, qdd, _ = self.state(tt)
        held = (tt > self.duration)[:, None]  # after the end: the goal held at rest
        qd, qdd = np.where(held, 0.0, qd), np.where(held, 0.0, qdd)
        tau = np.asarray(self.dynamics.inverse_dynamics(q, qd, qdd))
        vel, acc = tip_motion(self.robot, q, qd, qdd)
        speed = np.linalg.norm(vel, axis=1)
        s = np.concatenate([[0.0], np.cumsum(0.5 * (speed[1:] + speed[:-1]) * np.diff(tt))])
        with np.errstate(invalid="ignore", divide="ignore"):
            sdd = np.where(speed > 1e-12, np.einsum("ij,ij->i", vel, acc) / speed, 0.0)
        return TrajectorySamples(tt, s, speed, sdd, q, qd, qdd, tau, speed)

    def wrist_motion(self) -> dict:
        r"""How the swing (``alpha``) and roll (``beta``) joints moved, each
        ``{"held", "range_rad", "max_deviation_rad"}``: the range :math:`\max q - \min q` and
        the largest deviation from the straight interpolation
        :math:`q_0 + (q_N - q_0)\,t/T`, over the nodes and interval midpoints (exact
        polynomial)."""
        h = 0.5 * np.diff(self.t)
        times = np.sort(np.concatenate([self.t, self.t[:-1] + h]))
        q = self.state(times)[0]
        out = {}
        for j, name in ((3, "alpha"), (4, "beta")):
            line = self.q[0, j] + (self.q[-1, j] - self.q[0, j]) * times / self.duration
            out[name] = {"held": self.wrist in ("hold-both", f"hold-{'swing' if j == 3 else 'roll'}"),
                         "range_rad": float(np.ptp(q[:, j])),
                         "max_deviation_rad": float(np.abs(q[:, j] - line).max())}
        return out

    def tip(self, t) -> np.ndarray:
        """Tool tip (m) at times ``t`` (n,), shape (n, 3)."""
        return self.robot.fk(self.state(t)[0])[:, :3]

    def body_clearances(self) -> dict:
        """Which bodies were kept out of the floor and the boxes, their radii and, from the
        check between nodes, the smallest clearance (m) of each (minus the worst depth of its
        ``floor``/``keep-out`` records; None before the check, or with nothing to keep out).

        Returns
        -------
        dict
            ``{"checked": ["tip", "tool", "wrist"], "tool_radius_m": ..., "wrist_radius_m": ...,
            "clearance_m": {"tip": ..., "tool": ..., "wrist": ...}}`` (``checked`` is
            ``["tip"]`` tip-only).
        """
        names = ["tip"] if self.bodies is None else ["tip", "tool", "wrist"]
        out: dict = {"checked": names}
        if self.bodies is not None:
            out.update(self.bodies.as_dict())
        records = () if self.verification is None else self.verification.clearances
        worst: dict = {}
        for c in records:
            body = next((n for n in BODY_NAMES if c.name.endswith(f" ({n})")), "tip")
            worst[body] = max(worst.get(body, -math.inf), c.depth)
        out["clearance_m"] = {n: (-worst[n] if n in worst else None) for n in names}
        return out

    def summary(self) -> dict:
        """JSON-ready summary: status, duration, warm start and gain, checks, timings."""
        return {
            "success": self.success, "status": self.status.value, "message": self.message,
            "duration_s": self.duration, "intervals": self.n_intervals,
            "start": dict(zip(POSE_NAMES, self.start.tolist(), strict=True)),
            "goal": dict(zip(POSE_NAMES, self.goal.tolist(), strict=True)),
            "floor_m": self.floor, "keep_out": [b.as_dict() for b in self.boxes],
            "clearance_m": self.clearance,
            "bodies": self.body_clearances(),
            "wrist": {"mode": self.wrist, **self.wrist_motion()},
            "warm_start_duration_s": finite_or_none(self.warm_duration),
            "gain_over_warm_start": finite_or_none(self.gain),
            "verification": None if self.verification is None else self.verification.as_dict(),
            "tracking": None if self.tracking is None else self.tracking.as_dict(),
            "limits": None if self.limits is None else self.limits.as_dict(),
            "stats": self.stats.as_dict(),
        }


# --- MuJoCo ------------------------------------------------------------------------------------------


def track_in_mujoco(result: MinTimeResult, *, timestep: float | None = None) -> Tracking:
    r"""Run the trajectory in MuJoCo, open loop, driven by its own torques; store and return the
    tracking error.

    The MJCF model of the design (:class:`hybrid5.kinematics.mjcf.MujocoModel`) starts at rest at
    the first node; at every step the actuators apply the joint torques of the planned motion at
    the middle of the step (numpy inverse dynamics on the exact polynomial). No feedback: the
    error measures how well the two models (hybrid5's Lagrange dynamics and MuJoCo's
    constrained multibody model) and the discretisation agree.

    The planned torques jump at every node (the acceleration is constant per interval), so a
    MuJoCo step that straddles a node applies the wrong torque for part of it and leaves a rate
    error that nothing corrects. The default step is therefore the largest one not above
    :data:`~hybrid5.kinematics.mjcf.DEFAULT_TIMESTEP` that puts every node on a step boundary,
    ``h / ceil(h / dt)`` with ``h = T / N``.
    """
    from hybrid5.kinematics.mjcf import DEFAULT_TIMESTEP, MujocoModel, simulate_feedforward

    if timestep is None:
        h = result.duration / result.n_intervals
        timestep = h / math.ceil(h / DEFAULT_TIMESTEP)
    mj = MujocoModel(result.robot.design, timestep=timestep)
    run = simulate_feedforward(mj, lambda t: result.state(np.minimum(t, result.duration))[:3],
                               result.duration, result.dynamics)
    err = run.q - run.q_plan
    result.tracking = Tracking(run.t, err, np.abs(err).max(axis=0), float(run.tool_error.max()),
                               float(mj.model.opt.timestep))
    return result.tracking
