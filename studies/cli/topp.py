"""``hybrid5 topp``: time-optimal motion along the standard cycle or through waypoints.

The path is :func:`hybrid5.optim.paths.standard_cycle` (``--cycle``, one way A -> B) or
:func:`hybrid5.optim.paths.waypoint_path` (``--waypoints FILE``); the timing is
:func:`hybrid5.optim.topp.topp` under the design's joint torque and speed limits (plus optional
tool and acceleration limits); this module only parses, converts units and writes files.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from hybrid5.kinematics import POSE_NAMES
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.struts import StrutForces
from hybrid5.optim.jerk import DEFAULT_JERK_GRIDPOINTS, topp_jerk
from hybrid5.optim.limits import MotionLimits, StrutForceLimit
from hybrid5.optim.paths import CYCLE_BLEND, CYCLE_CENTRE, JointPath, standard_cycle, waypoint_path
from hybrid5.optim.status import InfeasibleError, SolverError
from hybrid5.optim.topp import DEFAULT_GRIDPOINTS, TOPP_TOL, topp

from ..trajectory_file import Trajectory, write_trajectory
from . import app
from .common import (
    EXIT_OK,
    EXIT_UNREACHABLE,
    KIND_RANGES,
    CliError,
    DegOption,
    DesignOption,
    MmOption,
    Units,
    atomic_outputs,
    check_output_file,
    check_outputs,
    check_range,
    check_size,
    exit_on_error,
    help_text,
    json_text,
    load_robot,
    read_csv_table,
    working,
)

#: No admissible motion under the limits (heavy payload, boundary speeds...).
EXIT_INFEASIBLE = 4
#: Both solvers failed numerically (a bug to report).
EXIT_SOLVER = 5

TOPP_EXIT_HELP = (
    "Exit codes: 0 success; 2 bad input (nothing is written); 3 the path leaves the workspace; "
    "4 no motion satisfies the limits; 5 solver failure."
)

#: Memory estimates (bytes) and time estimates (s), measured on the standard cycle with margin
#: (docs/cli.md): per TOPP-RA gridpoint, per jerk-limited NLP gridpoint, per written sample.
GRIDPOINT_BYTES, GRIDPOINT_SECONDS = 50e3, 2e-3
JERK_GRIDPOINT_BYTES, JERK_GRIDPOINT_SECONDS = 250e3, 0.1
SAMPLE_BYTES = 8e3
MotorOption = Annotated[bool, typer.Option(
    "--motor", help="Add the motor-side columns motor<j>_angle_rad, motor<j>_speed_rad_s, "
    "motor<j>_torque_Nm (through the design's gear ratios).")]


#: Plausible ranges (SI) of the motion options of ``topp`` and ``mintime``: beyond them a
#: value is a typo (1e308, 1e-300) that would end in an overflow or an endless motion.
OPTION_RANGES = {
    "--rate": (1.0, 1e6, "Hz"),
    "--tool-speed": (1e-3, 100.0, "m/s"),
    "--tool-acceleration": (1e-2, 1e5, "m/s^2"),
    "--tool-jerk": (1.0, 1e8, "m/s^3"),
    "--strut-force": (1.0, 1e6, "N"),
    "--jerk": (1.0, 1e9, "rad/s^3"),
}


def check_rate(rate: float) -> float:
    """``--rate`` (Hz) within its plausible range :data:`OPTION_RANGES` (code 2 otherwise)."""
    return check_options({"--rate": rate})["--rate"]


def check_options(values: dict[str, Any]) -> dict[str, Any]:
    """Motion options (SI; a number, a tuple of numbers or None) within :data:`OPTION_RANGES`;
    returns them. :class:`CliError` (code 2) naming the option, the value and the range."""
    for option, value in values.items():
        if value is None:
            continue
        low, high, unit = OPTION_RANGES[option]
        for v in np.atleast_1d(np.asarray(value, dtype=float)):
            if not math.isfinite(float(v)):
                raise CliError(f"{option} = {float(v)!r}: must be a finite number")
            check_range(option, float(v), low, high, unit)
    return values


def check_samples(rate: float, duration: float) -> int:
    """The number of samples of a ``duration`` (s) motion at ``rate`` (Hz); code 2 when they
    would not fit in memory (:func:`~hybrid5.studies.cli.common.check_size`)."""
    count = math.ceil(duration * rate - 1e-9) + 1 if math.isfinite(duration * rate) else math.inf
    check_size(f"--rate {rate:g} Hz over {duration:.6g} s ({count:.3g} samples)", count,
               SAMPLE_BYTES)
    return int(count)


def write_outputs(out: Path, summary: Path, trajectory: Trajectory, info: dict, *, design,
                  motor: bool, metadata: dict) -> None:
    """The trajectory file and its JSON summary, both or neither (targets kept on error)."""
    with atomic_outputs(out, summary) as (tmp_csv, tmp_json):
        write_trajectory(tmp_csv, trajectory, design=design, motor=motor, metadata=metadata)
        tmp_json.write_text(json_text(info), encoding="utf-8")


def command_times(phases: dict[str, float], start: float) -> dict[str, float]:
    """``times_s`` of a command: its phases (s) and ``total``, the wall time since ``start``."""
    return {**phases, "total": time.perf_counter() - start}


def _topp(
    out: Annotated[Path, typer.Option("--out", help="Trajectory CSV to write (SI units).")],
    cycle: Annotated[bool, typer.Option("--cycle", help="Standard pick-and-place move A -> B.")]
    = False,
    waypoints: Annotated[Path | None, typer.Option(
        "--waypoints", help="CSV of tool poses with columns x, y, z, alpha, beta.")] = None,
    center: Annotated[tuple[float, float, float] | None, typer.Option(
        "--center", help="Cycle centre at the tool tip (m, or mm with --mm); default "
        "0 0 -0.85 m.")] = None,
    blend_radius: Annotated[float | None, typer.Option(
        "--blend-radius", help="Corner blend radius (m, or mm with --mm); default 12.5 mm for "
        "the cycle, 10 mm for waypoints.")] = None,
    design: DesignOption = "wu2017",
    rate: Annotated[float, typer.Option("--rate", help="Sample rate of the CSV (Hz).")] = 1000.0,
    gridpoints: Annotated[int | None, typer.Option(
        "--gridpoints", help=f"Uniform gridpoints before refinement (default {DEFAULT_GRIDPOINTS}, "
        f"{DEFAULT_JERK_GRIDPOINTS} jerk-limited).")] = None,
    jerk: Annotated[tuple[float, float, float, float, float] | None, typer.Option(
        "--jerk", metavar="J1 J2 J3 J4 J5",
        help="Joint jerk limits (rad/s^3, joint side, theta1..beta): jerk-limited motion "
        "(overrides the design's [drives] max_jerk).")] = None,
    jerk_limited: Annotated[bool, typer.Option(
        "--jerk-limited", help="Jerk-limited motion under the design's [drives] max_jerk.")]
    = False,
    tool_jerk: Annotated[float | None, typer.Option(
        "--tool-jerk", help="Tool-tip jerk limit (m/s^3); implies jerk-limited motion.")] = None,
    strut_force: Annotated[float | None, typer.Option(
        "--strut-force", help="Forearm (strut) axial force limit (N), e.g. 120: the ball joints' "
        "springs.")] = None,
    blend: Annotated[str | None, typer.Option(
        "--blend", metavar="arc|smooth",
        help="Corner blends: circular arcs, or curvature-continuous quintics (default smooth "
        "for jerk-limited motion, arc otherwise).")] = None,
    tool_speed: Annotated[float | None, typer.Option(
        "--tool-speed", help="Tool-tip speed limit (m/s).")] = None,
    tool_acceleration: Annotated[float | None, typer.Option(
        "--tool-acceleration", help="Tool-tip acceleration limit (m/s^2).")] = None,
    summary: Annotated[Path | None, typer.Option(
        "--summary", help="JSON summary to write; default next to --out with suffix .json.")]
    = None,
    motor: MotorOption = False,
    mm: MmOption = False,
    deg: DegOption = False,
) -> None:
    options = dict(locals())
    with exit_on_error("topp"):
        code = run_topp(out=out, cycle=cycle, waypoints=waypoints, center=center,
                        blend_radius=blend_radius, design=design, rate=rate,
                        gridpoints=gridpoints, tool_speed=tool_speed,
                        tool_acceleration=tool_acceleration, summary=summary,
                        units=Units(mm=mm, deg=deg), jerk=jerk, jerk_limited=jerk_limited,
                        tool_jerk=tool_jerk, blend=blend, strut_force=strut_force, motor=motor,
                        options=options)
    raise typer.Exit(code)


_topp.__doc__ = help_text(f"""
    Time-optimal motion (TOPP-RA) along the standard cycle (--cycle) or through waypoints
    (--waypoints FILE), under the design's joint torque and speed limits; with --jerk,
    --jerk-limited or --tool-jerk, jerk-limited (third-order TOPP: rest to rest at zero
    acceleration, on curvature-continuous corner blends by default).

    Writes the trajectory file (docs/trajectory-files.md: '# key: value' metadata lines with
    the design, its digest, the rate and the limits, then columns t_s, theta1_rad..beta_rad,
    theta1_dot_rad_s.., theta1_ddot_rad_s2.., tau1_Nm..tau5_Nm, theta1_dddot_rad_s3.. when
    jerk-limited, motor columns with --motor) sampled exactly every 1/--rate s, the end held,
    and a JSON summary (duration, binding limits, the check between gridpoints, path notes,
    timings). Every limit holds within 0.1 % between gridpoints. --mm and --deg apply to
    --center, --blend-radius and the waypoint file; the outputs are SI.

    {TOPP_EXIT_HELP}
""")
app.command("topp", help=_topp.__doc__)(_topp)


def run_topp(*, out: Path, cycle: bool, waypoints: Path | None, center, blend_radius,
             design: str, rate: float, gridpoints: int | None, tool_speed, tool_acceleration,
             summary: Path | None, units: Units, jerk=None, jerk_limited: bool = False,
             tool_jerk=None, blend: str | None = None, strut_force=None, motor: bool = False,
             options: dict | None = None) -> int:
    """The command's work; returns the exit code (errors raise :class:`CliError`)."""
    start = time.perf_counter()
    check_output_file(out, "--out")  # before its suffix is changed: '' or '.' is a folder
    summary_path = out.with_suffix(".json") if summary is None else summary
    check_outputs({"--out": out, "--summary": summary_path})
    rate = check_rate(rate)
    check_options({"--tool-speed": tool_speed, "--tool-acceleration": tool_acceleration,
                   "--tool-jerk": tool_jerk, "--strut-force": strut_force, "--jerk": jerk})
    length = units.scale("length")
    for option, value, (low, high) in (("--center", center, KIND_RANGES["length"]),
                                       ("--blend-radius", blend_radius, (0.0, 1.0))):
        for v in np.atleast_1d(np.asarray(value if value is not None else [], dtype=float)):
            check_range(option, float(v), low, high, units.unit("length"), scale=length)
    if cycle == (waypoints is not None):
        raise CliError("give exactly one of --cycle and --waypoints FILE")
    if center is not None and not cycle:
        raise CliError("--center applies to --cycle only")
    if jerk is not None and jerk_limited:
        raise CliError("give --jerk J1..J5 or --jerk-limited (the design's max_jerk), not both")
    with_jerk = jerk is not None or jerk_limited or tool_jerk is not None
    blend = ("smooth" if with_jerk else "arc") if blend is None else blend
    if blend not in ("arc", "smooth"):
        raise CliError(f"--blend {blend!r}: expected arc or smooth")
    n_grid = ((DEFAULT_JERK_GRIDPOINTS if with_jerk else DEFAULT_GRIDPOINTS) if gridpoints is None
              else gridpoints)
    if n_grid < 2:
        raise CliError(f"--gridpoints {gridpoints}: must be >= 2")
    check_size(f"--gridpoints {n_grid}", n_grid,
               *((JERK_GRIDPOINT_BYTES, JERK_GRIDPOINT_SECONDS) if with_jerk
                 else (GRIDPOINT_BYTES, GRIDPOINT_SECONDS)))
    robot = load_robot(design)
    if cycle:
        c = CYCLE_CENTRE if center is None else np.asarray(center, dtype=float) / length
        r = CYCLE_BLEND if blend_radius is None else blend_radius / length
        tool_path = standard_cycle(c, blend_radius=r, blend=blend)
    else:
        poses = read_csv_table(waypoints, POSE_NAMES, units)
        poses = units.to_si(poses, ["length"] * 3 + ["angle"] * 2)
        kwargs = {} if blend_radius is None else {"blend_radius": blend_radius / length}
        tool_path = waypoint_path(poses, blend=blend, **kwargs)
    phases = {}
    try:
        with working("topp: building the path and the limits"):
            joint_path = JointPath(robot, tool_path)
            extra = () if strut_force is None else (StrutForceLimit(strut_force,
                                                                    model=StrutForces(robot)),)
            limits = MotionLimits.from_design(robot.design, tool_speed=tool_speed,
                                              tool_acceleration=tool_acceleration,
                                              jerk=jerk_limited, joint_jerk=jerk,
                                              tool_jerk=tool_jerk, extra=extra)
            dynamics = Dynamics(robot)
        phases["setup"] = time.perf_counter() - start
        # the solvers check their own result between gridpoints: one phase
        with working(f"topp: solving and verifying on {n_grid} gridpoints"):
            if with_jerk:
                # the jerk solver's own default check is 1 %: deliver 0.1 % as for TOPP-RA
                result = topp_jerk(joint_path, limits, dynamics=dynamics, n_gridpoints=n_grid,
                                   verify_tol=TOPP_TOL)
            else:
                result = topp(joint_path, limits, dynamics=dynamics, n_gridpoints=n_grid)
        phases["solve"] = time.perf_counter() - start - phases["setup"]
    except InfeasibleError as err:
        code = EXIT_UNREACHABLE if err.which.startswith("workspace") else EXIT_INFEASIBLE
        raise CliError(str(err), code) from None
    except SolverError as err:
        raise CliError(str(err), EXIT_SOLVER) from None
    n_samples = check_samples(rate, result.duration)
    t_out = time.perf_counter()
    with working(f"topp: sampling {n_samples} rows and writing {out}"):
        trajectory = Trajectory.from_samples(result.sample(rate))
        notes, info = list(tool_path.notes), result.summary()
        info.update({"design": robot.design.name, "design_digest": robot.design.digest,
                     "path": "cycle" if cycle else str(waypoints), "blend": blend,
                     "rate_hz": rate, "samples": n_samples, "csv": str(out), "path_notes": notes,
                     "blends_reduced": sum("blend radius reduced" in n for n in notes)})
        phases["sampling"] = time.perf_counter() - t_out
        info["times_s"] = command_times(phases, start)
        write_outputs(out, summary_path, trajectory, info, design=robot.design, motor=motor,
                      metadata={"limits": limits.as_dict(), "command": "hybrid5 topp",
                                "options": options or {}})
    for note in notes:
        typer.echo(f"note: {note}")
    if result.status.is_inaccurate:
        typer.echo(f"hybrid5 topp: warning: {result.message}", err=True)
    typer.echo(f"duration {result.duration:.6f} s, {result.s.shape[0]} gridpoints, "
               f"check between gridpoints: max {100 * result.verification.max_violation:+.3f} % "
               f"of a limit; wrote {out} and {summary_path}")
    return EXIT_OK
