r"""The grid of a workspace map: tool-tip nodes, the validated configuration, default bounds."""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np

from hybrid5.kinematics import InvalidInputError, Robot
from hybrid5.kinematics.errors import finite_float

#: Default grid resolution (m), coarse swing step and swing tolerance (rad).
DEFAULT_RESOLUTION = 0.01
DEFAULT_SWING_STEP = 0.1
DEFAULT_SWING_TOL = 1e-6
#: Grid nodes per Dask chunk.
DEFAULT_CHUNK_SIZE = 50_000
#: Refuse grids larger than this (a mistyped resolution would otherwise run for days).
MAX_POINTS = 200_000_000
#: Joint samples per drive axis for the first guess of the default bounds.
BOUNDS_SAMPLES = 31
#: Grid cells added around the sampled workspace, and per retry on a face that is not clear.
BOUNDS_PAD_CELLS = 3

#: Names of the grid axes (and of the map's coordinates), in order.
AXIS_NAMES = ("x", "y", "z")


@dataclass(frozen=True)
class Grid:
    """A regular grid of tool-tip positions: nodes ``lower + resolution * k`` along each axis.

    Attributes
    ----------
    lower : (3,) tuple of float
        First node along x, y, z (m).
    shape : (3,) tuple of int
        Nodes along x, y, z.
    resolution : float
        Node spacing (m), the same along every axis.
    """

    lower: tuple[float, float, float]
    shape: tuple[int, int, int]
    resolution: float

    @classmethod
    def from_bounds(cls, lower, upper, resolution: float) -> Grid:
        """Nodes from ``lower`` up to at most ``upper`` (+ 1e-9 of a cell) in steps of ``resolution``.

        Raises
        ------
        InvalidInputError
            Non-finite bounds, ``resolution <= 0``, an empty box (``upper <= lower`` on an
            axis, named) or more than :data:`MAX_POINTS` nodes.
        """
        res = finite_float(resolution, "resolution")
        if res <= 0:
            raise InvalidInputError(f"resolution = {resolution!r} m: must be > 0")
        lo = [finite_float(v, f"lower bound of {a}") for v, a in zip(_three(lower, "lower"), AXIS_NAMES,
                                                                 strict=True)]
        hi = [finite_float(v, f"upper bound of {a}") for v, a in zip(_three(upper, "upper"), AXIS_NAMES,
                                                                 strict=True)]
        for a, lv, hv in zip(AXIS_NAMES, lo, hi, strict=True):
            if not hv > lv:
                raise InvalidInputError(f"empty box: {a} from {lv!r} m to {hv!r} m; the upper "
                                        f"bound must exceed the lower bound")
        counts = [math.floor((hv - lv) / res + 1e-9) + 1 for lv, hv in zip(lo, hi, strict=True)]
        total = math.prod(counts)
        if total > MAX_POINTS:
            raise InvalidInputError(
                f"resolution = {res!r} m gives {counts[0]} x {counts[1]} x {counts[2]} = {total:.3g} "
                f"nodes, more than the limit of {MAX_POINTS:.3g}; use a coarser resolution")
        return cls(tuple(lo), tuple(counts), res)

    @property
    def size(self) -> int:
        return math.prod(self.shape)

    @property
    def axes(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Node coordinates along x, y, z (m)."""
        return tuple(lv + self.resolution * np.arange(n)
                     for lv, n in zip(self.lower, self.shape, strict=True))

    @property
    def upper(self) -> tuple[float, float, float]:
        """Last node along x, y, z (m)."""
        return tuple(float(a[-1]) for a in self.axes)

    @property
    def cell_volume(self) -> float:
        return self.resolution**3

    def points(self, start: int, stop: int) -> np.ndarray:
        """Tool-tip positions (m) of the nodes with flat (C order) indices ``start .. stop - 1``."""
        idx = np.unravel_index(np.arange(start, stop), self.shape)
        return np.column_stack([lv + self.resolution * i
                                for lv, i in zip(self.lower, idx, strict=True)])


def _three(values, what: str) -> tuple:
    seq = tuple(np.ravel(np.asarray(values, dtype=object)))
    if len(seq) != 3:
        raise InvalidInputError(f"{what}: expected 3 values (x, y, z), got {values!r}")
    return seq


@dataclass(frozen=True)
class WorkspaceConfig:
    """What a workspace map depends on, validated.

    Attributes
    ----------
    alpha, beta : float
        Swing and roll of every pose of the map (rad).
    grid : Grid
        Tool-tip nodes.
    swing_step, swing_tol : float
        Coarse march step and bisection tolerance of the swing range (rad).
    chunk_size : int
        Nodes per Dask chunk.
    stiffness : bool
        Also map the first natural frequency and the smallest tool stiffness
        (:data:`~.fields.STIFFNESS_FIELDS`).
    """

    alpha: float
    beta: float
    grid: Grid
    swing_step: float = DEFAULT_SWING_STEP
    swing_tol: float = DEFAULT_SWING_TOL
    chunk_size: int = DEFAULT_CHUNK_SIZE
    stiffness: bool = False

    @classmethod
    def make(cls, robot: Robot, *, alpha: float = 0.0, beta: float = 0.0,
             resolution: float = DEFAULT_RESOLUTION, lower=None, upper=None,
             swing_step: float = DEFAULT_SWING_STEP, swing_tol: float = DEFAULT_SWING_TOL,
             chunk_size: int = DEFAULT_CHUNK_SIZE, stiffness: bool = False) -> WorkspaceConfig:
        """Validate the options; without ``lower``/``upper`` use :func:`default_bounds`.

        Raises
        ------
        InvalidInputError
            Naming the option, its value and the limit: ``alpha`` outside the design's swing
            range, non-finite ``beta``, ``resolution <= 0``, an empty box, ``swing_step`` or
            ``swing_tol`` not > 0 (or ``swing_tol >= swing_step``), ``chunk_size < 1``, only
            one of ``lower``/``upper`` given.
        """
        lim = robot.design.limits
        a = finite_float(alpha, "alpha")
        if not lim.alpha_min <= a <= lim.alpha_max:
            raise InvalidInputError(f"alpha = {a!r} rad is outside the design's swing range "
                                    f"[{lim.alpha_min!r}, {lim.alpha_max!r}] rad")
        b = finite_float(beta, "beta")
        step = finite_float(swing_step, "swing_step")
        tol = finite_float(swing_tol, "swing_tol")
        if not step > 0:
            raise InvalidInputError(f"swing_step = {swing_step!r} rad: must be > 0")
        if not 0 < tol < step:
            raise InvalidInputError(f"swing_tol = {swing_tol!r} rad: must be > 0 and < "
                                    f"swing_step = {step!r} rad")
        if isinstance(chunk_size, bool) or not isinstance(chunk_size, int) or chunk_size < 1:
            raise InvalidInputError(f"chunk_size = {chunk_size!r}: must be an integer >= 1")
        if not isinstance(stiffness, bool):
            raise InvalidInputError(f"stiffness = {stiffness!r}: expected True or False")
        if (lower is None) != (upper is None):
            raise InvalidInputError("lower and upper: give both bounds or neither")
        if lower is None:
            res = finite_float(resolution, "resolution")
            if res <= 0:
                raise InvalidInputError(f"resolution = {resolution!r} m: must be > 0")
            grid = default_bounds(robot, a, b, res)
        else:
            grid = Grid.from_bounds(lower, upper, resolution)
        return cls(a, b, grid, step, tol, chunk_size, stiffness)

    @property
    def n_chunks(self) -> int:
        return -(-self.grid.size // self.chunk_size)

    def as_dict(self) -> dict:
        out = asdict(self)
        out["grid"] = asdict(self.grid)
        return out


def face_reachable(robot: Robot, grid: Grid, alpha: float, beta: float) -> list[bool]:
    """For the faces (x-, x+, y-, y+, z-, z+) of the grid: does any node reach the pose?

    The check of :func:`default_bounds`: a grid whose six faces hold no reachable node at
    ``(alpha, beta)`` (rad) encloses the whole reachable workspace.
    """
    axes = grid.axes
    out = []
    for dim in range(3):
        others = [axes[d] for d in range(3) if d != dim]
        a, b = (m.ravel() for m in np.meshgrid(*others, indexing="ij"))
        for value in (axes[dim][0], axes[dim][-1]):
            cols = [a, b]
            cols.insert(dim, np.full(a.shape, value))
            poses = np.column_stack([*cols, np.full(a.shape, alpha), np.full(a.shape, beta)])
            out.append(bool(robot.reachability(poses).reachable.any()))
    return out


def default_bounds(robot: Robot, alpha: float, beta: float, resolution: float) -> Grid:
    """A grid at ``resolution`` that encloses every reachable tool tip at ``(alpha, beta)``.

    First guess: the extent of the tool tips of a :data:`BOUNDS_SAMPLES`\\ :sup:`3` grid of drive
    angles (forward kinematics, reachable ones only), widened by :data:`BOUNDS_PAD_CELLS` cells
    and snapped outward to multiples of ``resolution``. Then the proof: every node of the six
    outer faces is checked, and a face with a reachable node is pushed out by
    :data:`BOUNDS_PAD_CELLS` cells until no face node is reachable. The reachable workspace is
    connected, so a grid with no reachable node on its faces cuts nothing of it off (at the
    grid's resolution).
    """
    lim = robot.design.limits
    t = np.linspace(lim.theta_min, lim.theta_max, BOUNDS_SAMPLES)
    thetas = np.stack(np.meshgrid(t, t, t, indexing="ij"), axis=-1).reshape(-1, 3)
    joints = np.column_stack([thetas, np.full(len(thetas), alpha), np.full(len(thetas), beta)])
    tips = robot.fk(joints)[:, :3]
    tips = tips[~np.isnan(tips[:, 0])]
    pad = BOUNDS_PAD_CELLS
    low = np.floor(tips.min(axis=0) / resolution) - pad
    high = np.ceil(tips.max(axis=0) / resolution) + pad
    for _ in range(100):
        grid = Grid.from_bounds(low * resolution, high * resolution, resolution)
        faces = face_reachable(robot, grid, alpha, beta)
        if not any(faces):
            return grid
        for f, hit in enumerate(faces):
            if hit:
                dim, side = divmod(f, 2)
                if side:
                    high[dim] += pad
                else:
                    low[dim] -= pad
    raise InvalidInputError(f"default bounds: the reachable workspace does not fit in "
                            f"{grid.shape} nodes at resolution {resolution!r} m")  # pragma: no cover

