"""Helpers shared by the ``hybrid5`` commands: options, units, input parsing, atomic output.

Every command follows the same rules, so that scripts can rely on them:

* SI units unless ``--mm`` (lengths in mm, in and out) or ``--deg`` (angles in degrees, in and
  out) are given; CSV headers and JSON carry the unit.
* Exit codes: :data:`EXIT_OK` (0) success, :data:`EXIT_BAD_INPUT` (2) bad input or usage
  (malformed file, non-finite value, unknown design...), :data:`EXIT_UNREACHABLE` (3) a pose or
  joint vector is outside the workspace.
* Nothing partial is ever written: output goes to a temporary file in the target folder that is
  renamed onto the target only once complete (:func:`write_atomic`).
"""

from __future__ import annotations

import contextlib
import csv
import inspect
import io
import math
import os
from collections.abc import Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Annotated, Any

import numpy as np
import typer

from hybrid5.kinematics import Design, DesignError, InvalidInputError, Robot, UnreachablePoseError, files

EXIT_OK = 0
EXIT_BAD_INPUT = 2
EXIT_UNREACHABLE = 3

EXIT_CODES_HELP = (
    "Exit codes: 0 success (every pose or joint vector reachable); 2 bad input (usage, unknown "
    "design, malformed or non-finite value, wrong column count; nothing is written); 3 "
    "unreachable (a single pose is outside the workspace, or some batch rows are: the output "
    "file is still written in full)."
)

#: The physical kind of each known column; its unit follows ``--mm`` / ``--deg``.
COLUMN_KINDS = {
    "x": "length", "y": "length", "z": "length",
    "theta1": "angle", "theta2": "angle", "theta3": "angle", "alpha": "angle", "beta": "angle",
}

DesignOption = Annotated[str, typer.Option(
    "--design", metavar="NAME|PATH",
    help="Shipped design name or path to a design TOML file.")]
MmOption = Annotated[bool, typer.Option("--mm", help="Lengths in mm, input and output (default m).")]
DegOption = Annotated[bool, typer.Option(
    "--deg", help="Angles in degrees, input and output (default rad).")]
JsonOption = Annotated[bool, typer.Option("--json", help="Machine-readable JSON output.")]


class CliError(Exception):
    """An error to report on stderr and to turn into an exit code."""

    def __init__(self, message: str, code: int = EXIT_BAD_INPUT):
        super().__init__(message)
        self.code = code


@contextlib.contextmanager
def exit_on_error(command: str) -> Iterator[None]:
    """Turn expected errors into a one-line message on stderr and the documented exit code.

    :class:`CliError` keeps its code; :class:`~hybrid5.kinematics.UnreachablePoseError` exits
    with :data:`EXIT_UNREACHABLE`; :class:`~hybrid5.kinematics.InvalidInputError`,
    :class:`~hybrid5.kinematics.DesignError` and file errors exit with :data:`EXIT_BAD_INPUT`.
    Anything else is a bug and propagates with its traceback.
    """
    try:
        yield
    except CliError as err:
        _fail(command, str(err), err.code)
    except UnreachablePoseError as err:
        _fail(command, str(err), EXIT_UNREACHABLE)
    except (InvalidInputError, DesignError) as err:
        _fail(command, str(err), EXIT_BAD_INPUT)
    except OSError as err:
        _fail(command, f"{err.filename or ''}: {err.strerror or err}".lstrip(": "), EXIT_BAD_INPUT)


def _fail(command: str, message: str, code: int) -> None:
    typer.echo(f"hybrid5 {command}: {message}", err=True)
    raise typer.Exit(code)


def help_text(doc: str) -> str:
    """A docstring as ``--help`` text: lines of a paragraph joined, paragraphs kept apart."""
    paragraphs = inspect.cleandoc(doc).split("\n\n")
    return "\n\n".join(" ".join(p.split()) for p in paragraphs)


def load_robot(design: str) -> Robot:
    """The robot of a shipped design name or a design file; :class:`CliError` (2) if invalid."""
    try:
        return Robot(Design.load(design))
    except DesignError as err:
        raise CliError(f"--design: {err}") from None


@dataclass(frozen=True)
class Units:
    """Display units chosen by ``--mm`` and ``--deg``; the API itself is SI."""

    mm: bool = False
    deg: bool = False

    def unit(self, kind: str) -> str:
        """Unit symbol of a kind (``"length"`` or ``"angle"``)."""
        if kind == "length":
            return "mm" if self.mm else "m"
        if kind == "angle":
            return "deg" if self.deg else "rad"
        raise ValueError(f"unknown kind {kind!r}")

    def scale(self, kind: str) -> float:
        """Display value per SI value: 1000 for mm, 180/pi for degrees, else 1."""
        unit = self.unit(kind)
        return {"mm": 1e3, "deg": 180.0 / math.pi}.get(unit, 1.0)

    def to_si(self, values, kinds: Sequence[str]) -> np.ndarray:
        """``(..., k)`` display values to SI, column ``j`` of kind ``kinds[j]``."""
        return np.asarray(values, dtype=float) / np.array([self.scale(k) for k in kinds])

    def from_si(self, values, kinds: Sequence[str]) -> np.ndarray:
        """``(..., k)`` SI values to display units."""
        return np.asarray(values, dtype=float) * np.array([self.scale(k) for k in kinds])

    def column(self, name: str, kind: str) -> str:
        """Header of a column with its unit, e.g. ``x_mm`` or ``alpha_rad``."""
        return f"{name}_{self.unit(kind)}"

    def as_dict(self) -> dict[str, str]:
        return {"length": self.unit("length"), "angle": self.unit("angle")}


def parse_number(text: str, what: str) -> float:
    """A finite float from a command-line or CSV field; :class:`CliError` naming it otherwise."""
    try:
        value = float(text)
    except ValueError:
        raise CliError(f"{what} = {text!r}: not a number") from None
    if not math.isfinite(value):
        raise CliError(f"{what} = {text!r}: must be a finite number")
    return value


def parse_values(texts: Sequence[str | None], labels: Sequence[str]) -> np.ndarray:
    """The positional values of a command as a ``(k,)`` array; all must be given and finite."""
    missing = [n for n, t in zip(labels, texts, strict=True) if t is None]
    if missing:
        raise CliError(f"missing value(s) {' '.join(missing)}: give all of {' '.join(labels)}, "
                       f"or --in FILE")
    return np.array([parse_number(t, n) for n, t in zip(labels, texts, strict=True)])


def accepted_headers(names: Sequence[str], units: Units) -> list[str]:
    """Header spellings accepted for each column: ``name`` or ``name_<unit>`` (any case)."""
    return [f"{n} or {units.column(n, COLUMN_KINDS[n])}" for n in names]


def read_csv_table(path: Path, names: Sequence[str], units: Units) -> np.ndarray:
    """Read the columns ``names`` of a CSV file, in display units, as an ``(N, k)`` array.

    The first line is a header. A column is found by its bare name (``x``) or by its name with
    the unit that the flags select (``x_mm`` with ``--mm``, ``x_m`` without); case and
    surrounding spaces do not matter. A header with the other unit (``x_m`` under ``--mm``) is
    an error, so a file cannot be read in the wrong unit. Other columns are ignored. Blank lines
    and ``#`` metadata lines are skipped. Every data line must have as many fields as the header
    and every value read must be a finite number.

    Raises
    ------
    CliError
        Code 2, naming the file, the line, the column and the value.
    """
    try:
        text = path.read_text(encoding="utf-8-sig")
        reader = csv.reader(io.StringIO(text), strict=True)
        lines = [(reader.line_num, fields) for fields in reader if any(f.strip() for f in fields)
                 and not fields[0].lstrip().startswith("#")]
    except UnicodeDecodeError as err:
        raise CliError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start})") from None
    except csv.Error as err:
        raise CliError(f"{path}: malformed CSV: {err}") from None
    if not lines:
        raise CliError(f"{path}: empty file, expected a header line naming {list(names)}")
    header_line, header = lines[0]
    header = [h.strip().lower() for h in header]
    index = {}
    for name in names:
        kind = COLUMN_KINDS[name]
        wanted = {name, units.column(name, kind)}
        found = [j for j, h in enumerate(header) if h in wanted]
        wrong_unit = [h for h in header if h.startswith(f"{name}_") and h not in wanted
                      and h.removeprefix(f"{name}_") in ("m", "mm", "rad", "deg")]
        if wrong_unit:
            raise CliError(
                f"{path} line {header_line}: column {wrong_unit[0]!r} is in another unit than "
                f"{units.unit(kind)!r} (set by --mm/--deg); rename it or change the flags")
        if len(found) != 1:
            problem = "missing" if not found else "given more than once"
            raise CliError(
                f"{path} line {header_line}: column {name!r} {problem}; header is {header}, "
                f"accepted columns are {accepted_headers(names, units)}")
        index[name] = found[0]
    rows = lines[1:]
    if not rows:
        raise CliError(f"{path}: no data line after the header")
    table = np.empty((len(rows), len(names)))
    for r, (line, fields) in enumerate(rows):
        if len(fields) != len(header):
            raise CliError(f"{path} line {line}: {len(fields)} field(s), the header has "
                           f"{len(header)}")
        for c, name in enumerate(names):
            table[r, c] = parse_number(fields[index[name]].strip(),
                                       f"{path} line {line}, column {header[index[name]]!r}")
    return table


def format_number(value: float) -> str:
    """Shortest exact text of a float (``repr``); empty for NaN (an unreachable row)."""
    return "" if math.isnan(value) else repr(float(value))


def csv_text(header: Sequence[str], rows: Sequence[Sequence[Any]]) -> str:
    """CSV text (``\\n`` line ends) of a header and rows of already formatted fields."""
    buffer = io.StringIO()
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows(rows)
    return buffer.getvalue()


def json_text(data: Any) -> str:
    """Indented strict JSON (:func:`hybrid5.kinematics.files.json_text`): NaN and inf are ``null``."""
    return files.json_text(data)


def json_number(value: float) -> float | None:
    """A float for JSON, ``None`` for NaN or inf."""
    return float(value) if math.isfinite(value) else None


def write_atomic(path: Path, text: str) -> Path:
    """Write ``text`` to ``path`` all at once (:func:`hybrid5.kinematics.files.write_text`).

    On any error ``path`` is left as it was (absent or with its previous content). The folder
    must exist.
    """
    path = Path(path)
    if not path.parent.is_dir():
        raise CliError(f"output folder {str(path.parent)!r} of {str(path)!r} does not exist")
    return files.write_text(path, text)


def check_outputs(paths: dict[str, Path | None]) -> list[Path]:
    """Check output paths before any work (``{"--out": path, ...}``, None skipped); return them.

    Each folder must exist, no path may be a folder and no two may be the same file, so that a
    command never computes for minutes and then cannot write.

    Raises
    ------
    CliError
        Code 2, naming the option and the path.
    """
    seen: dict[Path, str] = {}
    for option, path in paths.items():
        if path is None:
            continue
        where = f"{option} {str(path)!r}"
        if not Path(path).parent.is_dir():
            raise CliError(f"{where}: folder {str(Path(path).parent)!r} does not exist")
        if Path(path).is_dir():
            raise CliError(f"{where}: is a folder, expected a file name")
        key = Path(path).resolve()
        if key in seen:
            raise CliError(f"{where}: the same file as {seen[key]}")
        seen[key] = where
    return [Path(p) for p in paths.values() if p is not None]


@contextlib.contextmanager
def atomic_outputs(*paths: Path) -> Iterator[list[Path]]:
    """Temporary paths for several outputs, renamed onto their targets only when all are written.

    An error while writing any of them leaves every target as it was
    (:func:`hybrid5.kinematics.files.atomic_path` for each).
    """
    with contextlib.ExitStack() as stack:
        yield [stack.enter_context(files.atomic_path(p)) for p in paths]


def available_memory() -> int:
    """Memory (bytes) the machine can give now: ``MemAvailable`` of /proc/meminfo, else the
    free physical pages."""
    with contextlib.suppress(OSError, ValueError, StopIteration):
        with open("/proc/meminfo") as fh:
            line = next(ln for ln in fh if ln.startswith("MemAvailable:"))
        return int(line.split()[1]) * 1024
    return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")


def check_size(what: str, count: float, bytes_each: float, seconds_each: float = 0.0) -> None:
    """Refuse (code 2) work whose memory estimate ``count * bytes_each`` exceeds what the
    machine has (:func:`available_memory`); the message gives the estimate and the time one."""
    need = count * bytes_each
    have = available_memory()
    if not need <= have:
        eta = f", about {count * seconds_each:.3g} s of work" if seconds_each else ""
        raise CliError(f"{what}: needs about {need / 1e9:.3g} GB of memory{eta}, and the machine "
                       f"has {have / 1e9:.3g} GB available; lower it")
