r"""Pareto fronts of the co-design on Dask: the epsilon-constraint IPOPT front, checked by NSGA-II.

:func:`run_pareto` of a :class:`ParetoConfig`:

1. **The IPOPT front.** The levels of the imposed objective (the prescribed cylinder's radius,
   a cap on :math:`L_1 + L_2`, the arm motors' peak torque or a least first frequency) are
   split at the seed's level into two chains, outward in both directions, each solved on a
   Dask worker by :func:`hybrid5.optim.synthesis.pareto.epsilon_chain` (each level
   warm-started from its neighbour's primal and dual solution). With three objectives the
   levels form a grid: one pair of chains per level of the first imposed objective (a row),
   along the second's levels. The dominated and failed levels are dropped
   (:func:`~hybrid5.optim.synthesis.pareto.non_dominated`, in as many dimensions as
   objectives).
2. **The same yardstick.** Every front design, the seed design and the population are timed alike
   by the verified TOPP (:func:`hybrid5.optim.synthesis.evaluate_cycle`,
   ``evaluation_gridpoints`` uniform gridpoints, refined until the check between gridpoints
   passes) and judged by the numpy kinematic check on the cylinder of their level: the NLP's own
   time is conservative by O(Δ) (docs/synthesis.md), so the cross-check never compares it with
   a TOPP time.
3. **The cross-check.** NSGA-II (Deb et al. 2002, "A fast and elitist multiobjective genetic
   algorithm: NSGA-II", IEEE TEC 6(2), doi:10.1109/4235.996017; pymoo, Blank & Deb 2020) over
   the varied design values and the imposed radius and motor torque (length and first
   frequency are the design's own), seeded with the IPOPT front's anchors and a spread of its
   points (:data:`SEEDED_FRACTION`), each generation's designs
   judged on Dask in chunks; a design that fails the kinematic check has the constraint
   violation (fraction of unreachable samples) + (k_min - smallest inverse condition)+, one
   below ``min_frequency`` (when given) 1 - f_1/f_min. The IPOPT
   front passes when no population point dominates any of its points by more than
   ``tolerance`` (:func:`~hybrid5.optim.synthesis.pareto.domination_margin`).

:func:`write_pareto` writes each front design as a loadable TOML, ``front.csv`` and ``front.nc``
(the table), ``population.csv``, ``summary.json`` and ``pareto.png`` (:func:`plot_front`).
"""

from __future__ import annotations

import contextlib
import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hybrid5.kinematics import Design
from hybrid5.kinematics.errors import DesignError, InvalidInputError
from hybrid5.kinematics.files import atomic_path, json_text
from hybrid5.optim import synthesis as sy
from hybrid5.optim.synthesis import pareto as pf
from hybrid5.optim.synthesis.judge import evaluate

from . import sweep
from .pareto_plot import LABELS, plot_front
from .synthesis.sweeps import CYCLE_SWEEP_GRIDPOINTS

__all__ = ["DEFAULT_LEVELS", "DEFAULT_RADII", "GRID_LEVELS", "ParetoConfig", "ParetoStudy",
           "plot_front", "run_pareto", "write_pareto"]


def _spaced(lo: float, hi: float, n: int) -> tuple[float, ...]:
    return tuple(np.round(np.linspace(lo, hi, n), 6).tolist())


#: Default levels of the radius front (m): from just above the standard cycle's half width
#: (0.1525 m, the least radius that holds it) to beyond what the default box reaches.
DEFAULT_RADII = _spaced(0.16, 0.60, 36)
#: Default levels of each imposed objective of a two-objective front (its unit): radius (m),
#: cap on L1 + L2 (m), arm motors' peak torque (N m; wu2017 has 3.8) and least first frequency
#: (Hz; the free co-design optimum has about 24 Hz at 0.30 m, docs/pareto.md).
DEFAULT_LEVELS = {"workspace_radius": DEFAULT_RADII, "length": _spaced(0.85, 1.25, 32),
                  "motor_torque": _spaced(1.0, 6.0, 21), "first_frequency": _spaced(24.0, 30.0, 7)}
#: Default levels of a three-objective grid (coarser: rows x columns solves).
GRID_LEVELS = {"workspace_radius": _spaced(0.2, 0.5, 7), "length": _spaced(0.9, 1.2, 7),
               "motor_torque": _spaced(1.5, 6.0, 5), "first_frequency": _spaced(24.0, 28.0, 3)}
#: Imposed objectives that are inputs of a population design (a column of NSGA-II's variables);
#: length and first frequency follow from the design values.
POPULATION_INPUTS = ("workspace_radius", "motor_torque")
#: Fraction of NSGA-II's initial population taken from the IPOPT front (anchors and evenly
#: spread points); the rest is uniform random in the box.
SEEDED_FRACTION = 0.5
#: Designs per Dask chunk of the population's evaluation.
EVALUATION_CHUNK = 8

@dataclass(frozen=True)
class ParetoConfig:
    """Everything a front depends on.

    Attributes
    ----------
    objectives : tuple of str
        ``("cycle_time", X)`` or ``("cycle_time", X, Y)`` with X, Y distinct among
        ``workspace_radius``, ``length``, ``motor_torque``, ``first_frequency``
        (:data:`~hybrid5.optim.synthesis.pareto.PARETO_OBJECTIVES`).
    design, workspace, k_min, vary, bounds
        The co-design problem (:class:`hybrid5.studies.synthesis.CycleStudyConfig`); the
        workspace is the seed cylinder (its radius the seed level of a radius front).
    levels : tuple of float or None
        The first imposed objective's levels (its unit); default :data:`DEFAULT_LEVELS`
        (:data:`GRID_LEVELS` with three objectives).
    levels2 : tuple of float or None
        The second imposed objective's levels (three objectives only); default
        :data:`GRID_LEVELS`.
    n_gridpoints : int
        NLP gridpoints per centre (default 40: the front is solved 30+ times).
    evaluation_gridpoints : int
        Uniform gridpoints of the verified TOPP that times every design alike (the front, the
        seed and NSGA-II's final non-dominated designs).
    population_gridpoints : int
        Uniform gridpoints of the verified TOPP inside NSGA-II's loop (cheaper; its final
        feasible designs are re-timed at ``evaluation_gridpoints`` before the check).
    population, generations : int
        NSGA-II's population size and generations (0 generations: no cross-check); the
        initial population holds the IPOPT front's anchors and points, the rest random.
    min_frequency : float or None
        Lowest admissible first natural frequency (Hz) of every front and population design on
        every sample of its cylinder (:class:`hybrid5.optim.synthesis.CycleProblem`'s
        ``min_frequency``); none if None; refused with the objective ``first_frequency``.
    tolerance : float
        Largest admissible domination of an IPOPT point by a population point (relative).
    seed : int
    """

    objectives: tuple[str, ...] = ("cycle_time", "workspace_radius")
    design: str = "wu2017"
    workspace: tuple[float, float, float] = (0.3, 0.2, -0.70)
    k_min: float = 0.3
    vary: tuple[str, ...] = ("R-r", "L1", "L2", "gear")
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    levels: tuple[float, ...] | None = None
    levels2: tuple[float, ...] | None = None
    n_gridpoints: int = 40
    evaluation_gridpoints: int = CYCLE_SWEEP_GRIDPOINTS
    population_gridpoints: int = 60
    population: int = 32
    generations: int = 6
    min_frequency: float | None = None
    tolerance: float = 0.005
    seed: int = 0

    def __post_init__(self):
        objectives = tuple(self.objectives)
        pf.objective_senses(objectives)
        imposed = objectives[1:]
        if (not 2 <= len(objectives) <= 3 or objectives[0] != "cycle_time"
                or "cycle_time" in imposed or len(set(imposed)) != len(imposed)):
            raise InvalidInputError(
                f"objectives = {list(objectives)}: expected cycle_time and one or two distinct "
                f"of {list(pf.IMPOSABLE)} (the epsilon-constraint front imposes them)")
        object.__setattr__(self, "objectives", objectives)
        if "first_frequency" in imposed and self.min_frequency is not None:
            raise InvalidInputError(f"min_frequency = {self.min_frequency!r} Hz with the objective "
                                    "first_frequency: its levels already impose f1; give one")
        if len(imposed) == 2:
            self._set_levels("levels", GRID_LEVELS[imposed[0]])
            self._set_levels("levels2", GRID_LEVELS[imposed[1]])
        elif self.levels2 is not None:
            raise InvalidInputError(f"levels2 = {self.levels2!r}: only with three objectives")
        else:
            self._set_levels("levels", DEFAULT_LEVELS[imposed[0]])
        for key, low in (("population", 4), ("generations", 0), ("seed", 0),
                         ("evaluation_gridpoints", 10), ("population_gridpoints", 10)):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InvalidInputError(f"{key} = {value!r}: expected an integer >= {low}")
        if not (math.isfinite(self.tolerance) and self.tolerance >= 0):
            raise InvalidInputError(f"tolerance = {self.tolerance!r}: must be >= 0")
        object.__setattr__(self, "vary", sy.parse_vary(self.vary))

    def _set_levels(self, key: str, default: tuple[float, ...]) -> None:
        given = getattr(self, key)
        levels = tuple(float(v) for v in (default if given is None else given))
        if len(levels) < 2 or not all(math.isfinite(v) and v > 0 for v in levels):
            raise InvalidInputError(f"{key} = {given!r}: expected >= 2 finite values > 0")
        object.__setattr__(self, key, tuple(sorted(set(levels))))

    @property
    def imposed(self) -> tuple[str, ...]:
        """The imposed objectives (one or two)."""
        return self.objectives[1:]

    @property
    def inputs(self) -> tuple[str, ...]:
        """The imposed objectives that are columns of a population design
        (:data:`POPULATION_INPUTS`)."""
        return tuple(n for n in self.imposed if n in POPULATION_INPUTS)

    def problem(self) -> sy.CycleProblem:
        """The seed co-design problem, validated with the first level of every imposed
        objective too (so that a bad combination fails before any work)."""
        pb = sy.CycleProblem(Design.load(self.design), sy.PrescribedCylinder(*self.workspace),
                             k_min=self.k_min, vary=self.vary, bounds=dict(self.bounds),
                             n_gridpoints=self.n_gridpoints, min_frequency=self.min_frequency)
        first = (self.levels, self.levels2)
        pf.imposed_problem(pb, {n: first[i][0] for i, n in enumerate(self.imposed)})
        return pb

    def seed_level(self, problem: sy.CycleProblem, name: str) -> float:
        """The base design's value of an imposed objective on the seed cylinder (the seed
        cylinder's radius, ``L1 + L2``, the arm motors' peak torque, the least first frequency)."""
        if name == "workspace_radius":
            return problem.workspace.radius
        if name == "motor_torque":
            return float(problem.design.drives.motor_peak_torque[0])
        if name == "first_frequency":
            return pf.first_frequency(problem.design, problem.workspace.samples(1))
        v = problem.base_values
        return v["L1"] + v["L2"]

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "vary": list(self.vary), "objectives": list(self.objectives),
                "levels": list(self.levels),
                "levels2": None if self.levels2 is None else list(self.levels2)}


@dataclass(frozen=True)
class ParetoStudy:
    """A front and its cross-check (:func:`run_pareto`).

    Attributes
    ----------
    config : ParetoConfig
    levels : tuple of FrontPoint
        Every level (grid point) solved, failed ones with their status, in increasing order of
        the imposed levels.
    front : tuple of FrontPoint
        The non-dominated successes, in the same order.
    front_timed : (n,) array
        Each front design's cycle time by the verified TOPP (s).
    seed_point : dict
        The base design at the seed levels: ``cycle_time`` (verified TOPP, s), ``levels`` and
        ``objectives`` (the imposed objectives' values), ``feasible``.
    anchors : dict of str to int
        Index in ``front`` of the best point of each objective.
    population : dict of str to array or None
        NSGA-II's final population: ``X`` (n, n_var), ``F`` (n, k, the objectives in their own
        sense), ``feasible`` (n,), ``gap`` (n,: by how much the IPOPT front dominates each
        feasible design, :func:`~hybrid5.optim.synthesis.pareto.domination_margin` of the front
        over it; NaN where infeasible), ``seeded`` (n,: a row of the initial seeding from the
        front); None without the cross-check.
    margin : (n,) array or None
        :func:`~hybrid5.optim.synthesis.pareto.domination_margin` of each front point
        (timed alike) by the population.
    passed : bool or None
        Every margin <= ``config.tolerance``.
    ipopt_seconds, population_seconds : float
        Wall times of the front (the chains on Dask) and of NSGA-II.
    n_evaluations : int
        Designs the population method judged.
    """

    config: ParetoConfig
    levels: tuple
    front: tuple
    front_timed: np.ndarray
    seed_point: dict[str, Any]
    anchors: dict[str, int]
    population: dict[str, np.ndarray] | None
    margin: np.ndarray | None
    passed: bool | None
    ipopt_seconds: float
    population_seconds: float
    n_evaluations: int

    def front_objectives(self, timed: bool = True) -> np.ndarray:
        """``(n, k)`` the front's objectives (cycle time verified when ``timed``, else the
        NLP's; then the imposed objectives' values at each design)."""
        t = self.front_timed if timed else np.array([p.cycle_time for p in self.front])
        return _objectives(self.front, self.config.imposed, t)

    def gap_summary(self) -> dict[str, float] | None:
        """Median and largest ``gap`` of the feasible population (relative), over all its
        designs and over those not copied from the front."""
        pop = self.population
        if pop is None:
            return None
        out = {}
        for key, mask in (("all", pop["feasible"]), ("unseeded", pop["feasible"] & ~pop["seeded"])):
            g = pop["gap"][mask]
            out.update({f"median_{key}": float(np.median(g)) if g.size else math.nan,
                        f"max_{key}": float(np.max(g)) if g.size else math.nan,
                        f"n_{key}": int(g.size)})
        return out

    def as_dict(self) -> dict[str, Any]:
        pop = self.population
        return {"config": self.config.as_dict(), "n_levels": len(self.levels),
                "n_front": len(self.front), "levels": [p.as_dict() for p in self.levels],
                "front_timed": self.front_timed.tolist(), "seed": self.seed_point,
                "anchors": self.anchors, "ipopt_seconds": self.ipopt_seconds,
                "population_seconds": self.population_seconds,
                "n_evaluations": self.n_evaluations,
                "population_feasible": None if pop is None else int(pop["feasible"].sum()),
                "population_gap": self.gap_summary(),
                "max_margin": None if self.margin is None else float(np.max(self.margin)),
                "passed": self.passed}


def _objectives(points, imposed: tuple[str, ...], times) -> np.ndarray:
    """``(n, 1 + len(imposed))``: ``times`` then each imposed objective of each point."""
    return np.column_stack([np.asarray(times, dtype=float)]
                           + [[p.objective(n) for p in points] for n in imposed])


# --- Dask tasks (module-level, picklable) ------------------------------------------------------


def _spec(config: ParetoConfig) -> dict[str, Any]:
    return {"config": config.as_dict()}


def _config_from(spec: dict) -> ParetoConfig:
    c = dict(spec["config"])
    c["bounds"] = {k: tuple(v) for k, v in c["bounds"].items()}
    for key in ("objectives", "vary", "workspace", "levels", "levels2"):
        c[key] = None if c[key] is None else tuple(c[key])
    return ParetoConfig(**c)


def _chain_task(spec: dict) -> list[pf.FrontPoint]:
    config = _config_from(spec)
    return pf.epsilon_chain(config.problem(), config.imposed[-1], spec["levels"],
                            fixed=spec["fixed"])


def _evaluate_rows(spec: dict) -> dict[str, np.ndarray]:
    """Judge rows ``(design values..., imposed inputs...)`` (:attr:`ParetoConfig.inputs`):
    kinematic check on the row's cylinder, the first frequency where it is an objective or a
    constraint, then the verified cycle time; ``violation`` 0 for a feasible design,
    ``objectives`` ``(n, len(imposed))`` the imposed objectives' values."""
    config = _config_from(spec)
    base = config.problem()
    rows = np.asarray(spec["rows"], dtype=float)
    n_vary = len(base.vary)
    times = np.full(len(rows), np.nan)
    violation = np.zeros(len(rows))
    objectives = np.full((len(rows), len(config.imposed)), np.nan)
    for i, row in enumerate(rows):
        pb = pf.imposed_problem(base, dict(zip(config.inputs, row[n_vary:].tolist(), strict=True)))
        values = dict(zip(pb.vary, row[:n_vary].tolist(), strict=True))
        full = pb.with_base(values)
        known = {"workspace_radius": pb.workspace.radius, "length": full["L1"] + full["L2"],
                 "motor_torque": float(pb.design.drives.motor_peak_torque[0])}
        poses = pb.workspace.samples(1)
        try:
            design = sy.design_with(pb.design, full)
            ev = evaluate(design, poses, pb.k_min)
        except DesignError:
            violation[i] = 2.0
            continue
        if not ev.feasible:
            cond = ev.min_condition if math.isfinite(ev.min_condition) else 0.0
            violation[i] = ev.n_unreachable / len(poses) + max(pb.k_min - cond, 0.0) + 1e-6
            continue
        if pb.min_frequency is not None or "first_frequency" in config.imposed:
            known["first_frequency"] = pf.first_frequency(design, poses)
            if pb.min_frequency is not None and known["first_frequency"] < pb.min_frequency:
                violation[i] = 1.0 - known["first_frequency"] / pb.min_frequency + 1e-6
                continue
        objectives[i] = [known[n] for n in config.imposed]
        res = sy.evaluate_cycle(pb, values, n_gridpoints=spec.get("gridpoints",
                                                                  config.evaluation_gridpoints),
                                poses=poses)
        if res.feasible:
            times[i] = res.cycle_time
        else:
            violation[i] = 1.0
    return {"cycle_time": times, "violation": violation, "objectives": objectives}


def _evaluate(client, config: ParetoConfig, rows: np.ndarray, *,
              gridpoints: int | None = None) -> dict[str, np.ndarray]:
    """:func:`_evaluate_rows` on Dask, in chunks of :data:`EVALUATION_CHUNK`, timed on
    ``gridpoints`` (default ``config.evaluation_gridpoints``)."""
    spec = {**_spec(config), "gridpoints": gridpoints or config.evaluation_gridpoints}
    futures = [client.submit(_evaluate_rows, {**spec, "rows": rows[i:i + EVALUATION_CHUNK]},
                             pure=False) for i in range(0, len(rows), EVALUATION_CHUNK)]
    parts = client.gather(futures)
    return {k: np.concatenate([p[k] for p in parts])
            for k in ("cycle_time", "violation", "objectives")}


# --- the study ---------------------------------------------------------------------------------


def _chains(levels: tuple[float, ...], pivot: float) -> list[list[float]]:
    """The levels split at the one nearest ``pivot``: down from it and up from it (the pivot
    solved in both chains, so each starts from the seed)."""
    levels = np.array(levels)
    k = int(np.argmin(np.abs(levels - pivot)))
    return [c for c in (levels[:k + 1][::-1].tolist(), levels[k:].tolist()) if c]


def _tasks(config: ParetoConfig, pivots: dict[str, float]) -> list[dict[str, Any]]:
    """The chains to solve: along the last imposed objective's levels, split at its pivot, once
    per level of the first (three objectives) or once (two)."""
    name = config.imposed[-1]
    chains = _chains(config.levels2 if len(config.imposed) == 2 else config.levels, pivots[name])
    rows = ([{config.imposed[0]: a} for a in config.levels] if len(config.imposed) == 2
            else [{}])
    return [{"levels": c, "fixed": fixed} for fixed in rows for c in chains]


def _row(config: ParetoConfig, problem: sy.CycleProblem, values, imposed) -> list[float]:
    """A population row: the varied values, then the imposed inputs."""
    return [values[n] for n in problem.vary] + [imposed[n] for n in config.inputs]


def _seeding(F: np.ndarray, senses: np.ndarray, n: int) -> list[int]:
    """Indices of up to ``n`` front points: the anchors (best of each objective), then points
    evenly spread over the front's order."""
    picked = [int(np.argmin(F[:, j] * senses[j])) for j in range(F.shape[1])]
    spread = np.round(np.linspace(0, len(F) - 1, max(n, 1))).astype(int).tolist()
    return list(dict.fromkeys(picked + spread))[:max(n, len(set(picked)))]


def _nsga2(client, config: ParetoConfig, problem: sy.CycleProblem, seeded: np.ndarray):
    """NSGA-II over the population rows (:func:`_row`), timed on
    ``config.population_gridpoints``, its initial population the rows ``seeded`` and random
    rows; its final feasible designs re-timed at ``config.evaluation_gridpoints`` (the front's
    yardstick). Returns the final population (without ``gap``) and the designs judged."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    bounds = problem.bounds
    span = {config.imposed[0]: config.levels, config.imposed[-1]: config.levels2 or config.levels}
    lo = np.array([bounds[n][0] for n in problem.vary] + [min(span[n]) for n in config.inputs])
    hi = np.array([bounds[n][1] for n in problem.vary] + [max(span[n]) for n in config.inputs])
    senses = pf.objective_senses(config.objectives)
    count = [0]

    class _Front(Problem):
        def __init__(self):
            super().__init__(n_var=len(lo), n_obj=len(senses), n_ieq_constr=1, xl=lo, xu=hi)

        def _evaluate(self, x, out, *args, **kwargs):
            res = _evaluate(client, config, np.asarray(x), gridpoints=config.population_gridpoints)
            count[0] += len(x)
            F = np.column_stack([res["cycle_time"], res["objectives"]]) * senses
            # an infeasible design gets a finite placeholder; its violation decides
            out["F"] = np.where(np.isfinite(F), F, 1e3)
            out["G"] = res["violation"][:, None]

    rng = np.random.default_rng(config.seed)
    seeded = np.clip(seeded, lo, hi)
    n_random = max(config.population - len(seeded), 0)
    start = np.vstack([seeded, lo + (hi - lo) * rng.random((n_random, len(lo)))])
    algorithm = NSGA2(pop_size=config.population, sampling=start)
    res = minimize(_Front(), algorithm, ("n_gen", max(config.generations, 1)), seed=config.seed,
                   verbose=False)
    pop = res.pop
    X, G = pop.get("X"), pop.get("G")
    feasible = G[:, 0] <= 0.0
    F = np.full((len(X), len(senses)), np.nan)
    if feasible.any():  # the check compares the front with these times only
        again = _evaluate(client, config, X[feasible])
        F[feasible] = np.column_stack([again["cycle_time"], again["objectives"]])
        count[0] += int(feasible.sum())
        feasible[feasible] = again["violation"] == 0.0
    F[~feasible] = np.nan
    copied = (np.abs(X[:, None, :] - seeded[None, :, :]) <= 1e-12 * (1 + np.abs(X[:, None, :]))
              ).all(axis=2).any(axis=1)
    return {"X": X, "F": F, "feasible": feasible, "seeded": copied}, count[0]


def run_pareto(config: ParetoConfig, *, scheduler: str | None = None,
               n_workers: int | None = 2, progress=None) -> ParetoStudy:
    """The front, its verified times, the seed and NSGA-II's cross-check (module docstring).

    ``progress(message)``, when given, returns a context manager around each stage (the IPOPT
    chains, the verified timing of the front, NSGA-II), as the CLI's ``working`` does.
    """
    phase = progress or (lambda message: contextlib.nullcontext())
    problem = config.problem()
    pivots = {n: config.seed_level(problem, n) for n in config.imposed}
    senses = pf.objective_senses(config.objectives)
    with sweep.dask_client(scheduler, n_workers=n_workers) as client:
        began = time.perf_counter()
        tasks = _tasks(config, pivots)
        with phase(f"pareto: {len(tasks)} warm-started IPOPT chains over the levels of "
                   f"{', '.join(config.imposed)}, on Dask"):
            futures = [client.submit(_chain_task, {**_spec(config), **task}, pure=False)
                       for task in tasks]
            chains = client.gather(futures)
        solved: dict[tuple, pf.FrontPoint] = {}
        for chain in chains:
            for p in chain:
                key = tuple(p.imposed[n] for n in config.imposed)
                if key not in solved or (not solved[key].success and p.success):
                    solved[key] = p
        ipopt_seconds = time.perf_counter() - began
        levels = tuple(solved[k] for k in sorted(solved))
        ok = [p for p in levels if p.success]
        F = _objectives(ok, config.imposed, [p.cycle_time for p in ok])
        front = tuple(p for p, keep in zip(ok, pf.non_dominated(F, senses), strict=True) if keep)
        rows = np.array([_row(config, problem, p.values, p.imposed) for p in front]
                        + [_row(config, problem, problem.base_values, pivots)])
        with phase(f"pareto: the verified cycle time of {len(front)} front designs and the seed"):
            timed = _evaluate(client, config, rows)
        population, margin, passed, pop_seconds, n_eval = None, None, None, 0.0, 0
        if config.generations and front:
            began = time.perf_counter()
            F_front = _objectives(front, config.imposed, [p.cycle_time for p in front])
            picked = _seeding(F_front, senses, int(SEEDED_FRACTION * config.population))
            with phase(f"pareto: NSGA-II cross-check, {config.population} designs x "
                       f"{config.generations} generations"):
                population, n_eval = _nsga2(client, config, problem, rows[picked])
            pop_seconds = time.perf_counter() - began
    front_timed = timed["cycle_time"][:-1]
    seed_point = {"design": problem.design.name, "levels": pivots,
                  "objectives": dict(zip(config.imposed, timed["objectives"][-1].tolist(),
                                         strict=True)),
                  "cycle_time": float(timed["cycle_time"][-1]),
                  "feasible": bool(timed["violation"][-1] == 0.0)}
    study = ParetoStudy(config, levels, front, front_timed, seed_point, {}, population, None,
                        None, ipopt_seconds, pop_seconds, n_eval)
    anchors = {}
    if front:
        G = study.front_objectives(timed=False) * senses
        anchors = {nm: int(np.argmin(G[:, j])) for j, nm in enumerate(config.objectives)}
    if population is not None:
        F_front = study.front_objectives()
        margin = pf.domination_margin(F_front, population["F"], senses)
        passed = bool(np.nanmax(margin) <= config.tolerance)
        gap = np.full(len(population["F"]), np.nan)
        ok = population["feasible"]
        gap[ok] = pf.domination_margin(population["F"][ok], F_front, senses)
        population = {**population, "gap": gap}
    return ParetoStudy(config, levels, front, front_timed, seed_point, anchors, population,
                       margin, passed, ipopt_seconds, pop_seconds, n_eval)


# --- files -------------------------------------------------------------------------------------


def _front_table(study: ParetoStudy):
    """The front as an xarray Dataset (dimension ``point``)."""
    import xarray as xr

    cfg = study.config
    front = study.front
    units = {k: u for k, (_, u) in pf.PARETO_OBJECTIVES.items()}
    data = {"cycle_time_nlp": ("point", [p.cycle_time for p in front], {"units": "s"}),
            "cycle_time": ("point", study.front_timed, {"units": "s", "long_name":
                                                        "verified TOPP cycle time"})}
    for n in cfg.imposed:
        data[f"level_{n}"] = ("point", [p.imposed[n] for p in front],
                              {"units": units[n], "long_name": f"imposed level of {n}"})
    for n in pf.IMPOSABLE:
        data[n] = ("point", [p.objective(n) for p in front], {"units": units[n], "long_name":
                                                               LABELS[n]})
    data.update({"iterations": ("point", [p.iterations for p in front]),
                 "warm": ("point", [int(p.warm) for p in front]),
                 "active": ("point", ["; ".join(p.active) for p in front])})
    for n in cfg.vary:
        data[n] = ("point", [p.values[n] for p in front], {"units": "-" if n == "gear" else "m"})
    if study.margin is not None:
        data["dominated_by"] = ("point", study.margin, {"units": "-", "long_name":
                                                       "largest domination by NSGA-II"})
    return xr.Dataset(data, attrs={"objectives": ",".join(cfg.objectives), "design": cfg.design})


def write_pareto(study: ParetoStudy, out_dir: str | Path, *, write) -> dict[str, Path]:
    """Write ``designs/front-NN.toml`` (each front design, loadable by ``Design.load``, with its
    level's motor torque), ``front.csv``, ``front.nc``, ``population.csv``, ``summary.json`` and
    ``pareto.png`` with ``write(path, text)`` (atomic); return the main paths."""
    out_dir = Path(out_dir)
    (out_dir / "designs").mkdir(parents=True, exist_ok=True)
    problem = study.config.problem()
    for i, p in enumerate(study.front):
        design = sy.design_with(pf.imposed_problem(problem, p.imposed).design, p.values,
                                name=f"{problem.design.name}-pareto-{i:02d}")
        write(out_dir / "designs" / f"front-{i:02d}.toml", design.to_toml())
    ds = _front_table(study)
    frame = ds.to_dataframe()
    paths = {"front_csv": write(out_dir / "front.csv", frame.to_csv(index_label="point"))}
    with atomic_path(out_dir / "front.nc") as tmp:
        ds.to_netcdf(tmp)
    paths["front_nc"] = out_dir / "front.nc"
    pop = study.population
    if pop is not None:
        cfg = study.config
        header = [*cfg.vary, *(f"level_{n}" for n in cfg.inputs), *cfg.objectives, "feasible",
                  "gap", "seeded"]
        lines = [",".join(header)] + [
            ",".join(f"{v:.9g}" for v in (*x, *f)) + f",{int(ok)},{g:.6g},{int(c)}"
            for x, f, ok, g, c in zip(pop["X"], pop["F"], pop["feasible"], pop["gap"],
                                      pop["seeded"], strict=True)]
        paths["population"] = write(out_dir / "population.csv", "\n".join(lines) + "\n")
    paths["summary"] = write(out_dir / "summary.json", json_text(study.as_dict()))
    paths["plot"] = plot_front(study, out_dir / "pareto.png")
    return paths
