"""``hybrid5 codegen``: stand-alone C code of a design's kinematics and dynamics."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from hybrid5.kinematics.codegen import FUNCTIONS, check_output_folder, export

from . import app
from .common import EXIT_CODES_HELP, DesignOption, exit_on_error, help_text, load_robot


def codegen(
    out: Annotated[Path, typer.Option("--out", metavar="DIR", show_default=False,
                                      help="A fresh folder for the C files (written "
                                           "atomically).")],
    design: DesignOption = "wu2017",
    force: Annotated[bool, typer.Option("--force", help="Replace DIR if it exists.")] = False,
) -> None:
    """C code of a design: ik, fk, jacobian, inverse_dynamics, mass_matrix and gravity, with a
    header (units, array layouts, status codes) and a Makefile.

    The C is CasADi's code of the toolkit's own expressions, the design's numbers baked in.
    Build it with make in DIR (cc -O2 -shared -fPIC, giving libhybrid5.so). DIR must not exist
    (unless --force) and its parent must; nothing is written on error.
    """
    with exit_on_error("codegen"):
        check_output_folder(out, force=force)  # before any work
        files = export(load_robot(design).design, out, force=force)
        typer.echo(f"wrote {', '.join(f.name for f in files)} to {out} "
                   f"(functions: {', '.join(FUNCTIONS)})")


app.command("codegen", help=help_text(codegen.__doc__), epilog=EXIT_CODES_HELP)(codegen)
