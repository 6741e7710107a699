r"""The synthesis NLPs' shared machinery and the kinematic NLP (CasADi/IPOPT).

:class:`SynthesisNLP` holds what both NLPs share: the scaled design vector, one auxiliary ``u``
per conditioning sample with the kinematic rows of :func:`.constraints.kinematic_block`, the
checked starting point, the IPOPT run (:func:`solve_ipopt`) and the numpy judgement of IPOPT's
point (:mod:`.judge`). :class:`KinematicNLP` is the kinematic problem's transcription,
:func:`solve_kinematic` its entry point; the cycle NLP is :mod:`.codesign`.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from hybrid5.kinematics.design import Design
from hybrid5.kinematics.errors import DesignError, InvalidInputError
from hybrid5.kinematics.robot import Robot
from hybrid5.kinematics.stiffness import Stiffness

from ..status import (
    InfeasibleError,
    SolverError,
    SolveResult,
    SolveStats,
    Status,
    check_status,
    from_ipopt,
)
from .constraints import frequency_block, kinematic_block, point_function, symmetric_samples
from .judge import (
    FEASIBILITY_TOL,
    evaluate,
    evaluate_values,
    margin_summary,
    n_unassembled,
    point_values,
)
from .problems import KinematicProblem
from .space import design_with, latin_hypercube

__all__ = [
    "IPOPT_OPTIONS",
    "START_CANDIDATES",
    "KinematicNLP",
    "SynthesisNLP",
    "SynthesisResult",
    "default_start",
    "solve_ipopt",
    "solve_kinematic",
]

#: IPOPT options shared by every solve. Iterates may leave the IK's domain (NaN constraints);
#: IPOPT then cuts the step, and a solve that cannot recover ends with a failing status, so
#: CasADi's per-evaluation NaN warnings are off (``show_eval_warnings``).
IPOPT_OPTIONS = {"ipopt.print_level": 0, "print_time": False, "ipopt.sb": "yes",
                 "show_eval_warnings": False,
                 "ipopt.tol": 1e-9, "ipopt.constr_viol_tol": 1e-10, "ipopt.max_iter": 300,
                 "ipopt.bound_relax_factor": 0.0, "ipopt.mu_strategy": "adaptive"}
#: Latin-hypercube designs tried by :func:`default_start` when the base design does not assemble.
START_CANDIDATES = 256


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


class _DesignVector:
    """The varied design values as the NLP's first variables, each divided by its bound width.

    IPOPT's L-BFGS Hessian starts from a multiple of the identity, so variables of very
    different sizes (a gear ratio of ~50 beside lengths of ~0.3 m) cost it iterations: the
    benchmark's cycle problem takes 42 iterations unscaled and 27 scaled (docs/synthesis.md).

    Attributes
    ----------
    x : casadi.MX
        The scaled variables, in the order of ``problem.vary``.
    values : dict of str to float or MX
        Every design variable: the base design's value, or ``width * x[i]`` when varied.
    lower, upper : (n,) arrays
        The bounds of ``x``.
    """

    def __init__(self, problem):
        self.names = problem.vary
        lo = np.array([problem.bounds[nm][0] for nm in self.names])
        hi = np.array([problem.bounds[nm][1] for nm in self.names])
        self.width = hi - lo
        self.lower, self.upper = lo / self.width, hi / self.width
        self.x = ca.MX.sym("x", len(self.names))
        self.values = problem.base_values
        self.values.update({nm: self.width[i] * self.x[i] for i, nm in enumerate(self.names)})

    def scaled(self, full: Mapping[str, float]) -> np.ndarray:
        """``x`` for design values (every varied name must be in ``full``)."""
        return np.array([full[nm] for nm in self.names]) / self.width

    def unscaled(self, w: np.ndarray) -> np.ndarray:
        """The varied values (in ``problem.vary`` order) from a decision vector ``w``."""
        return w[:len(self.names)] * self.width


def _check_start(problem, start: Mapping[str, float], poses: np.ndarray, *, complete: bool) -> None:
    """Reject a start naming a variable that is not varied, missing one (when ``complete``),
    outside its bounds, or at which some sample does not assemble."""
    unknown = sorted(set(start) - set(problem.vary))
    if unknown:
        raise InvalidInputError(f"start: variable(s) {unknown} are not varied; varied are "
                                f"{list(problem.vary)}")
    missing = sorted(set(problem.vary) - set(start))
    if complete and missing:
        raise InvalidInputError(f"start: no value for the varied variable(s) {missing}")
    for nm, v in start.items():
        lo, hi = problem.bounds[nm]
        if not (math.isfinite(v) and lo <= v <= hi):
            raise InvalidInputError(f"start[{nm!r}] = {v!r}: outside its bounds [{lo!r}, {hi!r}]")
    if n_unassembled(problem, start, poses):
        raise InvalidInputError(f"start = {start}: some samples do not assemble there (the IK "
                                "has no real solution); start from a design that reaches "
                                "the whole cylinder, or at least assembles at every sample")


def _active(problem, values, min_margin, min_condition) -> list[str]:
    """The constraints that bind at a point: margins below 1e-6, the condition bound (unless it
    is the objective), variables on their bounds."""
    out = [f"{kind} margin" for kind, m in min_margin.items() if m < 1e-6]
    if problem.objective != "conditioning" and min_condition < problem.k_min + 1e-6:
        out.append(f"inverse condition >= {problem.k_min}")
    for nm in problem.vary:
        lo, hi = problem.bounds[nm]
        if abs(values[nm] - lo) < 1e-7:
            out.append(f"{nm} at its lower bound {lo}")
        if abs(values[nm] - hi) < 1e-7:
            out.append(f"{nm} at its upper bound {hi}")
    return out


def solve_ipopt(nlp, w0: np.ndarray, stats: SolveStats, what: str, infeasible: str):
    """Run ``nlp.solver`` from ``w0`` within its bounds (``nlp.lbw``, ``ubw``, ``lbg``, ``ubg``);
    map IPOPT's status (``stats`` gets the solve time and iterations).

    Returns
    -------
    (w, status, message)
        IPOPT's point, the mapped status (a success) and a message naming IPOPT's own status.

    Raises
    ------
    InfeasibleError
        IPOPT detects local infeasibility (the message is ``what``, then ``infeasible``).
    SolverError
        Any other failure.
    """
    with stats.timer("solve"):
        sol = nlp.solver(x0=w0, lbx=nlp.lbw, ubx=nlp.ubw, lbg=nlp.lbg, ubg=nlp.ubg)
    native = nlp.solver.stats()
    stats.iterations = int(native.get("iter_count", 0))
    status = from_ipopt(native.get("return_status", ""))
    message = f"IPOPT: {native.get('return_status')} after {stats.iterations} iterations"
    if status is Status.INFEASIBLE:
        raise InfeasibleError(f"{what} is infeasible: {message}; {infeasible}")
    if not status.is_success:
        raise SolverError(f"{what} failed: {message}", status=status)
    return np.asarray(sol["x"]).ravel(), status, message


class SynthesisNLP:
    """What the kinematic and the cycle NLP share: the scaled design vector, one ``u`` per
    conditioning sample with the kinematic rows of :func:`.constraints.kinematic_block`, the
    starting point and the numpy judgement of IPOPT's point. Subclasses set ``solver``, ``lbw``,
    ``ubw``, ``lbg``, ``ubg`` and ``build_time`` and define ``initial_guess``."""

    def _kinematic_part(self, problem, level: int, k) -> tuple[Any, list[float], list[float]]:
        """Set the samples and the design vector; return the kinematic rows with their bounds."""
        self.problem = problem
        self.poses = problem.workspace.samples(level)
        self.condition_poses = symmetric_samples(problem.workspace, level)[1]
        self.point = point_function(problem.design)
        self.design_vector = _DesignVector(problem)
        self.u = ca.MX.sym("u", self.condition_poses.shape[0])
        return kinematic_block(problem.workspace, level, self.design_vector.values, self.u, k,
                               problem.design)

    def _design_guess(self, start: Mapping[str, float]):
        """``(full values, scaled x0, u0, smallest sampled inverse condition)`` for a start
        (:func:`_condition_guess`)."""
        problem = self.problem
        full = problem.with_base(start)
        u0, k0 = _condition_guess(problem.design, full, self.condition_poses, problem.k_min)
        return full, self.design_vector.scaled(full), u0, k0

    def _begin(self, start: Mapping[str, float] | None, default, *, complete: bool):
        """The checked start (``default(problem, poses)`` when None), fresh stats with the build
        time, and the initial decision vector."""
        problem = self.problem
        start = default(problem, self.poses) if start is None else dict(start)
        _check_start(problem, start, self.poses, complete=complete)
        stats = SolveStats(solver="ipopt", attempts=1)
        stats.times["build"] = self.build_time
        with stats.timer("initial_guess"):
            w0 = self.initial_guess(start)
        return start, stats, w0

    def _judge(self, w: np.ndarray, suffix: str, message: str):
        """The design at IPOPT's point ``w``, validated and judged with numpy on the NLP samples:
        ``(values, design, evaluation, smallest margin per kind, active constraints)``.

        Raises
        ------
        SolverError
            The point is not a valid design.
        InfeasibleError
            Its design fails the numpy check on the samples.
        """
        problem = self.problem
        values = problem.full_values(self.design_vector.unscaled(w))
        try:
            design = design_with(problem.design, values, name=f"{problem.design.name}-{suffix}")
        except DesignError as err:
            raise SolverError(f"IPOPT's point is not a valid design: {err}",
                              status=Status.NUMERICAL_ERROR) from None
        ev = evaluate(design, self.poses, problem.k_min)
        if not ev.feasible:
            raise InfeasibleError(f"{message}, but its design fails the numpy check on the NLP "
                                  f"samples: {ev.worst}")
        f_min = getattr(problem, "min_frequency", None)
        if f_min is not None:
            robot = Robot(design)
            f1 = Stiffness(robot).frequencies(robot.ik(self.poses))[:, 0]
            if f1.min() < f_min * (1.0 - FEASIBILITY_TOL):
                raise InfeasibleError(f"{message}, but its design's first natural frequency "
                                      f"{f1.min():.6g} Hz is below min_frequency = {f_min:g} Hz "
                                      f"at a sample")
        min_margin = margin_summary(point_values(self.point, design, self.poses))
        return values, design, ev, min_margin, _active(problem, values, min_margin,
                                                       ev.min_condition)


class KinematicNLP(SynthesisNLP):
    """The CasADi/IPOPT transcription of a :class:`~.problems.KinematicProblem`, built once.

    Decision vector ``w = (x, u_1 .. u_N[, k])``: the varied design values (order of
    ``problem.vary``), one auxiliary ``u`` per conditioning sample (:mod:`.constraints`) and,
    for the conditioning objective, the smallest inverse condition number ``k``. Constraints, on
    the samples of :func:`~.constraints.symmetric_samples` (equivalent to all 12 margins and 6
    coefficients on every sample): arm 1's 4 reachability margins >= 0 on the half turn, the 6
    characteristic-polynomial coefficients >= 0 on the 60° wedge; plus
    ``R - r + L1 cos(theta) >= OFFSET_CLEARANCE`` at both drive limits (what ``Design``
    requires), for the conditioning objective, ``L1 + L2 = total_length`` and, with
    ``problem.min_frequency``, the rows of :func:`~.constraints.frequency_block` (first natural
    frequency >= ``min_frequency``) on every sample, rechecked with numpy
    (:class:`hybrid5.kinematics.stiffness.Stiffness`) on the solution.
    """

    def __init__(self, problem: KinematicProblem, *, level: int = 1):
        start = time.perf_counter()
        conditioning = problem.objective == "conditioning"
        k = ca.MX.sym("k") if conditioning else problem.k_min
        g, lbg, ubg = self._kinematic_part(problem, level, k)
        dv, u = self.design_vector, self.u
        x, values, n = dv.x, dv.values, u.shape[0]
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
        if problem.min_frequency is not None:
            rows, lo, hi = frequency_block(self.poses, values, problem.design,
                                           problem.min_frequency)
            extra.append(rows)
            lbg, ubg = [*lbg, *lo], [*ubg, *hi]
        g = ca.vertcat(g, *extra)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.lbw = np.concatenate([dv.lower, np.full(n, 1e-6), [0.0] if conditioning else []])
        self.ubw = np.concatenate([dv.upper, np.full(n, np.inf), [1.0] if conditioning else []])
        self.solver = ca.nlpsol("kinematic_synthesis", "ipopt",
                                {"x": w, "f": objective, "g": g}, IPOPT_OPTIONS)
        self.build_time = time.perf_counter() - start

    def initial_guess(self, start: Mapping[str, float]) -> np.ndarray:
        """Decision vector for starting values: ``u`` = the largest squared singular value of
        ``J_p / L1`` at each sample (1 where it cannot be computed), ``k`` = its smallest
        sampled inverse condition number."""
        _, x0, u0, k0 = self._design_guess(start)
        tail = [min(max(k0, 0.0), 1.0)] if self.problem.objective == "conditioning" else []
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
        start, stats, w0 = self._begin(start, default_start, complete=False)
        w, status, message = solve_ipopt(
            self, w0, stats, "kinematic synthesis",
            f"no design within the bounds {problem.bounds} reaches the cylinder "
            f"{problem.workspace.as_dict()} with inverse condition >= {problem.k_min} (locally, "
            f"from {start})")
        with stats.timer("check"):
            values, design, ev, min_margin, active = self._judge(w, "synth", message)
        result = SynthesisResult(status=status, message=message, stats=stats, problem=problem,
                                 values=values, start=start, design=design,
                                 min_condition=ev.min_condition, min_margin=min_margin,
                                 active=active)
        result.objective = (ev.objective if problem.objective == "length" else ev.min_condition)
        check_status(status, message)
        return result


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
            and not n_unassembled(problem, base, poses):
        return base
    best, best_key = None, None
    fewest = len(poses)
    for row in latin_hypercube(problem.bounds, START_CANDIDATES, seed=0):
        values = dict(zip(problem.vary, row.tolist(), strict=True))
        missing = n_unassembled(problem, values, poses)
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
