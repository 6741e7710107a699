r"""The price of smoothness: cycle time of the standard pick-and-place move against the jerk limit.

For a design and a cycle centre, the study times the standard 25/305/25 mm move A -> B

- torque-only (TOPP-RA) on the circular corner blends: today's figure, bang-bang torques;
- torque-only on the curvature-continuous (smooth) blends;
- jerk-limited (:func:`hybrid5.optim.jerk.topp_jerk`) on the smooth blends, for the joint jerk
  limits :math:`J = k\,J_{design}` over a range of factors :math:`k` (``[drives] max_jerk``),
  from very high (where it meets the torque-only optimum) down to slow.

Each move's round trip is twice it (the reversed move is the time-reversed motion, which the same
limits admit without friction, :mod:`hybrid5.optim.cycle`), and the vendors' convention adds a
dwell at pick and at place: cycle :math:`= 2T + 2t_{dwell}`, picks per minute
:math:`= 60/\text{cycle}`. :func:`smoothness_study` returns an xarray Dataset (dimension
``jerk_scale``) with the torque-only references as attributes; :func:`run_smoothness` returns it
with the solved motions (for the profiles); :func:`plot_price` and :func:`plot_profiles` draw
them (matplotlib figures in and out, no pyplot state).
"""

from __future__ import annotations

import contextlib
from dataclasses import asdict, dataclass, field
from numbers import Integral
from typing import Any

import numpy as np
import xarray as xr

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.design import JOINT_NAMES
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.errors import finite_float
from hybrid5.optim.jerk import topp_jerk
from hybrid5.optim.limits import MotionLimits
from hybrid5.optim.paths import CYCLE_CENTRE, JointPath, standard_cycle
from hybrid5.optim.plotstyle import plot_joint_curves
from hybrid5.optim.topp import topp

__all__ = ["DEFAULT_DWELL", "DEFAULT_JERK_SCALES", "SmoothnessConfig", "SmoothnessRuns",
           "pick_rate", "plot_price", "plot_profiles", "run_smoothness", "smoothness_study"]

#: Jerk factors k of the study (J = k * the design's max_jerk), high to low.
DEFAULT_JERK_SCALES = (100.0, 20.0, 5.0, 2.0, 1.0, 0.5, 0.25, 0.1)
#: Dwell at pick and at place (s) of the vendors' cycle convention.
DEFAULT_DWELL = 0.05


def pick_rate(one_way: float, dwell: float) -> tuple[float, float]:
    """Round trip with a dwell at both ends, ``2 T + 2 dwell`` (s), and picks per minute."""
    cycle = 2.0 * one_way + 2.0 * dwell
    return cycle, 60.0 / cycle


@dataclass(frozen=True)
class SmoothnessConfig:
    """What the study computes.

    Attributes
    ----------
    centre : (3,) tuple
        Cycle centre (m).
    jerk_scales : tuple of float
        Factors k of the design's ``max_jerk`` (> 0).
    dwell : float
        Dwell at pick and at place (s, >= 0).
    n_gridpoints : int
        Uniform gridpoints of every jerk-limited solve (>= 20).
    reference_gridpoints : int
        Uniform gridpoints of the two torque-only references (>= 20). TOPP-RA's duration
        converges from above as the grid is refined (+0.25 % at 500, +0.1 % at 1000 against
        2000 gridpoints on the smooth blends), so the reference is fine by default: a coarse
        one could be slower than a jerk-limited motion at a high factor.
    """

    centre: tuple[float, float, float] = CYCLE_CENTRE
    jerk_scales: tuple[float, ...] = DEFAULT_JERK_SCALES
    dwell: float = DEFAULT_DWELL
    n_gridpoints: int = 200
    reference_gridpoints: int = 1000

    def __post_init__(self):
        try:
            values = list(self.centre)
        except TypeError:
            raise InvalidInputError(f"centre = {self.centre!r}: expected 3 values (m)") from None
        centre = tuple(finite_float(v, f"centre[{k}]") for k, v in enumerate(values))
        if len(centre) != 3:
            raise InvalidInputError(f"centre: expected 3 values (m), got {len(centre)}")
        try:
            scales = tuple(finite_float(v, "jerk_scales") for v in self.jerk_scales)
        except TypeError:
            raise InvalidInputError(f"jerk_scales = {self.jerk_scales!r}: expected a sequence "
                                    "of factors") from None
        if not scales or any(k <= 0.0 for k in scales):
            raise InvalidInputError(f"jerk_scales = {list(self.jerk_scales)}: need at least one "
                                    "factor, each > 0")
        dwell = finite_float(self.dwell, "dwell")
        if dwell < 0.0:
            raise InvalidInputError(f"dwell = {dwell} s: must be >= 0")
        for name in ("n_gridpoints", "reference_gridpoints"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, Integral) or value < 20:
                raise InvalidInputError(f"{name} = {value!r}: must be an integer >= 20")
            object.__setattr__(self, name, int(value))
        object.__setattr__(self, "centre", centre)
        object.__setattr__(self, "jerk_scales", tuple(sorted(scales, reverse=True)))
        object.__setattr__(self, "dwell", dwell)


@dataclass(frozen=True)
class SmoothnessRuns:
    """What :func:`run_smoothness` returns: the study's Dataset and the motions behind it.

    Attributes
    ----------
    dataset : xarray.Dataset
        As :func:`smoothness_study` returns it.
    torque_only_arc, torque_only_smooth : ToppResult
        The torque-only references (TOPP-RA) on arc and on smooth blends.
    jerk_limited : dict of float to JerkToppResult
        The jerk-limited motions by factor k (high to low).
    """

    dataset: xr.Dataset
    torque_only_arc: Any
    torque_only_smooth: Any
    jerk_limited: dict[float, Any] = field(default_factory=dict)


def _dynamics_for(design: Design, dynamics: Dynamics | None) -> Dynamics:
    if dynamics is None:
        return Dynamics(Robot(design))
    if not isinstance(dynamics, Dynamics):
        raise InvalidInputError(f"dynamics: expected a Dynamics, got {type(dynamics).__name__}")
    if dynamics.variant != "exact" or dynamics.design.to_toml() != design.to_toml():
        raise InvalidInputError(f"dynamics: {dynamics!r} is not the exact model of design "
                                f"{design.name!r}")
    return dynamics


def run_smoothness(design: Design, config: SmoothnessConfig, *,
                   dynamics: Dynamics | None = None, progress=None) -> SmoothnessRuns:
    """The study (see :func:`smoothness_study`) with its solved motions.

    ``dynamics`` (the exact :class:`~hybrid5.kinematics.dynamics.Dynamics` of ``design``) saves
    its compilation when the caller has one; by default a new one is built. ``progress``:
    ``progress(message)`` returns a context manager around each motion (the two torque-only
    references, then each jerk limit), e.g. the CLI's ``working``; default none.
    """
    if not isinstance(config, SmoothnessConfig):
        raise InvalidInputError(f"config: expected a SmoothnessConfig, got "
                                f"{type(config).__name__}")
    if design.drives.max_jerk is None:
        raise InvalidInputError(f"design {design.name!r}: [drives] max_jerk is not set; the "
                                "study scales it")
    phase = progress or (lambda message: contextlib.nullcontext())
    n_motions = 2 + len(config.jerk_scales)
    with phase(f"smoothness: motion 1 of {n_motions}: building the dynamics and the torque-only "
               "reference on arc blends"):
        dynamics = _dynamics_for(design, dynamics)
        robot = dynamics.robot
        base = MotionLimits.from_design(design)
        arc = topp(JointPath(robot, standard_cycle(config.centre)), base, dynamics=dynamics,
                   n_gridpoints=config.reference_gridpoints)
    max_jerk = np.asarray(design.drives.max_jerk, dtype=float)
    n = config.n_gridpoints
    with phase(f"smoothness: motion 2 of {n_motions}: torque-only reference on smooth blends"):
        smooth_path = JointPath(robot, standard_cycle(config.centre, blend="smooth"))
        smooth = topp(smooth_path, base, dynamics=dynamics,
                      n_gridpoints=config.reference_gridpoints)
    rows, motions = [], {}
    for i, k in enumerate(config.jerk_scales, 3):
        limits = MotionLimits.from_design(design, joint_jerk=k * max_jerk)
        with phase(f"smoothness: motion {i} of {n_motions}: jerk-limited at {k:g} max_jerk "
                   f"({n} gridpoints)"):
            res = topp_jerk(smooth_path, limits, dynamics=dynamics, n_gridpoints=n, warn=False)
        motions[k] = res
        smp = res.sample(5000.0)
        names, counts = np.unique(np.asarray(res.binding), return_counts=True)
        rows.append((k * max_jerk, res.duration, np.abs(smp.qddd).max(axis=0),
                     bool(res.verification.passed), str(names[np.argmax(counts)])))
    scales = np.array(config.jerk_scales)
    one_way = np.array([r[1] for r in rows])
    cycle, picks = pick_rate(one_way, config.dwell)
    attrs = {"design": design.name, "dwell_s": config.dwell, "centre_m": list(config.centre),
             "n_gridpoints": n, "reference_gridpoints": config.reference_gridpoints,
             "design_max_jerk_rad_s3": [float(v) for v in max_jerk]}
    for name, res in (("arc", arc), ("smooth", smooth)):
        c, p = pick_rate(res.duration, config.dwell)
        attrs.update({f"torque_only_{name}_one_way_s": res.duration,
                      f"torque_only_{name}_cycle_s": c, f"torque_only_{name}_picks_per_minute": p})
    ds = xr.Dataset(
        {"joint_jerk_limit": (("jerk_scale", "joint"), np.array([r[0] for r in rows]),
                              {"units": "rad/s^3", "long_name": "joint jerk limit"}),
         "one_way": ("jerk_scale", one_way, {"units": "s", "long_name": "move A -> B"}),
         "round_trip": ("jerk_scale", 2.0 * one_way,
                        {"units": "s", "long_name": "A -> B -> A without dwell"}),
         "cycle_time": ("jerk_scale", cycle, {"units": "s",
                                              "long_name": "round trip with dwell at both ends"}),
         "picks_per_minute": ("jerk_scale", picks, {"units": "1/min"}),
         "peak_jerk": (("jerk_scale", "joint"), np.array([r[2] for r in rows]),
                       {"units": "rad/s^3", "long_name": "largest sampled joint jerk"}),
         "verified": ("jerk_scale", np.array([r[3] for r in rows])),
         "binding": ("jerk_scale", np.array([r[4] for r in rows]))},
        coords={"jerk_scale": ("jerk_scale", scales,
                               {"long_name": "factor k of the design's max_jerk"}),
                "joint": list(JOINT_NAMES)},
        attrs={**attrs, "config": str(asdict(config))})
    return SmoothnessRuns(ds, arc, smooth, motions)


def smoothness_study(design: Design, config: SmoothnessConfig, *,
                     dynamics: Dynamics | None = None) -> xr.Dataset:
    """Cycle times of the standard move against the jerk limit (see the module docstring).

    Returns
    -------
    xarray.Dataset
        Dimension ``jerk_scale`` (k, high to low); variables ``joint_jerk_limit`` (k, joint;
        rad/s³), ``one_way`` (s), ``round_trip`` (s, ``2 one_way``), ``cycle_time`` (s, round
        trip with dwells), ``picks_per_minute``, ``peak_jerk`` (k, joint; rad/s³, sampled at
        5 kHz), ``verified`` (bool), ``binding`` (the limit binding on most intervals);
        attributes: the torque-only one-way times on arc and smooth blends, their cycle times and
        pick rates, the design's max_jerk, the configuration and the design.

    Raises
    ------
    InvalidInputError
        The design has no ``[drives] max_jerk``; ``dynamics`` is not the design's exact model.
    InfeasibleError, SolverError
        From the solves.
    """
    return run_smoothness(design, config, dynamics=dynamics).dataset


def _figure(width: float, height: float):
    from matplotlib.figure import Figure

    return Figure(figsize=(width, height), layout="constrained")


def plot_price(ds: xr.Dataset):
    """Cycle time (round trip with dwell) against the drive-arm jerk limit, with the torque-only
    references and the design's own limit; a second axis gives picks per minute."""
    fig = _figure(7.5, 4.6)
    ax = fig.add_subplot()
    jerk = ds["joint_jerk_limit"].sel(joint="theta1").values
    ax.semilogx(jerk, 1e3 * ds["cycle_time"].values, "o-", color="tab:blue",
                label="jerk-limited, smooth blends")
    for name, style, colour in (("arc", "--", "tab:red"), ("smooth", ":", "0.2")):
        cycle = 1e3 * ds.attrs[f"torque_only_{name}_cycle_s"]
        ax.axhline(cycle, color=colour, ls=style, lw=1.5,
                   label=f"torque only (bang-bang), {name} blends: {cycle:.1f} ms")
    if "design_max_jerk_rad_s3" in ds.attrs:
        design_jerk = float(np.atleast_1d(ds.attrs["design_max_jerk_rad_s3"])[0])
        ax.axvline(design_jerk, color="tab:green", ls="-.", lw=1.2,
                   label=f"design max_jerk: {design_jerk:.0f} rad/s³")
    ratio = ds["joint_jerk_limit"].sel(joint="beta").values / jerk
    wrist = (f"; wrist {ratio[0]:.3g} times it" if np.allclose(ratio, ratio[0]) and ratio[0] != 1
             else "")
    ax.set_xlabel(f"drive-arm jerk limit (rad/s³{wrist})")
    ax.set_ylabel(f"cycle time, dwell {1e3 * ds.attrs['dwell_s']:.0f} ms at both ends (ms)")
    ax.set_title(f"The price of smoothness: standard cycle, design {ds.attrs['design']}")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="upper right", fontsize="small")
    sec = ax.secondary_yaxis("right", functions=(lambda ms: 6e4 / np.maximum(ms, 1e-9),
                                                 lambda ppm: 6e4 / np.maximum(ppm, 1e-9)))
    sec.set_ylabel("picks per minute")
    return fig


def _symlog_ticks(ax, linthresh: float) -> None:
    """Ticks at 0 and the powers of ten beyond ``linthresh`` only (none inside the linear band,
    where their labels would overlap)."""
    low, high = ax.get_ylim()
    top = max(abs(low), abs(high), 10.0 * linthresh)
    powers = 10.0 ** np.arange(np.log10(linthresh), np.ceil(np.log10(top)) + 1)
    ticks = np.concatenate([-powers[::-1], [0.0], powers])
    ax.set_yticks(ticks[(ticks >= low) & (ticks <= high)])


def plot_profiles(torque_only, jerk_limited, *, rate: float = 5000.0,
                  titles: tuple[str, str] = ("torque only (TOPP-RA)", "jerk-limited"),
                  suptitle: str | None = None):
    """Joint torques (over their limits) and joint jerks of two motions side by side: the
    torque-only TOPP and a jerk-limited one (each a result with ``sample`` and ``limits``).

    Rows share their scale, so the jerk of the torque-only motion (by differences of its
    sampled accelerations, ``rate`` Hz: it grows with the rate, the torques jump) is seen
    against the jerk-limited one's; the limits are drawn in black (torque) and in black and grey
    (drive-arm and wrist jerk). One legend under the panels.
    """
    fig = _figure(11.0, 7.0)
    axes = fig.subplots(2, 2, sharex="col", sharey="row")
    linthresh = 1e3
    for col, (res, title) in enumerate(zip((torque_only, jerk_limited), titles, strict=True)):
        smp = res.sample(rate)
        limit = np.asarray(res.limits.joint_torque)
        by_differences = smp.qddd is None
        jerk = np.gradient(smp.qdd, smp.t, axis=0) if by_differences else smp.qddd
        plot_joint_curves(axes[0, col], 1e3 * smp.t, smp.tau / limit)
        plot_joint_curves(axes[1, col], 1e3 * smp.t, jerk)
        for sign in (1.0, -1.0):
            axes[0, col].axhline(sign, color="k", lw=0.8, label="torque limit" if sign > 0 else None)
        if res.limits.joint_jerk is not None:
            jl = np.asarray(res.limits.joint_jerk)
            for value, what, colour in ((jl[:3].max(), "drive arms", "k"),
                                        (jl[3:].max(), "wrist", "0.55")):
                for sign in (1.0, -1.0):
                    axes[1, col].axhline(sign * value, color=colour, lw=0.9, ls="-",
                                         label=f"jerk limit, {what}" if sign > 0 else None)
        axes[0, col].set_title(f"{title}: {1e3 * res.duration:.1f} ms")
        axes[1, col].set_title("joint jerk" + (f" by differences at {rate / 1e3:g} kHz"
                                               if by_differences else " (exact)"),
                               fontsize="medium")
        axes[1, col].set_xlabel("time (ms)")
        axes[0, col].grid(alpha=0.3)
        axes[1, col].grid(alpha=0.3)
    axes[0, 0].set_ylabel("joint torque / its limit (-)")
    axes[1, 0].set_ylabel(f"joint jerk (rad/s³, symlog, linear within ±{linthresh:g})")
    axes[1, 0].set_yscale("symlog", linthresh=linthresh)
    _symlog_ticks(axes[1, 0], linthresh)
    handles, labels = {}, []
    for ax in axes.flat:
        for h, lab in zip(*ax.get_legend_handles_labels(), strict=True):
            if lab not in handles:
                handles[lab] = h
                labels.append(lab)
    fig.legend([handles[lab] for lab in labels], labels, loc="outside lower center",
               ncol=len(labels), fontsize="small")
    if suptitle:
        fig.suptitle(suptitle)
    return fig
