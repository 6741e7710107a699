"""``hybrid5 synth``: dimensional synthesis for a prescribed cylinder of tool-tip positions.

All computing is :mod:`hybrid5.studies.synthesis` (and :mod:`hybrid5.optim.synthesis` below
it); this module parses options, prints the optimum and writes the files.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from hybrid5.optim.status import InfeasibleError, SolverError

from . import app
from ._common import CliError, JsonOption, exit_on_error, help_text, json_text, write_atomic

#: Exit code of an infeasible problem (no design within the bounds meets the constraints).
EXIT_INFEASIBLE = 4
#: Exit code of a solver failure (iteration limit, numerical breakdown).
EXIT_SOLVER = 5

PROBLEMS = ("kinematic", "cycle")


def _floats(text: str, what: str) -> tuple[float, ...]:
    try:
        return tuple(float(v) for v in text.split(",") if v.strip())
    except ValueError:
        raise CliError(f"{what} = {text!r}: expected comma-separated numbers") from None


@app.command("synth", help=help_text("""
    Dimensional synthesis: choose R-r, L1, L2 (and L3) so that the cylinder of tool-tip
    positions given by --workspace RADIUS HEIGHT ZTOP (m, axis on the robot's axis, alpha = 0)
    is reachable within the drive range and the ball-joint cone with inverse condition number
    >= --kmin everywhere, at the smallest L1 + L2 (CasADi/IPOPT).

    The optimum is rechecked on a 4x denser sampling, compared with a brute-force sweep on Dask
    (--points values per variable) and with a multi-start (--starts), a Pareto front of L1 + L2
    against k_min is traced (--pareto), and a workspace map of the written design confirms the
    cylinder (--confirm-resolution).

    Writes DIR/design.toml (a full design, readable by every command), DIR/summary.json
    (objective, constraints at the optimum, solver status and times, the sweep's best) and
    DIR/synthesis.png. Exit codes: 0 optimum found; 2 bad input (unknown variable, bounds,
    impossible workspace); 4 infeasible problem (no design is written); 5 solver failure.
    """))
def synth(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", help="Output folder (created).")],
    workspace: Annotated[tuple[float, float, float], typer.Option(
        "--workspace", metavar="RADIUS HEIGHT ZTOP",
        help="Prescribed cylinder: radius, height, z of its top face (m).")] = (0.3, 0.2, -0.70),
    problem: Annotated[str, typer.Option("--problem", help="kinematic or cycle.")] = "kinematic",
    kmin: Annotated[float, typer.Option("--kmin", help="Lowest inverse condition number.")] = 0.3,
    vary: Annotated[str, typer.Option("--vary", help="Design variables among R-r,L1,L2,L3.")
                    ] = "R-r,L1,L2",
    design: Annotated[str, typer.Option("--design", metavar="NAME|PATH",
                                        help="Base design (fixed values, start).")] = "wu2017",
    scheduler: Annotated[str | None, typer.Option(
        "--scheduler", metavar="ADDR", help="Dask scheduler address (default: a local cluster).")
    ] = None,
    points: Annotated[int, typer.Option("--points", help="Sweep values per variable (0: no sweep).")
                      ] = 32,
    starts: Annotated[int, typer.Option("--starts", help="Multi-start runs (0: none).")] = 8,
    pareto: Annotated[str, typer.Option("--pareto", help="k_min values of the Pareto front, "
                                        "comma-separated (empty: none).")
                      ] = "0.15,0.2,0.25,0.3,0.35,0.4,0.5",
    confirm_resolution: Annotated[float, typer.Option(
        "--confirm-resolution", help="Grid spacing (m) of the confirming workspace map (0: skip).")
    ] = 0.02,
    as_json: JsonOption = False,
) -> None:
    from hybrid5.studies import synthesis as study

    with exit_on_error("synth"):
        if problem not in PROBLEMS:
            raise CliError(f"--problem = {problem!r}: expected one of {list(PROBLEMS)}")
        if problem == "cycle":
            raise CliError("--problem cycle: the co-design problem (TOPP and design in one NLP) "
                           "is not implemented yet; see docs/synthesis.md")
        config = study.StudyConfig(design=design, workspace=tuple(workspace), k_min=kmin,
                                   vary=tuple(v.strip() for v in vary.split(",") if v.strip()),
                                   points=points, starts=starts,
                                   pareto=_floats(pareto, "--pareto"),
                                   confirm_resolution=confirm_resolution)
        pb = config.problem()  # validates everything before any work
        out.mkdir(parents=True, exist_ok=True)
        try:
            result = study.run_study(config, out, scheduler=scheduler)
        except InfeasibleError as err:
            raise CliError(f"infeasible: {err}", EXIT_INFEASIBLE) from None
        except SolverError as err:
            raise CliError(f"solver failure ({err.status.value}): {err}", EXIT_SOLVER) from None
        paths = study.write_outputs(result, pb, out, write=write_atomic)
        summary = result["summary"]
        if as_json:
            typer.echo(json_text(json.loads(paths["summary"].read_text())))
            return
        opt = summary["optimum"]
        values = ", ".join(f"{k} = {opt['values'][k]:.6f} m" for k in pb.vary)
        typer.echo(f"optimum ({opt['status']}): L1 + L2 = {opt['objective']:.6f} m "
                   f"({summary['base_design']['name']}: {summary['base_design']['objective']:.6f} m)")
        typer.echo(f"  {values}")
        typer.echo(f"  smallest inverse condition {opt['min_condition']:.6f} (k_min = {kmin}); "
                   f"binding: {', '.join(opt['active']) or 'none'}")
        rc = summary["recheck"]
        typer.echo(f"  dense recheck ({rc['n_points']} points): "
                   f"{'passed' if rc['passed'] else 'FAILED: ' + rc['worst']}")
        if "sweep" in summary and "best" in summary["sweep"]:
            sw = summary["sweep"]
            typer.echo(f"  sweep best of {sw['n_designs']} designs: {sw['best']['objective']:.6f} m; "
                       f"IPOPT {summary['ipopt_seconds']:.3g} s vs sweep {sw['cpu_seconds']:.3g} "
                       f"CPU s ({sw['speedup_cpu']:.1f}x)")
        if "workspace_confirmation" in summary:
            wc = summary["workspace_confirmation"]
            typer.echo(f"  workspace map confirms the cylinder: {wc['confirmed']} "
                       f"({wc['n_nodes_inside']} nodes)")
        typer.echo(f"wrote {', '.join(str(p) for p in paths.values())}")
