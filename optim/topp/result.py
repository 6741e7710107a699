"""The outcome of a TOPP solve: the profile on its grid, the trajectory it defines, its samples."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from ..limits import MotionLimits
from ..paths import JointPath
from ..status import SolveResult
from ..timing import sample_times
from ..verify import Verification

__all__ = ["ToppResult", "TrajectorySamples"]

@dataclass(frozen=True)
class TrajectorySamples:
    """A trajectory sampled at times ``t`` (n,): path and joint quantities, each (n,) or (n, 5).

    ``tau`` holds NaN when no dynamics model was given; ``sddd`` and ``qddd`` (path and joint
    jerk, m/s³ and rad/s³) are given by jerk-limited motions only (a piecewise-constant path
    acceleration has no bounded jerk).
    """

    t: np.ndarray
    s: np.ndarray
    sd: np.ndarray
    sdd: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray
    tool_speed: np.ndarray
    sddd: np.ndarray | None = None
    qddd: np.ndarray | None = None


@dataclass
class ToppResult(SolveResult):
    """Outcome of :func:`topp` (never None; ``success`` follows ``status``).

    Attributes
    ----------
    duration : float
        Time of the move (s), :math:`\\sum 2\\Delta_i / (\\dot s_i + \\dot s_{i+1})`.
    s : (N+1,) array
        Final grid (m).
    sd : (N+1,) array
        Path speed at the gridpoints (m/s).
    sdd : (N,) array
        Constant path acceleration on each interval (m/s²).
    t : (N+1,) array
        Times of the gridpoints (s).
    binding : tuple of str
        (N,) the limit closest to active on each interval.
    binding_ratio : (N,) array
        Its value relative to the limit (1 is active).
    verification : Verification
        The check between gridpoints of the returned trajectory.
    joint_path : JointPath
    limits : MotionLimits
    dynamics : object or None
    """

    duration: float = math.nan
    s: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    sdd: np.ndarray = field(default_factory=lambda: np.zeros(0))
    t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    binding: tuple[str, ...] = ()
    binding_ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))
    verification: Verification | None = None
    joint_path: JointPath | None = None
    limits: MotionLimits | None = None
    dynamics: object = None

    def path_state(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(s, sd, sdd)`` at times ``t`` (n,): exact for the piecewise-constant ``sdd``."""
        tt = np.clip(np.atleast_1d(np.asarray(t, dtype=float)), 0.0, self.duration)
        k = np.clip(np.searchsorted(self.t, tt, side="right") - 1, 0, self.sdd.shape[0] - 1)
        tau = tt - self.t[k]
        s = self.s[k] + self.sd[k] * tau + 0.5 * self.sdd[k] * tau**2
        sd = np.maximum(self.sd[k] + self.sdd[k] * tau, 0.0)
        return np.clip(s, 0.0, self.s[-1]), sd, self.sdd[k]

    def __call__(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Joint trajectory ``(q, qd, qdd)`` at times ``t`` (n,), each (n, 5) (rad, /s, /s²)."""
        smp = self.sample(times=t)
        return smp.q, smp.qd, smp.qdd

    def sample(self, rate: float = 1000.0, *, times=None) -> TrajectorySamples:
        """Samples at ``rate`` Hz, ``t_k = k / rate`` (:func:`~hybrid5.optim.timing.sample_times`),
        or at given ``times``; a time after the duration holds the end pose at rest."""
        if times is None:
            times = sample_times(self.duration, rate)
        s, sd, sdd = self.path_state(times)
        sddd = self.path_jerk(s)
        held = np.atleast_1d(np.asarray(times, dtype=float)) > self.duration
        sd, sdd = np.where(held, 0.0, sd), np.where(held, 0.0, sdd)
        sddd = None if sddd is None else np.where(held, 0.0, sddd)
        q, qd, qdd, *qddd = self.joint_path.motion(s, sd, sdd, sddd)
        if self.dynamics is not None:
            tau = np.asarray(self.dynamics.inverse_dynamics(q, qd, qdd))
        else:
            tau = np.full_like(q, np.nan)
        speed = np.linalg.norm(self.joint_path.tool_path.tip(s, 1), axis=1) * sd
        return TrajectorySamples(np.atleast_1d(np.asarray(times, dtype=float)), s, sd, sdd, q,
                                 qd, qdd, tau, speed, sddd, qddd[0] if qddd else None)

    def path_jerk(self, s) -> np.ndarray | None:
        """Path jerk (m/s³) at path positions ``s``; None here: the path acceleration of a
        second-order TOPP is piecewise constant, its jerk unbounded at the switches."""
        return None

    def summary(self) -> dict:
        """JSON-ready summary: status, duration, grid, binding limits, verification, timings."""
        names, counts = np.unique(np.asarray(self.binding), return_counts=True)
        return {
            "success": self.success, "status": self.status.value, "message": self.message,
            "duration_s": self.duration, "gridpoints": int(self.s.shape[0]),
            "path_length_m": float(self.s[-1]) if self.s.size else math.nan,
            "binding_intervals": {str(n): int(c) for n, c in zip(names, counts, strict=True)},
            "verification": None if self.verification is None else self.verification.as_dict(),
            "limits": None if self.limits is None else self.limits.as_dict(),
            "stats": self.stats.as_dict(),
        }


# --- the solve ---------------------------------------------------------------------------------


