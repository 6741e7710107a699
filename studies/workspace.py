r"""Workspace maps: reachability, conditioning, acceleration capability and swing range on a grid.

On a 3-D grid of tool-tip positions :math:`P = (x, y, z)` with the wrist at fixed
:math:`(\alpha, \beta)`, every node gets

``reachable``, ``reason``
    whether the pose :math:`(x, y, z, \alpha, \beta)` is reachable, and if not the first failing
    condition (:class:`hybrid5.kinematics.Reason`: assembly, drive range, ball-joint cone, swing
    range), from :meth:`Robot.reachability <hybrid5.kinematics.Robot.reachability>`.
``inverse_condition``
    :math:`1/\kappa(J_p) = \sigma_\min/\sigma_\max` of the delta's platform Jacobian
    :math:`J_p = \partial O_3/\partial\theta` (:func:`hybrid5.kinematics.delta.inverse_condition`).
``accel_capability``
    :math:`a_\max`, the radius of the largest ball of tool-tip accelerations that the drives can
    produce from rest within their peak joint torques, gravity included, the wrist held
    (:math:`\ddot\alpha = \ddot\beta = 0`). From rest the velocity terms vanish and, with the
    wrist held, the tool tip accelerates with the platform, :math:`\ddot\theta = J_p^{-1}a`, so

    .. math::
        \tau = M(q)\begin{pmatrix} J_p^{-1} a \\ 0 \\ 0\end{pmatrix} + g(q) = K a + g(q),
        \qquad K = M_{:, 1:3}(q)\,J_p^{-1} \quad (5\times 3),

    (the first three columns of :math:`M J_\text{tool}^{-1}`, :math:`J_\text{tool}` of
    :meth:`Robot.tool_jacobian <hybrid5.kinematics.Robot.tool_jacobian>`). Over the ball
    :math:`|a| \le r` the largest :math:`|\tau_j|` is :math:`\lVert K_j\rVert r + |g_j|`, hence

    .. math:: a_\max = \min_j \frac{\tau_{\max,j} - |g_j(q)|}{\lVert K_j\rVert},

    with :math:`\tau_{\max,j} = N_j\,\tau_{\text{motor},j}` (``design.drives.peak_torque``); a
    joint with :math:`K_j = 0` (the roll) does not bound it, and :math:`a_\max = 0` where gravity
    alone exceeds a limit. :math:`M` and :math:`g` are the exact Lagrangian model of
    :class:`hybrid5.kinematics.dynamics.Dynamics` (seed paper eqs. 18-24), compiled once.
``swing_min``, ``swing_max``
    the interval of swing angles containing the map's :math:`\alpha` over which the pose stays
    reachable with the tool tip held at the node: a march outward from :math:`\alpha` in steps of
    ``swing_step`` (default 0.1 rad) until a pose fails or the swing limit is met, then bisection
    of the last step to ``swing_tol`` (default 1e-6 rad), for all nodes at once. A gap in the
    reachable swing angles narrower than ``swing_step`` can be stepped over.
``torque_margin``
    the static margin :math:`\min_j (\tau_{\max,j} - |g_j(q)|)/\tau_{\max,j}` (1 with no load,
    negative where the robot cannot hold itself).

Unreachable nodes get NaN in every float field. The grid is split into chunks computed on Dask
and saved as they finish (:mod:`.sweep`), so an interrupted map resumes where it stopped; the
result is an :class:`xarray.Dataset` (:func:`workspace_map`) and derived numbers come from
:func:`summarize`: volumes, the global conditioning index, and the largest upright cylinder and
axis-aligned box meeting thresholds (see :func:`largest_cylinder`, :func:`largest_box`).
"""

from __future__ import annotations

import functools
import math
import threading
from dataclasses import asdict, dataclass
from importlib.metadata import version
from pathlib import Path

import casadi as ca
import numpy as np
import xarray as xr

from hybrid5.kinematics import Design, InvalidInputError, Reason, Robot, delta, wrist
from hybrid5.kinematics.dynamics import GRAVITY, Dynamics, compile_function
from hybrid5.kinematics.errors import finite_float

from . import sweep
from ._files import atomic_path

#: Default thresholds of the derived region: inverse condition number and a_max (m/s²).
DEFAULT_K_MIN = 0.3
DEFAULT_A_REQ = 5.0 * GRAVITY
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

FIELDS = ("reachable", "reason", "inverse_condition", "accel_capability", "swing_min",
          "swing_max", "torque_margin")
_FLOAT_FIELDS = FIELDS[2:]

VARIABLE_ATTRS = {
    "reachable": {"long_name": "pose reachable (1) or not (0)", "units": "1"},
    "reason": {
        "long_name": "first failing reachability condition (0 = reachable)", "units": "1",
        "flag_values": np.array([int(r) for r in Reason], dtype=np.int8),
        "flag_meanings": " ".join(r.name.lower() for r in Reason),
    },
    "inverse_condition": {"long_name": "inverse condition number of the delta Jacobian",
                          "units": "1"},
    "accel_capability": {
        "long_name": "radius of the ball of tool-tip accelerations reachable from rest within "
                     "the peak joint torques, gravity included, wrist held", "units": "m s-2"},
    "swing_min": {"long_name": "lower end of the reachable swing interval with the tool tip "
                               "held", "units": "rad"},
    "swing_max": {"long_name": "upper end of the reachable swing interval with the tool tip "
                               "held", "units": "rad"},
    "torque_margin": {"long_name": "static torque margin min_j (tau_max_j - |g_j|) / tau_max_j",
                      "units": "1"},
}
AXIS_NAMES = ("x", "y", "z")


# --- grid and configuration ----------------------------------------------------------------------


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
    """

    alpha: float
    beta: float
    grid: Grid
    swing_step: float = DEFAULT_SWING_STEP
    swing_tol: float = DEFAULT_SWING_TOL
    chunk_size: int = DEFAULT_CHUNK_SIZE

    @classmethod
    def make(cls, robot: Robot, *, alpha: float = 0.0, beta: float = 0.0,
             resolution: float = DEFAULT_RESOLUTION, lower=None, upper=None,
             swing_step: float = DEFAULT_SWING_STEP, swing_tol: float = DEFAULT_SWING_TOL,
             chunk_size: int = DEFAULT_CHUNK_SIZE) -> WorkspaceConfig:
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
        if (lower is None) != (upper is None):
            raise InvalidInputError("lower and upper: give both bounds or neither")
        if lower is None:
            res = finite_float(resolution, "resolution")
            if res <= 0:
                raise InvalidInputError(f"resolution = {resolution!r} m: must be > 0")
            grid = default_bounds(robot, a, b, res)
        else:
            grid = Grid.from_bounds(lower, upper, resolution)
        return cls(a, b, grid, step, tol, chunk_size)

    @property
    def n_chunks(self) -> int:
        return -(-self.grid.size // self.chunk_size)

    def as_dict(self) -> dict:
        out = asdict(self)
        out["grid"] = asdict(self.grid)
        return out


def _face_reachable(robot: Robot, grid: Grid, alpha: float, beta: float) -> list[bool]:
    """For the faces (x-, x+, y-, y+, z-, z+) of the grid: does any node reach the pose?"""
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
        faces = _face_reachable(robot, grid, alpha, beta)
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


# --- the per-node fields --------------------------------------------------------------------------


class PointEvaluator:
    """Evaluates every field of the map at tool-tip positions, for one design.

    Parameters
    ----------
    design : Design
    jit : bool
        Compile the gravity and mass-matrix function with the system C compiler (CasADi JIT,
        about a second, once per object; same values).

    Notes
    -----
    :meth:`fields` is vectorised: one call of the closed-form kernels and one call of the
    compiled CasADi function :math:`q \\mapsto (g(q), M_{:,1:3}(q))` per batch.
    """

    def __init__(self, design: Design, *, jit: bool = True):
        self.robot = Robot(design)
        self.design = design
        dynamics = Dynamics(self.robot, jit=jit)
        q = ca.SX.sym("q", 5)
        symbolic = dynamics.symbolic
        function = ca.Function("static_capability", [q],
                               [symbolic.gravity(q), symbolic.mass_matrix(q)[:, :3]],
                               ["q"], ["g", "M3"])
        self._capability = compile_function(function, jit)
        self.peak_torque = np.asarray(design.drives.peak_torque, dtype=float)

    def gravity_and_coupling(self, joints: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """``g(q)`` (N, 5) in N·m and ``K = M[:, :3] J_p^-1`` (N, 5, 3) in N·m/(m/s²).

        ``joints`` must be reachable (N, 5) rows.
        """
        n = joints.shape[0]
        g, m3 = self._capability.call([ca.DM(joints.T)])
        g = np.asarray(g).T
        m3 = np.asarray(m3).reshape(5, n, 3).transpose(1, 0, 2)
        geo = self.robot.design.geometry
        thetas = tuple(joints[:, i] for i in range(3))
        p, _ = delta.platform_fk(*thetas, geo.delta_offset, geo.L1, geo.L2)
        # J_p^-1 = B^-1 A: row i is w_i / (w_i . t_i) (see delta.platform_jacobian)
        _, _, diag_b = delta.platform_jacobian(p, thetas, geo.delta_offset, geo.L1)
        w = delta.forearm_vectors(p, thetas, geo.delta_offset, geo.L1)
        inverse = np.stack([np.column_stack(w[i]) / diag_b[i][:, None] for i in range(3)], axis=1)
        return g, m3 @ inverse

    def fields(self, tips: np.ndarray, alpha: float, beta: float, *,
               swing_step: float = DEFAULT_SWING_STEP,
               swing_tol: float = DEFAULT_SWING_TOL) -> dict[str, np.ndarray]:
        """Every field of the map at tool tips ``(N, 3)`` (m) with the wrist at ``(alpha, beta)``.

        Returns
        -------
        dict of (N,) arrays
            The :data:`FIELDS`: ``reachable`` (bool), ``reason`` (int8), and float fields in SI
            units, NaN where unreachable.
        """
        n = tips.shape[0]
        poses = np.column_stack([tips, np.full(n, alpha), np.full(n, beta)])
        verdict = self.robot.reachability(poses)
        ok = verdict.reachable
        out = {"reachable": ok, "reason": verdict.reason.astype(np.int8)}
        for name in _FLOAT_FIELDS:
            out[name] = np.full(n, np.nan)
        if not ok.any():
            return out
        joints = self.robot.ik(poses[ok])
        geo = self.robot.design.geometry
        thetas = tuple(joints[:, i] for i in range(3))
        p = wrist.platform_from_tip(tuple(tips[ok].T), joints[:, 3], geo.L3, geo.tool_length)
        rows, _, _ = delta.platform_jacobian(p, thetas, geo.delta_offset, geo.L1)
        out["inverse_condition"][ok] = delta.inverse_condition(rows)
        g, coupling = self.gravity_and_coupling(joints)
        headroom = self.peak_torque - np.abs(g)
        norms = np.linalg.norm(coupling, axis=2)
        with np.errstate(divide="ignore"):
            bound = np.where(norms > 0, headroom / norms, np.inf)
        out["accel_capability"][ok] = np.maximum(bound.min(axis=1), 0.0)
        out["torque_margin"][ok] = (headroom / self.peak_torque).min(axis=1)
        lo, hi = swing_range(self.robot, tips[ok], alpha, beta, step=swing_step, tol=swing_tol)
        out["swing_min"][ok] = lo
        out["swing_max"][ok] = hi
        return out


def swing_range(robot: Robot, tips: np.ndarray, alpha: float, beta: float, *,
                step: float = DEFAULT_SWING_STEP,
                tol: float = DEFAULT_SWING_TOL) -> tuple[np.ndarray, np.ndarray]:
    """Reachable swing interval ``[swing_min, swing_max]`` containing ``alpha``, tool tips held.

    For each tool tip (reachable at ``alpha``) and each direction, march from ``alpha`` in steps
    of ``step`` (the last one clipped to the swing limit) while the pose
    ``(tip, alpha', beta)`` stays reachable; then bisect the step in which it failed until it is
    shorter than ``tol``. All tips and both directions advance together, one reachability call
    per step.

    Parameters
    ----------
    tips : (N, 3) array
        Tool tips (m), each reachable at ``alpha``.
    alpha, beta : float
        Start swing and roll (rad).
    step, tol : float
        March step and final bracket width (rad).

    Returns
    -------
    swing_min, swing_max : (N,) arrays
        Reachable ends (rad): the swing limit itself where it is reached, otherwise within
        ``tol`` inside the first failing angle.
    """
    lim = robot.design.limits
    n = tips.shape[0]
    sign = np.concatenate([np.full(n, -1.0), np.full(n, 1.0)])
    limit = np.where(sign > 0, lim.alpha_max, lim.alpha_min)
    rays = np.concatenate([tips, tips])
    good = np.full(2 * n, float(alpha))
    bad = np.full(2 * n, np.nan)

    def reachable(idx, angles):
        poses = np.column_stack([rays[idx], angles, np.full(idx.size, beta)])
        return robot.reachability(poses).reachable

    active = np.flatnonzero(good != limit)
    while active.size:
        trial = good[active] + sign[active] * step
        trial = np.where(sign[active] > 0, np.minimum(trial, limit[active]),
                         np.maximum(trial, limit[active]))
        ok = reachable(active, trial)
        good[active[ok]] = trial[ok]
        bad[active[~ok]] = trial[~ok]
        active = active[ok & (trial != limit[active])]
    open_ = np.flatnonzero(~np.isnan(bad))
    while open_.size:
        mid = 0.5 * (good[open_] + bad[open_])
        ok = reachable(open_, mid)
        good[open_[ok]] = mid[ok]
        bad[open_[~ok]] = mid[~ok]
        open_ = open_[np.abs(bad[open_] - good[open_]) > tol]
    return good[:n], good[n:]


@functools.lru_cache(maxsize=4)
def _evaluator(design_toml: str, jit: bool) -> PointEvaluator:
    return PointEvaluator(Design.from_toml(design_toml, source="workspace map"), jit=jit)


_EVALUATOR_LOCK = threading.Lock()


@dataclass(frozen=True)
class _ChunkSpec:
    design_toml: str
    config: WorkspaceConfig
    start: int
    stop: int
    jit: bool


def _map_chunk(spec: _ChunkSpec) -> dict[str, np.ndarray]:
    """One chunk of the map (runs in a Dask worker)."""
    with _EVALUATOR_LOCK:  # build (and JIT-compile) once per worker process
        evaluator = _evaluator(spec.design_toml, spec.jit)
    cfg = spec.config
    tips = cfg.grid.points(spec.start, spec.stop)
    return evaluator.fields(tips, cfg.alpha, cfg.beta, swing_step=cfg.swing_step,
                            swing_tol=cfg.swing_tol)


# --- the map ---------------------------------------------------------------------------------------


def workspace_map(design: Design, config: WorkspaceConfig, *, workdir: str | Path | None = None,
                  client=None, scheduler: str | None = None, n_workers: int | None = None,
                  processes: bool = True, progress: bool = False, jit: bool = True,
                  on_saved=None) -> xr.Dataset:
    """The workspace map of ``design`` on ``config.grid``, computed in chunks on Dask.

    Parameters
    ----------
    design : Design
    config : WorkspaceConfig
        From :meth:`WorkspaceConfig.make` (validated, bounds resolved).
    workdir : path, optional
        Folder for the chunk files. With a folder, an interrupted call resumes: chunks already
        saved there for the same design and configuration are reused, the others computed.
        Default: a temporary folder removed at the end.
    client, scheduler, n_workers, processes, progress, on_saved
        See :func:`hybrid5.studies.sweep.run_sweep`.
    jit : bool
        Compile the dynamics with the C compiler in each worker (default).

    Returns
    -------
    xarray.Dataset
        Coordinates ``x, y, z`` (m), the variables of :data:`FIELDS` with ``units`` and
        ``long_name``, and attributes ``design`` (name), ``design_toml`` (the design file's
        text), ``alpha``, ``beta`` (rad), ``resolution`` (m), ``swing_step``, ``swing_tol``
        (rad), ``hybrid5_version``.
    """
    if not isinstance(design, Design):
        raise InvalidInputError(f"design: expected a Design, got {type(design).__name__}")
    if not isinstance(config, WorkspaceConfig):
        raise InvalidInputError(f"config: expected a WorkspaceConfig, got {type(config).__name__}")
    toml = design.to_toml()
    grid = config.grid
    specs = [_ChunkSpec(toml, config, start, min(start + config.chunk_size, grid.size), jit)
             for start in range(0, grid.size, config.chunk_size)]
    stamp = sweep.fingerprint("workspace", toml, config.as_dict(), version("hybrid5"))
    _, chunks = sweep.run_and_load(_map_chunk, specs, workdir, stamp=stamp, client=client,
                                   scheduler=scheduler, n_workers=n_workers, processes=processes,
                                   progress=progress, description="workspace", on_saved=on_saved)
    data = {name: np.concatenate([c[name] for c in chunks]).reshape(grid.shape)
            for name in FIELDS}
    x, y, z = grid.axes
    ds = xr.Dataset(
        {name: (AXIS_NAMES, data[name], dict(VARIABLE_ATTRS[name])) for name in FIELDS},
        coords={"x": ("x", x, {"units": "m", "long_name": "tool tip x"}),
                "y": ("y", y, {"units": "m", "long_name": "tool tip y"}),
                "z": ("z", z, {"units": "m", "long_name": "tool tip z"})},
        attrs={"title": f"hybrid5 workspace map of design {design.name!r}",
               "design": design.name, "design_toml": toml,
               "alpha": config.alpha, "beta": config.beta, "resolution": grid.resolution,
               "swing_step": config.swing_step, "swing_tol": config.swing_tol,
               "hybrid5_version": version("hybrid5")})
    return ds


def write_netcdf(ds, path: str | Path) -> Path:
    """Write a map to netCDF atomically (:func:`hybrid5.studies._files.atomic_path`)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp)
    return path


# --- derived quantities ----------------------------------------------------------------------------


@dataclass(frozen=True)
class Cylinder:
    """An upright cylinder (axis along z) of grid nodes.

    Attributes
    ----------
    radius : float
        Distance (m) from the axis to the nearest grid node in the end planes' range that
        fails the thresholds (or lies outside the grid): every node closer to the axis passes.
    height : float
        ``z_max - z_min`` (m), between the first and last node plane.
    centre : (2,) tuple
        Axis position ``(x, y)`` (m), a grid node.
    z_min, z_max : float
        End planes (m), node planes.
    volume : float
        :math:`\\pi r^2 h` (m³).
    """

    radius: float
    height: float
    centre: tuple[float, float]
    z_min: float
    z_max: float
    volume: float


@dataclass(frozen=True)
class Box:
    """An axis-aligned box whose grid nodes (faces included) all meet the thresholds.

    Attributes
    ----------
    lower, upper : (3,) tuples
        Corner nodes (m).
    size : (3,) tuple
        Edge lengths (m).
    centre : (3,) tuple
        Centre (m).
    volume : float
        Product of the edge lengths (m³).
    """

    lower: tuple[float, float, float]
    upper: tuple[float, float, float]
    size: tuple[float, float, float]
    centre: tuple[float, float, float]
    volume: float


@dataclass(frozen=True)
class WorkspaceSummary:
    """Numbers derived from a map (see :func:`summarize`).

    Attributes
    ----------
    k_min, a_req : float
        Thresholds of the region: inverse condition number (-) and acceleration (m/s²).
    reachable_volume : float
        Reachable nodes times the cell volume (m³).
    static_volume : float
        Reachable nodes where the drives hold the robot statically (torque margin >= 0) (m³).
    region_volume : float
        Nodes meeting both thresholds, times the cell volume (m³).
    gci : float
        Global conditioning index: mean inverse condition number over the reachable nodes (a
        uniform grid, so the volume average of Gosselin & Angeles 1991).
    cylinder : Cylinder or None
        Largest upright cylinder in the region (None if the region is empty).
    box : Box or None
        Largest axis-aligned box in the region.
    """

    k_min: float
    a_req: float
    reachable_volume: float
    static_volume: float
    region_volume: float
    gci: float
    cylinder: Cylinder | None
    box: Box | None

    def as_attrs(self) -> dict:
        """Flat netCDF-ready attributes (NaN for a missing cylinder or box)."""
        out = {"k_min": self.k_min, "a_req": self.a_req,
               "reachable_volume": self.reachable_volume, "static_volume": self.static_volume,
               "region_volume": self.region_volume, "gci": self.gci}
        cyl = self.cylinder
        out.update({"cylinder_radius": cyl.radius if cyl else math.nan,
                    "cylinder_height": cyl.height if cyl else math.nan,
                    "cylinder_centre": np.array(cyl.centre if cyl else (math.nan,) * 2),
                    "cylinder_z_range": np.array((cyl.z_min, cyl.z_max) if cyl else (math.nan,) * 2),
                    "cylinder_volume": cyl.volume if cyl else math.nan})
        box = self.box
        out.update({"box_lower": np.array(box.lower if box else (math.nan,) * 3),
                    "box_upper": np.array(box.upper if box else (math.nan,) * 3),
                    "box_volume": box.volume if box else math.nan})
        return out


def region_mask_thresholds(k_min: float, a_req: float) -> tuple[float, float]:
    """Validate the region thresholds: ``0 <= k_min <= 1``, ``a_req >= 0`` (m/s²), finite."""
    k = finite_float(k_min, "k_min")
    a = finite_float(a_req, "a_req")
    if not 0 <= k <= 1:
        raise InvalidInputError(f"k_min = {k_min!r}: must lie in [0, 1]")
    if a < 0:
        raise InvalidInputError(f"a_req = {a_req!r} m/s^2: must be >= 0")
    return k, a


def region_mask(ds, k_min: float = DEFAULT_K_MIN, a_req: float = DEFAULT_A_REQ) -> np.ndarray:
    """Nodes (x, y, z) that are reachable with ``inverse_condition >= k_min`` and ``a_max >= a_req``."""
    k, a = region_mask_thresholds(k_min, a_req)
    with np.errstate(invalid="ignore"):
        return (ds["reachable"].values.astype(bool)
                & (ds["inverse_condition"].values >= k)
                & (ds["accel_capability"].values >= a))


def _spacing(ds) -> tuple[float, float, float]:
    steps = []
    for name in AXIS_NAMES:
        axis = ds[name].values
        steps.append(float(axis[1] - axis[0]) if axis.size > 1 else 0.0)
    return tuple(steps)


def largest_cylinder(mask: np.ndarray, axes) -> Cylinder | None:
    """Largest-volume upright cylinder whose grid nodes all lie in ``mask``; exact on the grid.

    Search: for every pair of node planes ``k1 <= k2``, the nodes of the column
    ``mask[:, :, k1..k2]`` that pass on every plane form a 2-D mask; its Euclidean distance
    transform (scipy, exact) gives, for every node taken as the axis, the distance to the nearest
    failing node (the grid's outside counts as failing), i.e. the largest radius; the best axis is
    its maximum. Of all pairs the largest :math:`\\pi r^2 (z_{k2} - z_{k1})` wins. For a fixed
    ``k1`` the radius can only shrink as ``k2`` grows, so the scan over ``k2`` stops once even the
    full height cannot beat the best volume. Exact among cylinders with the axis on a node and the
    ends on node planes.

    Parameters
    ----------
    mask : (nx, ny, nz) bool array
    axes : three 1-D arrays
        Node coordinates (m), regular.
    """
    from scipy.ndimage import distance_transform_edt

    x, y, z = (np.asarray(a, dtype=float) for a in axes)
    dx, dy = (float(a[1] - a[0]) if a.size > 1 else 1.0 for a in (x, y))
    nz = mask.shape[2]
    best = None
    best_volume = -1.0
    for k1 in range(nz):
        column = np.ones(mask.shape[:2], dtype=bool)
        for k2 in range(k1, nz):
            column &= mask[:, :, k2]
            if not column.any():
                break
            padded = np.pad(column, 1, constant_values=False)
            dist = distance_transform_edt(padded, sampling=(dx, dy))[1:-1, 1:-1]
            flat = int(np.argmax(dist))
            radius = float(dist.flat[flat])
            if math.pi * radius**2 * (z[-1] - z[k1]) <= best_volume:
                break
            volume = float(math.pi * radius**2 * (z[k2] - z[k1]))
            if volume > best_volume:
                i, j = np.unravel_index(flat, column.shape)
                best_volume = volume
                best = Cylinder(radius, float(z[k2] - z[k1]), (float(x[i]), float(y[j])),
                                float(z[k1]), float(z[k2]), volume)
    return best


def _largest_rectangle(column: np.ndarray, dx: float, dy: float):
    """Largest-area rectangle of True nodes in a 2-D mask: ``(area, i1, i2, j1, j2)``, or None.

    For every span ``L`` of rows along y, the nodes true on rows ``j .. j + L`` are the AND of
    ``L + 1`` shifted rows; the longest run of them along x (vectorised over ``j``) gives the
    widest rectangle of that span. Exact; area between the corner nodes.
    """
    nx, ny = column.shape
    best = None
    run_mask = column.copy()
    index = np.arange(nx)[:, None]
    for span in range(ny):
        if span:
            run_mask = run_mask[:, :-1] & column[:, span:]
        if not run_mask.any():
            break
        last_false = np.maximum.accumulate(np.where(run_mask, -1, index), axis=0)
        runs = index - last_false  # run length of trues ending at row i
        flat = int(np.argmax(runs))
        i2, j1 = np.unravel_index(flat, runs.shape)
        length = int(runs[i2, j1])
        area = (length - 1) * dx * span * dy
        if best is None or area > best[0]:
            best = (area, int(i2) - length + 1, int(i2), int(j1), int(j1) + span)
    return best


def largest_box(mask: np.ndarray, axes) -> Box | None:
    """Largest-volume axis-aligned box whose grid nodes all lie in ``mask``; exact on the grid.

    Search: for every pair of node planes ``k1 <= k2`` the nodes passing on every plane form a
    2-D mask, whose largest rectangle of nodes is found exactly (:func:`_largest_rectangle`);
    the box volume is its area times :math:`z_{k2} - z_{k1}`. A pair is skipped when even the
    number of passing nodes times the cell area times the height cannot beat the best volume,
    and the scan over ``k2`` stops when that bound with the full height cannot.
    """
    x, y, z = (np.asarray(a, dtype=float) for a in axes)
    dx, dy = (float(a[1] - a[0]) if a.size > 1 else 1.0 for a in (x, y))
    nz = mask.shape[2]
    best = None
    best_volume = -1.0
    for k1 in range(nz):
        column = np.ones(mask.shape[:2], dtype=bool)
        for k2 in range(k1, nz):
            column &= mask[:, :, k2]
            count = int(column.sum())
            if count == 0 or count * dx * dy * (z[-1] - z[k1]) <= best_volume:
                break
            if count * dx * dy * (z[k2] - z[k1]) <= best_volume:
                continue
            found = _largest_rectangle(column, dx, dy)
            volume = float(found[0] * (z[k2] - z[k1]))
            if volume > best_volume:
                _, i1, i2, j1, j2 = found
                lower = (float(x[i1]), float(y[j1]), float(z[k1]))
                upper = (float(x[i2]), float(y[j2]), float(z[k2]))
                best_volume = volume
                best = Box(lower, upper, tuple(u - lo for lo, u in zip(lower, upper, strict=True)),
                           tuple(0.5 * (lo + u) for lo, u in zip(lower, upper, strict=True)),
                           volume)
    return best


def summarize(ds, k_min: float = DEFAULT_K_MIN, a_req: float = DEFAULT_A_REQ) -> WorkspaceSummary:
    """Volumes, GCI and the largest cylinder and box of a map for thresholds ``k_min``, ``a_req``."""
    mask = region_mask(ds, k_min, a_req)
    dx, dy, dz = _spacing(ds)
    cell = dx * dy * dz
    reachable = ds["reachable"].values.astype(bool)
    with np.errstate(invalid="ignore"):
        static = reachable & (ds["torque_margin"].values >= 0)
    axes = tuple(ds[n].values for n in AXIS_NAMES)
    gci = float(np.mean(ds["inverse_condition"].values[reachable])) if reachable.any() else math.nan
    return WorkspaceSummary(
        k_min=float(k_min), a_req=float(a_req),
        reachable_volume=float(reachable.sum()) * cell, static_volume=float(static.sum()) * cell,
        region_volume=float(mask.sum()) * cell, gci=gci,
        cylinder=largest_cylinder(mask, axes) if mask.any() else None,
        box=largest_box(mask, axes) if mask.any() else None)


def describe(summary: WorkspaceSummary) -> str:
    """The summary as a few lines of text (SI units)."""
    lines = [f"reachable volume {summary.reachable_volume:.6g} m^3 (statically held: "
             f"{summary.static_volume:.6g} m^3), GCI {summary.gci:.4f}",
             f"region 1/kappa >= {summary.k_min:g} and a_max >= {summary.a_req:.6g} m/s^2: "
             f"{summary.region_volume:.6g} m^3"]
    cyl, box = summary.cylinder, summary.box
    if cyl is None:
        lines.append("no node meets the thresholds: no cylinder, no box")
    else:
        lines.append(f"largest cylinder: radius {cyl.radius:.4f} m, height {cyl.height:.4f} m, "
                     f"axis at x = {cyl.centre[0]:.4f}, y = {cyl.centre[1]:.4f} m, z "
                     f"{cyl.z_min:.4f} .. {cyl.z_max:.4f} m, volume {cyl.volume:.6g} m^3")
        lines.append("largest box: " + ", ".join(
            f"{a} {lo:.4f} .. {hi:.4f} m" for a, lo, hi in zip(AXIS_NAMES, box.lower, box.upper,
                                                                strict=True))
            + f", volume {box.volume:.6g} m^3")
    return "\n".join(lines)
