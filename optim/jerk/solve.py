r"""Jerk-limited time-optimal motion along a path (third-order TOPP): :func:`topp_jerk`.

Rest to rest with zero acceleration at both ends, under every limit of a
:class:`~hybrid5.optim.limits.MotionLimits`: joint torque, speed, acceleration and jerk, the
tool-tip limits, and any further :class:`~hybrid5.optim.limits.Limit`. The motion is
piecewise-constant path jerk in time on a fixed path grid (:mod:`.profile`): on each interval
:math:`[s_k, s_{k+1}]` a cubic :math:`s(\tau)` of duration :math:`h_k`. The method:

1. the TOPP-RA optimum without the jerk limits (:func:`hybrid5.optim.topp.topp`, on
   ``n_gridpoints`` uniform points): the time axis of the grid and the start;
2. the grid (:func:`jerk_grid`): half its points uniform in ``s`` with every breakpoint, half
   uniform in the reference's time, graded geometrically into both rest ends;
3. the start: the reference on that grid as speeds, accelerations, interval times and jerks,
   slowed until its jerk is within the limits (scaling time by :math:`1/\lambda` divides jerk by
   :math:`\lambda^3`);
4. the NLP of :mod:`.nlp` (variables :math:`\dot s_i, u_i, h_k, j_k`; objective
   :math:`\sum h_k`, exact) by IPOPT with exact derivatives;
5. the independent check of :mod:`hybrid5.optim.verify` on ``verify_density`` samples per
   interval of the exact profile, jerk included, and refinement of the intervals where a limit is
   exceeded by more than ``verify_tol`` (each split at its path midpoint, the new gridpoint
   taking the profile's exact state there), warm-started from the last profile, until it passes.

Measured (wu2017, smooth standard cycle, joint jerk 2e4 rad/s³ on theta1..3 and 4e4 on the
wrist): see ``docs/jerk.md``.
"""

from __future__ import annotations

import math
import time
import warnings
from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics.errors import InvalidInputError

from ..limits import MotionLimits, MotionState, PathPoint
from ..paths import JointPath
from ..status import InaccurateSolutionWarning, InfeasibleError, SolverError, SolveStats, Status
from ..topp import TOPP_TOL, ToppResult, make_grid, topp
from ..verify import VERIFY_DENSITY, VERIFY_TOL, Verification, check_motion, sample_grid
from .nlp import GridProblem, solve_on_grid
from .profile import JerkProfile

__all__ = ["DEFAULT_JERK_GRIDPOINTS", "END_GRADING", "JerkToppResult", "jerk_grid", "path_point3",
           "topp_jerk", "verify_profile"]

#: Default uniform gridpoints of the jerk-limited solve.
DEFAULT_JERK_GRIDPOINTS = 200
#: Geometric grading towards each end: extra gridpoints at ``h/2, h/4, ...`` (h the spacing
#: next to the end) down to ``END_GRADING`` times the path length. With a high jerk limit the
#: first interval (constant jerk from rest) costs about :math:`0.73\sqrt{2\Delta_0/\ddot s}` over
#: the torque-only optimum: 1.5 % of the standard cycle at 1e4 x its jerk limits ungraded, nothing
#: measurable graded.
END_GRADING = 1e-7
#: Rounds of refine-and-resolve after a failed check.
MAX_REFINEMENTS = 6
#: Speed factor of the TOPP-RA start (jerk scales with its cube).
START_SLOWDOWN = 0.7


def path_point3(joint_path: JointPath, s: np.ndarray, side: str = "right",
                dynamics=None) -> PathPoint:
    """Path derivatives up to third order at positions ``s`` (n,) as a :class:`PathPoint`."""
    q, dq, ddq, dddq = joint_path.evaluate3(s, side=side)
    tip = joint_path.tool_path.tip
    return PathPoint(q, dq, ddq, tip(s, 1, side=side), tip(s, 2, side=side), dddq=dddq,
                     tip3=tip(s, 3, side=side), dynamics=dynamics)


def jerk_grid(joint_path: JointPath, reference: ToppResult, n_gridpoints: int,
              at_rest: tuple[bool, bool] = (True, True)) -> np.ndarray:
    r"""The grid of the jerk-limited solve: half the points uniform in ``s`` (with every
    breakpoint), half uniform in the time of the torque-only optimum ``reference``, and a
    geometric grading into both rest ends.

    Points uniform in time are dense where the motion is slow, points uniform in ``s`` keep the
    rows dense along the path. The grading (``END_GRADING``) matters when the jerk limit is
    high: the first interval moves at constant jerk from rest, :math:`s = j_0\tau^3/6`, and
    reaches the acceleration :math:`u_1 = j_0 h_0` only at its end, so it takes
    :math:`\sqrt 3` times as long as at constant acceleration; graded, that interval is tiny.
    """
    n = max(int(n_gridpoints) // 2, 2)
    base = make_grid(joint_path, n)
    in_time = reference.path_state(np.linspace(0.0, reference.duration, n))[0]
    grid = np.union1d(base, in_time)
    h = float(np.min(np.diff(grid)[[0, -1]]))
    levels = max(1, math.ceil(math.log2(h / (END_GRADING * joint_path.length))))
    ends = h * 0.5 ** np.arange(1, levels + 1)
    # the motion is at rest at the stops and at the ends unless given boundary speeds there
    rests = [ends] if at_rest[0] else []
    rests += [joint_path.length - ends] if at_rest[1] else []
    rests += [np.concatenate([stop - ends, stop + ends]) for stop in joint_path.stops]
    grid = np.union1d(grid, np.concatenate(rests))
    # no interval much shorter than its neighbours away from the ends and the breakpoints
    keep = np.concatenate([[True], np.diff(grid) > 1e-3 * joint_path.length / n])
    near_rest = (grid < 2.0 * h) | (grid > joint_path.length - 2.0 * h)
    for stop in joint_path.stops:
        near_rest |= np.abs(grid - stop) < 2.0 * h
    keep |= np.isin(grid, joint_path.breakpoints) | near_rest
    return grid[keep]


def _finite(value, name: str, *, positive: bool = False) -> float:
    v = float(value)
    if not math.isfinite(v) or (positive and v < 0.0):
        raise InvalidInputError(f"{name} = {value!r}: must be finite" + (" and >= 0" if positive
                                                                          else ""))
    return v


def _check_path(joint_path: JointPath, limits: MotionLimits) -> None:
    """A jerk limit needs a path whose second derivative is continuous except at its stops
    (sharp corners, reversals), where the motion comes to rest at zero acceleration: at a
    curvature jump any motion at finite speed has unbounded jerk."""
    if limits.of_order(3):
        joint_path.require_curvature_continuity("jerk limits", except_stops=True)


def _grid_problem(joint_path, s, limits, dynamics, boundary=((0.0, 0.0), (0.0, 0.0))) -> GridProblem:
    starts = path_point3(joint_path, s[:-1], "right", dynamics)
    ends_ = path_point3(joint_path, s[1:], "left", dynamics)
    sd_max = np.full(s.shape, np.inf)
    for term in limits.of_order(1):
        for point, idx in ((starts, slice(0, -1)), (ends_, slice(1, None))):
            xb, _ = term.speed_bounds(point)
            sd_max[idx] = np.minimum(sd_max[idx], np.sqrt(xb.min(axis=1)))
    breaks = np.flatnonzero(np.isin(s, joint_path.breakpoints[1:-1]))
    stops = np.array([int(np.argmin(np.abs(s - stop))) for stop in joint_path.stops], dtype=int)
    return GridProblem(s, starts, ends_, sd_max, breaks, stops, sd_ends=tuple(boundary[0]),
                       u_ends=tuple(boundary[1]))


def _check_rest(joint_path, limits, dynamics, at_rest=(True, True)) -> None:
    """At rest at the path ends (those ``at_rest``) every order-2 limit must hold (e.g. gravity
    within the torque limit): no motion can start or stop otherwise."""
    zero = np.zeros((1, 1))
    for s_end, side, rest in ((0.0, "right", at_rest[0]), (joint_path.length, "left", at_rest[1])):
        if not rest:
            continue
        point = path_point3(joint_path, np.array([s_end]), side, dynamics)
        for term in limits.of_order(2):
            for name, r in term.value_ratios(term.path_value(point, zero, zero)):
                if r[0] > 1.0:
                    raise InfeasibleError(
                        f"no admissible motion: at rest at s = {s_end:.6g} m, {name} is "
                        f"{r[0]:.4g} x its limit", where=s_end, which=name)


def _jerk_ratio(problem: GridProblem, limits: MotionLimits, profile: JerkProfile) -> float:
    """Largest ratio jerk/limit of a profile at the ends of its intervals (the NLP's rows)."""
    worst = 0.0
    sddd = profile.j[:, None]
    for point, sl in ((problem.starts, slice(0, -1)), (problem.ends, slice(1, None))):
        sd, sdd = profile.sd[sl, None], profile.u[sl, None]
        for term in limits.of_order(3):
            for _, r in term.value_ratios(term.path_value(point, sd, sdd, sddd)):
                worst = max(worst, float(np.max(r)))
    return worst


def _reference(joint_path, limits, dynamics, n_gridpoints, stats, sd_ends=(0.0, 0.0)
               ) -> ToppResult:
    """The torque-only (TOPP-RA) optimum: the grid's time axis and the NLP's start (an end
    speed the limits do not admit raises :class:`InfeasibleError` here, naming it)."""
    res = topp(joint_path, limits.up_to_order(2), dynamics=dynamics, n_gridpoints=n_gridpoints,
               sd_start=sd_ends[0], sd_end=sd_ends[1], refine=False, warn=False, verify_density=2)
    stats.notes.append(f"start: TOPP-RA without jerk limits, {res.duration:.6g} s")
    return res


def _start(reference: ToppResult, problem: GridProblem, limits) -> JerkProfile:
    r"""The torque-only optimum on the grid as a jerk profile, slowed by ``START_SLOWDOWN`` or
    more, until its jerk at the interval ends is within the limits.

    The speeds at the gridpoints are the reference's (exact: its :math:`\dot s^2` is linear in
    ``s`` on its intervals), the accelerations its piecewise-constant ones interpolated between
    its interval midpoints, the interval times :math:`2\Delta_k/(\dot s_k + \dot s_{k+1})` and
    the jerks :math:`(u_{k+1} - u_k)/h_k` (nearly consistent; IPOPT closes the gaps). Scaling
    time by :math:`1/\lambda` multiplies speed by :math:`\lambda`, acceleration by
    :math:`\lambda^2`, jerk by :math:`\lambda^3` and the interval times by :math:`1/\lambda`."""
    s = problem.s
    sd = np.sqrt(np.maximum(np.interp(s, reference.s, reference.sd**2), 0.0))
    u = np.interp(s, 0.5 * (reference.s[:-1] + reference.s[1:]), reference.sdd)
    sd[problem.stops] = 0.0  # at rest at the stops
    u[problem.stops] = 0.0
    sd[[0, -1]], u[[0, -1]] = problem.sd_ends, problem.u_ends
    profile = JerkProfile.from_speeds(s, sd, u)
    ratio = _jerk_ratio(problem, limits, profile)
    lam = min(START_SLOWDOWN, ratio ** (-1.0 / 3.0)) if ratio > 0.0 else START_SLOWDOWN
    return JerkProfile(s, lam * profile.sd, lam**2 * profile.u, profile.h / lam,
                       lam**3 * profile.j)


def verify_profile(joint_path: JointPath, profile: JerkProfile, limits: MotionLimits,
                   dynamics=None, *, density: int = VERIFY_DENSITY,
                   tol: float = VERIFY_TOL) -> Verification:
    r"""Every limit, jerk included, on ``density`` samples per interval of the exact profile.

    At each sample the path state :math:`(\dot s, \ddot s, \dddot s)` is the profile's
    (:meth:`JerkProfile.at`), the joint motion the chain rule of third order on the exact joint
    path (:meth:`JointPath.motion`), torques the inverse dynamics, tool-tip quantities from
    :math:`p', p'', p'''`; times from :meth:`JerkProfile.time_at`.
    """
    s, interval, right_end = sample_grid(profile.s, max(int(density), 2))
    sd, sdd, sddd = profile.at(s, interval)
    t = profile.time_at(s, interval)
    q, qd, qdd, qddd = (np.empty((s.shape[0], 5)) for _ in range(4))
    tv, ta, tj = (np.empty((s.shape[0], 3)) for _ in range(3))
    for side, sel in (("right", ~right_end), ("left", right_end)):
        q[sel], qd[sel], qdd[sel], qddd[sel] = joint_path.motion(s[sel], sd[sel], sdd[sel],
                                                                 sddd[sel], side=side)
        p1, p2, p3 = (joint_path.tool_path.tip(s[sel], k, side=side) for k in (1, 2, 3))
        a, b, c = sd[sel, None], sdd[sel, None], sddd[sel, None]
        tv[sel], ta[sel] = p1 * a, p1 * b + p2 * a**2
        tj[sel] = p1 * c + 3.0 * p2 * a * b + p3 * a**3
    state = MotionState(q, qd, qdd, tip_velocity=tv, tip_acceleration=ta, qddd=qddd,
                        tip_jerk=tj, dynamics=dynamics)
    return check_motion(limits, state, t=t, interval=interval, s=s, tol=tol)


@dataclass
class JerkToppResult(ToppResult):
    """Outcome of :func:`topp_jerk`: a :class:`~hybrid5.optim.topp.ToppResult` whose path
    acceleration is continuous.

    Differences from the second-order result: ``sdd`` (N+1,) is the path acceleration at the
    gridpoints (linear in time between them: the path jerk is constant on each interval),
    ``profile`` the exact :class:`JerkProfile`, and samples carry the path and joint jerk.
    """

    profile: JerkProfile | None = None
    second_order_duration: float = math.nan

    def path_state(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(s, sd, sdd)`` at times ``t`` (n,), from the exact profile."""
        s, sd, sdd, _ = self.profile.state_at_time(t)
        return s, sd, sdd

    def path_jerk(self, s) -> np.ndarray:
        return self.profile.at(s)[2]

    def summary(self) -> dict:
        out = super().summary()
        out["jerk_limited"] = True
        return out


def topp_jerk(joint_path: JointPath, limits: MotionLimits, *, dynamics=None,
              n_gridpoints: int = DEFAULT_JERK_GRIDPOINTS, refine: bool = True,
              max_refinements: int = MAX_REFINEMENTS, verify_density: int = VERIFY_DENSITY,
              verify_tol: float = TOPP_TOL, warn: bool = True, sd_start: float = 0.0,
              sd_end: float = 0.0, sdd_start: float = 0.0,
              sdd_end: float = 0.0) -> JerkToppResult:
    """Jerk-limited time-optimal motion along a joint path, by default rest to rest at zero
    acceleration, or between given boundary states (path speed and acceleration at both ends).

    Parameters
    ----------
    joint_path : JointPath
        With jerk limits, a curvature-continuous path (e.g. ``blend="smooth"``).
    limits : MotionLimits
        Any limits; jerk limits (``joint_jerk``, ``tool_jerk``, order-3 extras) are imposed
        here, all others as in :func:`~hybrid5.optim.topp.topp`.
    dynamics : object, optional
        Required with torque limits.
    n_gridpoints : int
        Uniform gridpoints before grading and refinement (default 200).
    refine, max_refinements, verify_density, verify_tol, warn
        As for :func:`~hybrid5.optim.topp.topp`.
    sd_start, sd_end : float
        Path speed at the ends (m/s, >= 0; default 0).
    sdd_start, sdd_end : float
        Path acceleration at the ends (m/s², default 0): with the speeds, the boundary states
        (e.g. to join two moves without stopping).

    Returns
    -------
    JerkToppResult
        ``OPTIMAL``, or ``OPTIMAL_INACCURATE`` (warns) when IPOPT stopped at an acceptable point
        or the refinement budget ran out before the check passed.

    Raises
    ------
    InvalidInputError
        Bad limits or grid size, or jerk limits on a path with a curvature jump (named).
    InfeasibleError
        No motion meets the limits (at rest at an end, or along the path).
    SolverError
        IPOPT failed otherwise.
    """
    if not isinstance(joint_path, JointPath):
        raise InvalidInputError(f"joint_path: expected a JointPath, got "
                                f"{type(joint_path).__name__}")
    if not isinstance(limits, MotionLimits):
        raise InvalidInputError(f"limits: expected a MotionLimits, got {type(limits).__name__}")
    n = int(n_gridpoints)
    if n != n_gridpoints or n < 4:
        raise InvalidInputError(f"n_gridpoints = {n_gridpoints!r}: must be an integer >= 4")
    _check_path(joint_path, limits)
    sd_ends = tuple(_finite(v, name, positive=True) for v, name in ((sd_start, "sd_start"),
                                                                    (sd_end, "sd_end")))
    u_ends = tuple(_finite(v, name) for v, name in ((sdd_start, "sdd_start"),
                                                    (sdd_end, "sdd_end")))
    boundary = (sd_ends, u_ends)
    stats = SolveStats(solver="ipopt-jerk")
    t_start = time.perf_counter()
    at_rest = tuple(sd == 0.0 and u == 0.0 for sd, u in zip(sd_ends, u_ends, strict=True))
    _check_rest(joint_path, limits, dynamics, at_rest)
    with stats.timer("start"):
        reference = _reference(joint_path, limits, dynamics, n, stats, sd_ends)
    with stats.timer("coefficients"):
        problem = _grid_problem(joint_path, jerk_grid(joint_path, reference, n, at_rest), limits,
                                dynamics, boundary)
    with stats.timer("start"):
        start = _start(reference, problem, limits)
    second_order_duration = reference.duration
    verification = None
    for rnd in range(max_refinements + 1):
        if rnd:
            with stats.timer("coefficients"):
                problem = _grid_problem(joint_path, start.s, limits, dynamics, boundary)
        stats.attempts += 1
        with stats.timer("ipopt"):
            profile, status, message, iterations = solve_on_grid(problem, limits, start)
        stats.iterations += iterations
        if status is Status.INFEASIBLE:
            raise InfeasibleError(f"{message}: no jerk-limited motion meets the limits along the "
                                  "path", which="jerk-limited NLP")
        if not status.is_success:
            raise SolverError(f"jerk-limited TOPP failed: {message}", status=status)
        with stats.timer("verification"):
            verification = verify_profile(joint_path, profile, limits, dynamics,
                                          density=verify_density, tol=verify_tol)
        if verification.passed or not refine or rnd == max_refinements:
            break
        bad = verification.bad_intervals
        stats.notes.append(verification.refinement_note(rnd + 1))
        start = profile.split(bad)
    if not verification.passed:
        status = Status.OPTIMAL_INACCURATE
        message = f"{message}; {verification.failure()}"
    stats.times["other"] = time.perf_counter() - t_start - sum(stats.times.values())
    result = JerkToppResult(
        status=status, message=message, stats=stats,
        solution={"sd": profile.sd, "u": profile.u, "h": profile.h, "j": profile.j},
        duration=profile.duration, s=profile.s, sd=profile.sd, sdd=profile.u, t=profile.t,
        binding=verification.binding, binding_ratio=verification.binding_ratio,
        verification=verification, joint_path=joint_path, limits=limits, dynamics=dynamics,
        profile=profile, second_order_duration=second_order_duration)
    if status.is_inaccurate and warn:
        warnings.warn(message, InaccurateSolutionWarning, stacklevel=2)
    return result

