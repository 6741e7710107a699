"""Kinematic calibration of the as-built robot: error model, identifiability, pose selection and
robust least squares (:mod:`.model`, :mod:`.poses`, :mod:`.fit`)."""

from .fit import DEFAULT_NOISE, Calibration, calibrate, check_measurements
from .model import (
    Identifiability,
    identifiability,
    parameter_scales,
    parameter_vector,
    tip_jacobian,
    tips,
)
from .poses import candidate_joints, predicted_error, select_poses

__all__ = [
    "DEFAULT_NOISE",
    "Calibration",
    "Identifiability",
    "calibrate",
    "candidate_joints",
    "check_measurements",
    "identifiability",
    "parameter_scales",
    "parameter_vector",
    "predicted_error",
    "select_poses",
    "tip_jacobian",
    "tips",
]
