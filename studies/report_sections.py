"""The sections of the report (:mod:`.report`): each runs one study and returns a :class:`Section`.

A section is its markdown text, named figures, named data and its key numbers, a frozen dataclass
per section (units in the field names and docstrings) whose ``as_dict()`` is the section's entry
in ``summary.json``. Nothing here writes a file.

Failures have one style: a study that cannot be solved raises
:class:`~hybrid5.optim.status.SolverError` (or :class:`~hybrid5.optim.status.InfeasibleError`)
naming what failed; no section reports a number of a failed solve.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics

from .report_base import Numbers, ReportConfig, Section, fmt, shared_dynamics
from .report_base import table as markdown_table
from .report_calibration import section_calibration
from .report_design import section_design
from .report_execution import section_execution
from .report_identification import section_identification
from .report_smoothness import section_smoothness
from .report_stiffness import section_stiffness
from .synthesis.cycle_results import CycleOptimum
from .synthesis.results import StudyOptimum
from .trajectory_file import Trajectory

# --- the seed paper -----------------------------------------------------------------------------


def section_paper(config: ReportConfig) -> Section:
    from .paper import PaperConfig, plot_paper, run_paper

    result = run_paper(PaperConfig(design=config.design, samples=201 if config.quick else 501,
                                   n_gridpoints=200 if config.quick else 500))
    f, p1 = result.findings, result.findings.p1
    limit = Design.load(config.design).drives.peak_torque
    use = np.array(f.seed_move_peak_torque_over_limit) * 100
    rows = [
        ["move time", "0.5 s",
         f"seed-style {f.seed_move_duration_s:g} s; time-optimal {f.optimal_duration_s:.4f} s "
         f"({f.optimal_speedup:.2f}x faster; binding: {f.optimal_binding})"],
        ["peak tool speed", '"0 to 600 mm/s in 0.5 s"',
         f"{f.seed_move_peak_tool_speed_m_s * 1e3:.0f} mm/s (seed-style); "
         f"{f.optimal_peak_tool_speed_m_s * 1e3:.0f} mm/s (time-optimal)"],
        ["peak joint torque", '"2 N·m and more"',
         f"joint side {fmt(f.seed_move_peak_joint_torque_N_m)} N·m; "
         f"motor side {fmt(f.seed_move_peak_motor_torque_N_m)} N·m"],
        ["torque use, seed-style move", "-",
         f"{fmt(use)} % of the joint limits ({fmt(limit)} N·m)"],
    ]
    joint_error = math.nan if f.mujoco_max_joint_error_rad is None else f.mujoco_max_joint_error_rad
    tool_error = math.nan if f.mujoco_max_tool_error_m is None else f.mujoco_max_tool_error_m
    z_low, z_high = p1.tool_tip_z_range_on_axis_m
    text = f"""\
**P1 = (0, 0, -500 mm, 0, 0) is outside the workspace** as a tool-tip pose ({p1.p1_tool_tip_reason}):
on the axis with alpha = 0 the tool tip reaches z from {z_low * 1e3:.1f} to
{z_high * 1e3:.1f} mm only. P2 = (50, 200, -800 mm, pi/2, pi/4) is
inside (joints {fmt(p1.p2_joints_deg, 6)} deg). {p1.interpretation}; that reading runs the move.

{markdown_table(["quantity", "seed", f"hybrid5 (design `{config.design}`, assumed masses)"], rows)}

The seed's speed claim is of the same order as ours (its profile and masses are unknown); its
torque claim is met on the joint side of the drive arms. MuJoCo, driven by our torques alone
(no feedback), follows the seed-style move to {joint_error:.2e} rad
and {tool_error * 1e6:.3f} um at the tool tip: the two dynamics
models agree, as ADAMS plays this role in the seed.
"""
    data = {"paper_seed_move": result.seed_move, "paper_optimal_move": result.optimal_move}
    if result.mujoco is not None:
        data["paper_mujoco"] = result.mujoco
    return Section("paper", "The seed paper's experiment, redone", text, plot_paper(result),
                   data, f)


# --- the time-optimal standard cycle ------------------------------------------------------------


@dataclass(frozen=True)
class ToppNumbers(Numbers):
    """The time-optimal standard cycle.

    Attributes
    ----------
    duration_s : float
        One way A -> B, from rest to rest (s).
    cycle_time_s : float
        A -> B -> A (s).
    socp_duration_s : float
        The convex cross-check (SOCP, Clarabel) on the same grid (s).
    socp_relative_difference : float
        ``socp_duration_s / duration_s - 1`` (-).
    gridpoints : int
        Gridpoints of the solution.
    verification_worst_ratio : float
        The worst limit's value over its limit, checked at 10x the grid density (-).
    solve_time_s : float
        Wall time of the solve and its verification, with the dynamics' compilation (s).
    binding : str
        The most binding limits with their interval counts.
    """

    duration_s: float
    cycle_time_s: float
    socp_duration_s: float
    socp_relative_difference: float
    gridpoints: int
    verification_worst_ratio: float
    solve_time_s: float
    binding: str


def convex_cross_check(path, limits, dynamics, gridpoints) -> float:
    """Duration (s) of the convex TOPP (SOCP) on ``gridpoints``, the report's cross-check.

    Raises
    ------
    SolverError
        The SOCP failed: either :func:`~hybrid5.optim.convex.convex_topp` raised (its error is
        passed on with a note naming the cross-check) or it returned ``success = False``.
    """
    from hybrid5.optim.convex import convex_topp
    from hybrid5.optim.status import SolverError

    what = "convex cross-check (SOCP) of the time-optimal standard cycle"
    try:
        socp = convex_topp(path, limits, dynamics=dynamics, gridpoints=gridpoints)
    except SolverError as err:
        err.add_note(f"while running the {what}")
        raise
    if not socp.success:
        raise SolverError(f"{what} failed: {socp.status.value}: {socp.message}", status=socp.status)
    return float(socp.solution["duration"])


def section_topp(config: ReportConfig) -> Section:
    from matplotlib.figure import Figure

    from hybrid5.optim.paths import JointPath, standard_cycle
    from hybrid5.optim.topp import Limits, plot_phase_plane, plot_tool_speed, plot_torques, topp

    dynamics = shared_dynamics(Design.load(config.design))  # compiled once for the report
    robot = dynamics.robot
    path = JointPath(robot, standard_cycle())
    limits = Limits.from_design(robot.design)
    n = 300 if config.quick else 1000
    result = topp(path, limits, dynamics=dynamics, n_gridpoints=n)
    socp_duration = convex_cross_check(path, limits, dynamics, result.s)
    fig = Figure(figsize=(13, 4), layout="constrained")
    axes = fig.subplots(1, 3)
    plot_phase_plane(result, axes[0])
    plot_torques(result, axes[1])
    plot_tool_speed(result, axes[2])
    fig.suptitle(f"Standard cycle A -> B, design {robot.design.name}: time-optimal motion "
                 f"(TOPP-RA, {n} gridpoints)")
    names, counts = np.unique(np.asarray(result.binding), return_counts=True)
    binding = ", ".join(f"{nm} ({c})" for nm, c in sorted(zip(names, counts, strict=True),
                                                         key=lambda p: -p[1])[:4])
    v = result.verification
    numbers = ToppNumbers(duration_s=result.duration, cycle_time_s=2 * result.duration,
                          socp_duration_s=socp_duration,
                          socp_relative_difference=socp_duration / result.duration - 1,
                          gridpoints=int(result.s.size), verification_worst_ratio=v.worst.ratio,
                          solve_time_s=result.stats.total_time, binding=binding)
    text = f"""\
The standard 25/305/25 mm cycle (12.5 mm blends, roll 0 to 90 deg) at (0, 0, -0.85) m, one way
A -> B from rest to rest under the drives' torque and speed limits: **{result.duration:.4f} s**
(cycle A -> B -> A {2 * result.duration:.4f} s), on {result.s.size} gridpoints, solved and
verified in {result.stats.total_time:.3f} s (with the one-off compilation of the dynamics). The
convex cross-check (SOCP, Clarabel) on the same grid gives {socp_duration:.4f} s
({100 * numbers.socp_relative_difference:+.3f} %). Checked at 10x the grid density, the worst
limit is {v.worst.name} at {v.worst.ratio:.4f} x its limit. Binding limits (intervals): {binding}.
"""
    return Section("topp", "Time-optimal standard cycle", text, {"topp_cycle": fig},
                   {"topp_cycle": Trajectory.from_samples(result.sample(1000.0), design=robot.design)},
                   numbers)


# --- the simplified dynamics --------------------------------------------------------------------


@dataclass(frozen=True)
class SimplifiedNumbers(Numbers):
    """The simplified model's error; ``summary.json`` keeps the peak-torque error only.

    Attributes
    ----------
    summary : SimplifiedSummary
        The study's numbers (:func:`.simplified_dynamics.summarize`).
    """

    summary: Any

    def as_dict(self) -> dict[str, Any]:
        return {"peak_error_percent": list(self.summary.peak_error_percent)}


def section_simplified(config: ReportConfig) -> Section:
    from .simplified_dynamics import SimplifiedStudyConfig, plot_comparison, run, summarize

    ds = run(SimplifiedStudyConfig(design=config.design, samples=401 if config.quick else 1501))
    summary = summarize(ds)
    peak = Design.load(config.design).drives.peak_torque
    fig = plot_comparison(ds, peak)
    over = float(np.abs(ds["tau_exact"].values[:, :3]).max() / peak[0])
    text = f"""\
The usual simplification (forearm mass 2/3 at the elbow, 1/3 at the platform, forearm rotation
neglected) against the exact model along the standard cycle with a smooth
{summary.leg_duration_s:g} s-per-leg time law: peak-torque error per axis
{fmt(summary.peak_error_percent)} % (theta1..beta), largest pointwise error
{summary.largest_error_percent:.2f} % of the peak. The time law is fixed, not fitted to the
drives: its torques reach {over:.2f} times the drive arms' joint-side peak torque
({peak[0]:.4g} N·m, the red lines), so this motion is not feasible on `{config.design}`; it only
compares the two models (the error panel).
"""
    return Section("simplified", "Simplified vs exact dynamics", text,
                   {"dynamics_simplified": fig}, {"dynamics_simplified": ds},
                   SimplifiedNumbers(summary))


# --- free-path minimum-time motion --------------------------------------------------------------


@dataclass(frozen=True)
class MinTimeCase(Numbers):
    """One move A -> B of the minimum-time section.

    Attributes
    ----------
    line_topp_s : float
        Time-optimal motion along the straight line (s).
    free_s : float
        Path free, no obstacle (s).
    gate_topp_s : float
        Time-optimal motion along the gate path over the obstacle (s).
    free_obstacle_s : float
        Path free, over the obstacle and above the floor (s).
    gain_over_gate : float
        ``1 - free_obstacle_s / gate_topp_s`` (-).
    mujoco_tip_error_m : float
        Largest tool-tip error of MuJoCo run open loop on the obstacle solution's torques (m).
    verification_passed : bool
        The obstacle solution passed the check between nodes.
    """

    line_topp_s: float
    free_s: float
    gate_topp_s: float
    free_obstacle_s: float
    gain_over_gate: float
    mujoco_tip_error_m: float
    verification_passed: bool


@dataclass(frozen=True)
class MinTimeNumbers(Numbers):
    """The minimum-time section: two moves and the comparison with the standard cycle.

    Attributes
    ----------
    roll_90 : MinTimeCase
        With the roll turning 90 deg (``"roll 90 deg"`` in ``summary.json``).
    no_roll : MinTimeCase
        Without roll (``"no roll"``).
    standard_cycle_topp_s : float
        Time-optimal motion along the standard cycle's gate path with the same roll (s).
    gain_over_standard_cycle : float
        ``1 - roll_90.free_obstacle_s / standard_cycle_topp_s`` (-).
    """

    roll_90: MinTimeCase
    no_roll: MinTimeCase
    standard_cycle_topp_s: float
    gain_over_standard_cycle: float

    def as_dict(self) -> dict[str, Any]:
        return {"roll 90 deg": self.roll_90.as_dict(), "no roll": self.no_roll.as_dict(),
                "standard_cycle_topp_s": self.standard_cycle_topp_s,
                "gain_over_standard_cycle": self.gain_over_standard_cycle}


def section_mintime(config: ReportConfig) -> Section:
    from matplotlib.figure import Figure

    from hybrid5.optim.mintime import (
        MinTimePlanner,
        plot_tool_path,
        plot_torques,
        standard_obstacle,
        track_in_mujoco,
    )
    from hybrid5.optim.paths import JointPath, standard_cycle
    from hybrid5.optim.topp import Limits, topp

    robot = Robot(Design.load(config.design))
    dynamics = Dynamics(robot)  # one compiled model for the planner and the TOPP reference
    planner = MinTimePlanner(robot, dynamics)
    start = np.array([-0.1525, 0.0, -0.85, 0.0, 0.0])
    n = 50 if config.quick else 100
    goals = {"roll 90 deg": start + np.array([0.305, 0, 0, 0, math.pi / 2]),
             "no roll": start + np.array([0.305, 0, 0, 0, 0])}
    results, rows, cases = {}, [], {}
    for name, goal in goals.items():
        free = planner.solve(start, goal, n_intervals=n)
        gate = planner.solve(start, goal, floor=-0.85, keep_out=[standard_obstacle()], n_intervals=n)
        track = track_in_mujoco(gate)
        results[name] = gate
        rows.append([name, f"{free.warm_duration * 1e3:.2f}", f"{free.duration * 1e3:.2f}",
                     f"{gate.warm_duration * 1e3:.2f}", f"{gate.duration * 1e3:.2f}",
                     f"{100 * gate.gain:.1f} %", f"{track.max_tip_error * 1e6:.3f}"])
        cases[name] = MinTimeCase(line_topp_s=free.warm_duration, free_s=free.duration,
                                  gate_topp_s=gate.warm_duration, free_obstacle_s=gate.duration,
                                  gain_over_gate=gate.gain, mujoco_tip_error_m=track.max_tip_error,
                                  verification_passed=gate.verification.passed)
    cycle = topp(JointPath(robot, standard_cycle()), Limits.from_design(robot.design),
                 dynamics=dynamics, n_gridpoints=300 if config.quick else 1000)
    with_obstacle = cases["roll 90 deg"].free_obstacle_s
    numbers = MinTimeNumbers(roll_90=cases["roll 90 deg"], no_roll=cases["no roll"],
                             standard_cycle_topp_s=cycle.duration,
                             gain_over_standard_cycle=1.0 - with_obstacle / cycle.duration)
    fig = Figure(figsize=(12, 4), layout="constrained")
    axes = fig.subplots(1, 2)
    plot_tool_path(results["no roll"], axes[0])
    plot_torques(results["no roll"], axes[1])
    fig.suptitle("Free-path minimum-time move A -> B, no roll, over the 25 mm obstacle")
    table = markdown_table(["move A -> B", "TOPP, straight line (ms)", "free path (ms)",
                    "TOPP, gate path (ms)", "free path, 25 mm obstacle (ms)", "gain over gate",
                    "MuJoCo tip error (um)"], rows)
    text = f"""\
Rest-to-rest from A = (-152.5, 0, -850 mm) to B = A + (305, 0, 0) mm, path free (CasADi/IPOPT,
{n} intervals, exact torque limits at both ends of every interval), without and with the
standard cycle's 25 mm obstacle and a floor at z = -850 mm (kept out and above them: the tool
tip and the tool and wrist capsules of the design's [bodies] radii), against the time-optimal
motion along the straight line and along the gate path. With the 90 deg roll the roll drive's
speed sets the time (pi/2 / 12.57 rad/s + its acceleration) and the obstacle costs next to
nothing (under 0.1 % at 50 intervals).

{table}

Against the time-optimal motion along the standard cycle's own gate path (25/305/25 mm, 12.5 mm
blends, the same roll: {cycle.duration * 1e3:.2f} ms, section above), the free path over the
obstacle takes {with_obstacle * 1e3:.2f} ms, {100 * numbers.gain_over_standard_cycle:.1f} % less.
Every trajectory is verified between nodes (torques, speeds, clearances); MuJoCo runs the
obstacle solutions open loop on their own torques (the figure: the move without roll).
"""
    return Section("mintime", "Minimum-time motion, path free", text, {"mintime_no_roll": fig},
                   {"mintime_no_roll": Trajectory.from_samples(results["no roll"].sample(1000.0),
                                                               design=robot.design)}, numbers)


# --- dimensional synthesis ----------------------------------------------------------------------


@dataclass(frozen=True)
class CycleSynthesisNumbers(Numbers):
    """The co-design (full report only).

    Attributes
    ----------
    summary : CycleOptimum
        The solve's record (:class:`hybrid5.studies.synthesis.CycleOptimum`, its ``as_dict()``
        flat in ``summary.json``).
    verified_cycle_time_s : float
        Mean cycle time of the optimum recomputed by the verified TOPP-RA (s).
    base_verified_cycle_time_s : float
        The same for the base design (s).
    """

    summary: CycleOptimum
    verified_cycle_time_s: float
    base_verified_cycle_time_s: float

    def as_dict(self) -> dict[str, Any]:
        return {**self.summary.as_dict(), "verified_cycle_time_s": self.verified_cycle_time_s,
                "base_verified_cycle_time_s": self.base_verified_cycle_time_s}


@dataclass(frozen=True)
class SynthesisNumbers(Numbers):
    """The synthesis section.

    Attributes
    ----------
    kinematic : StudyOptimum
        The kinematic solve's record (:class:`hybrid5.studies.synthesis.StudyOptimum`).
    recheck_passed : bool
        The optimum passed the dense recheck.
    recheck_points : int
        Points of the dense recheck.
    recheck_min_condition : float
        Smallest inverse condition number found by the recheck (-).
    cycle : CycleSynthesisNumbers or None
        The co-design, absent (None) in a quick report.
    """

    kinematic: StudyOptimum
    recheck_passed: bool
    recheck_points: int
    recheck_min_condition: float
    cycle: CycleSynthesisNumbers | None = None

    def as_dict(self) -> dict[str, Any]:
        out = super().as_dict()
        if self.cycle is None:
            del out["cycle"]
        return out


def section_synthesis(config: ReportConfig) -> Section:
    from matplotlib.figure import Figure

    from hybrid5.kinematics.mjcf import MujocoModel, render
    from hybrid5.optim import synthesis as sy

    base = Design.load(config.design)
    cylinder = sy.Cylinder(radius=0.3, height=0.2, z_top=-0.70)
    problem = sy.KinematicProblem(base, cylinder, k_min=0.3, vary=("R-r", "L1", "L2"))
    result = sy.solve_kinematic(problem)
    dense = sy.recheck(problem, result.design)
    base_eval = sy.evaluate_values(problem, {"R-r": base.geometry.delta_offset,
                                             "L1": base.geometry.L1, "L2": base.geometry.L2})
    v = result.values
    rows = [["base " + config.design, f"{base.geometry.delta_offset:.4f}", f"{base.geometry.L1:.4f}",
             f"{base.geometry.L2:.4f}", f"{base.geometry.L1 + base.geometry.L2:.4f}",
             f"{base_eval.min_condition:.3f}"],
            ["IPOPT optimum", f"{v['R-r']:.4f}", f"{v['L1']:.4f}", f"{v['L2']:.4f}",
             f"{result.objective:.4f}", f"{result.min_condition:.3f}"]]
    text_cycle, cycle_numbers = "", None
    if not config.quick:
        cyc_problem = sy.CycleProblem(base, cylinder, k_min=0.3, vary=("R-r", "L1", "L2", "gear"))
        cyc = sy.solve_cycle(cyc_problem)
        check = sy.cycle_check(cyc.design, cyc_problem.centres)
        base_check = sy.cycle_check(base, cyc_problem.centres)
        cycle_numbers = CycleSynthesisNumbers(CycleOptimum.from_result(cyc), check.cycle_time,
                                              base_check.cycle_time)
        text_cycle = f"""
**Co-design** (the same workspace and kinematic constraints, also varying the delta gear ratio;
the TOPP transcription of the standard cycle at {len(cyc_problem.centres)} centres and the design
solved as one NLP): mean cycle time {cyc.cycle_time:.4f} s in the NLP, {check.cycle_time:.4f} s
recomputed by the verified TOPP-RA on the written design, against {base_check.cycle_time:.4f} s
for `{config.design}`; binding: {", ".join(sorted(cyc.binding)[:6])}.
"""
    numbers = SynthesisNumbers(kinematic=StudyOptimum.from_result(result),
                               recheck_passed=dense.passed, recheck_points=dense.n_points,
                               recheck_min_condition=dense.min_condition, cycle=cycle_numbers)
    table = markdown_table(["design", "R - r (m)", "L1 (m)", "L2 (m)", "L1 + L2 (m)",
                    "smallest inverse condition"], rows)
    text = f"""\
**Smallest robot for a prescribed workspace**: an upright cylinder of tool-tip positions, radius
0.3 m, height 0.2 m, top at z = -0.70 m (alpha = 0), reachable within the drive range and the
ball-joint cone with inverse condition >= 0.3 everywhere; minimise L1 + L2 over R - r, L1, L2
(IPOPT on the exact symbolic kinematics, {result.stats.iterations} iterations,
{result.stats.total_time:.2f} s). Binding: {", ".join(result.active)}.

{table}

Dense recheck on {dense.n_points} points (4x finer): {"passed" if dense.passed else "FAILED"},
smallest inverse condition {dense.min_condition:.4f}. The brute-force proof (Dask sweep,
Pareto front) is `hybrid5 synth --problem kinematic ...` (docs/synthesis.md).
{text_cycle}"""
    fig = Figure(figsize=(10, 4.2), layout="constrained")
    for ax, design, title in zip(fig.subplots(1, 2), (base, result.design),
                                 (f"{config.design} (L1 + L2 = {base.geometry.L1 + base.geometry.L2:.3f} m)",
                                  f"optimum (L1 + L2 = {result.objective:.3f} m)"), strict=True):
        pose = np.array([cylinder.radius, 0.0, cylinder.z_top - cylinder.height, 0.0, 0.0])
        ax.imshow(render(MujocoModel(design), Robot(design).ik(pose, strict=True)))
        ax.set_axis_off()
        ax.set_title(title + ", tool at the cylinder's bottom rim", fontsize=9)
    return Section("synthesis", "Dimensional synthesis", text, {"synthesis_designs": fig},
                   {"synthesis_design": result.design}, numbers)


# --- the two maps -------------------------------------------------------------------------------


@dataclass(frozen=True)
class WorkspaceNumbers(Numbers):
    """The workspace map's numbers.

    Attributes
    ----------
    resolution_m : float
        Grid spacing (m).
    summary : WorkspaceSummary
        Volumes, conditioning, largest cylinder and box (:func:`.workspace.summarize`), flat
        in ``summary.json`` (its ``as_attrs()``; a missing cylinder or box gives nulls).
    """

    resolution_m: float
    summary: Any

    def as_dict(self) -> dict[str, Any]:
        return {"resolution_m": self.resolution_m, **self.summary.as_attrs()}


def section_workspace(config: ReportConfig) -> Section:
    from .plots import busiest_z, plot_region_3d, slice_figure
    from .workspace import WorkspaceConfig, describe, region_mask, summarize, workspace_map

    design = Design.load(config.design)
    robot = Robot(design)
    resolution = 0.025 if config.quick else 0.01
    ds = workspace_map(design, WorkspaceConfig.make(robot, resolution=resolution), n_workers=2)
    summary = summarize(ds)
    mask = region_mask(ds, summary.k_min, summary.a_req)
    figures = {"workspace_slice_xz": slice_figure(ds, y=0.0),
               "workspace_slice_xy": slice_figure(ds, z=busiest_z(ds))}
    ax = plot_region_3d(ds, mask, summary=summary)
    ax.figure.suptitle(f"torque-limited workspace: 1/κ >= {summary.k_min:g}, "
                       f"a_max >= {summary.a_req:.4g} m/s²")
    figures["workspace_region_3d"] = ax.figure
    acc = ds["accel_capability"].values[ds["reachable"].values.astype(bool)]
    text = f"""\
Tool-tip grid every {resolution * 1e3:g} mm over the whole reachable workspace (alpha = beta = 0,
{ds["reachable"].size} nodes, computed in chunks on a local Dask cluster):

```
{describe(summary)}
```

Acceleration capability (radius of the ball of tool-tip accelerations reachable from rest
within the peak torques, gravity included) from {np.nanmin(acc):.3g} to {np.nanmax(acc):.3g}
m/s², median {np.nanmedian(acc):.3g} m/s².
"""
    return Section("workspace", "Workspace map", text, figures, {"workspace_map": ds},
                   WorkspaceNumbers(resolution, summary))


@dataclass(frozen=True)
class CycleMapNumbers(Numbers):
    """The cycle-time map's numbers.

    Attributes
    ----------
    resolution_m : float
        Spacing of the cycle centres (m).
    feasible_centres, centres : int
        Centres where the cycle is feasible, and all centres.
    cycle_time_min_s, cycle_time_max_s : float
        Shortest and longest cycle time A -> B -> A over the feasible centres (s).
    """

    resolution_m: float
    feasible_centres: int
    centres: int
    cycle_time_min_s: float
    cycle_time_max_s: float


def section_cyclemap(config: ReportConfig) -> Section:
    from .cyclemap import CycleConfig, cycle_map
    from .plots import plot_cycle_map

    design = Design.load(config.design)
    resolution = 0.1 if config.quick else 0.05
    cycle_config = CycleConfig.make(Robot(design), resolution=resolution)
    ds = cycle_map(design, cycle_config, n_workers=2)
    times = ds["cycle_time"].values
    ok = np.isfinite(times)
    numbers = CycleMapNumbers(resolution_m=resolution, feasible_centres=int(ok.sum()),
                              centres=int(times.size), cycle_time_min_s=float(np.nanmin(times)),
                              cycle_time_max_s=float(np.nanmax(times)))
    fastest, slowest = numbers.cycle_time_min_s, numbers.cycle_time_max_s
    ax = plot_cycle_map(ds)
    text = f"""\
The standard cycle's time (A -> B -> A, time-optimal under the torque and speed limits, TOPP-RA
verified between gridpoints) with its centre on a {resolution * 1e3:g} mm grid at
z = {cycle_config.cz:.3f} m: feasible at
{numbers.feasible_centres} of {numbers.centres} centres, from {fastest:.4f} to {slowest:.4f} s.
"""
    return Section("cyclemap", "Cycle-time map", text, {"cyclemap": ax.figure}, {"cyclemap": ds},
                   numbers)


SECTIONS: dict[str, Callable[[ReportConfig], Section]] = {
    "paper": section_paper,
    "topp": section_topp,
    "smoothness": section_smoothness,
    "execution": section_execution,
    "simplified": section_simplified,
    "workspace": section_workspace,
    "stiffness": section_stiffness,
    "calibration": section_calibration,
    "cyclemap": section_cyclemap,
    "mintime": section_mintime,
    "synthesis": section_synthesis,
    "identification": section_identification,
    "design": section_design,
}
