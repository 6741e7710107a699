"""Inverse-dynamics throughput and path-coefficient build time, against per-state calls.

Run: ``python benchmarks/dynamics.py``. Prints, per measurement, our figure, the baseline and the
ratio. Targets (issue 3): >= 1e5 inverse-dynamics states/s vectorised; A, B, C for a 1000-point
path in <= 10 ms. Timings are the best of a few repetitions after a warm-up (the JIT compile
happens once per ``Dynamics`` object and is reported separately).
"""

from __future__ import annotations

import time

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics


def best(fn, repeat: int = 5) -> float:
    times = []
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def states(robot: Robot, n: int, seed: int = 0):
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-0.2, 0.2, 2 * n), rng.uniform(-0.2, 0.2, 2 * n),
                             rng.uniform(-1.0, -0.8, 2 * n), rng.uniform(-1.0, 1.0, 2 * n),
                             rng.uniform(-3.0, 3.0, 2 * n)])
    q = robot.ik(poses)
    q = q[~np.isnan(q).any(axis=1)][:n]
    return q, rng.normal(0, 2, (n, 5)), rng.normal(0, 20, (n, 5))


def main() -> None:
    robot = Robot(Design.load("wu2017"))
    start = time.perf_counter()
    dyn = Dynamics(robot)
    dyn.inverse_dynamics(*(a[0] for a in states(robot, 1)))
    dyn.path_coefficients(*(a[0] for a in states(robot, 1)))
    print(f"build + JIT compile of inverse dynamics and path coefficients: "
          f"{time.perf_counter() - start:.2f} s (once per Dynamics object)")

    n, n_single = 100_000, 2_000
    q, qd, qdd = states(robot, n)
    t_vec = best(lambda: dyn.inverse_dynamics(q, qd, qdd), repeat=3)
    t_one = best(lambda: [dyn.inverse_dynamics(q[k], qd[k], qdd[k]) for k in range(n_single)],
                 repeat=1) / n_single
    rate, base = n / t_vec, 1.0 / t_one
    print(f"inverse dynamics, {n} states vectorised: {rate:,.0f} states/s; per-state calls: "
          f"{base:,.0f} states/s; ratio {rate / base:.1f}x (target >= 1e5 states/s: "
          f"{'met' if rate >= 1e5 else 'NOT met'})")

    plain = Dynamics(robot, jit=False)
    t_plain = best(lambda: plain.inverse_dynamics(q, qd, qdd), repeat=1)
    print(f"inverse dynamics, {n} states: JIT {t_vec * 1e3:.0f} ms; interpreted CasADi "
          f"{t_plain * 1e3:.0f} ms; ratio {t_plain / t_vec:.1f}x")

    m = 1000
    qp, dq, ddq = q[:m], qd[:m], qdd[:m]
    t_abc = best(lambda: dyn.path_coefficients(qp, dq, ddq), repeat=20)

    def per_point():
        for k in range(m):
            dyn.path_coefficients(qp[k], dq[k], ddq[k])
    t_abc_one = best(per_point, repeat=1)
    print(f"A, B, C for a {m}-point path: {t_abc * 1e3:.2f} ms vectorised; per-point calls "
          f"{t_abc_one * 1e3:.1f} ms; ratio {t_abc_one / t_abc:.0f}x (target <= 10 ms: "
          f"{'met' if t_abc <= 1e-2 else 'NOT met'})")


if __name__ == "__main__":
    main()
