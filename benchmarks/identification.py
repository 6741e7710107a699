"""Identification: held-out torque error of random robots, each with its own noise and held-out
motion, beside the prior model's error, and the swing's friction against its statistical floor.

Run: ``python benchmarks/identification.py [--robots 12] [--samples 30] [--random]``. The
excitation is optimised once on the prior (``wu2017``; 5 harmonics, T = 4 s, limits at
``--samples`` points during the solve, verified at 250 Hz after). Robot ``i`` has the masses of
payload, platform, arms, forearms and tool each scaled by a factor log-uniform in 1.15-6
(``random_scales(i)``) and ``IdentificationConfig(seed=i)``: its own torque noise (0.5 % of each
limit) and its own held-out motion, so the robots are also independent noise draws. Printed: the
excitation per joint (range, peak speed and torque over their limits, speed reversals), the
held-out RMS error over the peak torque per joint for each robot (identified and prior), the worst
and median over the robots, the swing's Coulomb friction (least squares with its standard error,
consistent, truth) and the Cramer-Rao floor ``sigma / sqrt(N)`` of any unbiased estimate of it.
``--random`` adds the random Fourier series IPOPT starts from, for the same robots.
``--draws K --draw-robots 0,3,8`` repeats the identification of those robots with ``K`` fresh
noise draws on the same MuJoCo log and held-out motion: how often the swing is above 2 % for
one robot, which a single draw per robot cannot say.
"""

from __future__ import annotations

import argparse
import time

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.design import JOINT_NAMES
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.mjcf import MujocoModel
from hybrid5.kinematics.regressor import Regressor, standard_parameters
from hybrid5.optim.identification import base_parameters, identify
from hybrid5.studies.identification import (
    IdentificationConfig,
    held_out_motion,
    plan_excitation,
    random_scales,
    run_identification,
    simulated_log,
    true_design,
)


def _row(label: str, values) -> str:
    return f"  {label:<22}" + "".join(f"{100 * v:8.2f}" for v in values)


def noise_draws(config, planned, reg, base, robot: int, draws: int) -> np.ndarray:
    """Held-out RMS error / peak (draws, 5) of robot ``robot`` over ``draws`` noise draws."""
    truth = true_design(reg.dynamics.design, random_scales(robot))
    model = MujocoModel(truth)
    log = simulated_log(model, reg.dynamics, planned.trajectory, config.rate, 0.0, 0)
    held = simulated_log(model, reg.dynamics, held_out_motion(IdentificationConfig(seed=robot)),
                         config.rate, 0.0, 0)
    sigma = config.noise * truth.drives.peak_torque
    true = held["tau_true"]
    out = []
    for draw in range(draws):
        noise = np.random.default_rng(1000 + draw).normal(size=log["tau"].shape) * sigma
        res = identify(reg, log["q"], log["qd"], log["qdd"], log["tau"] + noise, base=base)
        pred = Dynamics(Robot(res.design), jit=False).inverse_dynamics(held["q"], held["qd"],
                                                                       held["qdd"])
        out.append(np.sqrt(((pred - true) ** 2).mean(axis=0)) / np.abs(true).max(axis=0))
    return np.array(out)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--robots", type=int, default=12)
    parser.add_argument("--samples", type=int, default=IdentificationConfig().samples)
    parser.add_argument("--random", action="store_true", help="also the random Fourier series")
    parser.add_argument("--draws", type=int, default=0, help="noise draws per robot of --draw-robots")
    parser.add_argument("--draw-robots", default="0,3,8")
    args = parser.parse_args()
    config = IdentificationConfig(samples=args.samples)
    prior = Design.load(config.design)
    reg = Regressor(Dynamics(Robot(prior), jit=False))
    base = base_parameters(reg)
    start = time.perf_counter()
    planned = plan_excitation(config, reg, base)
    elapsed = time.perf_counter() - start
    times = planned.stats.times
    print(f"excitation: {planned.message}, {elapsed:.1f} s (build {times['build']:.1f}, solve "
          f"{times['solve']:.1f}, verify {times['verify']:.1f}); condition number at 250 Hz "
          f"{planned.condition:.1f} (random start {planned.condition_start:.1f})")
    print("excitation per joint: range (rad), peak speed / limit, peak torque / limit (prior), "
          "speed reversals")
    t = planned.trajectory.times(config.rate)
    motion = reg.dynamics.task_inverse_dynamics(*planned.trajectory.poses(t))
    drives = prior.drives
    for j, name in enumerate(JOINT_NAMES):
        qd = motion.qd[:, j]
        reversals = np.count_nonzero(np.diff(np.sign(qd[np.abs(qd) > 1e-6])))
        print(f"  {name:<7} {np.ptp(motion.q[:, j]):6.2f} {np.abs(qd).max() / drives.max_speed[j]:6.2f}"
              f" {np.abs(motion.tau[:, j]).max() / drives.peak_torque[j]:7.3f} {reversals:4d}")

    print("held-out RMS error / peak torque (%):" + "".join(f"{n:>8}" for n in JOINT_NAMES))
    ident, nominal, rand, coulomb = [], [], [], []
    k = base.names.index("coulomb_alpha")
    for robot in range(args.robots):
        scales = random_scales(robot)
        study = run_identification(IdentificationConfig(scales=scales, samples=args.samples,
                                                        seed=robot), excitation=planned, base=base)
        ident.append(study.rms_error(study.predicted))
        nominal.append(study.rms_error(study.nominal))
        res = study.result
        coulomb.append((res.beta[k], res.standard_error[k], res.beta_consistent[k],
                        base.of(standard_parameters(study.truth))[k]))
        factors = ", ".join(f"{b} x{v:.2f}" for b, v in scales.items())
        peak = np.abs(study.held_out["tau_true"][:, 3]).max()
        print(f"robot {robot} ({factors}); swing held-out peak {peak:.2f} N m; truth's worst "
              f"limit {study.truth_verification.worst.name} at {study.truth_verification.worst.ratio:.2f}")
        print(_row("identified", ident[-1]))
        print(_row("prior", nominal[-1]))
        if args.random:
            other = run_identification(IdentificationConfig(scales=scales, max_iter=0, seed=robot),
                                       base=base)
            rand.append(other.rms_error(other.predicted))
            print(_row("identified, random", rand[-1]))
    print(f"over the {args.robots} robots:" + "".join(f"{n:>8}" for n in JOINT_NAMES))
    for label, e in (("identified, worst", np.max(ident, axis=0)),
                     ("identified, median", np.median(ident, axis=0)),
                     ("prior, least", np.min(nominal, axis=0)),
                     ("prior, median", np.median(nominal, axis=0))):
        print(_row(label, e))
    if rand:
        print(_row("random, worst", np.max(rand, axis=0)))
        print(_row("random, median", np.median(rand, axis=0)))
    swing = np.array(ident)[:, 3]
    print(f"swing above 2 %: {np.count_nonzero(swing > 0.02)} of {args.robots}; above 1 %: "
          f"{np.count_nonzero(swing > 0.01)}")
    c = np.array(coulomb)
    sigma = config.noise * drives.peak_torque[3]
    print(f"swing Coulomb friction (N m), truth {c[0, 3]:.4f}: least squares mean {c[:, 0].mean():.4f},"
          f" scatter {c[:, 0].std():.4f} (standard error {c[:, 1].mean():.4f}); consistent mean "
          f"{c[:, 2].mean():.4f}, scatter {c[:, 2].std():.4f}, RMS error "
          f"{np.sqrt(((c[:, 2] - c[:, 3]) ** 2).mean()):.4f}")
    print(f"Cramer-Rao floor of any unbiased estimate, sigma / sqrt(N) = {sigma:.3f} / "
          f"sqrt({t.size}) = {sigma / np.sqrt(t.size):.4f} N m")

    for robot in [int(r) for r in args.draw_robots.split(",")] if args.draws else []:
        e = 100 * noise_draws(config, planned, reg, base, robot, args.draws)[:, 3]
        print(f"robot {robot}, {args.draws} noise draws: swing median {np.median(e):.2f} %, worst "
              f"{e.max():.2f} %, above 2 % in {np.count_nonzero(e > 2)}, above 1 % in "
              f"{np.count_nonzero(e > 1)}")


if __name__ == "__main__":
    main()
