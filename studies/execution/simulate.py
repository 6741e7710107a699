r"""A planned joint trajectory executed in MuJoCo under a controller: :func:`simulate`.

The plant is the design's MJCF model (:class:`hybrid5.kinematics.mjcf.MujocoModel`: the closed
chain with its loops closed by equality constraints, the same robot as
:class:`hybrid5.kinematics.dynamics.Dynamics`, checked against it to 1e-14 in
``tests/test_mujoco.py``), with the mismatch of :class:`.controller.MismatchConfig` applied.
The controller knows the nominal design only.

Timing. Control instants :math:`t_k = t_0 + kT`, :math:`T = 1/f` (default 1 kHz); MuJoCo steps
``substeps`` times per period (RK4, default 0.1 ms), the torque held over the period, as a
drive's current loop holds its set point. At each instant the controller reads the encoders
(:class:`.controller.EncoderConfig`), forms the error against the reference and sets the torque
(:class:`.controller.ControlLaw`); the run goes on ``hold_s`` after the last sample with the
reference held at its final joints, at rest.

Reference and feedforward. The reference between samples is the cubic Hermite interpolant of
the samples' joints and rates (exact at the samples; the accelerations are not needed). The
computed-torque feedforward over period :math:`k` is the inverse dynamics (ours) at the
period's middle with the period's mean acceleration,

.. math::

    \tau_{ff,k} = \mathrm{ID}\Big(q_{ref}(t_k + T/2),\ \dot q_{ref}(t_k + T/2),\
    \frac{\dot q_{ref}(t_k + T) - \dot q_{ref}(t_k)}{T}\Big),

the held torque that changes the rates as the plan does over the period (to second order in
:math:`T`). Holding the sampled :math:`\tau(t_k)` instead is a first-order hold error: on the
torque-limited standard cycle, whose torques jump between their limits within a period, the
tool then drifts by millimetres under feedforward alone, against 0.05 mm with the mean
(``docs/simulate.md``).

Outputs. The tool tip is MuJoCo's (the ``tip`` site of the plant), compared with the tip of the
reference joints by our forward kinematics; :class:`TrackingSummary` gives the error during the
motion (max, RMS), at its end and ``settle_s`` after it, the time spent in saturation and the
peak torques against the drives' limits.
"""

from __future__ import annotations

import functools
import math
import warnings
from dataclasses import dataclass, fields
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.design import JOINT_NAMES
from hybrid5.kinematics.files import write_json
from hybrid5.kinematics.mjcf import DEFAULT_SOLREF, MujocoModel
from hybrid5.optim.status import InaccurateSolutionWarning, SolverError, SolveStats, Status

from .controller import ControlLaw, SimulationConfig

#: Largest loop-closure gap (m) of a faithful run: the MJCF's soft loop constraints stretch
#: under load; beyond 1 um (a fiftieth of the 0.05 mm settled-error target) the run warns.
LOOP_TOLERANCE = 1e-6


@dataclass(frozen=True)
class TrackingSummary:
    """The numbers of a run (SI); :meth:`as_dict` is the summary JSON's ``tracking``.

    Attributes
    ----------
    law : str
    rate_hz, timestep_s : float
        Control rate (Hz) and physics timestep (s).
    motion_end_s, run_end_s : float
        Time of the trajectory's last sample and of the run's end (s).
    max_error_m, rms_error_m : float
        Tool-tip tracking error during the motion, up to its end (m).
    end_error_m : float
        At the motion's end: the first control instant at or after ``motion_end_s`` (m).
    settle_s, settled_error_m : float
        Settling time (s) and the largest error from ``motion_end_s + settle_s`` on (m).
    final_error_m : float
        At the end of the run (m).
    max_joint_error_rad : list of 5 floats
        Largest :math:`|q_{ref} - q|` per joint over the run (rad).
    saturation_time_s : float
        Control periods in which some drive was saturated, times the period (s).
    saturation_time_per_joint_s : list of 5 floats
    saturation_fraction : float
        ``saturation_time_s`` over the motion's duration (-).
    peak_torque_Nm, peak_torque_use : list of 5 floats
        Largest commanded torque (N·m) and its ratio to the limit (-).
    torque_limit_Nm : list of 5 floats
        The saturation, ``Drives.peak_torque`` (N·m).
    max_loop_gap_m : float
        Largest gap of the MJCF's soft loop closures over the run (m).
    """

    law: str
    rate_hz: float
    timestep_s: float
    motion_end_s: float
    run_end_s: float
    max_error_m: float
    rms_error_m: float
    end_error_m: float
    settle_s: float
    settled_error_m: float
    final_error_m: float
    max_joint_error_rad: list[float]
    saturation_time_s: float
    saturation_time_per_joint_s: list[float]
    saturation_fraction: float
    peak_torque_Nm: list[float]
    peak_torque_use: list[float]
    torque_limit_Nm: list[float]
    max_loop_gap_m: float

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class SimulationResult:
    """What :func:`simulate` returns.

    Attributes
    ----------
    status : Status
        ``OPTIMAL``, or ``OPTIMAL_INACCURATE`` (warned) when the loop closures opened beyond
        :data:`LOOP_TOLERANCE`; a run that diverged raises instead.
    message : str
    dataset : xarray.Dataset
        Over ``time`` (the control instants, (K,)), ``joint`` (5) and ``axis`` (x, y, z):
        ``q``, ``qd`` (the plant's joints and rates, rad, rad/s), ``q_measured`` (the encoder
        readings), ``q_ref``, ``qd_ref``, ``tau`` (commanded and held, saturated; N·m),
        ``tau_ff`` (the feedforward), ``saturated`` (bool), ``tip``, ``tip_ref`` (m),
        ``tool_error`` (m), ``loop_gap`` (m); attributes ``design``, ``design_digest``,
        ``plant`` (the plant's design TOML) and ``motion_end_s``.
    tracking : TrackingSummary
    config : SimulationConfig
    stats : SolveStats
        Wall time per phase (model, feedforward, run).
    """

    status: Status
    message: str
    dataset: xr.Dataset
    tracking: TrackingSummary
    config: SimulationConfig
    stats: SolveStats

    @property
    def success(self) -> bool:
        return self.status.is_success

    def summary(self) -> dict[str, Any]:
        """JSON-ready: status, the tracking numbers, the configuration, the designs, timings."""
        return {"success": self.success, "status": self.status.value, "message": self.message,
                "design": self.dataset.attrs["design"],
                "design_digest": self.dataset.attrs["design_digest"],
                "tracking": self.tracking.as_dict(), "config": self.config.as_dict(),
                "stats": self.stats.as_dict()}

    def write_summary(self, path) -> Path:
        """Write :meth:`summary` as strict JSON, atomically (:func:`.files.write_json`)."""
        return write_json(path, self.summary())


@dataclass(frozen=True)
class Reference:
    """The planned joints between samples: cubic Hermite in (q, qd), held after the end.

    Parameters
    ----------
    t : (N,) array
        Sample times (s), strictly increasing.
    q, qd : (N, 5) arrays
        Joints (rad) and rates (rad/s) at the samples.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray

    @functools.cached_property
    def _spline(self):
        from scipy.interpolate import CubicHermiteSpline

        return CubicHermiteSpline(self.t, self.q, self.qd, axis=0)

    def __call__(self, times) -> tuple[np.ndarray, np.ndarray]:
        """Joints and rates (n, 5) at ``times`` (n,); after the last sample its joints, at rest."""
        times = np.asarray(times, dtype=float)
        if self.t.size == 1:
            return np.repeat(self.q, times.size, axis=0), np.zeros((times.size, 5))
        inside = np.clip(times, self.t[0], self.t[-1])
        q, qd = self._spline(inside), self._spline(inside, 1)
        after = times > self.t[-1]
        q[after], qd[after] = self.q[-1], 0.0
        return q, qd


def _checked_reference(robot: Robot, trajectory) -> Reference:
    """The trajectory's samples, validated: shapes, finite, increasing times, joint ranges."""
    try:
        t, q, qd = (np.asarray(getattr(trajectory, k), dtype=float) for k in ("t", "q", "qd"))
    except (AttributeError, TypeError, ValueError) as err:
        raise InvalidInputError(f"trajectory: expected t (N,), q and qd (N, 5) arrays ({err})") \
            from None
    n = t.shape[0] if t.ndim == 1 else -1
    if n < 1 or q.shape != (n, 5) or qd.shape != (n, 5):
        raise InvalidInputError(f"trajectory: expected t (N,), q and qd (N, 5); got shapes "
                                f"{t.shape}, {q.shape}, {qd.shape}")
    for name, values in (("t", t), ("q", q), ("qd", qd)):
        bad = np.argwhere(~np.isfinite(values.reshape(n, -1)))
        if bad.size:
            row = int(bad[0, 0])
            raise InvalidInputError(f"trajectory: {name} at sample {row} "
                                    f"(t = {float(t[row])!r} s) is not finite")
    steps = np.diff(t)
    if (steps <= 0).any():
        row = int(np.argmax(steps <= 0)) + 1
        raise InvalidInputError(f"trajectory: t must increase; sample {row} has "
                                f"t = {float(t[row])!r} s after {float(t[row - 1])!r} s")
    reach = robot.joint_reachability(q)
    if not reach.reachable.all():
        row = int(np.argmin(reach.reachable))
        values = ", ".join(f"{nm} = {v:.6g}" for nm, v in zip(JOINT_NAMES, q[row], strict=True))
        raise InvalidInputError(f"trajectory: sample {row} (t = {float(t[row])!r} s) is "
                                f"outside the design's joint ranges or workspace ({values} rad): "
                                f"{reach.describe(row)}")
    return Reference(t, q, qd)


def _check_design(design: Design, trajectory) -> None:
    planned = (getattr(trajectory, "metadata", None) or {}).get("design_digest")
    if planned is not None and planned != design.digest:
        name = trajectory.metadata.get("design", "?")
        raise InvalidInputError(
            f"trajectory: planned for design {name!r} (design_digest {planned[:12]}...), not "
            f"for the design simulated, {design.name!r} ({design.digest[:12]}...); give the "
            f"design it was planned for")


def _encoder(config, design: Design, n: int):
    """Readings of true joints: noise, then rounding to the encoder step (module notes)."""
    noise = np.random.default_rng(config.seed).normal(0.0, config.noise_rad, (n, 5))
    step = config.resolution(design)
    quantised = step > 0

    def read(k: int, q: np.ndarray) -> np.ndarray:
        out = q + noise[k]
        out[quantised] = np.round(out[quantised] / step[quantised]) * step[quantised]
        return out

    return read


def simulate(design: Design, trajectory, config: SimulationConfig | None = None, *,
             dynamics=None) -> SimulationResult:
    """Execute a joint trajectory in MuJoCo under the configured controller.

    Parameters
    ----------
    design : Design
        The design the trajectory was planned for (the controller's model; the plant is it with
        ``config.mismatch`` applied).
    trajectory : Trajectory or any object with ``t`` (N,), ``q`` and ``qd`` (N, 5)
        Samples (s, rad, rad/s), e.g. :func:`hybrid5.studies.trajectory_file.read_trajectory`
        or ``ToppResult.sample(rate)``; a ``metadata`` dict's ``design_digest``, if any, must be
        the design's.
    config : SimulationConfig, optional
        Default: computed torque plus PD at 1 kHz, nominal plant, ideal encoders.
    dynamics : Dynamics, optional
        The controller's model of ``design`` (built if omitted; compiling takes seconds).

    Returns
    -------
    SimulationResult

    Raises
    ------
    InvalidInputError
        A malformed trajectory (shapes, non-finite, non-increasing t), a sample outside the
        joint ranges or the workspace, a trajectory planned for another design, a timestep
        too long for the model's loop closures.
    SolverError
        MuJoCo diverged (``NUMERICAL_ERROR``), naming the time.
    """
    import mujoco

    from hybrid5.kinematics.dynamics import Dynamics

    config = SimulationConfig() if config is None else config
    if not isinstance(config, SimulationConfig):
        raise InvalidInputError(f"config: expected a SimulationConfig, got "
                                f"{type(config).__name__}")
    if not isinstance(design, Design):
        raise InvalidInputError(f"design: expected a Design, got {type(design).__name__}")
    ctl = config.controller
    if ctl.timestep > DEFAULT_SOLREF[0] / 2:
        raise InvalidInputError(
            f"[controller] rate_hz = {ctl.rate_hz!r}, substeps = {ctl.substeps!r}: physics "
            f"timestep {ctl.timestep!r} s exceeds half the loop closures' time constant "
            f"({DEFAULT_SOLREF[0]!r} s); raise substeps to at least "
            f"{math.ceil(2 * ctl.period / DEFAULT_SOLREF[0])}")
    _check_design(design, trajectory)
    dynamics = Dynamics(Robot(design)) if dynamics is None else dynamics
    if dynamics.robot.design != design:
        raise InvalidInputError(f"dynamics: a model of design {dynamics.robot.design.name!r}, "
                                f"not of the design simulated, {design.name!r}")
    robot = dynamics.robot
    reference = _checked_reference(robot, trajectory)
    stats = SolveStats(solver="mujoco", attempts=1)
    with stats.timer("model"):
        plant = MujocoModel(config.mismatch.plant(design), timestep=ctl.timestep)
        m = plant.model
    t0, t_end = float(reference.t[0]), float(reference.t[-1])
    count = round((t_end - t0 + config.hold_s) / ctl.period) + 1
    times = t0 + np.arange(count) * ctl.period
    with stats.timer("feedforward"):
        q_ref, qd_ref = reference(times)
        law = ControlLaw.from_config(ctl, design, np.diag(dynamics.mass_matrix(reference.q[0])))
        if ctl.law == "computed_torque":
            q_mid, qd_mid = reference(times + ctl.period / 2)
            acc = (reference(times + ctl.period)[1] - qd_ref) / ctl.period
            tau_ff = dynamics.inverse_dynamics(q_mid, qd_mid, acc)
        else:
            tau_ff = np.zeros((count, 5))
    read = _encoder(config.encoder, design, count)
    data = mujoco.MjData(m)
    start = plant.state(reference.q[0], reference.qd[0])
    data.qpos[:], data.qvel[:] = start.qpos, start.qvel
    tip_site = m.site("tip").id
    ends = [(m.site(f"forearm{i}_end").id, m.site(f"platform_c{i}").id) for i in (1, 2, 3)]
    q, qd, q_meas, tau = (np.empty((count, 5)) for _ in range(4))
    saturated = np.empty((count, 5), dtype=bool)
    tip, gap = np.empty((count, 3)), np.empty(count)
    bad_acc = data.warning[mujoco.mjtWarning.mjWARN_BADQACC]
    with stats.timer("run"):
        previous = None
        for k in range(count):  # the closed loop itself: one controller update per period
            # MuJoCo resets a diverged state to qpos0 and counts a warning: never report it
            if bad_acc.number or not np.isfinite(data.qvel).all():
                raise SolverError(f"MuJoCo diverged before t = {float(times[k])!r} s (bad "
                                  f"accelerations)", status=Status.NUMERICAL_ERROR)
            mujoco.mj_kinematics(m, data)  # positions of this state: mj_step leaves the last's
            q[k], qd[k] = plant.joints(data.qpos, data.qvel)
            tip[k] = data.site_xpos[tip_site]
            gap[k] = max(np.linalg.norm(data.site_xpos[a] - data.site_xpos[b]) for a, b in ends)
            q_meas[k] = read(k, q[k])
            error = q_ref[k] - q_meas[k]
            tau[k], saturated[k] = law.torque(tau_ff[k], error,
                                              error if previous is None else previous)
            previous = error
            data.ctrl[:] = plant.ctrl(tau[k])
            mujoco.mj_step(m, data, nstep=ctl.substeps)
    stats.iterations = count
    tip_ref = robot.fk(q_ref)[:, :3]
    error = np.linalg.norm(tip - tip_ref, axis=1)
    tracking = _tracking(config, times, error, q - q_ref, tau, saturated, law.peak, gap, t_end)
    dataset = _dataset(times, q, qd, q_meas, q_ref, qd_ref, tau, tau_ff, saturated, tip,
                       tip_ref, error, gap)
    dataset.attrs.update(design=design.name, design_digest=design.digest,
                         plant=plant.design.to_toml(), motion_end_s=t_end)
    if tracking.max_loop_gap_m > LOOP_TOLERANCE:
        status = Status.OPTIMAL_INACCURATE
        message = (f"the loop closures opened by up to {tracking.max_loop_gap_m:.3g} m "
                   f"(> {LOOP_TOLERANCE:g} m): the plant is softer than the rigid robot")
        warnings.warn(message, InaccurateSolutionWarning, stacklevel=2)
    else:
        status, message = Status.OPTIMAL, "simulated"
    return SimulationResult(status, message, dataset, tracking, config, stats)


def _tracking(config: SimulationConfig, times, error, joint_error, tau, saturated, peak, gap,
              t_end: float) -> TrackingSummary:
    ctl = config.controller
    end = int(np.argmax(times >= t_end - 1e-12))
    during = np.arange(times.size) <= end
    settled = times >= t_end + config.settle_s - 1e-12
    in_motion = saturated[during]
    duration = max(t_end - times[0], ctl.period)
    return TrackingSummary(
        law=ctl.law, rate_hz=ctl.rate_hz, timestep_s=ctl.timestep, motion_end_s=t_end,
        run_end_s=float(times[-1]), max_error_m=float(error[during].max()),
        rms_error_m=float(np.sqrt(np.mean(error[during] ** 2))), end_error_m=float(error[end]),
        settle_s=config.settle_s, settled_error_m=float(error[settled].max()),
        final_error_m=float(error[-1]),
        max_joint_error_rad=np.abs(joint_error).max(axis=0).tolist(),
        saturation_time_s=float(saturated.any(axis=1).sum() * ctl.period),
        saturation_time_per_joint_s=(saturated.sum(axis=0) * ctl.period).tolist(),
        saturation_fraction=float(in_motion.any(axis=1).sum() * ctl.period / duration),
        peak_torque_Nm=np.abs(tau).max(axis=0).tolist(),
        peak_torque_use=(np.abs(tau).max(axis=0) / peak).tolist(), torque_limit_Nm=peak.tolist(),
        max_loop_gap_m=float(gap.max()))


def _dataset(times, q, qd, q_meas, q_ref, qd_ref, tau, tau_ff, saturated, tip, tip_ref, error,
             gap) -> xr.Dataset:
    joint = ("time", "joint")
    axis = ("time", "axis")
    return xr.Dataset(
        {"q": (joint, q, {"units": "rad"}), "qd": (joint, qd, {"units": "rad/s"}),
         "q_measured": (joint, q_meas, {"units": "rad"}), "q_ref": (joint, q_ref, {"units": "rad"}),
         "qd_ref": (joint, qd_ref, {"units": "rad/s"}), "tau": (joint, tau, {"units": "N m"}),
         "tau_ff": (joint, tau_ff, {"units": "N m"}), "saturated": (joint, saturated),
         "tip": (axis, tip, {"units": "m"}), "tip_ref": (axis, tip_ref, {"units": "m"}),
         "tool_error": ("time", error, {"units": "m"}), "loop_gap": ("time", gap, {"units": "m"})},
        coords={"time": ("time", times, {"units": "s"}), "joint": list(JOINT_NAMES),
                "axis": ["x", "y", "z"]})
