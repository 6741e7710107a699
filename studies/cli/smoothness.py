"""``hybrid5 smoothness``: the price of smoothness on the standard cycle.

The study is :func:`hybrid5.studies.smoothness.run_smoothness` (cycle time and picks per minute
of the standard move against the jerk limit, with the torque-only references); this module only
checks the options, prints the table and writes the files. Every option and both output paths
are checked before any solve, so that a bad value costs nothing and writes nothing.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from hybrid5.kinematics.files import atomic_path, save_figure
from hybrid5.optim.paths import CYCLE_CENTRE, JointPath, standard_cycle
from hybrid5.optim.status import InfeasibleError, SolverError
from hybrid5.studies import smoothness as sm

from . import app
from .common import (
    EXIT_OK,
    EXIT_UNREACHABLE,
    AllowLongOption,
    CliError,
    DesignOption,
    check_cost,
    check_output_file,
    check_output_folder,
    exit_on_error,
    help_text,
    load_robot,
    number,
    output_path,
    parse_number,
    working,
)
from .topp import EXIT_INFEASIBLE, EXIT_SOLVER

#: Files written into ``--plots DIR``.
PLOT_NAMES = ("smoothness_price.png", "smoothness_profiles.png")

#: Plausible range of a --jerk-scales factor.
SCALE_RANGE = (1e-4, 1e4)
#: Estimated cost of one gridpoint of one jerk-limited solve: seconds (docs/cli.md: eight
#: factors on 200 gridpoints take about 16 s) and peak bytes of the NLP (IPOPT's sparse
#: factorisation of a banded KKT system).
GRIDPOINT_SECONDS, GRIDPOINT_BYTES = 0.01, 2e5

SMOOTHNESS_EXIT_HELP = (
    "Exit codes: 0 success; 2 bad input (an option's value, the design, an output path; nothing "
    "is written); 3 the cycle leaves the workspace; 4 no motion satisfies the limits; 5 solver "
    "failure."
)


def parse_scales(texts: list[str] | None) -> tuple[float, ...]:
    """The ``--jerk-scales`` factors: comma- or space-separated, the option may be repeated;
    each finite and within :data:`SCALE_RANGE`, none twice. Default
    :data:`~hybrid5.studies.smoothness.DEFAULT_JERK_SCALES`."""
    if not texts:
        return sm.DEFAULT_JERK_SCALES
    items = [t for text in texts for t in text.replace(",", " ").split()]
    if not items:
        raise CliError(f"--jerk-scales {' '.join(map(repr, texts))}: no factor given")
    scales = []
    for item in items:
        k = parse_number(item, "--jerk-scales factor", *SCALE_RANGE)
        if k in scales:
            raise CliError(f"--jerk-scales factor = {item!r}: given twice")
        scales.append(k)
    return tuple(scales)


def table_text(runs: sm.SmoothnessRuns) -> str:
    """The printed table: jerk limit (drive arms), one way, cycle with dwells, picks/min."""
    ds = runs.dataset
    dwell = float(ds.attrs["dwell_s"])
    header = ("motion", "jerk limit (rad/s^3)", "one way (ms)",
              f"cycle, {1e3 * dwell:g} ms dwells (ms)", "picks/min")
    rows = []
    for name, res in (("torque only, arc blends", runs.torque_only_arc),
                      ("torque only, smooth blends", runs.torque_only_smooth)):
        cycle, picks = sm.pick_rate(res.duration, dwell)
        rows.append((name, "-", f"{1e3 * res.duration:.1f}", f"{1e3 * cycle:.1f}", f"{picks:.1f}"))
    for k in ds["jerk_scale"].values:
        row = ds.sel(jerk_scale=k)
        verified = "" if bool(row["verified"]) else " (not verified)"
        rows.append((f"jerk-limited, k = {k:g}{verified}",
                     f"{float(row['joint_jerk_limit'].sel(joint='theta1')):g}",
                     f"{1e3 * float(row['one_way']):.1f}", f"{1e3 * float(row['cycle_time']):.1f}",
                     f"{float(row['picks_per_minute']):.1f}"))
    widths = [max(len(r[j]) for r in (header, *rows)) for j in range(len(header))]
    lines = ["  ".join(c.ljust(w) if j == 0 else c.rjust(w)
                       for j, (c, w) in enumerate(zip(r, widths, strict=True)))
             for r in (header, *rows)]
    return "\n".join([lines[0], "-" * len(lines[0]), *lines[1:]])


def profile_scale(scales) -> float:
    """The factor whose motion the profile figure shows: the design's own limit (k = 1) when
    it was run, else the factor nearest to it (in ratio)."""
    return min(scales, key=lambda k: (abs(math.log(k)), -k))


def smoothness(
    design: DesignOption = "wu2017",
    center: Annotated[tuple[float, float, float] | None, typer.Option(
        "--center", metavar="X Y Z", parser=number(-10.0, 10.0, "m"),
        help="Cycle centre at the tool tip (m); default 0 0 -0.85.", show_default=False)] = None,
    jerk_scales: Annotated[list[str] | None, typer.Option(
        "--jerk-scales", metavar="K[,K...]",
        help="Factors k of the design's [drives] max_jerk (J = k max_jerk, each > 0), "
        "comma-separated or the option repeated; default "
        f"{','.join(f'{k:g}' for k in sm.DEFAULT_JERK_SCALES)}.", show_default=False)] = None,
    dwell: Annotated[float, typer.Option(
        "--dwell", metavar="S", parser=number(0.0, 3600.0, "s"),
        help="Dwell at pick and at place (s, 0 .. 3600).")] = sm.DEFAULT_DWELL,
    gridpoints: Annotated[int, typer.Option(
        "--gridpoints", metavar="N", parser=number(20, 10**6, integer=True),
        help="Uniform gridpoints of each jerk-limited solve (>= 20).")] = 200,
    out: Annotated[Path, typer.Option(
        "--out", metavar="FILE.nc", parser=output_path,
        help="netCDF file of the study.")] = Path("smoothness.nc"),
    plots_dir: Annotated[Path | None, typer.Option(
        "--plots", metavar="DIR", parser=output_path,
        help=f"Also write {' and '.join(PLOT_NAMES)} here.", show_default=False)] = None,
    allow_long: AllowLongOption = False,
) -> None:
    with exit_on_error("smoothness"):
        code = run_smoothness_command(design=design, center=center, jerk_scales=jerk_scales,
                                      dwell=dwell, gridpoints=gridpoints, out=out,
                                      plots_dir=plots_dir, allow_long=allow_long)
    raise typer.Exit(code)


smoothness.__doc__ = help_text(f"""
    The price of smoothness: the standard 25/305/25 mm pick-and-place move A -> B timed
    torque-only (TOPP-RA, on circular and on curvature-continuous blends) and jerk-limited on
    the curvature-continuous blends under J = k max_jerk for each factor k of --jerk-scales.

    Prints, per motion, the drive-arm jerk limit, the one-way time, the cycle (round trip with
    a dwell at pick and at place: 2 T + 2 dwell) and the picks per minute (60 / cycle); writes
    the study as netCDF (--out, atomically) and, with --plots DIR, the price and profile figures
    as PNG. Every option and both output paths are checked before any solve.

    {SMOOTHNESS_EXIT_HELP}
""")
app.command("smoothness", help=smoothness.__doc__)(smoothness)


def run_smoothness_command(*, design: str, center, jerk_scales: list[str] | None, dwell: float,
                           gridpoints: int, out: Path, plots_dir: Path | None,
                           allow_long: bool = False) -> int:
    """The command's work; returns the exit code (errors raise :class:`CliError`)."""
    robot = load_robot(design)
    if robot.design.drives.max_jerk is None:
        raise CliError(f"--design {design!r}: [drives] max_jerk is not set; the study scales it")
    centre = CYCLE_CENTRE if center is None else tuple(center)  # numbers: checked by typer
    scales = parse_scales(jerk_scales)
    config = sm.SmoothnessConfig(centre=centre, jerk_scales=scales, dwell=dwell,
                                 n_gridpoints=gridpoints)
    check_output_file(out, "--out", suffix=".nc")
    if plots_dir is not None:
        check_output_folder(plots_dir, "--plots")
    check_cost(f"{len(scales)} jerk-limited solve(s) on {gridpoints} gridpoints",
               memory=gridpoints * GRIDPOINT_BYTES,
               seconds=len(scales) * gridpoints * GRIDPOINT_SECONDS, allow_long=allow_long,
               hint="use fewer --gridpoints or --jerk-scales")
    try:
        for blend in ("arc", "smooth"):  # cheap: the closed-form IK along the path
            JointPath(robot, standard_cycle(config.centre, blend=blend))
    except InfeasibleError as err:
        raise CliError(f"--center {' '.join(f'{v:g}' for v in config.centre)}: {err}",
                       EXIT_UNREACHABLE) from None
    try:
        runs = sm.run_smoothness(robot.design, config, progress=working)
    except InfeasibleError as err:
        code = EXIT_UNREACHABLE if err.which.startswith("workspace") else EXIT_INFEASIBLE
        raise CliError(str(err), code) from None
    except SolverError as err:
        raise CliError(str(err), EXIT_SOLVER) from None
    figures = {}
    if plots_dir is not None:
        k = profile_scale(config.jerk_scales)
        label = "max_jerk" if k == 1.0 else f"{k:g} max_jerk"
        figures = {PLOT_NAMES[0]: sm.plot_price(runs.dataset),
                   PLOT_NAMES[1]: sm.plot_profiles(
                       runs.torque_only_arc, runs.jerk_limited[k],
                       titles=("torque only (TOPP-RA), arc blends",
                               f"jerk-limited at {label}, smooth blends"),
                       suptitle=f"Standard cycle A -> B at ({', '.join(f'{v:g}' for v in config.centre)})"
                                f" m, design {robot.design.name}: torques and jerks")}
    typer.echo(table_text(runs))
    with atomic_path(out) as tmp:
        runs.dataset.to_netcdf(tmp)
    written = [str(out)]
    if figures:
        plots_dir.mkdir(exist_ok=True)
        written += [str(save_figure(fig, plots_dir / name, dpi=110)) for name, fig in figures.items()]
    unverified = np.count_nonzero(~runs.dataset["verified"].values)
    if unverified:
        typer.echo(f"warning: {unverified} jerk-limited motion(s) did not pass the check between "
                   "gridpoints (marked in the table)", err=True)
    typer.echo(f"wrote {', '.join(written)}", err=True)
    return EXIT_OK
