r"""Pareto fronts of the co-design on Dask: the epsilon-constraint IPOPT front, checked by NSGA-II.

:func:`run_pareto` of a :class:`ParetoConfig`:

1. **The IPOPT front.** The levels of the imposed objective (the prescribed cylinder's radius, or
   a cap on :math:`L_1 + L_2`) are split at the seed's level into two chains, outward in both
   directions, each solved on a Dask worker by
   :func:`hybrid5.optim.synthesis.pareto.epsilon_chain` (each level warm-started from its
   neighbour's primal and dual solution). The dominated and failed levels are dropped
   (:func:`~hybrid5.optim.synthesis.pareto.non_dominated`).
2. **The same yardstick.** Every front design, the seed design and the population are timed alike
   by the verified TOPP (:func:`hybrid5.optim.synthesis.evaluate_cycle`,
   ``evaluation_gridpoints`` uniform gridpoints, refined until the check between gridpoints
   passes) and judged by the numpy kinematic check on the cylinder of their level: the NLP's own
   time is conservative by O(Δ) (docs/synthesis.md), so the cross-check never compares it with
   a TOPP time.
3. **The cross-check.** NSGA-II (Deb et al. 2002, "A fast and elitist multiobjective genetic
   algorithm: NSGA-II", IEEE TEC 6(2), doi:10.1109/4235.996017; pymoo, Blank & Deb 2020) over
   the varied design values and the imposed objective's value, each generation's designs
   judged on Dask in chunks; a design that fails the kinematic check has the constraint
   violation (fraction of unreachable samples) + (k_min - smallest inverse condition)+, one
   below ``min_frequency`` (when given) 1 - f_1/f_min. The IPOPT
   front passes when no population point dominates any of its points by more than
   ``tolerance`` (:func:`~hybrid5.optim.synthesis.pareto.domination_margin`).

:func:`write_pareto` writes each front design as a loadable TOML, ``front.csv`` and ``front.nc``
(the table), ``population.csv``, ``summary.json`` and ``pareto.png`` (:func:`plot_front`).
"""

from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.errors import DesignError, InvalidInputError
from hybrid5.kinematics.files import atomic_path, json_text
from hybrid5.kinematics.stiffness import Stiffness
from hybrid5.optim import synthesis as sy
from hybrid5.optim.synthesis import pareto as pf
from hybrid5.optim.synthesis.judge import evaluate

from . import sweep
from .synthesis.sweeps import CYCLE_SWEEP_GRIDPOINTS

__all__ = ["DEFAULT_RADII", "ParetoConfig", "ParetoStudy", "plot_front", "run_pareto",
           "write_pareto"]

#: Default levels of the radius front (m): from just above the standard cycle's half width
#: (0.1525 m, the least radius that holds it) to beyond what the default box reaches.
DEFAULT_RADII = tuple(np.round(np.linspace(0.16, 0.60, 36), 6).tolist())
#: Designs per Dask chunk of the population's evaluation.
EVALUATION_CHUNK = 8


@dataclass(frozen=True)
class ParetoConfig:
    """Everything a front depends on.

    Attributes
    ----------
    objectives : tuple of str
        ``("cycle_time", X)`` with X ``workspace_radius`` or ``length``
        (:data:`~hybrid5.optim.synthesis.pareto.PARETO_OBJECTIVES`).
    design, workspace, k_min, vary, bounds
        The co-design problem (:class:`hybrid5.studies.synthesis.CycleStudyConfig`); the
        workspace is the seed cylinder (its radius the seed level of a radius front).
    levels : tuple of float or None
        The imposed objective's levels (m); default :data:`DEFAULT_RADII` for the radius, 32
        caps from 0.85 to 1.25 m for the length.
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
        initial population holds the IPOPT front's anchors, the rest random.
    min_frequency : float or None
        Lowest admissible first natural frequency (Hz) of every front and population design on
        every sample of its cylinder (:class:`hybrid5.optim.synthesis.CycleProblem`'s
        ``min_frequency``); none if None.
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
        if len(objectives) != 2 or objectives[0] != "cycle_time" or objectives[1] == "cycle_time":
            raise InvalidInputError(
                f"objectives = {list(objectives)}: expected cycle_time and one of "
                f"{[k for k in pf.PARETO_OBJECTIVES if k != 'cycle_time']} (the epsilon-constraint "
                "front imposes the second; three or more objectives are not implemented)")
        object.__setattr__(self, "objectives", objectives)
        if self.levels is None:
            default = (DEFAULT_RADII if objectives[1] == "workspace_radius"
                       else tuple(np.round(np.linspace(0.85, 1.25, 32), 6).tolist()))
            object.__setattr__(self, "levels", default)
        levels = tuple(float(v) for v in self.levels)
        if len(levels) < 2 or not all(math.isfinite(v) and v > 0 for v in levels):
            raise InvalidInputError(f"levels = {self.levels!r}: expected >= 2 finite values > 0 (m)")
        object.__setattr__(self, "levels", tuple(sorted(set(levels))))
        for key, low in (("population", 4), ("generations", 0), ("seed", 0),
                         ("evaluation_gridpoints", 10), ("population_gridpoints", 10)):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int) or value < low:
                raise InvalidInputError(f"{key} = {value!r}: expected an integer >= {low}")
        if not (math.isfinite(self.tolerance) and self.tolerance >= 0):
            raise InvalidInputError(f"tolerance = {self.tolerance!r}: must be >= 0")
        object.__setattr__(self, "vary", sy.parse_vary(self.vary))

    @property
    def imposed(self) -> str:
        return self.objectives[1]

    def problem(self) -> sy.CycleProblem:
        """The seed co-design problem (validated)."""
        return sy.CycleProblem(Design.load(self.design), sy.PrescribedCylinder(*self.workspace),
                               k_min=self.k_min, vary=self.vary, bounds=dict(self.bounds),
                               n_gridpoints=self.n_gridpoints, min_frequency=self.min_frequency)

    def seed_level(self, problem: sy.CycleProblem) -> float:
        """The seed's level: the seed cylinder's radius, or the base design's ``L1 + L2``."""
        if self.imposed == "workspace_radius":
            return problem.workspace.radius
        v = problem.base_values
        return v["L1"] + v["L2"]

    def as_dict(self) -> dict[str, Any]:
        return {**asdict(self), "vary": list(self.vary), "objectives": list(self.objectives),
                "levels": list(self.levels)}


@dataclass(frozen=True)
class ParetoStudy:
    """A front and its cross-check (:func:`run_pareto`).

    Attributes
    ----------
    config : ParetoConfig
    levels : tuple of FrontPoint
        Every level solved (failed ones with their status), in increasing order.
    front : tuple of FrontPoint
        The non-dominated successes, in increasing order of the level.
    front_timed : (n,) array
        Each front design's cycle time by the verified TOPP (s).
    seed_point : dict
        The base design at the seed level: ``cycle_time`` (verified TOPP, s), ``level``,
        ``feasible``.
    anchors : dict of str to int
        Index in ``front`` of the best point of each objective.
    population : dict of str to array or None
        NSGA-II's final population: ``X`` (n, n_var), ``F`` (n, 2, the objectives in their own
        sense), ``feasible`` (n,); None without the cross-check.
    margin : (n,) array or None
        :func:`~hybrid5.optim.synthesis.pareto.domination_margin` of each front point
        (timed alike) by the population.
    passed : bool or None
        Every margin <= ``config.tolerance``.
    ipopt_seconds, population_seconds : float
        Wall times of the front (both chains on Dask) and of NSGA-II.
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
        """``(n, 2)`` the front's objectives (cycle time verified when ``timed``, else the NLP's)."""
        t = self.front_timed if timed else np.array([p.cycle_time for p in self.front])
        return np.column_stack([t, [p.objective(self.config.imposed) for p in self.front]])

    def as_dict(self) -> dict[str, Any]:
        pop = self.population
        return {"config": self.config.as_dict(), "n_levels": len(self.levels),
                "n_front": len(self.front), "levels": [p.as_dict() for p in self.levels],
                "front_timed": self.front_timed.tolist(), "seed": self.seed_point,
                "anchors": self.anchors, "ipopt_seconds": self.ipopt_seconds,
                "population_seconds": self.population_seconds,
                "n_evaluations": self.n_evaluations,
                "population_feasible": None if pop is None else int(pop["feasible"].sum()),
                "max_margin": None if self.margin is None else float(np.max(self.margin)),
                "passed": self.passed}


# --- Dask tasks (module-level, picklable) ------------------------------------------------------


def _spec(config: ParetoConfig) -> dict[str, Any]:
    return {"config": config.as_dict()}


def _config_from(spec: dict) -> ParetoConfig:
    c = dict(spec["config"])
    c["bounds"] = {k: tuple(v) for k, v in c["bounds"].items()}
    for key in ("objectives", "vary", "workspace", "levels"):
        c[key] = tuple(c[key])
    return ParetoConfig(**c)


def _chain_task(spec: dict) -> list[pf.FrontPoint]:
    config = _config_from(spec)
    return pf.epsilon_chain(config.problem(), config.imposed, spec["levels"])


def _evaluate_rows(spec: dict) -> dict[str, np.ndarray]:
    """Judge rows ``(design values..., level)``: kinematic check on the level's cylinder, then the
    verified cycle time; ``violation`` 0 for a kinematically feasible design."""
    config = _config_from(spec)
    base = config.problem()
    rows = np.asarray(spec["rows"], dtype=float)
    times = np.full(len(rows), np.nan)
    violation = np.zeros(len(rows))
    for i, row in enumerate(rows):
        pb = pf.level_problem(base, config.imposed, row[-1])
        values = dict(zip(pb.vary, row[:-1].tolist(), strict=True))
        full = pb.with_base(values)
        if config.imposed == "length" and full["L1"] + full["L2"] > row[-1] + 1e-12:
            violation[i] = full["L1"] + full["L2"] - row[-1]
            continue
        poses = pb.workspace.samples(1)
        try:
            ev = evaluate(sy.design_with(pb.design, full), poses, pb.k_min)
        except DesignError:
            violation[i] = 2.0
            continue
        if not ev.feasible:
            cond = ev.min_condition if math.isfinite(ev.min_condition) else 0.0
            violation[i] = ev.n_unreachable / len(poses) + max(pb.k_min - cond, 0.0) + 1e-6
            continue
        if pb.min_frequency is not None:
            robot = Robot(sy.design_with(pb.design, full))
            f1 = float(Stiffness(robot).frequencies(robot.ik(poses))[:, 0].min())
            if f1 < pb.min_frequency:
                violation[i] = 1.0 - f1 / pb.min_frequency + 1e-6
                continue
        res = sy.evaluate_cycle(pb, values, n_gridpoints=spec.get("gridpoints",
                                                                  config.evaluation_gridpoints),
                                poses=poses)
        if res.feasible:
            times[i] = res.cycle_time
        else:
            violation[i] = 1.0
    return {"cycle_time": times, "violation": violation}


def _evaluate(client, config: ParetoConfig, rows: np.ndarray, *,
              gridpoints: int | None = None) -> dict[str, np.ndarray]:
    """:func:`_evaluate_rows` on Dask, in chunks of :data:`EVALUATION_CHUNK`, timed on
    ``gridpoints`` (default ``config.evaluation_gridpoints``)."""
    spec = {**_spec(config), "gridpoints": gridpoints or config.evaluation_gridpoints}
    futures = [client.submit(_evaluate_rows, {**spec, "rows": rows[i:i + EVALUATION_CHUNK]},
                             pure=False) for i in range(0, len(rows), EVALUATION_CHUNK)]
    parts = client.gather(futures)
    return {k: np.concatenate([p[k] for p in parts]) for k in ("cycle_time", "violation")}


# --- the study ---------------------------------------------------------------------------------


def _chains(config: ParetoConfig, pivot: float) -> list[list[float]]:
    """The levels split at the one nearest ``pivot``: down from it and up from it (the pivot
    solved in both chains, so each starts from the seed)."""
    levels = np.array(config.levels)
    k = int(np.argmin(np.abs(levels - pivot)))
    down = levels[:k + 1][::-1].tolist()
    up = levels[k:].tolist()
    return [c for c in (down, up) if c]


def _nsga2(client, config: ParetoConfig, problem: sy.CycleProblem, level_range,
           anchors: np.ndarray):
    """NSGA-II over (varied values, level), timed on ``config.population_gridpoints``, its
    initial population the rows ``anchors`` and random rows; its final feasible designs
    re-timed at ``config.evaluation_gridpoints`` (the front's yardstick). Returns the
    final population and the number of designs judged."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.optimize import minimize

    bounds = problem.bounds
    lo = np.array([bounds[n][0] for n in problem.vary] + [level_range[0]])
    hi = np.array([bounds[n][1] for n in problem.vary] + [level_range[1]])
    senses = pf.objective_senses(config.objectives)
    count = [0]

    class _Front(Problem):
        def __init__(self):
            super().__init__(n_var=len(lo), n_obj=2, n_ieq_constr=1, xl=lo, xu=hi)

        def _evaluate(self, x, out, *args, **kwargs):
            res = _evaluate(client, config, np.asarray(x), gridpoints=config.population_gridpoints)
            count[0] += len(x)
            t = np.where(np.isfinite(res["cycle_time"]), res["cycle_time"], 10.0)
            out["F"] = np.column_stack([t, senses[1] * _imposed_value(config, problem, x)])
            out["G"] = res["violation"][:, None]

    rng = np.random.default_rng(config.seed)
    n_random = max(config.population - len(anchors), 0)
    start = np.vstack([np.clip(anchors, lo, hi), lo + (hi - lo) * rng.random((n_random, len(lo)))])
    algorithm = NSGA2(pop_size=config.population, sampling=start)
    res = minimize(_Front(), algorithm, ("n_gen", max(config.generations, 1)), seed=config.seed,
                   verbose=False)
    pop = res.pop
    X, F, G = pop.get("X"), pop.get("F"), pop.get("G")
    feasible = G[:, 0] <= 0.0
    F = F * senses
    if feasible.any():  # the check compares the front with these times only
        again = _evaluate(client, config, X[feasible])
        F[feasible, 0] = again["cycle_time"]
        feasible[feasible] = again["violation"] == 0.0
        count[0] += int(feasible.sum())
    F[~feasible] = np.nan
    return {"X": X, "F": F, "feasible": feasible}, count[0]


def _imposed_value(config: ParetoConfig, problem: sy.CycleProblem, x: np.ndarray) -> np.ndarray:
    """The imposed objective of rows ``(values..., level)``: the radius is the level itself; the
    length is the design's ``L1 + L2`` (the level is then only its cap)."""
    x = np.atleast_2d(x)
    if config.imposed == "workspace_radius":
        return x[:, -1]
    base = problem.base_values
    cols = {n: x[:, i] for i, n in enumerate(problem.vary)}
    return cols.get("L1", base["L1"]) + cols.get("L2", base["L2"])


def run_pareto(config: ParetoConfig, *, scheduler: str | None = None,
               n_workers: int | None = 2) -> ParetoStudy:
    """The front, its verified times, the seed and NSGA-II's cross-check (module docstring)."""
    problem = config.problem()
    pivot = config.seed_level(problem)
    senses = pf.objective_senses(config.objectives)
    with sweep.dask_client(scheduler, n_workers=n_workers) as client:
        began = time.perf_counter()
        spec = _spec(config)
        futures = [client.submit(_chain_task, {**spec, "levels": chain}, pure=False)
                   for chain in _chains(config, pivot)]
        solved: dict[float, pf.FrontPoint] = {}
        for chain in client.gather(futures):
            for p in chain:
                if p.level not in solved or (not solved[p.level].success and p.success):
                    solved[p.level] = p
        ipopt_seconds = time.perf_counter() - began
        levels = tuple(solved[k] for k in sorted(solved))
        ok = [p for p in levels if p.success]
        F = np.array([[p.cycle_time, p.objective(config.imposed)] for p in ok]).reshape(-1, 2)
        front = tuple(p for p, keep in zip(ok, pf.non_dominated(F, senses), strict=True) if keep)
        rows = np.array([[p.values[n] for n in problem.vary] + [p.level] for p in front]
                        + [[problem.base_values[n] for n in problem.vary] + [pivot]])
        timed = _evaluate(client, config, rows)
        population, margin, passed, pop_seconds, n_eval = None, None, None, 0.0, 0
        if config.generations and front:
            began = time.perf_counter()
            F_front = np.array([[p.cycle_time, p.objective(config.imposed)] for p in front])
            ends = sorted({int(np.argmin(F_front[:, j] * senses[j])) for j in range(2)})
            population, n_eval = _nsga2(client, config, problem,
                                        (min(config.levels), max(config.levels)), rows[ends])
            pop_seconds = time.perf_counter() - began
    front_timed = timed["cycle_time"][:-1]
    seed_point = {"design": problem.design.name, "level": pivot,
                  "cycle_time": float(timed["cycle_time"][-1]),
                  "feasible": bool(timed["violation"][-1] == 0.0)}
    study = ParetoStudy(config, levels, front, front_timed, seed_point, {}, population, None,
                        None, ipopt_seconds, pop_seconds, n_eval)
    anchors = {}
    if front:
        G = study.front_objectives(timed=False) * senses
        anchors = {nm: int(np.argmin(G[:, j])) for j, nm in enumerate(config.objectives)}
    if population is not None:
        margin = pf.domination_margin(study.front_objectives(), population["F"], senses)
        passed = bool(np.nanmax(margin) <= config.tolerance)
    return ParetoStudy(config, levels, front, front_timed, seed_point, anchors, population,
                       margin, passed, ipopt_seconds, pop_seconds, n_eval)


# --- files -------------------------------------------------------------------------------------


def _front_table(study: ParetoStudy):
    """The front as an xarray Dataset (dimension ``point``)."""
    import xarray as xr

    vary = study.config.vary
    front = study.front
    base = study.config.problem()
    data = {"level": ("point", [p.level for p in front], {"units": "m"}),
            "cycle_time_nlp": ("point", [p.cycle_time for p in front], {"units": "s"}),
            "cycle_time": ("point", study.front_timed, {"units": "s", "long_name":
                                                        "verified TOPP cycle time"}),
            "workspace_radius": ("point", [p.radius for p in front], {"units": "m"}),
            "length": ("point", [p.length for p in front], {"units": "m"}),
            "iterations": ("point", [p.iterations for p in front]),
            "warm": ("point", [int(p.warm) for p in front]),
            "first_frequency": ("point", [_first_frequency(study.config, base, p) for p in front],
                                {"units": "Hz", "long_name": "lowest first natural frequency on "
                                 "the cylinder's samples"}),
            "active": ("point", ["; ".join(p.active) for p in front])}
    for n in vary:
        data[n] = ("point", [p.values[n] for p in front], {"units": "-" if n == "gear" else "m"})
    if study.margin is not None:
        data["dominated_by"] = ("point", study.margin, {"units": "-", "long_name":
                                                       "largest domination by NSGA-II"})
    return xr.Dataset(data, attrs={"objectives": ",".join(study.config.objectives),
                                   "design": study.config.design})


def _first_frequency(config: ParetoConfig, base: sy.CycleProblem, point: pf.FrontPoint) -> float:
    """Lowest first natural frequency (Hz) of a front design on its level's samples."""
    pb = pf.level_problem(base, config.imposed, point.level)
    robot = Robot(sy.design_with(pb.design, pb.with_base(point.values)))
    return float(Stiffness(robot).frequencies(robot.ik(pb.workspace.samples(1)))[:, 0].min())


def write_pareto(study: ParetoStudy, out_dir: str | Path, *, write) -> dict[str, Path]:
    """Write ``designs/front-NN.toml`` (each front design, loadable by ``Design.load``),
    ``front.csv``, ``front.nc``, ``population.csv``, ``summary.json`` and ``pareto.png`` with
    ``write(path, text)`` (atomic); return the main paths."""
    out_dir = Path(out_dir)
    (out_dir / "designs").mkdir(parents=True, exist_ok=True)
    problem = study.config.problem()
    for i, p in enumerate(study.front):
        design = sy.design_with(problem.design, p.values,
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
        header = [*study.config.vary, "level", "cycle_time", study.config.imposed, "feasible"]
        lines = [",".join(header)] + [
            ",".join(f"{v:.9g}" for v in (*x, *f)) + f",{int(ok)}"
            for x, f, ok in zip(pop["X"], pop["F"], pop["feasible"], strict=True)]
        paths["population"] = write(out_dir / "population.csv", "\n".join(lines) + "\n")
    paths["summary"] = write(out_dir / "summary.json", json_text(study.as_dict()))
    paths["plot"] = plot_front(study, out_dir / "pareto.png")
    return paths


def plot_front(study: ParetoStudy, path: str | Path) -> Path:
    """Cycle time against the imposed objective: the IPOPT front (NLP and verified times), the
    NSGA-II population, the seed design and the two anchors."""
    import matplotlib

    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    cfg = study.config
    label = {"workspace_radius": "prescribed-cylinder radius (m)", "length": "L1 + L2 (m)"}
    fig = Figure(figsize=(9.5, 5.2))
    ax = fig.add_subplot(1, 1, 1)
    pop = study.population
    if pop is not None:
        ok = pop["feasible"]
        ax.plot(pop["F"][ok, 1], 1e3 * pop["F"][ok, 0], "o", ms=4, color="0.6",
                label=f"NSGA-II final population ({int(ok.sum())} feasible)")
    if study.front:
        F = study.front_objectives(timed=True)
        N = study.front_objectives(timed=False)
        ax.plot(N[:, 1], 1e3 * N[:, 0], "-", color="tab:blue", lw=1.2,
                label=f"IPOPT front, NLP time ({len(study.front)} designs)")
        ax.plot(F[:, 1], 1e3 * F[:, 0], "s", ms=4, mfc="none", color="tab:blue",
                label="IPOPT front, verified TOPP time")
        for name, i in study.anchors.items():
            ax.plot(F[i, 1], 1e3 * F[i, 0], "D", ms=10, mfc="none", mew=2, color="tab:red")
            ax.annotate(f"anchor: best {name.replace('_', ' ')}", (F[i, 1], 1e3 * F[i, 0]),
                        textcoords="offset points", xytext=(8, -14), fontsize=8, color="tab:red")
    seed = study.seed_point
    if math.isfinite(seed["cycle_time"]):
        ax.plot(seed["level"], 1e3 * seed["cycle_time"], "*", ms=14, color="tab:green",
                label=f"seed design {seed['design']} (verified TOPP)")
    ax.set_xlabel(label[cfg.imposed])
    ax.set_ylabel("standard-cycle time (ms)")
    verdict = "" if study.passed is None else (
        f"; no IPOPT point dominated by > {100 * cfg.tolerance:g} % "
        if study.passed else f"; some IPOPT point dominated by > {100 * cfg.tolerance:g} %")
    held = "" if cfg.min_frequency is None else f", every f1 >= {cfg.min_frequency:g} Hz"
    ax.set_title(f"Co-design front: cycle time vs {label[cfg.imposed]}{held}{verdict}",
                 fontsize=10)
    ax.grid(alpha=0.3)
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), fontsize=8)
    fig.tight_layout()
    path = Path(path)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    return path
