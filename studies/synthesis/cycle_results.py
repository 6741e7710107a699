"""The cycle (co-design) study's results, typed: :class:`CycleStudy`
(:func:`~.codesign.run_cycle_study`) and its parts, as :mod:`.results` (frozen dataclasses,
``as_dict()`` their entries of ``summary.json``, parts that did not run ``None``; the TOPP
solutions, the sweep's arrays and the solver objects outside ``as_dict()``).

Units: lengths in m, times in s, the gear ratio and inverse condition numbers dimensionless.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hybrid5.optim import synthesis as sy

from .config import CycleStudyConfig
from .results import MultiStart, SweepCost

__all__ = [
    "CycleBaseDesign",
    "CycleChecks",
    "CycleOptimum",
    "CycleParetoPoint",
    "CycleStudy",
    "CycleSweep",
    "CycleSweepBest",
    "CycleSweepComparison",
]


# --- the solve --------------------------------------------------------------------------------


@dataclass(frozen=True)
class CycleOptimum:
    """A cycle solve, as recorded (:meth:`hybrid5.optim.synthesis.CycleResult.summary`).

    Attributes
    ----------
    status, success, message
        As :class:`~.results.StudyOptimum`.
    cycle_time : float
        The NLP's objective: mean standard-cycle time over the centres (s).
    cycle_times : tuple of float
        Per centre, A -> B and back (s).
    values : dict of str to float
        Every design variable at the optimum.
    binding : dict of str to int
        Intervals (all centres) on which each TOPP limit binds.
    active : tuple of str
        Kinematic constraints and variable bounds that bind.
    min_condition : float
        Smallest inverse condition number over the NLP samples (-).
    min_margin : dict of str to float
    start : dict of str to float
    start_cycle_time : float
        The NLP's objective at the start (s).
    solver, iterations, times, total_time
        As :class:`~.results.StudyOptimum` (times in s).
    problem : CycleProblem or None
    multipliers : Multipliers or None
        Every bound, constraint and motion limit with its price
        (:class:`hybrid5.optim.synthesis.Multipliers`); ``multipliers.active`` bind.
    """

    status: str
    success: bool
    message: str
    cycle_time: float
    cycle_times: tuple[float, ...]
    values: Mapping[str, float]
    binding: Mapping[str, int]
    active: tuple[str, ...]
    min_condition: float
    min_margin: Mapping[str, float]
    start: Mapping[str, float]
    start_cycle_time: float
    solver: str
    iterations: int
    times: Mapping[str, float]
    total_time: float
    problem: sy.CycleProblem | None = None
    multipliers: sy.Multipliers | None = None

    @classmethod
    def from_result(cls, res: sy.CycleResult) -> CycleOptimum:
        return cls(status=res.status.value, success=res.success, message=res.message,
                   cycle_time=res.cycle_time, cycle_times=tuple(res.cycle_times),
                   values=dict(res.values), binding=dict(res.binding), active=tuple(res.active),
                   min_condition=res.min_condition, min_margin=dict(res.min_margin),
                   start=dict(res.start), start_cycle_time=res.start_cycle_time,
                   solver=res.stats.solver, iterations=res.stats.iterations,
                   times=dict(res.stats.times), total_time=res.stats.total_time,
                   problem=res.problem, multipliers=res.multipliers)

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status, "success": self.success, "message": self.message,
                "cycle_time": self.cycle_time, "cycle_times": list(self.cycle_times),
                "values": dict(self.values), "binding": dict(self.binding),
                "active": list(self.active), "min_condition": self.min_condition,
                "min_margin": dict(self.min_margin), "start": dict(self.start),
                "start_cycle_time": self.start_cycle_time, "solver": self.solver,
                "iterations": self.iterations, "times": dict(self.times),
                "total_time": self.total_time,
                "problem": self.problem.as_dict() if self.problem else None,
                "multipliers": self.multipliers.as_dict() if self.multipliers else None}


# --- the base design and the checks -----------------------------------------------------------


@dataclass(frozen=True)
class CycleBaseDesign:
    """The base design in the cycle study.

    Attributes
    ----------
    name : str
    values : dict of str to float
        Its value of every design variable.
    kinematically_feasible : bool
        It meets the kinematic constraints on the NLP's samples.
    min_condition : float
        Smallest inverse condition number over those samples (-).
    check : CycleCheck
        Its verified TOPP on the fine grid (``check_gridpoints``), TOPP solutions included.
    cycle_time : float
        ``check.cycle_time`` (s).
    """

    name: str
    values: Mapping[str, float]
    kinematically_feasible: bool
    min_condition: float
    check: sy.CycleCheck

    @property
    def cycle_time(self) -> float:
        return self.check.cycle_time

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "values": dict(self.values),
                "kinematically_feasible": self.kinematically_feasible,
                "min_condition": self.min_condition, "check": self.check.as_dict(),
                "cycle_time": self.cycle_time}


@dataclass(frozen=True)
class CycleChecks:
    """The optimum's cycle time recomputed by the verified TOPP on the written design.

    Attributes
    ----------
    same_grid : CycleCheck
        On the NLP's own grids, unrefined (the same transcription).
    fine : CycleCheck
        On ``check_gridpoints`` uniform gridpoints, refined until verified.
    nlp_vs_same_grid, nlp_vs_fine : float
        ``(NLP - TOPP) / TOPP`` cycle time (-).
    """

    same_grid: sy.CycleCheck
    fine: sy.CycleCheck
    nlp_vs_same_grid: float
    nlp_vs_fine: float

    def as_dict(self) -> dict[str, Any]:
        return {"same_grid": self.same_grid.as_dict(), "fine": self.fine.as_dict(),
                "nlp_vs_same_grid": self.nlp_vs_same_grid, "nlp_vs_fine": self.nlp_vs_fine}


# --- the sweep --------------------------------------------------------------------------------


@dataclass(frozen=True)
class CycleSweepBest:
    """The fastest feasible swept design: ``values`` by varied variable, ``cycle_time`` (s)."""

    values: Mapping[str, float]
    cycle_time: float

    def as_dict(self) -> dict[str, Any]:
        return {"values": dict(self.values), "cycle_time": self.cycle_time}


@dataclass(frozen=True, eq=False)
class CycleSweep(SweepCost):
    """The brute-force cycle sweep (:func:`~.sweeps.run_cycle_sweep`).

    Attributes
    ----------
    points, n_designs, n_feasible, wall_seconds, chunks_reused, cpu_seconds
        As :class:`~.results.SweepCost`.
    evaluation_gridpoints : int
        Uniform TOPP gridpoints of each design's timing (refined until verified).
    values : (n_designs, n_vary) ndarray
    feasible : (n_designs,) bool ndarray
        Kinematically feasible and timed.
    cycle_time : (n_designs,) ndarray
        Verified mean cycle time (s, NaN where infeasible).
    best : CycleSweepBest or None
    """

    evaluation_gridpoints: int
    values: np.ndarray = field(repr=False)
    feasible: np.ndarray = field(repr=False)
    cycle_time: np.ndarray = field(repr=False)
    best: CycleSweepBest | None = None

    def as_dict(self) -> dict[str, Any]:
        out = {**self.cost_dict(), "evaluation_gridpoints": self.evaluation_gridpoints}
        if self.best is not None:
            out["best"] = self.best.as_dict()
        return out


@dataclass(frozen=True)
class CycleSweepComparison:
    """The optimum against the cycle sweep's best (in ``summary.json`` under ``sweep``).

    Attributes
    ----------
    ipopt_from_best : str
        Status of IPOPT started from the sweep's best design.
    ipopt_evaluated_like_sweep : float
        The optimum timed like a swept design (``CYCLE_SWEEP_GRIDPOINTS``, s).
    ipopt_at_least_as_good : bool
        That time is at most the sweep best's times ``1 + SWEEP_TOLERANCE``.
    ipopt_gain : float
        ``(best - optimum) / best`` (-).
    speedup_cpu, speedup_wall : float
        The sweep's CPU and wall seconds per IPOPT second (-).
    """

    ipopt_from_best: str
    ipopt_evaluated_like_sweep: float
    ipopt_at_least_as_good: bool
    ipopt_gain: float
    speedup_cpu: float
    speedup_wall: float

    def as_dict(self) -> dict[str, Any]:
        return {"ipopt_from_best": self.ipopt_from_best,
                "ipopt_evaluated_like_sweep": self.ipopt_evaluated_like_sweep,
                "ipopt_at_least_as_good": self.ipopt_at_least_as_good,
                "ipopt_gain": self.ipopt_gain, "speedup_cpu": self.speedup_cpu,
                "speedup_wall": self.speedup_wall}


# --- the Pareto front -------------------------------------------------------------------------


@dataclass(frozen=True)
class CycleParetoPoint:
    """One point of the cycle front: the fastest design with ``L1 + L2 <= max_length``.

    Attributes
    ----------
    max_length : float
        The cap (m).
    status : str
    cycle_time : float or None
        The NLP's mean cycle time (s); None (as ``length`` and ``values``) when it failed.
    length : float or None
        Its ``L1 + L2`` (m).
    values : dict of str to float or None
        The varied variables.
    """

    max_length: float
    status: str
    cycle_time: float | None = None
    length: float | None = None
    values: Mapping[str, float] | None = None

    def as_dict(self) -> dict[str, Any]:
        return {"max_length": self.max_length, "status": self.status,
                "cycle_time": self.cycle_time, "length": self.length,
                "values": None if self.values is None else dict(self.values)}


# --- the study --------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class CycleStudy:
    """The cycle (co-design) study (:func:`~.codesign.run_cycle_study`).

    Attributes
    ----------
    config : CycleStudyConfig
    hybrid5_version : str
    ipopt_seconds : float
        The first solve's NLP build and solve, wall (s).
    first_solve : CycleOptimum
        IPOPT from the default start.
    result : CycleResult
        The best optimum, complete (design, NLP profiles); not in ``as_dict()``.
    optimum : CycleOptimum
        Its record.
    check : CycleChecks
        Its cycle time by the verified TOPP.
    base_design : CycleBaseDesign
    gain_over_base : float
        ``(base - optimum) / base`` verified cycle time on the fine grid (-).
    recheck : Recheck
        The optimum's dense kinematic recheck.
    sweep : CycleSweep or None
    versus_sweep : CycleSweepComparison or None
        The optimum against the sweep's best (None without a feasible swept design).
    multistart : MultiStart or None
    pareto : tuple of CycleParetoPoint or None
        By increasing cap.
    nlp : CycleNLP
        The study's NLP (built once, reusable); not in ``as_dict()``.
    """

    config: CycleStudyConfig
    hybrid5_version: str
    ipopt_seconds: float
    first_solve: CycleOptimum
    result: sy.CycleResult = field(repr=False)
    optimum: CycleOptimum
    check: CycleChecks
    base_design: CycleBaseDesign
    gain_over_base: float
    recheck: sy.Recheck
    sweep: CycleSweep | None = None
    versus_sweep: CycleSweepComparison | None = None
    multistart: MultiStart | None = None
    pareto: tuple[CycleParetoPoint, ...] | None = None
    nlp: sy.CycleNLP | None = field(default=None, repr=False)

    def as_dict(self) -> dict[str, Any]:
        """The ``summary.json`` of the study."""
        out: dict[str, Any] = {
            "config": self.config.as_dict(), "hybrid5_version": self.hybrid5_version,
            "ipopt_seconds": self.ipopt_seconds, "first_solve": self.first_solve.as_dict()}
        if self.multistart is not None:
            out["multistart"] = self.multistart.as_dict()
        if self.sweep is not None:
            out["sweep"] = {**self.sweep.as_dict(),
                            **(self.versus_sweep.as_dict() if self.versus_sweep else {})}
        out.update(optimum=self.optimum.as_dict(), check=self.check.as_dict(),
                   base_design=self.base_design.as_dict(), gain_over_base=self.gain_over_base,
                   recheck=self.recheck.as_dict())
        if self.pareto is not None:
            out["pareto"] = [p.as_dict() for p in self.pareto]
        return out
