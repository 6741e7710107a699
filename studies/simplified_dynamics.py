r"""How wrong is the usual simplified dynamics? Peak torque error on the standard cycle.

The simplified model (``Dynamics(robot, variant="simplified")``) lumps each forearm's mass 2/3 at
its elbow and 1/3 at the platform and neglects the forearm's rotation. This study runs the
standard pick-and-place cycle (``hybrid5.optim.paths.standard_cycle``: 25/305/25 mm, 12.5 mm
blends, roll 0 -> 90°) A -> B then B -> A, each leg of ``duration`` seconds with the rest-to-rest
7th-order time law :math:`\sigma(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7` (zero rate, acceleration
and jerk at both ends), and compares joint torques of the two models.

>>> from hybrid5.studies.simplified_dynamics import SimplifiedStudyConfig, run, summarize
>>> ds = run(SimplifiedStudyConfig())          # doctest: +SKIP
>>> summarize(ds).peak_error_percent           # doctest: +SKIP
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from importlib import metadata

import casadi
import numpy as np
import xarray as xr

from hybrid5.kinematics import JOINT_NAMES, Design, InvalidInputError, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.paths import JointPath, standard_cycle


@dataclass(frozen=True)
class SimplifiedStudyConfig:
    """Configuration of the study.

    Attributes
    ----------
    design : str
        Shipped design name or design file path.
    duration : float
        Time of one leg A -> B (s), default 0.3.
    samples : int
        Time samples per leg (>= 11), default 1501.
    """

    design: str = "wu2017"
    duration: float = 0.3
    samples: int = 1501

    def __post_init__(self):
        if not (isinstance(self.duration, int | float) and math.isfinite(self.duration)
                and self.duration > 0):
            raise InvalidInputError(f"duration = {self.duration!r}: must be a finite number > 0 (s)")
        if isinstance(self.samples, bool) or not isinstance(self.samples, int) or self.samples < 11:
            raise InvalidInputError(f"samples = {self.samples!r}: must be an integer >= 11")


def time_law(u: np.ndarray):
    """Rest-to-rest 7th-order law: sigma(u) and its first two derivatives in u, u in [0, 1]."""
    s = 35 * u**4 - 84 * u**5 + 70 * u**6 - 20 * u**7
    ds = 140 * u**3 - 420 * u**4 + 420 * u**5 - 140 * u**6
    dds = 420 * u**2 - 1680 * u**3 + 2100 * u**4 - 840 * u**5
    return s, ds, dds


def cycle_states(robot: Robot, duration: float, samples: int):
    """Time (s), q, qd, qdd (rad, rad/s, rad/s²) of the cycle A -> B -> A, (2 samples, 5)."""
    path = JointPath(robot, standard_cycle())
    length = path.length
    u = np.linspace(0.0, 1.0, samples)
    sig, dsig, ddsig = time_law(u)
    legs = []
    for forward in (True, False):
        s = length * (sig if forward else 1.0 - sig)
        sd = length * dsig / duration * (1.0 if forward else -1.0)
        sdd = length * ddsig / duration**2 * (1.0 if forward else -1.0)
        q, dq, ddq = path.evaluate(s)
        legs.append((q, dq * sd[:, None], dq * sdd[:, None] + ddq * sd[:, None] ** 2))
    t = np.concatenate([u * duration, duration + u * duration])
    q, qd, qdd = (np.concatenate([a, b]) for a, b in zip(*legs, strict=True))
    return t, q, qd, qdd


def run(config: SimplifiedStudyConfig) -> xr.Dataset:
    """Torques of both models along the cycle and the simplified model's error per axis.

    Returns
    -------
    xarray.Dataset
        ``tau_exact``, ``tau_simplified`` (time, joint) in N·m; per joint: ``peak_exact``,
        ``peak_simplified`` (max |tau|, N·m), ``peak_error_percent``
        (100 (peak_simplified - peak_exact) / peak_exact) and ``max_error_percent``
        (100 max_t |tau_simplified - tau_exact| / peak_exact). Attributes: the config, the
        package versions; no randomness is involved.
    """
    if not isinstance(config, SimplifiedStudyConfig):
        raise InvalidInputError(f"config: expected a SimplifiedStudyConfig, got "
                                f"{type(config).__name__}")
    robot = Robot(Design.load(config.design))
    t, q, qd, qdd = cycle_states(robot, config.duration, config.samples)
    # a few thousand states: the interpreted CasADi graph is quicker than compiling it
    exact = Dynamics(robot, jit=False).inverse_dynamics(q, qd, qdd)
    simple = Dynamics(robot, variant="simplified", jit=False).inverse_dynamics(q, qd, qdd)
    peak_e, peak_s = np.abs(exact).max(axis=0), np.abs(simple).max(axis=0)
    dims = ("time", "joint")
    return xr.Dataset(
        {
            "tau_exact": (dims, exact, {"units": "N m"}),
            "tau_simplified": (dims, simple, {"units": "N m"}),
            "peak_exact": ("joint", peak_e, {"units": "N m"}),
            "peak_simplified": ("joint", peak_s, {"units": "N m"}),
            "peak_error_percent": ("joint", 100.0 * (peak_s - peak_e) / peak_e, {"units": "%"}),
            "max_error_percent": ("joint", 100.0 * np.abs(simple - exact).max(axis=0) / peak_e,
                                  {"units": "%"}),
        },
        coords={"time": ("time", t, {"units": "s"}), "joint": list(JOINT_NAMES)},
        attrs={
            "study": "simplified dynamics error on the standard cycle",
            **{f"config_{k}": v for k, v in asdict(config).items()},
            "config_duration_units": "s",
            "hybrid5_version": metadata.version("hybrid5"),
            "casadi_version": casadi.__version__,
            "numpy_version": np.__version__,
            "seed": "none (deterministic)",
        },
    )


@dataclass(frozen=True)
class SimplifiedSummary:
    """The study's key numbers (from the dataset of :func:`run`, see :func:`summarize`).

    Attributes
    ----------
    leg_duration_s : float
        Time of one leg A -> B (s).
    peak_error_percent : 5 floats
        Per joint (theta1..beta), ``100 (peak_simplified - peak_exact) / peak_exact`` (%).
    max_error_percent : 5 floats
        Per joint, the largest pointwise error ``100 max_t |tau_simplified - tau_exact| /
        peak_exact`` (%); not finite for a joint whose exact peak is zero.
    """

    leg_duration_s: float
    peak_error_percent: tuple[float, ...]
    max_error_percent: tuple[float, ...]

    @property
    def largest_error_percent(self) -> float:
        """The largest pointwise error over the joints (%), NaN ignored."""
        return float(np.nanmax(self.max_error_percent))

    def as_dict(self) -> dict:
        """JSON-ready, keyed by the field names (lists for the per-joint values)."""
        return {"leg_duration_s": self.leg_duration_s,
                "peak_error_percent": list(self.peak_error_percent),
                "max_error_percent": list(self.max_error_percent)}


def summarize(ds: xr.Dataset) -> SimplifiedSummary:
    """The key numbers of a dataset written by :func:`run` (or read back from its netCDF file)."""
    return SimplifiedSummary(
        leg_duration_s=float(ds.attrs["config_duration"]),
        peak_error_percent=tuple(float(v) for v in ds["peak_error_percent"].values),
        max_error_percent=tuple(float(v) for v in ds["max_error_percent"].values))


def plot_comparison(ds: xr.Dataset, peak_torque):
    """Two panels over time: the drive arms' torques, exact (shared joint styles) and simplified
    (thin black dashes over them), with the joint-side peak torques ``peak_torque`` (5,) (N·m)
    as limit lines; below, the error ``tau_simplified - tau_exact`` per joint (N·m). The study's
    time law is fixed, not fitted to the limits, so torques above the lines are reported, not
    planned. Returns the figure."""
    from matplotlib.figure import Figure

    from hybrid5.optim.plotstyle import JOINT_LABELS, legend_outside, plot_joint_curves

    fig = Figure(figsize=(10, 6.4), layout="constrained")
    top, bottom = fig.subplots(2, 1, sharex=True, height_ratios=(2, 1))
    t = ds["time"].values
    exact, simple = ds["tau_exact"].values, ds["tau_simplified"].values
    plot_joint_curves(top, t, exact, joints=range(3),
                      label=lambda j: f"{JOINT_LABELS[j]} exact")
    for j in range(3):
        top.plot(t, simple[:, j], color="k", ls=(0, (2, 3)), lw=0.8,
                 label="simplified (each joint)" if j == 0 else None)
    limit = float(peak_torque[0])
    for sign in (1.0, -1.0):
        top.axhline(sign * limit, color="tab:red", ls="--", lw=1.0,
                    label=f"drive-arm peak torque ±{limit:.4g} N·m" if sign > 0 else None)
    over = np.abs(exact[:, :3]).max(axis=0) / limit
    top.set(ylabel="joint torque (N·m)",
            title=f"torques; this fixed time law is not limit-aware: the peaks reach "
                  f"{over.max():.2f} x the limit ({JOINT_LABELS[int(np.argmax(over))]})")
    top.grid(alpha=0.3)
    legend_outside(top, where="right")
    plot_joint_curves(bottom, t, simple - exact, joints=range(3))
    bottom.axhline(0.0, color="0.5", lw=0.6)
    bottom.set(xlabel="time (s)", ylabel="simplified - exact (N·m)",
               title="error of the simplified model")
    bottom.grid(alpha=0.3)
    legend_outside(bottom, where="right")
    fig.suptitle("Exact vs simplified dynamics on the standard cycle A->B->A "
                 f"({float(ds.attrs['config_duration']):g} s per leg)")
    return fig
