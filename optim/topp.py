r"""Time-optimal path parameterisation (TOPP) of a joint path, through toppra's TOPP-RA.

Given a :class:`~hybrid5.optim.paths.JointPath` :math:`q(s)`, find the fastest
:math:`s(t)` from rest to rest (or between given boundary path speeds) that respects the limits.
With :math:`x = \dot s^2` and :math:`u = \ddot s`, every limit is linear in :math:`(u, x)`
(Pham & Pham 2018, "A new approach to time-optimal path parameterization based on reachability
analysis", IEEE T-RO 34(3), doi:10.1109/TRO.2018.2819195):

- joint torque (seed paper's dynamics, eq. 24 family, through ``dynamics.path_coefficients``):
  :math:`|A(s)u + B(s)x + C(s)| \le \tau_{max}`,
- joint acceleration :math:`|q'u + q''x| \le \ddot q_{max}`,
- tool-tip acceleration :math:`|p'u + p''x| \le a_{max}`: the vector lies in the plane of
  :math:`p', p''`, where the disc is replaced by the inscribed regular polygon of
  ``TOOL_ACC_SIDES`` sides (conservative by at most :math:`1 - \cos(\pi/M)` = 0.48 %),
- joint speed :math:`x \le (\dot q_{max}/|q'|)^2` and tool-tip speed
  :math:`x \le (v_{max}/|p'|)^2` as bounds on :math:`x`.

All coefficients are computed for the whole grid at once (numpy arrays, one CasADi call for the
joint path) and handed to toppra through a :class:`toppra.constraint.LinearConstraint` subclass.
The discretisation is toppra's first-order interpolation: on interval ``i`` the rows are imposed at
:math:`s_i` with the right-sided path derivatives and at :math:`s_{i+1}` with the left-sided ones
and :math:`x_{i+1} = x_i + 2\Delta_i u_i`, so every breakpoint is seen from both sides.

Robustness (see ``docs/topp.md``): the grid always contains every breakpoint and keeps no
gridpoint closer than a quarter spacing to one; the rows are scaled to unit limits; a failed
seidel solve is retried on the SOCP of :mod:`hybrid5.optim.convex`; a true infeasibility raises
:class:`~hybrid5.optim.status.InfeasibleError` naming the path position and the constraint.
Every solution is verified between gridpoints (:mod:`hybrid5.optim.verify`) and the grid is
refined where a limit is exceeded by more than 1 %, until the check passes.
"""

from __future__ import annotations

import csv
import logging
import math
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from hybrid5.kinematics.design import JOINT_NAMES, Design
from hybrid5.kinematics.errors import InvalidInputError

from .paths import JointPath
from .status import (
    InaccurateSolutionWarning,
    InfeasibleError,
    SolverError,
    SolveResult,
    SolveStats,
    Status,
    from_toppra,
)
from .verify import VERIFY_DENSITY, VERIFY_TOL, Verification, verify_parameterization

__all__ = [
    "Limits",
    "PathConstraints",
    "ToppResult",
    "TrajectorySamples",
    "clean_grid",
    "make_grid",
    "path_constraints",
    "plot_phase_plane",
    "plot_tool_speed",
    "plot_torques",
    "topp",
]

#: Sides of the polygon inscribed in the tool-acceleration disc.
TOOL_ACC_SIDES = 32
#: Gridpoints closer than this fraction of the uniform spacing to a breakpoint are dropped.
MIN_GAP_FRACTION = 0.25
#: Default number of uniform gridpoints (before breakpoints and refinement).
DEFAULT_GRIDPOINTS = 500
#: Maximum rounds of refine-and-resolve after a failed verification.
MAX_REFINEMENTS = 8
#: Discretisation schemes of the constraints.
SCHEMES = ("interpolation", "collocation")
#: Bound on x at a stop (sharp corner), m²/s²: a zero-width controllable set there makes the
#: seidel forward pass fail on rounding, so the path is crossed at sd <= 1e-6 m/s instead.
X_STOP = 1e-12
#: Squared path speeds below this (m²/s²) count as rest when timing an interval.
X_REST = 1e-14


@dataclass(frozen=True)
class Limits:
    """The limits of a TOPP problem (joint side, SI units); ``None`` leaves a quantity free.

    Attributes
    ----------
    joint_speed : (5,) array or None
        :math:`|\\dot q_j|` limits (rad/s).
    joint_torque : (5,) array or None
        :math:`|\\tau_j|` limits (N·m); needs a dynamics model.
    joint_acceleration : (5,) array or None
        :math:`|\\ddot q_j|` limits (rad/s²).
    tool_speed : float or None
        Tool-tip speed limit (m/s).
    tool_acceleration : float or None
        Tool-tip acceleration limit (m/s²).
    """

    joint_speed: np.ndarray | None = None
    joint_torque: np.ndarray | None = None
    joint_acceleration: np.ndarray | None = None
    tool_speed: float | None = None
    tool_acceleration: float | None = None

    def __post_init__(self):
        for key in ("joint_speed", "joint_torque", "joint_acceleration"):
            value = getattr(self, key)
            if value is None:
                continue
            arr = np.asarray(value, dtype=float)
            if arr.shape != (5,):
                raise InvalidInputError(f"limits.{key}: expected 5 values (one per joint "
                                        f"{list(JOINT_NAMES)}), got shape {arr.shape}")
            for j, v in enumerate(arr):
                if not (math.isfinite(v) and v > 0.0):
                    raise InvalidInputError(f"limits.{key}[{JOINT_NAMES[j]}] = {float(v)}: must be "
                                            "finite and > 0")
            arr.setflags(write=False)
            object.__setattr__(self, key, arr)
        for key in ("tool_speed", "tool_acceleration"):
            value = getattr(self, key)
            if value is None:
                continue
            v = float(value)
            if not (math.isfinite(v) and v > 0.0):
                raise InvalidInputError(f"limits.{key} = {value!r}: must be finite and > 0")
            object.__setattr__(self, key, v)

    @classmethod
    def from_design(cls, design: Design, *, torque: bool = True, speed: bool = True,
                    joint_acceleration=None, tool_speed: float | None = None,
                    tool_acceleration: float | None = None) -> Limits:
        """Joint-side limits of a design: ``drives.peak_torque`` (N·m), ``drives.max_speed``
        (rad/s), plus optional acceleration and tool limits."""
        return cls(joint_speed=design.drives.max_speed if speed else None,
                   joint_torque=design.drives.peak_torque if torque else None,
                   joint_acceleration=joint_acceleration, tool_speed=tool_speed,
                   tool_acceleration=tool_acceleration)

    def as_dict(self) -> dict:
        return {k: (None if v is None else np.asarray(v).tolist())
                for k, v in self.__dict__.items()}


# --- grid and coefficients -------------------------------------------------------------------


def make_grid(joint_path: JointPath, n_gridpoints: int = DEFAULT_GRIDPOINTS) -> np.ndarray:
    """Uniform gridpoints plus every breakpoint; uniform points closer than
    ``MIN_GAP_FRACTION`` of the spacing to a breakpoint are dropped (tiny intervals make the
    seidel LPs ill-conditioned).

    Returns
    -------
    (M,) array
        Strictly increasing, from 0 to the path length (m).
    """
    n = int(n_gridpoints)
    if n < 2:
        raise InvalidInputError(f"n_gridpoints = {n_gridpoints!r}: must be >= 2")
    length = joint_path.length
    uniform = np.linspace(0.0, length, n)
    breaks = np.asarray(joint_path.breakpoints)
    gap = np.min(np.abs(uniform[:, None] - breaks[None, :]), axis=1)
    keep = gap > MIN_GAP_FRACTION * length / (n - 1)
    return np.union1d(uniform[keep], breaks)


def clean_grid(joint_path: JointPath, gridpoints) -> tuple[np.ndarray, int]:
    """A user grid without the gridpoints that would make tiny intervals.

    Gridpoints (other than breakpoints) closer than ``MIN_GAP_FRACTION`` of the median spacing
    to a breakpoint or to the previous gridpoint are dropped: on an interval of length
    :math:`\\Delta` the forward pass's rounding guards (toppra shrinks each :math:`x_{i+1}` by
    :math:`\\max(10^{-8}, 10^{-4}x)`) become an error of that size over :math:`2\\Delta` in
    :math:`\\ddot s`, so intervals much shorter than their neighbours break the solve or the
    limits.

    Returns
    -------
    grid : (M,) array
    dropped : int
        How many gridpoints were removed.
    """
    s = _check_grid(joint_path, gridpoints)
    breaks = np.asarray(joint_path.breakpoints)
    h = MIN_GAP_FRACTION * float(np.median(np.diff(s)))
    is_break = np.isin(s, breaks)
    gap = np.min(np.abs(s[:, None] - breaks[None, :]), axis=1)
    keep = is_break | (gap > h)
    kept = s[keep]
    keep2 = np.isin(kept, breaks) | np.concatenate([[True], np.diff(kept) > h])
    out = kept[keep2]
    return out, int(s.shape[0] - out.shape[0])


def _check_grid(joint_path: JointPath, grid) -> np.ndarray:
    s = np.asarray(grid, dtype=float)
    if s.ndim != 1 or s.shape[0] < 2 or not np.isfinite(s).all():
        raise InvalidInputError(f"gridpoints: expected a finite 1-D array of >= 2 values, got "
                                f"shape {s.shape}")
    if abs(s[0]) > 0.0 or abs(s[-1] - joint_path.length) > 1e-12 * max(1.0, joint_path.length):
        raise InvalidInputError(f"gridpoints: must run from 0 to the path length "
                                f"{joint_path.length:.9g} m, got {s[0]:.9g} .. {s[-1]:.9g}")
    d = np.diff(s)
    if (d <= 0.0).any():
        k = int(np.argmax(d <= 0.0))
        raise InvalidInputError(f"gridpoints: not strictly increasing at index {k + 1} "
                                f"({s[k]:.9g} then {s[k + 1]:.9g})")
    missing = [b for b in joint_path.breakpoints if np.min(np.abs(s - b)) > 1e-12]
    if missing:
        raise InvalidInputError(f"gridpoints: must contain every breakpoint; missing "
                                f"{missing[:3]} m")
    s = s.copy()
    breaks = np.asarray(joint_path.breakpoints)
    s[np.argmin(np.abs(s[:, None] - breaks[None, :]), axis=0)] = breaks  # exact breakpoints
    return s


@dataclass(frozen=True)
class PathConstraints:
    """TOPP coefficients on a grid, rows scaled to unit limits.

    Rows: :math:`a_i u + b_i x + c_i \\le 0` for every gridpoint ``i`` (interpolation scheme:
    the first half of the rows at :math:`s_i`, the second at :math:`s_{i+1}`); speed bounds
    :math:`0 \\le x_i \\le x^{max}_i`.

    Attributes
    ----------
    s : (N+1,) array
        Gridpoints (m).
    a, b, c : (N+1, m) arrays
    labels : tuple of str
        (m,) name of each row (e.g. ``"joint torque theta2 (+)"``).
    xmax : (N+1,) array
        Bound on :math:`x = \\dot s^2` (m²/s²); ``inf`` when nothing bounds it.
    xmax_label : tuple of str
        (N+1,) limit giving ``xmax`` there.
    """

    s: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    labels: tuple[str, ...]
    xmax: np.ndarray
    xmax_label: tuple[str, ...]

    @property
    def n_stages(self) -> int:
        return self.s.shape[0] - 1

    def row_values(self, u: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Scaled row values ``a u + b x + c + 1`` (1 is on the limit) at gridpoints, (N+1, m)."""
        return self.a * u[:, None] + self.b * x[:, None] + self.c + 1.0


def _torque_coefficients(dynamics, q, dq, ddq):
    """``(A, B, C)`` (n, 5) of :math:`\\tau = A u + B x + C` from ``dynamics.path_coefficients``.

    Accepts a ``(A, B, C)`` tuple or an object with ``A, B, C`` (and ``D``, the viscous term
    :math:`D\\dot s`, which is not linear in :math:`(u, x)`: it must be zero).
    """
    coeffs = dynamics.path_coefficients(q, dq, ddq)
    if hasattr(coeffs, "A"):
        viscous = getattr(coeffs, "D", None)
        if viscous is not None and np.any(np.asarray(viscous) != 0.0):
            raise InvalidInputError(
                "dynamics: viscous friction (D s_dot term) is not supported by the TOPP "
                "constraints, which are linear in (s_ddot, s_dot^2); set viscous_friction = 0")
        coeffs = (coeffs.A, coeffs.B, coeffs.C)
    return tuple(np.asarray(v, dtype=float) for v in coeffs)


def _local_rows(q, dq, ddq, tip1, tip2, limits: Limits, dynamics):
    """Rows ``a u + b x + c <= 0`` (scaled) at points, each (n, m0), with their labels."""
    a, b, c, labels = [], [], [], []
    n = q.shape[0]

    def add(name, aa, bb, cc, limit):
        for sign, tag in ((1.0, "+"), (-1.0, "-")):
            a.append(sign * aa / limit)
            b.append(sign * bb / limit)
            c.append(sign * cc / limit - 1.0)
            labels.append(f"{name} ({tag})")

    if limits.joint_torque is not None:
        if dynamics is None:
            raise InvalidInputError("limits.joint_torque is set but no dynamics model was given "
                                    "(pass dynamics=Dynamics(robot))")
        A, B, C = _torque_coefficients(dynamics, q, dq, ddq)
        for j, name in enumerate(JOINT_NAMES):
            add(f"joint torque {name}", A[:, j], B[:, j], C[:, j], limits.joint_torque[j])
    if limits.joint_acceleration is not None:
        for j, name in enumerate(JOINT_NAMES):
            add(f"joint acceleration {name}", dq[:, j], ddq[:, j], np.zeros(n),
                limits.joint_acceleration[j])
    if limits.tool_acceleration is not None:
        # acceleration = p' u + p'' x = (al1 u + be1 x) e1 + be2 x e2 in the plane of p', p''
        al1 = np.linalg.norm(tip1, axis=1)
        e1 = np.where(al1[:, None] > 0.0, tip1 / np.where(al1 > 0.0, al1, 1.0)[:, None], 0.0)
        be1 = np.einsum("ij,ij->i", tip2, e1)
        be2 = np.linalg.norm(tip2 - be1[:, None] * e1, axis=1)
        limit = limits.tool_acceleration * math.cos(math.pi / TOOL_ACC_SIDES)
        for k in range(TOOL_ACC_SIDES):
            phi = 2.0 * math.pi * k / TOOL_ACC_SIDES
            a.append(math.cos(phi) * al1 / limit)
            b.append((math.cos(phi) * be1 + math.sin(phi) * be2) / limit)
            c.append(np.full(n, -1.0))
            labels.append(f"tool acceleration ({k * 360 // TOOL_ACC_SIDES} deg)")
    if not a:
        return np.zeros((n, 0)), np.zeros((n, 0)), np.zeros((n, 0)), []
    return np.column_stack(a), np.column_stack(b), np.column_stack(c), labels


def _speed_bound(dq, tip1, limits: Limits):
    """``x`` bound and its source per point from the joint and tool speed limits."""
    n = dq.shape[0]
    bounds, names = [np.full(n, np.inf)], ["none"]
    with np.errstate(divide="ignore"):
        if limits.joint_speed is not None:
            for j, name in enumerate(JOINT_NAMES):
                bounds.append((limits.joint_speed[j] / np.abs(dq[:, j])) ** 2)
                names.append(f"joint speed {name}")
        if limits.tool_speed is not None:
            bounds.append((limits.tool_speed / np.linalg.norm(tip1, axis=1)) ** 2)
            names.append("tool speed")
    stack = np.column_stack(bounds)
    k = np.argmin(stack, axis=1)
    return stack[np.arange(n), k], [names[i] for i in k]


def path_constraints(joint_path: JointPath, gridpoints, limits: Limits, dynamics=None, *,
                     scheme: str = "interpolation") -> PathConstraints:
    """All TOPP coefficients of a joint path on a grid, vectorised (see :class:`PathConstraints`).

    Parameters
    ----------
    joint_path : JointPath
    gridpoints : (N+1,) array
        Strictly increasing, 0 to the path length, containing every breakpoint.
    limits : Limits
    dynamics : object, optional
        ``path_coefficients(q, dq, ddq) -> (A, B, C)`` each (n, 5) with
        :math:`\\tau = A\\ddot s + B\\dot s^2 + C` (joint side); required for torque limits.
    scheme : {"interpolation", "collocation"}
        ``"interpolation"`` (default) imposes the rows of interval ``i`` at both its ends;
        ``"collocation"`` only at :math:`s_i` (both one-sided values), which is cheaper but lets
        the limits be exceeded inside the intervals (see :mod:`hybrid5.optim.verify`).
    """
    if scheme not in SCHEMES:
        raise InvalidInputError(f"scheme = {scheme!r}: expected one of {list(SCHEMES)}")
    s = _check_grid(joint_path, gridpoints)

    def at(points, side):
        q, dq, ddq = joint_path.evaluate(points, side=side)
        tip1 = joint_path.tool_path.tip(points, 1, side=side)
        tip2 = joint_path.tool_path.tip(points, 2, side=side)
        return (_local_rows(q, dq, ddq, tip1, tip2, limits, dynamics),
                _speed_bound(dq, tip1, limits))

    (ar, br, cr, labels), (xr, lr) = at(s, "right")
    # the left-sided values differ from the right-sided ones only at interior breakpoints
    inner = np.flatnonzero(np.isin(s, joint_path.breakpoints[1:-1]))
    al, bl, cl, xl, ll = ar.copy(), br.copy(), cr.copy(), xr.copy(), list(lr)
    if inner.size:
        (al[inner], bl[inner], cl[inner], _), (xl[inner], ll_inner) = at(s[inner], "left")
        for k, name in zip(inner, ll_inner, strict=True):
            ll[k] = name
    delta = np.diff(s)
    if scheme == "interpolation":
        # second block on interval i: the rows at s_{i+1} (left side), x_{i+1} = x_i + 2 delta u
        a2 = np.vstack([al[1:] + 2.0 * delta[:, None] * bl[1:], ar[-1:]])
        b2 = np.vstack([bl[1:], br[-1:]])
        c2 = np.vstack([cl[1:], cr[-1:]])
        where = ("s_i", "s_i+1")
    else:  # collocation: both one-sided row sets at s_i only
        a2, b2, c2 = al, bl, cl
        where = ("s_i (right)", "s_i (left)")
    xmax = np.minimum(xr, xl)
    xlabel = [lr_ if xr_ <= xl_ else ll_ for xr_, xl_, lr_, ll_ in zip(xr, xl, lr, ll,
                                                                       strict=True)]
    for stop in joint_path.stops:
        k = int(np.argmin(np.abs(s - stop)))
        xmax[k] = X_STOP
        xlabel[k] = "stop (sharp corner)"
    return PathConstraints(s, np.hstack([ar, a2]), np.hstack([br, b2]), np.hstack([cr, c2]),
                           tuple(f"{n} at {where[0]}" for n in labels) +
                           tuple(f"{n} at {where[1]}" for n in labels),
                           xmax, tuple(xlabel))


# --- solvers -----------------------------------------------------------------------------------


@dataclass
class _Profile:
    """Squared path speeds on the grid from one solver."""

    x: np.ndarray
    status: Status
    message: str
    solver: str
    iterations: int
    controllable: np.ndarray | None = None


def _solve_toppra(cons: PathConstraints, sd_start: float, sd_end: float) -> _Profile:
    """TOPP-RA with the seidel LP wrapper on precomputed coefficients."""
    import toppra.algorithm as algo  # lazy: toppra imports matplotlib.pyplot at module load
    from toppra.constraint import LinearConstraint
    from toppra.interpolator import AbstractGeometricPath

    class GridPath(AbstractGeometricPath):
        """The path interval only: the coefficients are already on the grid."""

        dof = 5
        path_interval = np.array([cons.s[0], cons.s[-1]])

        def __call__(self, path_positions, order=0):  # pragma: no cover - never called
            raise NotImplementedError("coefficients are precomputed")

    class GridConstraint(LinearConstraint):
        """Rows ``a u + b x + c <= 0`` and ``0 <= x <= xmax`` for the whole grid."""

        def __init__(self):
            super().__init__()
            self.identical = True
            self.dof = 5
            self._format_string = f"    hybrid5 grid rows: {cons.a.shape[1]}\n"

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            if not np.array_equal(gridpoints, cons.s):
                raise SolverError("toppra asked for coefficients on another grid")
            m = cons.a.shape[1]
            xbound = np.column_stack([np.zeros_like(cons.xmax),
                                      np.minimum(cons.xmax, 1e12)])
            if m == 0:
                return None, None, None, None, None, None, xbound
            return cons.a, cons.b, cons.c, np.eye(m), np.zeros(m), None, xbound

    instance = algo.TOPPRA([GridConstraint()], GridPath(), gridpoints=cons.s,
                           solver_wrapper="seidel")
    toppra_log = logging.getLogger("toppra")
    level = toppra_log.level
    toppra_log.setLevel(logging.ERROR)  # its failures are reported through our status and notes
    try:
        with np.errstate(invalid="ignore"):  # a failed forward pass leaves NaN speeds
            _, sd, _, K = instance.compute_parameterization(sd_start, sd_end, return_data=True)
    finally:
        toppra_log.setLevel(level)
    code = instance.problem_data.return_code
    status = from_toppra(code)
    if status is Status.OPTIMAL and sd is not None and np.isfinite(sd).all():
        return _Profile(np.asarray(sd) ** 2, status, "TOPP-RA (seidel): ok", "toppra-seidel",
                        2 * cons.n_stages, K)
    if status is Status.OPTIMAL:
        status = Status.NUMERICAL_ERROR
    return _Profile(np.full(cons.s.shape, np.nan), status, f"TOPP-RA (seidel): {code.value}",
                    "toppra-seidel", 2 * cons.n_stages, K)


def _static_infeasibility(cons: PathConstraints) -> tuple[int, str] | None:
    """First gridpoint whose feasible set in ``(u, x >= 0)`` is empty, and the binding rows.

    Solves the 2-variable LP ``max x`` at each gridpoint only where the check at rest
    (``x = 0``) fails, so the usual case costs one vectorised pass.
    """
    from scipy.optimize import linprog

    a, c = cons.a, cons.c
    tiny = 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = -c / a
    upper = np.where(a > tiny, ratio, np.inf).min(axis=1)
    lower = np.where(a < -tiny, ratio, -np.inf).max(axis=1)
    flat_bad = ((np.abs(a) <= tiny) & (c > 1e-9)).any(axis=1)
    suspects = np.flatnonzero(flat_bad | (lower > upper))
    for i in suspects:
        res = linprog([0.0, -1.0], A_ub=np.column_stack([a[i], cons.b[i]]), b_ub=-c[i],
                      bounds=[(None, None), (0.0, min(cons.xmax[i], 1e12))], method="highs")
        if res.status == 2:  # infeasible
            at_rest = a[i] * 0.0 + c[i]
            flat = np.flatnonzero((np.abs(a[i]) <= tiny) & (at_rest > 1e-9))
            if flat.size:
                names = [cons.labels[k] for k in flat[:2]]
            else:
                names = [cons.labels[int(np.argmax(np.where(a[i] < -tiny, ratio[i], -np.inf)))],
                         cons.labels[int(np.argmin(np.where(a[i] > tiny, ratio[i], np.inf)))]]
            return int(i), " and ".join(dict.fromkeys(names))
    return None


def _raise_infeasible(cons: PathConstraints, profile: _Profile | None, joint_path: JointPath):
    found = _static_infeasibility(cons)
    if found is not None:
        i, which = found
        where = float(cons.s[i])
        raise InfeasibleError(
            f"no admissible motion at s = {where:.6g} m of {joint_path.length:.6g} m "
            f"(gridpoint {i}): {which} cannot be met even at rest", where=where, which=which,
            index=i)
    K = None if profile is None else profile.controllable
    failed = np.zeros(0, dtype=int) if K is None else np.flatnonzero(np.isnan(K).any(axis=1))
    i = int(failed.max()) if failed.size else 0
    where = float(cons.s[i])
    raise InfeasibleError(
        f"no admissible velocity profile: the path cannot be followed from s = {where:.6g} m "
        f"(gridpoint {i}) with the given boundary speeds", where=where,
        which="boundary path speeds / deceleration limits", index=i)


# --- result ----------------------------------------------------------------------------------


def sample_times(duration: float, rate: float) -> np.ndarray:
    """Times ``0, 1/rate, 2/rate, ...`` (s) up to ``duration``, which is always the last one."""
    r = float(rate)
    if not (math.isfinite(r) and r > 0.0):
        raise InvalidInputError(f"rate = {rate!r} Hz: must be finite and > 0")
    times = np.arange(math.floor(duration * r + 1e-9) + 1) / r
    return np.append(times, duration) if times[-1] < duration else times


@dataclass(frozen=True)
class TrajectorySamples:
    """A trajectory sampled at times ``t`` (n,): path and joint quantities, each (n,) or (n, 5).

    ``tau`` holds NaN when no dynamics model was given.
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

    def to_csv(self, path: str | Path) -> Path:
        """Write columns ``t, q1..q5, qd1..qd5, qdd1..qdd5, tau1..tau5`` (SI units)."""
        out = Path(path)
        header = ["t"] + [f"{k}{j}" for k in ("q", "qd", "qdd", "tau") for j in range(1, 6)]
        data = np.column_stack([self.t, self.q, self.qd, self.qdd, self.tau])
        tmp = out.with_name(out.name + ".tmp")
        with tmp.open("w", newline="") as fh:
            writer = csv.writer(fh)
            writer.writerow(header)
            writer.writerows(data.tolist())
        tmp.replace(out)
        return out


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
    limits : Limits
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
    limits: Limits | None = None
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
        """Samples at ``rate`` Hz from 0 to the duration (end included), or at given ``times``."""
        if times is None:
            times = sample_times(self.duration, rate)
        s, sd, sdd = self.path_state(times)
        q, dq, ddq = self.joint_path.evaluate(s)
        qd = dq * sd[:, None]
        qdd = dq * sdd[:, None] + ddq * (sd**2)[:, None]
        if self.dynamics is not None:
            tau = np.asarray(self.dynamics.inverse_dynamics(q, qd, qdd))
        else:
            tau = np.full_like(q, np.nan)
        speed = np.linalg.norm(self.joint_path.tool_path.tip(s, 1), axis=1) * sd
        return TrajectorySamples(np.atleast_1d(np.asarray(times, dtype=float)), s, sd, sdd, q,
                                 qd, qdd, tau, speed)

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
    """Retry ladder on one grid: TOPP-RA (seidel), then the SOCP (Clarabel)."""
    from .convex import solve_socp

    stats.attempts += 1
    with stats.timer("toppra"):
        profile = _solve_toppra(cons, sd_start, sd_end)
    if profile.status is Status.OPTIMAL:
        return profile
    stats.notes.append(f"{profile.message} on {cons.s.shape[0]} gridpoints; retried with the "
                       "SOCP (Clarabel)")
    stats.attempts += 1
    with stats.timer("socp"):
        socp = solve_socp(cons, sd_start, sd_end)
    if socp.status.is_success:
        return _Profile(socp.solution["x"], socp.status, socp.message, "clarabel-socp",
                        socp.stats.iterations, profile.controllable)
    if socp.status is Status.INFEASIBLE or profile.status is Status.INFEASIBLE:
        _raise_infeasible(cons, profile, joint_path)
    raise SolverError(f"TOPP failed: {profile.message}; SOCP: {socp.message}",
                      status=socp.status)


def topp(joint_path: JointPath, limits: Limits, *, dynamics=None, gridpoints=None,
         n_gridpoints: int = DEFAULT_GRIDPOINTS, sd_start: float = 0.0, sd_end: float = 0.0,
         scheme: str = "interpolation", refine: bool = True,
         max_refinements: int = MAX_REFINEMENTS,
         verify_density: int = VERIFY_DENSITY, verify_tol: float = VERIFY_TOL,
         warn: bool = True) -> ToppResult:
    r"""Time-optimal parameterisation of a joint path under the given limits.

    Parameters
    ----------
    joint_path : JointPath
    limits : Limits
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
        Samples per interval (ends included) and allowed relative excess of the check (11, 0.01).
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
    if not isinstance(limits, Limits):
        raise InvalidInputError(f"limits: expected a Limits, got {type(limits).__name__}")
    sd0 = _check_speed(sd_start, "sd_start")
    sd1 = _check_speed(sd_end, "sd_end")
    stats = SolveStats(solver="toppra-seidel")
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
        stats.notes.append(f"round {rnd + 1}: {verification.worst.name} at "
                           f"{verification.worst.ratio:.4f} x limit; split {bad.size} interval(s)")
        grid = np.union1d(cons.s, mids)
    status, message = profile.status, profile.message
    if not verification.passed:
        status = Status.OPTIMAL_INACCURATE
        message = (f"{message}; check between gridpoints failed: {verification.worst.name} "
                   f"reaches {verification.worst.ratio:.4f} x its limit at s = "
                   f"{verification.worst.s:.6g} m")
    stats.times["total"] = time.perf_counter() - t_start - sum(stats.times.values())
    result = _assemble(cons, profile.x, status, message, stats, verification, joint_path,
                       limits, dynamics)
    if status.is_inaccurate and warn:
        warnings.warn(message, InaccurateSolutionWarning, stacklevel=2)
    return result


def _assemble(cons, x, status, message, stats, verification, joint_path, limits, dynamics):
    x = np.maximum(x, 0.0)
    sd = np.sqrt(x)
    delta = np.diff(cons.s)
    u = np.diff(x) / (2.0 * delta)
    speed_sum = sd[:-1] + sd[1:]
    with np.errstate(divide="ignore"):
        dt = np.where(speed_sum > math.sqrt(X_REST), 2.0 * delta / speed_sum, np.inf)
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
    binding = tuple(cons.xmax_label[i] if use_speed[i] else cons.labels[k[i]].rsplit(" at ", 1)[0]
                    for i in range(delta.shape[0]))
    ratio = np.where(use_speed, speed_ratio, row_best)
    return ToppResult(status=status, message=message, stats=stats,
                      solution={"x": x, "u": u}, duration=float(t[-1]), s=cons.s, sd=sd,
                      sdd=u, t=t, binding=binding, binding_ratio=ratio,
                      verification=verification, joint_path=joint_path, limits=limits,
                      dynamics=dynamics)


# --- plots (matplotlib axes in and out; no pyplot state) --------------------------------------


def _axes(ax):
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure(figsize=(7, 4), layout="constrained").add_subplot()


def plot_phase_plane(result: ToppResult, ax=None):
    """Path speed against path position with the speed-limit curve :math:`\\sqrt{x^{max}}`."""
    ax = _axes(ax)
    cons = path_constraints(result.joint_path, result.s, result.limits, result.dynamics)
    ax.plot(result.s, np.sqrt(np.minimum(cons.xmax, 1e6)), "--", color="tab:red",
            label="speed limit curve")
    ax.plot(result.s, result.sd, color="tab:blue", label="time-optimal profile")
    for b in result.joint_path.breakpoints[1:-1]:
        ax.axvline(b, color="0.8", lw=0.8)
    unit = result.joint_path.s_unit
    ax.set_xlabel(f"path position s ({unit})")
    ax.set_ylabel(f"path speed ds/dt ({unit}/s)")
    ax.legend()
    return ax


def plot_torques(result: ToppResult, ax=None, *, rate: float = 1000.0):
    """Joint torques over time as fractions of their limits (the limits are the lines at +-1)."""
    ax = _axes(ax)
    smp = result.sample(rate)
    limits = result.limits.joint_torque
    scale = np.ones(5) if limits is None else np.asarray(limits)
    for j, name in enumerate(JOINT_NAMES):
        label = name if limits is None else f"{name} (limit {scale[j]:.4g} N·m)"
        ax.plot(smp.t, smp.tau[:, j] / scale[j], label=label)
    if limits is not None:
        for sign in (1.0, -1.0):
            ax.axhline(sign, color="k", ls="--", lw=0.8)
        ax.set_ylim(-1.2, 1.35)
        ax.set_ylabel("joint torque / its limit (-)")
    else:
        ax.set_ylabel("joint torque (N·m)")
    ax.set_xlabel("time t (s)")
    ax.legend(ncol=2, fontsize="x-small", loc="upper center")
    return ax


def plot_tool_speed(result: ToppResult, ax=None, *, rate: float = 1000.0):
    """Tool-tip speed over time (and its limit when set)."""
    ax = _axes(ax)
    smp = result.sample(rate)
    ax.plot(smp.t, smp.tool_speed, label="tool-tip speed")
    if result.limits.tool_speed is not None:
        ax.axhline(result.limits.tool_speed, color="tab:red", ls="--", label="limit")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("tool-tip speed (m/s)")
    ax.legend()
    return ax
