"""Atomic file output for the studies and the command line.

Every file the toolkit writes (CLI output, sweep chunks, netCDF maps) is first written to a
temporary file beside its target and renamed onto it only once complete and flushed to disk:
a reader never sees half a file, and a crash or an error leaves the target as it was.
"""

from __future__ import annotations

import contextlib
import os
import secrets
from collections.abc import Iterator
from pathlib import Path

from hybrid5.kinematics.errors import InvalidInputError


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
        The folder of ``path`` does not exist.
    """
    path = Path(path)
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
