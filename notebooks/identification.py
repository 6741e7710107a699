# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Dynamic identification of the closed chain
#
# Every torque hybrid5 computes rests on the body model of the design file, and for `wu2017` it
# is an assumption. This notebook identifies the body model from a torque log:
#
# 1. the regressor $\tau = Y(q, \dot q, \ddot q)\,\pi$, the derivative of the one closed-chain
#    Lagrangian with respect to the standard parameters, checked against the inverse dynamics;
# 2. the base parameters (QR over random states): which masses lump together;
# 3. an excitation trajectory (finite Fourier series, IPOPT; skipped with `HYBRID5_QUICK=1`,
#    which uses the random series IPOPT starts from, logged at 100 Hz);
# 4. a MuJoCo-simulated log of a robot whose masses differ from `wu2017`, with torque noise,
#    identified by weighted least squares and a physically consistent solution (cvxpy, Clarabel),
#    and the prediction of a held-out motion.
#
# Figures are saved to `$HYBRID5_FIGURES` (default `figures/`).

# %%
import os
from pathlib import Path

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.regressor import PARAMETER_NAMES, Regressor, standard_parameters
from hybrid5.optim.identification import base_parameters, random_joint_states
from hybrid5.studies.identification import IdentificationConfig, run_identification
from hybrid5.studies.report_identification import plot_condition, plot_prediction, plot_residuals

QUICK = os.environ.get("HYBRID5_QUICK") == "1"
FIGURES = Path(os.environ.get("HYBRID5_FIGURES", "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)

# %% [markdown]
# ## The regressor against the inverse dynamics

# %%
design = Design.load("wu2017")
dyn = Dynamics(Robot(design), jit=False)
reg = Regressor(dyn)
q, qd, qdd = random_joint_states(dyn.robot, 50, seed=1)
gap = np.abs(reg(q, qd, qdd) @ standard_parameters(design) - dyn.inverse_dynamics(q, qd, qdd)).max()
print(f"{len(PARAMETER_NAMES)} standard parameters; max |Y pi - tau| = {gap:.2e} N m")

# %% [markdown]
# ## Base parameters

# %%
base = base_parameters(reg)
print(f"{base.count} base parameters")
for d in base.describe():
    print(f"{d['name']:<26} {d['unit']:<10} {d['combination']}")

# %% [markdown]
# ## Identification from a MuJoCo-simulated log, and a held-out motion

# %%
# quick mode: the random series IPOPT starts from, logged at 100 Hz
config = IdentificationConfig(max_iter=0, rate=100.0) if QUICK else IdentificationConfig()
study = run_identification(config)
if study.excitation is not None:
    print(f"excitation: condition number {study.excitation.condition:.1f}, random start "
          f"{study.excitation.condition_start:.1f}, verified: "
          f"{study.excitation.verification.passed}")
print(f"log condition number {study.result.condition:.1f}")
for name, a, b in zip(("theta1", "theta2", "theta3", "alpha", "beta"),
                      study.rms_error(study.predicted), study.rms_error(study.nominal),
                      strict=True):
    print(f"{name:<7} held-out RMS error: identified {100 * a:5.2f} %, prior {100 * b:5.1f} % "
          f"of the peak torque")

# %%
random_condition = float("nan") if study.excitation is None else study.excitation.condition_start
for name, fig in (("identification_torques", plot_prediction(study)),
                  ("identification_residuals", plot_residuals(study)),
                  ("identification_condition", plot_condition(study, random_condition))):
    fig.savefig(FIGURES / f"{name}.png", dpi=100)
print(f"figures in {FIGURES}/")
