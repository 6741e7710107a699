"""``hybrid5 workspace`` and ``hybrid5 cyclemap``: workspace and cycle-time maps on Dask.

Both commands check every option before any work starts (each number within its plausible
range, the output file, the plots folder and the work folder writable, the size of the map
against the machine's memory and an hour of work: :func:`.common.check_cost`), compute the map
in chunks on a Dask cluster (a LocalCluster, or ``--scheduler ADDRESS``), save each chunk as it
finishes in the work folder ``OUT.chunks/`` next to the output (so that a killed run started
again with the same options resumes where it stopped), then assemble the netCDF file and remove
the work folder.
"""

from __future__ import annotations

import math
import os
import shutil
import warnings
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.design import PLAUSIBLE
from hybrid5.studies import cyclemap as cm
from hybrid5.studies import plots, sweep
from hybrid5.studies import workspace as ws

from . import app
from .common import (
    AllowLongOption,
    CliError,
    DegOption,
    DesignOption,
    MmOption,
    check_cost,
    check_output_file,
    check_output_folder,
    check_range,
    exit_on_error,
    help_text,
    load_robot,
    number,
    output_path,
)

#: Plausible grid spacing of a map (m): finer than 0.1 mm resolves nothing the model holds.
RESOLUTION_RANGE = (1e-4, 1.0)
#: Roll angle range of a workspace map (rad): one turn each way.
BETA_RANGE = (-2 * math.pi, 2 * math.pi)
#: Estimated cost of one workspace node: single-core seconds (reachability, conditioning,
#: dynamics and the swing range of a reachable node, docs/workspace.md) and peak bytes (the
#: fields in the chunk results, the assembled Dataset and its netCDF copy).
NODE_SECONDS, NODE_BYTES = 2e-5, 400.0
#: Estimated single-core seconds per cycle-map centre: torque-only and jerk-limited.
CENTRE_SECONDS, JERK_CENTRE_SECONDS = 0.3, 3.0
#: Memory of one LocalCluster worker process (bytes, with its compiled dynamics).
WORKER_BYTES = 4e8

OutOption = Annotated[Path, typer.Option("--out", metavar="FILE", parser=output_path,
                                         help="Output netCDF file.")]
PlotsOption = Annotated[Path | None, typer.Option(
    "--plots", metavar="DIR", parser=output_path, help="Also write PNG plots to this folder.",
    show_default=False)]
SchedulerOption = Annotated[str | None, typer.Option(
    "--scheduler", metavar="ADDRESS",
    help="Address of a running Dask scheduler (tcp://host:port); default: a LocalCluster.",
    show_default=False)]
WorkersOption = Annotated[int | None, typer.Option(
    "--workers", metavar="N",
    parser=number(1, 4 * (os.cpu_count() or 1), integer=True),
    help="LocalCluster workers (default min(2, CPUs), at most 4 x CPUs).", show_default=False)]
QuietOption = Annotated[bool, typer.Option("--quiet", help="No progress bar.")]


def _prepare_output(out: Path, plots_dir: Path | None) -> Path:
    """Check ``--out``, ``--plots`` and the work folder ``OUT.chunks`` before any work."""
    check_output_file(out, "--out")
    if plots_dir is not None:
        check_output_folder(plots_dir, "--plots")
    workdir = out.with_name(out.name + ".chunks")
    if workdir.exists() and not workdir.is_dir():
        raise CliError(f"--out: the work folder {str(workdir)!r} exists and is not a folder")
    return workdir


def _check_scheduler(scheduler: str | None) -> None:
    if scheduler is not None:
        try:
            sweep.check_scheduler_address(scheduler)
        except InvalidInputError as err:
            raise CliError(f"--scheduler: {err}") from None


def _workers(scheduler: str | None, workers: int | None) -> int:
    """Cores the estimate may count on: the LocalCluster's workers (a scheduler's: unknown, 1)."""
    return 1 if scheduler is not None else sweep.check_workers(workers)


def _check_map_size(robot: Robot, alpha: float, beta: float, resolution: float, workers: int,
                    allow_long: bool) -> None:
    """Refuse a map too big for the machine before building its grid: the node count from the
    default box at a coarse spacing, scaled to ``resolution``."""
    coarse = ws.WorkspaceConfig.make(robot, alpha=alpha, beta=beta,
                                     resolution=max(resolution, 0.05)).grid
    extent = np.array(coarse.upper) - np.array(coarse.lower)
    nodes = float(np.prod(np.floor(extent / resolution) + 1))
    check_cost(f"the map at --resolution {resolution:g} m ({nodes:.3g} nodes)",
               memory=nodes * NODE_BYTES + workers * WORKER_BYTES,
               seconds=nodes * NODE_SECONDS / workers, allow_long=allow_long,
               hint="use a coarser --resolution")


def _run_guarded(function, command: str):
    """Run the sweep: a :class:`~hybrid5.studies.sweep.SweepError` exits 2, a damaged chunk
    file found on resume is reported as one line on stderr (it is computed again)."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always", sweep.DamagedChunkWarning)
        try:
            return function()
        except sweep.SweepError as err:
            raise CliError(str(err)) from None
        finally:
            for w in caught:
                if issubclass(w.category, sweep.DamagedChunkWarning):
                    typer.echo(f"hybrid5 {command}: warning: {w.message}", err=True)
                else:
                    warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)


def workspace(
    design: DesignOption = "wu2017",
    resolution: Annotated[float, typer.Option(
        parser=number(*RESOLUTION_RANGE, "m"),
        help="Grid spacing (m, 0.0001 .. 1).")] = ws.DEFAULT_RESOLUTION,
    alpha: Annotated[float, typer.Option(
        parser=number(), help="Swing angle of the map (rad, deg with --deg; within the "
        "design's swing range).")] = 0.0,
    beta: Annotated[float, typer.Option(
        parser=number(), help="Roll angle of the map (rad, deg with --deg; within one turn "
        "each way).")] = 0.0,
    deg: DegOption = False,
    k_min: Annotated[float, typer.Option(
        "--k-min", parser=number(0.0, 1.0),
        help="Threshold on the inverse condition number for the region (0 .. 1).")] = ws.DEFAULT_K_MIN,
    a_req: Annotated[float, typer.Option(
        "--a-req", parser=number(0.0, 1e5, "m/s^2"),
        help="Threshold on a_max for the region (m/s², 0 .. 1e5, default 5 g).")] = ws.DEFAULT_A_REQ,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    out: OutOption = Path("map.nc"),
    plots_dir: PlotsOption = None,
    quiet: QuietOption = False,
    stiffness: Annotated[bool, typer.Option(
        "--stiffness", help="Also map the first natural frequency (Hz) and the smallest tool "
        "stiffness (N/m), from the design's [stiffness] table.")] = False,
    allow_long: AllowLongOption = False,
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
        scale, unit = (180.0 / math.pi, "deg") if deg else (1.0, "rad")
        lim = robot.design.limits
        alpha = check_range("--alpha", alpha, lim.alpha_min, lim.alpha_max, unit, scale=scale)
        beta = check_range("--beta", beta, *BETA_RANGE, unit, scale=scale)
        workdir = _prepare_output(out, plots_dir)
        _check_scheduler(scheduler)
        _check_map_size(robot, alpha, beta, resolution, _workers(scheduler, workers), allow_long)
        config = ws.WorkspaceConfig.make(robot, alpha=alpha, beta=beta, resolution=resolution,
                                         stiffness=stiffness)
        ws.region_mask_thresholds(k_min, a_req)
        g = config.grid
        typer.echo(f"grid {g.shape[0]} x {g.shape[1]} x {g.shape[2]} = {g.size} nodes, "
                   f"x {g.lower[0]:.3f}..{g.upper[0]:.3f} m, y {g.lower[1]:.3f}..{g.upper[1]:.3f} m, "
                   f"z {g.lower[2]:.3f}..{g.upper[2]:.3f} m; {config.n_chunks} chunks", err=True)
        ds = _run_guarded(lambda: ws.workspace_map(
            robot.design, config, workdir=workdir, scheduler=scheduler, n_workers=workers,
            progress=not quiet), "workspace")
        summary = ws.summarize(ds, k_min, a_req)
        ws.write_netcdf(ds.assign_attrs(summary.as_attrs()), out)
        shutil.rmtree(workdir, ignore_errors=True)
        if plots_dir is not None:
            plots.save_workspace_plots(ds, plots_dir, summary=summary,
                                       mask=ws.region_mask(ds, k_min, a_req))
        typer.echo(ws.describe(summary))


def cyclemap(
    design: DesignOption = "wu2017",
    z: Annotated[float | None, typer.Option(
        "--z", parser=number(), show_default=False,
        help="Height of the cycle centres (m, or mm with --mm; within +-10 m; default "
        f"{cm.DEFAULT_Z:g} m).")] = None,
    resolution: Annotated[float | None, typer.Option(
        parser=number(), show_default=False,
        help="Centre spacing (m, or mm with --mm; 0.0001 .. 1 m; default "
        f"{cm.DEFAULT_RESOLUTION:g} m).")] = None,
    mm: MmOption = False,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    out: OutOption = Path("cyclemap.nc"),
    plots_dir: PlotsOption = None,
    quiet: QuietOption = False,
    jerk: Annotated[tuple[float, float, float, float, float] | None, typer.Option(
        "--jerk", metavar="J1 J2 J3 J4 J5", parser=number(*PLAUSIBLE["max_jerk"][:2], "rad/s^3"),
        help="Jerk-limited cycles under these joint jerk limits (rad/s^3, theta1..beta), on "
        "curvature-continuous blends.")] = None,
    jerk_limited: Annotated[bool, typer.Option(
        "--jerk-limited", help="Jerk-limited cycles under the design's [drives] max_jerk.")]
    = False,
    allow_long: AllowLongOption = False,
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
        scale, unit = (1e3, "mm") if mm else (1.0, "m")
        z = cm.DEFAULT_Z if z is None else check_range("--z", z, -10.0, 10.0, unit, scale=scale)
        resolution = (cm.DEFAULT_RESOLUTION if resolution is None else
                      check_range("--resolution", resolution, *RESOLUTION_RANGE, unit, scale=scale))
        robot = load_robot(design)
        if robot.design.drives.max_jerk is None and jerk_limited:
            raise CliError(f"--jerk-limited: design {robot.design.name!r} sets no [drives] "
                           "max_jerk; give --jerk J1..J5")
        if jerk is not None:
            data = robot.design.to_dict()
            data["drives"]["max_jerk"] = [float(v) for v in jerk]
            robot = Robot(Design.from_dict(data))
        jerky = jerk is not None or jerk_limited
        solver = cm.jerk_cycle_times if jerky else cm.topp_cycle_times
        workdir = _prepare_output(out, plots_dir)
        _check_scheduler(scheduler)
        coarse = cm.CycleConfig.make(robot, z=z, resolution=max(resolution, 0.05))
        centres = math.prod(math.floor((c[-1] - c[0]) / resolution + 1e-9) + 1
                            for c in (coarse.cx, coarse.cy))
        workers_ = _workers(scheduler, workers)
        check_cost(f"the map at --resolution {resolution * scale:g} {unit} ({centres} centres)",
                   memory=centres * 1e4 + workers_ * WORKER_BYTES,
                   seconds=centres * (JERK_CENTRE_SECONDS if jerky else CENTRE_SECONDS) / workers_,
                   allow_long=allow_long, hint="use a coarser --resolution")
        config = cm.CycleConfig.make(robot, z=z, resolution=resolution)
        typer.echo(f"{len(config.cx)} x {len(config.cy)} centres at z = {config.cz * scale:.6g} "
                   f"{unit}", err=True)
        ds = _run_guarded(lambda: cm.cycle_map(robot.design, config, solver=solver,
                                               workdir=workdir, scheduler=scheduler,
                                               n_workers=workers, progress=not quiet),
                         "cyclemap")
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
