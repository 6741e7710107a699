"""Figures of a TOPP solution (matplotlib axes in and out; no pyplot state)."""

from __future__ import annotations

import numpy as np

from ..plotstyle import JOINT_LABELS, legend_outside, plot_joint_curves
from .constraints import PathConstraints, path_constraints
from .result import ToppResult

__all__ = ["order2_boundary", "plot_phase_plane", "plot_tool_speed", "plot_topp_torques",
           "plot_torques"]


def _axes(ax):
    if ax is not None:
        return ax
    from matplotlib.figure import Figure

    return Figure(figsize=(7, 4), layout="constrained").add_subplot()


def order2_boundary(cons: PathConstraints) -> np.ndarray:
    r"""Largest :math:`x = \dot s^2` (m²/s²) at each gridpoint that the order-2 rows admit
    (torques, accelerations, strut forces): the boundary of the set where some :math:`u` meets
    :math:`a_k u + b_k x + c_k \le 0` for every row ``k``; ``inf`` where they bound nothing.

    A 2-variable linear program per gridpoint, solved in closed form: rows with :math:`a_k = 0`
    bound :math:`x` alone; each pair of a row bounding :math:`u` from above (:math:`a_i > 0`)
    and one from below (:math:`a_j < 0`) must leave :math:`u` an interval,
    :math:`(-c_j - b_j x)/a_j \le (-c_i - b_i x)/a_i`, a bound on :math:`x` where its slope
    is positive. Shape (N+1,).
    """
    a, b, c = cons.a, cons.b, cons.c
    with np.errstate(divide="ignore", invalid="ignore"):
        alone = np.where((np.abs(a) <= 1e-12) & (b > 0), -c / b, np.inf).min(axis=1)
        up = np.where(a > 1e-12, 1.0, np.nan)
        down = np.where(a < -1e-12, 1.0, np.nan)
        # slope and offset of L_j(x) - U_i(x) <= 0 for every pair (i up, j down)
        slope = (b / a)[:, :, None] * up[:, :, None] - (b / a)[:, None, :] * down[:, None, :]
        offset = (c / a)[:, None, :] * down[:, None, :] - (c / a)[:, :, None] * up[:, :, None]
        pairs = np.where(slope > 0, offset / slope, np.inf)
        pairs = np.nanmin(np.where(np.isnan(pairs), np.inf, pairs), axis=(1, 2))
    return np.maximum(np.minimum(alone, pairs), 0.0)


def plot_phase_plane(result: ToppResult, ax=None):
    r"""Path speed against path position with both bounds of the phase plane: the speed limits
    (order 1, :math:`\sqrt{x^{max}}`) and the torque/acceleration boundary of the order-2 rows
    (:func:`order2_boundary`), each clipped to the plot."""
    ax = _axes(ax)
    cons = path_constraints(result.joint_path, result.s, result.limits, result.dynamics,
                            scheme="collocation")
    top = 1.6 * float(np.max(result.sd))
    speed = np.sqrt(np.minimum(cons.xmax, top**2))
    torque = np.sqrt(np.minimum(order2_boundary(cons), top**2))
    ax.plot(result.s, torque, color="tab:orange", lw=1.5,
            label="torque/acceleration boundary (order-2 limits)")
    ax.plot(result.s, speed, "--", color="tab:red", label="speed limit curve (order-1 limits)")
    ax.plot(result.s, result.sd, color="tab:blue", lw=2.0, label="time-optimal profile")
    for b in result.joint_path.breakpoints[1:-1]:
        ax.axvline(b, color="0.8", lw=0.8)
    unit = result.joint_path.s_unit
    ax.set_xlabel(f"path position s ({unit})")
    ax.set_ylabel(f"path speed ds/dt ({unit}/s)")
    ax.set_ylim(0.0, top)
    ax.set_title("phase plane (grey lines: path breakpoints)", fontsize=9)
    legend_outside(ax, where="below", ncol=1)
    return ax


def plot_topp_torques(result: ToppResult, ax=None, *, rate: float = 1000.0):
    """Joint torques over time as fractions of their limits (the limits are the lines at +-1)."""
    ax = _axes(ax)
    smp = result.sample(rate)
    limits = result.limits.joint_torque
    scale = np.ones(5) if limits is None else np.asarray(limits)
    plot_joint_curves(ax, smp.t, smp.tau / scale, label=None if limits is None else (
        lambda j: f"{JOINT_LABELS[j]} (limit {scale[j]:.4g} N·m)"))
    if limits is not None:
        for sign in (1.0, -1.0):
            ax.axhline(sign, color="k", ls="--", lw=0.8)
        ax.set_ylim(-1.15, 1.15)
        ax.set_ylabel("joint torque / its limit (-)")
    else:
        ax.set_ylabel("joint torque (N·m)")
    ax.set_xlabel("time t (s)")
    ax.set_title("joint torques (dashed: the limits)", fontsize=9)
    legend_outside(ax, where="below", ncol=2)
    return ax


def plot_tool_speed(result: ToppResult, ax=None, *, rate: float = 1000.0):
    """Tool-tip speed over time (and its limit when set)."""
    ax = _axes(ax)
    smp = result.sample(rate)
    ax.plot(smp.t, smp.tool_speed, label="tool-tip speed")
    if result.limits.tool_speed is not None:
        ax.axhline(result.limits.tool_speed, color="tab:red", ls="--", label="limit")
        legend_outside(ax, where="below")
    ax.set_xlabel("time t (s)")
    ax.set_ylabel("tool-tip speed (m/s)")
    ax.set_title("tool-tip speed", fontsize=9)
    return ax


#: Kept for existing code: the name before the mintime figures got one of their own.
plot_torques = plot_topp_torques
