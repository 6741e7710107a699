"""Closed-loop execution of planned trajectories in MuJoCo (``hybrid5 simulate``).

:mod:`.controller` holds the control law and the validated configuration, :mod:`.simulate` the
run (:func:`simulate` returns a :class:`SimulationResult`), :mod:`.video` the offscreen video and
:mod:`.plots` the tracking-error figure. ``docs/simulate.md`` describes the study.
"""

from .controller import (
    ControlLaw,
    ControllerConfig,
    EncoderConfig,
    MismatchConfig,
    SimulationConfig,
)
from .simulate import Reference, SimulationResult, TrackingSummary, simulate

__all__ = [
    "ControlLaw",
    "ControllerConfig",
    "EncoderConfig",
    "MismatchConfig",
    "Reference",
    "SimulationConfig",
    "SimulationResult",
    "TrackingSummary",
    "simulate",
]
