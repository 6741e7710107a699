"""``hybrid5 identify`` (body model and friction from a torque log) and ``hybrid5 excite`` (the
excitation trajectory to log)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.regressor import PARAMETER_NAMES, Regressor
from hybrid5.optim.identification import base_parameters, excite, filter_log, identify
from hybrid5.optim.identification.filtering import DEFAULT_CUTOFF
from hybrid5.optim.limits import MotionLimits
from hybrid5.optim.status import SolverError

from ..trajectory_file import Trajectory, read_trajectory, write_trajectory
from . import app
from .common import (
    EXIT_CODES_HELP,
    CliError,
    DesignOption,
    check_output_file,
    check_size,
    exit_on_error,
    help_text,
    load_robot,
    number,
    working,
)
from .topp import EXIT_SOLVER

#: Columns printed per base parameter.
_TABLE = "{name:<26} {unit:<10} {wls:>12} {se:>10} {consistent:>12}"


def identify_command(
    infile: Annotated[Path, typer.Option("--in", metavar="FILE", show_default=False,
                                         help="Trajectory CSV with the measured torques.")],
    outfile: Annotated[Path, typer.Option("--out", metavar="FILE", show_default=False,
                                          help="Identified design TOML, written atomically.")],
    design: DesignOption = "wu2017",
    unknown: Annotated[str | None, typer.Option(
        "--unknown", metavar="NAMES", show_default=False,
        help="Comma-separated standard parameters to identify (the rest are known, the prior's "
             "values); default all, lumped into base parameters.")] = None,
    cutoff: Annotated[float | None, typer.Option(
        "--filter", metavar="HZ", show_default=False,
        help=f"Estimate rates and accelerations from the positions by a zero-phase filter with "
             f"this cut-off (Hz); automatic ({DEFAULT_CUTOFF:g} Hz) when the log has positions "
             f"only.")] = None,
    summary: Annotated[Path | None, typer.Option(
        "--summary", metavar="FILE", show_default=False,
        help="Also write the identification summary as JSON.")] = None,
) -> None:
    """Identify the body model and friction of a robot from a torque log.

    The base parameters by weighted least squares with standard errors, then the physically
    consistent standard parameters (positive masses and inertias, centres of mass inside the
    bodies) by cvxpy with Clarabel; the design written carries that body model and friction,
    with the prior design's geometry, limits and motors (docs/identification.md).
    """
    with exit_on_error("identify"):
        out = check_output_file(outfile, "--out", suffix=".toml")
        report = None if summary is None else check_output_file(summary, "--summary", suffix=".json")
        names = None if unknown is None else [n.strip() for n in unknown.split(",") if n.strip()]
        if names is not None:
            bad = [n for n in names if n not in PARAMETER_NAMES]
            if bad:
                raise CliError(f"--unknown: unknown parameter(s) {bad}; known are "
                               f"{list(PARAMETER_NAMES)}")
        if cutoff is not None and not cutoff > 0:
            raise CliError(f"--filter {cutoff!r}: the cut-off must be > 0 Hz")
        robot = load_robot(design)
        log = read_trajectory(infile, need=("q", "tau"))
        q, qd, qdd, tau = log.q, log.qd, log.qdd, log.tau
        if cutoff is not None or qd is None or qdd is None:
            filtered = filter_log(log.t, log.q, log.tau, cutoff=cutoff or DEFAULT_CUTOFF)
            q, qd, qdd, tau = filtered.q, filtered.qd, filtered.qdd, filtered.tau
        try:
            with working(f"identify: fitting the body model and friction to {q.shape[0]} "
                         "samples"):
                reg = Regressor(Dynamics(robot, jit=False))
                result = identify(reg, q, qd, qdd, tau, unknown=names)
        except SolverError as err:
            raise CliError(f"the consistent solve failed: {err}", EXIT_SOLVER) from None
        result.design.save(out)
        if report is not None:
            result.write_summary(report)
        typer.echo(f"{result.base.count} base parameters from {q.shape[0]} samples, condition "
                   f"number {result.condition:.1f}")
        typer.echo(_TABLE.format(name="base parameter", unit="unit", wls="WLS", se="std err",
                                 consistent="consistent"))
        for d, b, s, c in zip(result.base.describe(), result.beta, result.standard_error,
                              result.beta_consistent, strict=True):
            typer.echo(_TABLE.format(name=d["name"], unit=d["unit"], wls=f"{b:.6g}", se=f"{s:.3g}",
                                     consistent=f"{c:.6g}"))
        typer.echo("torque residual RMS (N m): " + " ".join(f"{v:.4g}" for v in result.residual_rms))
        typer.echo(f"wrote {out}")


#: Memory (bytes) per sample of the excitation's check and file (joints, rates, torques).
SAMPLE_BYTES = 2000


def excite_command(
    outfile: Annotated[Path, typer.Option("--out", metavar="FILE", show_default=False,
                                          help="Trajectory CSV, written atomically.")],
    design: DesignOption = "wu2017",
    period: Annotated[float, typer.Option("--period", parser=number(1e-3, 3600.0, "s"),
                                          help="Length of the motion (s).")] = 4.0,
    harmonics: Annotated[int, typer.Option("--harmonics", parser=number(1, 50, integer=True),
                                           help="Fourier harmonics (1 .. 50).")] = 5,
    rate: Annotated[float, typer.Option("--rate", parser=number(1.0, 1e5, "Hz"),
                                        help="Sample rate (Hz).")] = 250.0,
    margin: Annotated[float, typer.Option(
        "--margin", parser=number(1e-3, 1.0),
        help="Fraction of each torque and speed limit the optimiser may use.")] = 0.85,
    seed: Annotated[int, typer.Option("--seed", parser=number(0, 2**32 - 1, integer=True),
                                      help="Seed of the random start.")] = 0,
    max_iter: Annotated[int, typer.Option("--max-iter", parser=number(1, 10**5, integer=True),
                                          help="IPOPT iterations.")] = 300,
) -> None:
    """Excitation trajectory for identification: a finite Fourier series of the tool pose, at rest
    at both ends, whose coefficients IPOPT chooses for a well-conditioned base regressor within
    the drive limits and the workspace, verified at the sample rate.

    The file holds t, the joints, rates, accelerations and the prior design's torques; run it on
    the robot, log the torques and give the log to ``hybrid5 identify``.
    """
    with exit_on_error("excite"):
        out = check_output_file(outfile, "--out", suffix=".csv")
        for name, value in (("--period", period), ("--rate", rate)):
            if not (np.isfinite(value) and value > 0):
                raise CliError(f"{name} {value!r}: must be a finite number > 0")
        if max_iter < 1:
            raise CliError(f"--max-iter {max_iter}: must be >= 1")
        check_size(f"--period {period:g} s at --rate {rate:g} Hz ({period * rate:.3g} samples)",
                   period * rate, SAMPLE_BYTES)
        robot = load_robot(design)
        try:
            with working(f"excite: choosing {harmonics} harmonics over {period:g} s (IPOPT, at "
                         f"most {max_iter} iterations)"):
                dyn = Dynamics(robot, jit=False)
                reg = Regressor(dyn)
                result = excite(reg, base_parameters(reg), harmonics=harmonics, period=period,
                                rate=rate, margin=margin, seed=seed, max_iter=max_iter)
        except SolverError as err:
            raise CliError(f"the excitation solve failed: {err}", EXIT_SOLVER) from None
        t = result.trajectory.times(rate)
        motion = dyn.task_inverse_dynamics(*result.trajectory.poses(t))
        traj = Trajectory(t=t, q=motion.q, qd=motion.qd, qdd=motion.qdd, tau=motion.tau)
        limits = MotionLimits.from_design(robot.design).as_dict()
        write_trajectory(out, traj, design=robot.design, metadata={
            "limits": limits, "command": "hybrid5 excite",
            "condition_number": result.condition,
            "condition_number_random_start": result.condition_start})
        worst = result.verification.worst
        typer.echo(f"condition number {result.condition:.1f} (random start "
                   f"{result.condition_start:.1f}); worst limit {worst.name} at "
                   f"{worst.ratio:.3f} x its limit")
        typer.echo(f"wrote {out}")


_IDENTIFY_EPILOG = (
    "Input: a trajectory CSV (docs/trajectory-files.md) with t, the joints and tau1..tau5; rates "
    "and accelerations are used when present, else estimated (--filter). Parameters the log "
    "cannot determine are named and nothing is written.\n\n" + EXIT_CODES_HELP
    + " 5: the consistent solve failed.")

app.command("identify", help=help_text(identify_command.__doc__), epilog=_IDENTIFY_EPILOG)(
    identify_command)
app.command("excite", help=help_text(excite_command.__doc__),
            epilog=EXIT_CODES_HELP + " 5: IPOPT failed or the result broke a limit.")(excite_command)
