"""``hybrid5 calibrate``, ``hybrid5 calibration-poses`` and ``hybrid5 tolerance``: kinematic
calibration from tool-tip measurements, the poses to measure, and the propagation of
manufacturing tolerances to the tool tip.

``calibrate`` reads ``measurements.csv`` (commanded joints and measured tool tips, SI), fits the
identifiable as-built parameters (:func:`hybrid5.studies.calibration.run_calibration`), prints the
report and writes the calibrated design, which every command loads with ``--design``.
``tolerance`` runs the Monte Carlo and first-order analysis of a ``tolerances.toml``
(:func:`hybrid5.studies.tolerance.tolerance_map`) and writes a netCDF file.
"""

from __future__ import annotations

import shutil
from pathlib import Path
from typing import Annotated

import typer

from hybrid5.kinematics import Design
from hybrid5.kinematics.files import save_figure
from hybrid5.optim.calibration import DEFAULT_NOISE
from hybrid5.studies import calibration as cal
from hybrid5.studies import tolerance as tol
from hybrid5.studies import workspace as ws

from . import app
from .common import (
    CliError,
    DesignOption,
    Units,
    check_output_file,
    exit_on_error,
    help_text,
    load_robot,
    number,
    read_csv_table,
    working,
    write_atomic,
)
from .workspace import QuietOption, SchedulerOption, WorkersOption


def read_measurements(path: Path):
    """Commanded joints (N, 5) (rad) and measured tips (N, 3) (m) of a measurements CSV.

    Columns :data:`hybrid5.studies.calibration.MEASUREMENT_COLUMNS` by bare name or with the SI
    unit (``theta1_rad``, ``x_m``); ``#`` lines are metadata; a missing column, another unit
    (``x_mm``), a NaN or a short line is a :class:`CliError` naming the line and the column.
    """
    table = read_csv_table(path, cal.MEASUREMENT_COLUMNS, Units())
    return table[:, :5], table[:, 5:]


#: The parser of --noise: a tracker's one-sigma error (m), above 1 nm and below 1 m.
NOISE = number(1e-9, 1.0, "m")


@app.command(help=help_text(
    """Calibrate the as-built robot from tool-tip measurements.

    --in FILE: CSV with the commanded joints theta1, theta2, theta3, alpha, beta (rad) and the
    measured tool tip x, y, z (m) in the robot's base frame (headers theta1 or theta1_rad, x or
    x_m; '#' lines are metadata). Robust least squares of the identifiable parameters only, the
    others kept nominal; prints residuals before and after, estimates with standard errors,
    flagged outliers and a k-fold cross-validation. Writes the calibrated design (TOML with an
    as_built table) to --out. Exit 2 on bad input: missing columns, NaN, a pose the nominal
    robot cannot reach, fewer poses than identifiable parameters."""))
def calibrate(
    measurements: Annotated[Path, typer.Option("--in", metavar="FILE", help="measurements.csv")],
    out: Annotated[Path, typer.Option("--out", metavar="FILE", help="Calibrated design (TOML).")],
    design: DesignOption = "wu2017",
    noise: Annotated[float, typer.Option(parser=NOISE, help="Tracker noise, one sigma per "
                                         "coordinate (m, 1e-9 .. 1).")] = DEFAULT_NOISE,
    folds: Annotated[int, typer.Option(parser=number(None, 1000, integer=True),
                                       help="Cross-validation folds (>= 2, <= 1000).")] = 5,
    report: Annotated[Path | None, typer.Option(
        "--report", metavar="FILE", help="Also write the report to this text file.",
        show_default=False)] = None,
) -> None:
    with exit_on_error("calibrate"):
        check_output_file(out, "--out")
        if report is not None:
            check_output_file(report, "--report")
        nominal = load_robot(design).design
        joints, tips = read_measurements(measurements)
        with working(f"calibrate: fitting {len(joints)} poses and a {folds}-fold "
                     "cross-validation"):
            study = cal.run_calibration(nominal, joints, tips, noise=noise, folds=folds)
        data = study.calibration.design.to_dict()
        data["name"] = f"{nominal.name}-calibrated"
        Design.from_dict(data, source=str(out)).save(out)
        text = study.text() + f"calibrated design written to {out}\n"
        if report is not None:
            write_atomic(report, text)
        typer.echo(text, nl=False)


@app.command("calibration-poses", help=help_text(
    """Choose the poses to measure for a calibration.

    N poses chosen greedily (D-optimal: the largest determinant of the information matrix; or
    E-optimal: its largest smallest eigenvalue) from random reachable candidates. Writes them as
    a CSV of commanded joints (theta1_rad .. beta_rad, with '#' metadata lines) to --out, the
    measurements file of 'hybrid5 calibrate' once x, y, z are added, and prints the
    observability indices and the predicted held-out error against random poses."""))
def calibration_poses(
    n: Annotated[int, typer.Option("--n", parser=number(1, 10**5, integer=True),
                                   help="Poses to choose.")] = 60,
    out: Annotated[Path, typer.Option("--out", metavar="FILE", help="Output CSV.")
                   ] = Path("poses.csv"),
    design: DesignOption = "wu2017",
    criterion: Annotated[str, typer.Option(help="D or E.")] = "D",
    noise: Annotated[float, typer.Option(parser=NOISE, help="Tracker noise, one sigma per "
                                         "coordinate (m, 1e-9 .. 1).")] = DEFAULT_NOISE,
    candidates: Annotated[int, typer.Option(parser=number(1, 10**6, integer=True),
                                            help="Random candidate poses.")] = 1000,
    seed: Annotated[int, typer.Option(parser=number(0, 2**32 - 1, integer=True),
                                      help="Seed of the candidates.")] = 0,
) -> None:
    with exit_on_error("calibration-poses"):
        check_output_file(out, "--out")
        if not (noise > 0 and noise < 1):
            raise CliError(f"--noise = {noise!r}: must be in (0, 1) m")
        with working(f"calibration-poses: choosing {n} of {candidates} candidate poses"):
            plan = cal.plan_measurements(load_robot(design).design, n, criterion=criterion,
                                         noise=noise, candidates=candidates, seed=seed)
        write_atomic(out, plan.csv())
        typer.echo(f"{n} {criterion}-optimal poses written to {out}: O1 = {plan.o1:.4g}, "
                   f"O3 = {plan.o3:.4g}; predicted held-out RMS {plan.predicted_rms * 1e6:.3g} um "
                   f"({plan.random_predicted_rms * 1e6:.3g} um for {n} random poses)")


@app.command(help=help_text(
    """Propagate manufacturing tolerances to the tool-tip error over the workspace.

    --spec FILE: TOML with a tolerances table (half-widths per as_built key, m or rad),
    distribution (uniform or normal, tolerance = 3 sigma), samples, seed, chunk_samples and a grid
    table (x, y, z as min, max, count in m; alpha, beta in rad). Monte Carlo (exact) and
    first-order (Jacobian) 95th-percentile and RMS error per grid pose, the ranking of the
    tolerances, and the accuracy the design can claim; more draws than chunk_samples run in
    chunks on Dask."""))
def tolerance(
    spec: Annotated[Path, typer.Option("--spec", metavar="FILE", help="tolerances.toml")],
    out: Annotated[Path, typer.Option("--out", metavar="FILE", help="Output netCDF file.")
                   ] = Path("tol.nc"),
    design: DesignOption = "wu2017",
    plots_dir: Annotated[Path | None, typer.Option(
        "--plots", metavar="DIR", help="Also write the map and the ranking as PNG.",
        show_default=False)] = None,
    scheduler: SchedulerOption = None,
    workers: WorkersOption = None,
    quiet: QuietOption = False,
) -> None:
    with exit_on_error("tolerance"):
        check_output_file(out, "--out")
        if plots_dir is not None and not plots_dir.is_dir():
            raise CliError(f"--plots: folder {str(plots_dir)!r} does not exist")
        nominal = load_robot(design).design
        config = tol.ToleranceSpec.load(spec)
        workdir = out.with_name(out.name + ".chunks")
        ds = tol.tolerance_map(nominal, config, workdir=workdir, scheduler=scheduler,
                               n_workers=workers, progress=not quiet)
        ws.write_netcdf(ds, out)
        shutil.rmtree(workdir, ignore_errors=True)
        if plots_dir is not None:
            save_figure(tol.plot_map(ds).figure, plots_dir / "tolerance_map.png")
            save_figure(tol.plot_ranking(ds).figure, plots_dir / "tolerance_ranking.png")
        typer.echo(tol.describe(ds), nl=False)
