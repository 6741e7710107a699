r"""Compiled CasADi functions, cached on disk by design and function, for the hot paths.

A :class:`CompiledFunction` evaluates one CasADi function row by row over ``(N, k)`` numpy
arrays in C: CasADi's code generator writes the function, a small loop (:func:`batch_source`)
calls it once per row with pointers into the arrays (a C-contiguous ``(N, k)`` float array is
``N`` CasADi columns of ``k`` values back to back), and ``ctypes`` calls the loop. There is no
CasADi ``DM`` conversion and no ``map`` per call.

The shared library is built once with the system C compiler and kept in the cache folder
(:func:`cache_dir`) under a key of the design's :attr:`~hybrid5.kinematics.Design.digest`, the
function's name, the CasADi version, the compiler and its flags, the function's serialised
graph and the loop's text (so a changed formula never reuses an old library). Each entry is
``<name>-<key>.so`` and a JSON record holding the library's SHA-256; an entry whose record is
missing, whose checksum differs or which does not load is rebuilt, never trusted. A build
writes in a temporary folder of the cache and renames the library into place, so a reader
never sees half a file.

Environment: ``HYBRID5_CACHE`` (the cache folder, default ``$XDG_CACHE_HOME/hybrid5`` or
``~/.cache/hybrid5``), ``HYBRID5_COMPILE`` (``0``: never compile, every caller uses its
uncompiled code; ``1``: build at the first call; unset: build once worth it, see
:class:`HotFunction`), ``CC`` (the compiler, default ``cc``). Without a working compiler,
:func:`load` returns None and says so once in a :class:`RuntimeWarning`; callers then use
their uncompiled code (the same results).
"""

from __future__ import annotations

import ctypes
import hashlib
import json
import os
import shlex
import shutil
import subprocess
import tempfile
import threading
import warnings
from pathlib import Path

import casadi as ca
import numpy as np

from .files import write_json

__all__ = ["BATCH_LOOP", "FLAGS", "LIBRARY_FLAGS", "CompiledFunction", "HotFunction", "batch_source",
           "cache_dir", "cached_library", "compile_enabled", "compiler", "load", "load_source"]

#: Flags of every cached build (part of the key).
FLAGS = ("-O2", "-shared", "-fPIC")
#: Flags of :func:`cached_library` by default: the co-design NLP's generated C (~3.6 MB, one
#: function of ~74 000 lines) builds in 16 s wall (6.4 CPU s) unoptimised against 131 s wall
#: with ``-O1`` (load ~10), for a solve 0.5 s slower (docs/synthesis.md, "Speed").
LIBRARY_FLAGS = ("-O0", "-shared", "-fPIC")

_C_REAL_P = ctypes.POINTER(ctypes.c_double)
_lock = threading.Lock()
_warned: set[str] = set()


def cache_dir() -> Path:
    """The cache folder: ``$HYBRID5_CACHE``, else ``$XDG_CACHE_HOME/hybrid5``, else
    ``~/.cache/hybrid5`` (created on first build)."""
    if os.environ.get("HYBRID5_CACHE"):
        return Path(os.environ["HYBRID5_CACHE"])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "hybrid5"


def compile_enabled() -> bool:
    """False when ``HYBRID5_COMPILE=0``: nothing is compiled, the uncompiled code runs."""
    return os.environ.get("HYBRID5_COMPILE", "1").strip() != "0"


def compiler() -> list[str] | None:
    """The C compiler command (``$CC``, default ``cc``) as argv, or None when it is not found."""
    argv = shlex.split(os.environ.get("CC", "cc")) or ["cc"]
    return argv if shutil.which(argv[0]) else None


#: The loop around a CasADi-generated function (part of the cache key through its text).
BATCH_LOOP = """
/* hybrid5: {symbol} over n rows of C-contiguous (n, nnz) arrays */
int {symbol}_batch(long long int n, const double** in, double** out) {{
  static const long long int nnz_in[] = {{{offsets_in}}};
  static const long long int nnz_out[] = {{{offsets_out}}};
  const double* arg[{sz_arg}];
  double* res[{sz_res}];
  long long int iw[{sz_iw}];
  double w[{sz_w}];
  long long int i, k;
  for (i = 0; i < n; ++i) {{
    for (k = 0; k < {n_in}; ++k) arg[k] = in[k] + i * nnz_in[k];
    for (k = 0; k < {n_out}; ++k) res[k] = out[k] + i * nnz_out[k];
    if ({symbol}(arg, res, iw, w, 0)) return 1;
  }}
  return 0;
}}
"""


def batch_source(function: ca.Function, symbol: str) -> str:
    """C source of ``function`` (named ``symbol``) and of ``int <symbol>_batch(n, in, out)``.

    The loop (:data:`BATCH_LOOP`) calls the CasADi-generated ``symbol`` once per row ``i``, with
    input ``k`` at ``in[k] + i * nnz_in(k)`` and output ``k`` at ``out[k] + i * numel_out(k)``
    (outputs made dense); it returns the first nonzero status of a call (0 when every row
    succeeded). Inputs must be dense.
    """
    outputs = [ca.densify(o) for o in function.call(function.sx_in())]
    # common subexpressions eliminated: the AD graphs of the dynamics shrink by ~40 %
    renamed = ca.Function(symbol, function.sx_in(), outputs, function.name_in(),
                          function.name_out(), {"cse": True})
    gen = ca.CodeGenerator(f"{symbol}.c", {"with_header": False, "casadi_real": "double",
                                           "casadi_int": "long long int"})
    gen.add(renamed)
    loop = BATCH_LOOP.format(
        symbol=symbol, n_in=renamed.n_in(), n_out=renamed.n_out(),
        offsets_in=", ".join(str(renamed.nnz_in(k)) for k in range(renamed.n_in())),
        offsets_out=", ".join(str(renamed.nnz_out(k)) for k in range(renamed.n_out())),
        sz_arg=renamed.sz_arg() + 1, sz_res=renamed.sz_res() + 1, sz_iw=renamed.sz_iw() + 1,
        sz_w=renamed.sz_w() + 1)
    return gen.dump() + loop


def _sha256(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


class CompiledFunction:
    """One CasADi function compiled to a shared library, called on ``(N, k)`` numpy rows.

    Build it with :func:`load`. Calling it with one array per input, each ``(N, nnz_in(k))``
    (or ``(nnz_in(k),)`` for one row), returns one ``(N, numel_out(k))`` array per output;
    matrix outputs come dense, flattened column-major (CasADi's order).
    """

    def __init__(self, function: ca.Function, library: Path, symbol: str):
        self.function = function
        self.library = library
        self._lib = ctypes.CDLL(str(library))
        self._batch = getattr(self._lib, f"{symbol}_batch")
        self._batch.restype = ctypes.c_int
        self._batch.argtypes = [ctypes.c_longlong, ctypes.POINTER(_C_REAL_P),
                                ctypes.POINTER(_C_REAL_P)]
        self._nnz_in = [function.nnz_in(k) for k in range(function.n_in())]
        self._nnz_out = [function.numel_out(k) for k in range(function.n_out())]

    def __repr__(self) -> str:
        return f"CompiledFunction({self.function.name()!r}, {str(self.library)!r})"

    def __call__(self, *inputs: np.ndarray) -> list[np.ndarray]:
        if len(inputs) != len(self._nnz_in):
            raise TypeError(f"{self.function.name()}: expected {len(self._nnz_in)} inputs, "
                            f"got {len(inputs)}")
        rows = [np.ascontiguousarray(a, dtype=float).reshape(-1, k)
                for a, k in zip(inputs, self._nnz_in, strict=True)]
        n = rows[0].shape[0]
        for k, r in enumerate(rows):
            if r.shape[0] != n:
                raise ValueError(f"{self.function.name()}: input {k} has {r.shape[0]} rows, "
                                 f"input 0 has {n}")
        outputs = [np.empty((n, k)) for k in self._nnz_out]
        args = (_C_REAL_P * len(rows))(*(r.ctypes.data_as(_C_REAL_P) for r in rows))
        res = (_C_REAL_P * len(outputs))(*(o.ctypes.data_as(_C_REAL_P) for o in outputs))
        if self._batch(n, args, res):
            raise RuntimeError(f"compiled {self.function.name()!r} failed")
        return outputs


def _warn_once(what: str, message: str) -> None:
    if what not in _warned:
        _warned.add(what)
        warnings.warn(message, RuntimeWarning, stacklevel=3)


def _usable_compiler() -> list[str] | None:
    """The compiler, or None with ``HYBRID5_COMPILE=0`` or without one (said once)."""
    if not compile_enabled():
        return None
    cc = compiler()
    if cc is None:
        _warn_once("compiler", f"no C compiler found (CC={os.environ.get('CC', 'cc')!r}): "
                               "hybrid5 uses its uncompiled functions (same results, slower)")
    return cc


def load(function: ca.Function, digest: str, *, build: bool = True) -> CompiledFunction | None:
    """The compiled form of ``function`` from the cache, built and stored first if need be.

    Parameters
    ----------
    function : casadi.Function
        An SX function with dense inputs and outputs.
    digest : str
        Names what the function depends on: the design's
        :attr:`~hybrid5.kinematics.Design.digest`, plus any variant (``"...:exact"``).
    build : bool
        Build a missing or broken entry (seconds); with False only a valid cached entry is
        returned (callers that compile only once a batch is worth it ask first this way).

    Returns
    -------
    CompiledFunction or None
        None with ``HYBRID5_COMPILE=0``, without a compiler (said once in a warning), when the
        build fails (warned) or, with ``build=False``, when no valid entry is cached.
    """
    cc = _usable_compiler()
    if cc is None:
        return None
    name = function.name()
    symbol = f"hybrid5_{name}"
    # the serialised graph stands for the source (generating that takes 10-100x longer)
    key = hashlib.sha256(json.dumps({
        "digest": digest, "function": name, "casadi": ca.__version__, "compiler": cc,
        "flags": FLAGS, "graph": hashlib.sha256(function.serialize().encode()).hexdigest(),
        "loop": hashlib.sha256(BATCH_LOOP.encode()).hexdigest(),
    }, sort_keys=True).encode()).hexdigest()[:24]
    return _cached(name, key, symbol, cc, lambda: batch_source(function, symbol),
                   lambda library: CompiledFunction(function, library, symbol), build)


def load_source(name: str, source: str, *, build: bool = True) -> ctypes.CDLL | None:
    """A shared library compiled from hand-written C ``source``, cached like :func:`load`.

    The key is ``name``, the source's SHA-256, the compiler and :data:`FLAGS` (the source must
    not depend on a design). Returns the loaded library, or None as :func:`load` does.
    """
    cc = _usable_compiler()
    if cc is None:
        return None
    key = hashlib.sha256(json.dumps({
        "function": name, "compiler": cc, "flags": FLAGS,
        "source": hashlib.sha256(source.encode()).hexdigest(),
    }, sort_keys=True).encode()).hexdigest()[:24]
    return _cached(name, key, name, cc, lambda: source,
                   lambda library: ctypes.CDLL(str(library)), build)


def _cached(name, key, symbol, cc, source, make, build, flags=FLAGS):
    """The entry ``<name>-<key>`` of the cache made by ``make(library)``, built from
    ``source()`` with ``flags`` first when missing or broken (and ``build``); None when that
    fails (warned)."""
    folder = cache_dir()
    library = folder / f"{name}-{key}.so"
    record = folder / f"{name}-{key}.json"
    with _lock:
        loaded = _load_entry(library, record, make)
        if loaded is not None or not build:
            return loaded
        try:
            _build(source(), cc, folder, library, record, symbol, flags=flags)
        except (OSError, subprocess.CalledProcessError) as err:
            detail = getattr(err, "stderr", "") or err
            _warn_once(f"build {name}", f"compiling {name!r} failed ({str(detail)[:300]}); "
                                        "hybrid5 uses the uncompiled function (same results)")
            return None
        loaded = _load_entry(library, record, make)
    if loaded is None:
        _warn_once(f"load {name}", f"the library {name!r} just built does not load; hybrid5 "
                                   "uses the uncompiled function (same results)")
    return loaded


def _load_entry(library: Path, record: Path, make):
    """A cached entry if its record and checksum hold and it loads; a broken one is removed."""
    if not library.exists():
        return None
    try:
        expected = json.loads(record.read_text())["sha256"]
        if expected != _sha256(library):
            raise ValueError("checksum mismatch")
        return make(library)
    except (OSError, ValueError, KeyError, TypeError, AttributeError, RuntimeError):
        library.unlink(missing_ok=True)
        record.unlink(missing_ok=True)
        return None


def _build(source: str, cc: list[str], folder: Path, library: Path, record: Path,
           symbol: str, *, flags: tuple[str, ...] = FLAGS) -> None:
    folder.mkdir(parents=True, exist_ok=True)
    with tempfile.TemporaryDirectory(dir=folder, prefix=".build-") as tmp:
        src = Path(tmp) / f"{symbol}.c"
        src.write_text(source)
        out = Path(tmp) / library.name
        subprocess.run([*cc, *flags, "-o", str(out), str(src), "-lm"], check=True,
                       capture_output=True, text=True)
        # the record first: a reader that finds the library always finds its checksum
        write_json(record, {"sha256": _sha256(out), "function": symbol,
                            "casadi": ca.__version__, "flags": list(flags)})
        os.replace(out, library)


class HotFunction:
    """A CasADi function on ``(N, k)`` numpy rows, compiled (:func:`load`) once it is worth it.

    The first call takes a valid cached library if there is one. Otherwise calls go to
    ``fallback`` (the caller's uncompiled code: same results) until ``build_after`` rows have
    gone through it, and then the library is built (seconds) and used from then on, here and
    in later processes. ``build_after=0``, or ``HYBRID5_COMPILE=1``, builds on the first call;
    ``HYBRID5_COMPILE=0`` never compiles.

    Parameters
    ----------
    function : casadi.Function
        SX function with dense inputs.
    digest : str
        What it depends on (see :func:`load`).
    fallback : callable
        ``fallback(*rows) -> list of (N, numel_out(k)) arrays``.
    build_after : int
        Rows evaluated by ``fallback`` before a build pays (a build takes about a second for
        the kinematics and several for the dynamics; a cache hit about 0.01-0.1 s).
    """

    def __init__(self, function: ca.Function, digest: str, fallback, *, build_after: int = 0):
        self.function, self.digest, self.fallback = function, digest, fallback
        self.build_after = int(build_after)
        self.compiled: CompiledFunction | None = None
        self._rows = 0
        self._looked = self._built = False

    def __getstate__(self) -> dict:
        # a loaded library does not travel: the receiving process looks in its own cache
        return {**self.__dict__, "compiled": None, "_looked": False, "_built": False}

    def __call__(self, *rows: np.ndarray) -> list[np.ndarray]:
        if self.compiled is None and not self._built:
            eager = self.build_after <= self._rows or os.environ.get("HYBRID5_COMPILE") == "1"
            if eager or not self._looked:
                self._looked, self._built = True, eager
                self.compiled = load(self.function, self.digest, build=eager)
        if self.compiled is not None:
            return self.compiled(*rows)
        self._rows += np.shape(rows[0])[0] if np.ndim(rows[0]) > 1 else 1
        return self.fallback(*rows)


def cached_library(name: str, key: dict, source, *, check=None,
                   flags: tuple[str, ...] = LIBRARY_FLAGS) -> Path | None:
    """A shared library built from generated C source, cached on disk under a key.

    The entry is ``<name>-<hash>.so`` with its JSON record (the library's SHA-256) in
    :func:`cache_dir`, the hash covering ``key`` (what the code depends on: e.g. the design's
    digest and the hash of a function's serialised graph), the CasADi version, the compiler and
    ``flags``. An entry whose record is missing, whose checksum differs or that ``check``
    rejects is removed and rebuilt, never trusted; a build is atomic (:func:`load`).

    Parameters
    ----------
    name : str
        File-name stem (letters, digits, ``_``).
    key : dict
        JSON-serialisable description of everything the source depends on.
    source : callable
        ``source() -> str``: the C text, called only when the entry must be (re)built.
    check : callable, optional
        ``check(path)`` raises (``RuntimeError``, ``OSError``) when the library is unusable,
        e.g. by loading it; the entry is then rebuilt once.
    flags : tuple of str
        Compiler flags (part of the key).

    Returns
    -------
    Path or None
        The library; None with ``HYBRID5_COMPILE=0``, without a compiler (warned once) or when
        the build fails (warned): the caller then uses its uncompiled code.
    """
    cc = _usable_compiler()
    if cc is None:
        return None
    digest = hashlib.sha256(json.dumps({"key": key, "casadi": ca.__version__, "compiler": cc,
                                        "flags": flags}, sort_keys=True).encode()).hexdigest()[:24]

    def accepted(library: Path) -> Path:
        if check is not None:
            check(library)
        return library

    return _cached(name, digest, name, cc, source, accepted, True, flags=flags)
