"""The one style of joint curves, limit lines and legends shared by every figure of hybrid5.

The drive arms often move alike (``theta2`` and ``theta3`` are equal on any move in the plane of
symmetry of arm 1), so their curves lie exactly on top of each other. The styles make every
curve visible anyway: ``theta2`` is drawn first, wide and light, ``theta3`` over it dashed and
thin, ``theta1`` solid, the wrist axes dash-dotted and dotted; colours and line styles both
differ. Legends go outside the axes (right of them or above them), never on the data.
Plot helpers take matplotlib axes and return what they draw; nothing here imports ``pyplot``.
"""

from __future__ import annotations

from typing import Any

from hybrid5.kinematics.design import JOINT_NAMES

__all__ = ["JOINT_LABELS", "joint_style", "legend_outside", "plot_joint_curves"]

#: Joint names as figure labels.
JOINT_LABELS = (r"$\theta_1$", r"$\theta_2$", r"$\theta_3$", r"$\alpha$", r"$\beta$")

_STYLES = (
    {"color": "tab:blue", "ls": "-", "lw": 1.5, "zorder": 3},
    {"color": "tab:orange", "ls": "-", "lw": 4.0, "alpha": 0.55, "zorder": 2},
    {"color": "tab:green", "ls": (0, (4, 2)), "lw": 1.5, "zorder": 4},
    {"color": "tab:red", "ls": "-.", "lw": 1.3, "zorder": 3},
    {"color": "tab:purple", "ls": ":", "lw": 1.8, "zorder": 3},
)


def joint_style(j: int, **overrides: Any) -> dict[str, Any]:
    """Line keywords of joint ``j`` (0..4, order ``theta1, theta2, theta3, alpha, beta``),
    with its label; ``overrides`` replace entries (e.g. ``label=...``)."""
    if not 0 <= j < len(JOINT_NAMES):
        raise ValueError(f"joint index {j!r}: expected 0..{len(JOINT_NAMES) - 1}")
    return {**_STYLES[j], "label": JOINT_LABELS[j], **overrides}


def plot_joint_curves(ax, t, values, *, joints=range(5), label=None, **overrides):
    """One curve per joint of ``values`` (n, 5) against ``t`` (n,) in the shared styles.

    ``label(j)`` gives a joint's legend label (default its name); ``overrides`` apply to every
    curve. Returns the lines.
    """
    lines = []
    for j in joints:
        extra = dict(overrides)
        if label is not None:
            extra["label"] = label(j)
        (line,) = ax.plot(t, values[:, j], **joint_style(j, **extra))
        lines.append(line)
    return lines


def legend_outside(ax, *, where: str = "right", **kwargs):
    """The axes' legend outside the data: ``"right"`` of the axes, ``"above"`` them (no title
    there) or ``"below"`` them (under the x label)."""
    if where == "right":
        options = {"loc": "upper left", "bbox_to_anchor": (1.01, 1.0), "fontsize": "small"}
    elif where == "above":
        options = {"loc": "lower center", "bbox_to_anchor": (0.5, 1.01), "fontsize": "small",
                   "ncol": 3}
    elif where == "below":
        options = {"loc": "upper center", "bbox_to_anchor": (0.5, -0.17), "fontsize": "small",
                   "ncol": 2}
    else:
        raise ValueError(f"where = {where!r}: expected 'right', 'above' or 'below'")
    return ax.legend(**{**options, **kwargs})
