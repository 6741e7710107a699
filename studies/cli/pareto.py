"""``hybrid5 pareto``: the co-design's Pareto front (:mod:`hybrid5.studies.pareto`).

This module parses options, prints the front and writes the files.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from . import app
from .common import (
    CliError,
    JsonOption,
    exit_on_error,
    help_text,
    json_text,
    made_folder,
    working,
    write_atomic,
)


@app.command("pareto", help=help_text("""
    Pareto front of the standard-cycle co-design: cycle time (s, min) against one or two of
    workspace_radius (the prescribed cylinder's radius, m, max; the default), length (L1 + L2,
    m, min), motor_torque (the arm motors' motor-side peak torque, N m, min) and
    first_frequency (the lowest first natural frequency on the cylinder, Hz, max), e.g.
    --objectives cycle_time,workspace_radius,motor_torque. The epsilon-constraint sweep of the
    cycle NLP (IPOPT, each level warm-started from its neighbour, chains on Dask) over --levels
    (and --levels2 for the third objective: one row of chains per level of the second), its
    designs re-timed by
    the verified TOPP, cross-checked by NSGA-II (--population, --generations; 0 generations:
    none) on the same Dask cluster, seeded with the front's anchors, timed on --population-
    gridpoints and its final feasible designs re-timed like the front. --f-min HZ: every front
    and population design's first natural frequency >= HZ on every sample of its cylinder.

    Writes DIR/designs/front-NN.toml (each front design, loadable with --design),
    DIR/front.csv, DIR/front.nc, DIR/population.csv, DIR/summary.json and DIR/pareto.png.
    Exit codes: 0 front found; 2 bad input; 4 no level solved.
    """))
def pareto(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="Output folder (created).")],
    objectives: Annotated[str, typer.Option(
        "--objectives", help="cycle_time then one or two of workspace_radius, length, "
        "motor_torque, first_frequency.")] = "cycle_time,workspace_radius",
    levels: Annotated[str | None, typer.Option(
        "--levels", metavar="LO:HI:N|V1,V2,...",
        help="Levels of the second objective (its unit): N values from LO to HI, or a list; "
        "default 36 radii 0.16..0.60 m, 32 caps 0.85..1.25 m, 21 torques 1..6 N m, 7 "
        "frequencies 24..30 Hz (coarser with three objectives, pareto.md).")] = None,
    levels2: Annotated[str | None, typer.Option(
        "--levels2", metavar="LO:HI:N|V1,V2,...",
        help="Levels of the third objective (three objectives only).")] = None,
    workspace: Annotated[tuple[float, float, float], typer.Option(
        "--workspace", metavar="RADIUS HEIGHT ZTOP",
        help="Seed cylinder (m): its height and top face are kept, its radius is the seed "
        "level.")] = (0.3, 0.2, -0.70),
    kmin: Annotated[float, typer.Option("--kmin", help="Lowest inverse condition number.")] = 0.3,
    vary: Annotated[str, typer.Option("--vary", help="Design variables.")] = "R-r,L1,L2,gear",
    design: Annotated[str, typer.Option("--design", metavar="NAME|PATH",
                                        help="Base design.")] = "wu2017",
    gridpoints: Annotated[int, typer.Option("--gridpoints",
                                            help="NLP gridpoints per centre.")] = 40,
    population: Annotated[int, typer.Option("--population", help="NSGA-II population.")] = 32,
    generations: Annotated[int, typer.Option(
        "--generations", help="NSGA-II generations (0: no cross-check).")] = 6,
    population_gridpoints: Annotated[int, typer.Option(
        "--population-gridpoints", help="Verified-TOPP gridpoints inside NSGA-II's loop.")] = 60,
    f_min: Annotated[float | None, typer.Option(
        "--f-min", metavar="HZ", help="Lowest first natural frequency of every design (Hz).")
    ] = None,
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="ADDR", help="Dask scheduler (default: a local cluster).")] = None,
    workers: Annotated[int, typer.Option("--workers", help="Local Dask workers.")] = 2,
    as_json: JsonOption = False,
) -> None:
    from hybrid5.studies import pareto as ps

    with exit_on_error("pareto"):
        config = ps.ParetoConfig(
            objectives=tuple(v.strip() for v in objectives.split(",") if v.strip()),
            design=design, workspace=tuple(workspace), k_min=kmin,
            vary=tuple(v.strip() for v in vary.split(",") if v.strip()),
            levels=None if levels is None else _levels(levels, "--levels"),
            levels2=None if levels2 is None else _levels(levels2, "--levels2"),
            n_gridpoints=gridpoints,
            population=population, generations=generations,
            population_gridpoints=population_gridpoints, min_frequency=f_min)
        config.problem()  # validates the problem before any work
        with made_folder(out):
            study = ps.run_pareto(config, scheduler=scheduler, n_workers=workers,
                                  progress=working)
            if not study.front:
                raise CliError("no level of the front was solved: "
                               + "; ".join(f"{p.level:g}: {p.status}" for p in study.levels), 4)
            paths = ps.write_pareto(study, out, write=write_atomic)
        if as_json:
            typer.echo(json_text(json.loads(paths["summary"].read_text())))
            return
        _print(study)
        typer.echo(f"wrote {', '.join(str(p) for p in paths.values())} and "
                   f"{len(study.front)} designs in {out / 'designs'}")


def _levels(text: str, option: str) -> tuple[float, ...]:
    import numpy as np

    try:
        if ":" in text:
            lo, hi, n = text.split(":")
            return tuple(np.linspace(float(lo), float(hi), int(n)).tolist())
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise CliError(f"{option} = {text!r}: expected LO:HI:N or comma-separated numbers") \
            from None


def _print(study) -> None:
    cfg = study.config
    failed = [p for p in study.levels if not p.success]
    typer.echo(f"front: {len(study.front)} non-dominated designs of {len(study.levels)} levels "
               f"({len(failed)} failed) in {study.ipopt_seconds:.1f} s (chains on Dask)")
    typer.echo("  " + "  ".join(f"{n:>16}" for n in cfg.imposed)
               + "  NLP time (s)  verified (s)  active")
    for p, t in zip(study.front, study.front_timed, strict=True):
        typer.echo("  " + "  ".join(f"{p.objective(n):16.4f}" for n in cfg.imposed)
                   + f"  {p.cycle_time:12.6f}  {t:12.6f}  {', '.join(p.active[:4])}")
    for p in failed:
        typer.echo(f"  level {p.imposed}: {p.status}")
    seed = study.seed_point
    typer.echo(f"  seed {seed['design']} at "
               + ", ".join(f"{n} {v:g}" for n, v in seed["levels"].items())
               + f": {seed['cycle_time']:.6f} s")
    if study.passed is not None:
        gap = study.gap_summary()
        typer.echo(f"  NSGA-II: {study.n_evaluations} designs in {study.population_seconds:.1f} s, "
                   f"{int(study.population['feasible'].sum())} feasible at the end; largest "
                   f"domination of an IPOPT point {100 * float(max(study.margin)):+.3f} % "
                   f"(tolerance {100 * cfg.tolerance:g} %): "
                   f"{'passed' if study.passed else 'FAILED'}")
        typer.echo(f"  population above the front: median {100 * gap['median_all']:+.2f} % "
                   f"({gap['n_all']} feasible), median {100 * gap['median_unseeded']:+.2f} % "
                   f"over the {gap['n_unseeded']} not copied from the front")
