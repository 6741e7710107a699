r"""Cycle-time maps: the time-optimal standard pick-and-place cycle over a grid of cycle centres.

At every centre :math:`c = (c_x, c_y, c_z)` of a horizontal grid (fixed :math:`c_z`), the
standard 25/305/25 mm cycle (:func:`hybrid5.optim.paths.standard_cycle`: up 25 mm, across
305 mm along +x, down 25 mm, corners blended with 12.5 mm arcs, roll 0 to 90°, swing 0) is timed
by the time-optimal path parameterisation of :func:`hybrid5.optim.topp.topp` under the design's
joint torque and speed limits (``MotionLimits.from_design``) with the exact dynamics, from rest to rest.

The cycle time is A->B plus B->A, twice the outward move: exact without friction, so designs
with friction are refused. Both are the rule of :mod:`hybrid5.optim.cycle`, whose
:class:`~hybrid5.optim.cycle.CycleTimer` times every centre here as it times the synthesis's
designs; this module only maps it over the centres.

Each centre gets a status: ``ok`` (0), ``outside`` (1: some pose of the path is unreachable),
``infeasible`` (2: the limits admit no motion), ``failed`` (3: the solver broke down); the time is
NaN unless ``ok``. Centres are computed in chunks on Dask and saved as they finish
(:mod:`.sweep`), like the workspace map. The per-centre solver is a parameter
(:class:`CycleSolver`), so another timing law can be mapped the same way.
"""

from __future__ import annotations

import enum
import math
from dataclasses import asdict, dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np
import xarray as xr

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.errors import finite_float
from hybrid5.optim.cycle import DEFAULT_JERK_GRIDPOINTS, CycleTimer
from hybrid5.optim.status import InfeasibleError, SolverError
from hybrid5.optim.topp import DEFAULT_GRIDPOINTS

from . import sweep
from .workspace import default_bounds

#: Default grid spacing of the cycle centres (m) and their height (m).
DEFAULT_RESOLUTION = 0.05
DEFAULT_Z = -0.85
#: Centres per Dask chunk.
DEFAULT_CHUNK_SIZE = 16
#: Uniform gridpoints (before refinement) of each centre's TOPP: the TOPP layer's default.
MAP_GRIDPOINTS = DEFAULT_GRIDPOINTS


class CycleStatus(enum.IntEnum):
    """Outcome at one cycle centre."""

    OK = 0
    OUTSIDE = 1  #: a pose of the cycle is outside the workspace
    INFEASIBLE = 2  #: the limits admit no motion along the path
    FAILED = 3  #: the solver broke down


@dataclass(frozen=True)
class CycleConfig:
    """Validated cycle-map options: centre grid ``cx`` x ``cy`` at height ``cz`` (m)."""

    cx: tuple[float, ...]
    cy: tuple[float, ...]
    cz: float
    chunk_size: int = DEFAULT_CHUNK_SIZE

    @classmethod
    def make(cls, robot: Robot, *, z: float = DEFAULT_Z, resolution: float = DEFAULT_RESOLUTION,
             lower=None, upper=None, chunk_size: int = DEFAULT_CHUNK_SIZE) -> CycleConfig:
        """Centres every ``resolution`` from ``lower`` to ``upper`` (``(x, y)``, m).

        Default bounds: the x-y extent of the workspace at swing 0 (:func:`.workspace.default_bounds`),
        which holds every centre whose cycle can be reachable.

        Raises
        ------
        InvalidInputError
            ``resolution <= 0``, non-finite ``z``, an empty box (the axis named), one bound only,
            ``chunk_size < 1``.
        """
        res = finite_float(resolution, "resolution")
        if res <= 0:
            raise InvalidInputError(f"resolution = {resolution!r} m: must be > 0")
        cz = finite_float(z, "z")
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise InvalidInputError(f"chunk_size = {chunk_size!r}: must be an integer >= 1")
        if (lower is None) != (upper is None):
            raise InvalidInputError("lower and upper: give both bounds or neither")
        if lower is None:
            grid = default_bounds(robot, 0.0, 0.0, res)
            lower, upper = grid.lower[:2], grid.upper[:2]
        lower, upper = np.asarray(lower, dtype=float), np.asarray(upper, dtype=float)
        if lower.shape != (2,) or upper.shape != (2,):
            raise InvalidInputError(f"lower, upper: expected 2 values (x, y) each, got "
                                    f"{lower.tolist()} and {upper.tolist()}")
        axes = []
        for name, lo, hi in zip(("x", "y"), lower, upper, strict=True):
            lo, hi = finite_float(lo, f"lower bound of {name}"), finite_float(hi, f"upper bound of {name}")
            if not hi > lo:
                raise InvalidInputError(f"empty box: {name} from {lo!r} m to {hi!r} m; the upper "
                                        f"bound must exceed the lower bound")
            n = math.floor((hi - lo) / res + 1e-9) + 1
            axes.append(tuple(float(v) for v in lo + res * np.arange(n)))
        return cls(axes[0], axes[1], cz, chunk_size)

    @property
    def centres(self) -> np.ndarray:
        """All centres, (N, 3) in C order over (cx, cy)."""
        x, y = np.meshgrid(self.cx, self.cy, indexing="ij")
        return np.column_stack([x.ravel(), y.ravel(), np.full(x.size, self.cz)])


class CycleSolver:
    """Times the standard cycle at given centres: ``solver(centres) -> (time, status)``.

    The solver of :func:`topp_cycle_times`: the time-optimal TOPP of
    :class:`hybrid5.optim.cycle.CycleTimer` (compiled dynamics, :data:`MAP_GRIDPOINTS` uniform
    gridpoints, refined until verified) under the design's torque and speed limits; objects are
    built once per worker process and kept.

    Raises
    ------
    InvalidInputError
        The design has friction (:func:`hybrid5.optim.cycle.require_frictionless`).
    """

    def __init__(self, design: Design, *, jerk: bool = False):
        self.timer = CycleTimer(design, jit=True, jerk=jerk)
        self.n_gridpoints = DEFAULT_JERK_GRIDPOINTS if jerk else MAP_GRIDPOINTS

    def time(self, centre) -> tuple[float, CycleStatus]:
        """Time-optimal cycle time A->B->A (s) at one centre and its status (NaN unless ok)."""
        try:
            joint_path = self.timer.path(centre)
        except InfeasibleError:
            return math.nan, CycleStatus.OUTSIDE
        try:
            timed = self.timer.time(joint_path, n_gridpoints=self.n_gridpoints, warn=False)
        except InfeasibleError:
            return math.nan, CycleStatus.INFEASIBLE
        except SolverError:
            return math.nan, CycleStatus.FAILED
        return timed.cycle_time, CycleStatus.OK

    def __call__(self, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        times = np.full(len(centres), np.nan)
        status = np.zeros(len(centres), dtype=np.int8)
        for i, centre in enumerate(centres):  # one optimisation per centre
            times[i], s = self.time(centre)
            status[i] = int(s)
        return times, status


def thread_solver(design_toml: str, jerk: bool = False) -> CycleSolver:
    """The :class:`CycleSolver` of a design file's text, built once per worker thread
    (:func:`.sweep.per_thread`)."""
    return sweep.per_thread("cycle solver", (design_toml, bool(jerk)), lambda: CycleSolver(
        Design.from_toml(design_toml, source="cycle map"), jerk=jerk))


def topp_cycle_times(design_toml: str, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The default per-centre solver: TOPP cycle times (s) and :class:`CycleStatus` codes."""
    return thread_solver(design_toml)(centres)


def jerk_cycle_times(design_toml: str, centres: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The jerk-limited per-centre solver: cycle times (s) on smooth blends under the design's
    ``[drives] max_jerk`` as well, and :class:`CycleStatus` codes."""
    return thread_solver(design_toml, jerk=True)(centres)


@dataclass(frozen=True)
class _ChunkSpec:
    solver: object
    design_toml: str
    centres: np.ndarray


def _cycle_chunk(spec: _ChunkSpec) -> dict[str, np.ndarray]:
    times, status = spec.solver(spec.design_toml, spec.centres)
    return {"cycle_time": np.asarray(times, dtype=float), "status": np.asarray(status, np.int8)}


def cycle_map(design: Design, config: CycleConfig, *, solver=topp_cycle_times,
              workdir: str | Path | None = None, client=None, scheduler: str | None = None,
              n_workers: int | None = None, processes: bool = True, progress: bool = False,
              on_saved=None) -> xr.Dataset:
    """The cycle-time map of ``design`` over ``config``'s centres, in chunks on Dask.

    Parameters
    ----------
    solver : callable
        ``solver(design_toml, centres (n, 3)) -> (cycle_time (n,), status (n,))``, a picklable
        module-level function; default :func:`topp_cycle_times`.
    workdir, client, scheduler, n_workers, processes, progress, on_saved
        As :func:`hybrid5.studies.workspace.workspace_map`.

    Returns
    -------
    xarray.Dataset
        Coordinates ``cx``, ``cy`` (m); ``cycle_time`` (s, NaN unless ok) and ``status``
        (:class:`CycleStatus`); attributes ``cz`` (m), ``design``, ``design_toml``, ``solver``,
        ``hybrid5_version``.
    """
    if not isinstance(design, Design):
        raise InvalidInputError(f"design: expected a Design, got {type(design).__name__}")
    toml = design.to_toml()
    centres = config.centres
    specs = [_ChunkSpec(solver, toml, centres[i:i + config.chunk_size])
             for i in range(0, len(centres), config.chunk_size)]
    name = f"{getattr(solver, '__module__', '?')}.{getattr(solver, '__qualname__', repr(solver))}"
    stamp = sweep.fingerprint("cyclemap", toml, asdict(config), name, version("hybrid5"))
    _, chunks = sweep.run_and_load(_cycle_chunk, specs, workdir, stamp=stamp, client=client,
                                   scheduler=scheduler, n_workers=n_workers, processes=processes,
                                   progress=progress, description="cyclemap", on_saved=on_saved)
    shape = (len(config.cx), len(config.cy))
    times = np.concatenate([c["cycle_time"] for c in chunks]).reshape(shape)
    status = np.concatenate([c["status"] for c in chunks]).reshape(shape)
    return xr.Dataset(
        {"cycle_time": (("cx", "cy"), times, {
            "long_name": "time-optimal standard cycle time A->B->A (25/305/25 mm, rest to rest)",
            "units": "s"}),
         "status": (("cx", "cy"), status, {
             "long_name": "outcome at the centre", "units": "1",
             "flag_values": np.array([int(s) for s in CycleStatus], dtype=np.int8),
             "flag_meanings": " ".join(s.name.lower() for s in CycleStatus)})},
        coords={"cx": ("cx", np.array(config.cx), {"units": "m", "long_name": "cycle centre x"}),
                "cy": ("cy", np.array(config.cy), {"units": "m", "long_name": "cycle centre y"})},
        attrs={"title": f"hybrid5 cycle-time map of design {design.name!r}",
               "design": design.name, "design_toml": toml, "cz": config.cz, "cz_units": "m",
               "solver": name,
               "hybrid5_version": version("hybrid5")})
