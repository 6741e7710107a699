r"""Independent check of a trajectory between its gridpoints: one record for every solver.

Every trajectory the toolkit returns (a TOPP parameterisation of a path, a free-path minimum-time
motion) is sampled inside each of its intervals, its joint motion rebuilt exactly, and every
limit of its :class:`~hybrid5.optim.limits.MotionLimits` recomputed there from the limit's own
:meth:`~hybrid5.optim.limits.Limit.ratios`: torques from the dynamics' **inverse dynamics** (not
from the coefficients the solver used), speeds, accelerations, tool-tip quantities. The outcome
is a :class:`Verification`: the worst ratio value/limit of each limit, where and when it occurs,
and the worst penetration of each geometric constraint.

For a TOPP solution, which fixes :math:`x_i = \dot s_i^2` at the gridpoints and a constant path
acceleration :math:`u_i = (x_{i+1} - x_i) / (2\Delta_i)` on each interval, inside interval ``i``

.. math::
    x(s) = x_i + 2u_i(s - s_i), \qquad \dot s = \sqrt{x(s)}, \qquad \ddot s = u_i, \qquad
    t(s) = t_i + \frac{2(s - s_i)}{\dot s_i + \dot s(s)},

and :math:`\dot q = q'\dot s`, :math:`\ddot q = q'\ddot s + q''\dot s^2` from the exact joint path
(:func:`verify_parameterization`); tool-tip speed :math:`|p'|\dot s` and acceleration
:math:`|p'\ddot s + p''\dot s^2|`.

Sampling of a path parameterisation (:func:`path_sample_counts`): interval ``i`` of length
:math:`\Delta_i` on a path of length :math:`L` gets
:math:`n_i = \max(d - 1, \lceil P\Delta_i / L\rceil)` equal sub-intervals (``d`` =
``density`` samples per interval, default :data:`PATH_VERIFY_DENSITY` = 3; ``P`` =
:data:`VERIFY_PATH_SAMPLES` = 1500), so no two samples are further apart than
:math:`\min(\Delta_i/2, L/P)`. Why the midpoint carries the check on a fine grid: with
:math:`u_i` constant and :math:`x` linear on the interval, every order-2 quantity is
:math:`v(s) = a(s)u_i + b(s)x(s) + c(s)`, smooth in ``s``, and the solver bounds it at both ends
(the interpolation scheme), so between them it differs from its chord by
:math:`\tfrac12 v''(\xi)(s - s_i)(s_{i+1} - s)` (linear interpolation error), largest at the
midpoint, :math:`\Delta_i^2 v''/8`; the samples at spacing ``h`` miss the maximum by at most
:math:`h^2 |v''| / 8` (the error of linear interpolation, e.g. Burden & Faires, *Numerical
Analysis*, Thm. 3.3). The absolute step ``L/P`` covers coarse grids. Where :math:`v''` itself
varies inside an interval the maximum moves off the midpoint, so a second pass
(:func:`suspect_intervals`) samples 10 times more finely every interval whose sampled ratios
plus their second differences come within reach of ``1 + tol``.
``tests/test_verify_density.py`` injects torque excesses confined inside one interval and checks
they are found (docs/topp.md, "Where it samples").
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from .limits import MotionLimits, MotionState
from .paths.joint import path_chain_rule
from .timing import interval_times

__all__ = ["PATH_VERIFY_DENSITY", "VERIFY_DENSITY", "VERIFY_PATH_SAMPLES", "VERIFY_TOL",
           "Clearance", "LimitCheck", "Verification", "check_motion", "finite_or_none",
           "limit_ratios", "path_sample_counts", "sample_grid", "summarize_ratios",
           "suspect_intervals", "verify_parameterization"]

#: Default tolerance of the check: a limit may be exceeded by at most 1 % between gridpoints.
VERIFY_TOL = 0.01
#: Default samples per interval (both ends included): 10 sub-intervals, 10x the gridpoint density.
VERIFY_DENSITY = 11
#: Least samples per interval of a path parameterisation (both ends and the midpoint).
PATH_VERIFY_DENSITY = 3
#: Least sub-intervals of the check along a whole path (sample step at most L / 1500).
VERIFY_PATH_SAMPLES = 1500


def finite_or_none(v: float):
    """``float(v)``, or None when it is not finite (for JSON summaries)."""
    return float(v) if math.isfinite(v) else None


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
        Path position (m) of the worst sample (NaN where the motion has no given path).
    t : float
        Time (s) of the worst sample.
    interval : int
        Grid interval holding it.
    """

    name: str
    ratio: float
    s: float
    t: float
    interval: int


@dataclass(frozen=True)
class Clearance:
    """Worst penetration (m, > 0 inside) of the floor or of one keep-out box, with its time
    ``t`` (s), path position ``s`` (m, NaN without a path) and ``interval``."""

    name: str
    depth: float
    s: float
    t: float
    interval: int


@dataclass(frozen=True)
class Verification:
    """Outcome of a check between gridpoints (:func:`check_motion`).

    Attributes
    ----------
    checks : tuple of LimitCheck
        One per limited quantity.
    tol : float
        Allowed relative excess over a limit.
    samples : int
        Number of samples used.
    bad_intervals : (k,) int array
        Intervals in which some sample exceeds a limit by more than ``tol``.
    clearances : tuple of Clearance
        One per geometric constraint (floor, each box); empty for a path-following motion.
    clearance_tol : float
        Allowed penetration (m).
    binding : tuple of str
        (N,) per interval, the limit with the highest sampled ratio.
    binding_ratio : (N,) array
        That ratio (1 is on the limit).
    """

    checks: tuple[LimitCheck, ...]
    tol: float
    samples: int
    bad_intervals: np.ndarray
    clearances: tuple[Clearance, ...] = ()
    clearance_tol: float = 0.0
    binding: tuple[str, ...] = ()
    binding_ratio: np.ndarray = field(default_factory=lambda: np.zeros(0))

    @property
    def limits(self) -> tuple[LimitCheck, ...]:
        """The limit checks (the name the free-path planner's record used)."""
        return self.checks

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
    def max_penetration(self) -> float:
        """Largest penetration (m) of the floor or a box (negative: the closest approach;
        ``-inf`` without geometric constraints)."""
        return max((c.depth for c in self.clearances), default=-math.inf)

    @property
    def passed(self) -> bool:
        return self.max_violation <= self.tol and self.max_penetration <= self.clearance_tol

    def failure(self) -> str:
        """What a failed check says: the worst limit, its ratio and where."""
        w = self.worst
        where = f"s = {w.s:.6g} m" if math.isfinite(w.s) else f"t = {w.t:.6g} s"
        return (f"check between gridpoints failed: {w.name} reaches {w.ratio:.4f} x its limit "
                f"at {where}")

    def refinement_note(self, round_: int) -> str:
        """The solve note of a refinement round that splits the bad intervals."""
        return (f"round {round_}: {self.worst.name} at {self.worst.ratio:.4f} x limit; split "
                f"{self.bad_intervals.size} interval(s)")

    def as_dict(self) -> dict:
        out = {"passed": self.passed, "tol": self.tol, "samples": self.samples,
               "max_violation": self.max_violation,
               "limits": {c.name: {"ratio": c.ratio, "s": finite_or_none(c.s), "t": c.t}
                          for c in self.checks}}
        if self.clearances:
            out.update({"clearance_tol_m": self.clearance_tol,
                        "max_penetration_m": finite_or_none(self.max_penetration),
                        "clearances": {c.name: {"depth_m": c.depth, "s": finite_or_none(c.s),
                                                "t": c.t} for c in self.clearances}})
        return out


def limit_ratios(limits: MotionLimits, state: MotionState) -> tuple[list[str], np.ndarray]:
    """Names and ratios ``|value| / limit`` (n, k) of every limited quantity of ``limits`` on a
    sampled motion (each limit's :meth:`~hybrid5.optim.limits.Limit.ratios`)."""
    names, columns = [], []
    for term in limits.terms:
        for name, r in term.ratios(state):
            names.append(name)
            columns.append(r)
    n = np.shape(state.q)[0] if state.q is not None else 0
    return names, np.column_stack(columns) if columns else np.zeros((n, 0))


def check_motion(limits: MotionLimits, state: MotionState, *, t: np.ndarray,
                 interval: np.ndarray, s: np.ndarray | None = None, tol: float = VERIFY_TOL,
                 depths=(), clearance_tol: float = 0.0) -> Verification:
    """Every limit of ``limits`` on a sampled motion, and the worst of each.

    Parameters
    ----------
    limits : MotionLimits
    state : MotionState
        The motion at the samples, (n, 5) and (n, 3) fields as the limits need them.
    t, interval : (n,) arrays
        Time (s) and grid interval of each sample.
    s : (n,) array, optional
        Path position (m) of each sample.
    tol : float
        Allowed relative excess.
    depths : sequence of (name, (n,) array)
        Penetrations (m, > 0 inside) of geometric constraints.
    clearance_tol : float
        Allowed penetration (m).
    """
    names, ratios = limit_ratios(limits, state)
    return summarize_ratios(names, ratios, t=t, interval=interval, s=s, tol=tol, depths=depths,
                            clearance_tol=clearance_tol)


def summarize_ratios(names, ratios: np.ndarray, *, t: np.ndarray, interval: np.ndarray,
                     s: np.ndarray | None = None, tol: float = VERIFY_TOL, depths=(),
                     clearance_tol: float = 0.0) -> Verification:
    """The :class:`Verification` of sampled ratios ``ratios`` (n, k) named ``names`` (k,), the
    other arguments as :func:`check_motion`."""
    s = np.full(t.shape, np.nan) if s is None else s
    checks = []
    for j, name in enumerate(names):
        k = int(np.argmax(ratios[:, j]))
        checks.append(LimitCheck(name, float(ratios[k, j]), float(s[k]), float(t[k]),
                                 int(interval[k])))
    if not names:
        ratios = np.zeros((t.shape[0], 1))
    bad = (ratios > 1.0 + tol).any(axis=1)
    # per interval, the sample and limit of the highest ratio
    row_best = ratios.max(axis=1)
    order = np.lexsort((-row_best, interval))
    first = order[np.flatnonzero(np.r_[True, np.diff(interval[order]) != 0])]
    best_col = ratios[first].argmax(axis=1)
    binding = tuple(names[c] if names else "none" for c in best_col)
    clear = []
    for name, d in depths:
        k = int(np.argmax(d))
        clear.append(Clearance(name, float(d[k]), float(s[k]), float(t[k]), int(interval[k])))
    return Verification(tuple(checks), float(tol), int(t.shape[0]), np.unique(interval[bad]),
                        tuple(clear), float(clearance_tol), binding, row_best[first])


def sample_grid(s_grid: np.ndarray, density, intervals=None) -> tuple[np.ndarray, ...]:
    r"""Samples of every interval (or of ``intervals``), ends included:
    ``(s, interval, is_right_end)``, each (n,).

    ``density`` is the number of samples per interval (>= 2): one int for all, or an int array
    with one per interval sampled. Interval ``i`` with ``n = density_i - 1`` sub-intervals gets
    :math:`s_i + \Delta_i\,j/n`, ``j = 0..n``, its right end exactly :math:`s_{i+1}`.
    """
    which = np.arange(s_grid.shape[0] - 1) if intervals is None else np.asarray(intervals, int)
    left, right = s_grid[which], s_grid[which + 1]
    counts = np.broadcast_to(np.asarray(density, dtype=int), which.shape)
    slot = np.repeat(np.arange(which.shape[0]), counts)
    sub = (counts - 1)[slot]
    j = np.arange(slot.shape[0]) - np.repeat(np.cumsum(counts) - counts, counts)
    # j * (1/n) as numpy.linspace computes it, so a fixed density samples as before bit for bit
    s = left[slot] + (right - left)[slot] * (j * (1.0 / sub))
    right_end = j == sub
    s[right_end] = right[slot[right_end]]
    return s, which[slot], right_end


def path_sample_counts(s_grid: np.ndarray, density: int = PATH_VERIFY_DENSITY,
                       path_samples: int = VERIFY_PATH_SAMPLES) -> np.ndarray:
    r"""Samples per interval (ends included) of the first pass of the check of a path
    parameterisation, (N,) int: :math:`1 + \max(d - 1, \lceil P\Delta_i / L\rceil)` (see the
    module docstring)."""
    delta = np.diff(s_grid)
    length = s_grid[-1] - s_grid[0]
    # the 1e-9 keeps an interval of exactly L/P at one sub-interval despite rounding
    by_path = np.ceil(int(path_samples) * delta / length - 1e-9).astype(int)
    return 1 + np.maximum(max(int(density), 2) - 1, by_path)


def suspect_intervals(ratios: np.ndarray, interval: np.ndarray, tol: float) -> np.ndarray:
    r"""Intervals whose samples could hide an excess: for some limit and three consecutive
    samples of the interval, :math:`\max(r_{j-1}, r_j, r_{j+1}) + |r_{j-1} - 2r_j + r_{j+1}|
    > 1 + tol`.

    The second difference is :math:`h^2 r''`; between samples ``h`` apart a smooth ratio
    exceeds the larger neighbour by at most :math:`h^2|r''|/8` (the linear interpolation
    error), so the margin is eight times that estimate.

    Parameters
    ----------
    ratios : (n, k) array
        Sampled ratios, samples grouped by interval in path order.
    interval : (n,) int array
    tol : float

    Returns
    -------
    (m,) int array
        Sorted intervals.
    """
    if ratios.shape[0] < 3 or ratios.shape[1] == 0:
        return np.zeros(0, dtype=int)
    lo, mid, hi = ratios[:-2], ratios[1:-1], ratios[2:]
    bound = np.maximum(np.maximum(lo, mid), hi) + np.abs(lo - 2.0 * mid + hi)
    same = interval[:-2] == interval[2:]
    flagged = same & (bound > 1.0 + tol).any(axis=1)
    return np.unique(interval[1:-1][flagged])


def verify_parameterization(joint_path, s_grid, x_grid, limits: MotionLimits, dynamics=None, *,
                            density: int = PATH_VERIFY_DENSITY,
                            path_samples: int = VERIFY_PATH_SAMPLES, resample: int = 10,
                            tol: float = VERIFY_TOL) -> Verification:
    r"""Resample a parameterisation between gridpoints and recompute every limited quantity.

    Two passes: every interval at :func:`path_sample_counts` samples; then every interval that
    :func:`suspect_intervals` flags, ``resample`` times more finely (its first-pass samples
    replaced).

    Parameters
    ----------
    joint_path : JointPath
    s_grid : (N+1,) array
        Gridpoints (m).
    x_grid : (N+1,) array
        Squared path speeds (m²/s²) at the gridpoints.
    limits : MotionLimits
        The limits the parameterisation must respect.
    dynamics : object, optional
        With ``inverse_dynamics(q, qd, qdd) -> tau`` ((n, 5) arrays); needed for torque limits.
    density : int
        Least samples per interval, ends included (>= 2; default 3: the ends and the midpoint).
    path_samples : int
        Least sub-intervals along the whole path (default 1500; see :func:`path_sample_counts`).
    resample : int
        Sub-intervals of a flagged interval per first-pass sub-interval (default 10; 1 turns the
        second pass off).
    tol : float
        Allowed relative excess (default 0.01).

    Returns
    -------
    Verification
        Its ``samples`` counts both passes' samples kept.
    """
    s_grid = np.asarray(s_grid, dtype=float)
    x_grid = np.maximum(np.asarray(x_grid, dtype=float), 0.0)
    sd_grid = np.sqrt(x_grid)
    t_grid = np.concatenate([[0.0], np.cumsum(interval_times(np.diff(s_grid), sd_grid[:-1],
                                                             sd_grid[1:]))])
    grid = (s_grid, x_grid, np.diff(x_grid) / (2.0 * np.diff(s_grid)), sd_grid, t_grid)
    counts = path_sample_counts(s_grid, density, path_samples)
    s, interval, right_end = sample_grid(s_grid, counts)
    t, names, ratios = _sampled_ratios(joint_path, grid, s, interval, right_end, limits, dynamics)
    again = suspect_intervals(ratios, interval, tol) if int(resample) > 1 else np.zeros(0, int)
    if again.size:
        keep = ~np.isin(interval, again)
        s2, interval2, right_end2 = sample_grid(s_grid, int(resample) * (counts[again] - 1) + 1,
                                                again)
        t2, _, ratios2 = _sampled_ratios(joint_path, grid, s2, interval2, right_end2, limits,
                                         dynamics)
        s, interval = np.concatenate([s[keep], s2]), np.concatenate([interval[keep], interval2])
        t, ratios = np.concatenate([t[keep], t2]), np.concatenate([ratios[keep], ratios2])
    return summarize_ratios(names, ratios, t=t, interval=interval, s=s, tol=tol)


def _sampled_ratios(joint_path, grid, s, interval, right_end, limits, dynamics):
    r"""Times (n,), limit names and ratios (n, k) of a TOPP profile at samples of its intervals:
    :math:`x = x_i + 2u_i(s - s_i)`, :math:`\dot s = \sqrt x`, :math:`\ddot s = u_i` (module
    docstring)."""
    s_grid, x_grid, u_grid, sd_grid, t_grid = grid
    x = np.maximum(x_grid[interval] + 2.0 * u_grid[interval] * (s - s_grid[interval]), 0.0)
    x[right_end] = x_grid[interval[right_end] + 1]
    u = u_grid[interval]
    sd = np.sqrt(x)
    with np.errstate(invalid="ignore"):
        t = t_grid[interval] + np.nan_to_num(interval_times(s - s_grid[interval],
                                                            sd_grid[interval], sd), posinf=0.0)
    q, dq, ddq, tip1, tip2 = _path_at_samples(joint_path, s, interval, right_end)
    qd, qdd = path_chain_rule(dq, ddq, sd, u)
    state = MotionState(q, qd, qdd, tip_velocity=tip1 * sd[:, None],
                        tip_acceleration=tip1 * u[:, None] + tip2 * x[:, None], dynamics=dynamics)
    return (t, *limit_ratios(limits, state))


def _path_at_samples(joint_path, s, interval, right_end) -> tuple[np.ndarray, ...]:
    """``joint_path.derivatives`` at the samples, each distinct point evaluated once.

    The right end of interval ``i`` is the first sample of interval ``i + 1`` when that one
    follows it (the path's derivatives at a gridpoint do not depend on the interval), except at
    an interior breakpoint; there and otherwise it takes the left-sided derivatives.
    """
    n = s.shape[0]
    first = np.flatnonzero(~right_end)
    rows = np.empty(n, dtype=int)
    rows[first] = np.arange(first.shape[0])
    ends = np.flatnonzero(right_end)
    nxt = np.minimum(ends + 1, n - 1)
    shared = ((ends + 1 < n) & (interval[nxt] == interval[ends] + 1)
              & ~np.isin(s[ends], joint_path.breakpoints[1:-1]))
    rows[ends[shared]] = rows[nxt[shared]]
    left = ends[~shared]
    rows[left] = first.shape[0] + np.arange(left.shape[0])
    right_part = joint_path.derivatives(s[first], side="right")
    left_part = joint_path.derivatives(s[left], side="left")
    return tuple(np.concatenate([r, lft])[rows] for r, lft in zip(right_part, left_part,
                                                                  strict=True))
