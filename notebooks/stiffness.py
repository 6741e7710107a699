# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Stiffness and first natural frequency of `wu2017`
#
# The elastostatic model (`hybrid5.kinematics.stiffness`, `docs/stiffness.md`): springs at the
# drives, the arms' bending, the forearm rods and their ball joints. We compute the tool
# stiffness, the deflection under a tool load, the natural frequencies, check the deflection
# against the exact equilibrium and the first frequency against MuJoCo's free vibration, and map
# the first frequency on a slice of the workspace. Set `HYBRID5_QUICK=1` for a coarse run;
# figures go to `$HYBRID5_FIGURES` (default `figures/`).

# %%
import os
from pathlib import Path

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.stiffness import Stiffness
from hybrid5.kinematics.vibration import free_vibration
from hybrid5.studies.report_stiffness import frequency_slice, plot_frequency_slice

QUICK = os.environ.get("HYBRID5_QUICK") == "1"
FIGURES = Path(os.environ.get("HYBRID5_FIGURES", "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)

design = Design.load("wu2017")
robot = Robot(design)
stiffness = Stiffness(robot)
print(stiffness.params)

# %% [markdown]
# ## At the centre of the standard cycle
# Five natural frequencies (Hz), the tool stiffness and the deflection under 10 N down.

# %%
q = robot.ik([0.0, 0.0, -0.85, 0.0, 0.0])
print("frequencies (Hz):", np.round(stiffness.frequencies(q), 2))
print("translational stiffness (N/um):\n", np.round(1e-6 * stiffness.translational(q), 4))
print("deflection under 10 N down (um):",
      np.round(1e6 * stiffness.deflection(q, [0, 0, -10.0, 0, 0])[:3], 2))

# %% [markdown]
# ## The two checks
# The exact equilibrium under a small load against $K^{-1}W$, and MuJoCo's free vibration (rigid
# links, the same joint springs) against the model's first frequency.

# %%
load = np.array([0.004, -0.003, -0.01, 0.0, 0.0])
exact = stiffness.equilibrium(q, load).deflection
linear = stiffness.deflection(q, load)
print("equilibrium vs K^-1 W, relative:", np.linalg.norm(exact - linear) / np.linalg.norm(linear))
run = free_vibration(design, q)
print(f"MuJoCo {run.frequency:.4f} Hz, model {run.predicted:.4f} Hz, "
      f"relative {run.relative_error:+.2e}")

# %% [markdown]
# ## First frequency on the slice z = -850 mm

# %%
x, y, f1, kmin = frequency_slice(stiffness, 0.4, 15 if QUICK else 41)
fig = plot_frequency_slice(x, y, f1, kmin, title="wu2017: f1 and tool stiffness at z = -850 mm")
fig.savefig(FIGURES / "stiffness_slice.png", dpi=120)
print(f"f1 from {np.nanmin(f1):.1f} to {np.nanmax(f1):.1f} Hz")
