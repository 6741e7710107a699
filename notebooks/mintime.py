# ---
# jupyter:
#   jupytext:
#     formats: py:percent
#     text_representation:
#       extension: .py
#       format_name: percent
# ---

# %% [markdown]
# # Minimum-time motion with the path free
#
# The fastest rest-to-rest motion of design `wu2017` between two tool poses when the optimiser
# chooses the path: multiple shooting with exact integration of a piecewise-constant joint
# acceleration on $N$ uniform intervals, the exact inverse dynamics bounded at both ends of every
# interval, workspace margins at the nodes, and optionally a floor and keep-out boxes for the tool
# tip (separating-plane certificates on every chord, Zhang, Liniger & Borrelli 2021,
# doi:10.1109/TCST.2019.2949540); CasADi + IPOPT, warm-started from the time-optimal motion
# (TOPP) along the straight line or along a gate path over the box. Every result is verified
# between the nodes and replayed open loop in MuJoCo on its own torques. With `HYBRID5_QUICK=1`
# the mesh has 40 intervals (100 otherwise). Figures are saved to `$HYBRID5_FIGURES`
# (default `figures/`).

# %%
import os
from pathlib import Path

import matplotlib.pyplot as plt
import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.mintime import (
    MinTimePlanner,
    plot_mintime_torques,
    plot_tool_path,
    standard_obstacle,
    track_in_mujoco,
)

QUICK = os.environ.get("HYBRID5_QUICK") == "1"
FIGURES = Path(os.environ.get("HYBRID5_FIGURES", "figures"))
FIGURES.mkdir(parents=True, exist_ok=True)
N = 40 if QUICK else 100

robot = Robot(Design.load("wu2017"))
dynamics = Dynamics(robot)  # compiles the dynamics once
planner = MinTimePlanner(robot, dynamics)
obstacle = standard_obstacle()
print(obstacle)

# %% [markdown]
# ## Pick and place across the standard obstacle
# A = (-152.5, 0, -850 mm), B = A + (305, 0, 0) mm, once with the roll turning 90° and once
# without; each move free and with the standard cycle's 25 mm obstacle between A and B and a
# floor at z = -850 mm. The tool tip and, by default, the tool and wrist capsules (the design's
# `[bodies]` radii) are kept out of the obstacle and above the floor.

# %%
start = np.array([-0.1525, 0.0, -0.85, 0.0, 0.0])
goals = {"roll 90°": start + np.array([0.305, 0, 0, 0, np.pi / 2]),
         "no roll": start + np.array([0.305, 0, 0, 0, 0])}
results = {}
for name, goal in goals.items():
    free = planner.solve(start, goal, n_intervals=N)
    gate = planner.solve(start, goal, floor=-0.85, keep_out=[obstacle], n_intervals=N)
    results[name] = free, gate
    for label, res in (("free", free), ("obstacle + floor", gate)):
        v = res.verification
        print(f"{name:>8}, {label:<16}: {res.status.value}, {res.duration * 1e3:8.3f} ms "
              f"(TOPP warm start {res.warm_duration * 1e3:8.3f} ms, {100 * res.gain:5.1f} % "
              f"faster), IPOPT {res.stats.iterations} iterations; verified {v.passed} "
              f"(worst {v.worst.name} {v.worst.ratio:.4f} x limit"
              + (f", deepest penetration {v.max_penetration * 1e3:+.4f} mm)" if v.clearances
                 else ")"))

# %% [markdown]
# ## With the roll, the roll drive sets the time
# Turning $\beta$ by 90° from rest to rest takes at least the bang-coast-bang time
# $\Delta\beta/\dot\beta_{max} + \dot\beta_{max}/\ddot\beta_{max}$ with
# $\ddot\beta_{max} = \tau_{\beta,max} / M_{\beta\beta}$ (the roll's torque limit over its
# diagonal inertia): a lower bound the mesh optimum approaches from above. The delta can clear
# the obstacle within that time, so the obstacle costs next to nothing (the capsules, which
# must not dip below the floor while the tool swings, add under 0.1 % here).

# %%
drives = robot.design.drives
beta_rate = drives.max_speed[4]
beta_acc = drives.peak_torque[4] / dynamics.mass_matrix(robot.ik(start, strict=True))[4, 4]
bound = (np.pi / 2) / beta_rate + beta_rate / beta_acc
print(f"roll: max rate {beta_rate:.4f} rad/s, max acceleration {beta_acc:.1f} rad/s², "
      f"bound {bound * 1e3:.3f} ms")
for label, res in zip(("free", "obstacle"), results["roll 90°"], strict=True):
    print(f"  {label}: {res.duration * 1e3:.3f} ms, {100 * (res.duration / bound - 1):+.3f} % "
          "above the bound")
    assert res.duration > bound

# %% [markdown]
# ## The paths: over the obstacle, not along the gate
# Side view of the tool tip (nodes as dots) against the TOPP warm start, and the torques as
# fractions of the drive limits.

# %%
fig, axes = plt.subplots(2, 2, figsize=(13, 8), constrained_layout=True)
for row, name in enumerate(goals):
    gate = results[name][1]
    plot_tool_path(gate, axes[row, 0])
    axes[row, 0].set_title(f"{name}: tool-tip path with the obstacle and the floor")
    plot_mintime_torques(gate, axes[row, 1])
    axes[row, 1].set_title(f"{name}: joint torques, {gate.duration * 1e3:.2f} ms", pad=28)
fig.savefig(FIGURES / "mintime_obstacle.png", dpi=110)
print("saved", FIGURES / "mintime_obstacle.png")

# %% [markdown]
# ## MuJoCo, driven by the plans' torques alone
# Open loop (no feedback). Each MuJoCo step holds the plan's torque at the middle of the step,
# but the plan's torques jump at the nodes (the joint acceleration is constant per interval):
# with the default 0.1 ms step a node falls inside a step, that step applies one torque on both
# sides of the jump, and the error in the rate it leaves is never corrected. With the step
# chosen to divide the interval length $h = T/N$ (about 0.1 ms), every jump falls on a step
# boundary and what remains is the disagreement between the exact inverse dynamics and MuJoCo's
# constrained multibody model.

# %%
fig, axes = plt.subplots(1, 2, figsize=(13, 4), constrained_layout=True, sharey=True)
for name in goals:
    gate = results[name][1]
    h = gate.duration / gate.n_intervals
    for ax, timestep in zip(axes, (None, h / np.ceil(h / 1e-4)), strict=True):
        track = track_in_mujoco(gate, timestep=timestep)
        print(f"{name:>8}, step {track.timestep * 1e3:.5f} ms: max tool-tip error "
              f"{track.max_tip_error * 1e3:.2e} mm, max joint error (rad) "
              + ", ".join(f"{v:.1e}" for v in track.max_joint_error))
        ax.semilogy(track.t * 1e3, np.abs(track.q_error).max(axis=1), label=name)
        ax.set_title("MuJoCo step 0.1 ms (default)" if timestep is None
                     else "MuJoCo step h / ceil(h / 0.1 ms): nodes on step boundaries")
    assert track.timestep < 1e-4  # the last run is the aligned one: there the models agree
    assert track.max_tip_error < 1e-6
for ax in axes:
    ax.set(xlabel="time (ms)")
    ax.grid(alpha=0.3)
    ax.legend()
axes[0].set_ylabel(r"$\max_j |q_j^{MuJoCo} - q_j^{plan}|$ (rad)")
fig.savefig(FIGURES / "mintime_mujoco.png", dpi=110)
print("saved", FIGURES / "mintime_mujoco.png")
