# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Kinematics of the hybrid5 robot
#
# The rotary delta with its swing-roll wrist, design `wu2017` (geometry of Wu et al. 2017).
# This notebook runs the closed-form inverse and forward kinematics, checks the round trip,
# shows why the seed's experiment point P1 is out of reach, and draws a slice of the workspace
# coloured by the reason a pose fails and by the conditioning of the delta.
#
# Run as a script (`python notebooks/kinematics.py`) or open with jupytext. Figures are saved to
# `$HYBRID5_FIGURES` (default `figures/`).

# %%
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from hybrid5.kinematics import Design, Reason, Robot

QUICK = os.environ.get("HYBRID5_QUICK") == "1"
FIGURES = Path(os.environ.get("HYBRID5_FIGURES", "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)

robot = Robot(Design.load("wu2017"))
geo = robot.design.geometry
print(robot, geo)

# %% [markdown]
# ## Inverse and forward kinematics of the seed's P2
# P2 = (50, 200, -800 mm, pi/2, pi/4): the tool tip and the swing and roll angles.

# %%
p2 = np.array([0.05, 0.2, -0.8, np.pi / 2, np.pi / 4])
q2 = robot.ik(p2, strict=True)
print("joints (deg):", np.round(np.degrees(q2), 4))
print("FK(IK(P2)) - P2:", robot.fk(q2) - p2)

# %% [markdown]
# ## P1 = (0, 0, -500 mm, 0, 0) is out of reach
# Read as a tool-tip pose it needs the platform at z0 = -0.28 m, above the highest platform
# position the forearms allow. Read as the platform centre, it is reachable.

# %%
verdict = robot.reachability([0.0, 0.0, -0.5, 0.0, 0.0])
print("P1 as tool tip:", verdict.describe(0))
z_axis = np.linspace(-1.4, -0.3, 2201)
on_axis = np.column_stack([0 * z_axis, 0 * z_axis, z_axis, 0 * z_axis, 0 * z_axis])
reach = robot.reachability(on_axis).reachable
print(f"tool-tip z reachable on the axis (alpha = 0): [{z_axis[reach].min():.4f}, "
      f"{z_axis[reach].max():.4f}] m")
print("P1 as platform centre: drive angles (deg)",
      np.round(np.degrees(robot.ik_platform([0.0, 0.0, -0.5])), 4))

# %% [markdown]
# ## Round trip on random reachable joints

# %%
rng = np.random.default_rng(0)
lim = robot.design.limits
n = 20_000 if QUICK else 1_000_000
q = np.column_stack([rng.uniform(lim.theta_min, lim.theta_max, (n, 3)),
                     rng.uniform(lim.alpha_min, lim.alpha_max, n), rng.uniform(-np.pi, np.pi, n)])
poses = robot.fk(q)
ok = ~np.isnan(poses[:, 0])
err_q = np.abs(robot.ik(poses[ok]) - q[ok]).max()
print(f"{ok.sum()} reachable of {n}; max |IK(FK(q)) - q| = {err_q:.2e} rad")
assert err_q < 1e-12

# %% [markdown]
# ## A slice of the workspace: y = 0, alpha = beta = 0

# %%
step = 0.01 if QUICK else 0.0025
x = np.arange(-0.8, 0.8 + step / 2, step)
z = np.arange(-1.35, -0.5 + step / 2, step)
grid = np.stack(np.meshgrid(x, z, indexing="xy"), -1).reshape(-1, 2)
slice_poses = np.column_stack([grid[:, 0], 0 * grid[:, 0], grid[:, 1], 0 * grid[:, 0], 0 * grid[:, 0]])
verdict = robot.reachability(slice_poses)
joints = robot.ik(slice_poses)
kappa = np.full(len(grid), np.nan)
kappa[verdict.reachable] = robot.inverse_condition(joints[verdict.reachable])

fig, (ax_r, ax_k) = plt.subplots(1, 2, figsize=(12, 4.8), constrained_layout=True)
reasons = verdict.reason.reshape(len(z), len(x))
cmap = plt.get_cmap("tab10", len(Reason))
im = ax_r.pcolormesh(x * 1e3, z * 1e3, reasons, cmap=cmap, vmin=-0.5, vmax=len(Reason) - 0.5,
                     shading="nearest")
cbar = fig.colorbar(im, ax=ax_r, ticks=range(len(Reason)))
cbar.ax.set_yticklabels([r.name.lower() for r in Reason])
ax_r.set(title="reachability (first failing condition)", xlabel="x (mm)", ylabel="z (mm)",
         aspect="equal")
im = ax_k.pcolormesh(x * 1e3, z * 1e3, kappa.reshape(len(z), len(x)), cmap="viridis",
                     vmin=0, vmax=1, shading="nearest")
fig.colorbar(im, ax=ax_k, label="inverse condition number of the delta Jacobian (-)")
ax_k.set(title="conditioning, y = 0, alpha = beta = 0", xlabel="x (mm)", ylabel="z (mm)",
         aspect="equal")
fig.savefig(FIGURES / "kinematics_slice.png", dpi=120)
print("saved", FIGURES / "kinematics_slice.png")
