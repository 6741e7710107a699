r"""Payload curves: the standard-cycle time against the payload mass, as a datasheet gives it.

For a design, the payload (``[body] payload_mass``, a point mass at the tool tip) goes from 0 to
the largest the drives can carry along the standard cycle; at each mass the cycle is timed by
the one timer of :mod:`hybrid5.optim.cycle` (:class:`~hybrid5.optim.cycle.CycleTimer`):
torque-only (TOPP-RA, circular blends) and, when the design gives ``[drives] max_jerk``,
jerk-limited (:func:`hybrid5.optim.jerk.topp_jerk`, curvature-continuous blends). The
convention is the vendors' (:func:`hybrid5.studies.smoothness.pick_rate`): the round trip
:math:`2T` (A -> B and back, exact without friction), plus a dwell at pick and at place,
cycle :math:`= 2T + 2t_{dwell}`, picks per minute :math:`= 60/\text{cycle}`.

**The largest payload** is where the robot can no longer hold the payload still somewhere on
the path. Every limit of the timer is a torque or a speed limit; the speed limits do not depend
on the mass, and at rest the torque is the gravity torque :math:`C(s) = g(q(s))` (Bobrow 1985),
which is affine in the payload mass :math:`m`: :math:`C(s; m) = C_0(s) + m\,C_1(s)`. A motion
exists (arbitrarily slow) exactly when :math:`|C_j(s; m)| < \tau_{j,max}` on the whole path,
so

.. math::

    m_\max = \min_{s, j:\,C_{1,j}(s) \ne 0}
    \frac{\operatorname{sign}(C_{1,j}(s))\,\tau_{j,max} - C_{0,j}(s)}{C_{1,j}(s)},

on a dense sampling of the path; the minimising joint and point are the binding limit. The
cycle time grows without bound as :math:`m \to m_\max` (the path speed must vanish there), so
the curve is sampled on :math:`[0, (1 - \delta) m_\max]` and its last point named with the limit
that binds. :func:`payload_curve` returns an xarray Dataset; :func:`plot_payload` draws it.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from hybrid5.kinematics import Design, InvalidInputError
from hybrid5.kinematics.design import JOINT_NAMES
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.robot import Robot
from hybrid5.optim.cycle import CycleTimer
from hybrid5.optim.paths import CYCLE_CENTRE, JointPath, standard_cycle
from hybrid5.optim.status import InfeasibleError, SolverError

from .smoothness import DEFAULT_DWELL, pick_rate

__all__ = ["PayloadConfig", "PayloadLimit", "payload_curve", "payload_limit", "plot_payload"]

#: Path samples of the static-limit search (per metre of path).
LIMIT_DENSITY = 5000


@dataclass(frozen=True)
class PayloadConfig:
    """What the curve depends on.

    Attributes
    ----------
    design : str
        Design name or file (no friction: :func:`hybrid5.optim.cycle.require_frictionless`).
    centre : (3,) floats
        Cycle centre (m).
    dwell : float
        Dwell at pick and at place (s).
    n_masses : int
        Payload masses of the curve (>= 3), evenly from 0 to ``(1 - margin) m_max``.
    margin : float
        The curve's last mass is ``(1 - margin)`` of the largest payload (0 < margin < 1).
    n_gridpoints : int
        Uniform TOPP gridpoints before refinement (torque-only and jerk-limited).
    jerk : bool or None
        Also the jerk-limited curve; None: when the design has ``max_jerk``.
    """

    design: str = "wu2017"
    centre: tuple[float, float, float] = CYCLE_CENTRE
    dwell: float = DEFAULT_DWELL
    n_masses: int = 12
    margin: float = 0.02
    n_gridpoints: int = 300
    jerk: bool | None = None

    def __post_init__(self):
        if isinstance(self.n_masses, bool) or not isinstance(self.n_masses, int) \
                or self.n_masses < 3:
            raise InvalidInputError(f"n_masses = {self.n_masses!r}: expected an integer >= 3")
        if not (math.isfinite(self.margin) and 0.0 < self.margin < 1.0):
            raise InvalidInputError(f"margin = {self.margin!r}: expected 0 < margin < 1")
        if not (math.isfinite(self.dwell) and self.dwell >= 0.0):
            raise InvalidInputError(f"dwell = {self.dwell!r} s: must be >= 0")
        if isinstance(self.n_gridpoints, bool) or not isinstance(self.n_gridpoints, int) \
                or self.n_gridpoints < 20:
            raise InvalidInputError(f"n_gridpoints = {self.n_gridpoints!r}: expected an integer "
                                    ">= 20")


@dataclass(frozen=True)
class PayloadLimit:
    """The largest payload and what binds there (:func:`payload_limit`).

    Attributes
    ----------
    mass : float
        Largest payload (kg) the torque limits can hold still everywhere on the path.
    joint : str
        The joint whose torque limit binds.
    s : float
        Path coordinate where it binds (m).
    tip : (3,) tuple
        Tool-tip position there (m).
    torque_limit : float
        That joint's torque limit (N·m, joint side).
    gravity_torque_empty : float
        Its gravity torque there without payload (N·m).
    """

    mass: float
    joint: str
    s: float
    tip: tuple[float, float, float]
    torque_limit: float
    gravity_torque_empty: float

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def describe(self) -> str:
        x, y, z = (1e3 * v for v in self.tip)
        return (f"{self.mass:.4g} kg: the torque limit of {self.joint} "
                f"({self.torque_limit:.4g} N·m) holds the payload still at s = "
                f"{1e3 * self.s:.1f} mm of the move (tip at ({x:.0f}, {y:.0f}, {z:.0f}) mm), where "
                f"gravity alone takes {self.gravity_torque_empty:+.4g} N·m of it without payload")


def _with_payload(design: Design, mass: float) -> Design:
    data = design.to_dict()
    data["body"]["payload_mass"] = float(mass)
    return Design.from_dict(data, source=f"{design.name} with payload {mass:g} kg")


def _gravity(design: Design, centre, s: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gravity torques ``(n, 5)`` (N·m) along the move at ``s``, and the joints ``(n, 5)``."""
    robot = Robot(design)
    q, dq, ddq = JointPath(robot, standard_cycle(centre)).evaluate(s)
    return Dynamics(robot).path_coefficients(q, dq, ddq, friction=False).C, q


def payload_limit(design: Design, centre=CYCLE_CENTRE) -> PayloadLimit:
    """The largest payload (module docstring), on :data:`LIMIT_DENSITY` samples per metre.

    Raises
    ------
    InvalidInputError
        The design cannot hold even no payload still everywhere (its gravity torque alone
        exceeds a limit), or the payload changes no torque.
    """
    empty = _with_payload(design, 0.0)
    probe = _with_payload(design, 1.0)
    length = JointPath(Robot(empty), standard_cycle(centre)).length
    s = np.linspace(0.0, length, max(int(LIMIT_DENSITY * length), 200))
    c0, q = _gravity(empty, centre, s)
    c1 = _gravity(probe, centre, s)[0] - c0
    tau = design.drives.peak_torque
    if np.any(np.abs(c0) >= tau):
        raise InvalidInputError(f"design {design.name!r}: its gravity torque alone exceeds a "
                                "torque limit on the standard cycle; no payload can be carried")
    with np.errstate(divide="ignore", invalid="ignore"):
        bound = np.where(np.abs(c1) > 1e-12, (np.sign(c1) * tau - c0) / c1, np.inf)
    i, j = np.unravel_index(int(np.argmin(bound)), bound.shape)
    if not np.isfinite(bound[i, j]):
        raise InvalidInputError("the payload enters no gravity torque: no limit")
    tip = Robot(empty).fk(q[i])[:3]
    return PayloadLimit(float(bound[i, j]), JOINT_NAMES[j], float(s[i]),
                        tuple(float(v) for v in tip), float(tau[j]), float(c0[i, j]))


def _time(design: Design, centre, n_gridpoints: int, jerk: bool) -> tuple[float, dict]:
    """One-way time (s) and the binding intervals, NaN when no motion meets the limits."""
    try:
        res = CycleTimer(design, jerk=jerk).time(centre, n_gridpoints=n_gridpoints,
                                                 warn=False).result
    except (InfeasibleError, SolverError):
        return math.nan, {}
    return float(res.duration), res.summary()["binding_intervals"]


def payload_curve(config: PayloadConfig):
    """The curve as an xarray Dataset (dimension ``payload``, kg).

    Variables ``one_way``, ``round_trip`` (``2T``), ``cycle`` (``2T + 2 dwell``) and
    ``picks_per_minute`` for the torque-only timer and, with ``jerk``, the same with the suffix
    ``_jerk``; attributes: the largest payload and its binding limit
    (:class:`PayloadLimit`, ``limit_*``), the dwell, the design, the centre.
    """
    import xarray as xr

    base = Design.load(config.design)
    limit = payload_limit(base, config.centre)
    jerk = base.drives.max_jerk is not None if config.jerk is None else bool(config.jerk)
    masses = np.linspace(0.0, (1.0 - config.margin) * limit.mass, config.n_masses)
    data: dict[str, Any] = {}
    binding_last = {}
    for suffix, smooth in (("", False), ("_jerk", True)) if jerk else (("", False),):
        one = np.full(masses.shape, np.nan)
        for k, m in enumerate(masses):
            one[k], binding = _time(_with_payload(base, m), config.centre, config.n_gridpoints,
                                    smooth)
        binding_last[suffix or "_torque"] = binding
        cycle, picks = pick_rate(one, config.dwell)
        data[f"one_way{suffix}"] = ("payload", one, {"units": "s"})
        data[f"round_trip{suffix}"] = ("payload", 2.0 * one, {"units": "s"})
        data[f"cycle{suffix}"] = ("payload", cycle, {"units": "s",
                                                     "long_name": "2 T + 2 dwell"})
        data[f"picks_per_minute{suffix}"] = ("payload", picks, {"units": "1/min"})
    attrs = {"design": base.name, "centre": list(config.centre), "dwell_s": config.dwell,
             "jerk_limited": int(jerk), "last_payload_kg": float(masses[-1]),
             "binding_at_last_payload": "; ".join(
                 f"{k.strip('_')}: " + ", ".join(f"{n} ({c})" for n, c in v.items())
                 for k, v in binding_last.items()),
             **{f"limit_{k}": (list(v) if isinstance(v, tuple) else v)
                for k, v in limit.as_dict().items()},
             "limit_explained": limit.describe()}
    return xr.Dataset(data, coords={"payload": ("payload", masses, {"units": "kg"})}, attrs=attrs)


def plot_payload(ds, fig=None):
    """The datasheet figure: cycle time (with dwells) and picks per minute against the payload."""
    from matplotlib.figure import Figure

    fig = fig or Figure(figsize=(10, 4.4), layout="constrained")
    ax1, ax2 = fig.subplots(1, 2)
    m = ds["payload"].values
    curves = [("", "torque-only (TOPP-RA, arc blends)", "tab:blue", "o")]
    if int(ds.attrs["jerk_limited"]):
        curves.append(("_jerk", "jerk-limited (smooth blends)", "tab:orange", "s"))
    dwell = 1e3 * ds.attrs["dwell_s"]
    for suffix, label, colour, marker in curves:
        ax1.plot(m, 1e3 * ds[f"cycle{suffix}"].values, marker=marker, ms=4, color=colour,
                 label=label)
        ax2.plot(m, ds[f"picks_per_minute{suffix}"].values, marker=marker, ms=4, color=colour,
                 label=label)
    m_max = ds.attrs["limit_mass"]
    for ax in (ax1, ax2):
        ax.axvline(m_max, color="tab:red", ls="--", lw=1,
                   label=f"largest payload {m_max:.3g} kg ({ds.attrs['limit_joint']} torque)")
        ax.set_xlabel("payload at the tool tip (kg)")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
    ax1.set_ylabel(f"cycle 2T + 2 x {dwell:g} ms dwell (ms)")
    ax2.set_ylabel("picks per minute (1/min)")
    ax1.set_title(f"{ds.attrs['design']}: standard-cycle time vs payload", fontsize=10)
    ax2.set_title("pick rate vs payload", fontsize=10)
    return fig
