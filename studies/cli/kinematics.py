"""``hybrid5 ik`` and ``hybrid5 fk``: inverse and forward kinematics from the command line.

Both commands take one vector as five positional values or a batch as a CSV file (``--in``), and
report, per row, whether it is reachable and, if not, which arm and which condition fail and by
how much (:class:`~hybrid5.kinematics.Reachability`). All kinematics is
:class:`~hybrid5.kinematics.Robot`'s; this module only converts units and formats.
"""

from __future__ import annotations

import enum
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated

import numpy as np
import typer

from hybrid5.kinematics import JOINT_NAMES, POSE_NAMES, Reachability, Reason, Robot
from hybrid5.kinematics.robot import BRANCHES

from . import app
from .common import (
    COLUMN_KINDS,
    EXIT_CODES_HELP,
    EXIT_OK,
    EXIT_UNREACHABLE,
    CliError,
    DegOption,
    DesignOption,
    JsonOption,
    MmOption,
    Units,
    check_output_file,
    csv_text,
    exit_on_error,
    format_number,
    help_text,
    json_number,
    json_text,
    load_robot,
    output_path,
    parse_values,
    read_csv_table,
    write_atomic,
)

STATUS_COLUMNS = ("reachable", "reason", "arm", "detail")


@dataclass(frozen=True)
class _Problem:
    """One direction of the kinematics: what goes in, what comes out, which Robot methods."""

    command: str
    in_what: str  #: JSON key of the input vector
    out_what: str  #: JSON key of the output vector
    noun: str  #: the input vector in messages
    in_names: tuple[str, ...]
    out_names: tuple[str, ...]
    labels: tuple[str, ...]  #: the positional arguments' metavars
    solve: Callable[[Robot, np.ndarray, str], tuple[np.ndarray, Reachability]]

    @property
    def new_columns(self) -> list[int]:
        """Indices of the output values not already among the inputs (alpha, beta pass through)."""
        return [j for j, n in enumerate(self.out_names) if n not in self.in_names]


_IK = _Problem(
    command="ik", in_what="pose", out_what="joints", noun="pose",
    in_names=POSE_NAMES, out_names=JOINT_NAMES, labels=("X", "Y", "Z", "ALPHA", "BETA"),
    solve=lambda robot, rows, branch: (robot.ik(rows, branch=branch),
                                       robot.reachability(rows, branch=branch)))
_FK = _Problem(
    command="fk", in_what="joints", out_what="pose", noun="joint vector",
    in_names=JOINT_NAMES, out_names=POSE_NAMES, labels=("T1", "T2", "T3", "ALPHA", "BETA"),
    solve=lambda robot, rows, branch: (robot.fk(rows, branch=branch),
                                       robot.joint_reachability(rows, branch=branch)))


def _kinds(names) -> list[str]:
    return [COLUMN_KINDS[n] for n in names]


def _run(problem: _Problem, values, design: str, mm: bool, deg: bool, as_json: bool,
         branch: Branch, infile: Path | None, outfile: Path | None) -> None:
    units = Units(mm=mm, deg=deg)
    branch = Branch(branch).value
    with exit_on_error(problem.command):
        given = [v is not None for v in values]
        if infile is not None and any(given):
            raise CliError("give either the five values or --in FILE, not both")
        if infile is None and outfile is not None:
            raise CliError("--out needs --in FILE (a single result goes to stdout)")
        if outfile is not None:
            check_output_file(outfile, "--out")
        robot = load_robot(design)
        if infile is None:
            shown = parse_values(values, problem.labels, _kinds(problem.in_names), units)[None, :]
        else:
            shown = read_csv_table(infile, problem.in_names, units)
        rows = units.to_si(shown, _kinds(problem.in_names))
        out, verdict = problem.solve(robot, rows, branch)
        out_shown = units.from_si(out, _kinds(problem.out_names))
        if infile is None:
            code = _report_single(problem, robot, units, shown[0], out_shown[0], verdict, as_json)
        else:
            code = _report_batch(problem, robot, units, shown, out_shown, verdict, as_json,
                                 infile, outfile)
    raise typer.Exit(code)


def _report_single(problem, robot, units, shown, out_shown, verdict, as_json) -> int:
    reachable = bool(verdict.reachable[0])
    if as_json:
        typer.echo(json_text({
            "command": problem.command,
            "design": robot.design.name,
            "units": units.as_dict(),
            problem.in_what: _named(problem.in_names, shown),
            problem.out_what: _named(problem.out_names, out_shown),
            **RowStatus.of(verdict, 0).as_dict(),
        }), nl=False)
    elif reachable:
        for name, value in zip(problem.out_names, out_shown, strict=True):
            typer.echo(f"{name:<7} {value:>18.12g} {units.unit(COLUMN_KINDS[name])}")
    if reachable:
        return EXIT_OK
    values = ", ".join(f"{n}={v:.6g} {units.unit(COLUMN_KINDS[n])}"
                       for n, v in zip(problem.in_names, shown, strict=True))
    reason = Reason(int(verdict.reason[0])).name
    typer.echo(f"hybrid5 {problem.command}: {problem.noun} ({values}) is unreachable: "
               f"{verdict.describe(0)} [{reason}]", err=True)
    return EXIT_UNREACHABLE


def _named(names, values) -> dict[str, float | None]:
    return {n: json_number(v) for n, v in zip(names, values, strict=True)}


@dataclass(frozen=True)
class RowStatus:
    """The verdict on one row, as printed (CSV columns :data:`STATUS_COLUMNS`) and in JSON.

    Attributes
    ----------
    reachable : bool
    reason : str
        The :class:`~hybrid5.kinematics.Reason` name (``"OK"`` when reachable).
    arm : int
        1..3 for an arm condition, 0 for the wrist or the whole delta.
    detail : str
        The sentence of :meth:`~hybrid5.kinematics.Reachability.describe`.
    """

    reachable: bool
    reason: str
    arm: int
    detail: str

    @classmethod
    def of(cls, verdict: Reachability, row: int) -> RowStatus:
        return cls(reachable=bool(verdict.reachable[row]),
                   reason=Reason(int(verdict.reason[row])).name,
                   arm=int(verdict.arm[row]), detail=verdict.describe(row))

    def as_dict(self) -> dict[str, object]:
        """The JSON record's status keys: ``reachable``, ``reason``, ``arm``, ``detail``."""
        return {"reachable": self.reachable, "reason": self.reason, "arm": self.arm,
                "detail": self.detail}

    def csv_fields(self) -> list[object]:
        """The :data:`STATUS_COLUMNS` fields of a CSV line."""
        return [str(self.reachable).lower(), self.reason, self.arm, self.detail]


def _report_batch(problem, robot, units, shown, out_shown, verdict, as_json, infile,
                  outfile) -> int:
    new = problem.new_columns
    names = [*problem.in_names, *(problem.out_names[j] for j in new)]
    columns = [units.column(n, COLUMN_KINDS[n]) for n in names]
    values = np.column_stack([shown, out_shown[:, new]])
    statuses = [RowStatus.of(verdict, r) for r in range(values.shape[0])]
    if as_json:
        text = json_text({
            "command": problem.command,
            "design": robot.design.name,
            "units": units.as_dict(),
            "input": str(infile),
            "rows": [{**{c: json_number(v) for c, v in zip(columns, row, strict=True)},
                      **status.as_dict()} for row, status in zip(values, statuses, strict=True)],
        })
    else:
        text = csv_text([*columns, *STATUS_COLUMNS], [
            [*(format_number(v) for v in row), *status.csv_fields()]
            for row, status in zip(values, statuses, strict=True)])
    if outfile is None:
        typer.echo(text, nl=False)
    else:
        write_atomic(outfile, text)
    n, bad = values.shape[0], int((~verdict.reachable).sum())
    summary = f"hybrid5 {problem.command}: {n} row(s), {n - bad} reachable, {bad} unreachable"
    if outfile is not None:
        summary += f", written to {outfile}"
    if bad:
        first = int(np.argmax(~verdict.reachable))
        summary += f"; first unreachable: row {first + 1}: {verdict.describe(first)}"
    typer.echo(summary, err=True)
    return EXIT_UNREACHABLE if bad else EXIT_OK


# --- the commands ----------------------------------------------------------------------------

def _value(metavar: str, help_text: str):
    return Annotated[str | None, typer.Argument(metavar=metavar, help=help_text,
                                                show_default=False)]


InOption = Annotated[Path | None, typer.Option(
    "--in", metavar="FILE", help="Batch input: a CSV file with a header (see below).",
    show_default=False)]
OutOption = Annotated[Path | None, typer.Option(
    "--out", metavar="FILE", parser=output_path,
    help="Batch output file (CSV, or JSON with --json), written atomically; default stdout.",
    show_default=False)]
#: The IK branches of :class:`~hybrid5.kinematics.Robot`, as a choice on the command line.
Branch = enum.Enum("Branch", {b.upper(): b for b in BRANCHES}, type=str)
BranchOption = Annotated[Branch, typer.Option(
    "--branch", help="Inverse-kinematics branch of every arm (fk: the branch the joints must be on).")]

_CONTEXT = {"ignore_unknown_options": True}  # so that negative values like -800 are values


def ik(
    x: _value("X", "Tool tip x (m, or mm with --mm).") = None,
    y: _value("Y", "Tool tip y.") = None,
    z: _value("Z", "Tool tip z (negative: below the base).") = None,
    alpha: _value("ALPHA", "Swing angle about world y (rad, or deg with --deg).") = None,
    beta: _value("BETA", "Roll angle about the tool axis.") = None,
    design: DesignOption = "wu2017",
    mm: MmOption = False,
    deg: DegOption = False,
    as_json: JsonOption = False,
    branch: BranchOption = Branch.ELBOW_OUT,
    infile: InOption = None,
    outfile: OutOption = None,
) -> None:
    """Inverse kinematics: the joints (theta1, theta2, theta3, alpha, beta) of a tool pose.

    The pose is the tool tip (X, Y, Z) and the wrist angles ALPHA, BETA. Prints one line per
    joint, or JSON with --json; an unreachable pose prints, on stderr, the failing arm, the
    condition and by how much.
    """
    _run(_IK, (x, y, z, alpha, beta), design, mm, deg, as_json, branch, infile, outfile)


def fk(
    t1: _value("T1", "Drive angle of arm 1 (rad, or deg with --deg).") = None,
    t2: _value("T2", "Drive angle of arm 2.") = None,
    t3: _value("T3", "Drive angle of arm 3.") = None,
    alpha: _value("ALPHA", "Swing angle.") = None,
    beta: _value("BETA", "Roll angle.") = None,
    design: DesignOption = "wu2017",
    mm: MmOption = False,
    deg: DegOption = False,
    as_json: JsonOption = False,
    branch: BranchOption = Branch.ELBOW_OUT,
    infile: InOption = None,
    outfile: OutOption = None,
) -> None:
    """Forward kinematics: the tool pose (x, y, z, alpha, beta) of a joint vector.

    Joints are the drive angles T1, T2, T3 and the wrist angles ALPHA, BETA. A joint vector is
    reachable when the delta assembles, every limit holds and every arm is on the --branch
    (so that ik(fk(q)) = q).
    """
    _run(_FK, (t1, t2, t3, alpha, beta), design, mm, deg, as_json, branch, infile, outfile)


def _epilog(problem: _Problem, example: str) -> str:
    inputs = ", ".join(problem.in_names)
    outputs = " ".join([*problem.in_names, *(problem.out_names[j] for j in problem.new_columns)])
    return (
        f"Batch (--in FILE): a CSV file of {problem.noun}s with a header naming the columns "
        f"{inputs}, each bare or with the unit the flags select ({example}), in any order; other "
        f"columns are ignored. The output has one line per input line, in order, with the "
        f"columns {outputs} (named with their units) and {' '.join(STATUS_COLUMNS)}; unreachable "
        f"lines carry their reason and empty values.\n\n{EXIT_CODES_HELP}"
    )


for _command, _problem, _example in (
        (ik, _IK, "x_mm with --mm, x_m without; alpha_deg with --deg, alpha_rad without"),
        (fk, _FK, "theta1_deg with --deg, theta1_rad without")):
    app.command(_problem.command, context_settings=_CONTEXT, help=help_text(_command.__doc__),
                epilog=_epilog(_problem, _example))(_command)
