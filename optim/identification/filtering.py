r"""Rates and accelerations from logged positions: zero-phase low-pass filter, central differences.

When a log holds positions only (or noisy rates), the joint rates and accelerations are
estimated as in Gautier & Poignet 2001: the positions are low-pass filtered forward and backward
with a Butterworth filter of order :math:`n` (``scipy.signal.filtfilt``: zero phase, magnitude
:math:`|H(f)|^2`, so the cut-off is where the gain is :math:`1/2`), then differentiated by
second-order central differences

.. math::
    \dot q_k = \frac{q_{k+1} - q_{k-1}}{2\Delta t}, \qquad
    \ddot q_k = \frac{\dot q_{k+1} - \dot q_{k-1}}{2\Delta t}.

The measured torques pass through the same filter, so that both sides of
:math:`\tau = Y\beta` see the same attenuation (a filter that is not applied to both biases the
fit); zero phase means no delay between the two.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from hybrid5.kinematics.errors import InvalidInputError

__all__ = ["DEFAULT_CUTOFF", "FilteredLog", "filter_log"]

#: Default cut-off (Hz): well above the excitation's harmonics, well below 250 Hz / 2.
DEFAULT_CUTOFF = 15.0


@dataclass(frozen=True)
class FilteredLog:
    """Filtered positions, their rates and accelerations, and filtered torques (each (N, 5))."""

    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray
    tau: np.ndarray | None
    cutoff: float
    order: int


def filter_log(t, q, tau=None, *, cutoff: float = DEFAULT_CUTOFF, order: int = 4) -> FilteredLog:
    """Zero-phase low-pass filter of ``q`` (and ``tau``), rates and accelerations by differences.

    Parameters
    ----------
    t : (N,) array
        Sample times (s), uniform.
    q : (N, 5) array
        Joints (rad).
    tau : (N, 5) array, optional
        Torques (N·m), filtered alike.
    cutoff : float
        Butterworth cut-off (Hz), below the Nyquist frequency.
    order : int
        Filter order (applied twice, forward and backward).

    Returns
    -------
    FilteredLog
    """
    t = np.asarray(t, dtype=float)
    q = np.asarray(q, dtype=float)
    if t.ndim != 1 or q.shape != (t.size, 5):
        raise InvalidInputError(f"filter: t (N,) and q (N, 5) expected, got {t.shape} and {q.shape}")
    dt = np.diff(t)
    if t.size < 30 or not np.allclose(dt, dt[0], rtol=1e-6, atol=0.0) or dt[0] <= 0:
        raise InvalidInputError("filter: needs at least 30 samples at a uniform, increasing rate "
                                "(resample the log first)")
    nyquist = 0.5 / dt[0]
    if not 0 < cutoff < nyquist:
        raise InvalidInputError(f"filter cutoff = {cutoff!r} Hz: must be in (0, {nyquist:g}) Hz, "
                                f"the Nyquist frequency of the {1 / dt[0]:g} Hz log")
    sos = signal.butter(int(order), cutoff / nyquist, output="sos")

    def smooth(x):
        return signal.sosfiltfilt(sos, x, axis=0)

    qf = smooth(q)
    qd = np.gradient(qf, dt[0], axis=0, edge_order=2)
    qdd = np.gradient(qd, dt[0], axis=0, edge_order=2)
    tf = None if tau is None else smooth(np.asarray(tau, dtype=float))
    return FilteredLog(qf, qd, qdd, tf, float(cutoff), int(order))
