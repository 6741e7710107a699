"""``hybrid5 mintime``: minimum-time motion between two tool poses, path free.

The solve is :meth:`hybrid5.optim.mintime.MinTimePlanner.solve` under the design's joint torque
and speed limits (plus optional tool limits), with an optional floor and keep-out boxes for the
tool tip; this module only parses, converts units and writes files.
"""

from __future__ import annotations

import time
import warnings
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from hybrid5.kinematics import InvalidInputError, UnreachablePoseError
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.optim.limits import MotionLimits
from hybrid5.optim.mintime import (
    DEFAULT_INTERVALS,
    TOOL_RADIUS,
    WRIST_MODES,
    WRIST_RADIUS,
    Bodies,
    Box,
    MinTimePlanner,
    plot_tool_path,
    plot_torques,
    standard_obstacle,
    track_in_mujoco,
)
from hybrid5.optim.status import InaccurateSolutionWarning, InfeasibleError, SolverError

from ..trajectory_file import Trajectory, write_trajectory
from . import app
from .common import (
    EXIT_OK,
    CliError,
    DegOption,
    DesignOption,
    MmOption,
    Units,
    atomic_outputs,
    check_output_file,
    check_outputs,
    exit_on_error,
    help_text,
    json_text,
    load_robot,
    number,
    parse_number,
    working,
)
from .topp import (
    EXIT_INFEASIBLE,
    EXIT_SOLVER,
    MotorOption,
    check_options,
    check_rate,
    check_samples,
    command_times,
)

MINTIME_EXIT_HELP = (
    "Exit codes: 0 success; 2 bad input (unreachable or non-finite poses, a pose inside a box or "
    "below the floor (its tip, or unless --tip-only a tool or wrist capsule), --tip-only with a "
    "radius, a held wrist angle that differs between "
    "--from and --to; nothing is written); 4 no motion satisfies the constraints (a pose that "
    "cannot be held, no path inside the workspace); 5 solver failure (not converged)."
)
#: Most mesh intervals: IPOPT's time grows about with their square (1-2 s at 100 on this
#: 2-core machine, docs/mintime.md), so 2000 is already several minutes.
MAX_INTERVALS = 2000
#: The planner's names of the two poses and the options that give them.
POSE_OPTIONS = {"start": "--from", "goal": "--to"}

Pose = tuple[float, float, float, float, float]
BOX_LABELS = ("x_min", "y_min", "z_min", "x_max", "y_max", "z_max")
POSE_KINDS = ["length"] * 3 + ["angle"] * 2


def _mintime(
    start: Annotated[Pose, typer.Option(
        "--from", metavar="X Y Z A B", parser=number(), help="Start pose: tip x y z (m, or mm "
        "with --mm), swing alpha and roll beta (rad, or deg with --deg).")],
    goal: Annotated[Pose, typer.Option("--to", metavar="X Y Z A B", parser=number(),
                                       help="Goal pose, as --from.")],
    out: Annotated[Path, typer.Option("--out", help="Trajectory CSV to write (SI units).")],
    floor: Annotated[float | None, typer.Option(
        "--floor", metavar="ZMIN", parser=number(), help="Lowest tool-tip z (m, or mm with --mm).")] = None,
    keep_out: Annotated[list[str] | None, typer.Option(
        "--keep-out", metavar="XMIN,YMIN,ZMIN,XMAX,YMAX,ZMAX",
        help="A box the tool tip must stay out of, six comma-separated corners (m, or mm with "
        "--mm); repeat for more.")]
    = None,
    obstacle: Annotated[bool, typer.Option(
        "--standard-obstacle", help="Add the 25 mm obstacle of the standard cycle (x within "
        "+-140 mm of the cycle centre, 25 mm above it).")] = False,
    clearance: Annotated[float, typer.Option(
        "--clearance", parser=number(), help="Minimum distance from every box (m, or mm with --mm).")] = 0.0,
    tip_only: Annotated[bool, typer.Option(
        "--tip-only", help="Keep only the tool tip out of the boxes and above the floor (the "
        "former behaviour); by default the tool and wrist bodies are checked too (capsules "
        "around the tool axis and the wrist, from the design's L3, L4 + L5 and [bodies] "
        "radii).")] = False,
    bodies: Annotated[bool, typer.Option(
        "--bodies", hidden=True, help="Accepted for old scripts: the bodies are checked by "
        "default.")] = False,
    tool_radius: Annotated[float | None, typer.Option(
        "--tool-radius", parser=number(), help=f"Tool capsule radius (m, or mm with --mm; "
        f"default the design's [bodies] tool_radius, {1e3 * TOOL_RADIUS:g} mm without one).")] = None,
    wrist_radius: Annotated[float | None, typer.Option(
        "--wrist-radius", parser=number(), help=f"Wrist capsule radius (m, or mm with --mm; default the "
        f"design's [bodies] wrist_radius, {1e3 * WRIST_RADIUS:g} mm without one).")] = None,
    wrist: Annotated[str, typer.Option(
        "--wrist", metavar="|".join(WRIST_MODES), help="free: swing and roll move as the "
        "optimiser likes between their start and goal values; hold-swing, hold-roll, "
        "hold-both: fixed at the start value along the motion (start and goal must agree).")]
    = "free",
    intervals: Annotated[int, typer.Option(
        "--intervals", parser=number(4, MAX_INTERVALS, integer=True),
        help=f"Mesh intervals of the transcription (4 .. {MAX_INTERVALS}).")] = DEFAULT_INTERVALS,
    design: DesignOption = "wu2017",
    rate: Annotated[float, typer.Option("--rate", parser=number(),
                                        help="Sample rate of the CSV (Hz).")] = 1000.0,
    tool_speed: Annotated[float | None, typer.Option(
        "--tool-speed", parser=number(), help="Tool-tip speed limit (m/s).")] = None,
    tool_acceleration: Annotated[float | None, typer.Option(
        "--tool-acceleration", parser=number(), help="Tool-tip acceleration limit (m/s^2).")] = None,
    summary: Annotated[Path | None, typer.Option(
        "--summary", help="JSON summary to write; default next to --out with suffix .json.")]
    = None,
    plots: Annotated[Path | None, typer.Option(
        "--plots", help="Folder for mintime_path.png (side view) and mintime_torques.png.")]
    = None,
    mujoco: Annotated[bool, typer.Option(
        "--mujoco", help="Also run the trajectory in MuJoCo on its own torques and report the "
        "tracking error.")] = False,
    motor: MotorOption = False,
    mm: MmOption = False,
    deg: DegOption = False,
) -> None:
    options = dict(locals())
    with exit_on_error("mintime"):
        code = run_mintime(start=start, goal=goal, out=out, floor=floor, keep_out=keep_out or [],
                           obstacle=obstacle, clearance=clearance, intervals=intervals,
                           tip_only=tip_only, tool_radius=tool_radius,
                           wrist_radius=wrist_radius,
                           wrist=wrist,
                           design=design, rate=rate, tool_speed=tool_speed,
                           tool_acceleration=tool_acceleration, summary=summary, plots=plots,
                           mujoco=mujoco, units=Units(mm=mm, deg=deg), motor=motor,
                           options=options)
    raise typer.Exit(code)


_mintime.__doc__ = help_text(f"""
    Minimum-time rest-to-rest motion from --from to --to with the path free (direct
    transcription, IPOPT), under the design's joint torque and speed limits, with an optional
    floor and keep-out boxes for the tool tip and the tool and wrist capsules (--tip-only: the
    tip alone).
    Starts from the time-optimal motion along the straight line (or a gate path over the boxes)
    and reports the gain over it. By default the swing and roll angles move freely between
    their start and goal values (not along the straight interpolation); --wrist holds them.
    The printout and the summary say how far each wrist angle moved and its largest deviation
    from the straight interpolation. Progress lines (building, warm start, solving, checking,
    writing) go to stderr.

    Writes the trajectory file (docs/trajectory-files.md: '# key: value' metadata lines, then
    columns t_s, theta1_rad..beta_rad, theta1_dot_rad_s.., theta1_ddot_rad_s2.., tau1_Nm..tau5_Nm,
    motor columns with --motor) sampled exactly every 1/--rate s, the goal held at the end, and
    a JSON summary (duration, warm start and gain, the check between nodes, timings). --mm and
    --deg apply to the poses, --floor, --keep-out and --clearance; the outputs are SI.

    {MINTIME_EXIT_HELP}
""")
app.command("mintime", help=_mintime.__doc__)(_mintime)


def _box_values(text: str, k: int) -> np.ndarray:
    """The six corners of ``--keep-out`` number ``k`` (display units)."""
    fields = [f for f in text.replace(",", " ").split() if f]
    if len(fields) != 6:
        raise CliError(f"--keep-out {text!r} (box {k}): expected 6 comma-separated values "
                       f"{','.join(BOX_LABELS)}, got {len(fields)}")
    return np.array([parse_number(f, f"--keep-out box {k} {name}")
                     for f, name in zip(fields, BOX_LABELS, strict=True)])


def _pose_error(err: Exception, poses: dict) -> CliError:
    """A planner error about ``start``/``goal`` as one naming ``--from``/``--to`` (code 2)."""
    text = str(err)
    for what, option in POSE_OPTIONS.items():
        if text.startswith(f"{what}:") or f"the {what} pose" in text:
            text = text.replace(f"{what}:", f"{option} {poses[what]}:", 1)
            return CliError(text.replace(f"the {what} pose", f"the {option} pose"))
    return CliError(text)


def wrist_text(result) -> str:
    """``alpha held, beta moved 90 deg (max 1.13 deg off the straight interpolation)``."""
    parts = []
    for name, m in result.wrist_motion().items():
        if m["held"]:
            parts.append(f"{name} held")
        else:
            parts.append(f"{name} moved {np.degrees(m['range_rad']):.3f} deg (max "
                         f"{np.degrees(m['max_deviation_rad']):.3f} deg off the straight "
                         "interpolation)")
    return ", ".join(parts)


def run_mintime(*, start, goal, out: Path, floor, keep_out, obstacle: bool, clearance: float,
                intervals: int, design: str, rate: float, tool_speed, tool_acceleration,
                summary: Path | None, plots: Path | None, mujoco: bool, units: Units,
                motor: bool = False, options: dict | None = None, tip_only: bool = False,
                tool_radius=None, wrist_radius=None, wrist: str = "free") -> int:
    """The command's work; returns the exit code (errors raise :class:`CliError`)."""
    t_start = time.perf_counter()
    check_output_file(out, "--out")  # before its suffix is changed: '' or '.' is a folder
    summary_path = out.with_suffix(".json") if summary is None else summary
    figures = {}
    if plots is not None:
        if not plots.is_dir():
            raise CliError(f"--plots: folder {str(plots)!r} does not exist")
        figures = {plots / "mintime_path.png": plot_tool_path,
                   plots / "mintime_torques.png": plot_torques}
    check_outputs({"--out": out, "--summary": summary_path, **{f"--plots ({p.name})": p
                                                                for p in figures}})
    rate = check_rate(rate)
    check_options({"--tool-speed": tool_speed, "--tool-acceleration": tool_acceleration})
    if wrist not in WRIST_MODES:
        raise CliError(f"--wrist {wrist!r}: expected one of {', '.join(WRIST_MODES)}")
    robot = load_robot(design)
    length = units.scale("length")
    capsules = None
    if tip_only:
        given = [o for o, v in (("--tool-radius", tool_radius), ("--wrist-radius", wrist_radius))
                 if v is not None]
        if given:
            raise CliError(f"--tip-only checks no bodies: {' and '.join(given)} would be unused")
    else:
        radii = Bodies.from_design(robot.design).as_dict()
        for option, value, name in (("--tool-radius", tool_radius, "tool_radius_m"),
                                    ("--wrist-radius", wrist_radius, "wrist_radius_m")):
            if value is not None:
                v = float(value) / length
                if not (np.isfinite(v) and 0.0 <= v <= 1.0):
                    raise CliError(f"{option} {value!r}: must be finite, >= 0 and <= "
                                   f"{length:g} {units.unit('length')}")
                radii[name] = v
        capsules = Bodies(radii["tool_radius_m"], radii["wrist_radius_m"])
    a = units.to_si(np.asarray(start, dtype=float), POSE_KINDS)
    b = units.to_si(np.asarray(goal, dtype=float), POSE_KINDS)
    shown = {what: " ".join(f"{v:g}" for v in pose) for what, pose in (("start", start),
                                                                       ("goal", goal))}
    for what, pose in (("start", a), ("goal", b)):
        try:
            robot.ik(pose, strict=True)
        except UnreachablePoseError as err:
            reason = str(err).split(" is unreachable: ", 1)[-1]
            raise CliError(f"{POSE_OPTIONS[what]} {shown[what]}: unreachable pose: "
                           f"{reason}") from None
    boxes = [Box.from_bounds(_box_values(text, k) / length, f"box {k}")
             for k, text in enumerate(keep_out)]
    if obstacle:
        boxes.append(standard_obstacle())
    planner = MinTimePlanner(robot, Dynamics(robot))
    phases = {"setup": time.perf_counter() - t_start}
    try:
        limits = MotionLimits.from_design(robot.design, tool_speed=tool_speed,
                                          tool_acceleration=tool_acceleration)
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", InaccurateSolutionWarning)
            result = planner.solve(a, b, limits=limits,
                                   floor=None if floor is None else floor / length,
                                   keep_out=boxes, clearance=clearance / length,
                                   n_intervals=intervals, wrist=wrist, bodies=capsules,
                                   progress=working)
    except InfeasibleError as err:
        raise CliError(str(_pose_error(err, shown)), EXIT_INFEASIBLE) from None
    except UnreachablePoseError as err:  # the path, not a given pose: no motion in the workspace
        raise CliError(f"no motion inside the workspace: {err}", EXIT_INFEASIBLE) from None
    except SolverError as err:
        raise CliError(str(err), EXIT_SOLVER) from None
    except InvalidInputError as err:
        raise _pose_error(err, shown) from None
    phases["solve"] = time.perf_counter() - t_start - phases["setup"]
    for w in caught:
        typer.echo(f"hybrid5 mintime: warning: {w.message}", err=True)
    if mujoco:
        with working("mintime: running the trajectory in MuJoCo"):
            track_in_mujoco(result)
    n_samples = check_samples(rate, result.duration)
    t_out = time.perf_counter()
    with working(f"mintime: sampling {n_samples} rows and writing {out}"):
        trajectory = Trajectory.from_samples(result.sample(rate))
        info = result.summary()
        info.update({"design": robot.design.name, "design_digest": robot.design.digest,
                     "rate_hz": rate, "samples": n_samples, "csv": str(out)})
        axes = [plot(result) for plot in figures.values()]
        phases["sampling"] = time.perf_counter() - t_out
        info["times_s"] = command_times(phases, t_start)
        with atomic_outputs(out, summary_path, *figures) as (tmp_csv, tmp_json, *tmp_png):
            write_trajectory(tmp_csv, trajectory, design=robot.design, motor=motor,
                             metadata={"limits": limits.as_dict(), "command": "hybrid5 mintime",
                                       "options": options or {}})
            tmp_json.write_text(json_text(info), encoding="utf-8")
            for ax, tmp in zip(axes, tmp_png, strict=True):
                ax.figure.savefig(tmp, format="png", dpi=120)
    written = [str(out), str(summary_path), *map(str, figures)]
    ver = result.verification
    line = (f"duration {result.duration:.6f} s ({result.status.value}, {intervals} intervals, "
            f"{result.stats.iterations} IPOPT iterations); warm start {result.warm_duration:.6f} "
            f"s, gain {100 * result.gain:.2f} %; check between nodes: max "
            f"{100 * ver.max_violation:+.3f} % of a limit")
    if ver.clearances:
        line += f", penetration {1e3 * ver.max_penetration:.3f} mm"
    if result.tracking is not None:
        line += f"; MuJoCo tip error {1e3 * result.tracking.max_tip_error:.3f} mm"
    line += "; wrist " + wrist_text(result)
    if ver.clearances:
        gaps = info["bodies"]["clearance_m"]
        line += "; clearance " + ", ".join(f"{name} {1e3 * gap:.3f} mm" for name, gap in
                                           gaps.items() if gap is not None)
    typer.echo(f"{line}; wrote {', '.join(written)}")
    return EXIT_OK
