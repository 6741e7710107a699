"""``hybrid5 workspace`` and ``hybrid5 cyclemap``: workspace and cycle-time maps on Dask.

Both commands check every option before any work starts, compute the map in chunks on a Dask
cluster (a LocalCluster, or ``--scheduler ADDRESS``), save each chunk as it finishes in the work
folder ``OUT.chunks/`` next to the output (so that a killed run started again with the same
options resumes where it stopped), then assemble the netCDF file and remove the work folder.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path
from typing import Annotated

import typer

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.studies import cyclemap as cm
from hybrid5.studies import plots, sweep
from hybrid5.studies import workspace as ws

from . import app
from .common import CliError, DegOption, DesignOption, exit_on_error, help_text, load_robot

OutOption = Annotated[Path, typer.Option("--out", metavar="FILE", help="Output netCDF file.")]
PlotsOption = Annotated[Path | None, typer.Option(
    "--plots", metavar="DIR", help="Also write PNG plots to this folder.", show_default=False)]
SchedulerOption = Annotated[str | None, typer.Option(
    "--scheduler", metavar="ADDRESS",
    help="Address of a running Dask scheduler (tcp://host:port); default: a LocalCluster.",
    show_default=False)]
WorkersOption = Annotated[int | None, typer.Option(
    "--workers", metavar="N", help="LocalCluster workers (default min(2, CPUs)).",
    show_default=False)]
QuietOption = Annotated[bool, typer.Option("--quiet", help="No progress bar.")]


def _prepare_output(out: Path) -> Path:
    if not out.parent.is_dir():
        raise CliError(f"--out: output folder {str(out.parent)!r} does not exist")
    return out.with_name(out.name + ".chunks")


def _check_scheduler(scheduler: str | None) -> None:
    if scheduler is not None:
        try:
            sweep.check_scheduler_address(scheduler)
        except InvalidInputError as err:
            raise CliError(f"--scheduler: {err}") from None


def _run_guarded(function):
    try:
        return function()
    except sweep.SweepError as err:
        raise CliError(str(err)) from None


def workspace(
    design: DesignOption = "wu2017",
    resolution: Annotated[float, typer.Option(help="Grid spacing (m).")] = ws.DEFAULT_RESOLUTION,
    alpha: Annotated[float, typer.Option(help="Swing angle of the map (rad, deg with --deg).")] = 0.0,
    beta: Annotated[float, typer.Option(help="Roll angle of the map (rad, deg with --deg).")] = 0.0,
    deg: DegOption = False,
    k_min: Annotated[float, typer.Option(
        "--k-min", help="Threshold on the inverse condition number for the region.")] = ws.DEFAULT_K_MIN,
    a_req: Annotated[float, typer.Option(
        "--a-req", help="Threshold on a_max for the region (m/s², default 5 g).")] = ws.DEFAULT_A_REQ,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    out: OutOption = Path("map.nc"),
    plots_dir: PlotsOption = None,
    quiet: QuietOption = False,
    stiffness: Annotated[bool, typer.Option(
        "--stiffness", help="Also map the first natural frequency (Hz) and the smallest tool "
        "stiffness (N/m), from the design's [stiffness] table.")] = False,
) -> None:
    """Workspace map: reachability, conditioning, a_max, swing range and torque margin.

    On a grid of tool-tip positions (default bounds: a box proven to enclose the whole reachable
    workspace at ALPHA, BETA, with no reachable node on its faces), with the wrist at ALPHA,
    BETA. Prints the reachable volume, the global conditioning index and the largest upright
    cylinder and axis-aligned box where 1/kappa >= --k-min and a_max >= --a-req; these numbers
    and thresholds are stored as attributes of the netCDF file.
    """
    with exit_on_error("workspace"):
        robot = load_robot(design)
        scale = math.pi / 180.0 if deg else 1.0
        workdir = _prepare_output(out)
        _check_scheduler(scheduler)
        config = ws.WorkspaceConfig.make(robot, alpha=alpha * scale, beta=beta * scale,
                                         resolution=resolution, stiffness=stiffness)
        ws.region_mask_thresholds(k_min, a_req)
        g = config.grid
        typer.echo(f"grid {g.shape[0]} x {g.shape[1]} x {g.shape[2]} = {g.size} nodes, "
                   f"x {g.lower[0]:.3f}..{g.upper[0]:.3f} m, y {g.lower[1]:.3f}..{g.upper[1]:.3f} m, "
                   f"z {g.lower[2]:.3f}..{g.upper[2]:.3f} m; {config.n_chunks} chunks", err=True)
        ds = _run_guarded(lambda: ws.workspace_map(
            robot.design, config, workdir=workdir, scheduler=scheduler, n_workers=workers,
            progress=not quiet))
        summary = ws.summarize(ds, k_min, a_req)
        ws.write_netcdf(ds.assign_attrs(summary.as_attrs()), out)
        shutil.rmtree(workdir, ignore_errors=True)
        if plots_dir is not None:
            plots.save_workspace_plots(ds, plots_dir, summary=summary,
                                       mask=ws.region_mask(ds, k_min, a_req))
        typer.echo(ws.describe(summary))


def cyclemap(
    design: DesignOption = "wu2017",
    z: Annotated[float, typer.Option("--z", help="Height of the cycle centres (m).")] = cm.DEFAULT_Z,
    resolution: Annotated[float, typer.Option(help="Centre spacing (m).")] = cm.DEFAULT_RESOLUTION,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    out: OutOption = Path("cyclemap.nc"),
    plots_dir: PlotsOption = None,
    quiet: QuietOption = False,
    jerk: Annotated[tuple[float, float, float, float, float] | None, typer.Option(
        "--jerk", metavar="J1 J2 J3 J4 J5",
        help="Jerk-limited cycles under these joint jerk limits (rad/s^3, theta1..beta), on "
        "curvature-continuous blends.")] = None,
    jerk_limited: Annotated[bool, typer.Option(
        "--jerk-limited", help="Jerk-limited cycles under the design's [drives] max_jerk.")]
    = False,
) -> None:
    """Cycle-time map: the time-optimal standard 25/305/25 mm cycle (A->B->A) at each centre.

    Centres on a horizontal grid at height --z over the workspace's x-y extent; each cycle is
    timed by the TOPP layer under the design's torque and speed limits (with --jerk or
    --jerk-limited, jerk-limited on curvature-continuous blends). Centres whose cycle leaves the
    workspace are blank (status 'outside').
    """
    with exit_on_error("cyclemap"):
        if jerk is not None and jerk_limited:
            raise CliError("give --jerk J1..J5 or --jerk-limited (the design's max_jerk), not both")
        robot = load_robot(design)
        if jerk is not None:
            data = robot.design.to_dict()
            data["drives"]["max_jerk"] = [float(v) for v in jerk]
            robot = Robot(Design.from_dict(data))
        solver = cm.jerk_cycle_times if (jerk is not None or jerk_limited) else cm.topp_cycle_times
        workdir = _prepare_output(out)
        _check_scheduler(scheduler)
        config = cm.CycleConfig.make(robot, z=z, resolution=resolution)
        typer.echo(f"{len(config.cx)} x {len(config.cy)} centres at z = {config.cz:.3f} m", err=True)
        ds = _run_guarded(lambda: cm.cycle_map(robot.design, config, solver=solver,
                                               workdir=workdir, scheduler=scheduler,
                                               n_workers=workers, progress=not quiet))
        ws.write_netcdf(ds, out)
        shutil.rmtree(workdir, ignore_errors=True)
        if plots_dir is not None:
            plots.save_cyclemap_plot(ds, plots_dir)
        ok = ds["status"].values == int(cm.CycleStatus.OK)
        times = ds["cycle_time"].values[ok]
        if times.size:
            typer.echo(f"cycle time {times.min():.4f} .. {times.max():.4f} s over {times.size} of "
                       f"{ok.size} centres")
        else:
            typer.echo(f"no feasible cycle over the {ok.size} centres")


app.command("workspace", help=help_text(workspace.__doc__))(workspace)
app.command("cyclemap", help=help_text(cyclemap.__doc__))(cyclemap)
