"""``hybrid5 torques`` (inverse dynamics of a joint trajectory) and ``hybrid5 mjcf`` (MuJoCo model)."""

from __future__ import annotations

from dataclasses import replace
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from hybrid5.kinematics.design import JOINT_NAMES, Design
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.mjcf import DEFAULT_TIMESTEP, MujocoModel

from ..trajectory_file import Trajectory, read_trajectory, write_trajectory
from . import app
from .common import (
    EXIT_CODES_HELP,
    CliError,
    DesignOption,
    check_outputs,
    exit_on_error,
    help_text,
    load_robot,
    write_atomic,
)
from .topp import MotorOption

#: Plausible inputs of ``torques``: joint rates within this factor of the drives' top speed,
#: accelerations within it of the unloaded motor's (peak torque over rotor inertia).
PLAUSIBLE_FACTOR = 10.0
#: Plausible outputs: torques within this factor of the drives' peak torque.
PLAUSIBLE_TORQUE_FACTOR = 1000.0


def plausible_bounds(design: Design) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""Largest plausible joint rate (rad/s), acceleration (rad/s²) and torque (N·m), each (5,).

    No drive turns faster than its top speed :math:`\omega_{max}/N` nor accelerates faster than
    its unloaded rotor, :math:`\tau_{m,peak}/(N J)` (joint side; unbounded when ``J = 0``); a
    motion beyond ``PLAUSIBLE_FACTOR`` times these, or torques beyond
    ``PLAUSIBLE_TORQUE_FACTOR`` times the peak torque, is not one of this robot.
    """
    d = design.drives
    with np.errstate(divide="ignore"):
        accel = np.where(d.rotor_inertia > 0.0,
                         d.motor_peak_torque / np.where(d.rotor_inertia > 0.0, d.rotor_inertia,
                                                        1.0) / d.gear_ratio, np.inf)
    return (PLAUSIBLE_FACTOR * d.max_speed, PLAUSIBLE_FACTOR * accel,
            PLAUSIBLE_TORQUE_FACTOR * d.peak_torque)


def _check_plausible(traj: Trajectory, design: Design, path: Path) -> None:
    rate, accel, _ = plausible_bounds(design)
    for name, values, bound, unit in (("dot", traj.qd, rate, "rad/s"),
                                      ("ddot", traj.qdd, accel, "rad/s^2")):
        excess = np.abs(values) / bound
        r, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
        if excess[r, j] > 1.0:
            raise CliError(
                f"{path}: sample {r} (t = {float(traj.t[r])!r} s), {JOINT_NAMES[j]}_{name} = "
                f"{float(values[r, j])!r} {unit}: outside the plausible range +-{bound[j]:.6g} "
                f"{unit} ({PLAUSIBLE_FACTOR:g} x what the drive of design {design.name!r} can "
                f"do); check the file's units (SI)")


def _check_torques(tau: np.ndarray, traj: Trajectory, design: Design) -> None:
    bound = plausible_bounds(design)[2]
    with np.errstate(invalid="ignore"):
        excess = np.where(np.isfinite(tau), np.abs(tau) / bound, np.inf)
    r, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
    if excess[r, j] > 1.0:
        body = design.to_dict()["body"]
        heaviest = max((k for k in body if k.endswith("_mass")), key=lambda k: body[k])
        raise CliError(
            f"tau{j + 1} = {float(tau[r, j])!r} N m at sample {r} (t = {float(traj.t[r])!r} s): "
            f"outside the plausible range +-{bound[j]:.6g} N m ({PLAUSIBLE_TORQUE_FACTOR:g} x "
            f"the peak torque); the design {design.name!r} is not a plausible robot (largest "
            f"mass {heaviest} = {body[heaviest]!r} kg), nothing is written")


def torques(
    infile: Annotated[Path, typer.Option("--in", metavar="FILE", show_default=False,
                                         help="Trajectory file (see below).")],
    outfile: Annotated[Path, typer.Option("--out", metavar="FILE", show_default=False,
                                          help="Trajectory file to write, atomically.")],
    design: DesignOption = "wu2017",
    friction: Annotated[bool, typer.Option(
        "--friction/--no-friction", help="Add the design's viscous and Coulomb friction.")] = True,
    motor: MotorOption = False,
) -> None:
    """Inverse dynamics: joint-side torques tau1..tau5 (N m) of a joint trajectory.

    The exact body model of the design (Lagrange, see docs/dynamics.md), one vectorised call for
    the whole file.
    """
    with exit_on_error("torques"):
        check_outputs({"--out": outfile})
        robot = load_robot(design)
        traj = read_trajectory(infile, need=("q", "qd", "qdd"))
        _check_plausible(traj, robot.design, infile)
        with np.errstate(over="ignore", invalid="ignore"):
            tau = Dynamics(robot).inverse_dynamics(traj.q, traj.qd, traj.qdd, friction=friction)
        _check_torques(tau, traj, robot.design)
        planned = {k: v for k, v in traj.metadata.items() if k != "options"}  # not ours
        write_trajectory(outfile, replace(traj, tau=tau, motor=None, metadata=planned),
                         design=robot.design,
                         motor=motor, metadata={"command": "hybrid5 torques",
                                                "torques_from": str(infile),
                                                "friction": friction})


def mjcf(
    outfile: Annotated[Path, typer.Option("--out", metavar="FILE", show_default=False,
                                          help="MJCF (MuJoCo XML) file, written atomically.")],
    design: DesignOption = "wu2017",
    timestep: Annotated[float, typer.Option(
        "--timestep", help="Integration step of the model (s).")] = DEFAULT_TIMESTEP,
) -> None:
    """MuJoCo model of a design: hinged drive arms, ball-jointed forearms, loops closed by
    equality constraints, the wrist's two hinges and five torque motors.

    The file is checked by compiling it with MuJoCo before it is written.
    """
    with exit_on_error("mjcf"):
        model = MujocoModel(load_robot(design).design, timestep=timestep)
        try:
            model.model  # noqa: B018 - compile it: never write a file MuJoCo rejects
        except ValueError as err:
            raise CliError(f"MuJoCo rejects the model of {design!r}: {err}") from None
        write_atomic(outfile, model.xml)


_TORQUES_EPILOG = (
    "Input: a trajectory file (docs/trajectory-files.md) as topp and mintime write it, columns "
    "t_s, theta1_rad..beta_rad, theta1_dot_rad_s.., theta1_ddot_rad_s2.. (SI; the former names "
    "t, q1..q5, qd1..qd5, qdd1..qdd5 are read too; a column in another unit such as theta1_deg "
    "is an error). Output: the same trajectory and metadata with tau1_Nm..tau5_Nm (joint side) "
    "and, with --motor, the motor columns. Rates and accelerations beyond 10 x what the drives "
    "can do, or torques beyond 1000 x their peak torque, are refused.\n\n"
    "Exit codes: 0 success; 2 bad input (unknown design, malformed file, wrong unit, missing "
    "column, non-finite or implausible value; nothing is written); 3 a joint row outside the "
    "workspace (nothing is written).")

app.command("torques", help=help_text(torques.__doc__), epilog=_TORQUES_EPILOG)(torques)
app.command("mjcf", help=help_text(mjcf.__doc__), epilog=EXIT_CODES_HELP)(mjcf)
