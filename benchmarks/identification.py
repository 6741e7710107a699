"""Identification: the optimised excitation against the random Fourier series it starts from, on
the condition number and on the held-out torque error of random robots.

Run: ``python benchmarks/identification.py [--robots 5] [--samples 20]``. The excitation is
optimised once on the prior (``wu2017``; 5 harmonics, T = 4 s, limits at ``--samples`` points
during the solve, verified at 250 Hz after); both series then log each simulated robot (masses of
payload, platform, arms, forearms and tool each scaled by a factor log-uniform in 1.15-6, seeds
0, 1, ...), MuJoCo torques with noise of 0.5 % of each limit, and the identified models predict
the same held-out motion. Printed: the optimisation time, both condition numbers and their ratio,
the held-out RMS error over the peak torque per joint for each robot and excitation, and the
prior's.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.regressor import Regressor
from hybrid5.optim.identification import base_parameters
from hybrid5.optim.identification.excitation import trajectory_condition
from hybrid5.studies.identification import (
    IdentificationConfig,
    plan_excitation,
    random_scales,
    run_identification,
)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", type=int, default=5)
    parser.add_argument("--samples", type=int, default=IdentificationConfig().samples)
    args = parser.parse_args()
    config = IdentificationConfig(samples=args.samples)
    reg = Regressor(Dynamics(Robot(Design.load(config.design)), jit=False))
    base = base_parameters(reg)
    start = time.perf_counter()
    planned = plan_excitation(config, reg, base)
    elapsed = time.perf_counter() - start
    worst = planned.verification.worst
    print(f"excitation: {planned.message}, {elapsed:.1f} s (build {planned.stats.times['build']:.1f},"
          f" solve {planned.stats.times['solve']:.1f}, verify {planned.stats.times['verify']:.1f});"
          f" worst limit {worst.name} at {worst.ratio:.2f}")
    cond_random = planned.condition_start
    print(f"condition number at 250 Hz: optimised {planned.condition:.1f}, random Fourier "
          f"{cond_random:.1f}, random/optimised {cond_random / planned.condition:.1f}")
    check, _, _ = trajectory_condition(reg, base, planned.trajectory, config.rate)
    assert np.isclose(check, planned.condition)
    print("held-out RMS error / peak torque (%): theta1 theta2 theta3 alpha beta")
    worst_opt = np.zeros(5)
    worst_rand = np.zeros(5)
    for robot in range(args.robots):
        scales = random_scales(robot)
        opt = run_identification(IdentificationConfig(scales=scales, samples=args.samples),
                                 excitation=planned, base=base)
        rand = run_identification(IdentificationConfig(scales=scales, max_iter=0), base=base)
        e_opt, e_rand = opt.rms_error(opt.predicted), rand.rms_error(rand.predicted)
        worst_opt, worst_rand = np.maximum(worst_opt, e_opt), np.maximum(worst_rand, e_rand)
        factors = ", ".join(f"{k} x{v:.2f}" for k, v in scales.items())
        print(f"robot {robot} ({factors}); truth's worst limit on the excitation "
              f"{opt.truth_verification.worst.name} at {opt.truth_verification.worst.ratio:.2f}")
        for label, e in (("optimised", e_opt), ("random", e_rand),
                         ("prior", opt.rms_error(opt.nominal))):
            print(f"  {label:<10}" + "".join(f"{100 * v:7.2f}" for v in e))
    print("worst over the robots:")
    for label, e in (("optimised", worst_opt), ("random", worst_rand)):
        print(f"  {label:<10}" + "".join(f"{100 * v:7.2f}" for v in e))
    print(f"  random/optimised swing error: {worst_rand[3] / worst_opt[3]:.1f}")


if __name__ == "__main__":
    main()
