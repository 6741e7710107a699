r"""The seed paper's experiment and dynamic simulation, redone and checked.

Wu et al. 2017 ("Kinematics and dynamics analysis of a novel five-degrees-of-freedom hybrid
robot", Experiment and Dynamics simulation sections) move the tool from
:math:`P_1 = (0, 0, -500\,\text{mm}, 0, 0)` to :math:`P_2 = (50, 200, -800\,\text{mm}, \pi/2,
\pi/4)` by joint interpolation (their Fig. 9), simulate the move from the initial to the final
posture in 0.5 s in ADAMS (Figs. 5-8) and report "0 to 600 mm/s in 0.5 s" and "maximum joint torque
2 N·m and more".

This study

1. states the finding on :math:`P_1`: as a tool-tip pose it is outside the workspace of the seed's
   own dimensions (arm 1 cannot close its loop: the platform would have to be at
   :math:`z_0 = -0.28` m, above the highest platform position); read as the platform centre
   :math:`O_3` (tool tip 0.22 m lower) it is reachable, and that reading runs the move;
2. plans the move as the seed does, a joint-space interpolation over a fixed 0.5 s (a quintic
   rest-to-rest profile: the seed does not give its profile), and computes the torques, joint
   angles and tool speed with the exact dynamics (Figs. 6-8 redone);
3. plans the same joint-space path time-optimally under the design's torque and speed limits;
4. runs the seed-style move in MuJoCo driven by those torques alone (MuJoCo in the role ADAMS
   plays in the seed) and reports how closely it follows the plan;
5. sets the seed's claims against these numbers (under the assumed masses of ``wu2017``).

:func:`run_paper` returns a :class:`PaperResult`; plotting is in :func:`plot_paper`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field, fields

import numpy as np
import xarray as xr

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.optim.plotstyle import legend_outside, plot_joint_curves

#: The seed's experiment points (m, rad).
SEED_P1 = (0.0, 0.0, -0.5, 0.0, 0.0)
SEED_P2 = (0.05, 0.2, -0.8, math.pi / 2, math.pi / 4)
#: The seed's simulated move time (s) and claims.
SEED_DURATION = 0.5
SEED_CLAIM_SPEED = 0.6  # m/s, "from 0 to 600 mm/s in 0.5 s"
SEED_CLAIM_TORQUE = 2.0  # N·m, "maximum torque of the joint can reach 2 Nm and more"


@dataclass(frozen=True)
class PaperConfig:
    """Settings of the paper study.

    Attributes
    ----------
    design : str
        Design name or TOML path (default ``wu2017``).
    duration : float
        Time of the seed-style move (s), default 0.5 as in the seed.
    samples : int
        Samples of the seed-style move (>= 11).
    n_gridpoints : int
        Uniform TOPP gridpoints for the time-optimal move.
    mujoco : bool
        Run the MuJoCo check.
    """

    design: str = "wu2017"
    duration: float = SEED_DURATION
    samples: int = 501
    n_gridpoints: int = 400
    mujoco: bool = True

    def __post_init__(self):
        if not (math.isfinite(self.duration) and self.duration > 0):
            raise InvalidInputError(f"duration = {self.duration!r} s: must be finite and > 0")
        if int(self.samples) < 11:
            raise InvalidInputError(f"samples = {self.samples!r}: must be >= 11")
        if int(self.n_gridpoints) < 20:
            raise InvalidInputError(f"n_gridpoints = {self.n_gridpoints!r}: must be >= 20")


def quintic_profile(duration: float, t: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Rest-to-rest quintic :math:`u(t) = 10\tau^3 - 15\tau^4 + 6\tau^5`, :math:`\tau = t/T`.

    Returns ``(u, u', u'')`` in (1, 1/s, 1/s²): zero velocity and acceleration at both ends, the
    usual joint-interpolation profile of motion controllers.
    """
    tau = np.clip(np.asarray(t, dtype=float) / duration, 0.0, 1.0)
    u = tau**3 * (10 - 15 * tau + 6 * tau**2)
    ud = 30 * tau**2 * (1 - tau) ** 2 / duration
    udd = 60 * tau * (1 - tau) * (1 - 2 * tau) / duration**2
    return u, ud, udd


def _floats(values) -> tuple[float, ...]:
    return tuple(float(v) for v in np.atleast_1d(values))


@dataclass(frozen=True)
class P1Finding:
    """Where the seed's experiment points are, for the robot's own dimensions.

    Attributes
    ----------
    p1_tool_tip_reachable : bool
        P1 read as a tool-tip pose is reachable.
    p1_tool_tip_reason : str
        Why not (or ``"reachable"``): arm, condition and excess (:meth:`Reachability.describe`).
    tool_tip_z_range_on_axis_m : (float, float)
        Lowest and highest reachable tool tip z on the base axis with alpha = beta = 0 (m).
    p1_as_platform_reachable : bool
        P1 read as the platform centre O3 (the tool tip ``L3 + L4 + L5`` lower) is reachable.
    p1_as_platform_tool_tip_m : (float, float, float)
        The tool tip of that reading (m).
    p1_as_platform_drive_angles_deg : (float, float, float)
        Its drive angles theta1..theta3 (deg).
    p2_reachable : bool
        P2 is reachable.
    p2_joints_deg : 5 floats
        P2's joints theta1, theta2, theta3, alpha, beta (deg).
    interpretation : str
        The reading of P1 that runs the move, as a sentence.
    """

    p1_tool_tip_reachable: bool
    p1_tool_tip_reason: str
    tool_tip_z_range_on_axis_m: tuple[float, float]
    p1_as_platform_reachable: bool
    p1_as_platform_tool_tip_m: tuple[float, float, float]
    p1_as_platform_drive_angles_deg: tuple[float, float, float]
    p2_reachable: bool
    p2_joints_deg: tuple[float, ...]
    interpretation: str

    def as_dict(self) -> dict:
        """JSON-ready, keyed by the field names (tuples as lists)."""
        return {k: list(v) if isinstance(v, tuple) else v for k, v in asdict(self).items()}


@dataclass(frozen=True)
class PaperFindings:
    """The study's statements and numbers, set against the seed's claims.

    Attributes
    ----------
    p1 : P1Finding
        The reachability of P1 and P2.
    seed_move_duration_s : float
        Time of the seed-style move (s).
    seed_move_peak_tool_speed_m_s : float
        Its peak tool-tip speed (m/s).
    seed_claim_speed_m_s : float
        The seed's speed claim, 0.6 m/s.
    seed_move_peak_joint_torque_N_m : 5 floats
        Peak joint-side torque per joint (N·m).
    seed_move_peak_motor_torque_N_m : 5 floats
        Peak motor-side torque per joint (N·m).
    seed_claim_torque_N_m : float
        The seed's torque claim, 2 N·m.
    seed_move_peak_torque_over_limit : 5 floats
        Peak joint torque over the joint-side limit, per joint (-).
    optimal_duration_s : float
        Time of the time-optimal move along the same joint path (s).
    optimal_binding : str
        The limits that bind along it, comma-separated.
    optimal_peak_tool_speed_m_s : float
        Its peak tool-tip speed (m/s).
    optimal_speedup : float
        Seed-style time over time-optimal time (-).
    mujoco_max_joint_error_rad : float or None
        MuJoCo's largest joint deviation from the plan (rad); None without the MuJoCo check.
    mujoco_max_tool_error_m : float or None
        MuJoCo's largest tool-tip deviation from the plan (m); None without the MuJoCo check.
    """

    p1: P1Finding
    seed_move_duration_s: float
    seed_move_peak_tool_speed_m_s: float
    seed_claim_speed_m_s: float
    seed_move_peak_joint_torque_N_m: tuple[float, ...]
    seed_move_peak_motor_torque_N_m: tuple[float, ...]
    seed_claim_torque_N_m: float
    seed_move_peak_torque_over_limit: tuple[float, ...]
    optimal_duration_s: float
    optimal_binding: str
    optimal_peak_tool_speed_m_s: float
    optimal_speedup: float
    mujoco_max_joint_error_rad: float | None = None
    mujoco_max_tool_error_m: float | None = None

    def as_dict(self) -> dict:
        """JSON-ready and flat: the P1 keys, then the moves' (the MuJoCo keys only when run)."""
        out = self.p1.as_dict()
        for f in fields(self):
            value = getattr(self, f.name)
            if f.name == "p1" or (f.name.startswith("mujoco_") and value is None):
                continue
            out[f.name] = list(value) if isinstance(value, tuple) else value
        return out


@dataclass(frozen=True)
class PaperResult:
    """What :func:`run_paper` found.

    Attributes
    ----------
    findings : PaperFindings
        The plain statements and numbers (``findings.as_dict()`` for JSON).
    seed_move : xarray.Dataset
        The seed-style move: ``q, qd, qdd, tau, motor_torque`` (time x joint), ``tool_speed``,
        ``tool_position`` (time x axis), in SI units.
    optimal_move : xarray.Dataset or None
        The time-optimal move along the same joint path, same variables.
    mujoco : xarray.Dataset or None
        MuJoCo's simulation of the seed-style move driven by its torques: ``q`` and the
        joint and tool-tip errors against the plan.
    """

    findings: PaperFindings
    seed_move: xr.Dataset
    optimal_move: xr.Dataset | None = None
    mujoco: xr.Dataset | None = None
    config: PaperConfig = field(default_factory=PaperConfig)


def p1_finding(robot: Robot) -> P1Finding:
    """The reachability of the seed's P1 read as a tool-tip pose and as the platform centre."""
    geo = robot.design.geometry
    tip = robot.reachability(np.array(SEED_P1))
    z = np.linspace(-1.6, -0.2, 14001)
    axis = np.column_stack([0 * z, 0 * z, z, 0 * z, 0 * z])
    reach = robot.reachability(axis).reachable
    drop = geo.L3 + geo.tool_length
    as_platform = np.array(SEED_P1) - np.array([0.0, 0.0, drop, 0.0, 0.0])
    return P1Finding(
        p1_tool_tip_reachable=bool(tip.reachable[0]),
        p1_tool_tip_reason=tip.describe(0),
        tool_tip_z_range_on_axis_m=(float(z[reach].min()), float(z[reach].max())),
        p1_as_platform_reachable=bool(robot.reachability(as_platform).reachable[0]),
        p1_as_platform_tool_tip_m=_floats(as_platform[:3]),
        p1_as_platform_drive_angles_deg=_floats(np.degrees(robot.ik(as_platform)[:3])),
        p2_reachable=bool(robot.reachability(np.array(SEED_P2)).reachable[0]),
        p2_joints_deg=_floats(np.degrees(robot.ik(np.array(SEED_P2), strict=True))),
        interpretation=("P1 is read as the platform centre O3 = (0, 0, -500 mm), i.e. the tool "
                        f"tip at z = {as_platform[2] * 1e3:.0f} mm with alpha = beta = 0"),
    )


def _move_dataset(robot: Robot, t, q, qd, qdd, tau, description: str) -> xr.Dataset:
    pts = robot.fk(q, strict=True)
    tool_velocity = np.einsum("nij,nj->ni", robot.tool_jacobian(q)[:, :3, :], qd)
    gear = robot.design.drives.gear_ratio
    joint = ["theta1", "theta2", "theta3", "alpha", "beta"]
    return xr.Dataset(
        {
            "q": (("time", "joint"), q, {"units": "rad", "long_name": "joint angle"}),
            "qd": (("time", "joint"), qd, {"units": "rad/s", "long_name": "joint rate"}),
            "qdd": (("time", "joint"), qdd, {"units": "rad/s^2", "long_name": "joint acceleration"}),
            "tau": (("time", "joint"), tau, {"units": "N m", "long_name": "joint-side torque"}),
            "motor_torque": (("time", "joint"), tau / gear,
                             {"units": "N m", "long_name": "motor torque"}),
            "tool_position": (("time", "axis"), pts[:, :3], {"units": "m", "long_name": "tool tip"}),
            "tool_speed": (("time",), np.linalg.norm(tool_velocity, axis=1),
                           {"units": "m/s", "long_name": "tool-tip speed"}),
        },
        coords={"time": ("time", t, {"units": "s"}), "joint": joint, "axis": ["x", "y", "z"]},
        attrs={"description": description, "design": robot.design.name},
    )


def joint_interpolation(q_start, q_end, duration: float):
    """The seed-style plan: ``plan(t) -> (q, qd, qdd)``, a quintic in joint space over ``duration``."""
    q_start, span = np.asarray(q_start, dtype=float), np.asarray(q_end) - np.asarray(q_start)

    def plan(t):
        u, ud, udd = quintic_profile(duration, t)
        return q_start + u[:, None] * span, ud[:, None] * span, udd[:, None] * span

    return plan


def seed_style_move(robot: Robot, dynamics: Dynamics, plan, duration: float,
                    samples: int) -> xr.Dataset:
    """Samples of a seed-style plan with the exact inverse dynamics (the seed's Figs. 6-8)."""
    t = np.linspace(0.0, duration, samples)
    q, qd, qdd = plan(t)
    tau = dynamics.inverse_dynamics(q, qd, qdd)
    return _move_dataset(robot, t, q, qd, qdd, tau,
                         f"joint interpolation (quintic) in {duration:g} s, as the seed's Fig. 9")


def optimal_move(robot: Robot, dynamics: Dynamics, q_start, q_end, n_gridpoints: int) -> xr.Dataset:
    """Time-optimal motion along the same joint-space path (TOPP-RA, verified)."""
    from hybrid5.optim.limits import MotionLimits
    from hybrid5.optim.paths import joint_line
    from hybrid5.optim.topp import topp

    result = topp(joint_line(robot, q_start, q_end), MotionLimits.from_design(robot.design),
                  dynamics=dynamics, n_gridpoints=n_gridpoints)
    smp = result.sample(rate=2000.0)
    ds = _move_dataset(robot, smp.t, smp.q, smp.qd, smp.qdd, smp.tau,
                       "time-optimal along the same joint path (TOPP-RA)")
    ds.attrs.update(duration=result.duration, duration_units="s", status=result.status.value,
                    verification_max_excess=result.verification.max_violation,
                    verification_max_excess_units="1",
                    binding=", ".join(sorted(set(result.binding))))
    return ds


def mujoco_replay(robot: Robot, dynamics: Dynamics, plan, duration: float) -> xr.Dataset:
    """MuJoCo simulation of a plan driven by its own torques (feed-forward, no feedback)."""
    from hybrid5.kinematics.mjcf import MujocoModel, simulate_feedforward

    run = simulate_feedforward(MujocoModel(robot.design), plan, duration, dynamics)
    return xr.Dataset(
        {"q": (("time", "joint"), run.q, {"units": "rad", "long_name": "simulated joint angle"}),
         "joint_error": (("time",), run.joint_error,
                         {"units": "rad", "long_name": "max |q_sim - q_plan|"}),
         "tool_error": (("time",), run.tool_error, {"units": "m", "long_name": "|P_sim - P_plan|"})},
        coords={"time": ("time", run.t, {"units": "s"}),
                "joint": ["theta1", "theta2", "theta3", "alpha", "beta"]},
    )


def run_paper(config: PaperConfig | None = None) -> PaperResult:
    """Run the whole study (see the module docstring) and return its data and findings."""
    config = config or PaperConfig()
    robot = Robot(Design.load(config.design))
    dynamics = Dynamics(robot)  # built once: the three moves share its compiled functions
    p1 = p1_finding(robot)
    start = np.array([*p1.p1_as_platform_tool_tip_m, 0.0, 0.0])
    q_start = robot.ik(start, strict=True)
    q_end = robot.ik(np.array(SEED_P2), strict=True)
    plan = joint_interpolation(q_start, q_end, config.duration)
    seed = seed_style_move(robot, dynamics, plan, config.duration, config.samples)
    peak_tau = np.abs(seed["tau"].values).max(axis=0)
    peak_motor = np.abs(seed["motor_torque"].values).max(axis=0)
    limit = robot.design.drives.peak_torque
    optimal = optimal_move(robot, dynamics, q_start, q_end, config.n_gridpoints)
    replay = mujoco_replay(robot, dynamics, plan, config.duration) if config.mujoco else None
    findings = PaperFindings(
        p1=p1,
        seed_move_duration_s=config.duration,
        seed_move_peak_tool_speed_m_s=float(seed["tool_speed"].max()),
        seed_claim_speed_m_s=SEED_CLAIM_SPEED,
        seed_move_peak_joint_torque_N_m=_floats(peak_tau),
        seed_move_peak_motor_torque_N_m=_floats(peak_motor),
        seed_claim_torque_N_m=SEED_CLAIM_TORQUE,
        seed_move_peak_torque_over_limit=_floats(peak_tau / limit),
        optimal_duration_s=float(optimal.attrs["duration"]),
        optimal_binding=optimal.attrs["binding"],
        optimal_peak_tool_speed_m_s=float(optimal["tool_speed"].max()),
        optimal_speedup=config.duration / float(optimal.attrs["duration"]),
        mujoco_max_joint_error_rad=None if replay is None else float(replay["joint_error"].max()),
        mujoco_max_tool_error_m=None if replay is None else float(replay["tool_error"].max()),
    )
    return PaperResult(findings=findings, seed_move=seed, optimal_move=optimal, mujoco=replay,
                       config=config)


def plot_paper(result: PaperResult):
    """Figures of the study: ``paper_torques``, ``paper_angles``, ``paper_speed``, ``paper_postures``.

    The seed's Figs. 5 (postures, rendered by MuJoCo), 6 (torques), 7 (angles) and 8 (tool
    speed) redone, with the time-optimal move beside the seed-style one. Returns matplotlib
    figures; nothing is shown or saved.
    """
    from matplotlib.figure import Figure

    seed, opt = result.seed_move, result.optimal_move
    # the seed's claim is a joint torque, so the figure is on the joint side, with the
    # joint-side peak torques of the drive arms and of the wrist
    peak = Design.load(result.config.design).drives.peak_torque
    figs = {}
    fig = Figure(figsize=(12, 4.6), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, ds in zip(axes, (seed, opt), strict=True):
        if ds is None:
            continue
        plot_joint_curves(ax, ds["time"].values, ds["tau"].values)
        ax.set(xlabel="time (s)", ylabel="joint torque, gear output side (N·m)")
        ax.set_title(ds.attrs["description"], fontsize=10)
        ax.axhline(result.findings.seed_claim_torque_N_m, color="k", ls=":", lw=1.0,
                   label=f"seed's claim, {result.findings.seed_claim_torque_N_m:g} N·m (joint)")
        for sign in (1, -1):
            ax.axhline(sign * peak[0], color="k", ls="--", lw=0.8,
                       label=f"drive-arm peak ±{peak[0]:.4g} N·m" if sign > 0 else None)
            ax.axhline(sign * peak[3], color="tab:red", ls="--", lw=0.8,
                       label=f"wrist peak ±{peak[3]:.4g} N·m" if sign > 0 else None)
        ax.grid(alpha=0.3)
    legend_outside(axes[1], where="right")
    fig.suptitle("Joint torques of the seed's move (its Fig. 6, joint side) and of the "
                 "time-optimal move")
    figs["paper_torques"] = fig

    fig = Figure(figsize=(12, 4.4), layout="constrained")
    axes = fig.subplots(1, 2, sharey=True)
    for ax, ds in zip(axes, (seed, opt), strict=True):
        if ds is None:
            continue
        plot_joint_curves(ax, ds["time"].values, np.degrees(ds["q"].values))
        ax.set(xlabel="time (s)", ylabel="joint angle (deg)")
        ax.set_title(ds.attrs["description"], fontsize=10)
        ax.grid(alpha=0.3)
    if result.mujoco is not None:
        for j in range(5):
            axes[0].plot(result.mujoco["time"], np.degrees(result.mujoco["q"][:, j]), "k:", lw=1)
        axes[0].plot([], [], "k:", label="MuJoCo, driven by these torques")
    legend_outside(axes[1], where="right", handles=axes[0].get_legend_handles_labels()[0])
    fig.suptitle("Joint angles (the seed's Fig. 7)")
    figs["paper_angles"] = fig

    fig = Figure(figsize=(6, 4), layout="constrained")
    ax = fig.subplots()
    for ds, style in ((seed, "-"), (opt, "--")):
        if ds is not None:
            ax.plot(ds["time"], ds["tool_speed"] * 1e3, style, label=ds.attrs["description"])
    ax.axhline(result.findings.seed_claim_speed_m_s * 1e3, color="k", ls=":",
               label="seed's claim, 600 mm/s")
    ax.set(xlabel="time (s)", ylabel="tool-tip speed (mm/s)", title="tool speed (seed's Fig. 8)")
    legend_outside(ax, where="below", ncol=1)
    ax.grid(alpha=0.3)
    figs["paper_speed"] = fig

    # the seed's Fig. 5: initial and final posture, rendered by MuJoCo from the exported model
    from hybrid5.kinematics.mjcf import MujocoModel, render

    model = MujocoModel(Design.load(result.config.design))
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    q = seed["q"].values
    for ax, row, title in zip(fig.subplots(1, 2), (q[0], q[-1]),
                              ("initial posture (P1 read as platform centre)", "final posture P2"),
                              strict=True):
        ax.imshow(render(model, row))
        ax.set_axis_off()
        ax.set_title(title)
    figs["paper_postures"] = fig
    return figs
