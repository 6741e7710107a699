r"""The minimum-time planner: inputs, warm start, bounds, solve, failure.

:class:`MinTimePlanner` checks the inputs before any solve, builds the NLP of the problem's
structure once (:class:`~hybrid5.optim.mintime.transcription.Transcription`), sets its bounds
and parameters (start, goal, limits, floor height, box positions) and solves it with IPOPT.

Warm start and failure
----------------------
The initial guess is the time-optimal motion along the straight line, or along a gate path over
the boxes (:func:`~hybrid5.optim.mintime.warm_start_path`), by :func:`hybrid5.optim.topp.topp`;
the result reports the gain over it. A solve that stops at the iteration limit or on a numerical
error is retried once from the solution on half the intervals (on meshes of at least
``2 * MIN_CONTINUATION`` intervals, unless it started from a previous result). IPOPT's status
maps onto :class:`~hybrid5.optim.status.Status`; a failed solve raises, an infeasible one names
the constraint group that remains violated. Every result is checked between the nodes
(:func:`~hybrid5.optim.mintime.verify_trajectory`).
"""

from __future__ import annotations

import contextlib
import math
import warnings

import casadi as ca
import numpy as np

from hybrid5.kinematics.design import JOINT_NAMES
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.kinematics.robot import POSE_NAMES, Robot, as_rows

from ..limits import MotionLimits
from ..paths import JointPath
from ..status import (
    InaccurateSolutionWarning,
    InfeasibleError,
    SolverError,
    SolveStats,
    Status,
    from_ipopt,
)
from ..topp import ToppResult, topp
from .result import MinTimeResult
from .scene import BODY_NAMES, Bodies, as_boxes, body_segments, capsule_lowest, warm_start_path
from .transcription import NlpFunctions, Structure, Transcription, box_multipliers, nlp_terms
from .verification import verify_trajectory

__all__ = ["DEFAULT_INTERVALS", "MIN_CONTINUATION", "WARM_START_GRIDPOINTS", "WRIST_MODES",
           "MinTimePlanner", "mintime"]

#: Default number of mesh intervals.
DEFAULT_INTERVALS = 100
#: Smallest mesh a failed solve is retried from (the retry solves on half the intervals).
MIN_CONTINUATION = 10
#: Gridpoints of the TOPP warm start.
WARM_START_GRIDPOINTS = 300
#: The wrist modes of :meth:`MinTimePlanner.solve` and the joints (swing 3, roll 4) each holds.
WRIST_MODES = {"free": (), "hold-swing": (3,), "hold-roll": (4,), "hold-both": (3, 4)}
#: Largest start-goal difference (rad) of a held wrist angle.
HOLD_TOL = 1e-9
#: Start and goal closer than this (m and rad, every coordinate) are the same pose.
SAME_POSE_TOL = 1e-9
#: How far (m) a capsule at the start or goal may reach below the floor: rounding only (a tool
#: axis along -z puts the tool's lowest point on the tip exactly).
FLOOR_TOL = 1e-9


class MinTimePlanner:
    """Minimum-time motions of one robot; NLPs built once per structure and cached.

    Parameters
    ----------
    robot : Robot
    dynamics : Dynamics, optional
        Default ``Dynamics(robot)`` (exact body model).
    jit : bool
        Compile the inverse dynamics and its Jacobian for the NLP (default True; a few
        seconds once per planner, then about 20 times faster evaluations).
    """

    def __init__(self, robot: Robot, dynamics: Dynamics | None = None, *, jit: bool = True):
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot: expected a Robot, got {type(robot).__name__}")
        self.robot = robot
        self.dynamics = Dynamics(robot) if dynamics is None else dynamics
        if not isinstance(self.dynamics, Dynamics):
            raise InvalidInputError(f"dynamics: expected a Dynamics, got "
                                    f"{type(self.dynamics).__name__}")
        self.jit = bool(jit)
        drives = robot.design.drives
        self.qd_scale = np.asarray(drives.max_speed, dtype=float)
        self.tau_scale = np.asarray(drives.peak_torque, dtype=float)
        #: The symbolic building blocks of the NLPs (:class:`NlpFunctions`).
        self.functions = NlpFunctions(robot, self.dynamics, jit=self.jit)
        self._cache: dict[Structure, Transcription] = {}

    def __repr__(self) -> str:
        return f"MinTimePlanner(design={self.robot.design.name!r}, cached={len(self._cache)})"

    # --- symbolic building blocks (those of :attr:`functions`) ------------------------------------

    @property
    def tau_function(self) -> ca.Function:
        """:attr:`NlpFunctions.tau_function` of :attr:`functions`."""
        return self.functions.tau_function

    @property
    def tip_function(self) -> ca.Function:
        """:attr:`NlpFunctions.tip_function` of :attr:`functions`."""
        return self.functions.tip_function

    @property
    def margin_function(self) -> ca.Function:
        """:attr:`NlpFunctions.margin_function` of :attr:`functions`."""
        return self.functions.margin_function

    @property
    def tip_speed_function(self) -> ca.Function:
        """:attr:`NlpFunctions.tip_speed_function` of :attr:`functions`."""
        return self.functions.tip_speed_function

    @property
    def tip_motion_function(self) -> ca.Function:
        """:attr:`NlpFunctions.tip_motion_function` of :attr:`functions`."""
        return self.functions.tip_motion_function

    def transcription(self, key: Structure, terms=()) -> Transcription:
        """The NLP of a structure, built on first use (``terms``: limits of the key's kinds,
        whose quantities, not bounds, it is built from)."""
        if key not in self._cache:
            self._cache[key] = Transcription(self.functions, key, qd_scale=self.qd_scale,
                                             terms=terms)
        return self._cache[key]

    # --- validation ---------------------------------------------------------------------------

    def _check_inputs(self, start, goal, limits, floor, boxes, clearance, n_intervals,
                      wrist="free", bodies=None):
        poses = {}
        for what, value in (("start", start), ("goal", goal)):
            rows, single = as_rows(value, 5, what, POSE_NAMES)
            if not single:
                raise InvalidInputError(f"{what}: expected one pose of 5 values {list(POSE_NAMES)},"
                                        f" got shape {np.shape(value)}")
            poses[what] = rows[0]
        if np.abs(poses["goal"] - poses["start"]).max() <= SAME_POSE_TOL:
            raise InvalidInputError(
                f"goal: the same pose as the start ({', '.join(f'{v:.6g}' for v in poses['start'])}"
                f"; within {SAME_POSE_TOL:g} m or rad): there is no motion to plan")
        if not isinstance(limits, MotionLimits):
            raise InvalidInputError(f"limits: expected a MotionLimits, got {type(limits).__name__}")
        if limits.of_order(3):
            raise InvalidInputError(
                "limits: the free-path planner's motions have piecewise-constant joint "
                "accelerations (unbounded jerk); jerk limits need hybrid5.optim.jerk.topp_jerk "
                "along a path")
        if limits.joint_torque is None:
            raise InvalidInputError("limits.joint_torque: required (the motion would be "
                                    "unbounded); use MotionLimits.from_design(design)")
        n = int(n_intervals)
        if n != n_intervals or n < 4:
            raise InvalidInputError(f"n_intervals = {n_intervals!r}: must be an integer >= 4")
        c = float(clearance)
        if not (math.isfinite(c) and c >= 0.0):
            raise InvalidInputError(f"clearance = {clearance!r} m: must be finite and >= 0")
        z_min = None
        if floor is not None:
            z_min = float(floor)
            if not math.isfinite(z_min):
                raise InvalidInputError(f"floor = {floor!r} m: must be finite")
        joints = {}
        for what, pose in poses.items():
            joints[what] = self.robot.ik(pose, strict=True)  # UnreachablePoseError names arm
            if z_min is not None and pose[2] < z_min:
                raise InvalidInputError(f"{what}: tool tip z = {pose[2]!r} m is below the floor "
                                        f"z_min = {z_min!r} m")
            for box in boxes:
                depth = float(box.depth(pose[:3])[0])
                if depth > -c:
                    raise InvalidInputError(
                        f"{what}: tool tip ({pose[0]:.6g}, {pose[1]:.6g}, {pose[2]:.6g}) m is "
                        f"inside keep-out {box.name} [{box.lo.tolist()}, {box.hi.tolist()}] "
                        f"(depth {depth:.6g} m, clearance {c:.6g} m)")
        if wrist not in WRIST_MODES:
            raise InvalidInputError(f"wrist = {wrist!r}: expected one of {list(WRIST_MODES)}")
        for j in WRIST_MODES[wrist]:
            diff = joints["goal"][j] - joints["start"][j]
            if abs(diff) > HOLD_TOL:
                raise InvalidInputError(
                    f"wrist = {wrist!r}: {JOINT_NAMES[j]} is held, but start and goal differ by "
                    f"{diff:.6g} rad ({joints['start'][j]:.6g} -> {joints['goal'][j]:.6g} rad)")
        if isinstance(bodies, str) and bodies == "design":
            bodies = Bodies.from_design(self.robot.design)
        if bodies is not None:
            if not isinstance(bodies, Bodies):
                raise InvalidInputError(f"bodies: expected 'design', None or a Bodies, got "
                                        f"{type(bodies).__name__}")
            if bodies.tool_radius >= self.robot.design.geometry.tool_length:
                raise InvalidInputError(
                    f"bodies: tool_radius = {bodies.tool_radius!r} m must be below the tool "
                    f"length L4 + L5 = {self.robot.design.geometry.tool_length!r} m")
            for what, pose in poses.items():
                segs = body_segments(pose[:, None], self.robot.design.geometry,
                                     bodies.tool_radius)
                for (a, b_), name, r in zip(segs, BODY_NAMES, bodies.radii, strict=True):
                    low = float(capsule_lowest((a, b_), r)[0])
                    if z_min is not None and low < z_min - FLOOR_TOL:
                        raise InvalidInputError(
                            f"{what}: the {name} body (capsule radius {r:.6g} m) reaches "
                            f"z = {low:.6g} m, below the floor z_min = {z_min!r} m (by "
                            f"{z_min - low:.6g} m); the tip is at z = {pose[2]:.6g} m")
                    for box in boxes:
                        depth = float(box.capsule_depth(np.array(a).T, np.array(b_).T, r)[0])
                        if depth > -c:
                            raise InvalidInputError(
                                f"{what}: the {name} body (capsule radius {r:.6g} m) is inside "
                                f"keep-out {box.name} [{box.lo.tolist()}, {box.hi.tolist()}] "
                                f"(depth {depth:.6g} m, clearance {c:.6g} m)")
        for what, q in joints.items():
            held = self.dynamics.gravity_torques(q)
            ratio = np.abs(held) / limits.joint_torque
            j = int(np.argmax(ratio))
            if ratio[j] > 1.0:
                which = f"joint torque ({JOINT_NAMES[j]})"
                raise InfeasibleError(
                    f"the {what} pose cannot be held at rest: gravity needs |tau_{JOINT_NAMES[j]}|"
                    f" = {abs(held[j]):.6g} N·m, the limit is {limits.joint_torque[j]:.6g} N·m",
                    which=which, where=0.0 if what == "start" else 1.0)
        return poses, joints, n, c, z_min, bodies

    # --- solve --------------------------------------------------------------------------------

    def solve(self, start, goal, *, limits: MotionLimits | None = None, floor: float | None = None,
              keep_out=(), clearance: float = 0.0, n_intervals: int = DEFAULT_INTERVALS,
              warm_start=None, verify: bool = True, wrist: str = "free",
              bodies: Bodies | str | None = "design", progress=None) -> MinTimeResult:
        r"""Rest-to-rest minimum-time motion from ``start`` to ``goal``.

        Parameters
        ----------
        start, goal : (5,) arrays
            Tool poses ``(x, y, z, alpha, beta)`` (m, rad).
        limits : MotionLimits, optional
            Default :meth:`MotionLimits.from_design` (peak torque and maximum speed of the drives);
            ``joint_torque`` is required, the others optional (tool speed and acceleration
            are constrained at the nodes and both ends of every interval).
        floor : float, optional
            :math:`z_{min}` (m) for the tool tip.
        keep_out : sequence of KeepOutBox or of 6 values ``(x_min, y_min, z_min, x_max, y_max, z_max)``
            Boxes the tool tip must stay out of.
        clearance : float
            Minimum distance (m) from every box (default 0).
        n_intervals : int
            Mesh intervals :math:`N` (default 100).
        warm_start : None, ToppResult or MinTimeResult
            The initial guess; default the TOPP motion along :func:`warm_start_path`. A
            :class:`MinTimeResult` (e.g. on a coarser mesh) is resampled onto the new mesh.
        verify : bool
            Check the result between the nodes (:func:`verify_trajectory`, default True).
        wrist : {"free", "hold-swing", "hold-roll", "hold-both"}
            Default ``"free"``: the swing :math:`\alpha` and roll :math:`\beta` move as the
            optimiser likes between their start and goal values (not along the straight
            interpolation). A held angle is fixed at its start value along the whole motion
            (its rate and acceleration zero); start and goal must then agree to ``HOLD_TOL``.
        bodies : "design", Bodies or None
            Keep the tool and wrist capsules (:func:`~hybrid5.optim.mintime.body_segments`)
            out of every box by ``clearance`` and their lowest points above the floor, in the
            NLP and in the check between nodes, as well as the tip. Default ``"design"``: the
            radii of the design's ``[bodies]`` table (:meth:`Bodies.from_design`); a
            :class:`Bodies` gives other radii; None checks the tool tip only (the former
            behaviour).
        progress : callable, optional
            ``progress(message)`` returns a context manager around each phase (building the
            NLP, warm start, solving, checking), e.g. the CLI's ``working``; default none.

        Returns
        -------
        MinTimeResult
            ``OPTIMAL``, or ``OPTIMAL_INACCURATE`` (with an :class:`InaccurateSolutionWarning`)
            when IPOPT stopped at an acceptable point or the check between nodes fails.

        Raises
        ------
        InvalidInputError
            Non-finite or malformed input, goal equal to start, start or goal below the floor
            or inside a box (tip or, with ``bodies``, a capsule; a capsule below the floor), a
            held wrist angle that differs between start and goal (all checked before any
            solve).
        UnreachablePoseError
            Start or goal outside the workspace (arm and condition named).
        InfeasibleError
            Start or goal cannot be held against gravity (checked first), or IPOPT finds the
            problem locally infeasible: ``which`` names the constraint group that stays violated.
        SolverError
            Any other failure (iteration limit, numerical error), with its status.
        """
        limits = MotionLimits.from_design(self.robot.design) if limits is None else limits
        boxes = as_boxes(keep_out)
        poses, joints, N, clr, z_min, bodies = self._check_inputs(
            start, goal, limits, floor, boxes, clearance, n_intervals, wrist, bodies)
        terms = nlp_terms(limits)
        key = Structure(N, len(boxes), z_min is not None, Structure.kinds(terms),
                        bodies is not None and (bool(boxes) or z_min is not None))
        stats = SolveStats(solver="ipopt")
        phase = progress or (lambda message: contextlib.nullcontext())
        with stats.timer("build"), phase(f"mintime: building the NLP ({N} intervals, "
                                         f"{len(boxes)} box(es){', bodies' * key.bodies})"):
            tr = self.transcription(key, terms)
        with stats.timer("warm start"), phase("mintime: warm start (TOPP along a path)"):
            warm = self._warm_start(poses, joints, limits, boxes, clr, warm_start, stats)
        T0 = warm["T"]
        acc_scale = self.tau_scale / np.diag(self.dynamics.mass_matrix(joints["start"]))
        p = np.concatenate([[T0], acc_scale, *[np.concatenate([b.lo, b.hi]) for b in boxes],
                            tr.limit_parameters(limits),
                            [bodies.tool_radius] if key.bodies else []])
        lbx, ubx, lbg, ubg = self._bounds(tr, joints, limits, acc_scale, z_min, clr, wrist, bodies)
        x0 = self._initial_guess(tr, warm, acc_scale, boxes)
        with phase(f"mintime: solving with IPOPT ({N} intervals)"):
            x, status, message = self._attempt(tr, x0, p, lbx, ubx, lbg, ubg, stats)
        if status in _RETRY and N >= 2 * MIN_CONTINUATION and not isinstance(warm_start,
                                                                               MinTimeResult):
            stats.notes.append(f"{message}; retried from the solution on {N // 2} intervals")
            try:
                with warnings.catch_warnings():
                    warnings.simplefilter("ignore", InaccurateSolutionWarning)
                    coarse = self.solve(start, goal, limits=limits, floor=floor, keep_out=boxes,
                                        clearance=clearance, n_intervals=N // 2,
                                        warm_start=warm_start, verify=False, wrist=wrist,
                                        bodies=bodies, progress=progress)
            except SolverError as err:
                stats.notes.append(f"coarse solve failed: {err}")
            else:
                stats.iterations += coarse.stats.iterations
                stats.attempts += coarse.stats.attempts
                warm = {**self._warm_start(poses, joints, limits, boxes, clr, coarse, stats),
                        "topp": warm["topp"], "duration": warm["duration"]}
                T0 = p[0] = warm["T"]
                x0 = self._initial_guess(tr, warm, acc_scale, boxes)
                with phase(f"mintime: solving with IPOPT ({N} intervals, from the coarse one)"):
                    x, status, message = self._attempt(tr, x0, p, lbx, ubx, lbg, ubg, stats)
        if not status.is_success:
            self._raise_failure(tr, x, p, lbg, ubg, status, message)
        result = self._assemble(tr, x, T0, acc_scale, status, message, stats, poses, limits,
                                z_min, boxes, clr, warm)
        result.wrist, result.bodies = wrist, bodies
        if verify:
            with stats.timer("verification"), phase("mintime: checking between the nodes"):
                result.verification = verify_trajectory(result)
            if not result.verification.passed:
                worst = result.verification
                result.status = Status.OPTIMAL_INACCURATE
                result.message = (f"{message}; check between nodes failed: worst limit ratio "
                                  f"{1.0 + worst.max_violation:.4f}, penetration "
                                  f"{worst.max_penetration:.3g} m")
        if result.status.is_inaccurate:
            warnings.warn(result.message, InaccurateSolutionWarning, stacklevel=2)
        return result

    @staticmethod
    def _attempt(tr, x0, p, lbx, ubx, lbg, ubg, stats):
        """One IPOPT run: ``(x, status, message)``; iterations and time added to ``stats``."""
        stats.attempts += 1
        with stats.timer("ipopt"):
            sol = tr.solver(x0=np.clip(x0, lbx, ubx), p=p, lbx=lbx, ubx=ubx, lbg=lbg, ubg=ubg)
        native = tr.solver.stats()
        iterations = int(native.get("iter_count", 0))
        stats.iterations += iterations
        status = from_ipopt(native.get("return_status", ""))
        message = f"IPOPT: {native.get('return_status')} after {iterations} iterations"
        return np.asarray(sol["x"]).ravel(), status, message

    def _bounds(self, tr, joints, limits, acc_scale, z_min, clearance, wrist, bodies):
        """Bounds ``(lbx, ubx, lbg, ubg)`` of the variables and constraints of ``tr``: duration,
        drive ranges, start and goal poses, the limits (:meth:`Transcription.limit_bounds`), rest
        at both ends, held wrist angles (value, rate and acceleration fixed), non-negative box
        multipliers, floor height, box clearance (:meth:`Transcription.keep_out_bounds`)."""
        N = tr.key.n_intervals
        lim = self.robot.design.limits
        lbx, ubx = np.full(tr.nx, -np.inf), np.full(tr.nx, np.inf)
        lbx[0], ubx[0] = 1e-3, 1e3
        qlo = np.array([lim.theta_min] * 3 + [lim.alpha_min, -np.inf])
        qhi = np.array([lim.theta_max] * 3 + [lim.alpha_max, np.inf])
        lbx[tr.slices["Q"]], ubx[tr.slices["Q"]] = np.tile(qlo, N + 1), np.tile(qhi, N + 1)
        sq, sw = tr.slices["Q"], tr.slices["W"]
        for node, q in ((0, joints["start"]), (N, joints["goal"])):
            lbx[sq.start + 5 * node:sq.start + 5 * node + 5] = q
            ubx[sq.start + 5 * node:sq.start + 5 * node + 5] = q
        lbg, ubg = tr.lbg.copy(), tr.ubg.copy()
        tr.limit_bounds(limits, acc_scale, lbx, ubx)
        for node in (0, N):  # at rest, after the speed limits
            lbx[sw.start + 5 * node:sw.start + 5 * node + 5] = 0.0
            ubx[sw.start + 5 * node:sw.start + 5 * node + 5] = 0.0
        for j in WRIST_MODES[wrist]:
            for name, value in (("Q", joints["start"][j]), ("W", 0.0), ("U", 0.0)):
                rows = np.arange(tr.slices[name].start + j, tr.slices[name].stop, 5)
                lbx[rows] = ubx[rows] = value
        lbx[tr.slices["L"]] = 0.0
        if z_min is not None:
            tr.floor_bounds(lbg, z_min, bodies)
        tr.keep_out_bounds(lbg, clearance, bodies)
        return lbx, ubx, lbg, ubg

    def _warm_start(self, poses, joints, limits, boxes, clearance, warm_start, stats) -> dict:
        """Initial guess as ``{"T", "state": callable t -> (q, qd), "topp", "duration"}``."""
        if isinstance(warm_start, MinTimeResult):
            return {"T": warm_start.duration, "state": lambda t: warm_start.state(t)[:2],
                    "topp": warm_start.warm_start, "duration": warm_start.warm_duration}
        if isinstance(warm_start, ToppResult):
            res = warm_start
        elif warm_start is None:
            path = warm_start_path(poses["start"], poses["goal"], boxes, clearance=clearance)
            res = topp(JointPath(self.robot, path), limits, dynamics=self.dynamics,
                       n_gridpoints=WARM_START_GRIDPOINTS, warn=False)
            stats.notes.append(f"warm start: TOPP along a {len(path.segments)}-segment path, "
                               f"{res.duration:.6g} s ({res.status.value})")
        else:
            raise InvalidInputError(f"warm_start: expected None, a ToppResult or a MinTimeResult, "
                                    f"got {type(warm_start).__name__}")
        return {"T": res.duration, "state": lambda t: res(t)[:2], "topp": res,
                "duration": res.duration}

    def _initial_guess(self, tr, warm, acc_scale, boxes) -> np.ndarray:
        N = tr.key.n_intervals
        T = warm["T"]
        t = np.linspace(0.0, T, N + 1)
        q, qd = warm["state"](t)
        h = T / N
        qdd = np.diff(qd, axis=0) / h
        x0 = np.zeros(tr.nx)
        x0[0] = 1.0
        x0[tr.slices["Q"]] = q.ravel()
        x0[tr.slices["W"]] = (qd / self.qd_scale).ravel()
        x0[tr.slices["U"]] = (qdd / acc_scale).ravel()
        if boxes:
            tm = np.concatenate([t[:-1, None], t[:-1, None] + 0.5 * h], axis=1).ravel()
            pose = self.robot.fk(warm["state"](np.append(tm, T))[0])
            centres = [pose[:, :3]]
            if tr.n_sets > 1:  # a capsule's multipliers start from its axis midpoint
                segs = body_segments(pose.T, self.robot.design.geometry, 0.0)
                centres += [0.5 * (np.array(a).T + np.array(b).T) for a, b in segs]
            lam = np.concatenate([box_multipliers(b, 0.5 * (c[:-1] + c[1:]))
                                  for c in centres for b in boxes], axis=1)
            x0[tr.slices["L"]] = lam.T.ravel()
        return x0

    def _raise_failure(self, tr, x, p, lbg, ubg, status, message):
        g = np.asarray(tr.constraints(x, p)).ravel()
        excess = np.maximum(np.nan_to_num(lbg - g, nan=np.inf),
                            np.nan_to_num(g - ubg, nan=np.inf))
        excess = np.maximum(excess, 0.0)
        worst = {name: float(excess[sl].max()) if sl.stop > sl.start else 0.0
                 for name, sl in tr.groups.items()}
        name = max(worst, key=worst.get)
        detail = ", ".join(f"{k} {v:.3g}" for k, v in worst.items() if v > 0.0)
        if status is Status.INFEASIBLE or (status is Status.NUMERICAL_ERROR and worst[name] > 1e-4):
            raise InfeasibleError(f"{message}: no motion meets the constraints; largest remaining "
                                  f"violation in {name} ({detail or 'none'})", which=name)
        raise SolverError(f"{message}: not converged (remaining violations: {detail or 'none'})",
                          status=status)

    def _assemble(self, tr, x, T0, acc_scale, status, message, stats, poses, limits, z_min,
                  boxes, clearance, warm) -> MinTimeResult:
        N = tr.key.n_intervals
        T = float(x[0] * T0)
        q = x[tr.slices["Q"]].reshape(N + 1, 5)
        qd = x[tr.slices["W"]].reshape(N + 1, 5) * self.qd_scale
        qdd = x[tr.slices["U"]].reshape(N, 5) * acc_scale
        return MinTimeResult(
            status=status, message=message, stats=stats, solution={"x": x},
            duration=T, t=np.linspace(0.0, T, N + 1), q=q, qd=qd, qdd=qdd,
            start=poses["start"], goal=poses["goal"], limits=limits, floor=z_min, boxes=boxes,
            clearance=clearance, warm_start=warm["topp"], warm_duration=float(warm["duration"]),
            robot=self.robot, dynamics=self.dynamics)


#: Statuses after which a solve is retried from the solution on a coarser mesh.
_RETRY = frozenset({Status.ITERATION_LIMIT, Status.NUMERICAL_ERROR})

_PLANNERS: dict[int, MinTimePlanner] = {}


def mintime(start, goal, *, robot: Robot, **options) -> MinTimeResult:
    """:meth:`MinTimePlanner.solve` with a planner kept per robot (NLPs reused across calls)."""
    planner = _PLANNERS.get(id(robot))
    if planner is None or planner.robot is not robot:
        planner = _PLANNERS[id(robot)] = MinTimePlanner(robot)
    return planner.solve(start, goal, **options)

