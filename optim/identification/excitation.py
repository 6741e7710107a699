r"""Excitation trajectories: finite Fourier series with coefficients optimised by IPOPT.

The tool pose follows a finite Fourier series of period :math:`T` (Swevers et al. 1997), here in
tool space so that the workspace is a box on the pose:

.. math::
    X_j(t) = X_{0,j} + \sum_{k=1}^{H} a_{jk}\sin(k\omega t) + b_{jk}\cos(k\omega t), \qquad
    \omega = 2\pi/T,

with :math:`\sum_k b_{jk} = 0`, :math:`\sum_k k\,a_{jk} = 0`, :math:`\sum_k k^2 b_{jk} = 0`: the
motion starts and ends at rest at :math:`X_0` (position, rate and acceleration), so it can be
run from a standstill and repeated. Joints, rates and accelerations follow from the closed-form
IK by exact differentiation (:attr:`.dynamics.SymbolicDynamics.task`).

The coefficients minimise a smooth measure of the condition number of the stacked base
regressor :math:`A` (rows of joint :math:`j` divided by its peak torque, columns normalised to
unit length, :math:`G = A^TA`): with unit columns :math:`\mathrm{tr}\,G = n_b` and

.. math::
    \kappa(A)^2 \le \mathrm{tr}(G)\,\mathrm{tr}(G^{-1}) \le n_b^2\,\kappa(A)^2,

so IPOPT minimises :math:`\log\mathrm{tr}(G^{-1})` (A-optimal design of the normalised
regressor) subject to the pose box, the joint speed and torque limits of the prior design with a
margin, at :data:`NLP_SAMPLES` points of the period; the result is verified at the log rate by
the project's verification (:func:`hybrid5.optim.verify.check_motion`).

The swing's torques are a small fraction of its limit, so its rows carry little signal against
noise proportional to the limit. With ``swing_repeat = r > 1`` the optimised swing series is run
:math:`r` times per period at :math:`1/r` of its amplitude,
:math:`\alpha(t) \leftarrow \alpha_0 + (\alpha(rt) - \alpha_0)/r` (harmonic :math:`k` moved to
:math:`rk`; the rest conditions still hold): the same peak swing speed, :math:`r` times its speed
reversals and acceleration, which determines the swing's inertia and its Coulomb friction better
on motions faster than the log. The result is then verified like any other.
"""

from __future__ import annotations

from dataclasses import dataclass

import casadi as ca
import numpy as np

from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.kinematics.regressor import N_PARAMETERS, Regressor

from ..limits import MotionLimits, MotionState
from ..status import SolverError, SolveResult, SolveStats, check_status, from_ipopt
from ..verify import Verification, check_motion
from .base import BaseParameters
from .estimate import log_condition

__all__ = ["DEFAULT_BOX", "NLP_SAMPLES", "SWING", "ExcitationResult", "FourierTrajectory", "excite",
           "random_fourier", "repeat_axis"]

#: Pose box (x, y, z in m; alpha, beta in rad) of the excitation, inside wu2017's workspace.
DEFAULT_BOX = ((-0.18, 0.18), (-0.18, 0.18), (-0.98, -0.80), (-1.4, 1.4), (-3.0, 3.0))
#: Samples of the period at which the NLP evaluates the regressor and the limits.
NLP_SAMPLES = 30
#: Index of the swing angle alpha in the pose (x, y, z, alpha, beta).
SWING = 3


@dataclass(frozen=True)
class FourierTrajectory:
    r"""A finite Fourier series of the tool pose (module notes).

    Attributes
    ----------
    centre : (5,) array
        :math:`X_0` (m, rad).
    a, b : (5, H) arrays
        Sine and cosine coefficients (m, rad).
    period : float
        :math:`T` (s).
    """

    centre: np.ndarray
    a: np.ndarray
    b: np.ndarray
    period: float

    @property
    def harmonics(self) -> int:
        return int(self.a.shape[1])

    def poses(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Pose, pose rate and pose acceleration at times ``t`` (n,): three (n, 5) arrays."""
        t = np.asarray(t, dtype=float)
        X, Xd, Xdd = _series(self.centre, self.a, self.b, self.period, t, np.matmul)
        return X.T, Xd.T, Xdd.T

    def times(self, rate: float) -> np.ndarray:
        """One period sampled at ``rate`` (Hz), both ends included (the end is at rest)."""
        n = round(self.period * rate)
        if not np.isclose(n, self.period * rate) or n < 2:
            raise InvalidInputError(f"rate = {rate!r} Hz: the period {self.period} s must be a whole "
                                    f"number (>= 2) of samples")
        return np.arange(n + 1) / rate


def _series(centre, a, b, period, t, mtimes):
    """Pose and its first two derivatives (5, n) of the series, numpy or CasADi ``a, b``."""
    k = np.arange(1, a.shape[1] + 1)
    w = 2 * np.pi / period * k
    arg = np.outer(w, t)                                   # (H, n)
    s, c = np.sin(arg), np.cos(arg)
    X = np.asarray(centre).reshape(5, 1) + mtimes(a, s) + mtimes(b, c)
    Xd = mtimes(a, w[:, None] * c) - mtimes(b, w[:, None] * s)
    Xdd = -mtimes(a, (w**2)[:, None] * s) - mtimes(b, (w**2)[:, None] * c)
    return X, Xd, Xdd


def _rest_constraints(a, b, harmonics):
    """Rows whose zero makes the series start and end at rest at the centre (module notes)."""
    k = np.arange(1, harmonics + 1, dtype=float)
    return (b @ np.ones(harmonics), a @ k, b @ k**2) if isinstance(a, np.ndarray) else (
        ca.mtimes(b, ca.DM.ones(harmonics)), ca.mtimes(a, ca.DM(k)), ca.mtimes(b, ca.DM(k**2)))


def random_fourier(box=DEFAULT_BOX, *, harmonics: int = 5, period: float = 4.0, seed: int = 0,
                   fill: float = 0.8) -> FourierTrajectory:
    """A random series at rest at both ends (coefficients ~ 1/k), scaled to ``fill`` of the box."""
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(box, dtype=float).T
    k = np.arange(1, harmonics + 1)
    a, b = (rng.normal(size=(5, harmonics)) / k for _ in range(2))
    # project onto the rest constraints: the least-norm change of (a, b) that meets them
    E = np.zeros((3, 2 * harmonics))
    E[0, harmonics:] = 1.0
    E[1, :harmonics] = k
    E[2, harmonics:] = k**2
    ab = np.hstack([a, b])
    ab -= (ab @ E.T) @ np.linalg.solve(E @ E.T, E)
    a, b = ab[:, :harmonics], ab[:, harmonics:]
    centre = 0.5 * (lo + hi)
    t = np.linspace(0.0, period, 400)
    X, _, _ = _series(np.zeros(5), a, b, period, t, np.matmul)
    gain = fill * 0.5 * (hi - lo) / np.abs(X).max(axis=1)
    return FourierTrajectory(centre, a * gain[:, None], b * gain[:, None], float(period))


@dataclass
class ExcitationResult(SolveResult):
    """An optimised excitation: the series, its condition numbers and its verification.

    Attributes
    ----------
    trajectory : FourierTrajectory
    condition : float
        Condition number of the weighted, column-normalised base regressor at the log rate.
    condition_start : float
        The same for the random series IPOPT started from.
    verification : Verification
        Every limit of ``limits`` at the log rate.
    rate : float
        That rate (Hz).
    """

    trajectory: FourierTrajectory | None = None
    condition: float = float("nan")
    condition_start: float = float("nan")
    verification: Verification | None = None
    rate: float = 250.0

    def summary(self) -> dict:
        out = super().summary()
        out.update({"condition": self.condition, "condition_random_start": self.condition_start,
                    "period_s": self.trajectory.period, "harmonics": self.trajectory.harmonics,
                    "rate_hz": self.rate, "verification": self.verification.as_dict()})
        return out


def repeat_axis(trajectory: FourierTrajectory, axis: int, r: int) -> FourierTrajectory:
    r"""``trajectory`` with pose coordinate ``axis`` run ``r`` times per period at ``1/r`` of its
    amplitude about the centre: :math:`X_j(t) \leftarrow X_{0,j} + (X_j(rt) - X_{0,j})/r`, its
    harmonic :math:`k` moved to :math:`rk` (``r H`` harmonics; the others' extra ones zero).
    The peak rate of that coordinate is unchanged, its acceleration ``r`` times larger."""
    if r == 1:
        return trajectory
    h = trajectory.harmonics
    a, b = np.zeros((5, r * h)), np.zeros((5, r * h))
    a[:, :h], b[:, :h] = trajectory.a, trajectory.b
    a[axis], b[axis] = 0.0, 0.0
    a[axis, r - 1::r], b[axis, r - 1::r] = trajectory.a[axis] / r, trajectory.b[axis] / r
    return FourierTrajectory(trajectory.centre, a, b, trajectory.period)


def _column_norms(regressor, base, trajectory, samples) -> np.ndarray:
    """Column lengths (nb,) of the torque-limit-weighted base regressor at ``samples`` points."""
    t = np.arange(samples) * trajectory.period / samples
    motion = regressor.dynamics.task_inverse_dynamics(*trajectory.poses(t))
    Yb = base.columns(regressor(motion.q, motion.qd, motion.qdd))
    Yb = Yb / regressor.dynamics.design.drives.peak_torque[None, :, None]
    return np.linalg.norm(Yb.reshape(-1, base.count), axis=0)


def trajectory_condition(regressor: Regressor, base: BaseParameters, trajectory, rate):
    """Condition number of ``trajectory`` sampled at ``rate`` and its joint motion."""
    dyn = regressor.dynamics
    t = trajectory.times(rate)
    motion = dyn.task_inverse_dynamics(*trajectory.poses(t))
    Yb = base.columns(regressor(motion.q, motion.qd, motion.qdd))
    return log_condition(Yb, 1.0 / dyn.design.drives.peak_torque), t, motion


def excite(regressor: Regressor, base: BaseParameters, *, box=DEFAULT_BOX, harmonics: int = 5,
           period: float = 4.0, rate: float = 250.0, margin: float = 0.85, seed: int = 0,
           max_iter: int = 300, tol: float = 1e-3, samples: int = NLP_SAMPLES,
           limits: MotionLimits | None = None, swing_repeat: int = 1) -> ExcitationResult:
    r"""An excitation trajectory: the series that minimises the regressor's condition number.

    Parameters
    ----------
    regressor : Regressor
        Of the prior design (its limits and nominal torques are planned with).
    base : BaseParameters
        Which columns form the base regressor.
    box : 5 pairs
        Pose bounds (m, rad), inside the workspace.
    harmonics, period : int, float
        :math:`H` and :math:`T` (s).
    rate : float
        Sample rate (Hz) of the log it is meant for, at which it is verified.
    margin : float
        Fraction of each torque and speed limit the NLP may use (the verification checks the
        full limits), room for a real robot heavier than the prior.
    seed : int
        Of the random start.
    max_iter : int
        IPOPT iterations.
    samples : int
        Points of the period at which the NLP evaluates the regressor and the limits (a coarse
        grid keeps the solve fast; the verification after it is at ``rate``).
    tol : float
        IPOPT's tolerance on its scaled optimality error (the objective is a logarithm, so 1e-3
        is a relative change of the condition measure of about 0.1 %).
    limits : MotionLimits, optional
        Verified limits (default the design's torque and speed limits).
    swing_repeat : int
        :math:`r`: the swing's optimised series run ``r`` times per period at ``1/r`` of its
        amplitude (module notes); 1 leaves it as optimised.

    Returns
    -------
    ExcitationResult

    Raises
    ------
    InvalidInputError
        A bad box, margin, period or rate.
    SolverError
        IPOPT failed; :class:`InfeasibleError` when no series meets the limits.
    """
    box = np.asarray(box, dtype=float)
    if box.shape != (5, 2) or not np.isfinite(box).all() or not (box[:, 0] < box[:, 1]).all():
        raise InvalidInputError(f"box: expected 5 (low, high) pairs with low < high, got {box.tolist()}")
    if not 0 < margin <= 1:
        raise InvalidInputError(f"margin = {margin!r}: must be in (0, 1]")
    if harmonics < 2:
        raise InvalidInputError(f"harmonics = {harmonics!r}: must be >= 2 (rest at both ends)")
    if int(swing_repeat) != swing_repeat or swing_repeat < 1:
        raise InvalidInputError(f"swing_repeat = {swing_repeat!r}: must be a whole number >= 1")
    dyn: Dynamics = regressor.dynamics
    drives = dyn.design.drives
    stats = SolveStats(solver="ipopt")
    start = random_fourier(box, harmonics=harmonics, period=period, seed=seed, fill=0.5)
    start.times(rate)  # validates the rate before the solve

    with stats.timer("build"):
        a, b = ca.MX.sym("a", 5, harmonics), ca.MX.sym("b", 5, harmonics)
        t = np.arange(samples) * period / samples
        X, Xd, Xdd = _series(start.centre, a, b, period, t, ca.mtimes)
        q, qd, qdd, tau = dyn.symbolic.task.map(samples)(X, Xd, Xdd)
        Y = regressor.symbolic.map(samples)(q, qd, qdd)               # (5, 28 M)
        Y = ca.mtimes(ca.diag(ca.DM(1.0 / drives.peak_torque)), Y)
        A = ca.vertcat(*ca.horzsplit(Y, N_PARAMETERS))[:, [int(i) for i in base.independent]]
        G = ca.mtimes(A.T, A)
        rest = ca.vertcat(*(ca.vec(r) for r in _rest_constraints(a, b, harmonics)))
        g = ca.vertcat(rest, ca.vec(X), ca.vec(qd), ca.vec(tau))
        w = ca.vertcat(ca.vec(a), ca.vec(b))
        # conditioning (columns normalised) plus accuracy (columns in the start's fixed units)
        fixed = 1.0 / _column_norms(regressor, base, start, samples)
        eye = ca.DM.eye(base.count)
        norms = ca.sqrt(ca.diag(G))
        objective = (ca.log(ca.trace(ca.solve(G / ca.mtimes(norms, norms.T), eye)))
                     + ca.log(ca.trace(ca.solve(G * np.outer(fixed, fixed), eye))))
        torque = margin * drives.peak_torque
        speed = margin * drives.max_speed
        lbg = np.concatenate([np.zeros(rest.shape[0]), np.repeat(box[None, :, 0], samples, 0).ravel(),
                              np.tile(-speed, samples), np.tile(-torque, samples)])
        ubg = np.concatenate([np.zeros(rest.shape[0]), np.repeat(box[None, :, 1], samples, 0).ravel(),
                              np.tile(speed, samples), np.tile(torque, samples)])
        solver = ca.nlpsol("excitation", "ipopt", {"x": w, "f": objective, "g": g}, {
            "ipopt.hessian_approximation": "limited-memory", "ipopt.max_iter": int(max_iter),
            "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
            "ipopt.tol": float(tol)})
    with stats.timer("solve"):
        w0 = np.concatenate([start.a.ravel(order="F"), start.b.ravel(order="F")])
        sol = solver(x0=w0, lbg=lbg, ubg=ubg)
    ipopt = solver.stats()
    status = from_ipopt(ipopt["return_status"])
    stats.iterations = int(ipopt.get("iter_count", 0))
    stats.attempts = 1
    message = f"IPOPT {ipopt['return_status']} after {stats.iterations} iterations"
    check_status(status, message)
    wopt = np.asarray(sol["x"]).ravel()
    n5 = 5 * harmonics
    trajectory = FourierTrajectory(start.centre, wopt[:n5].reshape(5, harmonics, order="F"),
                                   wopt[n5:].reshape(5, harmonics, order="F"), float(period))
    trajectory = repeat_axis(trajectory, SWING, int(swing_repeat))
    with stats.timer("verify"):
        cond, times, motion = trajectory_condition(regressor, base, trajectory, rate)
        cond0, _, _ = trajectory_condition(regressor, base, start, rate)
        limits = limits or MotionLimits.from_design(dyn.design)
        state = MotionState(motion.q, motion.qd, motion.qdd, dynamics=dyn)
        verification = check_motion(limits, state, t=times, interval=np.arange(times.size))
    if not verification.passed:
        raise SolverError(f"excitation: {verification.failure()} (lower the margin)")
    return ExcitationResult(status=status, message=message, stats=stats, trajectory=trajectory,
                            condition=cond, condition_start=cond0, verification=verification,
                            rate=float(rate))
