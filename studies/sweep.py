"""Resumable chunked sweeps on Dask: run a pure function over many chunks, save each at once.

A *sweep* is a list of picklable chunk specifications and a top-level function
``function(spec) -> dict[str, numpy.ndarray]`` that evaluates one chunk. :func:`run_sweep`

1. checks the work folder: a new folder gets a ``manifest.json`` holding the sweep's
   *fingerprint* (a hash of everything the results depend on, see :func:`fingerprint`); an
   existing folder must hold the same fingerprint, so chunks of two different studies never mix;
2. submits only the chunks that have no result file yet to a Dask cluster (a fresh
   :class:`distributed.LocalCluster` by default, or an existing scheduler given by its address);
3. writes each chunk's result, as soon as it arrives, to ``chunk-NNNNNN.npz`` in the work folder,
   atomically (a temporary file renamed onto the final name), so that a run killed at any moment
   leaves only complete chunk files behind.

Running the same sweep again after an interruption therefore computes exactly the missing chunks:
nothing already saved is computed twice and nothing saved is lost. A chunk file that cannot be
read back (truncated or damaged by something else than the sweep) is reported with a
:class:`DamagedChunkWarning`, removed and computed again. The work folder is created only once
the cluster is up (a bad ``n_workers`` or a dead scheduler leaves nothing behind), and removed
again if the call that created it fails before saving any chunk. :func:`load_chunks` reads the
results back in chunk order; :func:`run_and_load` does both. The workspace and cycle-time maps
(:mod:`.workspace`, :mod:`.cyclemap`) and the synthesis sweeps are built on it; any other study
with independent chunks can be.
"""

from __future__ import annotations

import contextlib
import hashlib
import json
import os
import re
import shutil
import tempfile
import threading
import time
import warnings
import zipfile
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from hybrid5.kinematics.errors import Hybrid5Error, InvalidInputError
from hybrid5.kinematics.files import atomic_path, write_json

MANIFEST = "manifest.json"
CHUNK_PATTERN = "chunk-{index:06d}.npz"
#: Seconds to wait for an existing scheduler to answer before giving up.
CONNECT_TIMEOUT = 5.0

_HOST_PORT = re.compile(r"^([A-Za-z0-9_.\-]+|\[[0-9A-Fa-f:.]+\])(?::(\d{1,5}))?$")


class SweepError(Hybrid5Error, RuntimeError):
    """A sweep cannot start or cannot go on: unreachable scheduler, foreign work folder."""


class DamagedChunkWarning(UserWarning):
    """A saved chunk file could not be read back; it is removed and computed again."""


@dataclass(frozen=True)
class SweepReport:
    """What one call of :func:`run_sweep` did.

    Attributes
    ----------
    workdir : Path
        The folder holding the manifest and the chunk files.
    n_chunks : int
        Chunks in the sweep.
    computed : tuple of int
        Chunks computed (and saved) by this call, in the order they finished.
    reused : tuple of int
        Chunks whose files were already there (from an earlier, interrupted run).
    seconds : float
        Wall time of the call, cluster start included.
    damaged : tuple of int
        Chunks whose files were there but unreadable (removed and computed again).
    """

    workdir: Path
    n_chunks: int
    computed: tuple[int, ...]
    reused: tuple[int, ...]
    seconds: float
    damaged: tuple[int, ...] = ()


_THREAD = threading.local()
#: Objects kept per worker thread and kind by :func:`per_thread` (the last ones used).
PER_THREAD_KEPT = 4


def per_thread(kind: str, key: Any, build: Callable[[], Any]) -> Any:
    """The object of ``kind`` for ``key`` (hashable, e.g. a design's TOML text), built by
    ``build()`` once per worker thread and kept (the last ``PER_THREAD_KEPT`` of each kind).

    A sweep's per-chunk solvers hold CasADi functions, which build and cache their batch
    (``map``) forms when called: not safe from two threads at once, so the threads of a
    threaded Dask worker each get their own.
    """
    caches = _THREAD.__dict__.setdefault("caches", {})
    cache = caches.setdefault(kind, {})
    if key not in cache:
        if len(cache) >= PER_THREAD_KEPT:
            cache.pop(next(iter(cache)))
        cache[key] = build()
    return cache[key]


def fingerprint(*parts: Any) -> str:
    """SHA-256 of the JSON text of ``parts`` (dicts sorted by key; numpy values as lists)."""
    def default(value):
        if isinstance(value, np.ndarray | np.generic):
            return value.tolist()
        if isinstance(value, Path):
            return str(value)
        raise TypeError(f"cannot fingerprint a {type(value).__name__}")
    text = json.dumps(parts, sort_keys=True, default=default)
    return hashlib.sha256(text.encode()).hexdigest()


def check_scheduler_address(address: str) -> str:
    """Validate the form of a scheduler address, ``[protocol://]host[:port]``; return it.

    Protocols: ``tcp``, ``tls``, ``ws``, ``wss`` (host and optional port 1..65535), ``inproc``
    and ``ucx`` (anything after ``://``).

    Raises
    ------
    InvalidInputError
        When the text cannot be an address (names the value and the expected form).
    """
    text = address.strip() if isinstance(address, str) else ""
    protocol, _, rest = text.rpartition("://")
    if protocol in ("inproc", "ucx") and rest and not any(c.isspace() for c in rest):
        return text
    match = _HOST_PORT.match(rest)
    if protocol not in ("", "tcp", "tls", "ws", "wss") or match is None:
        raise InvalidInputError(
            f"scheduler = {address!r}: not a Dask scheduler address; expected "
            f"[protocol://]host[:port], e.g. tcp://127.0.0.1:8786")
    port = match.group(2)
    if port is not None and not 0 < int(port) < 65536:
        raise InvalidInputError(f"scheduler = {address!r}: port {port} is outside 1..65535")
    return text


def chunk_path(workdir: Path, index: int) -> Path:
    """File of chunk ``index`` in ``workdir``."""
    return Path(workdir) / CHUNK_PATTERN.format(index=index)


def _write_npz_atomic(path: Path, arrays: dict[str, np.ndarray]) -> None:
    with atomic_path(path) as tmp, open(tmp, "wb") as handle:  # a path would get ".npz" added
        np.savez(handle, **arrays)


def chunk_is_readable(path: Path) -> bool:
    """Whether a saved chunk file is a complete ``.npz`` (every member's CRC checked)."""
    try:
        with zipfile.ZipFile(path) as archive:
            return archive.testzip() is None and bool(archive.namelist())
    except (OSError, zipfile.BadZipFile, EOFError, ValueError):
        return False


def prepare_workdir(workdir: str | Path, stamp: str, n_chunks: int, *,
                    create: bool = True) -> list[int]:
    """Create or check the work folder; return the indices of the chunks already saved.

    A chunk file that is not readable (:func:`chunk_is_readable`) is reported with a
    :class:`DamagedChunkWarning` and removed, so that it is computed again.

    Parameters
    ----------
    workdir : path
        Folder for the manifest and the chunk files; created if missing (with ``create``).
    stamp : str
        The sweep's fingerprint (:func:`fingerprint`).
    n_chunks : int
        Number of chunks (also recorded in, and checked against, the manifest).
    create : bool
        Create the folder and its manifest when missing; with ``False`` only check an existing
        one (a missing folder has no chunk).

    Raises
    ------
    SweepError
        The folder holds the manifest of another sweep (different fingerprint or chunk count),
        or is not a folder.
    """
    return _check_workdir(workdir, stamp, n_chunks, create=create)[0]


def _check_workdir(workdir: str | Path, stamp: str, n_chunks: int, *,
                   create: bool) -> tuple[list[int], list[int]]:
    """:func:`prepare_workdir`, also returning the damaged (removed) chunks."""
    workdir = Path(workdir)
    if workdir.exists() and not workdir.is_dir():
        raise SweepError(f"work folder {str(workdir)!r} exists and is not a folder")
    manifest = workdir / MANIFEST
    wanted = {"fingerprint": stamp, "n_chunks": int(n_chunks)}
    if manifest.exists():
        try:
            found = json.loads(manifest.read_text())
        except (json.JSONDecodeError, UnicodeDecodeError) as err:
            raise SweepError(f"work folder {str(workdir)!r}: {MANIFEST} is not valid JSON "
                             f"({err}); remove the folder to start afresh") from None
        if found != wanted:
            found = found if isinstance(found, dict) else {}
            raise SweepError(
                f"work folder {str(workdir)!r} holds chunks of another sweep (fingerprint "
                f"{str(found.get('fingerprint'))[:12]}..., {found.get('n_chunks')} chunks; this "
                f"one is {stamp[:12]}..., {n_chunks} chunks): remove the folder or choose "
                f"another output")
    elif create:
        workdir.mkdir(parents=True, exist_ok=True)
        write_json(manifest, wanted)
    else:
        return [], []
    done, damaged = [], []
    for i in range(n_chunks):
        path = chunk_path(workdir, i)
        if not path.exists():
            continue
        if chunk_is_readable(path):
            done.append(i)
        else:
            warnings.warn(f"work folder {str(workdir)!r}: {path.name} is damaged (truncated or "
                          f"not an .npz file); computing chunk {i} again", DamagedChunkWarning,
                          stacklevel=3)
            path.unlink()
            damaged.append(i)
    return done, damaged


def check_workers(n_workers: int | None) -> int:
    """The LocalCluster's worker count: ``n_workers``, default ``min(2, cpu count)``.

    Raises
    ------
    InvalidInputError
        Not an integer within 1 .. 4 x the CPU count (more processes than that only compete).
    """
    cpus = os.cpu_count() or 1
    if n_workers is None:
        return min(2, cpus)
    if isinstance(n_workers, bool) or not isinstance(n_workers, int) or not 1 <= n_workers <= 4 * cpus:
        raise InvalidInputError(f"n_workers = {n_workers!r}: must be an integer within 1 .. "
                                f"{4 * cpus} (4 x the {cpus} CPUs of this machine)")
    return n_workers


@contextlib.contextmanager
def dask_client(scheduler: str | None = None, *, n_workers: int | None = None,
                processes: bool = True, connect_timeout: float | None = None
                ) -> Iterator[Any]:
    """A :class:`distributed.Client`: on a new LocalCluster, or connected to ``scheduler``.

    Parameters
    ----------
    scheduler : str or None
        Address of a running scheduler (``tcp://host:port``); ``None`` starts a LocalCluster.
    n_workers : int or None
        Workers of the LocalCluster (one thread each); default ``min(2, cpu count)``.
    processes : bool
        LocalCluster workers as processes (default) or as threads of this process.
    connect_timeout : float, optional
        Seconds to wait for ``scheduler`` to answer (default :data:`CONNECT_TIMEOUT`).

    Raises
    ------
    InvalidInputError
        Malformed address or ``n_workers`` outside :func:`check_workers`' range.
    SweepError
        No scheduler answers at the address within ``connect_timeout`` seconds.
    """
    from distributed import Client, LocalCluster

    if scheduler is not None:
        address = check_scheduler_address(scheduler)
        connect_timeout = CONNECT_TIMEOUT if connect_timeout is None else connect_timeout
        try:
            client = Client(address, timeout=f"{connect_timeout}s")
        except (OSError, TimeoutError, ValueError) as err:
            raise SweepError(f"scheduler = {scheduler!r}: no Dask scheduler answers there within "
                             f"{connect_timeout:g} s ({type(err).__name__}: {err})") from None
        try:
            yield client
        finally:
            client.close()
        return
    n_workers = check_workers(n_workers)
    # no dashboard; the scheduler's small HTTP server on a free port (8787 may be taken)
    local = {"host": "127.0.0.1"} if processes else {}  # threads talk in-process (inproc://)
    with LocalCluster(n_workers=n_workers, threads_per_worker=1, processes=processes,
                      dashboard_address=None, silence_logs=40, **local,
                      scheduler_kwargs={"dashboard": False, "dashboard_address": "127.0.0.1:0"}
                      ) as cluster, Client(cluster) as client:
        yield client


def run_sweep(function: Callable[[Any], dict[str, np.ndarray]], specs: Sequence[Any],
              workdir: str | Path, *, stamp: str, client=None, scheduler: str | None = None,
              n_workers: int | None = None, processes: bool = True, progress: bool = True,
              description: str = "chunks", on_saved: Callable[[int], None] | None = None
              ) -> SweepReport:
    """Evaluate ``function`` on every chunk spec not yet saved in ``workdir``; save each result.

    Parameters
    ----------
    function : callable
        ``function(spec) -> dict[str, ndarray]``, pure and picklable (a module-level function),
        so that Dask can run it in any worker.
    specs : sequence
        One picklable specification per chunk; chunk ``i`` is ``specs[i]``.
    workdir : path
        Work folder (see :func:`prepare_workdir`).
    stamp : str
        Fingerprint of the sweep (:func:`fingerprint`) stored in and checked against the manifest.
    client : distributed.Client, optional
        Use this client; otherwise one is made by :func:`dask_client` from ``scheduler``,
        ``n_workers`` and ``processes``, and closed at the end.
    progress : bool
        Show a progress bar (rich) on stderr.
    description : str
        Label of the progress bar.
    on_saved : callable, optional
        Called with the chunk index after each chunk file is written (e.g. for logging; an
        exception raised there stops the sweep, the chunks saved so far stay).

    Returns
    -------
    SweepReport

    Raises
    ------
    SweepError, InvalidInputError
        Before any work, leaving no work folder behind: foreign work folder, bad scheduler
        address, unreachable scheduler, bad ``n_workers``.
    """
    start = time.perf_counter()
    specs = list(specs)
    if not specs:
        raise InvalidInputError("specs: a sweep needs at least one chunk")
    workdir = Path(workdir)
    existed = workdir.exists()
    done, damaged = _check_workdir(workdir, stamp, len(specs), create=False)
    pending = [i for i in range(len(specs)) if i not in set(done)]
    computed: list[int] = []
    if pending:
        if client is None and scheduler is None:
            check_workers(n_workers)
        with contextlib.ExitStack() as stack:
            if client is None:
                client = stack.enter_context(
                    dask_client(scheduler, n_workers=n_workers, processes=processes))
            prepare_workdir(workdir, stamp, len(specs))
            try:
                computed = _run_pending(client, function, specs, pending, workdir, progress,
                                        description, len(done), on_saved, computed)
            except BaseException:
                if not existed and not computed:  # nothing to resume from: leave no folder
                    shutil.rmtree(workdir, ignore_errors=True)
                raise
    return SweepReport(workdir=workdir, n_chunks=len(specs), computed=tuple(computed),
                       reused=tuple(done), seconds=time.perf_counter() - start,
                       damaged=tuple(damaged))


def _run_pending(client, function, specs, pending, workdir, progress, description, n_done,
                 on_saved, computed: list[int]) -> list[int]:
    """Submit the pending chunks, save each as it finishes; appends to ``computed``."""
    from distributed import as_completed
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TimeElapsedColumn

    futures = {client.submit(function, specs[i], key=f"{description}-{workdir.name}-{i}-"
                             f"{os.getpid()}-{time.monotonic_ns()}", pure=False): i
               for i in pending}
    bar = Progress("[progress.description]{task.description}", BarColumn(), MofNCompleteColumn(),
                   TimeElapsedColumn(), disable=not progress, transient=False)
    try:
        with bar:
            task = bar.add_task(description, total=n_done + len(pending), completed=n_done)
            for future in as_completed(futures):
                index = futures[future]
                result = future.result()
                _write_npz_atomic(chunk_path(workdir, index),
                                  {k: np.asarray(v) for k, v in result.items()})
                future.release()
                computed.append(index)
                bar.advance(task)
                if on_saved is not None:
                    on_saved(index)
    finally:
        for future in futures:
            if not future.done():
                future.cancel()
    return computed


def load_chunks(workdir: str | Path, n_chunks: int) -> list[dict[str, np.ndarray]]:
    """Results of chunks ``0 .. n_chunks - 1`` in order; :class:`SweepError` if one is missing."""
    out = []
    for i in range(n_chunks):
        path = chunk_path(workdir, i)
        if not path.exists():
            raise SweepError(f"work folder {str(workdir)!r}: chunk {i} ({path.name}) is missing; "
                             f"run the sweep again to compute it")
        try:  # our own handle: np.load leaves a damaged file open
            with open(path, "rb") as handle, np.load(handle) as data:
                out.append({k: data[k] for k in data.files})
        except (OSError, ValueError, EOFError, zipfile.BadZipFile) as err:
            raise SweepError(f"work folder {str(workdir)!r}: {path.name} cannot be read "
                             f"({type(err).__name__}: {err}); run the sweep again to compute "
                             f"it anew") from None
    return out


def run_and_load(function: Callable[[Any], dict[str, np.ndarray]], specs: Sequence[Any],
                 workdir: str | Path | None, **options) -> tuple[SweepReport,
                                                             list[dict[str, np.ndarray]]]:
    """:func:`run_sweep` (``options`` are its keywords), then :func:`load_chunks`.

    With ``workdir=None`` the chunks go to a temporary folder removed afterwards (nothing to
    resume from); otherwise the sweep resumes from and stays in ``workdir``.

    Returns
    -------
    report : SweepReport
    chunks : list of dict
        Every chunk's arrays, in the order of ``specs``.
    """
    specs = list(specs)
    with contextlib.ExitStack() as stack:
        folder = Path(workdir) if workdir is not None else Path(stack.enter_context(
            tempfile.TemporaryDirectory(prefix="hybrid5-sweep-")))
        report = run_sweep(function, specs, folder, **options)
        return report, load_chunks(folder, len(specs))
