"""Throughput of the closed-form kinematics against a per-pose loop and a generic numerical solve.

Run: ``python benchmarks/kinematics.py [--n 1000000]``. Prints, from one run on this machine:
vectorised IK and FK on N random reachable poses, the same formulas called pose by pose, and
scipy's ``root`` on the loop-closure equations, with poses/s and ratios, and the round-trip errors
on all N poses.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np
from scipy.optimize import root

from hybrid5.kinematics import Design, Robot, delta, wrist


def reachable_sample(robot: Robot, n: int, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """``n`` uniform joint vectors that assemble within every limit, and their poses."""
    rng = np.random.default_rng(seed)
    lim = robot.design.limits
    joints, poses, have = [], [], 0
    while have < n:
        m = 2 * (n - have) + 1000
        q = np.column_stack([rng.uniform(lim.theta_min, lim.theta_max, (m, 3)),
                             rng.uniform(lim.alpha_min, lim.alpha_max, m), rng.uniform(-np.pi, np.pi, m)])
        x = robot.fk(q)
        ok = ~np.isnan(x[:, 0])
        joints.append(q[ok])
        poses.append(x[ok])
        have += int(ok.sum())
    return np.concatenate(joints)[:n], np.concatenate(poses)[:n]


def best_time(fn, repeat: int = 5, clock=time.perf_counter) -> float:
    """Best of ``repeat`` runs of ``fn()`` (s) on ``clock`` (wall by default)."""
    best = np.inf
    for _ in range(repeat):
        start = clock()
        fn()
        best = min(best, clock() - start)
    return best


def loop_closure_ik(robot: Robot, pose: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Generic baseline: solve |B_i(theta_i) - C_i(p)| = L2 for theta with scipy's root."""
    g = robot.design.geometry
    p = wrist.platform_from_tip(pose[:3], pose[3], g.L3, g.tool_length)

    def residual(theta):
        out = []
        for i in range(3):
            s = delta.virtual_elbow(theta[i], i, g.delta_offset, g.L1)
            out.append(np.sum((np.asarray(p) - np.asarray(s)) ** 2) - g.L2**2)
        return out

    return root(residual, guess, tol=1e-14).x


def loop_closure_fk(robot: Robot, q: np.ndarray, guess: np.ndarray) -> np.ndarray:
    """Generic baseline: solve |p - S_i| = L2 for the platform centre with scipy's root."""
    g = robot.design.geometry
    centres = np.array([delta.virtual_elbow(q[i], i, g.delta_offset, g.L1) for i in range(3)])
    return root(lambda p: np.sum((p - centres) ** 2, axis=1) - g.L2**2, guess, tol=1e-14).x


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=1_000_000, help="number of poses (default 10^6)")
    parser.add_argument("--loop", type=int, default=5000, help="poses for the per-pose loop")
    parser.add_argument("--root", type=int, default=500, help="poses for the scipy root baseline")
    args = parser.parse_args()

    robot = Robot(Design.load("wu2017"))
    joints, poses = reachable_sample(robot, args.n)
    t_ik = best_time(lambda: robot.ik(poses))
    # CPU time, interleaved with the full verdict (every margin, reason and excess: the work
    # Robot.ik did before its fast path, less the output assembly, so the ratio is a lower bound)
    cpu_ik, cpu_full = np.inf, np.inf
    for _ in range(5):
        cpu_ik = min(cpu_ik, best_time(lambda: robot.ik(poses), 1, time.process_time))
        cpu_full = min(cpu_full, best_time(lambda: robot.reachability(poses), 1, time.process_time))
    t_fk = best_time(lambda: robot.fk(joints))
    ik_err = np.abs(robot.ik(poses) - joints).max()
    fk_err = np.abs(robot.fk(robot.ik(poses)) - poses).max()

    sub_j, sub_x = joints[: args.loop], poses[: args.loop]
    t_ik_loop = best_time(lambda: [robot.ik(x) for x in sub_x], repeat=1) / len(sub_x)
    t_fk_loop = best_time(lambda: [robot.fk(q) for q in sub_j], repeat=1) / len(sub_j)

    rj, rx = joints[: args.root], poses[: args.root]
    home = robot.ik_platform([0.0, 0.0, -0.8])
    start = time.perf_counter()
    root_ik = np.array([loop_closure_ik(robot, x, home) for x in rx])
    t_ik_root = (time.perf_counter() - start) / len(rx)
    start = time.perf_counter()
    root_fk = np.array([loop_closure_fk(robot, q, np.array([0.0, 0.0, -0.8])) for q in rj])
    t_fk_root = (time.perf_counter() - start) / len(rj)
    # a local solver started at home may converge to the other elbow branch: count agreement
    root_ik_same = np.mean(np.abs(root_ik - rj[:, :3]).max(axis=1) < 1e-9)
    root_fk_same = np.mean(np.abs(root_fk - robot.points(rj)["O3"]).max(axis=1) < 1e-9)

    rate = {"ik": len(poses) / t_ik, "fk": len(joints) / t_fk}
    print(f"hybrid5 kinematics benchmark, design wu2017, {len(poses):,} random reachable poses")
    print(f"{'method':<38}{'IK poses/s':>14}{'FK poses/s':>14}{'IK ratio':>10}{'FK ratio':>10}")
    rows = [
        ("closed form, vectorised (ours)", rate["ik"], rate["fk"]),
        (f"closed form, per-pose loop ({args.loop})", 1 / t_ik_loop, 1 / t_fk_loop),
        (f"scipy root on loop closure ({args.root})", 1 / t_ik_root, 1 / t_fk_root),
    ]
    for name, ik, fk in rows:
        print(f"{name:<38}{ik:>14,.0f}{fk:>14,.0f}{rate['ik'] / ik:>9.0f}x{rate['fk'] / fk:>9.0f}x")
    print(f"IK by CPU time: {len(poses) / cpu_ik:,.0f} poses/s (target >= 10 M on one core); the "
          f"full verdict with reasons (the path before): {len(poses) / cpu_full:,.0f} poses/s, "
          f"ratio {cpu_full / cpu_ik:.2f}x (a shared machine: load average "
          f"{os.getloadavg()[0]:.1f})")
    print(f"round trip on all {len(poses):,}: max |IK(FK(q)) - q| = {ik_err:.2e} rad, "
          f"max |FK(IK(X)) - X| = {fk_err:.2e} (m, rad)")
    print(f"scipy root agrees with the closed form (1e-9) on {root_ik_same:.1%} of IK and "
          f"{root_fk_same:.1%} of FK solves (the rest: another branch or no convergence)")


if __name__ == "__main__":
    main()
