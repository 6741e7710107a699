"""The report's section "Closed-loop execution in MuJoCo" (:mod:`.execution`), registered in
:data:`.report_sections.SECTIONS` after the price of smoothness.

The standard cycle timed torque-only (TOPP-RA, arc blends) and jerk-limited (third-order TOPP at
the design's ``max_jerk``, smooth blends), both executed under the same default controller
(computed torque plus PD at 1 kHz, :func:`.execution.simulate`), and the torque-only motion again
with a payload 0.5 kg heavier than the controller's model. A frame of the run, the planned path
drawn, when MuJoCo can render here. Same rules as the other sections: typed numbers, figures
and data by name, no file written.
"""

from __future__ import annotations

from dataclasses import dataclass

from hybrid5.kinematics import Design

from .report_base import Numbers, ReportConfig, Section, shared_dynamics, table

#: Gridpoints of the torque-only and the jerk-limited solves, quick and full.
QUICK_GRIDPOINTS, FULL_GRIDPOINTS = (300, 100), (1000, 200)
#: The payload the controller does not know (kg).
PAYLOAD_MISMATCH = 0.5
#: Pixels of the still.
STILL_SIZE = (640, 480)


@dataclass(frozen=True)
class ExecutionNumbers(Numbers):
    """Tracking on the standard cycle A -> B under the default controller (SI).

    Attributes
    ----------
    motions : list of str
        The runs, in the order of the lists below.
    duration_s : list of float
        Planned motion times (s).
    max_error_m, rms_error_m, end_error_m, settled_error_m : list of float
        Tool-tip error during the motion (max, RMS), at its end and from ``settle_s`` after it.
    saturation_time_s : list of float
        Time with some drive saturated (s).
    peak_torque_use : list of float
        Largest commanded torque over its limit, any joint (-).
    settle_s : float
    payload_mismatch_kg : float
    still : bool
        Whether the still was rendered (an offscreen OpenGL backend exists).
    """

    motions: list[str]
    duration_s: list[float]
    max_error_m: list[float]
    rms_error_m: list[float]
    end_error_m: list[float]
    settled_error_m: list[float]
    saturation_time_s: list[float]
    peak_torque_use: list[float]
    settle_s: float
    payload_mismatch_kg: float
    still: bool


def section_execution(config: ReportConfig) -> Section:
    from matplotlib.figure import Figure

    from hybrid5.optim.jerk import topp_jerk
    from hybrid5.optim.limits import MotionLimits
    from hybrid5.optim.paths import JointPath, standard_cycle
    from hybrid5.optim.topp import topp

    from .execution import MismatchConfig, SimulationConfig, simulate
    from .execution.plots import plot_tracking
    from .execution.video import gl_unavailable, render_frames

    title = "Closed-loop execution in MuJoCo"
    design = Design.load(config.design)
    dynamics = shared_dynamics(design)
    robot = dynamics.robot
    n_torque, n_jerk = QUICK_GRIDPOINTS if config.quick else FULL_GRIDPOINTS
    plans = {"torque only": topp(JointPath(robot, standard_cycle()),
                                 MotionLimits.from_design(design), dynamics=dynamics,
                                 n_gridpoints=n_torque)}
    if design.drives.max_jerk is not None:
        smooth = JointPath(robot, standard_cycle(blend="smooth"))
        plans["jerk-limited"] = topp_jerk(smooth, MotionLimits.from_design(design, jerk=True),
                                          dynamics=dynamics, n_gridpoints=n_jerk, warn=False)
    samples = {k: p.sample(1000.0) for k, p in plans.items()}
    runs = {k: simulate(design, s, dynamics=dynamics) for k, s in samples.items()}
    heavy = f"torque only, +{PAYLOAD_MISMATCH:g} kg payload"
    runs[heavy] = simulate(design, samples["torque only"],
                           SimulationConfig(mismatch=MismatchConfig(payload_mass=PAYLOAD_MISMATCH)),
                           dynamics=dynamics)
    durations = [plans[k].duration for k in plans] + [plans["torque only"].duration]
    tr = {k: r.tracking for k, r in runs.items()}
    numbers = ExecutionNumbers(
        motions=list(runs), duration_s=durations,
        max_error_m=[t.max_error_m for t in tr.values()],
        rms_error_m=[t.rms_error_m for t in tr.values()],
        end_error_m=[t.end_error_m for t in tr.values()],
        settled_error_m=[t.settled_error_m for t in tr.values()],
        saturation_time_s=[t.saturation_time_s for t in tr.values()],
        peak_torque_use=[max(t.peak_torque_use) for t in tr.values()],
        settle_s=tr["torque only"].settle_s, payload_mismatch_kg=PAYLOAD_MISMATCH,
        still=gl_unavailable() is None)
    n = numbers
    rows = [[name, f"{1e3 * d:.1f}", f"{1e3 * t.max_error_m:.4f}", f"{1e3 * t.rms_error_m:.4f}",
             f"{1e3 * t.end_error_m:.4f}", f"{1e3 * t.settled_error_m:.5f}",
             f"{1e3 * t.saturation_time_s:.0f}", f"{100 * max(t.peak_torque_use):.0f}"]
            for (name, t), d in zip(tr.items(), durations, strict=True)]
    header = ["motion", "duration (ms)", "max error (mm)", "RMS (mm)", "at the end (mm)",
              f"{1e3 * n.settle_s:g} ms after (mm)", "saturated (ms)", "peak torque use (%)"]
    base = tr["torque only"]
    meets = base.max_error_m <= 0.5e-3 and base.settled_error_m <= 0.05e-3
    figures = {"execution_tracking": plot_tracking(
        {k: runs[k] for k in plans},
        title=f"Standard cycle A -> B, design {design.name}: the same controller on the "
              f"torque-only and the jerk-limited motion")}
    if n.still:
        mid = 0.5 * plans["torque only"].duration
        (frame,) = render_frames(runs["torque only"], [mid], width=STILL_SIZE[0],
                                 height=STILL_SIZE[1])
        fig = Figure(figsize=(6.4, 4.8), layout="constrained")
        ax = fig.subplots()
        ax.imshow(frame)
        ax.set_axis_off()
        ax.set_title(f"MuJoCo, torque-only run at t = {1e3 * mid:.0f} ms; red: planned "
                     f"tool path", fontsize=9)
        figures["execution_still"] = fig
        still = ("The still below is a frame of the torque-only run, rendered off screen by "
                 "MuJoCo (`hybrid5 simulate --video sim.mp4` writes the whole run).")
    else:
        still = f"No still: {gl_unavailable()}."
    text = f"""\
Each standard-cycle motion (A -> B at (0, 0, -0.85) m, sampled at 1 kHz) is executed in MuJoCo
on the design's MJCF model (the closed chain, the same robot as our dynamics) under the default
controller of `hybrid5 simulate`: computed torque (our inverse dynamics, the period's mean, as
feedforward) plus PD on each joint at 1 kHz, gains for a 20 Hz critically damped joint, torques
saturated at the drives' peak torques, physics at 0.1 ms. Errors are between MuJoCo's tool tip
and the planned one; "after" is from {1e3 * n.settle_s:g} ms after the motion's end on.

{table(header, rows)}

Torque-only, the plan rides the drives' peak torques, so feedback has no headroom there (the
commands are clipped for {1e3 * base.saturation_time_s:.0f} ms): the error stays at
{1e3 * base.max_error_m:.3f} mm and {1e3 * base.settled_error_m:.4f} mm
{1e3 * n.settle_s:g} ms after the end, {'within' if meets else '**outside**'} the targets of
0.5 mm and 0.05 mm. An unmodelled payload of +{PAYLOAD_MISMATCH:g} kg shows what the
feedforward buys: with no torque left to correct it, the error grows to
{1e3 * tr[heavy].max_error_m:.2f} mm, and {1e3 * tr[heavy].settled_error_m:.3f} mm remain
after {1e3 * n.settle_s:g} ms (the PD has no integral action against the extra weight).
{still}
"""
    if "jerk-limited" in tr:
        jerk = tr["jerk-limited"]
        text += (f"\nJerk-limited, the torques ramp and the same controller tracks to "
                 f"{1e3 * jerk.max_error_m:.4f} mm ({jerk.max_error_m / base.max_error_m:.2f} "
                 f"times the torque-only error) for a motion "
                 f"{100 * (durations[1] / durations[0] - 1):.0f} % longer.\n")
    data = {f"execution_{k.split(',')[0].replace(' ', '_').replace('-', '_')}": r.dataset
            for k, r in runs.items() if k in plans}
    return Section("execution", title, text, figures, data, numbers)
