"""Benchmark: time-optimal timing of the standard cycle (wu2017) on 1000 uniform gridpoints.

Compares, on the same grid and the same dynamics (:class:`hybrid5.kinematics.dynamics.Dynamics`):

1. ours: :func:`hybrid5.optim.topp.topp` end to end (grid-wide coefficients, TOPP-RA's passes
   on toppra's seidel LPs, verification between gridpoints), the same with the passes in C
   (``solve_toppra(..., compiled=True)``, CPU time), and the solve with coefficients alone;
   beside it the same call on objects built with ``HYBRID5_COMPILE=0`` (the uncompiled joint
   path and the CasADi JIT of the dynamics, the code before the compiled cache), with toppra's
   own ``compute_parameterization`` for the passes (``solve_toppra(..., stock=True)``, the
   code before :func:`hybrid5.optim.topp.solvers.reachability_passes`) and with the former
   check density (11 samples in every
   interval, no path step, no second pass); its duration must agree to 1e-9 s. The shared
   path evaluations of the check stay in the baseline, so it is a little faster than the
   code before was;
2. toppra the stock way: ``SecondOrderConstraint.joint_torque_constraint`` with an ``inv_dyn``
   callback evaluated per gridpoint (three calls per gridpoint) plus ``JointVelocityConstraint``,
   interpolation scheme, on our exact joint path;
3. the convex SOCP (:func:`hybrid5.optim.convex.convex_topp`, cvxpy + Clarabel).

Run: ``python benchmarks/topp.py [--gridpoints 1000] [--repeat 5]``; prints a table and JSON.
"""

from __future__ import annotations

import argparse
import json
import os
import time
from functools import partial

import numpy as np
from timing import best_of


def cpu_time(fn) -> float:
    """CPU time (s) of ``fn()`` in this process."""
    start = time.process_time()
    fn()
    return time.process_time() - start


def main(argv=None) -> dict:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--gridpoints", type=int, default=1000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)

    import toppra.algorithm as algo
    import toppra.constraint as tc
    from toppra.interpolator import AbstractGeometricPath

    from hybrid5.kinematics import Design, Robot
    from hybrid5.kinematics.dynamics import Dynamics
    from hybrid5.optim.convex import convex_topp
    from hybrid5.optim.limits import MotionLimits
    from hybrid5.optim.paths import JointPath, standard_cycle
    from hybrid5.optim.topp import make_grid, path_constraints, topp
    from hybrid5.optim.topp import solve as topp_solve
    from hybrid5.optim.topp.solvers import solve_toppra
    from hybrid5.optim.verify import VERIFY_DENSITY, verify_parameterization

    design = Design.load("wu2017")
    robot = Robot(design)
    lim = MotionLimits.from_design(design)

    def setup():
        """Dynamics and joint path, their functions chosen on a first full solve."""
        dyn = Dynamics(robot)
        jp = JointPath(robot, standard_cycle())
        grid = make_grid(jp, args.gridpoints)
        topp(jp, lim, dynamics=dyn, gridpoints=grid)
        return dyn, jp, grid

    def setup_with(compile_flag):
        previous = os.environ.get("HYBRID5_COMPILE")
        os.environ["HYBRID5_COMPILE"] = compile_flag
        try:
            return setup()
        finally:
            os.environ.pop("HYBRID5_COMPILE")
            if previous is not None:
                os.environ["HYBRID5_COMPILE"] = previous

    dyn_base, jp_base, _ = setup_with("0")
    dyn, jp, grid = setup_with("1")  # compiled at once (a steady state: later runs hit the cache)

    def ours_solve():
        return solve_toppra(path_constraints(jp, grid, lim, dyn), 0.0, 0.0)

    def ours_end_to_end():
        return topp(jp, lim, dynamics=dyn, gridpoints=grid)

    def compiled_passes_end_to_end():
        topp_solve.solve_toppra = partial(solve_toppra, compiled=True)  # the passes in C
        try:
            return topp(jp, lim, dynamics=dyn, gridpoints=grid)
        finally:
            topp_solve.solve_toppra = solve_toppra

    def baseline_end_to_end():
        topp_solve.solve_toppra = partial(solve_toppra, stock=True)  # toppra's own passes
        # the former check: VERIFY_DENSITY samples in every interval, nothing else
        topp_solve.verify_parameterization = partial(verify_parameterization, path_samples=0,
                                                     resample=1)
        try:
            return topp(jp_base, lim, dynamics=dyn_base, gridpoints=grid,
                        verify_density=VERIFY_DENSITY)
        finally:
            topp_solve.solve_toppra = solve_toppra
            topp_solve.verify_parameterization = verify_parameterization

    class StockPath(AbstractGeometricPath):
        dof = 5
        path_interval = np.array([0.0, jp.length])

        def __call__(self, s, order=0):
            return jp(s, order)

    def stock():
        torque = tc.SecondOrderConstraint.joint_torque_constraint(
            lambda q, qd, qdd: dyn.inverse_dynamics(q, qd, qdd),
            np.column_stack([-lim.joint_torque, lim.joint_torque]), np.zeros(5),
            discretization_scheme=1)
        speed = tc.JointVelocityConstraint(np.column_stack([-lim.joint_speed, lim.joint_speed]))
        inst = algo.TOPPRA([torque, speed], StockPath(), gridpoints=grid,
                           solver_wrapper="seidel")
        _, sd, _, _ = inst.compute_parameterization(0.0, 0.0, return_data=True)
        return sd

    def convex():
        return convex_topp(jp, lim, dynamics=dyn, gridpoints=grid)

    t_solve, m_solve, prof = best_of(ours_solve, args.repeat)
    t_e2e, m_e2e, res = best_of(ours_end_to_end, args.repeat)
    t_base, m_base, res_base = best_of(baseline_end_to_end, args.repeat)
    cpu_e2e = min(cpu_time(ours_end_to_end) for _ in range(args.repeat))
    cpu_base = min(cpu_time(baseline_end_to_end) for _ in range(args.repeat))
    cpu_fast = min(cpu_time(compiled_passes_end_to_end) for _ in range(args.repeat))
    res_fast = compiled_passes_end_to_end()
    t_stock, m_stock, sd_stock = best_of(stock, max(1, args.repeat // 2))
    t_cvx, m_cvx, cvx = best_of(convex, max(1, args.repeat // 2))

    def duration(sd):
        return float(np.sum(2 * np.diff(grid) / (sd[1:] + sd[:-1])))

    d_ours = duration(np.sqrt(prof.x))
    out = {
        "gridpoints": int(grid.shape[0]),
        "duration_s": {"ours": d_ours, "ours_end_to_end": res.duration,
                       "toppra_stock": duration(sd_stock), "socp": cvx.solution["duration"]},
        "time_s": {"ours_solve_with_coefficients": t_solve, "ours_end_to_end": t_e2e,
                   "before_end_to_end": t_base, "toppra_stock": t_stock, "socp": t_cvx},
        "median_time_s": {"ours_solve_with_coefficients": m_solve, "ours_end_to_end": m_e2e,
                          "before_end_to_end": m_base, "toppra_stock": m_stock,
                          "socp": m_cvx},
        "cpu_time_s": {"ours_end_to_end": cpu_e2e, "before_end_to_end": cpu_base,
                       "ours_end_to_end_compiled_passes": cpu_fast},
        "duration_difference_compiled_passes": abs(res_fast.duration - res.duration),
        "phases_s": dict(res.stats.times),
        "speedup_vs_before": {"wall": t_base / t_e2e, "cpu": cpu_base / cpu_e2e},
        "duration_difference_vs_before": abs(res.duration - res_base.duration),
        "speedup_vs_stock": {"solve_with_coefficients": t_stock / t_solve,
                             "end_to_end": t_stock / t_e2e},
        "socp_vs_toppra_duration": cvx.solution["duration"] / d_ours - 1.0,
        "verification_max_violation": res.verification.max_violation,
        "verification_samples": {"ours": res.verification.samples,
                                 "before": res_base.verification.samples},
        "load_average": os.getloadavg()[0],
    }
    print(f"standard cycle, wu2017, {out['gridpoints']} gridpoints (best of {args.repeat}; "
          f"load average {os.getloadavg()[0]:.1f} on {os.cpu_count()} cores)")
    for k, v in out["time_s"].items():
        print(f"  {k:32s} {1e3 * v:9.1f} ms")
    print(f"  end to end vs before: {out['speedup_vs_before']['wall']:.2f}x wall, "
          f"{out['speedup_vs_before']['cpu']:.2f}x CPU ({1e3 * cpu_e2e:.1f} vs "
          f"{1e3 * cpu_base:.1f} ms CPU); durations differ by "
          f"{out['duration_difference_vs_before']:.1e} s (must be <= 1e-9); target <= 30 ms "
          "end to end (the machine is shared: wall times are noisy, CPU times less so)")
    print(f"  with the compiled passes (solve_toppra(..., compiled=True)): {1e3 * cpu_fast:.1f} ms "
          f"CPU, {cpu_base / cpu_fast:.2f}x vs before; durations differ by "
          f"{out['duration_difference_compiled_passes']:.1e} s")
    print(json.dumps(out, indent=2))
    return out


if __name__ == "__main__":
    main()
