r"""Pareto fronts of the co-design: cycle time against workspace size, compactness, motor size or
stiffness, by an epsilon-constraint sweep of the cycle NLP (:func:`epsilon_chain`), warm-started
along the front.

Objectives (:data:`PARETO_OBJECTIVES`): ``cycle_time`` (min, the cycle NLP's objective: the mean
standard-cycle time over the cylinder's cycle centres, s), ``workspace_radius`` (max, the radius
of the prescribed cylinder, m), ``length`` (min, :math:`L_1 + L_2`, m), ``motor_torque`` (min,
the motor-side peak torque :math:`\tau_m` of each of the three arm drives, N m; the joint-side
limit is :math:`N\tau_m` with the gear ratio :math:`N`) and ``first_frequency`` (max, the
lowest first natural frequency :math:`f_1` over the samples of the prescribed cylinder, Hz,
:mod:`hybrid5.kinematics.stiffness`). The first is always the NLP's objective; the others are
imposed (Haimes, Lasdon & Wismer 1971, "On a bicriterion formulation of the problems of
integrated system identification and system optimization", IEEE Trans. SMC 1(3),
doi:10.1109/TSMC.1971.4308298; Miettinen, *Nonlinear Multiobjective Optimization*, 1999, §3.2):

.. math::

    \min_x T(x) \quad \text{s.t.}\quad \rho = \varepsilon \;(\text{radius}),\;
    L_1 + L_2 \le \varepsilon,\; \tau_m = \varepsilon,\; f_1(x) \ge \varepsilon,

(one or two of them) plus every constraint of :class:`~.problems.CycleProblem`. The radius
enters the NLP through the samples of the prescribed cylinder, the motor torque through the
torque rows' limits :math:`N\tau_m` (a smaller motor can only make the cycle slower, so
:math:`\tau_m = \varepsilon` is :math:`\tau_m \le \varepsilon`), the frequency as the
rows of :func:`~.constraints.frequency_block`; each level is its own problem
(:func:`level_problem`: the same samples and grid sizes; a radius level has its cylinder's
:func:`~.problems.default_centres`, on the axis and at the bottom rim), and IPOPT starts each
level from the previous level's primal-dual solution. Every solution of an epsilon-constraint
problem is weakly Pareto optimal (Miettinen, Theorem 3.2.1);
:func:`non_dominated` removes the dominated ones. :func:`domination_margin` measures by how much
a set of points dominates another (multiplicative, relative to the dominated point).
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from typing import Any

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.errors import InvalidInputError, finite_float
from hybrid5.kinematics.stiffness import Stiffness

from ..status import SolverError
from .codesign import CycleNLP, CycleResult
from .problems import CycleProblem
from .space import PrescribedCylinder

__all__ = [
    "IMPOSABLE",
    "PARETO_OBJECTIVES",
    "FrontPoint",
    "domination_margin",
    "epsilon_chain",
    "first_frequency",
    "imposed_problem",
    "level_problem",
    "non_dominated",
    "objective_senses",
    "with_motor_torque",
]

#: Objectives of a front and their sense (+1 minimised, -1 maximised) and unit.
PARETO_OBJECTIVES = {"cycle_time": (1, "s"), "workspace_radius": (-1, "m"), "length": (1, "m"),
                     "motor_torque": (1, "N*m"), "first_frequency": (-1, "Hz")}
#: The objectives an epsilon constraint can impose (every one but the NLP's own).
IMPOSABLE = tuple(k for k in PARETO_OBJECTIVES if k != "cycle_time")


def objective_senses(names: Sequence[str]) -> np.ndarray:
    """``(k,)`` +1 (minimised) / -1 (maximised) per objective name.

    Raises
    ------
    InvalidInputError
        An unknown name.
    """
    out = []
    for nm in names:
        if nm not in PARETO_OBJECTIVES:
            raise InvalidInputError(f"objective {nm!r}: expected one of {list(PARETO_OBJECTIVES)}")
        out.append(PARETO_OBJECTIVES[nm][0])
    return np.array(out, dtype=float)


@dataclass(frozen=True)
class FrontPoint:
    """One level of an epsilon-constraint sweep.

    Attributes
    ----------
    level : float
        The imposed value of the chain's objective: the cylinder's radius (m), the cap on
        ``L1 + L2`` (m), the arm motors' peak torque (N m) or the least first frequency (Hz).
    status : str
        ``Status`` value of the solve, or ``"bad_start"``/``"infeasible"``.
    cycle_time : float
        The NLP's mean cycle time (s); NaN when the solve failed.
    values : dict of str to float
        Every design variable at the optimum (empty when the solve failed).
    radius, length : float
        The cylinder's radius and ``L1 + L2`` at the optimum (m).
    motor_torque : float
        Motor-side peak torque of each arm drive (N m).
    first_frequency : float
        Lowest first natural frequency on the level's cylinder samples (Hz, numpy
        :class:`~hybrid5.kinematics.stiffness.Stiffness`; NaN when the solve failed).
    imposed : dict of str to float
        Every imposed objective's level (the chain's and a fixed one of a three-objective
        grid).
    iterations : int
    seconds : float
        Wall time of the level (NLP build and solve).
    warm : bool
        Started from the previous level's optimum (else from the problem's default start).
    active : tuple of str
        Names of the active bounds and constraints (:class:`~.multipliers.Multipliers`).
    result : CycleResult or None
        The full result (not pickled into tables).
    """

    level: float
    status: str
    cycle_time: float = math.nan
    values: dict[str, float] = field(default_factory=dict)
    radius: float = math.nan
    length: float = math.nan
    iterations: int = 0
    seconds: float = 0.0
    warm: bool = False
    active: tuple[str, ...] = ()
    motor_torque: float = math.nan
    first_frequency: float = math.nan
    imposed: dict[str, float] = field(default_factory=dict)
    result: CycleResult | None = field(default=None, repr=False, compare=False)

    @property
    def success(self) -> bool:
        return math.isfinite(self.cycle_time)

    def objective(self, name: str) -> float:
        """The value of a :data:`PARETO_OBJECTIVES` objective."""
        return {"cycle_time": self.cycle_time, "workspace_radius": self.radius,
                "length": self.length, "motor_torque": self.motor_torque,
                "first_frequency": self.first_frequency}[name]

    def as_dict(self) -> dict[str, Any]:
        return {"level": self.level, "status": self.status, "cycle_time": self.cycle_time,
                "values": dict(self.values), "radius": self.radius, "length": self.length,
                "motor_torque": self.motor_torque, "first_frequency": self.first_frequency,
                "imposed": dict(self.imposed), "iterations": self.iterations,
                "seconds": self.seconds, "warm": self.warm, "active": list(self.active)}


def with_motor_torque(design: Design, torque: float) -> Design:
    """``design`` with the motor-side peak torque of its three arm drives set to ``torque``
    (N m; the rotor inertia, motor speed and wrist drives unchanged).

    Raises
    ------
    InvalidInputError
        A torque that is not finite and > 0.
    """
    tau = finite_float(torque, "motor_torque")
    if not tau > 0:
        raise InvalidInputError(f"motor_torque = {torque!r} N*m: must be > 0")
    data = design.to_dict()
    data["drives"]["motor_peak_torque"][:3] = [tau] * 3
    return Design.from_dict(data, source=f"{design.name} (motor torque {tau:g} N*m)")


def first_frequency(design: Design, poses: np.ndarray) -> float:
    """Lowest first natural frequency (Hz) of ``design`` over tool poses ``(N, 5)`` (numpy
    :class:`~hybrid5.kinematics.stiffness.Stiffness`, the model of the ``min_frequency`` rows)."""
    robot = Robot(design)
    return float(Stiffness(robot).frequencies(robot.ik(poses))[:, 0].min())


def level_problem(problem: CycleProblem, objective: str, level: float) -> CycleProblem:
    """``problem`` with the epsilon constraint of ``objective`` at ``level``.

    ``workspace_radius``: the prescribed cylinder of radius ``level`` (same height and top face)
    with its default centres; ``length``: ``max_length = level``; ``motor_torque``: the base
    design's arm motors of peak torque ``level`` (:func:`with_motor_torque`);
    ``first_frequency``: ``min_frequency = level``.

    Raises
    ------
    InvalidInputError
        An objective that cannot be imposed, or a level the problem refuses.
    """
    if objective == "workspace_radius":
        ws = problem.workspace
        return replace(problem, workspace=PrescribedCylinder(float(level), ws.height, ws.z_top),
                       centres=None)
    if objective == "length":
        return replace(problem, max_length=float(level))
    if objective == "motor_torque":
        return replace(problem, design=with_motor_torque(problem.design, level))
    if objective == "first_frequency":
        return replace(problem, min_frequency=float(level))
    raise InvalidInputError(f"objective {objective!r}: only {list(IMPOSABLE)} can be imposed "
                            "(cycle_time is the NLP's objective)")


def imposed_problem(problem: CycleProblem, levels: Mapping[str, float]) -> CycleProblem:
    """``problem`` with every epsilon constraint of ``levels`` (objective -> level)."""
    for name, level in levels.items():
        problem = level_problem(problem, name, level)
    return problem


def _point(level: float, pb: CycleProblem, res: CycleResult, seconds: float, warm: bool,
           imposed: dict[str, float]) -> FrontPoint:
    return FrontPoint(level, res.status.value, res.cycle_time, dict(res.values),
                      pb.workspace.radius, res.values["L1"] + res.values["L2"],
                      res.stats.iterations, seconds, warm,
                      tuple(p.name for p in res.multipliers.active),
                      float(pb.design.drives.motor_peak_torque[0]),
                      first_frequency(res.design, pb.workspace.samples(1)), imposed, res)


def epsilon_chain(problem: CycleProblem, objective: str, levels: Sequence[float], *,
                  fixed: Mapping[str, float] | None = None,
                  start: Mapping[str, float] | None = None,
                  keep_results: bool = False) -> list[FrontPoint]:
    """Solve the epsilon-constraint problem at each level in the given order, each from the
    previous level's optimum.

    Parameters
    ----------
    problem : CycleProblem
        The co-design problem (bounds, k_min, gridpoints, base design); its own radius or cap is
        replaced at each level (:func:`level_problem`).
    objective : str
        The imposed objective (:data:`IMPOSABLE`).
    levels : sequence of float
        The levels, in the order of the chain (a warm start works best between close levels).
    fixed : mapping, optional
        Other imposed objectives held at one level along the chain (a row of a
        three-objective grid), objective -> level.
    start : mapping, optional
        Start of the first level (default: the problem's default start).
    keep_results : bool
        Keep each level's full :class:`~.codesign.CycleResult` (profiles, multipliers).

    Returns
    -------
    list of FrontPoint
        One per level. A level whose warm start fails (a start some sample cannot assemble at,
        or a failed solve) is solved again from the default start; a level that fails both ways
        is recorded with its status and the chain goes on from the last optimum.
    """
    fixed = dict(fixed or {})
    if objective in fixed:
        raise InvalidInputError(f"fixed: {objective!r} is the chain's own objective")
    problem = imposed_problem(problem, fixed)
    out: list[FrontPoint] = []
    warm: CycleResult | None = None
    for level in levels:
        began = time.perf_counter()
        pb = level_problem(problem, objective, level)
        imposed = {**fixed, objective: float(level)}
        nlp = CycleNLP(pb)
        res, status, used_warm = None, "bad_start", False
        first = [{"warm": warm}] if warm is not None else [{"start": start}]
        for attempt in (*first, {"start": None}):
            try:
                res = nlp.solve(**attempt)
            except InvalidInputError:
                status = "bad_start"
                continue
            except SolverError as err:  # InfeasibleError included
                status = err.status.value
                continue
            used_warm = attempt.get("warm") is not None
            break
        seconds = time.perf_counter() - began
        if res is None:
            out.append(FrontPoint(float(level), status, seconds=seconds, imposed=imposed))
            continue
        point = _point(float(level), pb, res, seconds, used_warm, imposed)
        out.append(point if keep_results else replace(point, result=None))
        warm = res
    return out


def non_dominated(F: np.ndarray, senses: np.ndarray) -> np.ndarray:
    """``(n,)`` mask of the rows of ``F`` ``(n, k)`` that no other row dominates (``senses``: +1
    minimised, -1 maximised); NaN rows are dominated."""
    G = np.asarray(F, dtype=float) * senses
    ok = np.isfinite(G).all(axis=1)
    le = (G[None, :, :] <= G[:, None, :]).all(axis=2)   # le[i, j]: j no worse than i anywhere
    lt = (G[None, :, :] < G[:, None, :]).any(axis=2)
    dominated = (le & lt & ok[None, :]).any(axis=1)
    return ok & ~dominated


def domination_margin(F: np.ndarray, P: np.ndarray, senses: np.ndarray) -> np.ndarray:
    r"""By how much the best point of ``P`` dominates each point of ``F`` (relative).

    For a point :math:`f` and a point :math:`p` (objectives positive), the margin is the
    smallest relative improvement of :math:`p` over :math:`f` over the objectives,
    :math:`m(p, f) = \min_k r_k` with :math:`r_k = f_k/p_k - 1` for a minimised objective and
    :math:`p_k/f_k - 1` for a maximised one: :math:`p` dominates :math:`f` by more than
    :math:`\epsilon` exactly when :math:`m > \epsilon` (multiplicative
    :math:`\epsilon`-dominance; Laumanns et al. 2002, "Combining convergence and diversity in
    evolutionary multiobjective optimization", Evol. Comput. 10(3)).

    Parameters
    ----------
    F : (n, k) array
    P : (m, k) array
        NaN rows of ``P`` are ignored.
    senses : (k,) array

    Returns
    -------
    (n,) array
        :math:`\max_p m(p, f)` per row of ``F`` (negative: no point of ``P`` dominates it;
        ``-inf`` when ``P`` has no finite row).
    """
    F = np.asarray(F, dtype=float)
    P = np.asarray(P, dtype=float)
    P = P[np.isfinite(P).all(axis=1)]
    if P.shape[0] == 0:
        return np.full(F.shape[0], -np.inf)
    ratio = np.where(senses > 0, F[:, None, :] / P[None, :, :], P[None, :, :] / F[:, None, :]) - 1.0
    return ratio.min(axis=2).max(axis=1)
