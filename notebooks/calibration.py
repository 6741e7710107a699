# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Calibration and tolerance analysis of the as-built `wu2017`
#
# A built robot is not its drawing: each arm's hinge radius and azimuth, the platform joints,
# the arm and forearm lengths, the encoder zeros and the wrist offsets differ by tenths of a
# millimetre and tenths of a degree (the `[as_built]` table of a design file, 27 parameters).
# This notebook simulates such a robot, shows which parameters tool-tip measurements can tell
# apart, calibrates it from 60 measured poses, compares chosen and random measurement poses at
# equal N, and propagates the tolerances to the tool tip over the workspace. Set
# `HYBRID5_QUICK=1` for a fast run; figures go to `$HYBRID5_FIGURES` (default `figures/`).

# %%
import os
from pathlib import Path

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.files import save_figure
from hybrid5.optim.calibration import candidate_joints, identifiability, parameter_vector, tips
from hybrid5.studies import calibration as cal
from hybrid5.studies import tolerance as tol

QUICK = os.environ.get("HYBRID5_QUICK") == "1"
FIGURES = Path(os.environ.get("HYBRID5_FIGURES", "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)
design = Design.load("wu2017")
robot = Robot(design)
rng = np.random.default_rng(2017)

# %% [markdown]
# ## A simulated as-built robot
# Every length within ±1 mm, every azimuth and encoder zero within ±0.3°. Commanding the
# nominal inverse kinematics, its tool tip misses by millimetres.

# %%
truth = cal.simulate_as_built(design, rng)
test = candidate_joints(robot, 300, rng)
miss = tips(test, parameter_vector(truth)) - tips(test, parameter_vector(design))
print(f"uncalibrated tool-tip error: RMS {1e3 * np.sqrt(np.mean(np.sum(miss**2, axis=1))):.3f} mm, "
      f"max {1e3 * np.linalg.norm(miss, axis=1).max():.3f} mm")

# %% [markdown]
# ## Identifiability
# The SVD of the stacked tool-tip Jacobian (CasADi, scaled by the tolerances) has rank 21 of
# 27: ``R_i`` and ``r_i`` act only through ``R_i - r_i``, the roll encoder zero moves no tool
# tip, and a horizontal offset of the swing axis is the same as moving the three virtual elbows.

# %%
ident = identifiability(candidate_joints(robot, 200, rng), parameter_vector(design))
print(ident.text())

# %% [markdown]
# ## Calibration from 60 measured poses (10 µm tracker noise)
# What `hybrid5 calibrate --in measurements.csv --out calibrated.toml` does, with a 5-fold
# cross-validation on held-out poses.

# %%
joints = candidate_joints(robot, 60, rng)
measured = cal.simulate_measurements(truth, joints, 1e-5, rng)
study = cal.run_calibration(design, joints, measured)
print(study.text())
after = tips(test, parameter_vector(truth)) - tips(test, parameter_vector(study.calibration.design))
print(f"true error on 300 other poses after calibration: RMS "
      f"{1e3 * np.sqrt(np.mean(np.sum(after**2, axis=1))):.4f} mm, "
      f"max {1e3 * np.linalg.norm(after, axis=1).max():.4f} mm")

# %%
ax = cal.plot_errors(study)
save_figure(ax.figure, FIGURES / "calibration_errors.png")
ax = cal.plot_residual_histograms(study)
save_figure(ax.figure, FIGURES / "calibration_residuals.png")

# %% [markdown]
# ## Chosen against random poses at equal N
# 40 greedy D-optimal poses from 600 candidates against 40 random ones, each calibrated robot
# measured on the same 200 held-out poses.

# %%
compare = cal.compare_pose_selection(design, 40, robots=1 if QUICK else 5,
                                     candidates=300 if QUICK else 600, seed=3)
print(f"held-out RMS, chosen: {np.round(compare.chosen_rms * 1e6, 2)} um (mean "
      f"{compare.chosen_rms.mean() * 1e6:.2f}); random: {np.round(compare.random_rms * 1e6, 2)} um "
      f"(mean {compare.random_rms.mean() * 1e6:.2f}); O1 {compare.chosen_o1:.3f} vs "
      f"{compare.random_o1:.3f}; first-order prediction {compare.predicted_chosen * 1e6:.2f} vs "
      f"{compare.predicted_random * 1e6:.2f} um")

# %% [markdown]
# ## Tolerance analysis
# The same tolerances, Monte Carlo (exact) and first order (Jacobian), over a grid at
# z = -0.9 m: the 95th-percentile error map and which tolerance matters most.

# %%
spec = tol.ToleranceSpec.from_dict({
    "tolerances": {"base_radius": 1e-3, "base_azimuth": np.radians(0.3), "platform_radius": 1e-3,
                   "platform_azimuth": np.radians(0.3), "L1": 1e-3, "L2": 1e-3,
                   "encoder_offset": np.radians(0.3), "swing_centre": 1e-3, "tool_length": 1e-3},
    "samples": 300 if QUICK else 4000,
    "grid": {"x": [-0.3, 0.3, 7 if QUICK else 13], "y": [-0.3, 0.3, 7 if QUICK else 13],
             "z": [-0.9, -0.9, 1]}})
tolmap = tol.tolerance_map(design, spec)
print(tol.describe(tolmap))
save_figure(tol.plot_map(tolmap).figure, FIGURES / "tolerance_map.png")
save_figure(tol.plot_ranking(tolmap).figure, FIGURES / "tolerance_ranking.png")
