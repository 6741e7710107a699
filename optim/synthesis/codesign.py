r"""The cycle (co-design) NLP: the design and the TOPP transcription of the standard cycle as one
CasADi/IPOPT problem (:class:`CycleNLP`, :func:`solve_cycle`).

The optimum's time is re-checked with the verified TOPP of :mod:`hybrid5.optim.cycle`
(``cycle_check``), which also gives the NLP its starting path speeds.
"""

from __future__ import annotations

import hashlib
import math
import os
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np

from hybrid5.kinematics.compiled import cached_library, compile_enabled
from hybrid5.kinematics.design import Design
from hybrid5.kinematics.dynamics import DESIGN_PATH_VALUES
from hybrid5.kinematics.errors import DesignError, InvalidInputError

from ..cycle import CycleTimer
from ..status import InfeasibleError, SolverError, SolveResult, check_status
from ..topp import make_grid
from .constraints import (
    coefficient_blocks,
    cycle_coefficient_function,
    cycle_rows,
    frequency_block,
    one_sided_samples,
)
from .judge import evaluate
from .multipliers import ACTIVE_TOL, Multipliers, Price, row_prices
from .nlp import IPOPT_OPTIONS, SynthesisNLP, default_start, solve_ipopt
from .problems import CycleProblem, KinematicProblem
from .space import design_with

__all__ = [
    "BINDING_TOL",
    "COMPILE_GRIDPOINTS",
    "CYCLE_IPOPT_OPTIONS",
    "CYCLE_THREADS",
    "SD_MIN",
    "CycleNLP",
    "CycleResult",
    "default_cycle_start",
    "solve_cycle",
]

#: Lower bound on the path speed at interior gridpoints (m/s): keeps every interval time finite.
SD_MIN = 1e-6
#: Threads that evaluate the cycle NLP's gridpoint rows (and their derivatives) in parallel.
CYCLE_THREADS = 2
#: Gridpoints (all centres) from which :class:`CycleNLP` compiles its functions by default: the
#: default problem's 2 x 60, where one uncompiled solve costs about as much CPU time as the
#: build (~6 s, once per problem and machine; docs/synthesis.md, "Speed").
COMPILE_GRIDPOINTS = 120
#: A TOPP row within this fraction of its limit counts as binding.
BINDING_TOL = 1e-4
#: IPOPT options of the cycle NLP (the objective is a time of about 0.4 s). An L-BFGS history
#: of 12 pairs (IPOPT's default 6) takes the wu2017 co-design problem from 76 to 45 iterations;
#: longer histories save a few more iterations but cost more in IPOPT's own back-solves.
CYCLE_IPOPT_OPTIONS = {**IPOPT_OPTIONS, "ipopt.tol": 1e-8, "ipopt.max_iter": 500,
                       "ipopt.hessian_approximation": "limited-memory",
                       "ipopt.limited_memory_max_history": 12}
#: The same for a warm start from a neighbouring problem's primal and dual solution (the
#: epsilon-constraint chains of :mod:`.pareto`): IPOPT keeps the given point and multipliers
#: (``warm_start_init_point``) and starts with a small barrier parameter instead of pushing
#: the point back into the interior.
CYCLE_WARM_OPTIONS = {**CYCLE_IPOPT_OPTIONS, "ipopt.warm_start_init_point": "yes",
                      "ipopt.mu_init": 1e-6, "ipopt.warm_start_bound_push": 1e-9,
                      "ipopt.warm_start_mult_bound_push": 1e-9,
                      "ipopt.warm_start_slack_bound_push": 1e-9}


@dataclass
class CycleResult(SolveResult):
    """Outcome of one cycle-synthesis solve.

    Attributes
    ----------
    problem : CycleProblem
    values : dict of str to float
        Every design variable at the optimum (varied or not).
    design : Design
        The complete optimal design.
    cycle_time : float
        The NLP's objective: mean standard-cycle time over the centres (s).
    cycle_times : list of float
        Per centre (s), A -> B and back.
    profiles : list of (s, sd) arrays
        The NLP's grid (m) and path speed (m/s) per centre.
    binding : dict of str to int
        Intervals (all centres) on which each TOPP limit binds (row within ``BINDING_TOL``).
    active : list of str
        Kinematic constraints and variable bounds that bind (as in ``SynthesisResult``).
    min_condition : float
    min_margin : dict of str to float
    start : dict of str to float
    start_cycle_time : float
        The NLP's objective at the starting point (the start design's time on the NLP grid).
    multipliers : Multipliers
        Every bound, constraint and motion limit with its price in s (:mod:`.multipliers`).
    """

    problem: CycleProblem | None = None
    values: dict[str, float] = field(default_factory=dict)
    design: Design | None = None
    cycle_time: float = math.nan
    cycle_times: list[float] = field(default_factory=list)
    profiles: list[tuple[np.ndarray, np.ndarray]] = field(default_factory=list)
    binding: dict[str, int] = field(default_factory=dict)
    active: list[str] = field(default_factory=list)
    min_condition: float = math.nan
    min_margin: dict[str, float] = field(default_factory=dict)
    start: dict[str, float] = field(default_factory=dict)
    start_cycle_time: float = math.nan
    multipliers: Multipliers | None = None

    def summary(self) -> dict[str, Any]:
        """JSON-ready summary: objective, binding limits, constraints, status, times."""
        return {"status": self.status.value, "success": self.success, "message": self.message,
                "cycle_time": self.cycle_time, "cycle_times": self.cycle_times,
                "values": self.values, "binding": self.binding, "active": self.active,
                "min_condition": self.min_condition, "min_margin": self.min_margin,
                "start": self.start, "start_cycle_time": self.start_cycle_time,
                "multipliers": self.multipliers.as_dict() if self.multipliers else None,
                "solver": self.stats.solver, "iterations": self.stats.iterations,
                "times": self.stats.times, "total_time": self.stats.total_time,
                "problem": self.problem.as_dict() if self.problem else None}


def _guess_profiles(design_values: Mapping[str, float], problem: CycleProblem,
                    grids: list[np.ndarray]) -> list[np.ndarray]:
    """Path speeds on each NLP grid for the starting design: the TOPP-RA optimum of the same
    transcription (:class:`~hybrid5.optim.cycle.CycleTimer` on the same grid, no refinement),
    or, where the start cannot follow the path, a slow half-sine."""
    try:
        timer = CycleTimer(design_with(problem.design, design_values))
    except DesignError:
        timer = None
    out = []
    for centre, s in zip(problem.centres, grids, strict=True):
        sd = None
        if timer is not None:
            try:
                res = timer.time(centre, gridpoints=s, refine=False, warn=False).result
                sd = np.interp(s, res.s, res.sd)
            except (InfeasibleError, SolverError):
                pass
        if sd is None:
            sd = 0.2 * np.sin(math.pi * s / s[-1])
        sd[1:-1] = np.maximum(sd[1:-1], 10.0 * SD_MIN)
        sd[[0, -1]] = 0.0
        out.append(sd)
    return out


class CycleNLP(SynthesisNLP):
    r"""The CasADi/IPOPT transcription of a :class:`~.problems.CycleProblem`, built once.

    Decision vector ``w = (x, u_1 .. u_n, sd^1, ..., sd^m)``: the varied design values, the
    kinematic problem's auxiliary ``u`` per conditioning sample, and the path speed
    :math:`\dot s_i` at every gridpoint of each centre's grid (0 at both ends: rest to rest).
    With :math:`b_i = \dot s_i^2` and :math:`a_i = (b_{i+1} - b_i)/(2\Delta_i)` (constant
    :math:`\ddot s` on interval :math:`i`; Verscheure et al. 2009, "Time-optimal path tracking
    for robots: a convex optimization approach", IEEE TAC 54(10), doi:10.1109/TAC.2009.2028959),
    each move's time is :math:`\sum_i 2\Delta_i/(\dot s_i + \dot s_{i+1})`, and on every
    interval the rows of :func:`~.constraints.cycle_rows` (torques
    :math:`|A a_i + B b + C| \le \tau_{max}`, speeds :math:`|\dot s\,q'_j| \le \dot q_{j,max}`)
    hold at both of its ends (right-sided path derivatives at :math:`s_i` with :math:`b_i`,
    left-sided at :math:`s_{i+1}` with :math:`b_{i+1}`: the interpolation scheme of
    :func:`hybrid5.optim.topp.path_constraints`, so that on the same grid the NLP and TOPP-RA
    solve the same problem). :math:`A, B, C, q', \tau_{max}, \dot q_{max}` are CasADi
    expressions of the design values (:func:`~.constraints.cycle_coefficient_function`).
    Objective: the mean over the centres of twice the move's time (there and back, exact
    without friction: :mod:`hybrid5.optim.cycle`). The kinematic constraints are
    :class:`~.nlp.KinematicNLP`'s.

    Parameters
    ----------
    problem : CycleProblem
    compiled : bool, optional
        Evaluate the NLP's functions (objective, constraints, their derivatives) in C from a
        shared library in the disk cache (:meth:`_compile`), built first if need be. Default:
        when compiling is enabled (``HYBRID5_COMPILE`` is not ``0``) and the problem has at
        least :data:`COMPILE_GRIDPOINTS` gridpoints, or ``HYBRID5_COMPILE=1``. Without a
        compiler, or when the build fails, the uncompiled NLP (gridpoint rows on
        :data:`CYCLE_THREADS` threads) solves the same problem. ``library`` is the library's
        path, or None.
    """

    def __init__(self, problem: CycleProblem, *, compiled: bool | None = None):
        start = time.perf_counter()
        self.library = None
        if compiled is None:
            size = problem.n_gridpoints * len(problem.centres)
            compiled = compile_enabled() and (size >= COMPILE_GRIDPOINTS
                                              or os.environ.get("HYBRID5_COMPILE") == "1")
        if compiled:
            # CasADi's C code of a threaded map does not compile (its workers are defined twice)
            graph = self._transcribe(problem, "serial")
            self.library = self._compile(*graph)
        if self.library is None:
            graph = self._transcribe(problem, "thread")
        w, objective, g = graph
        self.values = ca.Function("cycle_values", [w, self.k_param], [objective, g, *self._moves])
        nlp = str(self.library) if self.library is not None else self._nlp(w, objective, g)
        self.solver = ca.nlpsol("cycle_synthesis", "ipopt", nlp, CYCLE_IPOPT_OPTIONS)
        self.warm_solver = ca.nlpsol("cycle_synthesis_warm", "ipopt", nlp, CYCLE_WARM_OPTIONS)
        self.build_time = time.perf_counter() - start

    def _compile(self, w, objective, g) -> Path | None:
        """The NLP's functions as C in a shared library from the disk cache (built first if
        need be; :func:`hybrid5.kinematics.compiled.cached_library`), or None.

        The library holds the oracle ``nlp: (x, p) -> (f, g)`` and the derivative functions
        IPOPT calls (``nlp_f``, ``nlp_g``, ``nlp_grad_f``, ``nlp_jac_g``; ``nlp_grad`` for the
        multipliers of ``p``), as CasADi's ``generate_dependencies`` writes them, so that
        ``nlpsol`` loads it by name. The key holds the design's digest and the hash of the
        oracle's serialised graph (every formula, sample, grid and bound in it), so another
        problem or design never meets this library.
        """
        oracle = ca.Function("nlp", [w, self.k_param], [objective, g], ["x", "p"], ["f", "g"])
        key = {"function": "cycle_nlp", "design": self.problem.design.digest,
               "graph": hashlib.sha256(oracle.serialize().encode()).hexdigest()}

        def source() -> str:
            solver = ca.nlpsol("cycle_synthesis", "ipopt", self._nlp(w, objective, g),
                               CYCLE_IPOPT_OPTIONS)
            gen = ca.CodeGenerator("cycle_nlp.c", {"with_header": False})
            gen.add(oracle)
            for name in ("nlp_f", "nlp_g", "nlp_grad", "nlp_grad_f", "nlp_jac_g"):
                gen.add(solver.get_function(name))
            return gen.dump()

        return cached_library("cycle_nlp", key, source,
                              check=lambda path: ca.external("nlp", str(path)))

    def _transcribe(self, problem: CycleProblem, parallel: str):
        """Set the samples, grids and bounds; return ``(w, objective, g)`` with the gridpoint
        rows evaluated by a ``parallel`` (``"thread"`` or ``"serial"``) map."""
        g_kin, lbg, ubg = self._kinematic_part(problem, 1)
        dv, u = self.design_vector, self.u
        x, values, n = dv.x, dv.values, u.shape[0]
        coefficients = cycle_coefficient_function(problem.design)
        dvec = ca.vertcat(*(values[nm] for nm in DESIGN_PATH_VALUES))
        self.paths = problem.tool_paths()
        self.grids, speeds, blocks, moves = [], [], [], []
        for k, path in enumerate(self.paths):
            s = make_grid(path, problem.n_gridpoints)
            m = s.shape[0] - 1
            delta = np.diff(s)
            sd = ca.MX.sym(f"sd{k}", m + 1)
            acc = (sd[1:] ** 2 - sd[:-1] ** 2) / (2.0 * delta)
            samples, right, left = one_sided_samples(path, s)
            n_eval = samples[0].shape[1]
            mapped = (coefficients.map(n_eval, "thread", CYCLE_THREADS) if parallel == "thread"
                      else coefficients.map(n_eval))
            coeffs = mapped(*samples, ca.repmat(dvec, 1, n_eval))
            for cols, speed in ((right, sd[:-1]), (left, sd[1:])):
                rows, self.row_names = cycle_rows(*coefficient_blocks(coeffs[:, cols]), speed.T,
                                                  acc.T)
                blocks.append(ca.vec(rows))
            moves.append(2.0 * ca.sum1(2.0 * delta / (sd[:-1] + sd[1:])))
            self.grids.append(s)
            speeds.append(sd)
        n_rows = sum(b.shape[0] for b in blocks)
        lbg += [-1.0] * n_rows
        ubg += [1.0] * n_rows
        self.n_frequency = 0
        if problem.min_frequency is not None:  # before the cap: _cycle_prices counts from the end
            rows, lo, hi = frequency_block(self.poses, values, problem.design,
                                           problem.min_frequency)
            blocks.append(rows)
            lbg, ubg, self.n_frequency = [*lbg, *lo], [*ubg, *hi], len(lo)
        if problem.max_length is not None:
            blocks.append(values["L1"] + values["L2"])
            lbg.append(-math.inf)
            ubg.append(problem.max_length)
        w = ca.vertcat(x, u, *speeds)
        g = ca.vertcat(g_kin, *blocks)
        objective = sum(moves) / len(moves)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        sd_lo = np.concatenate([np.r_[0.0, np.full(s.shape[0] - 2, SD_MIN), 0.0]
                                for s in self.grids])
        sd_hi = np.concatenate([np.r_[0.0, np.full(s.shape[0] - 2, np.inf), 0.0]
                                for s in self.grids])
        self.lbw = np.concatenate([dv.lower, np.full(n, 1e-6), sd_lo])
        self.ubw = np.concatenate([dv.upper, np.full(n, np.inf), sd_hi])
        self._moves = moves
        return w, objective, g

    def initial_guess(self, start: Mapping[str, float]) -> np.ndarray:
        """Decision vector for starting values: ``u`` as :meth:`KinematicNLP.initial_guess`, the
        path speeds from TOPP-RA on the same grids for the starting design."""
        full, x0, u0, _ = self._design_guess(start)
        return np.concatenate([x0, u0, *_guess_profiles(full, self.problem, self.grids)])

    def _split(self, w: np.ndarray) -> list[np.ndarray]:
        out, i = [], len(self.problem.vary) + self.condition_poses.shape[0]
        for s in self.grids:
            out.append(w[i:i + s.shape[0]])
            i += s.shape[0]
        return out

    def _binding(self, g: np.ndarray) -> dict[str, int]:
        """Intervals (all centres) on which each TOPP row is within ``BINDING_TOL`` of its limit."""
        counts: dict[str, int] = {}
        i = self.n_kinematic
        r = len(self.row_names)
        for s in self.grids:
            m = s.shape[0] - 1
            right = np.abs(g[i:i + r * m].reshape(m, r))
            left = np.abs(g[i + r * m:i + 2 * r * m].reshape(m, r))
            hit = np.maximum(right, left) >= 1.0 - BINDING_TOL
            for j, name in enumerate(self.row_names):
                if hit[:, j].any():
                    counts[name] = counts.get(name, 0) + int(hit[:, j].sum())
            i += 2 * r * m
        return dict(sorted(counts.items(), key=lambda kv: -kv[1]))

    def _cycle_prices(self, values, min_condition: float, duals) -> list[Price]:
        """The kinematic prices, one per motion limit row, and the cap on ``L1 + L2``."""
        out = self._prices(values, min_condition, duals)
        i0 = self.n_kinematic
        cap = self.problem.max_length
        i1 = len(duals["g"]) - (cap is not None) - self.n_frequency
        out += row_prices(self.row_names, duals["g"][i0:i1], duals["lam_g"][i0:i1])
        if cap is not None:
            v = float(duals["g"][-1])
            out.append(Price(f"L1 + L2 <= {cap:g}", "constraint", v, cap, "m",
                             -float(duals["lam_g"][-1]), v >= cap - ACTIVE_TOL))
        return out

    def solve(self, start: Mapping[str, float] | None = None, *,
              warm: CycleResult | None = None) -> CycleResult:
        """Solve from ``start`` (varied variables by name; default :func:`default_cycle_start`),
        or from ``warm``: the solution of a problem of the same shape (same variables, samples
        and grid sizes, e.g. a neighbouring level of a Pareto front), its decision vector and
        multipliers.

        Raises
        ------
        InvalidInputError
            A starting value outside its bounds, an unknown name, or a start where some
            workspace sample does not assemble.
        InfeasibleError
            IPOPT detects local infeasibility, or its point fails the numpy check.
        SolverError
            Any other failure (iteration limit, numerical breakdown).
        """
        problem = self.problem
        if warm is not None:
            start = {nm: warm.values[nm] for nm in problem.vary}
        start, stats, w0 = self._begin(start, default_cycle_start, complete=True,
                                       w0=None if warm is None else warm.solution["w"])
        start_time = float(self.values(w0, problem.k_min)[0])
        w, status, message, duals = solve_ipopt(
            self, w0, stats, "cycle synthesis",
            f"no design within the bounds {problem.bounds} reaches the cylinder "
            f"{problem.workspace.as_dict()} with inverse condition >= {problem.k_min} and follows "
            f"the cycles (locally, from {start})",
            duals=None if warm is None else warm.solution["duals"])
        with stats.timer("check"):
            values, design, ev, min_margin, active = self._judge(w, "cycle", message)
            out = self.values(w, problem.k_min)
        result = CycleResult(status=status, message=message, stats=stats, problem=problem,
                             values=values, start=start, start_cycle_time=start_time,
                             design=design, cycle_time=float(out[0]),
                             cycle_times=[float(v) for v in out[2:]],
                             profiles=list(zip(self.grids, self._split(w), strict=True)),
                             binding=self._binding(np.asarray(out[1]).ravel()),
                             min_condition=ev.min_condition, min_margin=min_margin,
                             active=active)
        result.solution = {"w": w, "duals": duals}
        if problem.max_length is not None and ev.objective > problem.max_length - 1e-7:
            result.active.append(f"L1 + L2 <= {problem.max_length}")
        result.multipliers = Multipliers("cycle time", "s", tuple(self._cycle_prices(
            values, ev.min_condition, duals)))
        check_status(status, message)
        return result


def default_cycle_start(problem: CycleProblem, poses: np.ndarray | None = None) -> dict[str, float]:
    """The base design's values if they lie within the bounds and meet the kinematic
    constraints; otherwise the geometry of :func:`~.nlp.default_start` for the kinematic problem
    over the varied lengths (the best-conditioned Latin-hypercube design that assembles
    everywhere) with the base gear ratio clipped to its bounds.

    Raises
    ------
    InfeasibleError
        No candidate assembles at every sample (see :func:`~.nlp.default_start`).
    """
    poses = problem.workspace.samples(1) if poses is None else poses
    base = {nm: problem.base_values[nm] for nm in problem.vary}
    inside = all(problem.bounds[nm][0] <= v <= problem.bounds[nm][1] for nm, v in base.items())
    if inside and evaluate(problem.design, poses, problem.k_min).feasible:
        return base
    out = {}
    lengths = tuple(nm for nm in problem.vary if nm != "gear")
    if lengths:
        kin = KinematicProblem(problem.design, problem.workspace, k_min=problem.k_min,
                               vary=lengths, bounds={nm: problem.bounds[nm] for nm in lengths})
        out.update(default_start(kin, poses))
    if "gear" in problem.vary:
        lo, hi = problem.bounds["gear"]
        out["gear"] = min(max(base["gear"], lo), hi)
    return out


def solve_cycle(problem: CycleProblem, start: Mapping[str, float] | None = None, *,
                nlp: CycleNLP | None = None) -> CycleResult:
    """Solve the cycle synthesis problem with IPOPT (see :class:`CycleNLP`).

    Parameters
    ----------
    problem : CycleProblem
    start : mapping, optional
        Starting values of the varied variables (default :func:`default_cycle_start`).
    nlp : CycleNLP, optional
        A transcription already built for ``problem`` (to reuse it for several starts).

    Returns
    -------
    CycleResult

    Raises
    ------
    InfeasibleError, SolverError
        See :meth:`CycleNLP.solve`.
    """
    if nlp is None:
        nlp = CycleNLP(problem)
    elif nlp.problem is not problem:
        raise InvalidInputError("nlp: built for another problem")
    return nlp.solve(start)
