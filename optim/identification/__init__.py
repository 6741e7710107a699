"""Dynamic identification of the closed chain: base parameters, excitation, estimation, filtering.

* :mod:`.base`: the identifiable combinations of the standard parameters of
  :mod:`hybrid5.kinematics.regressor` (QR over random states), named in words;
* :mod:`.excitation`: finite Fourier series optimised by IPOPT for a well-conditioned base
  regressor within the drive limits and the workspace, verified by :mod:`hybrid5.optim.verify`;
* :mod:`.estimate`: weighted least squares with standard errors and the physically consistent
  solution (cvxpy + Clarabel);
* :mod:`.filtering`: zero-phase filtering and differentiation of logged positions.
"""

from .base import BaseParameters, base_parameters, random_joint_states
from .estimate import Identification, identify, log_condition
from .excitation import ExcitationResult, FourierTrajectory, excite, random_fourier
from .filtering import FilteredLog, filter_log

__all__ = ["BaseParameters", "ExcitationResult", "FilteredLog", "FourierTrajectory",
           "Identification", "base_parameters", "excite", "filter_log", "identify",
           "log_condition", "random_fourier", "random_joint_states"]
