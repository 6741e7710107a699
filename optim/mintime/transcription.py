r"""The NLP of a minimum-time motion and its transcription in CasADi.

Transcription (piecewise-constant joint acceleration on a uniform mesh)
-------------------------------------------------------------------------
With :math:`N` intervals of length :math:`h = T/N`, nodes :math:`t_k = kh`, states
:math:`(q_k, \dot q_k)` at the nodes and a constant acceleration :math:`\ddot q_k` on interval
:math:`k`, the motion is the exact solution of :math:`\ddot q = \ddot q_k`:

.. math::
    q(t_k + \tau) = q_k + \tau\dot q_k + \tfrac12\tau^2\ddot q_k, \qquad
    \dot q(t_k + \tau) = \dot q_k + \tau\ddot q_k, \qquad 0 \le \tau \le h,

imposed as the defects :math:`q_{k+1} = q(t_k + h)`, :math:`\dot q_{k+1} = \dot q(t_k + h)`
(direct multiple shooting with exact integration). The torque is not a decision variable: it is
the inverse dynamics of the foundation, :math:`\tau = \mathrm{ID}(q, \dot q, \ddot q)`
(:attr:`hybrid5.kinematics.dynamics.Dynamics.symbolic`, the seed paper's Lagrange form, eq. 24
family; no inversion of :math:`M`), and is bounded at both ends of every interval:

.. math::
    |\mathrm{ID}_j(q_k, \dot q_k, \ddot q_k)| \le \tau_{j,max}, \quad
    |\mathrm{ID}_j(q_{k+1}, \dot q_{k+1}, \ddot q_k)| \le \tau_{j,max}, \quad
    |\dot q_{j,k}| \le \dot q_{j,max}

(the speed bound holds on the whole interval since :math:`\dot q` is linear there). Objective:
:math:`T`. The workspace (drive ranges, ball-joint cones, swing range: the reachability margins
of :attr:`hybrid5.kinematics.Robot.symbolic`) is imposed at the nodes, with the tip from the
symbolic forward kinematics. Everything the NLP knows of the limits is in one place: the rows
of joint torque, tool speed and tool acceleration (``Transcription._limit_groups``) and their
bounds with the joint speed and acceleration bounds of the variables
(:meth:`Transcription.limit_bounds`).

Keep-out boxes (a moving point outside a box, smooth and exact)
---------------------------------------------------------------
A box :math:`\{p : lo \le p \le hi\}` is :math:`\{p : Ap \le b\}` with :math:`A = (I; -I)`,
:math:`b = (hi; -lo)`. By duality a convex set :math:`S` is at distance at least
:math:`d_{min} \ge 0` from it (and outside it when :math:`d_{min} = 0`) when some
:math:`\lambda \in \mathbb R^6` has

.. math::
    \lambda \ge 0, \qquad \|A^T\lambda\|^2 = 1, \qquad \lambda^T(Ap - b) \ge d_{min}
    \quad \forall p \in S

(Zhang, Liniger & Borrelli 2021, "Optimization-based collision avoidance", IEEE T-CST 29(3),
doi:10.1109/TCST.2019.2949540, eq. 9, who write :math:`\le 1` and need :math:`d_{min} > 0`;
the equality makes :math:`d_{min} = 0` meaningful, since with :math:`\le` the choice
:math:`\lambda = 0` would certify any point: with a unit normal :math:`A^T\lambda`, the box lies
behind the plane through :math:`p`). The tip is evaluated at every node and interval midpoint
(the midpoint pose is the exact :math:`q(t_k + h/2)`), and :math:`S` is the chord between two
consecutive such points: the inequality is linear in :math:`p`, so one multiplier vector per
chord imposed at both of its ends keeps the whole chord out. The multipliers are decision
variables, so the constraint is smooth, needs no integer or max, and a path cannot cut a box
corner between two points; only the bow of the path off its chords (second order in
:math:`h`) is left, and is checked afterwards (:func:`~hybrid5.optim.mintime.verify_trajectory`).
The floor is imposed at the same points (with bodies on the capsules' lowest points,
:meth:`Transcription.floor_bounds`). :func:`box_multipliers` gives the multipliers of the
initial guess.

Bodies: the same separation keeps a capsule out (:mod:`hybrid5.optim.mintime.scene`). Its axis
segment is a convex set whose points are linear in its two ends, so one multiplier vector per
chord, imposed at the two ends of the axis at both ends of the chord (four points), keeps the
whole swept quadrilateral at :math:`\ge d_{min} = c + r` from the box, the capsule at
:math:`\ge c`. No new derivative by hand: the ends come from the symbolic forward kinematics
(:attr:`NlpFunctions.body_function`) and CasADi differentiates them.

Solver
------
The NLP is built once per problem structure (:class:`Structure`: number of intervals, number of
boxes, which optional constraints) with CasADi and solved by IPOPT with a limited-memory
Hessian; new start, goal, limits, floor height and box positions are new bounds and parameters
of the same NLP. The inverse dynamics and its exact Jacobian (CasADi AD) are compiled once per
planner (CasADi JIT, ``-O0``, :class:`NlpFunctions`) and given to the NLP as the Jacobian of the
torque function.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from hybrid5.kinematics.derivatives import chain_derivatives
from hybrid5.kinematics.dynamics import Dynamics, compile_function
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.kinematics.robot import Robot

from ..limits import MotionLimits, MotionState
from .scene import BODY_NAMES, Bodies, KeepOutBox, body_segments

__all__ = ["IPOPT_ACCEPTABLE_ITER", "IPOPT_ACCEPTABLE_TOL", "IPOPT_CONSTR_TOL", "IPOPT_HISTORY",
           "IPOPT_MAX_ITER", "IPOPT_TOL", "NlpFunctions", "Structure", "Transcription",
           "box_multipliers", "nlp_terms"]

#: IPOPT tolerances, iteration budget and quasi-Newton memory. A solve whose scaled error stays
#: below ``IPOPT_ACCEPTABLE_TOL`` for ``IPOPT_ACCEPTABLE_ITER`` iterations without reaching
#: ``IPOPT_TOL`` stops as acceptable (``OPTIMAL_INACCURATE``, warns): with a limited-memory
#: Hessian, singular arcs (e.g. a tool-speed limit) converge slowly although the duration has
#: settled to about 1e-5.
IPOPT_TOL = 1e-6
IPOPT_ACCEPTABLE_TOL = 1e-4
IPOPT_ACCEPTABLE_ITER = 10
IPOPT_HISTORY = 20
IPOPT_CONSTR_TOL = 1e-8
IPOPT_MAX_ITER = 200

# A constraint group: (name, rows, lower bounds, upper bounds).
Group = tuple[str, ca.MX, np.ndarray, np.ndarray]


@dataclass(frozen=True)
class Structure:
    """What fixes the NLP's sparsity: the cache key of a :class:`Transcription`."""

    n_intervals: int
    n_boxes: int
    floor: bool
    limit_kinds: tuple = ()
    bodies: bool = False

    @staticmethod
    def kinds(terms) -> tuple:
        """The structural signature of the NLP rows of some limits: class and size of each
        (their bounds are parameters, so limits of the same kinds share one NLP)."""
        return tuple((type(t), len(t.labels)) for t in terms)


class NlpFunctions:
    """The CasADi functions of one robot the NLPs are built from (the foundation's formulas, no
    copies), each built on first use and kept.

    Parameters
    ----------
    robot : Robot
    dynamics : Dynamics
    jit : bool
        Compile the inverse dynamics and its Jacobian.
    """

    def __init__(self, robot: Robot, dynamics: Dynamics, *, jit: bool):
        self.robot = robot
        self.dynamics = dynamics
        self.jit = bool(jit)

    @cached_property
    def tau_function(self) -> ca.Function:
        """``(q, qd, qdd) -> tau``, the foundation's inverse dynamics with its exact Jacobian
        supplied to CasADi's AD, both compiled when ``jit``."""
        ident = self.dynamics.symbolic.inverse_dynamics
        q, qd, qdd = ident.sx_in()
        tau = ident(q, qd, qdd)
        out = ca.SX.sym("out_tau", 5)
        jac = ca.Function("jac_mintime_tau", [q, qd, qdd, out],
                          [ca.jacobian(tau, v) for v in (q, qd, qdd)],
                          ["q", "qd", "qdd", "out_tau"],
                          ["jac_tau_q", "jac_tau_qd", "jac_tau_qdd"])
        base = ca.Function("mintime_tau", [q, qd, qdd], [tau], ["q", "qd", "qdd"], ["tau"])
        jac = compile_function(jac, self.jit, flags=("-O0",))
        options = {"custom_jacobian": jac, "jac_penalty": 0, "enable_forward": False,
                   "enable_reverse": False, "enable_fd": False}
        return compile_function(base, self.jit, options=options, flags=("-O0",))

    @cached_property
    def tip_function(self) -> ca.Function:
        """``q -> p`` tool tip (m), from :attr:`Robot.symbolic.fk`."""
        q = ca.SX.sym("q", 5)
        return ca.Function("mintime_tip", [q], [self.robot.symbolic.fk(q)[:3]])

    @cached_property
    def body_function(self) -> ca.Function:
        """``(q, r_t) -> S`` (3, 4): the ends of the tool and wrist capsule axes,
        ``(P - r_t a, G, G, O3)`` (:func:`~hybrid5.optim.mintime.scene.body_segments`)."""
        q, r_t = ca.SX.sym("q", 5), ca.SX.sym("r_t")
        pose = self.robot.symbolic.fk(q)
        ends = [ca.vertcat(*e) for seg in body_segments([pose[i] for i in range(4)],
                                                         self.robot.design.geometry, r_t)
                for e in seg]
        return ca.Function("mintime_bodies", [q, r_t], [ca.horzcat(*ends)])

    @cached_property
    def margin_function(self) -> ca.Function:
        """``q -> m`` reachability margins (>= 0 when met) of the pose ``fk(q)``."""
        q = ca.SX.sym("q", 5)
        sym = self.robot.symbolic
        return ca.Function("mintime_margins", [q], [sym.margins(sym.fk(q))])

    @cached_property
    def tip_speed_function(self) -> ca.Function:
        """``(q, qd) -> v`` tip velocity (m/s), forward AD of the forward kinematics."""
        q, qd = ca.SX.sym("q", 5), ca.SX.sym("qd", 5)
        return ca.Function("mintime_tip_speed", [q, qd], [ca.jtimes(self.tip_function(q), q, qd)])

    @cached_property
    def tip_motion_function(self) -> ca.Function:
        r"""``(q0, qd0, qdd, q1, qd1) -> (v0, a0, a1)``: tip velocity at the left end and tip
        accelerations :math:`J\ddot q + \dot J\dot q` at both ends of an interval."""
        q, qd, qdd = (ca.SX.sym(n, 5) for n in ("q", "qd", "qdd"))
        v, a = chain_derivatives(self.tip_function(q), q, qd, qdd)
        motion = ca.Function("tip_motion", [q, qd, qdd], [v, a])
        q1, qd1 = ca.SX.sym("q1", 5), ca.SX.sym("qd1", 5)
        v0, a0 = motion(q, qd, qdd)
        _, a1 = motion(q1, qd1, qdd)
        return ca.Function("mintime_tip_motion", [q, qd, qdd, q1, qd1], [v0, a0, a1])


class Transcription:
    """One NLP (CasADi ``nlpsol`` with IPOPT) for a :class:`Structure`, built once.

    Variables ``x = (T/T0, Q, W, U, L)``: ``Q`` (5, N+1) joints, ``W`` (5, N+1) rates over
    ``qd_scale``, ``U`` (5, N) accelerations over ``acc_scale``, ``L`` (6, n_sets n_boxes 2N)
    box multipliers (one per chord between the 2N+1 points of each point set: the tip, and with
    ``key.bodies`` the tool and the wrist capsule axes, set-major). Parameters
    ``p = (T0, acc_scale, box corners, inverse limit bounds[, r_t])``. Constraint groups in
    order: dynamics, the limits, workspace, floor (the tip, then with bodies the capsules), boxes
    (tip, then with bodies tool and wrist).

    Parameters
    ----------
    functions : NlpFunctions
    key : Structure
    qd_scale, tau_scale : (5,) arrays
        Scales of the joint rates (rad/s) and torques (N·m), the drives' maximum speed and peak
        torque.
    """

    def __init__(self, functions: NlpFunctions, key: Structure, *, qd_scale: np.ndarray,
                 terms=()):
        self.key = key
        self.qd_scale = qd_scale
        self.terms = tuple(terms)
        if Structure.kinds(self.terms) != key.limit_kinds:
            raise InvalidInputError("transcription: the limits do not match the structure key")
        N, nb = key.n_intervals, key.n_boxes
        self.n_points = 2 * N + 1
        self.sizes = {"T": 1, "Q": 5 * (N + 1), "W": 5 * (N + 1), "U": 5 * N,
                      "L": 6 * nb * (self.n_points - 1) * (1 + 2 * key.bodies)}
        offsets = np.cumsum([0, *self.sizes.values()])
        self.slices = {name: slice(int(offsets[i]), int(offsets[i + 1]))
                       for i, name in enumerate(self.sizes)}
        nx = int(offsets[-1])
        x = ca.MX.sym("x", nx)
        self.n_inverse = sum(1 if t.norm else len(t.labels) for t in self.terms)
        p = ca.MX.sym("p", 6 + 6 * nb + self.n_inverse + int(key.bodies))
        t0, acc_scale = p[0], p[1:6]
        T = x[0] * t0
        h = T / N
        Q = ca.reshape(x[self.slices["Q"]], 5, N + 1)
        W = ca.reshape(x[self.slices["W"]], 5, N + 1)
        U = ca.reshape(x[self.slices["U"]], 5, N)
        qd = W * ca.repmat(ca.DM(qd_scale), 1, N + 1)
        qdd = U * ca.repmat(acc_scale, 1, N)
        q0, qd0, q1, qd1 = Q[:, :-1], qd[:, :-1], Q[:, 1:], qd[:, 1:]
        defects = ca.vertcat(ca.vec(q1 - q0 - h * qd0 - 0.5 * h**2 * qdd),
                             ca.vec((qd1 - qd0 - h * qdd) / ca.repmat(ca.DM(qd_scale), 1, N)))
        limit_groups = self._limit_groups(functions, Q, qd, qdd, (q0, qd0, q1, qd1),
                                          p[6 + 6 * nb:6 + 6 * nb + self.n_inverse])
        groups: list[Group] = [("dynamics", defects, np.zeros(10 * N), np.zeros(10 * N)),
                               *limit_groups]
        margins = functions.margin_function.map(N - 1)(Q[:, 1:-1])
        n_margins = margins.shape[0] * (N - 1)
        groups.append(("workspace", ca.vec(margins), np.zeros(n_margins),
                       np.full(n_margins, np.inf)))
        # tip at the nodes and interval midpoints (exact midpoint state), point order k, k+1/2, ...
        q_mid = q0 + 0.5 * h * qd0 + 0.125 * h**2 * qdd
        q_pts = ca.horzcat(ca.reshape(ca.vertcat(q0, q_mid), 5, 2 * N), Q[:, -1])
        tip = functions.tip_function.map(self.n_points)(q_pts)
        if key.floor:
            groups.append(("floor", ca.vec(tip[2, :]), np.full(self.n_points, -np.inf),
                           np.full(self.n_points, np.inf)))
        n_seg = self.n_points - 1
        # the point sets kept out: the tip, and with bodies the two ends of each capsule axis
        sets = [("", [tip])]
        if key.bodies:
            ends = functions.body_function.map(self.n_points)(q_pts, p[-1])
            sets += [(f" ({name})", [ends[:, 2 * j::4], ends[:, 2 * j + 1::4]])
                     for j, name in enumerate(BODY_NAMES)]
            if key.floor:  # the tool's near end and G (O3 is L3 above G): bounds floor_bounds
                z = ca.horzcat(ends[2, 0::4], ends[2, 1::4])
                groups.append(("floor (bodies)", ca.vec(z), np.full(2 * self.n_points, -np.inf),
                               np.full(2 * self.n_points, np.inf)))
        lam = ca.reshape(x[self.slices["L"]], 6, len(sets) * nb * n_seg)
        for b in range(nb):
            lo, hi = p[6 + 6 * b:9 + 6 * b], p[9 + 6 * b:12 + 6 * b]
            for j, (suffix, points) in enumerate(sets):
                col = (j * nb + b) * n_seg
                lb = lam[:, col:col + n_seg]
                lam_hi, lam_lo = lb[:3, :], lb[3:, :]

                def dist(pts, lam_hi=lam_hi, lam_lo=lam_lo, lo=lo, hi=hi):
                    return (ca.sum1(lam_hi * (pts - ca.repmat(hi, 1, n_seg)))
                            + ca.sum1(lam_lo * (ca.repmat(lo, 1, n_seg) - pts)))

                # one plane per chord, imposed at both ends of the chord of every point set
                rows = ca.vertcat(ca.sum1((lam_hi - lam_lo)**2),
                                  *(dist(pt[:, k]) for pt in points
                                    for k in (slice(0, -1), slice(1, None))))
                n_d = 2 * len(points)
                groups.append((f"keep-out box {b}{suffix}", ca.vec(rows),
                               np.tile([1.0] + [-np.inf] * n_d, n_seg),
                               np.tile([1.0] + [np.inf] * n_d, n_seg)))
        self.n_sets = len(sets)
        self.group_names = [g[0] for g in groups]
        sizes = [int(g[1].shape[0]) for g in groups]
        g_off = np.cumsum([0, *sizes])
        self.groups = {g[0]: slice(int(g_off[i]), int(g_off[i + 1])) for i, g in enumerate(groups)}
        self.lbg = np.concatenate([g[2] for g in groups])
        self.ubg = np.concatenate([g[3] for g in groups])
        g_all = ca.vertcat(*(g[1] for g in groups))
        self.nx, self.ng = nx, int(g_all.shape[0])
        nlp = {"x": x, "p": p, "f": x[0], "g": g_all}
        opts = {"ipopt.hessian_approximation": "limited-memory", "ipopt.tol": IPOPT_TOL,
                "ipopt.constr_viol_tol": IPOPT_CONSTR_TOL, "ipopt.max_iter": IPOPT_MAX_ITER,
                "ipopt.print_level": 0, "ipopt.sb": "yes", "print_time": False,
                "ipopt.mu_strategy": "adaptive", "ipopt.acceptable_tol": IPOPT_ACCEPTABLE_TOL,
                "ipopt.acceptable_iter": IPOPT_ACCEPTABLE_ITER,
                "ipopt.limited_memory_max_history": IPOPT_HISTORY}
        self.solver = ca.nlpsol(f"mintime_{N}", "ipopt", nlp, opts)
        self.constraints = ca.Function("mintime_g", [x, p], [g_all])

    # --- limits: the NLP rows of the limit model ----------------------------------------------

    def _limit_groups(self, functions: NlpFunctions, Q, qd, qdd, ends, inverse) -> list[Group]:
        """One constraint group per limit of ``terms`` (:mod:`hybrid5.optim.limits`), from its
        :meth:`~hybrid5.optim.limits.Limit.state_value` (written once for numpy and CasADi) and
        scaled by the inverse bounds ``inverse`` (parameters): a limit of order 1 (speed type)
        at the N+1 nodes, of order 2 at both ends of every interval with its acceleration. The
        torques come from the compiled inverse dynamics, the tool-tip velocity and acceleration
        from the forward kinematics by AD, each computed only when some limit needs it.
        ``Q, qd`` (5, N+1) are the nodes, ``qdd`` (5, N) the intervals, ``ends = (q0, qd0, q1,
        qd1)`` the states at the left and right ends of the intervals."""
        N = self.key.n_intervals
        q0, qd0, q1, qd1 = ends
        sym = {"q": ca.SX.sym("q", 5), "qd": ca.SX.sym("qd", 5), "qdd": ca.SX.sym("qdd", 5),
               "tau": ca.SX.sym("tau", 5), "tip_velocity": ca.SX.sym("v", 3),
               "tip_acceleration": ca.SX.sym("a", 3)}
        state = MotionState(sym["q"], sym["qd"], sym["qdd"], tau=sym["tau"],
                            tip_velocity=sym["tip_velocity"],
                            tip_acceleration=sym["tip_acceleration"])
        values = [term.state_value(state) for term in self.terms]
        needs = {name for name, v in sym.items()
                 if any(ca.depends_on(value, v) for value in values)}
        points = {1: {"q": Q, "qd": qd}, 2: {"q": ca.horzcat(q0, q1), "qd": ca.horzcat(qd0, qd1),
                                              "qdd": ca.horzcat(qdd, qdd)}}
        if "tau" in needs:
            points[2]["tau"] = functions.tau_function.map(2 * N)(*(points[2][n] for n in
                                                                   ("q", "qd", "qdd")))
        if needs & {"tip_velocity", "tip_acceleration"}:
            speed = functions.tip_speed_function
            points[1]["tip_velocity"] = speed.map(N + 1)(Q, qd)
            vel0, acc0, acc1 = functions.tip_motion_function.map(N)(q0, qd0, qdd, q1, qd1)
            points[2]["tip_velocity"] = ca.horzcat(vel0, speed.map(N)(q1, qd1))
            points[2]["tip_acceleration"] = ca.horzcat(acc0, acc1)
        groups, offset = [], 0
        for term, value in zip(self.terms, values, strict=True):
            size = 1 if term.norm else len(term.labels)
            inv = inverse[offset:offset + size]
            offset += size
            at = points[term.order]
            inputs = [name for name in sym if ca.depends_on(value, sym[name])]
            missing = [name for name in inputs if name not in at]
            if missing:
                raise InvalidInputError(f"limit {term.quantity!r} of order {term.order} needs "
                                        f"{missing}, which the free-path NLP does not have there")
            f = ca.Function(f"limit_{len(groups)}", [sym[name] for name in inputs], [value])
            n_pts = N + 1 if term.order == 1 else 2 * N
            v = f.map(n_pts)(*(at[name] for name in inputs))
            if term.norm:
                rows = ca.sum1(v**2) * inv**2
                groups.append((term.quantity, ca.vec(rows), np.full(n_pts, -np.inf),
                               np.ones(n_pts)))
            else:
                rows = v * ca.repmat(inv, 1, n_pts)
                groups.append((term.quantity, ca.vec(rows), np.full(size * n_pts, -1.0),
                               np.full(size * n_pts, 1.0)))
        return groups

    def keep_out_bounds(self, lbg: np.ndarray, clearance: float, bodies: Bodies | None) -> None:
        """Write the clearances into the lower bounds ``lbg`` of the keep-out rows, in place: the
        tip's ``clearance``, a capsule's ``clearance`` plus its radius."""
        radii = {"": 0.0}
        if self.key.bodies:
            radii.update({f" ({n})": r for n, r in zip(BODY_NAMES, bodies.radii, strict=True)})
        for b in range(self.key.n_boxes):
            for suffix, radius in radii.items():
                rows = self.groups[f"keep-out box {b}{suffix}"]
                stride = 3 if suffix == "" else 5
                mask = np.arange(rows.stop - rows.start) % stride != 0
                lbg[rows][mask] = clearance + radius

    def floor_bounds(self, lbg: np.ndarray, z_min: float, bodies: Bodies | None) -> None:
        r"""Write the floor into the lower bounds ``lbg``, in place: the tip's :math:`z \ge
        z_{min}`; with bodies each capsule's lowest point above it, :math:`z \ge z_{min} + r_t`
        at the tool's near end and :math:`z \ge z_{min} + \max(r_t, r_w)` at G (the end both
        capsules share; the wrist's other end O3 is :math:`L_3` above G)."""
        lbg[self.groups["floor"]] = z_min
        if "floor (bodies)" in self.groups:
            rows = self.groups["floor (bodies)"]
            n = (rows.stop - rows.start) // 2
            lbg[rows] = np.concatenate([np.full(n, z_min + bodies.tool_radius),
                                        np.full(n, z_min + max(bodies.radii))])

    def limit_parameters(self, limits: MotionLimits) -> np.ndarray:
        """The inverse bounds of the limits' NLP rows, in the order of :attr:`terms`."""
        terms = nlp_terms(limits)
        if Structure.kinds(terms) != self.key.limit_kinds:
            raise InvalidInputError("limits: not of the kinds this transcription was built for")
        return np.concatenate([1.0 / np.asarray(t.bound, dtype=float) for t in terms]) \
            if terms else np.zeros(0)

    def limit_bounds(self, limits: MotionLimits, acc_scale: np.ndarray, lbx: np.ndarray,
                     ubx: np.ndarray) -> None:
        """Write the limits that bound a decision variable directly (``state_variable`` "qd":
        the rates ``W`` at every node; "qdd": the accelerations ``U`` on every interval) into
        the variable bounds ``lbx, ubx``, in place; several limits on one variable: the
        smallest."""
        N = self.key.n_intervals
        for term in limits.terms:
            if term.state_variable is None:
                continue
            name, scale, n = {"qd": ("W", self.qd_scale, N + 1),
                              "qdd": ("U", acc_scale, N)}[term.state_variable]
            w = np.tile(np.asarray(term.bound, dtype=float) / scale, n)
            sl = self.slices[name]
            ubx[sl] = np.minimum(ubx[sl], w)
            lbx[sl] = np.maximum(lbx[sl], -w)


def nlp_terms(limits: MotionLimits) -> tuple:
    """The limits the free-path NLP imposes as constraint rows: all but those that bound one of
    its decision variables directly (those are variable bounds, :meth:`Transcription.limit_bounds`)."""
    return tuple(t for t in limits.terms if t.state_variable is None)


def box_multipliers(box: KeepOutBox, tip: np.ndarray) -> np.ndarray:
    r"""Multipliers (6, n) certifying the distance of points (n, 3) to a box: the unit vector
    from the nearest box point, split into :math:`\lambda_{hi} = \max(d, 0)`,
    :math:`\lambda_{lo} = \max(-d, 0)`; for a point inside, the nearest face's. The initial
    guess of the multipliers ``L`` of a :class:`Transcription`."""
    diff = tip - np.clip(tip, box.lo, box.hi)
    norm = np.linalg.norm(diff, axis=1)
    unit = np.where(norm[:, None] > 0.0, diff / np.where(norm > 0.0, norm, 1.0)[:, None], 0.0)
    inside = norm == 0.0
    if inside.any():
        faces = np.hstack([box.hi - tip[inside], tip[inside] - box.lo])
        f = np.argmin(faces, axis=1)
        sign = np.where(f < 3, 1.0, -1.0)
        unit[np.flatnonzero(inside), f % 3] = sign
    return np.vstack([np.maximum(unit, 0.0).T, np.maximum(-unit, 0.0).T])
