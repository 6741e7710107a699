"""Plots of a minimum-time result (matplotlib axes in and out; no pyplot state)."""

from __future__ import annotations

import numpy as np

from ..plotstyle import legend_outside, plot_joint_curves
from .result import MinTimeResult

__all__ = ["plot_mintime_torques", "plot_tool_path"]


def _axes(ax):
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure(figsize=(7, 4), layout="constrained").add_subplot()


def plot_tool_path(result: MinTimeResult, ax=None, *, rate: float = 2000.0):
    """Side view (x-z, mm) of the tool-tip path with the boxes, the floor and the warm start."""
    from matplotlib.patches import Rectangle

    ax = _axes(ax)
    smp = result.sample(rate)
    tip = result.robot.fk(smp.q)[:, :3] * 1e3
    for box in result.boxes:
        ax.add_patch(Rectangle((box.lo[0] * 1e3, box.lo[2] * 1e3), (box.hi[0] - box.lo[0]) * 1e3,
                               (box.hi[2] - box.lo[2]) * 1e3, color="0.75", label=box.name))
    if result.floor is not None:
        ax.axhline(result.floor * 1e3, color="0.4", lw=1.0, label="floor")
    if result.warm_start is not None:
        path = result.warm_start.joint_path.tool_path
        s = np.linspace(0.0, path.length, 400)
        w = path.tip(s) * 1e3
        ax.plot(w[:, 0], w[:, 2], "--", color="tab:orange",
                label=f"warm start (TOPP, {result.warm_duration * 1e3:.1f} ms)")
    ax.plot(tip[:, 0], tip[:, 2], color="tab:blue",
            label=f"minimum time ({result.duration * 1e3:.1f} ms)")
    nodes = result.robot.fk(result.q)[:, :3] * 1e3
    ax.plot(nodes[:, 0], nodes[:, 2], ".", color="tab:blue", ms=3)
    ax.set_xlabel("x (mm)")
    ax.set_ylabel("z (mm)")
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_title("tool-tip path, side view (dots: the NLP's nodes)", fontsize=9)
    legend_outside(ax, where="below")
    return ax


def plot_mintime_torques(result: MinTimeResult, ax=None, *, rate: float = 5000.0):
    """Joint torques over time as fractions of their limits (±1 dashed)."""
    ax = _axes(ax)
    smp = result.sample(rate)
    plot_joint_curves(ax, smp.t * 1e3, smp.tau / np.asarray(result.limits.joint_torque))
    for v in (-1.0, 1.0):
        ax.axhline(v, color="k", ls="--", lw=0.8)
    ax.set_xlabel("time t (ms)")
    ax.set_ylabel("joint torque / peak torque (-)")
    ax.set_ylim(-1.15, 1.15)
    ax.set_title("joint torques (dashed: the limits)", fontsize=9)
    legend_outside(ax, where="below", ncol=5)
    return ax
