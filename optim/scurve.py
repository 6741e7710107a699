r"""The time-optimal jerk-limited rest-to-rest motion of one axis (the seven-segment S-curve).

Over a distance :math:`h \ge 0` with :math:`|v| \le v_{max}`, :math:`|a| \le a_{max}`,
:math:`|j| \le j_{max}`, starting and ending at rest (zero speed and zero acceleration), the
time-optimal motion is bang-bang in jerk with at most seven segments,

====  =========  ==================  ========
k     duration   jerk                phase
====  =========  ==================  ========
0     T_j        +j_max              acceleration builds up
1     T_c        0                   constant acceleration a_peak
2     T_j        -j_max              acceleration falls to 0 at v_peak
3     T_v        0                   cruise at v_peak
4     T_j        -j_max              deceleration builds up
5     T_c        0                   constant deceleration -a_peak
6     T_j        +j_max              back to rest
====  =========  ==================  ========

symmetric because both ends are at rest. With the acceleration phase :math:`T_a = 2T_j + T_c`
(Biagiotti & Melchiorri's :math:`T_a`, equal to their :math:`T_d`), the peak acceleration is
:math:`a_p = j_{max} T_j` and the peak speed :math:`v_p = a_p (T_j + T_c)`, and the duration
is :math:`T = 2 T_a + T_v`. The case analysis is that of the double-S profile of L. Biagiotti
and C. Melchiorri, *Trajectory Planning for Automation Machines and Robots*, Springer 2008,
sec. 3.4 (eqs. 3.17-3.27), with :math:`v_0 = v_1 = 0`:

1. **The speed limit is reached** when :math:`h \ge v_{max} T_a(v_{max})`, the distance of the
   acceleration and deceleration phases to and from :math:`v_{max}`:

   - with :math:`v_{max} j_{max} \ge a_{max}^2` the acceleration limit is reached on the way:
     :math:`T_j = a_{max}/j_{max}`, :math:`T_c = v_{max}/a_{max} - a_{max}/j_{max}`;
   - else it is not: :math:`T_j = \sqrt{v_{max}/j_{max}}`, :math:`T_c = 0`;

   and :math:`T_v = h/v_{max} - T_a`. In the first case
   :math:`T = h/v_{max} + v_{max}/a_{max} + a_{max}/j_{max}`.

2. **The speed limit is not reached** (:math:`T_v = 0`); then :math:`h = v_p T_a`:

   - with :math:`h \ge 2 a_{max}^3 / j_{max}^2` the acceleration limit is reached:
     :math:`T_j = a_{max}/j_{max}` and :math:`v_p` is the positive root of
     :math:`v_p^2/a_{max} + v_p a_{max}/j_{max} = h`,
     :math:`v_p = 2h / (a_{max}/j_{max} + \sqrt{a_{max}^2/j_{max}^2 + 4h/a_{max}})`
     (the cancellation-free form), :math:`T_c = v_p/a_{max} - a_{max}/j_{max}`;
   - else neither limit is reached: :math:`h = 2 j_{max} T_j^3`, so
     :math:`T_j = (h / (2 j_{max}))^{1/3}`, :math:`T_c = 0` and
     :math:`T = 4 T_j = 2 (4h/j_{max})^{1/3}`.

   (Case 2 needs no test of :math:`v_{max} j_{max}` against :math:`a_{max}^2`: when
   :math:`a_{max}^2 > v_{max} j_{max}` every distance short of the cruise threshold
   :math:`2 v_{max}^{3/2} j_{max}^{-1/2}` is also short of :math:`2 a_{max}^3/j_{max}^2`.)

The distance 0 is the empty motion (every duration 0). A negative distance is the mirrored
motion: the same segment durations with position, speed, acceleration and jerk negated.

The same motion is what a jerk-limited online generator finds for one degree of freedom from
rest to rest (Berscheid & Kröger 2021, "Jerk-limited real-time trajectory generation with
arbitrary target states", RSS, doi:10.15607/RSS.2021.XVII.015); the tests check the durations
against that library on random cases. Units are free (m or rad, with the limits in the matching
unit per s, s², s³).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from hybrid5.kinematics.errors import InvalidInputError, finite_float

from .timing import sample_times

__all__ = ["SCurve", "SCurveSamples", "scurve", "scurve_durations"]

#: Jerk sign of the seven segments for a positive distance.
_JERK_SIGNS = np.array([1.0, 0.0, -1.0, 0.0, -1.0, 0.0, 1.0])


class SCurveSamples(NamedTuple):
    """An S-curve sampled at times ``t`` (n,): position, speed, acceleration and jerk, each (n,)."""

    t: np.ndarray
    p: np.ndarray
    v: np.ndarray
    a: np.ndarray
    j: np.ndarray


def _limit(value, name: str) -> float:
    """``value`` as a finite float > 0; else :class:`InvalidInputError` naming it and the bound."""
    if isinstance(value, bool | str):
        raise InvalidInputError(f"{name} = {value!r}: not a number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} = {value!r}: not a number") from None
    if not (math.isfinite(v) and v > 0.0):
        raise InvalidInputError(f"{name} = {value!r}: must be finite and > 0")
    return v


def _limit_array(value, name: str) -> np.ndarray:
    """Array form of :func:`_limit`: every entry finite and > 0, the first bad one named."""
    arr = _float_array(value, name)
    bad = ~(np.isfinite(arr) & (arr > 0.0))
    if bad.any():
        raise InvalidInputError(f"{_first(name, arr, bad)}: must be finite and > 0")
    return arr


def _first(name: str, arr: np.ndarray, bad: np.ndarray) -> str:
    """``name[i, j] = value`` of the first true entry of ``bad`` (``name = value`` for a scalar)."""
    idx = tuple(int(i) for i in np.unravel_index(int(np.argmax(bad)), arr.shape))
    where = f"[{', '.join(map(str, idx))}]" if idx else ""
    return f"{name}{where} = {float(arr[idx])!r}"


def _float_array(value, name: str) -> np.ndarray:
    if isinstance(value, bool | str) or (isinstance(value, np.ndarray) and value.dtype == bool):
        raise InvalidInputError(f"{name} = {value!r}: not a number")
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{name} = {value!r}: not a number") from None
    return arr


def _segments(h, v_max, a_max, j_max):
    """``(T_j, T_c, T_v)`` (s) for distances ``h >= 0`` and limits > 0, numpy arrays broadcast.

    The case analysis of the module docstring; no validation here.
    """
    h, v, a, j = np.broadcast_arrays(*(np.asarray(x, dtype=float) for x in (h, v_max, a_max, j_max)))
    # Case 1: to and from v_max (acceleration limit reached on the way or not).
    acc_reached = v * j >= a * a
    tj1 = np.where(acc_reached, a / j, np.sqrt(v / j))
    tc1 = np.where(acc_reached, np.maximum(v / a - a / j, 0.0), 0.0)
    ta1 = 2.0 * tj1 + tc1
    cruise = h >= v * ta1
    tv = np.where(cruise, np.maximum(h / v - ta1, 0.0), 0.0)
    # Case 2: no cruise; acceleration limit reached or not.
    acc2 = h >= 2.0 * a**3 / (j * j)
    r = a / j
    vp = 2.0 * h / (r + np.sqrt(r * r + 4.0 * h / a))
    tj2 = np.where(acc2, r, np.cbrt(h / (2.0 * j)))
    tc2 = np.where(acc2, np.maximum(vp / a - r, 0.0), 0.0)
    tj = np.where(cruise, tj1, tj2)
    tc = np.where(cruise, tc1, tc2)
    return tj, tc, tv


def scurve_durations(distances, v_max, a_max, j_max) -> np.ndarray:
    """Durations (s) of the time-optimal rest-to-rest S-curves, over broadcast arrays.

    ``distances`` may be negative (the mirrored motion takes as long); every limit must be finite
    and > 0, every distance finite, else :class:`InvalidInputError` naming the first bad entry.
    The same closed form as :func:`scurve`, which gives the full profile of one move.
    """
    h = _float_array(distances, "distances")
    bad = ~np.isfinite(h)
    if bad.any():
        raise InvalidInputError(f"{_first('distances', h, bad)}: must be finite")
    v, a, j = (_limit_array(x, n) for x, n in ((v_max, "v_max"), (a_max, "a_max"), (j_max, "j_max")))
    tj, tc, tv = _segments(np.abs(h), v, a, j)
    return 4.0 * tj + 2.0 * tc + tv


@dataclass(frozen=True)
class SCurve:
    """A time-optimal jerk-limited rest-to-rest motion of one axis (see the module docstring).

    Attributes
    ----------
    distance : float
        Signed distance of the move (the position goes from 0 to ``distance``).
    v_max, a_max, j_max : float
        The limits (> 0).
    segments : tuple of 7 floats
        Segment durations (s) ``(T_j, T_c, T_j, T_v, T_j, T_c, T_j)``: jerk ``+j, 0, -j, 0, -j,
        0, +j`` (times the sign of the distance). ``T_c`` is the constant-acceleration time, so
        Biagiotti & Melchiorri's acceleration phase is ``T_a = 2 T_j + T_c``.
    duration : float
        Total time ``sum(segments)`` (s).
    """

    distance: float
    v_max: float
    a_max: float
    j_max: float
    segments: tuple[float, float, float, float, float, float, float]
    duration: float

    @property
    def t_jerk(self) -> float:
        """``T_j``: each of the four jerk segments (s)."""
        return self.segments[0]

    @property
    def t_const_accel(self) -> float:
        """``T_c``: each of the two constant-acceleration segments (s)."""
        return self.segments[1]

    @property
    def t_accel(self) -> float:
        """``T_a = 2 T_j + T_c``: the acceleration phase, equal to the deceleration phase (s)."""
        return 2.0 * self.segments[0] + self.segments[1]

    @property
    def t_cruise(self) -> float:
        """``T_v``: time at the peak speed (s)."""
        return self.segments[3]

    @property
    def a_peak(self) -> float:
        """Largest |acceleration| reached, ``j_max T_j`` (<= ``a_max``)."""
        return self.j_max * self.segments[0]

    @property
    def v_peak(self) -> float:
        """Largest |speed| reached, ``a_peak (T_j + T_c)`` (<= ``v_max``)."""
        return self.a_peak * (self.segments[0] + self.segments[1])

    @property
    def v_limited(self) -> bool:
        """Whether the speed limit is reached (there is a cruise, maybe of zero length)."""
        return self.segments[3] > 0.0 or math.isclose(self.v_peak, self.v_max, rel_tol=1e-12)

    @property
    def a_limited(self) -> bool:
        """Whether the acceleration limit is reached."""
        return self.distance != 0.0 and math.isclose(self.a_peak, self.a_max, rel_tol=1e-12)

    def _first_half(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Start times (4,), jerks (4,) and states ``(p, v, a)`` (4, 3) of segments 0-3 (signed).

        The states in closed form: the acceleration is exactly ``a_peak`` on segment 1 and
        exactly 0 at the cruise, so a long cruise does not drift.
        """
        sign = math.copysign(1.0, self.distance)
        tj, tc = self.segments[0], self.segments[1]
        j = self.j_max
        ap = j * tj
        v1, p1 = ap * tj / 2.0, ap * tj * tj / 6.0
        v2, p2 = v1 + ap * tc, p1 + tc * (v1 + ap * tc / 2.0)
        v3, p3 = v2 + ap * tj / 2.0, p2 + tj * (v2 + ap * tj / 3.0)
        times = np.array([0.0, tj, tj + tc, 2.0 * tj + tc])
        jerks = sign * j * _JERK_SIGNS[:4]
        states = sign * np.array([[0.0, 0.0, 0.0], [p1, v1, ap], [p2, v2, ap], [p3, v3, 0.0]])
        return times, jerks, states

    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        """Segment start times (8,) from 0 to the duration, and the states ``(p, v, a)`` (8, 3)
        there (signed), as :meth:`__call__` gives them."""
        times, _, states = self._first_half()
        mirrored = np.column_stack([self.distance - states[::-1, 0], states[::-1, 1], -states[::-1, 2]])
        return (np.concatenate([times, self.duration - times[::-1]]),
                np.concatenate([states, mirrored]))

    def __call__(self, t) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """``(p, v, a, j)`` at times ``t`` (scalar or array, s), each of ``t``'s shape.

        Exact piecewise polynomials (cubic position). The first half ``[0, T/2]`` is integrated
        forward from rest at 0; the second is its point reflection about ``(T/2, distance/2)``
        (``p(T - τ) = distance - p(τ)``, ``v(T - τ) = v(τ)``, ``a(T - τ) = -a(τ)``), so both ends
        are at rest exactly and the closed form is checked where the halves meet. Before 0 the
        axis rests at 0, after the duration at ``distance``, with jerk 0 outside
        ``[0, duration]``; at a junction the jerk is that of one of the two segments.
        """
        tt = _float_array(t, "t")
        bad = ~np.isfinite(tt)
        if bad.any():
            raise InvalidInputError(f"{_first('t', tt, bad)}: times must be finite")
        T = self.duration
        if T == 0.0:  # the empty move: at rest at 0 throughout
            return tuple(np.zeros_like(tt) for _ in range(4))
        times, jerks, states = self._first_half()
        tc = np.clip(tt, 0.0, T)
        second = tc > 0.5 * T
        tau = np.where(second, T - tc, tc)
        k = np.searchsorted(times[1:], tau, side="right")
        dt = tau - times[k]
        p0, v0, a0, jk = states[k, 0], states[k, 1], states[k, 2], jerks[k]
        p = p0 + dt * (v0 + dt * (a0 / 2.0 + dt * jk / 6.0))
        v = v0 + dt * (a0 + dt * jk / 2.0)
        a = a0 + dt * jk
        p = np.where(second, self.distance - p, p)
        a = np.where(second, -a, a)
        before, after = tt < 0.0, tt > T
        outside = before | after
        p = np.where(before, 0.0, np.where(after, self.distance, p))
        v, a, j = (np.where(outside, 0.0, x) for x in (v, a, jk))
        return p, v, a, j

    def sample(self, rate: float = 1000.0) -> SCurveSamples:
        """Samples at ``rate`` Hz, ``t_k = k / rate``, the last at or after the duration (held)."""
        t = sample_times(self.duration, rate)
        return SCurveSamples(t, *self(t))


def scurve(distance, v_max, a_max, j_max) -> SCurve:
    """The time-optimal rest-to-rest motion over ``distance`` under the three limits (closed form).

    Parameters
    ----------
    distance : float
        Signed distance (any unit); negative gives the mirrored motion, 0 the empty one.
    v_max, a_max, j_max : float
        Speed, acceleration and jerk limits (unit/s, unit/s², unit/s³), finite and > 0.

    Raises
    ------
    InvalidInputError
        A non-finite distance, or a limit that is not finite or not > 0 (the message names the
        argument, the value and the bound).
    """
    h = finite_float(distance, "distance")
    v, a, j = _limit(v_max, "v_max"), _limit(a_max, "a_max"), _limit(j_max, "j_max")
    tj, tc, tv = (float(x) for x in _segments(abs(h), v, a, j))
    if h == 0.0:
        tj = tc = tv = 0.0
    segments = (tj, tc, tj, tv, tj, tc, tj)
    return SCurve(h, v, a, j, segments, 4.0 * tj + 2.0 * tc + tv)
