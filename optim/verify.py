r"""Independent check of a time parameterisation between its gridpoints.

A TOPP solution fixes the squared path speed :math:`x_i = \dot s_i^2` at the gridpoints and a
constant path acceleration :math:`u_i = (x_{i+1} - x_i) / (2\Delta_i)` on each interval, so that
inside interval ``i``

.. math::
    x(s) = x_i + 2u_i(s - s_i), \qquad \dot s = \sqrt{x(s)}, \qquad \ddot s = u_i .

:func:`verify_parameterization` samples every interval at ``density`` points (both ends
included, each with the one-sided path derivatives of that interval), rebuilds the joint motion
:math:`\dot q = q'\dot s`, :math:`\ddot q = q'\ddot s + q''\dot s^2` from the exact joint path and
recomputes every limited quantity: joint torques from the dynamics' **inverse dynamics** (not
from the path coefficients the solver used), joint speeds and accelerations, tool-tip speed
:math:`|p'|\dot s` and acceleration :math:`|p'\ddot s + p''\dot s^2|`. It reports the worst ratio
value/limit of each limit and where along the path it occurs.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics.design import JOINT_NAMES

__all__ = ["LimitCheck", "Verification", "verify_parameterization"]

#: Default tolerance of the check: a limit may be exceeded by at most 1 % between gridpoints.
VERIFY_TOL = 0.01
#: Default samples per interval (both ends included): 10 sub-intervals, 10x the gridpoint density.
VERIFY_DENSITY = 11


@dataclass(frozen=True)
class LimitCheck:
    """Worst sampled ratio ``|value| / limit`` of one limit.

    Attributes
    ----------
    name : str
        e.g. ``"joint torque theta2"``.
    ratio : float
        Worst ratio (1.0 is on the limit).
    s : float
        Path position (m) of the worst sample.
    interval : int
        Grid interval holding it.
    """

    name: str
    ratio: float
    s: float
    interval: int


@dataclass(frozen=True)
class Verification:
    """Outcome of :func:`verify_parameterization`.

    Attributes
    ----------
    checks : tuple of LimitCheck
        One per limited quantity.
    tol : float
        Allowed relative excess.
    samples : int
        Number of path samples used.
    bad_intervals : (k,) int array
        Intervals in which some sample exceeds a limit by more than ``tol``.
    """

    checks: tuple[LimitCheck, ...]
    tol: float
    samples: int
    bad_intervals: np.ndarray

    @property
    def worst(self) -> LimitCheck | None:
        """The check with the highest ratio (None when nothing is limited)."""
        return max(self.checks, key=lambda c: c.ratio) if self.checks else None

    @property
    def max_violation(self) -> float:
        """Largest relative excess over any limit, ``max(ratio) - 1`` (negative when inside)."""
        w = self.worst
        return -1.0 if w is None else w.ratio - 1.0

    @property
    def passed(self) -> bool:
        return self.max_violation <= self.tol

    def as_dict(self) -> dict:
        return {"passed": self.passed, "tol": self.tol, "samples": self.samples,
                "max_violation": self.max_violation,
                "limits": {c.name: {"ratio": c.ratio, "s": c.s} for c in self.checks}}


def sample_grid(s_grid: np.ndarray, density: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Samples ``density`` per interval, ends included: ``(s, interval, is_right_end)``, (n,)."""
    frac = np.linspace(0.0, 1.0, density)
    delta = np.diff(s_grid)
    s = (s_grid[:-1, None] + delta[:, None] * frac[None, :]).ravel()
    interval = np.repeat(np.arange(delta.shape[0]), density)
    right_end = np.tile(frac == 1.0, delta.shape[0])
    s[right_end] = s_grid[1:]
    return s, interval, right_end


def verify_parameterization(joint_path, s_grid, x_grid, limits, dynamics=None, *,
                            density: int = VERIFY_DENSITY, tol: float = VERIFY_TOL) -> Verification:
    """Resample a parameterisation between gridpoints and recompute every limited quantity.

    Parameters
    ----------
    joint_path : JointPath
    s_grid : (N+1,) array
        Gridpoints (m).
    x_grid : (N+1,) array
        Squared path speeds (m²/s²) at the gridpoints.
    limits : Limits
        The limits the parameterisation must respect (:class:`hybrid5.optim.topp.Limits`).
    dynamics : object, optional
        With ``inverse_dynamics(q, qd, qdd) -> tau`` ((n, 5) arrays); needed when
        ``limits.joint_torque`` is set.
    density : int
        Samples per interval, ends included (>= 2; default 11, i.e. 10 sub-intervals).
    tol : float
        Allowed relative excess (default 0.01).

    Returns
    -------
    Verification
    """
    s_grid = np.asarray(s_grid, dtype=float)
    x_grid = np.maximum(np.asarray(x_grid, dtype=float), 0.0)
    u_grid = np.diff(x_grid) / (2.0 * np.diff(s_grid))
    s, interval, right_end = sample_grid(s_grid, max(int(density), 2))
    x = np.maximum(x_grid[interval] + 2.0 * u_grid[interval] * (s - s_grid[interval]), 0.0)
    x[right_end] = x_grid[interval[right_end] + 1]
    u = u_grid[interval]
    sd = np.sqrt(x)
    q, dq, ddq = (np.empty((s.shape[0], 5)) for _ in range(3))
    tip1, tip2 = (np.empty((s.shape[0], 3)) for _ in range(2))
    for side, sel in (("right", ~right_end), ("left", right_end)):
        q[sel], dq[sel], ddq[sel] = joint_path.evaluate(s[sel], side=side)
        tip1[sel] = joint_path.tool_path.tip(s[sel], 1, side=side)
        tip2[sel] = joint_path.tool_path.tip(s[sel], 2, side=side)
    qd = dq * sd[:, None]
    qdd = dq * u[:, None] + ddq * x[:, None]
    ratios: list[tuple[str, np.ndarray]] = []
    if limits.joint_speed is not None:
        ratios += [(f"joint speed {n}", np.abs(qd[:, j]) / limits.joint_speed[j])
                   for j, n in enumerate(JOINT_NAMES)]
    if limits.joint_acceleration is not None:
        ratios += [(f"joint acceleration {n}", np.abs(qdd[:, j]) / limits.joint_acceleration[j])
                   for j, n in enumerate(JOINT_NAMES)]
    if limits.joint_torque is not None:
        tau = np.asarray(dynamics.inverse_dynamics(q, qd, qdd))
        ratios += [(f"joint torque {n}", np.abs(tau[:, j]) / limits.joint_torque[j])
                   for j, n in enumerate(JOINT_NAMES)]
    if limits.tool_speed is not None:
        ratios.append(("tool speed", np.linalg.norm(tip1, axis=1) * sd / limits.tool_speed))
    if limits.tool_acceleration is not None:
        acc = tip1 * u[:, None] + tip2 * x[:, None]
        ratios.append(("tool acceleration",
                       np.linalg.norm(acc, axis=1) / limits.tool_acceleration))
    checks = []
    bad = np.zeros(s.shape[0], dtype=bool)
    for name, r in ratios:
        k = int(np.argmax(r))
        checks.append(LimitCheck(name, float(r[k]), float(s[k]), int(interval[k])))
        bad |= r > 1.0 + tol
    return Verification(tuple(checks), float(tol), int(s.shape[0]),
                        np.unique(interval[bad]))
