"""The solvers of one TOPP grid: TOPP-RA (toppra, seidel LPs) and the diagnosis of an infeasible
grid (which gridpoint, which limit)."""

from __future__ import annotations

import logging
import math
from dataclasses import dataclass

import numpy as np

from ..paths import JointPath
from ..status import InfeasibleError, SolverError, Status, from_toppra
from .constraints import PathConstraints
from .passes import compiled_passes

__all__ = ["Profile", "raise_infeasible", "reachability_passes", "solve_toppra",
           "static_infeasibility"]


@dataclass
class Profile:
    """Squared path speeds on the grid from one solver (``x`` (N+1,), NaN when it failed) and
    toppra's controllable sets ``controllable`` (N+1, 2) when it ran."""

    x: np.ndarray
    status: Status
    message: str
    solver: str
    iterations: int
    controllable: np.ndarray | None = None


def solve_toppra(cons: PathConstraints, sd_start: float, sd_end: float, *,
                 stock: bool = False, compiled: bool = False) -> Profile:
    """TOPP-RA on precomputed coefficients.

    By default the passes run in :func:`reachability_passes` on toppra's seidel LP wrapper (the
    same LPs as toppra, without its per-step Python overhead; bit for bit toppra's result).
    ``compiled=True`` runs them in C (:mod:`.passes`: each stage LP by elimination, ~20x
    faster, durations within 1e-9 s of toppra's) when a compiler is available. It is not the
    default because results differing from toppra's in the last bits change where IPOPT goes
    from a TOPP warm start (the free-path planner's keep-out tests fail with it).
    ``stock=True`` runs toppra's own ``compute_parameterization``, the cross-check of the tests.
    """
    import toppra.algorithm as algo  # lazy: toppra imports matplotlib.pyplot at module load
    from toppra.algorithm import ParameterizationReturnCode as Code

    run = compiled_passes() if compiled and not stock else None
    if run is not None:
        sd, K, code = run(cons.a, cons.b, cons.c, np.minimum(cons.xmax, 1e12), np.diff(cons.s),
                          sd_start, sd_end)
        return _profile(cons, sd, K, (Code.Ok, Code.FailUncontrollable, Code.ErrUnknown)[code],
                        "compiled")
    from toppra.constraint import LinearConstraint
    from toppra.interpolator import AbstractGeometricPath

    class GridPath(AbstractGeometricPath):
        """The path interval only: the coefficients are already on the grid."""

        dof = 5
        path_interval = np.array([cons.s[0], cons.s[-1]])

        def __call__(self, path_positions, order=0):  # pragma: no cover - never called
            raise NotImplementedError("coefficients are precomputed")

    class GridConstraint(LinearConstraint):
        """Rows ``a u + b x + c <= 0`` and ``0 <= x <= xmax`` for the whole grid."""

        def __init__(self):
            super().__init__()
            self.identical = True
            self.dof = 5
            self._format_string = f"    hybrid5 grid rows: {cons.a.shape[1]}\n"

        def compute_constraint_params(self, path, gridpoints, *args, **kwargs):
            if not np.array_equal(gridpoints, cons.s):
                raise SolverError("toppra asked for coefficients on another grid")
            m = cons.a.shape[1]
            xbound = np.column_stack([np.zeros_like(cons.xmax),
                                      np.minimum(cons.xmax, 1e12)])
            if m == 0:
                return None, None, None, None, None, None, xbound
            return cons.a, cons.b, cons.c, np.eye(m), np.zeros(m), None, xbound

    if stock:
        instance = algo.TOPPRA([GridConstraint()], GridPath(), gridpoints=cons.s,
                               solver_wrapper="seidel")
        toppra_log = logging.getLogger("toppra")
        level = toppra_log.level
        toppra_log.setLevel(logging.ERROR)  # its failures are reported through our status
        try:
            with np.errstate(invalid="ignore"):  # a failed forward pass leaves NaN speeds
                _, sd, _, K = instance.compute_parameterization(sd_start, sd_end,
                                                                return_data=True)
        finally:
            toppra_log.setLevel(level)
        code = instance.problem_data.return_code
    else:
        # the wrapper TOPPRA would make, without its solver discovery (imports) and grid loop
        from toppra.solverwrapper.cy_seidel_solverwrapper import seidelWrapper

        wrapper = seidelWrapper([GridConstraint()], GridPath(), cons.s, solve_lp1d=True)
        sd, K, code = reachability_passes(wrapper, sd_start, sd_end)
    return _profile(cons, sd, K, code, "seidel")


def _profile(cons: PathConstraints, sd, K, code, lp: str) -> Profile:
    """The :class:`Profile` of the passes' speeds ``sd`` (or None), sets ``K`` and return code;
    ``lp`` names how the stage LPs were solved (``"seidel"`` or ``"compiled"``)."""
    status = from_toppra(code)
    if status is Status.OPTIMAL and sd is not None and np.isfinite(sd).all():
        return Profile(np.asarray(sd) ** 2, status, f"TOPP-RA ({lp}): ok", f"toppra-{lp}",
                        2 * cons.n_stages, K)
    if status is Status.OPTIMAL:
        status = Status.NUMERICAL_ERROR
    return Profile(np.full(cons.s.shape, np.nan), status, f"TOPP-RA ({lp}): {code.value}",
                    f"toppra-{lp}", 2 * cons.n_stages, K)


def reachability_passes(wrapper, sd_start: float, sd_end: float):
    r"""The two passes of TOPP-RA (Pham & Pham 2018, doi:10.1109/TRO.2018.2819195, Alg. 1) on
    toppra's solver wrapper: the same stage LPs, in the same order, with the same arguments and
    the same rounding guards as toppra's ``ReachabilityAlgorithm.compute_parameterization``
    (0.17), so the result is bit-identical, without its per-step Python overhead (array
    allocations, NaN checks on arrays, logging).

    Backward: :math:`K_i = [\min x, \max x]` over stage ``i``'s rows with
    :math:`x + 2\Delta_i u \in K_{i+1}`, :math:`K_N = [\dot s_{end}^2, \dot s_{end}^2]`.
    Forward: the greatest :math:`u_i` keeping :math:`x_{i+1} \in K_{i+1}`,
    :math:`x_{i+1} = \max(x - 10^{-8}, 0.9999 x)` clipped to :math:`K_{i+1}`; a failed stage is
    retried with :math:`x_i` reduced (at most ``MAX_TRIES`` times).

    Returns
    -------
    sd : (N+1,) array or None
        Path speeds (m/s), NaN after a failed forward pass; None when uncontrollable.
    K : (N+1, 2) array
        Controllable sets of :math:`x = \dot s^2`.
    code : toppra ParameterizationReturnCode
    """
    from toppra.algorithm import ParameterizationReturnCode as Code
    from toppra.constants import MAX_TRIES, SMALL, TINY

    n = wrapper.get_no_stages()
    # Python floats in the loops: the same IEEE doubles as numpy's scalars, without their cost
    deltas = wrapper.get_deltas().tolist()
    solve = wrapper.solve_stagewise_optim
    nan = math.nan
    k_lo, k_hi = [0.0] * (n + 1), [0.0] * (n + 1)
    k_lo[n] = k_hi[n] = float(sd_end**2)
    g_upper = np.zeros(wrapper.get_no_vars())
    g_upper[0], g_upper[1] = 1e-9, -1.0
    g_lower = -g_upper
    wrapper.setup_solver()
    lo, hi = k_lo[n], k_hi[n]
    for i in range(n - 1, -1, -1):
        hi_i = float(solve(i, None, g_upper, nan, nan, lo, hi)[1])
        lo_i = float(solve(i, None, g_lower, nan, nan, lo, hi)[1])
        lo, hi = (0.0 if lo_i < 0 else lo_i), hi_i
        k_lo[i], k_hi[i] = lo, hi
        if lo != lo or hi != hi:  # NaN: toppra stops here, the set uncomputable
            return None, np.column_stack([k_lo, k_hi]), Code.FailUncontrollable
    wrapper.close_solver()
    K = np.column_stack([k_lo, k_hi])
    x_start = float(sd_start**2)
    if x_start + SMALL < k_lo[0] or k_hi[0] + SMALL < x_start:
        return None, K, Code.FailUncontrollable
    xs = [x_start] + [0.0] * n
    g = np.zeros(wrapper.get_no_vars())
    g[1] = -1.0
    tries = 0
    wrapper.setup_solver()
    i = 0
    while i < n:
        g[0] = -2 * deltas[i]
        x = xs[i]
        u = nan if x != x else float(solve(i, None, g, x, x, k_lo[i + 1], k_hi[i + 1])[0])
        if u != u:
            if tries >= MAX_TRIES:
                xs[i + 1:] = [nan] * (n - i)
                break
            xs[i] = max(xs[i] - TINY, 0.999 * xs[i])
            tries += 1
            continue
        tries = 0
        x_next = xs[i] + 2 * deltas[i] * u
        x_next = max(x_next - TINY, 0.9999 * x_next)
        xs[i + 1] = min(k_hi[i + 1], max(k_lo[i + 1], x_next))
        i += 1
    wrapper.close_solver()
    with np.errstate(invalid="ignore"):
        sd = np.sqrt(xs)
    return sd, K, Code.ErrUnknown if np.isnan(sd).any() else Code.Ok


def static_infeasibility(cons: PathConstraints) -> tuple[int, str] | None:
    """First gridpoint whose feasible set in ``(u, x >= 0)`` is empty, and the binding rows.

    Solves the 2-variable LP ``max x`` at each gridpoint only where the check at rest
    (``x = 0``) fails, so the usual case costs one vectorised pass.
    """
    from scipy.optimize import linprog

    a, c = cons.a, cons.c
    tiny = 1e-12
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = -c / a
    upper = np.where(a > tiny, ratio, np.inf).min(axis=1)
    lower = np.where(a < -tiny, ratio, -np.inf).max(axis=1)
    flat_bad = ((np.abs(a) <= tiny) & (c > 1e-9)).any(axis=1)
    suspects = np.flatnonzero(flat_bad | (lower > upper))
    for i in suspects:
        res = linprog([0.0, -1.0], A_ub=np.column_stack([a[i], cons.b[i]]), b_ub=-c[i],
                      bounds=[(None, None), (0.0, min(cons.xmax[i], 1e12))], method="highs")
        if res.status == 2:  # infeasible
            at_rest = a[i] * 0.0 + c[i]
            flat = np.flatnonzero((np.abs(a[i]) <= tiny) & (at_rest > 1e-9))
            if flat.size:
                names = [cons.labels[k] for k in flat[:2]]
            else:
                names = [cons.labels[int(np.argmax(np.where(a[i] < -tiny, ratio[i], -np.inf)))],
                         cons.labels[int(np.argmin(np.where(a[i] > tiny, ratio[i], np.inf)))]]
            return int(i), " and ".join(dict.fromkeys(names))
    return None


def raise_infeasible(cons: PathConstraints, profile: Profile | None, joint_path: JointPath):
    found = static_infeasibility(cons)
    if found is not None:
        i, which = found
        where = float(cons.s[i])
        raise InfeasibleError(
            f"no admissible motion at s = {where:.6g} m of {joint_path.length:.6g} m "
            f"(gridpoint {i}): {which} cannot be met even at rest", where=where, which=which,
            index=i)
    K = None if profile is None else profile.controllable
    failed = np.zeros(0, dtype=int) if K is None else np.flatnonzero(np.isnan(K).any(axis=1))
    i = int(failed.max()) if failed.size else 0
    where = float(cons.s[i])
    raise InfeasibleError(
        f"no admissible velocity profile: the path cannot be followed from s = {where:.6g} m "
        f"(gridpoint {i}) with the given boundary speeds", where=where,
        which="boundary path speeds / deceleration limits", index=i)

