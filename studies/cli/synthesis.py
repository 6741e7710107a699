"""``hybrid5 synth``: dimensional synthesis for a prescribed cylinder of tool-tip positions.

All computing is :mod:`hybrid5.studies.synthesis` (and :mod:`hybrid5.optim.synthesis` below
it); this module parses options, prints the optimum and writes the files.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from hybrid5.kinematics import InvalidInputError
from hybrid5.optim.status import InfeasibleError, SolverError
from hybrid5.optim.synthesis import CYCLE_CHECK_GRIDPOINTS, CYCLE_GRIDPOINTS
from hybrid5.studies import sweep

from . import app
from .common import (
    AllowLongOption,
    CliError,
    JsonOption,
    check_cost,
    check_output_folder,
    check_range,
    exit_on_error,
    help_text,
    json_text,
    made_folder,
    number,
    output_path,
    parse_number,
    working,
    write_atomic,
)

#: Exit code of an infeasible problem (no design within the bounds meets the constraints).
EXIT_INFEASIBLE = 4
#: Exit code of a solver failure (iteration limit, numerical breakdown).
EXIT_SOLVER = 5

PROBLEMS = ("kinematic", "cycle")
#: Estimated single-core seconds per design of the brute-force sweep (docs/synthesis.md: 32^3
#: kinematic designs in 18 CPU s, 8^4 cycle designs in 136 CPU s), with a margin.
SWEEP_SECONDS = {"kinematic": 1e-3, "cycle": 0.05}


def _floats(text: str, what: str) -> tuple[float, ...]:
    return tuple(parse_number(v, what, 0.0, 10.0) for v in text.split(",") if v.strip())


def _check_inputs(problem: str, out, workspace, k_min: float, points: int, n_vary: int,
                  confirm_resolution: float, allow_long: bool) -> None:
    """Before any work: the output folder, the cylinder, the sweep and the confirming map."""
    check_output_folder(out, "--out")
    # 0 would admit singular postures, whose conditioning is NaN: the study has nothing to keep
    check_range("--k-min", k_min, 1e-3, 0.999)
    radius, height, _ = workspace
    check_range("--workspace RADIUS", radius, 1e-3, 10.0, "m")
    check_range("--workspace HEIGHT", height, 1e-3, 10.0, "m")
    if confirm_resolution != 0.0:
        res = check_range("--confirm-resolution", confirm_resolution, 1e-3, 1.0, "m")
        nodes = (2 * radius / res + 1) ** 2 * (height / res + 1)
        check_cost(f"the confirming map at --confirm-resolution {res:g} m ({nodes:.3g} nodes)",
                   memory=400.0 * nodes, seconds=2e-5 * nodes, allow_long=allow_long,
                   hint="use a coarser --confirm-resolution (or 0: skip)")
    designs = float(points) ** n_vary
    check_cost(f"the sweep of --points {points} over {n_vary} variables ({designs:.3g} designs)",
               memory=1e3 * designs, seconds=SWEEP_SECONDS[problem] * designs,
               allow_long=allow_long, hint="use fewer --points (0: no sweep)")


@app.command("synth", help=help_text(f"""
    Dimensional synthesis for the cylinder of tool-tip positions given by --workspace RADIUS
    HEIGHT ZTOP (m, axis on the robot's axis, alpha = 0): every point reachable within the drive
    range and the ball-joint cone with inverse condition number >= --k-min (CasADi/IPOPT).

    --problem kinematic (default): choose R-r, L1, L2 (and L3) for the smallest L1 + L2. The
    optimum is rechecked on a 4x denser sampling, compared with a brute-force sweep on Dask
    (--points values per variable, default 32) and a multi-start (--starts, default 8), a Pareto
    front of L1 + L2 against k_min is traced (--pareto k values) and a workspace map confirms
    the cylinder (--confirm-resolution). Writes DIR/design.toml, DIR/summary.json and
    DIR/synthesis.png.

    --problem cycle: choose among R-r, L1, L2, L3 and gear (the delta axes' gear ratio; default
    R-r,L1,L2,gear) for the shortest standard pick-and-place cycle (25/305/25 mm, time-optimal
    under the drives' torque and speed limits) averaged over two cycle centres in the cylinder,
    TOPP transcription and design in one NLP (--gridpoints per centre, default
    {CYCLE_GRIDPOINTS}). The optimum's cycle time is recomputed with the verified TOPP
    (--check-gridpoints), the kinematic constraints rechecked densely, and a brute-force sweep
    on Dask (--points, default 5) times every design with the verified TOPP; --pareto gives caps
    on L1 + L2 (m) for a front of cycle time against compactness. Writes DIR/design.toml,
    DIR/summary.json, DIR/cycle.png.

    Exit codes: 0 optimum found; 2 bad input (unknown variable, bounds, impossible workspace);
    4 infeasible problem (no design is written); 5 solver failure.
    """))
def synth(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", parser=output_path,
                                      help="Output folder (created).")],
    workspace: Annotated[tuple[float, float, float], typer.Option(
        "--workspace", metavar="RADIUS HEIGHT ZTOP", parser=number(-10.0, 10.0, "m"),
        help="Prescribed cylinder: radius, height, z of its top face (m).")] = (0.3, 0.2, -0.70),
    problem: Annotated[str, typer.Option("--problem", help="kinematic or cycle.")] = "kinematic",
    kmin: Annotated[float, typer.Option(
        "--k-min", parser=number(), help="Lowest inverse condition number (0 .. 1).")] = 0.3,
    kmin_alias: Annotated[float | None, typer.Option(
        "--kmin", parser=number(), hidden=True)] = None,
    vary: Annotated[str | None, typer.Option(
        "--vary", help="Design variables among R-r,L1,L2,L3 (and gear for cycle); default "
        "R-r,L1,L2 (kinematic), R-r,L1,L2,gear (cycle).")] = None,
    design: Annotated[str, typer.Option("--design", metavar="NAME|PATH",
                                        help="Base design (fixed values, start).")] = "wu2017",
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="ADDR", help="Dask scheduler address (default: a local cluster).")
    ] = None,
    points: Annotated[int | None, typer.Option(
        "--points", parser=number(0, 10**6, integer=True),
        help="Sweep values per variable (0: no sweep); default 32 (kinematic), 5 (cycle).")
    ] = None,
    starts: Annotated[int | None, typer.Option(
        "--starts", parser=number(0, 1000, integer=True),
        help="Multi-start runs (0: none); default 8 (kinematic), 0 (cycle).")] = None,
    pareto: Annotated[str | None, typer.Option(
        "--pareto", help="Comma-separated: k_min values (kinematic, default "
        "0.15,0.2,0.25,0.3,0.35,0.4,0.5) or L1 + L2 caps in m (cycle, default none); empty: "
        "none.")] = None,
    confirm_resolution: Annotated[float, typer.Option(
        "--confirm-resolution", parser=number(0.0, 1.0, "m"),
        help="Kinematic: grid spacing (m) of the confirming workspace map (0: skip).")] = 0.02,
    gridpoints: Annotated[int, typer.Option(
        "--gridpoints", parser=number(10, 10**4, integer=True),
        help="Cycle: NLP gridpoints per centre (10 .. 10000).")] = CYCLE_GRIDPOINTS,
    check_gridpoints: Annotated[int, typer.Option(
        "--check-gridpoints", parser=number(10, 10**5, integer=True),
        help="Cycle: gridpoints of the verified TOPP recheck (10 .. 100000).")
    ] = CYCLE_CHECK_GRIDPOINTS,
    as_json: JsonOption = False,
    allow_long: AllowLongOption = False,
) -> None:
    from hybrid5.studies import synthesis as study

    with exit_on_error("synth"):
        if problem not in PROBLEMS:
            raise CliError(f"--problem = {problem!r}: expected one of {list(PROBLEMS)}")
        if kmin_alias is not None:  # the former spelling, kept working
            kmin = kmin_alias
        cycle = problem == "cycle"
        names = vary if vary is not None else ("R-r,L1,L2,gear" if cycle else "R-r,L1,L2")
        names = tuple(v.strip() for v in names.split(",") if v.strip())
        if cycle:
            config = study.CycleStudyConfig(
                design=design, workspace=tuple(workspace), k_min=kmin, vary=names,
                points=5 if points is None else points, starts=0 if starts is None else starts,
                pareto=_floats(pareto or "", "--pareto"), n_gridpoints=gridpoints,
                check_gridpoints=check_gridpoints)
        else:
            config = study.StudyConfig(
                design=design, workspace=tuple(workspace), k_min=kmin, vary=names,
                points=32 if points is None else points, starts=8 if starts is None else starts,
                pareto=_floats("0.15,0.2,0.25,0.3,0.35,0.4,0.5" if pareto is None else pareto,
                               "--pareto"),
                confirm_resolution=confirm_resolution)
        pb = config.problem()  # validates everything before any work
        if scheduler is not None:
            try:
                sweep.check_scheduler_address(scheduler)
            except InvalidInputError as err:
                raise CliError(f"--scheduler: {err}") from None
        _check_inputs(problem, out, workspace, kmin, config.points, len(pb.vary),
                      0.0 if cycle else confirm_resolution, allow_long)
        with made_folder(out):  # a failed run leaves no new empty folder (chunks stay)
            result = _run(study, config, out, scheduler, cycle, problem, pb)
        paths = study.write_outputs(result, pb, out, write=write_atomic)
        if as_json:
            typer.echo(json_text(json.loads(paths["summary"].read_text())))
            return
        (_print_cycle if cycle else _print_kinematic)(result, pb, kmin)
        typer.echo(f"wrote {', '.join(str(p) for p in paths.values())}")


def _run(study, config, out, scheduler, cycle: bool, problem: str, pb):
    """The study's solve, its failures as :class:`CliError` with their exit codes."""
    try:
        with working(f"{problem} synthesis of {', '.join(pb.vary)} from design "
                     f"{config.design!r}"):
            if cycle:
                return study.run_cycle_study(config, out, scheduler=scheduler)
            return study.run_study(config, out, scheduler=scheduler)
    except InfeasibleError as err:
        raise CliError(f"infeasible: {err}", EXIT_INFEASIBLE) from None
    except SolverError as err:
        raise CliError(f"solver failure ({err.status.value}): {err}", EXIT_SOLVER) from None
    except sweep.SweepError as err:  # e.g. no scheduler answers at --scheduler
        raise CliError(str(err)) from None


def _print_kinematic(result, pb, kmin) -> None:
    """The optimum of a :class:`~hybrid5.studies.synthesis.KinematicStudy`, its checks."""
    opt, base = result.optimum, result.base_design
    values = ", ".join(f"{k} = {opt.values[k]:.6f} m" for k in pb.vary)
    typer.echo(f"optimum ({opt.status}): L1 + L2 = {opt.objective:.6f} m "
               f"({base.name}: {base.objective:.6f} m)")
    typer.echo(f"  {values}")
    typer.echo(f"  smallest inverse condition {opt.min_condition:.6f} (k_min = {kmin}); "
               f"binding: {', '.join(opt.active) or 'none'}")
    _print_prices(opt.multipliers)
    _print_recheck(result.recheck)
    sw = result.sweep
    if sw is not None and sw.best is not None:
        typer.echo(f"  sweep best of {sw.n_designs} designs: {sw.best.objective:.6f} m; "
                   f"IPOPT {result.ipopt_seconds:.3g} s vs sweep {sw.cpu_seconds:.3g} "
                   f"CPU s ({result.versus_sweep.speedup_cpu:.1f}x)")
    wc = result.workspace_confirmation
    if wc is not None:
        typer.echo(f"  workspace map confirms the cylinder: {wc.confirmed} "
                   f"({wc.n_nodes_inside} nodes)")


def _print_prices(multipliers) -> None:
    """The active bounds and constraints with their prices (IPOPT's multipliers)."""
    lines = multipliers.lines() if multipliers is not None else []
    bounds = [p.name for p in multipliers.active if p.kind == "bound"] if multipliers else []
    typer.echo(f"  active bounds: {', '.join(bounds) or 'none (the optimum is interior to the box)'}")
    typer.echo("  active bounds and constraints, with their price (IPOPT's multipliers):")
    for line in lines or ["none"]:
        typer.echo(f"    {line}")


def _print_recheck(rc) -> None:
    typer.echo(f"  dense recheck ({rc.n_points} points): "
               f"{'passed' if rc.passed else 'FAILED: ' + rc.worst}")


def _print_cycle(result, pb, kmin) -> None:
    """The optimum of a :class:`~hybrid5.studies.synthesis.CycleStudy`, its checks."""
    opt, base, check = result.optimum, result.base_design, result.check
    values = ", ".join(f"{k} = {opt.values[k]:.6g}" + ("" if k == "gear" else " m")
                       for k in pb.vary)
    typer.echo(f"optimum ({opt.status}): cycle time {check.fine.cycle_time:.6f} s "
               f"(verified TOPP, {base.name}: {base.cycle_time:.6f} s, "
               f"{100 * result.gain_over_base:.1f} % faster); NLP {opt.cycle_time:.6f} s "
               f"({100 * check.nlp_vs_fine:+.2f} % against the fine grid)")
    typer.echo(f"  {values}")
    limits = ", ".join(f"{k} ({n} intervals)" for k, n in opt.binding.items())
    typer.echo(f"  binding limits: {limits or 'none'}")
    typer.echo(f"  binding constraints: {', '.join(opt.active) or 'none'}; smallest inverse "
               f"condition {opt.min_condition:.6f} (k_min = {kmin})")
    _print_prices(opt.multipliers)
    _print_recheck(result.recheck)
    sw, versus = result.sweep, result.versus_sweep
    if sw is not None and sw.best is not None:
        typer.echo(f"  sweep best of {sw.n_designs} designs: {sw.best.cycle_time:.6f} s; "
                   f"optimum timed alike {versus.ipopt_evaluated_like_sweep:.6f} s; IPOPT "
                   f"{result.ipopt_seconds:.3g} s vs sweep {sw.cpu_seconds:.3g} CPU s "
                   f"({versus.speedup_cpu:.1f}x)")
