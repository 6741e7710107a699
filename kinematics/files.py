"""Atomic file output and strict JSON, for every layer of the toolkit.

Every file the toolkit writes (design TOML, MJCF, CLI output, sweep chunks, netCDF maps, figures,
reports, solver summaries) is first written to a temporary file beside its target and renamed
onto it only once complete and flushed to disk (:func:`atomic_path`): a reader never sees half a
file, and a crash or an error leaves the target as it was.

Every JSON document is written by :func:`json_text` (or :func:`write_json`): strict JSON
(``allow_nan=False``) in which NaN and infinities become ``null``, so that any JSON parser reads
it back; ``json.dump`` alone would write the non-JSON tokens ``NaN`` and ``Infinity``.

This module is the foundation layer: it imports nothing from the rest of the toolkit but
:mod:`.errors`, so :mod:`hybrid5.optim` and :mod:`hybrid5.studies` can both use it.
"""

from __future__ import annotations

import contextlib
import enum
import json
import math
import os
import secrets
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from .errors import InvalidInputError

__all__ = ["atomic_path", "json_ready", "json_text", "save_figure", "write_json", "write_text"]


@contextlib.contextmanager
def atomic_path(path: str | Path) -> Iterator[Path]:
    """A temporary path to write ``path``'s content to, renamed onto ``path`` on success.

    The temporary file exists (empty) when the block starts, in the same folder (so that the
    rename is atomic), with the permissions an ordinary ``open`` gives (``0o666`` less the
    umask). When the block ends without an error it is flushed to disk (``fsync``) and renamed
    onto ``path``; on any error it is removed and ``path`` is left as it was.

    Raises
    ------
    InvalidInputError
        ``path`` is a folder, or its folder does not exist.
    """
    path = Path(path)
    if path.is_dir() or not path.name:
        raise InvalidInputError(f"output {str(path)!r} is a folder; give a file name")
    if not path.parent.is_dir():
        raise InvalidInputError(f"output folder {str(path.parent)!r} of {str(path)!r} does not exist")
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(6)}.tmp")
    os.close(os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o666))
    try:
        yield tmp
        with open(tmp, "rb+") as handle:  # the writer may have used its own handle
            os.fsync(handle.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def write_text(path: str | Path, text: str) -> Path:
    """Write ``text`` (UTF-8, line ends as given) to ``path`` atomically; return the path."""
    path = Path(path)
    with atomic_path(path) as tmp:
        tmp.write_text(text, encoding="utf-8", newline="")
    return path


def save_figure(figure: Any, path: str | Path, *, dpi: int = 110) -> Path:
    """Save a matplotlib figure to ``path`` atomically, in the format of its suffix; return it."""
    path = Path(path)
    with atomic_path(path) as tmp:  # the temporary name ends in .tmp: give the format
        figure.savefig(tmp, format=path.suffix.removeprefix(".") or None, dpi=dpi)
    return path


def json_ready(value: Any) -> Any:
    """A copy of ``value`` that strict JSON can hold.

    * NaN, ``inf`` and ``-inf`` (Python or numpy floats) become ``None`` (JSON ``null``): a
      missing or undefined number, never the non-JSON ``NaN``;
    * numpy arrays become (nested) lists and numpy scalars Python scalars;
    * mappings become dicts with ``str`` keys, tuples and lists become lists, sets sorted lists;
    * an object with an ``as_dict()`` method (the toolkit's typed results) is converted through
      it, an :class:`enum.Enum` becomes its value and a :class:`~pathlib.Path` its text.

    Raises
    ------
    TypeError
        For any other type, naming it (nothing is silently turned into a string).
    """
    if value is None or isinstance(value, bool | str):
        return value
    if isinstance(value, np.generic):
        return json_ready(value.item())
    if isinstance(value, int):
        return int(value)
    if isinstance(value, float):
        return float(value) if math.isfinite(value) else None
    if isinstance(value, np.ndarray):
        return json_ready(value.tolist())
    if isinstance(value, Mapping):
        return {str(k): json_ready(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [json_ready(v) for v in value]
    if isinstance(value, set | frozenset):
        return [json_ready(v) for v in sorted(value, key=str)]
    if isinstance(value, enum.Enum):
        return json_ready(value.value)
    if isinstance(value, Path):
        return str(value)
    as_dict = getattr(value, "as_dict", None)
    if callable(as_dict):
        return json_ready(as_dict())
    raise TypeError(f"cannot write a {type(value).__name__} as JSON: {value!r:.80}")


def json_text(data: Any, *, indent: int | None = 2) -> str:
    """Strict, indented JSON text of ``data`` (through :func:`json_ready`), ending in a newline."""
    return json.dumps(json_ready(data), indent=indent, allow_nan=False) + "\n"


def write_json(path: str | Path, data: Any) -> Path:
    """Write :func:`json_text` of ``data`` to ``path`` atomically; return the path."""
    return write_text(path, json_text(data))
