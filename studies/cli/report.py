"""``hybrid5 report``: run every study and write figures, data and ``report.md``."""

from __future__ import annotations

import time
from pathlib import Path
from typing import Annotated

import typer
from rich.console import Console
from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

from hybrid5.optim.status import SolverError
from hybrid5.studies.report import SECTIONS, ReportConfig, run_report, write_report

from . import app
from .common import CliError, DesignOption, check_output_folder, exit_on_error, output_path
from .topp import EXIT_SOLVER


def parse_sections(only: str | None) -> tuple[str, ...] | None:
    """``--only``: comma-separated section keys of :data:`SECTIONS`, at least one, none twice."""
    if only is None:
        return None
    keys = tuple(k.strip() for k in only.split(",") if k.strip())
    if not keys:
        raise CliError(f"--only {only!r}: no section given; sections are {', '.join(SECTIONS)}")
    unknown = [k for k in keys if k not in SECTIONS]
    if unknown:
        raise CliError(f"--only: unknown section(s) {', '.join(unknown)}; sections are "
                       f"{', '.join(SECTIONS)}")
    if len(set(keys)) != len(keys):
        raise CliError(f"--only {only!r}: a section is given twice")
    return keys


@app.command("report")
def report(
    out: Annotated[Path, typer.Option("--out", parser=output_path,
                                      help="Folder for report.md, figures and data.")]
    = Path("results"),
    quick: Annotated[bool, typer.Option(
        "--quick", help="Coarse grids and short runs (about 35 s to a minute on a shared "
        "2-core machine; the full run takes several minutes).")] = False,
    design: DesignOption = "wu2017",
    only: Annotated[str | None, typer.Option(
        "--only", help=f"Comma-separated sections to run, of: {', '.join(SECTIONS)}.")] = None,
) -> None:
    """Run the studies (the seed paper redone, the time-optimal standard cycle, the price of
    smoothness, the dynamics model check, workspace and cycle-time maps, free-path motion,
    synthesis) and write
    ``OUT/report.md`` with its figures (PNG), data (netCDF, CSV, JSON) and ``summary.json``.

    Progress: one line per section on stderr (on a terminal, a spinner with the section's
    elapsed time while it runs).

    Exit codes: 0 success; 2 bad input (unknown design or section, an output folder that
    cannot be written; checked before any study runs, nothing is written); 5 a study's solver
    failed (the section and the solver are named; nothing is written).
    """
    console = Console(stderr=True, highlight=False)
    with exit_on_error("report"):
        keys = parse_sections(only)
        check_output_folder(out, "--out")
        config = ReportConfig(design=design, quick=quick)
        started: dict[str, float] = {}
        bar = Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                       console=console, transient=True, disable=not console.is_terminal)
        tasks: dict[str, int] = {}

        def progress(key: str, state: str) -> None:
            if state == "start":
                started[key] = time.perf_counter()
                n = len(started)
                total = len(keys or SECTIONS)
                console.print(f"[bold]{key}[/bold] ({n}/{total}): running ...")
                tasks[key] = bar.add_task(f"{key} ({n}/{total})", total=None)
            else:
                bar.remove_task(tasks[key])
                console.print(f"[bold]{key}[/bold]: done in {time.perf_counter() - started[key]:.1f} s")

        try:
            with bar:
                result = run_report(config, on_section=progress, only=keys)
        except SolverError as err:
            section = next(reversed(started), "?")
            notes = "".join(f"; {n}" for n in getattr(err, "__notes__", ()))
            raise CliError(f"section {section}: {err}{notes}", EXIT_SOLVER) from None
        path = write_report(result, out)
    console.print(f"report written to {path} ({result.seconds:.1f} s)")
