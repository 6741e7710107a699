"""The synthesis studies' results, typed: :class:`KinematicStudy` (:func:`~.study.run_study`),
its parts, and the parts both studies share (:class:`MultiStart`); the cycle study's are in
:mod:`.cycle_results`.

Every type is a frozen dataclass whose ``as_dict()`` is its entry of ``summary.json``, key for
key and in the same order (NaN stays NaN there: :func:`hybrid5.kinematics.files.json_text`
writes it as ``null``); a part that did not run (no sweep, no multi-start, ...) is ``None`` and
its key absent. Arrays and solver objects (the sweep's designs, the full solver result) are
fields too, outside ``as_dict()``.

Units: lengths in m, times in s, inverse condition numbers dimensionless; design values are
keyed by variable name (``R-r``, ``L1``, ``L2``, ``L3`` in m, ``gear`` dimensionless).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hybrid5.optim import synthesis as sy

from .config import StudyConfig

__all__ = [
    "BaseDesignSummary",
    "KinematicStudy",
    "KinematicSweep",
    "KinematicSweepBest",
    "MultiStart",
    "MultiStartBest",
    "ParetoPoint",
    "StudyOptimum",
    "SweepComparison",
    "WorkspaceConfirmation",
]


# --- the solve --------------------------------------------------------------------------------


@dataclass(frozen=True)
class StudyOptimum:
    """A kinematic solve, as recorded (:meth:`hybrid5.optim.synthesis.SynthesisResult.summary`).

    Attributes
    ----------
    status : str
        Solver status (a :class:`hybrid5.optim.status.Status` value, e.g. ``"optimal"``).
    success : bool
    message : str
    objective : float
        ``L1 + L2`` (m), or the smallest inverse condition (-) for ``objective="conditioning"``.
    values : dict of str to float
        Every design variable at the optimum (varied or not).
    min_condition : float
        Smallest inverse condition number over the NLP samples (-).
    min_margin : dict of str to float
        Smallest reachability margin of each kind over the samples.
    active : tuple of str
        Constraints and variable bounds that bind.
    start : dict of str to float
        The starting values of the varied variables.
    solver : str
    iterations : int
    times : dict of str to float
        Wall time per phase (s).
    total_time : float
        Their sum (s).
    problem : KinematicProblem or None
    multipliers : Multipliers or None
        Every bound and constraint with its price (:class:`hybrid5.optim.synthesis.Multipliers`).
    """

    status: str
    success: bool
    message: str
    objective: float
    values: Mapping[str, float]
    min_condition: float
    min_margin: Mapping[str, float]
    active: tuple[str, ...]
    start: Mapping[str, float]
    solver: str
    iterations: int
    times: Mapping[str, float]
    total_time: float
    problem: sy.KinematicProblem | None = None
    multipliers: sy.Multipliers | None = None

    @classmethod
    def from_result(cls, res: sy.SynthesisResult) -> StudyOptimum:
        return cls(status=res.status.value, success=res.success, message=res.message,
                   objective=res.objective, values=dict(res.values),
                   min_condition=res.min_condition, min_margin=dict(res.min_margin),
                   active=tuple(res.active), start=dict(res.start), solver=res.stats.solver,
                   iterations=res.stats.iterations, times=dict(res.stats.times),
                   total_time=res.stats.total_time, problem=res.problem,
                   multipliers=res.multipliers)

    def as_dict(self) -> dict[str, Any]:
        return {"status": self.status, "success": self.success, "message": self.message,
                "objective": self.objective, "values": dict(self.values),
                "min_condition": self.min_condition, "min_margin": dict(self.min_margin),
                "active": list(self.active), "start": dict(self.start),
                "solver": self.solver, "iterations": self.iterations,
                "times": dict(self.times), "total_time": self.total_time,
                "problem": self.problem.as_dict() if self.problem else None,
                "multipliers": self.multipliers.as_dict() if self.multipliers else None}


# --- the base design and the workspace map ---------------------------------------------------


@dataclass(frozen=True)
class BaseDesignSummary:
    """The base design judged on the NLP's samples (kinematic study).

    Attributes
    ----------
    name : str
    objective : float
        Its ``L1 + L2`` (m).
    min_condition : float
        Smallest inverse condition number over the samples (-).
    feasible : bool
        It meets the kinematic constraints.
    """

    name: str
    objective: float
    min_condition: float
    feasible: bool

    def as_dict(self) -> dict[str, Any]:
        return {"name": self.name, "objective": self.objective,
                "min_condition": self.min_condition, "feasible": self.feasible}


@dataclass(frozen=True)
class WorkspaceConfirmation:
    """The optimum's workspace map on the cylinder's bounding box
    (:func:`~.study.confirm_workspace`).

    Attributes
    ----------
    resolution : float
        Grid spacing (m).
    n_nodes_inside : int
        Map nodes inside the prescribed cylinder.
    n_unreachable : int
        Of those, the unreachable ones.
    min_inverse_condition : float
        Smallest inverse condition number over them (-).
    confirmed : bool
        Every node inside is reachable with inverse condition >= k_min.
    """

    resolution: float
    n_nodes_inside: int
    n_unreachable: int
    min_inverse_condition: float
    confirmed: bool

    def as_dict(self) -> dict[str, Any]:
        return {"resolution": self.resolution, "n_nodes_inside": self.n_nodes_inside,
                "n_unreachable": self.n_unreachable,
                "min_inverse_condition": self.min_inverse_condition, "confirmed": self.confirmed}


# --- the sweeps and the multi-start -----------------------------------------------------------


@dataclass(frozen=True)
class KinematicSweepBest:
    """The shortest feasible swept design: ``values`` by varied variable, ``objective`` its
    ``L1 + L2`` (m), ``min_condition`` its smallest inverse condition (-)."""

    values: Mapping[str, float]
    objective: float
    min_condition: float

    def as_dict(self) -> dict[str, Any]:
        return {"values": dict(self.values), "objective": self.objective,
                "min_condition": self.min_condition}


@dataclass(frozen=True, eq=False)
class SweepCost:
    """What a brute-force sweep of designs covered and cost (the part every sweep shares).

    Attributes
    ----------
    points : int
        Values per varied variable.
    n_designs, n_feasible : int
    wall_seconds : float
        Wall time on Dask (s).
    chunks_reused : int
        Chunks read back from an earlier run instead of computed.
    cpu_seconds : float
        CPU time of every chunk (s).
    """

    points: int
    n_designs: int
    n_feasible: int
    wall_seconds: float
    chunks_reused: int
    cpu_seconds: float

    def cost_dict(self) -> dict[str, Any]:
        return {"points": self.points, "n_designs": self.n_designs, "n_feasible": self.n_feasible,
                "wall_seconds": self.wall_seconds, "chunks_reused": self.chunks_reused,
                "cpu_seconds": self.cpu_seconds}


@dataclass(frozen=True, eq=False)
class KinematicSweep(SweepCost):
    """The brute-force kinematic sweep (:func:`~.sweeps.run_sweep`).

    Attributes
    ----------
    points, n_designs, n_feasible, wall_seconds, chunks_reused, cpu_seconds
        As :class:`SweepCost`.
    values : (n_designs, n_vary) ndarray
        The designs, columns in the order of the problem's ``vary``.
    feasible : (n_designs,) bool ndarray
    objective, min_condition : (n_designs,) ndarray
        ``L1 + L2`` (m) and smallest inverse condition (-, NaN where a sample is unreachable).
    best : KinematicSweepBest or None
        None when no design is feasible.
    """

    values: np.ndarray = field(repr=False)
    feasible: np.ndarray = field(repr=False)
    objective: np.ndarray = field(repr=False)
    min_condition: np.ndarray = field(repr=False)
    best: KinematicSweepBest | None = None

    def as_dict(self) -> dict[str, Any]:
        out = self.cost_dict()
        if self.best is not None:
            out["best"] = self.best.as_dict()
        return out


@dataclass(frozen=True)
class SweepComparison:
    """The IPOPT optimum against the kinematic sweep (in ``summary.json`` under ``sweep``).

    Attributes
    ----------
    ipopt_at_least_as_good : bool or None
        The optimum's ``L1 + L2`` is at most the sweep best's times ``1 + SWEEP_TOLERANCE``
        (None, and absent from the file, without a feasible swept design).
    ipopt_gain : float or None
        ``(best - optimum) / best`` (-).
    speedup_cpu, speedup_wall : float
        The sweep's CPU and wall seconds per IPOPT second (-).
    """

    ipopt_at_least_as_good: bool | None
    ipopt_gain: float | None
    speedup_cpu: float
    speedup_wall: float

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {}
        if self.ipopt_at_least_as_good is not None:
            out.update(ipopt_at_least_as_good=self.ipopt_at_least_as_good,
                       ipopt_gain=self.ipopt_gain)
        return {**out, "speedup_cpu": self.speedup_cpu, "speedup_wall": self.speedup_wall}


@dataclass(frozen=True)
class MultiStartBest:
    """The best converged multi-start run: ``values`` by varied variable and its ``objective``
    (``L1 + L2`` in m, or the NLP's mean cycle time in s for the cycle problem)."""

    values: Mapping[str, float]
    objective: float

    def as_dict(self) -> dict[str, Any]:
        return {"values": dict(self.values), "objective": self.objective}


@dataclass(frozen=True)
class MultiStart:
    """IPOPT from Latin-hypercube starts on Dask (:func:`~.sweeps.run_multistart`).

    Attributes
    ----------
    n_asked, n_starts, n_converged : int
        Starts asked for, usable starts found (and run), runs that converged.
    status : tuple of str
        Per run: the solver status, or ``start_does_not_assemble``.
    objective : tuple of float
        Per run (m or s as :class:`MultiStartBest`; NaN where it failed).
    seconds : tuple of float
        Per run, wall time (s).
    starts : tuple of tuple of float
        The starts, in the order of the problem's ``vary``.
    best : MultiStartBest or None
        None when no run converged.
    note : str or None
        Why no start was run (no candidate usable).
    resolved_here : str or None
        Cycle study: status of the best run solved again in the study's process (when it beat
        the other candidates).
    """

    n_asked: int
    n_starts: int
    n_converged: int
    status: tuple[str, ...]
    objective: tuple[float, ...]
    seconds: tuple[float, ...]
    starts: tuple[tuple[float, ...], ...]
    best: MultiStartBest | None = None
    note: str | None = None
    resolved_here: str | None = None

    def as_dict(self) -> dict[str, Any]:
        out: dict[str, Any] = {
            "n_asked": self.n_asked, "n_starts": self.n_starts, "n_converged": self.n_converged,
            "status": list(self.status), "objective": list(self.objective),
            "seconds": list(self.seconds), "starts": [list(s) for s in self.starts]}
        if self.best is not None:
            out["best"] = self.best.as_dict()
        if self.note is not None:
            out["note"] = self.note
        if self.resolved_here is not None:
            out["resolved_here"] = self.resolved_here
        return out


# --- the Pareto front -------------------------------------------------------------------------


@dataclass(frozen=True)
class ParetoPoint:
    """One point of the kinematic front: minimal ``L1 + L2`` at ``k_min``.

    Attributes
    ----------
    k_min : float
        The inverse-condition bound (-).
    status : str
        Solver status (``bad_start`` when the fallback start was refused).
    objective : float or None
        Minimal ``L1 + L2`` (m); None when the solve failed.
    values : dict of str to float or None
        The varied variables at that optimum (None when it failed).
    message : str or None
        The failure (None when solved).
    """

    k_min: float
    status: str
    objective: float | None = None
    values: Mapping[str, float] | None = None
    message: str | None = None

    def as_dict(self) -> dict[str, Any]:
        if self.values is None:
            return {"k_min": self.k_min, "status": self.status, "objective": None,
                    "message": self.message}
        return {"k_min": self.k_min, "status": self.status, "objective": self.objective,
                "values": dict(self.values)}


# --- the study --------------------------------------------------------------------------------


@dataclass(frozen=True, eq=False)
class KinematicStudy:
    """The kinematic synthesis study (:func:`~.study.run_study`).

    Attributes
    ----------
    config : StudyConfig
    hybrid5_version : str
    result : SynthesisResult
        The optimum, complete (the design written to ``design.toml``); not in ``as_dict()``.
    optimum : StudyOptimum
        Its record.
    ipopt_seconds : float
        NLP build and solve, wall (s).
    base_design : BaseDesignSummary
    recheck : Recheck
        The optimum on the 4x denser sampling (:func:`hybrid5.optim.synthesis.recheck`).
    sweep : KinematicSweep or None
    versus_sweep : SweepComparison or None
        The optimum against the sweep (with it under ``sweep`` in ``summary.json``).
    multistart : MultiStart or None
    workspace_confirmation : WorkspaceConfirmation or None
    pareto : tuple of ParetoPoint or None
        By increasing ``k_min``.
    pareto_dominated_by_sweep : int or None
        Swept feasible designs beyond the front (0 expected; None without a sweep or front).
    """

    config: StudyConfig
    hybrid5_version: str
    result: sy.SynthesisResult = field(repr=False)
    optimum: StudyOptimum
    ipopt_seconds: float
    base_design: BaseDesignSummary
    recheck: sy.Recheck
    sweep: KinematicSweep | None = None
    versus_sweep: SweepComparison | None = None
    multistart: MultiStart | None = None
    workspace_confirmation: WorkspaceConfirmation | None = None
    pareto: tuple[ParetoPoint, ...] | None = None
    pareto_dominated_by_sweep: int | None = None

    def as_dict(self) -> dict[str, Any]:
        """The ``summary.json`` of the study."""
        out: dict[str, Any] = {
            "config": self.config.as_dict(), "hybrid5_version": self.hybrid5_version,
            "optimum": self.optimum.as_dict(), "ipopt_seconds": self.ipopt_seconds,
            "base_design": self.base_design.as_dict(), "recheck": self.recheck.as_dict()}
        if self.sweep is not None:
            out["sweep"] = {**self.sweep.as_dict(),
                            **(self.versus_sweep.as_dict() if self.versus_sweep else {})}
        if self.multistart is not None:
            out["multistart"] = self.multistart.as_dict()
        if self.workspace_confirmation is not None:
            out["workspace_confirmation"] = self.workspace_confirmation.as_dict()
        if self.pareto is not None:
            out["pareto"] = [p.as_dict() for p in self.pareto]
        if self.pareto_dominated_by_sweep is not None:
            out["pareto_dominated_by_sweep"] = self.pareto_dominated_by_sweep
        return out
