"""The ``hybrid5`` command line. Each topic registers its commands on :data:`app` from its own module."""

from __future__ import annotations

import typer

app = typer.Typer(
    name="hybrid5",
    help="Planning, timing and sizing of the five-axis hybrid robot (rotary delta + swing/roll wrist).",
    no_args_is_help=True,
    add_completion=False,
    pretty_exceptions_enable=False,
)

# Command modules register themselves on ``app`` when imported.
from . import calibration as _calibration  # noqa: E402, F401
from . import codegen as _codegen  # noqa: E402, F401
from . import dynamics as _dynamics  # noqa: E402, F401
from . import identify as _identify  # noqa: E402, F401
from . import kinematics as _kinematics  # noqa: E402, F401
from . import mintime as _mintime  # noqa: E402, F401
from . import report as _report  # noqa: E402, F401
from . import simulate as _simulate  # noqa: E402, F401
from . import smoothness as _smoothness  # noqa: E402, F401
from . import synthesis as _synthesis  # noqa: E402, F401
from . import topp as _topp  # noqa: E402, F401
from . import workspace as _workspace  # noqa: E402, F401

__all__ = ["app"]
