"""Calibration: chosen (D-optimal) against random poses on the held-out error at equal N, and the
cost of the error model's Jacobian against finite differences.

Run: ``python benchmarks/calibration.py [--robots 10] [--n 30 40 60]``. For each N, simulated
as-built robots (lengths within +-1 mm, angles and encoder zeros within +-0.3 deg, 10 um tracker
noise) are calibrated on N greedy D-optimal poses and on N random poses from the same 600
candidates, and both fits are measured on the same 200 held-out poses; the mean held-out RMS
errors and their ratio are printed. Then the CasADi tool-tip Jacobian of 1000 poses is timed
against central finite differences of the same numpy kernel (54 evaluations).
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.optim.calibration import candidate_joints, parameter_vector, tip_jacobian, tips
from hybrid5.studies.calibration import compare_pose_selection


def best_time(fn, repeat: int = 5) -> float:
    best = np.inf
    for _ in range(repeat):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def finite_differences(joints, v, step=1e-7):
    out = np.empty((joints.shape[0], 3, v.size))
    for k in range(v.size):
        up, down = v.copy(), v.copy()
        up[k] += step
        down[k] -= step
        out[:, :, k] = (tips(joints, up) - tips(joints, down)) / (2 * step)
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", type=int, default=10)
    parser.add_argument("--n", type=int, nargs="+", default=[30, 40, 60])
    args = parser.parse_args()
    design = Design.load("wu2017")
    print(f"held-out tool-tip RMS error after calibration, mean of {args.robots} robots (um)")
    print(f"{'N':>4} {'chosen':>10} {'random':>10} {'random/chosen':>14} {'chosen better':>14} "
          f"{'predicted chosen':>17} {'predicted random':>17}")
    for n in args.n:
        c = compare_pose_selection(design, n, robots=args.robots, seed=n)
        wins = int(np.sum(c.chosen_rms < c.random_rms))
        print(f"{n:>4} {1e6 * c.chosen_rms.mean():>10.2f} {1e6 * c.random_rms.mean():>10.2f} "
              f"{c.random_rms.mean() / c.chosen_rms.mean():>14.2f} {wins:>9} of {args.robots} "
              f"{1e6 * c.predicted_chosen:>17.2f} {1e6 * c.predicted_random:>17.2f}")
    joints = candidate_joints(Robot(design), 1000, np.random.default_rng(0))
    v = parameter_vector(design)
    ours = best_time(lambda: tip_jacobian(joints, v))
    base = best_time(lambda: finite_differences(joints, v))
    gap = np.abs(tip_jacobian(joints, v) - finite_differences(joints, v)).max()
    print(f"tool-tip Jacobian of 1000 poses: CasADi {1e3 * ours:.2f} ms, finite differences "
          f"{1e3 * base:.2f} ms, ratio {base / ours:.2f}; largest difference {gap:.2e} m")


if __name__ == "__main__":
    main()
