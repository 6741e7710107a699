"""Helpers shared by the ``hybrid5`` commands: options, units, input parsing, atomic output.

Every command follows the same rules, so that scripts can rely on them:

* SI units unless ``--mm`` (lengths in mm, in and out) or ``--deg`` (angles in degrees, in and
  out) are given; CSV headers and JSON carry the unit.
* Exit codes: :data:`EXIT_OK` (0) success, :data:`EXIT_BAD_INPUT` (2) bad input or usage
  (malformed file, non-finite value, unknown design...), :data:`EXIT_UNREACHABLE` (3) a pose or
  joint vector is outside the workspace.
* Nothing partial is ever written: every output path is checked before any work
  (:func:`check_output_file`, :func:`check_output_folder`) and output goes to a temporary file in
  the target folder that is renamed onto the target only once complete (:func:`write_atomic`).
* What a number is (:func:`parse_number`, the :func:`number` option parser): ASCII decimal
  notation, finite, within the option's plausible range; docs/conventions.md, "Numbers".
* Work that would not fit the machine is refused before it starts (:func:`check_cost`): memory
  beyond the RAM available now, or a run longer than :data:`LONG_SECONDS` without
  ``--allow-long``.
"""

from __future__ import annotations

import contextlib
import csv
import inspect
import io
import math
import os
import re
import tempfile
import time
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
#: Plausible range (SI) of a value of each kind given on the command line or in a CSV file: a
#: tool position within 10 m of the base, an angle within one turn each way.
KIND_RANGES = {"length": (-10.0, 10.0), "angle": (-2 * math.pi, 2 * math.pi)}

DesignOption = Annotated[str, typer.Option(
    "--design", metavar="NAME|PATH",
    help="Shipped design name or path to a design TOML file.")]
MmOption = Annotated[bool, typer.Option("--mm", help="Lengths in mm, input and output (default m).")]
DegOption = Annotated[bool, typer.Option(
    "--deg", help="Angles in degrees, input and output (default rad).")]
JsonOption = Annotated[bool, typer.Option("--json", help="Machine-readable JSON output.")]
AllowLongOption = Annotated[bool, typer.Option(
    "--allow-long", help="Run even when the estimate says it takes more than an hour.")]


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


#: A number on the command line or in a CSV field: ASCII decimal notation, as in ``-0.85``,
#: ``1e-3``, ``.5``, ``+2.``; no digit separators, no other digits, no ``nan``/``inf``/hex.
_NUMBER = re.compile(r"[+-]?(?:[0-9]+(?:\.[0-9]*)?|\.[0-9]+)(?:[eE][+-]?[0-9]+)?")
_INTEGER = re.compile(r"[+-]?[0-9]+")


def _not_a_number(text: str, what: str, expected: str) -> CliError:
    if "_" in text and _NUMBER.fullmatch(text.strip().replace("_", "")):
        why = f"digit separators '_' are not accepted, write {text.strip().replace('_', '')}"
    elif not text.isascii():
        why = "only the ASCII digits 0-9 are accepted"
    elif text.strip().lower().lstrip("+-") in ("nan", "inf", "infinity"):
        return CliError(f"{what} = {text!r}: must be a finite number")
    else:
        why = f"expected {expected}"
    return CliError(f"{what} = {text!r}: not a number ({why})")


def check_range(what: str, value: float, low: float | None = None, high: float | None = None,
                unit: str = "", *, scale: float = 1.0) -> float:
    """``value`` (display units, ``scale`` display units per SI unit) within ``[low, high]``
    (SI); returns it in SI. :class:`CliError` naming ``what``, the value and the range in the
    display unit otherwise."""
    si = value / scale
    if (low is None or si >= low) and (high is None or si <= high):
        return si
    shown = f" {unit}" if unit else ""
    if high is None:
        bound = f">= {low * scale:g}{shown}"
    elif low is None:
        bound = f"<= {high * scale:g}{shown}"
    else:
        bound = f"within {low * scale:g} .. {high * scale:g}{shown}"
    raise CliError(f"{what} = {value:g}{shown}: outside the plausible range, must be {bound}")


def parse_number(text: str, what: str, low: float | None = None, high: float | None = None,
                 unit: str = "") -> float:
    """A finite float from a command-line or CSV field, optionally within ``[low, high]``.

    Surrounding spaces are ignored; the rest must be ASCII decimal notation (``_NUMBER``).

    Raises
    ------
    CliError
        Code 2, naming ``what``, the text and why (a digit separator, a non-ASCII digit,
        non-finite, beyond the float range, outside the range).
    """
    if not _NUMBER.fullmatch(text.strip()):
        raise _not_a_number(text, what, "a decimal number such as -0.85 or 1e-3")
    value = float(text) + 0.0  # -0 is 0: no sign reaches the work (e.g. a scale of -0.0)
    if not math.isfinite(value):
        raise CliError(f"{what} = {text!r}: beyond the range of a float (about 1.8e308)")
    return check_range(what, value, low, high, unit)


def parse_integer(text: str, what: str, low: int | None = None, high: int | None = None) -> int:
    """An integer from a command-line field (ASCII digits), optionally within ``[low, high]``."""
    digits = text.strip()
    if not _INTEGER.fullmatch(digits):
        raise _not_a_number(text, what, "a whole number such as 200")
    if len(digits) > 30:  # beyond any count; and int() refuses more than 4300 digits
        raise CliError(f"{what} = {digits[:12]}... ({len(digits)} digits): far too large")
    value = int(digits)
    if (low is not None and value < low) or (high is not None and value > high):
        bound = (f">= {low}" if high is None else f"<= {high}" if low is None
                 else f"within {low} .. {high}")
        raise CliError(f"{what} = {digits}: outside the plausible range, must be {bound}")
    return value


def number(low: float | None = None, high: float | None = None, unit: str = "", *,
           integer: bool = False):
    """A typer ``parser=`` for a numeric option: :func:`parse_number` (or
    :func:`parse_integer`) with the option's plausible range; a failure is a usage error
    (exit 2) naming the option. Ranges of options whose unit follows ``--mm`` are checked by
    the command instead (:func:`check_range`), after the unit is known."""
    def parse(value):
        if isinstance(value, int | float) and not isinstance(value, bool):  # a default
            return value
        try:
            if integer:
                return parse_integer(value, "value", low, high)
            return parse_number(value, "value", low, high, unit)
        except CliError as err:
            raise typer.BadParameter(str(err).removeprefix("value = ")) from None
    return parse


def output_path(value) -> Path:
    """A typer ``parser=`` for an output path: any non-blank text."""
    if isinstance(value, Path):
        return value
    if not str(value).strip():
        raise typer.BadParameter("empty path; give a file or folder name")
    if not str(value).isprintable():
        raise typer.BadParameter(f"{str(value)!r}: a path of printable characters only")
    return Path(value)


def _check_writable_folder(folder: Path, what: str) -> None:
    if not folder.is_dir():
        raise CliError(f"{what}: output folder {str(folder)!r} does not exist")
    try:  # a real file, not os.access: also catches read-only mounts, /proc and the like
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as err:
        raise CliError(f"{what}: cannot write in output folder {str(folder)!r} "
                       f"({err.strerror or err})") from None


def check_output_file(path: Path, what: str, *, suffix: str | None = None) -> Path:
    """Before any work: ``path`` can be written (a file name, not a folder, its folder exists
    and is writable; with ``suffix``, ending in it). Returns ``path``; :class:`CliError` (2)."""
    path = Path(path)
    if suffix is not None and path.suffix != suffix:
        raise CliError(f"{what} {str(path)!r}: expected a file name ending in {suffix}")
    if path.is_dir() or not path.name:
        raise CliError(f"{what} {str(path)!r} is a folder; give a file name")
    if path.exists() and not path.is_file():
        raise CliError(f"{what} {str(path)!r} exists and is not a regular file")
    _check_writable_folder(path.parent, what)
    return path


def check_output_folder(path: Path, what: str) -> Path:
    """Before any work: ``path`` is a writable folder, or a new one in a writable folder
    (created later, by the writer). Returns ``path``; :class:`CliError` (2) otherwise."""
    path = Path(path)
    if path.exists() and not path.is_dir():
        raise CliError(f"{what} {str(path)!r} exists and is not a folder")
    _check_writable_folder(path if path.exists() else path.parent, what)
    return path


@contextlib.contextmanager
def made_folder(path: Path) -> Iterator[Path]:
    """Create the output folder ``path`` (and missing parents) for the block; if the block fails
    and the folder was new and is still empty, remove it again, so that a failed run leaves
    nothing behind (files the block wrote, e.g. chunks to resume from, stay)."""
    path = Path(path)
    created = not path.exists()
    path.mkdir(parents=True, exist_ok=True)
    if not path.is_dir():
        raise CliError(f"--out {str(path)!r}: not a folder")
    try:
        yield path
    except BaseException:
        if created and path.is_dir() and not any(path.iterdir()):
            path.rmdir()
        raise


#: Runs estimated longer than this (s) need ``--allow-long``.
LONG_SECONDS = 3600.0
#: Largest share of the RAM available now that one run may plan to use.
MEMORY_SHARE = 0.5


def check_cost(what: str, *, memory: float, seconds: float, allow_long: bool,
               hint: str) -> None:
    """Refuse, before allocating, work that would not fit the machine.

    Parameters
    ----------
    what : str
        The work in the user's words (``"the map at --resolution 0.001 m (2.7e9 nodes)"``).
    memory : float
        Estimated peak memory (bytes); refused above :data:`MEMORY_SHARE` of
        :func:`available_memory`, with no override.
    seconds : float
        Estimated wall time on this machine; refused above :data:`LONG_SECONDS` unless
        ``allow_long``.
    hint : str
        How to make it smaller (``"use a coarser --resolution"``).
    """
    budget = MEMORY_SHARE * available_memory()
    if not memory <= budget:
        raise CliError(f"{what}: needs about {_bytes(memory)} of memory, more than "
                       f"{MEMORY_SHARE:.0%} of the {_bytes(budget / MEMORY_SHARE)} available on "
                       f"this machine; {hint}")
    if not seconds <= LONG_SECONDS and not allow_long:
        raise CliError(f"{what}: would take about {_duration(seconds)} on this machine; {hint}, "
                       f"or pass --allow-long to run it anyway")


def _bytes(n: float) -> str:
    """GB (also for TB-sized needs: one unit to compare with what the machine has), else MB."""
    return f"{n / 1e9:.3g} GB" if n >= 1e9 else f"{n / 1e6:.3g} MB"


def _duration(seconds: float) -> str:
    if seconds >= 86400 * 365:
        return f"{seconds / (86400 * 365):.3g} years"
    if seconds >= 86400:
        return f"{seconds / 86400:.3g} days"
    return f"{seconds / 3600:.3g} h"


def parse_values(texts: Sequence[str | None], labels: Sequence[str],
                 kinds: Sequence[str] | None = None, units: Units | None = None) -> np.ndarray:
    """The positional values of a command as a ``(k,)`` array (display units); all must be
    given and finite, and with ``kinds`` within their :data:`KIND_RANGES` (in ``units``)."""
    missing = [n for n, t in zip(labels, texts, strict=True) if t is None]
    if missing:
        raise CliError(f"missing value(s) {' '.join(missing)}: give all of {' '.join(labels)}, "
                       f"or --in FILE")
    values = np.array([parse_number(t, n) for n, t in zip(labels, texts, strict=True)])
    if kinds is not None:
        check_kinds(values[None, :], labels, kinds, units or Units())
    return values


def check_kinds(table: np.ndarray, labels: Sequence[str], kinds: Sequence[str], units: Units,
                rows: Sequence[str] | None = None) -> None:
    """Every value of the ``(N, k)`` display-unit ``table`` within :data:`KIND_RANGES` of its
    column's kind; :class:`CliError` naming the first value outside (``rows[i]`` names row i)."""
    for c, (label, kind) in enumerate(zip(labels, kinds, strict=True)):
        low, high = KIND_RANGES[kind]
        scale = units.scale(kind)
        bad = np.flatnonzero(~((table[:, c] >= low * scale) & (table[:, c] <= high * scale)))
        if bad.size:
            where = f"{rows[bad[0]]}, " if rows is not None else ""
            check_range(f"{where}{label}", float(table[bad[0], c]), low, high, units.unit(kind),
                        scale=scale)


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
    check_kinds(table, [f"column {header[index[n]]!r}" for n in names],
                [COLUMN_KINDS[n] for n in names], units,
                rows=[f"{path} line {line}" for line, _ in rows])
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


@contextlib.contextmanager
def working(message: str) -> Iterator[None]:
    """Show that a long step runs: ``message ...`` on stderr, then, on a terminal, a spinner
    with the elapsed time while it runs and ``message: done in T s`` (or ``failed after``) at
    the end. Off a terminal only the first line, so that logs and tests stay deterministic."""
    from rich.console import Console
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    console = Console(stderr=True, highlight=False)
    start = time.perf_counter()
    console.print(f"{message} ...", markup=False, soft_wrap=True)
    ok = False
    try:
        with Progress(SpinnerColumn(), TextColumn("{task.description}"), TimeElapsedColumn(),
                      console=console, transient=True, disable=not console.is_terminal) as bar:
            bar.add_task("running", total=None)
            yield
        ok = True
    finally:
        if console.is_terminal:
            state = "done in" if ok else "failed after"
            console.print(f"{message}: {state} {time.perf_counter() - start:.1f} s",
                          markup=False, soft_wrap=True)


def check_outputs(paths: dict[str, Path | None]) -> list[Path]:
    """Check output paths before any work (``{"--out": path, ...}``, None skipped); return them.

    Each is an output file (:func:`check_output_file`: not a folder, in an existing writable
    folder) and no two may be the same file, so that a command never computes for minutes and
    then cannot write.

    Raises
    ------
    CliError
        Code 2, naming the option and the path.
    """
    seen: dict[Path, str] = {}
    for option, path in paths.items():
        if path is None:
            continue
        check_output_file(path, option)
        where = f"{option} {str(path)!r}"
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
    """Refuse (code 2) work whose memory estimate ``count * bytes_each`` does not fit the
    machine: :func:`check_cost` with the time not limited (the message gives it)."""
    check_cost(what, memory=count * bytes_each, seconds=count * seconds_each, allow_long=True,
               hint="lower it")
