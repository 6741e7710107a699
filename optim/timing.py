"""Timing of a motion: the one duration formula and the one sampling grid of every trajectory."""

from __future__ import annotations

import math

import numpy as np

from hybrid5.kinematics.errors import InvalidInputError

__all__ = ["X_REST", "interval_times", "sample_times"]

#: Squared path speeds below this (m²/s²) count as rest when timing an interval.
X_REST = 1e-14


def interval_times(delta, sd_left, sd_right):
    r"""Time to cross each interval at constant path acceleration (s), numpy or CasADi.

    With :math:`\ddot s` constant on an interval of length :math:`\Delta`, the mean speed is
    :math:`(\dot s_i + \dot s_{i+1})/2`, so

    .. math:: t_{i+1} - t_i = \frac{2\Delta_i}{\dot s_i + \dot s_{i+1}}

    (Verscheure et al. 2009, doi:10.1109/TAC.2009.2028959, eq. 13). For numpy arrays an interval
    whose both ends are at rest (speed sum below :math:`2\sqrt{X_{REST}}`... i.e. not crossed)
    takes ``inf``.

    Parameters
    ----------
    delta : (N,) array
        Interval lengths (m).
    sd_left, sd_right : (N,) arrays or CasADi columns
        Path speeds at the interval ends (m/s).
    """
    total = sd_left + sd_right
    if isinstance(total, np.ndarray):
        with np.errstate(divide="ignore"):
            return np.where(total > math.sqrt(X_REST), 2.0 * delta / np.where(total > 0.0, total,
                                                                              1.0), np.inf)
    return 2.0 * delta / total


def sample_times(duration: float, rate: float) -> np.ndarray:
    """The sampling grid of a motion: ``t_k = k / rate`` (s), ``k = 0..K``, exactly uniform.

    ``K = ceil(duration * rate)`` (a duration within 1e-9 of a period of a grid time ends
    there), so the last sample is the first grid time at or after the end of the motion; a
    motion sampled there holds its final state (at rest) to fill the last period. A controller
    reading the samples at ``rate`` then sees one period everywhere.

    Raises
    ------
    InvalidInputError
        ``rate`` not finite and > 0, or ``duration`` not finite and >= 0.
    """
    r, d = float(rate), float(duration)
    if not (math.isfinite(r) and r > 0.0):
        raise InvalidInputError(f"rate = {rate!r} Hz: must be finite and > 0")
    if not (math.isfinite(d) and d >= 0.0):
        raise InvalidInputError(f"duration = {duration!r} s: must be finite and >= 0")
    return np.arange(max(math.ceil(d * r - 1e-9), 0) + 1) / r
