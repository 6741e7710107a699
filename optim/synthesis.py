r"""Dimensional synthesis of the hybrid robot: one CasADi/IPOPT problem per call.

A *prescribed workspace* is an upright cylinder of tool-tip positions (:class:`Cylinder`: radius,
height, top z; swing :math:`\alpha = 0`). The *kinematic problem* (:class:`KinematicProblem`)
chooses some of the design variables

* ``R-r``: the delta offset :math:`R - r` (m; :math:`r` stays fixed, since the delta's
  kinematics depend on :math:`R - r`, :math:`L_1`, :math:`L_2` only),
* ``L1``, ``L2``: drive arm and forearm (m),
* ``L3``: platform centre to swing axis (m),
* ``gear``: the gear ratio of the three delta axes (only the cycle problem depends on it),

within bounds so that every sampled point of the cylinder is reachable (every reachability margin
of :meth:`hybrid5.kinematics.Robot.reachability` >= 0: assembly :math:`1 - |K/\rho|`, drive range,
ball-joint cone :math:`\sin(\text{cone}) - |h_i\cdot p|/L_2`) with inverse condition number
:math:`\kappa^{-1} = \sigma_\min(J_p)/\sigma_\max(J_p) \ge k_\min`, and

* ``objective="length"``: minimises :math:`L_1 + L_2` (compactness), or
* ``objective="conditioning"``: maximises the smallest inverse condition number over the
  samples for a given :math:`L_1 + L_2`.

The constraints are the project's own closed-form kernels (:mod:`hybrid5.kinematics.delta`,
:mod:`hybrid5.kinematics.wrist` and ``Robot``'s margin and IK formulas) evaluated with CasADi
symbols for the geometry, so the NLP and the numpy checks are the same formulas.

Smooth conditioning constraint
------------------------------
The closed-form singular values (:func:`~hybrid5.kinematics.delta.singular_values`) go through an
``arccos`` whose derivative is infinite at a repeated singular value, which is every point of the
robot's axis :math:`x = y = 0`. The NLP therefore uses the equivalent semidefinite form: with
:math:`G = \hat J^T\hat J`, :math:`\hat J = J_p/L_1` (dimensionless), and one auxiliary
:math:`u > 0` per sample,

.. math::
    \kappa^{-1}(J_p) \ge k \iff \exists u > 0:\ uI - G \succeq 0,\ G - k^2 u I \succeq 0,

(the first bounds :math:`\sigma_\max^2 \le u`, the second :math:`\sigma_\min^2 \ge k^2 u`). A
symmetric 3x3 matrix :math:`M` is positive semidefinite exactly when the coefficients of its
characteristic polynomial :math:`\det(tI + M) = t^3 + c_1 t^2 + c_2 t + c_3` are all >= 0
(:math:`c_1 = \operatorname{tr}M`, :math:`c_2` the sum of the principal 2x2 minors,
:math:`c_3 = \det M`): they are the elementary symmetric polynomials of the eigenvalues, and a
cubic with non-negative coefficients has no positive root. The constraints are
:math:`c_1/u \ge 0`, :math:`c_2/u^2 \ge 0`, :math:`c_3/u^3 \ge 0` for both matrices:
polynomials in the entries of :math:`J_p`, smooth everywhere, exact (no margin), and
scale-free. The solution is always rechecked with the numpy
:meth:`~hybrid5.kinematics.Robot.inverse_condition` on a denser sampling (:func:`recheck`).

Every solve returns a :class:`SynthesisResult`; an infeasible problem raises
:class:`~hybrid5.optim.status.InfeasibleError`, a solver failure
:class:`~hybrid5.optim.status.SolverError`, an inaccurate solution warns. The result carries
a complete :class:`~hybrid5.kinematics.Design` (every key of the base design, the chosen
lengths replaced) that every other part of the toolkit reads.
"""

from __future__ import annotations

import math
import time
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from hybrid5.kinematics import delta, wrist
from hybrid5.kinematics.design import Design
from hybrid5.kinematics.errors import DesignError, InvalidInputError
from hybrid5.kinematics.robot import Robot, reachability_margins

from .status import (
    InfeasibleError,
    SolverError,
    SolveResult,
    SolveStats,
    Status,
    check_status,
    from_ipopt,
)

__all__ = [
    "DEFAULT_BOUNDS",
    "OBJECTIVES",
    "VARIABLES",
    "Cylinder",
    "DesignEvaluation",
    "KinematicProblem",
    "Recheck",
    "SynthesisResult",
    "evaluate",
    "parse_vary",
    "recheck",
    "solve_kinematic",
]

#: Names of the design variables, in the order of every value vector.
VARIABLES = ("R-r", "L1", "L2", "L3", "gear")
#: Default bounds of each variable (m, or - for the gear ratio).
DEFAULT_BOUNDS = {
    "R-r": (0.01, 0.30),
    "L1": (0.10, 0.80),
    "L2": (0.20, 1.50),
    "L3": (0.02, 0.40),
    "gear": (5.0, 80.0),
}
#: Objectives of the kinematic problem.
OBJECTIVES = ("length", "conditioning")
#: Sampling of the prescribed cylinder used in the NLP (level 1); the recheck uses ``RECHECK_LEVEL``.
RECHECK_LEVEL = 4
#: A sample counts as violated in the numpy checks when a margin is below this (the NLP's
#: constraint tolerance is 1e-8; this keeps rounding from being reported as a violation).
FEASIBILITY_TOL = 1e-7
#: Keep the virtual elbows' triangle counter-clockwise (``Design`` requires
#: R - r + L1 cos(theta) > 0 over the drive range): this much (m) is imposed in the NLP.
OFFSET_CLEARANCE = 1e-3
#: IPOPT options shared by every solve.
IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                 "ipopt.tol": 1e-9, "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 300,
                 "ipopt.bound_relax_factor": 0.0, "ipopt.mu_strategy": "adaptive"}
#: Every sampled constraint is imposed with this much to spare, so that IPOPT's residual
#: infeasibility (<= ``constr_viol_tol``) never shows as a violation in the numpy check.
MARGIN_SAFETY = 1e-9


# --- the prescribed workspace -------------------------------------------------------------------


@dataclass(frozen=True)
class Cylinder:
    r"""An upright cylinder of tool-tip positions, axis on the robot's axis ``x = y = 0``.

    Parameters
    ----------
    radius, height : float
        m, both > 0.
    z_top : float
        z of the top face (m), < 0 (the robot works below its base); the bottom face is at
        ``z_top - height``.

    Raises
    ------
    InvalidInputError
        A non-finite value, ``radius <= 0``, ``height <= 0`` or ``z_top >= 0``.
    """

    radius: float
    height: float
    z_top: float

    def __post_init__(self):
        for key in ("radius", "height", "z_top"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int | float | np.floating):
                raise InvalidInputError(f"workspace {key} = {value!r}: expected a number (m)")
            if not math.isfinite(value):
                raise InvalidInputError(f"workspace {key} = {value!r}: must be finite")
            object.__setattr__(self, key, float(value))
        if self.radius <= 0.0:
            raise InvalidInputError(f"workspace radius = {self.radius!r} m: must be > 0")
        if self.height <= 0.0:
            raise InvalidInputError(f"workspace height = {self.height!r} m: must be > 0")
        if self.z_top >= 0.0:
            raise InvalidInputError(f"workspace z_top = {self.z_top!r} m: must be < 0 (the robot "
                                    "works below its base, z = 0)")

    @property
    def z_bottom(self) -> float:
        return self.z_top - self.height

    def samples(self, level: int = 1) -> np.ndarray:
        r"""Tool poses sampling the cylinder, boundary and interior, shape (N, 5).

        ``6·4·level`` azimuths (so every multiple of 60°, the directions toward and between the
        arms, is included), ``2·level`` rings at radii :math:`j\,\text{radius}/(2\,\text{level})`,
        :math:`j = 1 \dots 2\,\text{level}`, plus the axis, at ``4·level + 1`` heights from the
        bottom to the top face; :math:`\alpha = \beta = 0`. Level ``n`` has every spacing
        ``n`` times finer than level 1 (and contains level 1's points), so level 4 is a 4x
        denser sampling in each direction (N = 245 at level 1, 13 073 at level 4).
        """
        if isinstance(level, bool) or not isinstance(level, int) or level < 1:
            raise InvalidInputError(f"sampling level = {level!r}: expected an integer >= 1")
        n_az, n_ring, n_z = 24 * level, 2 * level, 4 * level + 1
        az = np.arange(n_az) * (2.0 * math.pi / n_az)
        radii = self.radius * np.arange(1, n_ring + 1) / n_ring
        zs = np.linspace(self.z_bottom, self.z_top, n_z)
        rr, aa = np.meshgrid(radii, az, indexing="ij")
        xy = np.concatenate([np.zeros((1, 2)),
                             np.column_stack([(rr * np.cos(aa)).ravel(), (rr * np.sin(aa)).ravel()])])
        n_xy = xy.shape[0]
        poses = np.zeros((n_xy * n_z, 5))
        poses[:, 0] = np.tile(xy[:, 0], n_z)
        poses[:, 1] = np.tile(xy[:, 1], n_z)
        poses[:, 2] = np.repeat(zs, n_xy)
        return poses

    def as_dict(self) -> dict[str, float]:
        return {"radius": self.radius, "height": self.height, "z_top": self.z_top}


# --- design variables -----------------------------------------------------------------------------


def parse_vary(vary: str | Iterable[str]) -> tuple[str, ...]:
    """The design variables to vary, from ``"L1,L2,R-r"`` or a sequence of names.

    Returns them in the canonical order of :data:`VARIABLES`.

    Raises
    ------
    InvalidInputError
        An unknown or repeated name, or an empty list.
    """
    names = [n.strip() for n in vary.split(",")] if isinstance(vary, str) else [str(n) for n in vary]
    unknown = [n for n in names if n not in VARIABLES]
    if unknown:
        raise InvalidInputError(f"vary: unknown design variable(s) {unknown}; known variables are "
                                f"{list(VARIABLES)}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise InvalidInputError(f"vary: variable(s) {repeated} given more than once")
    if not names:
        raise InvalidInputError(f"vary: no design variable given; choose among {list(VARIABLES)}")
    return tuple(n for n in VARIABLES if n in names)


def _check_bounds(vary: Sequence[str], bounds: Mapping[str, Sequence[float]] | None):
    given = dict(bounds or {})
    unknown = sorted(set(given) - set(VARIABLES))
    if unknown:
        raise InvalidInputError(f"bounds: unknown design variable(s) {unknown}; known variables "
                                f"are {list(VARIABLES)}")
    out = {}
    for name in vary:
        pair = given.get(name, DEFAULT_BOUNDS[name])
        try:
            lo, hi = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise InvalidInputError(f"bounds[{name!r}] = {pair!r}: expected (min, max)") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InvalidInputError(f"bounds[{name!r}] = ({lo!r}, {hi!r}): must be finite")
        if not lo < hi:
            raise InvalidInputError(f"bounds[{name!r}]: min = {lo!r} must be < max = {hi!r}")
        if lo <= 0.0:
            raise InvalidInputError(f"bounds[{name!r}]: min = {lo!r} must be > 0")
        out[name] = (lo, hi)
    return out


def _base_values(design: Design) -> dict[str, float]:
    g = design.geometry
    return {"R-r": g.delta_offset, "L1": g.L1, "L2": g.L2, "L3": g.L3,
            "gear": float(design.drives.gear_ratio[0])}


def design_with(design: Design, values: Mapping[str, float], *, name: str | None = None) -> Design:
    """A full copy of ``design`` with some design variables replaced, validated like a file.

    ``R-r`` moves ``R`` (``r`` fixed); ``gear`` sets the gear ratio of the three delta axes.

    Raises
    ------
    DesignError
        The new values make an invalid design (e.g. no reachable pose at all).
    """
    data = design.to_dict()
    data["name"] = name or design.name
    for key, value in values.items():
        if key == "R-r":
            data["geometry"]["R"] = data["geometry"]["r"] + float(value)
        elif key == "gear":
            data["drives"]["gear_ratio"][:3] = [float(value)] * 3
        elif key in ("L1", "L2", "L3"):
            data["geometry"][key] = float(value)
        else:
            raise InvalidInputError(f"design variable {key!r}: known variables are {list(VARIABLES)}")
    return Design.from_dict(data, source=f"{data['name']} (synthesis)")


@dataclass(frozen=True)
class KinematicProblem:
    """The kinematic synthesis problem (see the module docstring).

    Parameters
    ----------
    design : Design
        Base design: fixed values (limits, drives, every length not varied) and the default
        starting point.
    workspace : Cylinder
        The prescribed workspace (tool tip, alpha = 0).
    k_min : float
        Lowest admissible inverse condition number, in [0, 1) (``objective="length"``).
    vary : str or sequence of str
        Design variables among ``R-r, L1, L2, L3`` (``gear`` has no kinematic effect and is
        refused).
    bounds : mapping, optional
        ``name -> (min, max)``; defaults :data:`DEFAULT_BOUNDS`.
    objective : {"length", "conditioning"}
    total_length : float, optional
        ``L1 + L2`` (m) imposed with ``objective="conditioning"``.
    """

    design: Design
    workspace: Cylinder
    k_min: float = 0.3
    vary: tuple[str, ...] = ("R-r", "L1", "L2")
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    objective: str = "length"
    total_length: float | None = None

    def __post_init__(self):
        if not isinstance(self.design, Design):
            raise InvalidInputError(f"design: expected a Design, got {type(self.design).__name__}")
        if not isinstance(self.workspace, Cylinder):
            raise InvalidInputError(f"workspace: expected a Cylinder, got "
                                    f"{type(self.workspace).__name__}")
        vary = parse_vary(self.vary)
        if "gear" in vary:
            raise InvalidInputError("vary: 'gear' has no effect on the kinematic problem (it only "
                                    "enters the dynamics); use the cycle problem to size it")
        object.__setattr__(self, "vary", vary)
        object.__setattr__(self, "bounds", _check_bounds(vary, self.bounds))
        if self.objective not in OBJECTIVES:
            raise InvalidInputError(f"objective = {self.objective!r}: expected one of "
                                    f"{list(OBJECTIVES)}")
        k = float(self.k_min)
        if not (math.isfinite(k) and 0.0 <= k < 1.0):
            raise InvalidInputError(f"k_min = {self.k_min!r}: must lie in [0, 1)")
        object.__setattr__(self, "k_min", k)
        if self.objective == "conditioning":
            if self.total_length is None or not (math.isfinite(self.total_length)
                                                 and self.total_length > 0):
                raise InvalidInputError(f"total_length = {self.total_length!r} m: the "
                                        "conditioning objective needs L1 + L2 > 0")
            if "L1" not in vary and "L2" not in vary:
                raise InvalidInputError("objective 'conditioning' with L1 + L2 fixed needs L1 or "
                                        "L2 among the varied variables")
        lim = self.design.limits
        if not lim.alpha_min <= 0.0 <= lim.alpha_max:
            raise InvalidInputError(f"the prescribed workspace has alpha = 0, outside the swing "
                                    f"range [{lim.alpha_min!r}, {lim.alpha_max!r}] rad")

    @property
    def base_values(self) -> dict[str, float]:
        """Every variable's value in the base design."""
        return _base_values(self.design)

    def objective_value(self, values: Mapping[str, float]) -> float:
        """``L1 + L2`` (m) of a full value dictionary (``objective="length"``)."""
        return float(values["L1"] + values["L2"])

    def full_values(self, x: Sequence[float]) -> dict[str, float]:
        """Every variable's value, with ``x`` (in the order of :attr:`vary`) replacing the base."""
        out = self.base_values
        out.update({n: float(v) for n, v in zip(self.vary, x, strict=True)})
        return out

    def as_dict(self) -> dict[str, Any]:
        return {"problem": "kinematic", "design": self.design.name,
                "workspace": self.workspace.as_dict(), "k_min": self.k_min,
                "vary": list(self.vary), "bounds": {k: list(v) for k, v in self.bounds.items()},
                "objective": self.objective, "total_length": self.total_length}


# --- the constraints, written once on symbolic geometry ----------------------------------------


def _psd_coefficients(m, scale):
    r""":math:`(c_1/s, c_2/s^2, c_3/s^3)` of :math:`\det(tI + M)` for a symmetric 3x3 ``m``."""
    c1 = m[0, 0] + m[1, 1] + m[2, 2]
    c2 = (m[0, 0] * m[1, 1] - m[0, 1] ** 2 + m[0, 0] * m[2, 2] - m[0, 2] ** 2
          + m[1, 1] * m[2, 2] - m[1, 2] ** 2)
    c3 = ca.det(m)
    return [c1 / scale, c2 / scale**2, c3 / scale**3]


#: Number of reachability margins per sample (assembly, drive min, drive max, cone; 3 arms).
N_MARGINS = 12
#: Number of conditioning constraints per sample (two 3x3 matrices, three coefficients each).
N_CONDITION = 6


def _ik_on_geometry(tip, alpha, values: Mapping[str, Any], design: Design):
    """Platform centre and ``delta.arm_angles`` of a tool tip, geometry possibly symbolic.

    The very composition ``Robot`` uses (:func:`.wrist.platform_from_tip`, then
    :func:`.delta.arm_angles`, elbow-out), with ``values["R-r"], ["L1"], ["L2"], ["L3"]`` as
    floats or CasADi symbols; ``L4 + L5`` is the design's.
    """
    p = wrist.platform_from_tip(tip, alpha, values["L3"], design.geometry.tool_length)
    return p, delta.arm_angles(p, values["R-r"], values["L1"], values["L2"])


def _point_function(design: Design) -> ca.Function:
    """CasADi function ``(tip (3), geo (4) = (R-r, L1, L2, L3), u, k) -> g (18)`` of one sample.

    ``g[:12]`` are ``Robot``'s reachability margins (the swing margins are constant at
    alpha = 0 and left out), ``g[12:]`` the characteristic-polynomial coefficients of
    ``uI - G`` and ``G - k^2 u I`` (module docstring).
    """
    tip = ca.SX.sym("tip", 3)
    geo = ca.SX.sym("geo", 4)
    u = ca.SX.sym("u")
    k = ca.SX.sym("k")
    values = dict(zip(("R-r", "L1", "L2", "L3"), (geo[i] for i in range(4)), strict=True))
    p, solved = _ik_on_geometry((tip[0], tip[1], tip[2]), 0.0, values, design)
    thetas = tuple(s[0] for s in solved)
    margins, _ = reachability_margins(p, thetas, tuple(s[1] for s in solved), 0.0, design.limits,
                                      values["L2"])
    rows, _, _ = delta.platform_jacobian(p, thetas, values["R-r"], values["L1"])
    jac = ca.vertcat(*(ca.horzcat(*r) for r in rows)) / values["L1"]
    gram = jac.T @ jac
    eye = ca.SX.eye(3)
    cond = _psd_coefficients(u * eye - gram, u) + _psd_coefficients(gram - k**2 * u * eye, u)
    g = ca.vertcat(*margins[:N_MARGINS], *cond)
    return ca.Function("synthesis_point", [tip, geo, u, k], [g], ["tip", "geo", "u", "k"], ["g"])


# --- numpy evaluation with the verified Robot API -----------------------------------------------


@dataclass(frozen=True)
class DesignEvaluation:
    """A design judged on sampled tool poses with the numpy ``Robot`` API.

    Attributes
    ----------
    feasible : bool
        The design is valid, every sample reachable and ``min_condition >= k_min`` (to
        :data:`FEASIBILITY_TOL`).
    objective : float
        ``L1 + L2`` (m).
    min_condition : float
        Smallest inverse condition number over the samples (NaN when some sample is unreachable).
    n_unreachable : int
        Samples outside the workspace of the design.
    worst : str
        What fails first and where (empty when feasible).
    """

    feasible: bool
    objective: float
    min_condition: float
    n_unreachable: int
    worst: str = ""


def evaluate(design: Design, poses: np.ndarray, k_min: float) -> DesignEvaluation:
    """Judge one design on tool poses with ``Robot.ik`` and ``Robot.inverse_condition``.

    Parameters
    ----------
    design : Design
    poses : (N, 5) array
        Tool poses (m, rad), e.g. :meth:`Cylinder.samples`.
    k_min : float
        Lowest admissible inverse condition number.
    """
    robot = Robot(design)
    reach = robot.reachability(poses)
    objective = design.geometry.L1 + design.geometry.L2
    bad = ~reach.reachable
    if bad.any():
        r = int(np.argmax(bad))
        where = ", ".join(f"{v:.4g}" for v in poses[r, :3])
        return DesignEvaluation(False, objective, math.nan, int(bad.sum()),
                                f"pose ({where}) m: {reach.describe(r)}")
    joints = robot.ik(poses)
    cond = robot.inverse_condition(joints)
    low = float(np.min(cond))
    feasible = low >= k_min - FEASIBILITY_TOL
    worst = "" if feasible else (f"inverse condition {low:.6g} < k_min = {k_min:.6g} at pose "
                                 f"({', '.join(f'{v:.4g}' for v in poses[int(np.argmin(cond)), :3])}) m")
    return DesignEvaluation(feasible, objective, low, 0, worst)


def evaluate_values(problem: KinematicProblem, values: Mapping[str, float],
                    poses: np.ndarray | None = None) -> DesignEvaluation:
    """:func:`evaluate` for design-variable values; an invalid design is infeasible, not an error."""
    full = problem.base_values
    full.update(values)
    poses = problem.workspace.samples(1) if poses is None else poses
    try:
        design = design_with(problem.design, full)
    except DesignError as err:
        return DesignEvaluation(False, problem.objective_value(full), math.nan, len(poses),
                                f"invalid design: {err}")
    return evaluate(design, poses, problem.k_min)


@dataclass(frozen=True)
class Recheck:
    """The optimum judged on a denser sampling (:data:`RECHECK_LEVEL` times finer).

    Attributes
    ----------
    level : int
    n_points : int
    n_unreachable : int
    min_condition : float
    n_condition_violations : int
        Samples with inverse condition below ``k_min - FEASIBILITY_TOL``.
    min_margin : dict of str to float
        Smallest reachability margin of each kind over the samples (assembly dimensionless,
        drive in rad, cone dimensionless, as in ``Robot``'s margins).
    worst : str
        The first violation, or empty.
    """

    level: int
    n_points: int
    n_unreachable: int
    min_condition: float
    n_condition_violations: int
    min_margin: dict[str, float]
    worst: str

    @property
    def passed(self) -> bool:
        return self.n_unreachable == 0 and self.n_condition_violations == 0

    def as_dict(self) -> dict[str, Any]:
        return {"level": self.level, "n_points": self.n_points, "passed": self.passed,
                "n_unreachable": self.n_unreachable, "min_condition": self.min_condition,
                "n_condition_violations": self.n_condition_violations,
                "min_margin": self.min_margin, "worst": self.worst}


_MARGIN_KINDS = ("assembly", "drive_min", "drive_max", "cone")


def _margin_summary(g: np.ndarray) -> dict[str, float]:
    """Smallest margin of each kind from ``(N, 18)`` point-function values."""
    return {kind: float(np.min(g[:, j:N_MARGINS:4])) for j, kind in enumerate(_MARGIN_KINDS)}


def _point_values(fn: ca.Function, design: Design, poses: np.ndarray) -> np.ndarray:
    """``(N, 18)`` point-function values of a numeric design (u = 1, k = 0: margins only matter)."""
    g = design.geometry
    geo = np.array([g.delta_offset, g.L1, g.L2, g.L3])
    mapped = fn.map(poses.shape[0])
    out = mapped(poses[:, :3].T, np.tile(geo[:, None], (1, poses.shape[0])), 1.0, 0.0)
    return np.asarray(out).T


def recheck(problem: KinematicProblem, design: Design, *, level: int = RECHECK_LEVEL) -> Recheck:
    """Check a design on a ``level``-times denser sampling of the prescribed cylinder.

    Reachability and the inverse condition number come from the numpy ``Robot`` API
    (:func:`evaluate`); the smallest margins per kind come from the same margin formulas.
    """
    poses = problem.workspace.samples(level)
    ev = evaluate(design, poses, problem.k_min)
    robot = Robot(design)
    reach = robot.reachability(poses)
    cond = robot.inverse_condition(robot.ik(poses))
    with np.errstate(invalid="ignore"):
        low = cond < problem.k_min - FEASIBILITY_TOL
    g = _point_values(_point_function(design), design, poses)
    return Recheck(level=level, n_points=int(poses.shape[0]),
                   n_unreachable=int((~reach.reachable).sum()),
                   min_condition=float(np.nanmin(cond)) if np.isfinite(cond).any() else math.nan,
                   n_condition_violations=int(low.sum()), min_margin=_margin_summary(g),
                   worst=ev.worst)


# --- the NLP ------------------------------------------------------------------------------------


@dataclass
class SynthesisResult(SolveResult):
    """Outcome of one synthesis solve (``solution`` holds the varied values by name).

    Attributes
    ----------
    problem : KinematicProblem
    values : dict of str to float
        Every design variable at the optimum (varied or not).
    design : Design
        The complete optimal design.
    objective : float
        ``L1 + L2`` (m) for ``objective="length"``, the smallest sampled inverse condition
        number for ``objective="conditioning"``.
    min_condition : float
        Smallest inverse condition number over the NLP samples (numpy ``Robot``).
    min_margin : dict of str to float
        Smallest reachability margin of each kind over the NLP samples.
    active : list of str
        Constraints that bind at the optimum (margin below 1e-6, or a variable on its bound).
    start : dict of str to float
        The starting values.
    """

    problem: KinematicProblem | None = None
    values: dict[str, float] = field(default_factory=dict)
    design: Design | None = None
    objective: float = math.nan
    min_condition: float = math.nan
    min_margin: dict[str, float] = field(default_factory=dict)
    active: list[str] = field(default_factory=list)
    start: dict[str, float] = field(default_factory=dict)

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary: objective, constraints at the optimum, status, times."""
        return {"status": self.status.value, "success": self.success, "message": self.message,
                "objective": self.objective, "values": self.values,
                "min_condition": self.min_condition, "min_margin": self.min_margin,
                "active": self.active, "start": self.start,
                "solver": self.stats.solver, "iterations": self.stats.iterations,
                "times": self.stats.times, "total_time": self.stats.total_time,
                "problem": self.problem.as_dict() if self.problem else None}


def _kinematic_block(point: ca.Function, poses: np.ndarray, values: Mapping[str, Any], u, k,
                     design: Design) -> tuple[Any, list[float], list[float]]:
    """The kinematic constraints ``g`` (MX) with their bounds, for symbolic design values.

    Per sample, the 18 values of :func:`_point_function` >= ``MARGIN_SAFETY``; then
    ``R - r + L1 cos(theta) >= OFFSET_CLEARANCE`` at both drive limits (what ``Design``
    requires of the virtual elbows).
    """
    n = poses.shape[0]
    geo = ca.vertcat(values["R-r"], values["L1"], values["L2"], values["L3"])
    per_point = point.map(n)(poses[:, :3].T, ca.repmat(geo, 1, n), ca.vec(u).T, k)
    lim = design.limits
    extra = [values["R-r"] + values["L1"] * math.cos(t) for t in (lim.theta_min, lim.theta_max)]
    lbg = [MARGIN_SAFETY] * (18 * n) + [OFFSET_CLEARANCE] * 2
    ubg = [math.inf] * (18 * n + 2)
    return ca.vertcat(ca.vec(per_point), *extra), lbg, ubg


def _condition_guess(design: Design, values: Mapping[str, float], poses: np.ndarray,
                     k_min: float) -> tuple[np.ndarray, float]:
    """Starting ``u`` per sample (1.2 x the largest squared singular value of ``J_p / L1``, 1
    where the IK fails at the start) and the smallest sampled inverse condition (else k_min)."""
    u0 = np.ones(poses.shape[0])
    k0 = k_min
    try:
        robot = Robot(design_with(design, values))
    except DesignError:
        return u0, k0
    joints = robot.ik(poses)  # NaN rows where a limit fails at the start
    ok = np.isfinite(joints).all(axis=1)
    if ok.any():
        sv = robot.singular_values(joints[ok]) / values["L1"]
        u0[ok] = 1.2 * sv[:, 0] ** 2
        k0 = float(np.min(sv[:, 2] / sv[:, 0]))
    return u0, k0


class KinematicNLP:
    """The CasADi/IPOPT transcription of a :class:`KinematicProblem`, built once.

    Decision vector ``w = (x, u_1 .. u_N[, k])``: the varied design values (order of
    ``problem.vary``), one auxiliary ``u`` per sample (module docstring) and, for the
    conditioning objective, the smallest inverse condition number ``k``. Constraints per sample:
    12 reachability margins >= 0 and 6 characteristic-polynomial coefficients >= 0; plus
    ``R - r + L1 cos(theta) >= OFFSET_CLEARANCE`` at both drive limits (what ``Design``
    requires) and, for the conditioning objective, ``L1 + L2 = total_length``.
    """

    def __init__(self, problem: KinematicProblem, *, level: int = 1):
        start = time.perf_counter()
        self.problem = problem
        self.poses = problem.workspace.samples(level)
        n = self.poses.shape[0]
        self.n_samples = n
        self.point = _point_function(problem.design)
        nv = len(problem.vary)
        x = ca.MX.sym("x", nv)
        u = ca.MX.sym("u", n)
        conditioning = problem.objective == "conditioning"
        k = ca.MX.sym("k") if conditioning else problem.k_min
        values = problem.base_values
        values.update({name: x[i] for i, name in enumerate(problem.vary)})
        g, lbg, ubg = _kinematic_block(self.point, self.poses, values, u, k, problem.design)
        extra = []
        if conditioning:
            extra.append(values["L1"] + values["L2"])
            lbg.append(problem.total_length)
            ubg.append(problem.total_length)
            objective = -k
            w = ca.vertcat(x, u, k)
        else:
            objective = values["L1"] + values["L2"]
            w = ca.vertcat(x, u)
        g = ca.vertcat(g, *extra)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        lo = [problem.bounds[nm][0] for nm in problem.vary]
        hi = [problem.bounds[nm][1] for nm in problem.vary]
        self.lbw = np.array(lo + [1e-6] * n + ([0.0] if conditioning else []))
        self.ubw = np.array(hi + [math.inf] * n + ([1.0] if conditioning else []))
        self.solver = ca.nlpsol("kinematic_synthesis", "ipopt",
                                {"x": w, "f": objective, "g": g}, IPOPT_OPTIONS)
        self.build_time = time.perf_counter() - start

    def initial_guess(self, start: Mapping[str, float]) -> np.ndarray:
        """Decision vector for starting values: ``u`` = the largest squared singular value of
        ``J_p / L1`` at each sample (1 where it cannot be computed), ``k`` = its smallest
        sampled inverse condition number."""
        problem = self.problem
        full = problem.base_values
        full.update(start)
        x0 = np.array([full[nm] for nm in problem.vary])
        u0, k0 = _condition_guess(problem.design, full, self.poses, problem.k_min)
        tail = [min(max(k0, 0.0), 1.0)] if problem.objective == "conditioning" else []
        return np.concatenate([x0, u0, tail])

    def solve(self, start: Mapping[str, float] | None = None) -> SynthesisResult:
        """Solve from ``start`` (varied variables by name; default :func:`default_start`).

        Raises
        ------
        InvalidInputError
            A starting value outside its bounds or an unknown name.
        InfeasibleError
            IPOPT detects local infeasibility, or its point fails the numpy check.
        SolverError
            Any other failure (iteration limit, numerical breakdown).
        """
        problem = self.problem
        start = default_start(problem, self.poses) if start is None else dict(start)
        unknown = sorted(set(start) - set(problem.vary))
        if unknown:
            raise InvalidInputError(f"start: variable(s) {unknown} are not varied; varied are "
                                    f"{list(problem.vary)}")
        for nm, v in start.items():
            lo, hi = problem.bounds[nm]
            if not (math.isfinite(v) and lo <= v <= hi):
                raise InvalidInputError(f"start[{nm!r}] = {v!r}: outside its bounds [{lo!r}, {hi!r}]")
        if _n_unassembled(problem, start, self.poses):
            raise InvalidInputError(f"start = {start}: some samples do not assemble there (the IK "
                                    "has no real solution); start from a design that reaches "
                                    "the whole cylinder, or at least assembles at every sample")
        stats = SolveStats(solver="ipopt", attempts=1)
        stats.times["build"] = self.build_time
        with stats.timer("initial_guess"):
            w0 = self.initial_guess(start)
        with stats.timer("solve"):
            sol = self.solver(x0=w0, lbx=self.lbw, ubx=self.ubw, lbg=self.lbg, ubg=self.ubg)
        native = self.solver.stats()
        stats.iterations = int(native.get("iter_count", 0))
        status = from_ipopt(native.get("return_status", ""))
        w = np.asarray(sol["x"]).ravel()
        nv = len(problem.vary)
        values = problem.full_values(w[:nv])
        message = f"IPOPT: {native.get('return_status')} after {stats.iterations} iterations"
        result = SynthesisResult(status=status, message=message, stats=stats, problem=problem,
                                 values=values, start=start)
        if not status.is_success:
            if status is Status.INFEASIBLE:
                raise InfeasibleError(f"kinematic synthesis is infeasible: {message}; no design "
                                      f"within the bounds {problem.bounds} reaches the cylinder "
                                      f"{problem.workspace.as_dict()} with inverse condition >= "
                                      f"{problem.k_min} (locally, from {start})")
            raise SolverError(f"kinematic synthesis failed: {message}", status=status)
        with stats.timer("check"):
            try:
                design = design_with(problem.design, values,
                                     name=f"{problem.design.name}-synth")
            except DesignError as err:
                raise SolverError(f"IPOPT's point is not a valid design: {err}",
                                  status=Status.NUMERICAL_ERROR) from None
            ev = evaluate(design, self.poses, problem.k_min)
            if not ev.feasible:
                raise InfeasibleError(f"IPOPT reported {native.get('return_status')} but its "
                                      f"design fails the numpy check on the NLP samples: {ev.worst}")
            g = _point_values(self.point, design, self.poses)
        result.design = design
        result.min_condition = ev.min_condition
        result.min_margin = _margin_summary(g)
        result.objective = (ev.objective if problem.objective == "length" else ev.min_condition)
        result.active = _active(problem, values, result.min_margin, ev.min_condition)
        check_status(status, message)
        return result


#: Latin-hypercube designs tried by :func:`default_start` when the base design does not assemble.
START_CANDIDATES = 256


def _n_unassembled(problem: KinematicProblem, values: Mapping[str, float], poses) -> int:
    """Samples where some arm cannot close its loop (``len(poses)`` for an invalid design)."""
    full = problem.base_values
    full.update(values)
    try:
        robot = Robot(design_with(problem.design, full))
    except DesignError:
        return len(poses)
    g = robot.design.geometry
    platform = wrist.platform_from_tip(tuple(poses[:, :3].T), poses[:, 3], g.L3, g.tool_length)
    thetas = robot.ik_platform(np.column_stack(platform))  # NaN where an arm cannot close
    return int(np.sum(~np.isfinite(thetas).all(axis=1)))


def latin_hypercube(bounds: Mapping[str, tuple[float, float]], n: int, seed: int) -> np.ndarray:
    """``(n, len(bounds))`` Latin-hypercube sample of the box ``bounds`` (scipy.stats.qmc)."""
    from scipy.stats import qmc

    lo = np.array([b[0] for b in bounds.values()])
    hi = np.array([b[1] for b in bounds.values()])
    return qmc.scale(qmc.LatinHypercube(d=len(bounds), seed=seed).random(n), lo, hi)


def default_start(problem: KinematicProblem, poses: np.ndarray) -> dict[str, float]:
    """The base design's values if every sample assembles there, else the seeded
    Latin-hypercube design (:data:`START_CANDIDATES` of them) with the best conditioning among
    those that assemble everywhere.

    Raises
    ------
    InfeasibleError
        No candidate assembles at every sample: the cylinder lies outside every candidate's
        workspace (reported as infeasible, with how many samples fail at best).
    """
    base = {nm: problem.base_values[nm] for nm in problem.vary}
    if all(problem.bounds[nm][0] <= v <= problem.bounds[nm][1] for nm, v in base.items()) \
            and not _n_unassembled(problem, base, poses):
        return base
    best, best_key = None, None
    fewest = len(poses)
    for row in latin_hypercube(problem.bounds, START_CANDIDATES, seed=0):
        values = dict(zip(problem.vary, row.tolist(), strict=True))
        missing = _n_unassembled(problem, values, poses)
        fewest = min(fewest, missing)
        if missing:
            continue
        ev = evaluate_values(problem, values, poses)
        key = (ev.n_unreachable, -np.nan_to_num(ev.min_condition, nan=-1.0))
        if best_key is None or key < best_key:
            best, best_key = values, key
    if best is None:
        raise InfeasibleError(
            f"kinematic synthesis is infeasible: of the base design and {START_CANDIDATES} "
            f"designs spread over the bounds {problem.bounds}, none even assembles at every "
            f"sample of the cylinder {problem.workspace.as_dict()} (at best {fewest} of "
            f"{len(poses)} samples fail)", which="assembly")
    return best


def _active(problem: KinematicProblem, values, min_margin, min_condition) -> list[str]:
    out = [f"{kind} margin" for kind, m in min_margin.items() if m < 1e-6]
    if problem.objective == "length" and min_condition < problem.k_min + 1e-6:
        out.append(f"inverse condition >= {problem.k_min}")
    for nm in problem.vary:
        lo, hi = problem.bounds[nm]
        if abs(values[nm] - lo) < 1e-7:
            out.append(f"{nm} at its lower bound {lo}")
        if abs(values[nm] - hi) < 1e-7:
            out.append(f"{nm} at its upper bound {hi}")
    return out


def solve_kinematic(problem: KinematicProblem, start: Mapping[str, float] | None = None, *,
                    nlp: KinematicNLP | None = None) -> SynthesisResult:
    """Solve the kinematic synthesis problem with IPOPT (see :class:`KinematicNLP`).

    Parameters
    ----------
    problem : KinematicProblem
    start : mapping, optional
        Starting values of the varied variables (default: :func:`default_start`). Every sample
        must assemble at the start (the IK has no real solution otherwise); a sweep's best
        design or a multi-start point is the usual start.
    nlp : KinematicNLP, optional
        A transcription already built for ``problem`` (to reuse it for several starts).

    Returns
    -------
    SynthesisResult

    Raises
    ------
    InfeasibleError, SolverError
        See :meth:`KinematicNLP.solve`. Warns :class:`InaccurateSolutionWarning` on an
        inaccurate solution.
    """
    if nlp is None:
        nlp = KinematicNLP(problem)
    elif nlp.problem is not problem:
        raise InvalidInputError("nlp: built for another problem")
    return nlp.solve(start)
