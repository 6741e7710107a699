r"""Minimum-time motion between two tool poses, path free, by direct transcription and IPOPT.

Rest-to-rest, the fastest joint motion :math:`q(t)`, :math:`t \in [0, T]`, from the tool pose
``start`` to the tool pose ``goal`` under the drives' torque and speed limits, with optional
tool-space constraints: a floor :math:`z \ge z_{min}` and keep-out boxes for the tool tip and,
by default, the tool and wrist capsules of the design's ``[bodies]`` table, tool-tip speed and
acceleration limits, and optionally the swing and/or roll held at their start values. Unlike
:mod:`hybrid5.optim.topp`, the path is not given: the optimiser chooses it.

Modules (each imports only those above it in this list)
-------------------------------------------------------
:mod:`~hybrid5.optim.mintime.scene`
    Keep-out boxes (:class:`KeepOutBox`), the standard obstacle, the warm-start path over them.
:mod:`~hybrid5.optim.mintime.transcription`
    The NLP: transcription, keep-out duality, limit rows, IPOPT options (scene).
:mod:`~hybrid5.optim.mintime.result`
    :class:`MinTimeResult` (the exact piecewise polynomial, sampling), :class:`Tracking`,
    :func:`track_in_mujoco` (scene).
:mod:`~hybrid5.optim.mintime.verification`
    :func:`verify_trajectory`, the check between nodes (result), with the project's one
    verification record (:class:`hybrid5.optim.verify.Verification`) and limit model.
:mod:`~hybrid5.optim.mintime.planner`
    :class:`MinTimePlanner` and :func:`mintime`: inputs, warm start, bounds, solve, failure
    (scene, transcription, result, verification).
:mod:`~hybrid5.optim.mintime.plots`
    :func:`plot_tool_path`, :func:`plot_mintime_torques` (result).
"""

from __future__ import annotations

from ..verify import Clearance, LimitCheck, Verification
from .planner import DEFAULT_INTERVALS, WRIST_MODES, MinTimePlanner, mintime
from .plots import plot_mintime_torques, plot_tool_path
from .result import MinTimeResult, Tracking, track_in_mujoco
from .scene import (
    TOOL_RADIUS,
    WRIST_RADIUS,
    Bodies,
    KeepOutBox,
    body_segments,
    standard_obstacle,
    warm_start_path,
)
from .verification import verify_trajectory

__all__ = [
    "DEFAULT_INTERVALS",
    "TOOL_RADIUS",
    "WRIST_MODES",
    "WRIST_RADIUS",
    "Bodies",
    "Box",
    "Clearance",
    "KeepOutBox",
    "LimitRatio",
    "MinTimePlanner",
    "MinTimeResult",
    "Tracking",
    "TrajectoryVerification",
    "body_segments",
    "mintime",
    "plot_mintime_torques",
    "plot_tool_path",
    "plot_torques",
    "standard_obstacle",
    "track_in_mujoco",
    "verify_trajectory",
    "warm_start_path",
]

#: The former name of :class:`KeepOutBox`, kept for existing callers (the CLI, scripts);
#: ``hybrid5.studies.workspace`` has a ``Box`` of its own.
Box = KeepOutBox
#: The former name of :func:`plot_mintime_torques`, kept for existing callers;
#: :func:`hybrid5.optim.topp.plot_torques` is TOPP's.
plot_torques = plot_mintime_torques
#: The former names of the check's records: the free-path planner's check now makes the one
#: record of every trajectory (:mod:`hybrid5.optim.verify`).
TrajectoryVerification = Verification
LimitRatio = LimitCheck
