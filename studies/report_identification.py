"""The report's section "Dynamic identification" (:mod:`.identification`), registered in
:data:`.report_sections.SECTIONS`, and its figures.

A quick report identifies from the random Fourier excitation (no IPOPT solve, a few seconds);
the full report optimises the excitation first (IPOPT, a few minutes on a loaded machine).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics import Robot
from hybrid5.kinematics.design import JOINT_NAMES
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.regressor import Regressor, standard_parameters

from .identification import IdentificationConfig, IdentificationStudy, run_identification
from .report_base import Numbers, ReportConfig, Section, table

__all__ = ["IdentificationNumbers", "plot_condition", "plot_prediction", "plot_residuals",
           "section_identification"]


@dataclass(frozen=True)
class IdentificationNumbers(Numbers):
    """Key numbers of the identification study.

    Attributes
    ----------
    base_parameters : int
        Number of base parameters.
    condition, condition_random : float
        Condition number of the log's base regressor (weighted, columns normalised), and of the
        random Fourier series the optimiser starts from (NaN in a quick report, which logs
        that random series itself).
    identified_rms_over_peak, nominal_rms_over_peak : list of float
        Held-out torque RMS error over the held-out peak torque, per joint, of the identified
        and of the prior model.
    noise_over_limit : float
        Torque noise (standard deviation over each torque limit).
    excitation_verified : bool or None
        The optimised excitation passed the verification (None in a quick report).
    """

    base_parameters: int
    condition: float
    condition_random: float
    identified_rms_over_peak: list
    nominal_rms_over_peak: list
    noise_over_limit: float
    excitation_verified: bool | None


def plot_prediction(study: IdentificationStudy):
    """Held-out torques per joint: measured, identified model and prior model (N·m over s)."""
    import matplotlib.pyplot as plt

    h = study.held_out
    fig, axes = plt.subplots(5, 1, figsize=(9, 11), sharex=True, layout="constrained")
    for j, ax in enumerate(axes):
        ax.plot(h["t"], h["tau"][:, j], color="0.75", lw=0.8, label="measured (with noise)")
        ax.plot(h["t"], h["tau_true"][:, j], color="k", lw=1.6, label="true (MuJoCo)")
        ax.plot(h["t"], study.predicted[:, j], color="C0", lw=1.0, ls="--", label="identified")
        ax.plot(h["t"], study.nominal[:, j], color="C3", lw=1.0, ls=":", label="prior (wu2017)")
        ax.set_ylabel(f"tau {JOINT_NAMES[j]} (N·m)")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].legend(loc="lower left", bbox_to_anchor=(0.0, 1.02), ncol=4, frameon=False)
    fig.suptitle("Held-out motion: measured and predicted joint torques")
    return fig


def plot_residuals(study: IdentificationStudy):
    """Held-out prediction error against the true torques, over each joint's peak (%)."""
    import matplotlib.pyplot as plt

    h = study.held_out
    peak = np.abs(h["tau_true"]).max(axis=0)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
    for j in range(5):
        axes[0].plot(h["t"], 100 * (study.predicted[:, j] - h["tau_true"][:, j]) / peak[j],
                     lw=0.9, label=JOINT_NAMES[j])
    axes[0].set_xlabel("time (s)")
    axes[0].set_ylabel("identified - true (% of peak torque)")
    axes[0].set_title("Identified model, held-out motion")
    axes[0].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    axes[0].grid(alpha=0.3)
    x = np.arange(5)
    axes[1].bar(x - 0.2, 100 * study.rms_error(study.nominal), 0.4, color="C3", label="prior")
    axes[1].bar(x + 0.2, 100 * study.rms_error(study.predicted), 0.4, color="C0",
                label="identified")
    axes[1].axhline(2.0, color="k", lw=0.8, ls="--", label="2 %")
    axes[1].set_xticks(x, JOINT_NAMES)
    axes[1].set_yscale("log")
    axes[1].set_ylabel("RMS error (% of peak torque)")
    axes[1].set_title("Held-out RMS torque error")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.suptitle("Torque residuals")
    return fig


def plot_condition(study: IdentificationStudy, random_condition: float):
    """Condition numbers of the excitation and the singular values of its base regressor."""
    import matplotlib.pyplot as plt

    log = study.log
    reg = Regressor(Dynamics(Robot(study.prior), jit=False))
    Yb = study.result.base.columns(reg(log["q"], log["qd"], log["qdd"]))
    A = (Yb / study.prior.drives.peak_torque[None, :, None]).reshape(-1, Yb.shape[-1])
    s = np.linalg.svd(A / np.linalg.norm(A, axis=0), compute_uv=False)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
    axes[0].semilogy(np.arange(1, s.size + 1), s / s[0], "o-", color="C0")
    axes[0].set_xlabel("index")
    axes[0].set_ylabel("singular value / largest")
    axes[0].set_title("Logged excitation: base regressor spectrum")
    axes[0].grid(alpha=0.3, which="both")
    labels, values = ["logged (random Fourier)"], [s[0] / s[-1]]
    if np.isfinite(random_condition):
        labels = ["random Fourier (IPOPT's start)", "optimised (IPOPT)"]
        values.insert(0, random_condition)
    axes[1].bar(labels, values, color=["C7", "C0"][-len(values):])
    axes[1].axhline(100.0, color="k", lw=0.8, ls="--", label="bound 100")
    axes[1].set_ylim(0, 1.2 * max(100.0, *values))
    axes[1].set_ylabel("condition number")
    axes[1].set_title("Condition number (rows / torque limit, unit columns)")
    axes[1].legend(loc="upper left", bbox_to_anchor=(1.0, 1.0), frameon=False)
    fig.suptitle("Excitation")
    return fig


def section_identification(config: ReportConfig) -> Section:
    """Identify from a MuJoCo-simulated log and predict a held-out motion."""
    cfg = IdentificationConfig(design=config.design, max_iter=0 if config.quick else 300)
    study = run_identification(cfg)
    res, exc = study.result, study.excitation
    random_condition = float("nan") if exc is None else exc.condition_start
    numbers = IdentificationNumbers(
        base_parameters=res.base.count, condition=res.condition,
        condition_random=random_condition,
        identified_rms_over_peak=study.rms_error(study.predicted).tolist(),
        nominal_rms_over_peak=study.rms_error(study.nominal).tolist(),
        noise_over_limit=cfg.noise,
        excitation_verified=None if exc is None else exc.verification.passed)
    rows = [[d["name"], d["unit"], f"{b:.5g}", f"{s:.2g}", f"{c:.5g}", f"{t:.5g}", d["combination"]]
            for d, b, s, c, t in zip(res.base.describe(), res.beta, res.standard_error,
                                     res.beta_consistent,
                                     res.base.of(standard_parameters(study.truth)), strict=True)]
    errors = [[n, f"{100 * a:.2f}", f"{100 * b:.1f}"]
              for n, a, b in zip(JOINT_NAMES, numbers.identified_rms_over_peak,
                                 numbers.nominal_rms_over_peak, strict=True)]
    how = ("the random Fourier series (quick report)" if exc is None else
           f"the IPOPT-optimised Fourier series, condition number {exc.condition:.1f} against "
           f"{exc.condition_start:.1f} for the random series it started from, within every "
           f"limit by the verification: {exc.verification.passed}")
    text = f"""\
A robot whose masses differ from `{study.prior.name}` (factors {cfg.scales}, with friction) is
simulated by MuJoCo from the MJCF export; its 4 s log at {cfg.rate:g} Hz along {how} carries
torque noise of {100 * cfg.noise:g} % of each limit. The {res.base.count} base parameters
(weighted least squares, standard errors) and the physically consistent body model (cvxpy with
Clarabel) follow; the identified design then predicts a held-out motion.

{table(["base parameter", "unit", "WLS", "std err", "consistent", "true", "stands for"], rows)}

Held-out torque RMS error (% of each joint's peak torque), against the true torques:

{table(["joint", "identified", "prior model"], errors)}

Condition number of the logged base regressor: {res.condition:.1f}. `hybrid5 excite` writes
the excitation, `hybrid5 identify` reads the log (docs/identification.md).
"""
    return Section("identification", "Dynamic identification", text,
                   {"identification_torques": plot_prediction(study),
                    "identification_residuals": plot_residuals(study),
                    "identification_condition": plot_condition(study, random_condition)},
                   {}, numbers)

