"""The TOPP solve: grid, rows, the retry ladder (TOPP-RA, then the SOCP), verification between
gridpoints and refinement until it passes."""

from __future__ import annotations

import math
import time
import warnings

import numpy as np

from hybrid5.kinematics.errors import InvalidInputError

from ..limits import MotionLimits
from ..paths import JointPath
from ..status import InaccurateSolutionWarning, InfeasibleError, SolverError, SolveStats, Status
from ..timing import interval_times
from ..verify import PATH_VERIFY_DENSITY, verify_parameterization
from .constraints import PathConstraints, path_constraints
from .grid import DEFAULT_GRIDPOINTS, MIN_GAP_FRACTION, clean_grid, make_grid
from .result import ToppResult
from .socp import solve_socp
from .solvers import Profile, raise_infeasible, solve_toppra

__all__ = ["MAX_REFINEMENTS", "MAX_SHRINKS", "TOPP_TOL", "topp"]

#: Maximum rounds of refine-and-resolve after a failed verification.
MAX_REFINEMENTS = 8
#: Allowed relative excess of any limit between gridpoints of a delivered TOPP motion (0.1 %).
TOPP_TOL = 1e-3
#: Rounds of uniform slow-down tried when the refinement budget runs out (docs/topp.md).
MAX_SHRINKS = 6

def _check_speed(value, what: str) -> float:
    v = float(value)
    if not (math.isfinite(v) and v >= 0.0):
        raise InvalidInputError(f"{what} = {value!r} m/s: must be finite and >= 0")
    return v


def _check_boundary(cons: PathConstraints, sd_start: float, sd_end: float) -> None:
    """Boundary path speeds must respect the speed bounds at the path ends."""
    for i, sd, what in ((0, sd_start, "sd_start"), (-1, sd_end, "sd_end")):
        if sd**2 > cons.xmax[i] * (1.0 + 1e-12):
            which = f"boundary path speed ({cons.xmax_label[i]})"
            raise InfeasibleError(
                f"{what} = {sd:.6g} m/s exceeds the largest admissible path speed "
                f"{math.sqrt(cons.xmax[i]):.6g} m/s at s = {cons.s[i]:.6g} m: {which}",
                where=float(cons.s[i]), which=which, index=i % cons.s.shape[0])


def _solve_grid(cons, sd_start, sd_end, stats, joint_path):
    """Retry ladder on one grid: TOPP-RA (compiled passes, else seidel), then the SOCP
    (Clarabel)."""
    stats.attempts += 1
    with stats.timer("toppra"):
        profile = solve_toppra(cons, sd_start, sd_end)
    if profile.status is Status.OPTIMAL:
        return profile
    stats.notes.append(f"{profile.message} on {cons.s.shape[0]} gridpoints; retried with the "
                       "SOCP (Clarabel)")
    stats.attempts += 1
    with stats.timer("socp"):
        socp = solve_socp(cons, sd_start, sd_end)
    if socp.status.is_success:
        return Profile(socp.solution["x"], socp.status, socp.message, "clarabel-socp",
                        socp.stats.iterations, profile.controllable)
    if socp.status is Status.INFEASIBLE or profile.status is Status.INFEASIBLE:
        raise_infeasible(cons, profile, joint_path)
    raise SolverError(f"TOPP failed: {profile.message}; SOCP: {socp.message}",
                      status=socp.status)


def topp(joint_path: JointPath, limits: MotionLimits, *, dynamics=None, gridpoints=None,
         n_gridpoints: int = DEFAULT_GRIDPOINTS, sd_start: float = 0.0, sd_end: float = 0.0,
         scheme: str = "interpolation", refine: bool = True,
         max_refinements: int = MAX_REFINEMENTS,
         verify_density: int = PATH_VERIFY_DENSITY, verify_tol: float = TOPP_TOL,
         warn: bool = True) -> ToppResult:
    r"""Time-optimal parameterisation of a joint path under the given limits.

    Parameters
    ----------
    joint_path : JointPath
    limits : MotionLimits
    dynamics : object, optional
        ``path_coefficients(q, dq, ddq) -> (A, B, C)`` and ``inverse_dynamics(q, qd, qdd)``
        (e.g. ``hybrid5.kinematics.dynamics.Dynamics(robot)``); required with torque limits.
    gridpoints : (M,) array, optional
        The grid (must contain every breakpoint); default :func:`make_grid` with
        ``n_gridpoints``.
    n_gridpoints : int
        Uniform gridpoints of the default grid (default 500).
    sd_start, sd_end : float
        Path speeds at the ends (m/s), default 0 (rest to rest).
    scheme : {"interpolation", "collocation"}
        Discretisation of the constraints (see :func:`path_constraints`).
    refine : bool
        Refine and resolve until the check between gridpoints passes (default True).
    max_refinements : int
        Rounds of refinement allowed.
    verify_density, verify_tol : int, float
        Least samples per interval (ends included; 3, and at least
        :data:`~hybrid5.optim.verify.VERIFY_PATH_SAMPLES` sub-intervals along the path, see
        :func:`~hybrid5.optim.verify.path_sample_counts`) and allowed relative excess of the
        check (:data:`TOPP_TOL` = 0.001). Where the check fails the grid is refined
        (``max_refinements`` rounds); if it still fails, a rest-to-rest motion is slowed down
        uniformly until it passes (:func:`_shrink`).
    warn : bool
        Emit :class:`InaccurateSolutionWarning` for an inaccurate solution (default True); the
        status says so either way. Callers that act on the status pass False instead of
        filtering the warning: ``warnings.catch_warnings`` is process-wide, so it races between
        the threads of a threaded Dask worker.

    Returns
    -------
    ToppResult
        ``OPTIMAL``, or ``OPTIMAL_INACCURATE`` (with an :class:`InaccurateSolutionWarning`) when
        the SOCP fallback was inaccurate or the refinement budget ran out before the check
        passed.

    Raises
    ------
    InfeasibleError
        When no motion satisfies the limits: ``where`` (m), ``which`` (constraint).
    SolverError
        When both solvers fail numerically.
    InvalidInputError
        Bad limits, grid or boundary speeds.
    """
    if not isinstance(joint_path, JointPath):
        raise InvalidInputError(f"joint_path: expected a JointPath, got "
                                f"{type(joint_path).__name__}")
    if not isinstance(limits, MotionLimits):
        raise InvalidInputError(f"limits: expected a MotionLimits, got {type(limits).__name__}")
    sd0 = _check_speed(sd_start, "sd_start")
    sd1 = _check_speed(sd_end, "sd_end")
    stats = SolveStats(solver="toppra")
    t_start = time.perf_counter()
    if gridpoints is None:
        grid = make_grid(joint_path, n_gridpoints)
    else:
        grid, dropped = clean_grid(joint_path, gridpoints)
        if dropped:
            stats.notes.append(f"dropped {dropped} gridpoint(s) closer than {MIN_GAP_FRACTION} "
                               "of the median spacing to a breakpoint or a neighbour")
    verification = None
    for rnd in range(max_refinements + 1):
        with stats.timer("coefficients"):
            cons = path_constraints(joint_path, grid, limits, dynamics, scheme=scheme)
        _check_boundary(cons, sd0, sd1)
        profile = _solve_grid(cons, sd0, sd1, stats, joint_path)
        stats.iterations += profile.iterations
        stats.solver = profile.solver
        with stats.timer("verification"):
            verification = verify_parameterization(joint_path, cons.s, profile.x, limits,
                                                   dynamics, density=verify_density,
                                                   tol=verify_tol)
        if verification.passed or not refine or rnd == max_refinements:
            break
        bad = verification.bad_intervals
        mids = 0.5 * (cons.s[bad] + cons.s[bad + 1])
        stats.notes.append(verification.refinement_note(rnd + 1))
        grid = np.union1d(cons.s, mids)
    status, message = profile.status, profile.message
    x = profile.x
    if not verification.passed and refine and sd0 == 0.0 and sd1 == 0.0:
        with stats.timer("verification"):
            x, verification = _shrink(joint_path, cons, x, verification, limits, dynamics,
                                      verify_density, stats)
    if not verification.passed:
        status = Status.OPTIMAL_INACCURATE
        message = f"{message}; {verification.failure()}"
    # the time outside the named phases (grid, checks, assembly), so that the phases add up
    stats.times["other"] = time.perf_counter() - t_start - sum(stats.times.values())
    result = _assemble(cons, x, status, message, stats, verification, joint_path,
                       limits, dynamics)
    if status.is_inaccurate and warn:
        warnings.warn(message, InaccurateSolutionWarning, stacklevel=2)
    return result


def _shrink(joint_path, cons, x, verification, limits, dynamics, density, stats):
    r"""Slow a verified-failing rest-to-rest profile down uniformly until the check passes.

    Scaling :math:`x = \dot s^2` by :math:`c < 1` scales the path acceleration
    :math:`u = x'/2` by :math:`c` too, so every joint speed scales by :math:`\sqrt c`, every
    acceleration-dependent term :math:`a(s) u + b(s) x` of an order-2 limit by :math:`c`, and
    the velocity-independent term (gravity) stays: each limit ratio goes down (the row form
    :math:`a u + b x + c` of Pham & Pham 2018, doi:10.1109/TRO.2018.2819195, section II).
    With the worst excess :math:`e` the next factor is :math:`c/(1 + 2e)`; the duration grows
    by :math:`1/\sqrt c`. Up to :data:`MAX_SHRINKS` rounds; the last verification is returned
    either way.
    """
    c = 1.0
    for _ in range(MAX_SHRINKS):
        if verification.passed:
            break
        c /= 1.0 + 2.0 * max(verification.max_violation, verification.tol)
        verification = verify_parameterization(joint_path, cons.s, c * x, limits, dynamics,
                                               density=density, tol=verification.tol)
    stats.notes.append(f"refinement budget spent: path speed squared scaled by {c:.6g} "
                       f"(duration x {1.0 / math.sqrt(c):.6g}) so that every limit holds "
                       f"within {verification.tol:.2%}"
                       + ("" if verification.passed else "; the check still fails"))
    return c * x, verification


def _assemble(cons, x, status, message, stats, verification, joint_path, limits, dynamics):
    x = np.maximum(x, 0.0)
    sd = np.sqrt(x)
    delta = np.diff(cons.s)
    u = np.diff(x) / (2.0 * delta)
    dt = interval_times(delta, sd[:-1], sd[1:])
    t = np.concatenate([[0.0], np.cumsum(dt)])
    rows = cons.row_values(np.append(u, u[-1]), x)[:-1]
    with np.errstate(divide="ignore", invalid="ignore"):
        speed_ratio = np.where(np.isfinite(cons.xmax), x / cons.xmax, 0.0)[:-1]
    if rows.shape[1]:
        k = np.argmax(rows, axis=1)
        row_best = rows[np.arange(rows.shape[0]), k]
    else:
        k = np.zeros(delta.shape[0], dtype=int)
        row_best = np.full(delta.shape[0], -np.inf)
    use_speed = speed_ratio >= row_best
    row_names = np.array([name.rsplit(" at ", 1)[0] for name in cons.labels] or ["none"])
    binding = tuple(np.where(use_speed, np.array(cons.xmax_label[:-1]), row_names[k]).tolist())
    ratio = np.where(use_speed, speed_ratio, row_best)
    return ToppResult(status=status, message=message, stats=stats,
                      solution={"x": x, "u": u}, duration=float(t[-1]), s=cons.s, sd=sd,
                      sdd=u, t=t, binding=binding, binding_ratio=ratio,
                      verification=verification, joint_path=joint_path, limits=limits,
                      dynamics=dynamics)


# --- plots (matplotlib axes in and out; no pyplot state) --------------------------------------
