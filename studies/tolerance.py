r"""Tolerance analysis: manufacturing tolerances propagated to the tool-tip error over the workspace.

Each as-built parameter ``v_k`` (:data:`hybrid5.kinematics.as_built.PARAMETER_NAMES`) deviates
from nominal by ``δ_k``, uniform in ``[-t_k, t_k]`` (``distribution = "uniform"``, variance
``t_k²/3``) or normal with ``t_k = 3σ_k`` (``"normal"``, variance ``t_k²/9``). The controller
commands the nominal inverse kinematics ``q(X)`` of each grid pose ``X``; the tool then misses by
``e = P(q(X); v_0 + δ) - P(q(X); v_0)``.

* **Monte Carlo**: ``e`` exactly, for ``samples`` draws, all grid poses and draws at once
  (numpy broadcasting of the as-built kernels); large runs in chunks of draws on Dask
  (:func:`hybrid5.studies.sweep.run_and_load`).
* **First order**: ``e ≈ J δ`` with :math:`J = \partial P/\partial v` (CasADi,
  :func:`hybrid5.optim.calibration.tip_jacobian`): the same draws through ``J`` give its 95th
  percentile, and :math:`E|e|^2 = \sum_k |J_k|^2 \operatorname{var}\delta_k` its RMS in closed
  form (Taylor propagation; ISO GUM, JCGM 100:2008, sec. 5.1).
* **Ranking**: the share of each tolerance (a key of ``[tolerances]``, e.g. all three ``L2``) in
  the workspace mean of :math:`E|e|^2`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics import as_built as ab
from hybrid5.kinematics.as_built import KEY_SIZES, N_PARAMETERS, PARAMETER_NAMES
from hybrid5.kinematics.errors import check_table
from hybrid5.optim.calibration import parameter_vector, tip_jacobian

from . import sweep

DISTRIBUTIONS = {"uniform": 1.0 / 3.0, "normal": 1.0 / 9.0}
#: The seed paper's claimed accuracy (m): "picked up the coins ... with the accuracy of 0.1 mm".
SEED_CLAIM = 1e-4
_GRID_KEYS = ("x", "y", "z")


@dataclass(frozen=True)
class ToleranceSpec:
    """A validated ``tolerances.toml``.

    Attributes
    ----------
    tolerances : dict of str to tuple of float
        Half-widths per ``[as_built]`` key (m or rad), one per entry of the key; absent keys are 0.
    distribution : {"uniform", "normal"}
    samples, seed, chunk_samples : int
        Monte Carlo draws, the seed, draws per chunk (runs with more draws go to Dask).
    x, y, z : tuple of (min, max, count)
        The grid of tool-tip positions (m).
    alpha, beta : float
        Wrist angles of the grid poses (rad).
    """

    tolerances: dict[str, tuple[float, ...]]
    distribution: str = "uniform"
    samples: int = 2000
    seed: int = 0
    chunk_samples: int = 2000
    x: tuple[float, float, int] = (-0.3, 0.3, 13)
    y: tuple[float, float, int] = (-0.3, 0.3, 13)
    z: tuple[float, float, int] = (-0.9, -0.9, 1)
    alpha: float = 0.0
    beta: float = 0.0

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "tolerance spec") -> ToleranceSpec:
        """Validate a spec: every key known, every number finite, tolerances >= 0, counts >= 1."""
        check_table(data, ["tolerances", "distribution", "samples", "seed", "chunk_samples", "grid"],
                    f"{source}:")
        table = data.get("tolerances")
        if not isinstance(table, dict) or not table:
            raise InvalidInputError(f"{source}: [tolerances] missing or empty; keys are {list(KEY_SIZES)}")
        check_table(table, KEY_SIZES, f"{source}: [tolerances]")
        tolerances = {k: _tolerance(source, k, v) for k, v in table.items()}
        distribution = data.get("distribution", "uniform")
        if distribution not in DISTRIBUTIONS:
            raise InvalidInputError(f"{source}: distribution = {distribution!r}: expected one of "
                                    f"{list(DISTRIBUTIONS)}")
        ints = {k: _count(source, k, data.get(k, d), low)
                for k, d, low in (("samples", 2000, 10), ("seed", 0, 0), ("chunk_samples", 2000, 10))}
        grid = data.get("grid", {})
        check_table(grid, [*_GRID_KEYS, "alpha", "beta"], f"{source}: [grid]")
        axes = {k: _axis(source, k, grid[k]) for k in _GRID_KEYS if k in grid}
        wrist = {k: _number(source, f"grid.{k}", grid[k]) for k in ("alpha", "beta") if k in grid}
        return cls(tolerances=tolerances, distribution=distribution, **ints, **axes, **wrist)

    @classmethod
    def load(cls, path: str | Path) -> ToleranceSpec:
        path = Path(path)
        try:
            data = tomllib.loads(path.read_bytes().decode("utf-8-sig"))
        except tomllib.TOMLDecodeError as err:
            raise InvalidInputError(f"{path}: not valid TOML: {err}") from None
        except UnicodeDecodeError as err:
            raise InvalidInputError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start}); "
                                    "a tolerance spec is a TOML text file") from None
        except OSError as err:
            raise InvalidInputError(f"{path}: cannot read the tolerance spec "
                                    f"({err.strerror or err})") from None
        return cls.from_dict(data, source=str(path))

    def half_widths(self) -> np.ndarray:
        """The tolerance of each of the 27 parameters (m or rad), 0 where not given."""
        out = np.zeros(N_PARAMETERS)
        for key, values in self.tolerances.items():
            for j, value in enumerate(values):
                out[_index(key, j)] = value
        return out

    def grid_poses(self) -> tuple[np.ndarray, tuple[np.ndarray, ...]]:
        """The grid poses (M, 5) and the axes ``(x, y, z)`` (m), x fastest."""
        axes = tuple(np.linspace(*getattr(self, k)) for k in _GRID_KEYS)
        zz, yy, xx = np.meshgrid(axes[2], axes[1], axes[0], indexing="ij")
        m = xx.size
        poses = np.column_stack([xx.ravel(), yy.ravel(), zz.ravel(), np.full(m, self.alpha),
                                 np.full(m, self.beta)])
        return poses, axes

    def as_attrs(self) -> dict[str, str]:
        return {"spec": repr(asdict(self))}


def _index(key: str, j: int) -> int:
    """Position in :data:`PARAMETER_NAMES` of entry ``j`` of ``[as_built]`` key ``key``."""
    if key == "tool_length":
        return PARAMETER_NAMES.index(key)
    return [k for k, n in enumerate(PARAMETER_NAMES) if n.startswith(f"{key}[")][j]


def _number(source, key, value) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise InvalidInputError(f"{source}: {key} = {value!r}: expected a finite number")
    return float(value)


def _tolerance(source, key, value) -> tuple[float, ...]:
    size = KEY_SIZES[key]
    values = [value] * size if not isinstance(value, list) else value
    if len(values) != size:
        raise InvalidInputError(f"{source}: [tolerances] {key} = {value!r}: expected a number or "
                                f"a list of {size}")
    out = tuple(_number(source, f"[tolerances] {key}", v) for v in values)
    if any(v < 0 for v in out):
        raise InvalidInputError(f"{source}: [tolerances] {key} = {value!r}: must be >= 0")
    return out


def _count(source, key, value, low) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < low:
        raise InvalidInputError(f"{source}: {key} = {value!r}: expected an integer >= {low}")
    return value


def _axis(source, key, value) -> tuple[float, float, int]:
    if not isinstance(value, list) or len(value) != 3:
        raise InvalidInputError(f"{source}: grid.{key} = {value!r}: expected [min, max, count]")
    lo, hi = (_number(source, f"grid.{key}", v) for v in value[:2])
    count = _count(source, f"grid.{key} count", value[2], 1)
    if hi < lo or (count > 1 and hi == lo):
        raise InvalidInputError(f"{source}: grid.{key} = {value!r}: need min < max (or count 1)")
    return lo, hi, count


def draws(spec: ToleranceSpec) -> np.ndarray:
    """The deviations (samples, 27) of the spec (m, rad), from one generator seeded by ``seed``,
    so that the result does not depend on how the draws are chunked."""
    rng = np.random.default_rng(spec.seed)
    half = spec.half_widths()
    if spec.distribution == "uniform":
        return rng.uniform(-1.0, 1.0, (spec.samples, N_PARAMETERS)) * half
    return rng.normal(0.0, 1.0, (spec.samples, N_PARAMETERS)) * half / 3.0


def monte_carlo_errors(joints, v0, deviations) -> np.ndarray:
    """Exact tool-tip error norms (M, S) (m) of S deviated robots (S, 27) at joints (M, 5)."""
    cols = tuple(joints[:, k, None] for k in range(4))
    nominal = np.column_stack(ab.tip_of_joints(tuple(c[:, 0] for c in cols), v0))
    v = [v0[k] + deviations[None, :, k] for k in range(N_PARAMETERS)]
    tip = ab.tip_of_joints(cols, v)
    return np.sqrt(sum((tip[c] - nominal[:, c, None]) ** 2 for c in range(3)))


def _chunk(task) -> dict[str, np.ndarray]:
    """Exact and first-order (``|J δ|``) error norms (M, S) of one chunk of draws."""
    joints, v0, jac, deviations = task
    return {"errors": monte_carlo_errors(joints, v0, deviations),
            "linear": np.linalg.norm(np.einsum("mcp,sp->msc", jac, deviations), axis=2)}


def tolerance_map(design: Design, spec: ToleranceSpec, *, workdir=None, scheduler=None,
                  n_workers=None, processes: bool = True, progress: bool = False) -> xr.Dataset:
    """Monte Carlo and first-order tool-tip error over the spec's grid.

    Runs in this process when ``spec.samples <= spec.chunk_samples``, else in chunks of draws
    on Dask (a LocalCluster, or ``scheduler``; ``workdir`` holds resumable chunks).

    Returns
    -------
    xarray.Dataset
        On dims ``(z, y, x)``: ``reachable``, ``p95_error``, ``rms_error``, ``max_error`` (Monte
        Carlo), ``first_order_p95`` (the same draws through the Jacobian), ``first_order_rms``
        (closed form); on dim ``tolerance``: ``share`` (of the mean-square error) and
        ``rms_contribution`` (m). Attributes: the spec, the design digest, the workspace-wide
        95th percentile (``claimable_accuracy_m``, the largest over reachable points) and the
        seed's claim.
    """
    poses, axes = spec.grid_poses()
    robot = Robot(design)
    q = robot.ik(poses)
    ok = np.isfinite(q[:, 0])
    if not ok.any():
        raise InvalidInputError("tolerance grid: no grid pose is reachable by the design")
    joints = q[ok]
    v0 = parameter_vector(design)
    dev = draws(spec)
    jac = tip_jacobian(joints, v0)
    tasks = [(joints, v0, jac, dev[s:s + spec.chunk_samples])
             for s in range(0, spec.samples, spec.chunk_samples)]
    if len(tasks) == 1:
        chunks = [_chunk(tasks[0])]
    else:
        stamp = sweep.fingerprint("tolerance", design.digest, repr(asdict(spec)))
        _, chunks = sweep.run_and_load(_chunk, tasks, workdir, stamp=stamp, scheduler=scheduler,
                                       n_workers=n_workers, processes=processes, progress=progress,
                                       description="tolerance draws")
    errors, linear = (np.concatenate([c[k] for c in chunks], axis=1) for k in ("errors", "linear"))
    var = spec.half_widths() ** 2 * DISTRIBUTIONS[spec.distribution]
    per_param = np.einsum("mcp,p->mp", jac**2, var)  # E|e|² per parameter, per point
    keys = list(spec.tolerances)
    by_key = np.array([per_param[:, [_index(k, j) for j in range(KEY_SIZES[k])]].sum(axis=1).mean()
                       for k in keys])
    shape = tuple(len(a) for a in axes[::-1])

    def field(values):
        out = np.full(poses.shape[0], np.nan)
        out[ok] = values
        return (("z", "y", "x"), out.reshape(shape))

    p95 = np.percentile(errors, 95, axis=1)
    ds = xr.Dataset(
        {"reachable": (("z", "y", "x"), ok.reshape(shape)),
         "p95_error": field(p95), "rms_error": field(np.sqrt(np.mean(errors**2, axis=1))),
         "max_error": field(errors.max(axis=1)),
         "first_order_p95": field(np.percentile(linear, 95, axis=1)),
         "first_order_rms": field(np.sqrt(per_param.sum(axis=1))),
         "share": (("tolerance",), by_key / by_key.sum()),
         "rms_contribution": (("tolerance",), np.sqrt(by_key))},
        coords={"x": axes[0], "y": axes[1], "z": axes[2], "tolerance": keys})
    for name in ("p95_error", "rms_error", "max_error", "first_order_p95", "first_order_rms"):
        ds[name].attrs["units"] = "m"
    claim = float(np.max(p95))
    return ds.assign_attrs(
        **spec.as_attrs(), design=design.name, design_digest=design.digest,
        samples=spec.samples, distribution=spec.distribution,
        claimable_accuracy_m=claim, median_p95_m=float(np.median(p95)),
        seed_claim_m=SEED_CLAIM, tolerance_factor_for_claim=SEED_CLAIM / claim)


def describe(ds: xr.Dataset) -> str:
    """Text summary: the claimable accuracy against the seed's, and the ranking."""
    order = np.argsort(-ds["share"].values)
    lines = [f"{ds.attrs['samples']} draws ({ds.attrs['distribution']}), "
             f"{int(ds['reachable'].sum())} reachable grid poses",
             f"95th-percentile tool-tip error: median {ds.attrs['median_p95_m'] * 1e3:.3f} mm, "
             f"worst {ds.attrs['claimable_accuracy_m'] * 1e3:.3f} mm over the grid "
             f"(the seed claims {ds.attrs['seed_claim_m'] * 1e3:.1f} mm; uncalibrated, the tolerances "
             f"would have to be {1 / ds.attrs['tolerance_factor_for_claim']:.3g} times tighter)",
             "tolerance ranking (share of the mean-square error):"]
    for k in order:
        lines.append(f"  {ds['tolerance'].values[k]:<18} {ds['share'].values[k] * 100:6.2f} %  "
                     f"(RMS {ds['rms_contribution'].values[k] * 1e3:.4f} mm)")
    return "\n".join(lines) + "\n"


def plot_map(ds: xr.Dataset, ax=None, *, z_index: int = 0):
    """The 95th-percentile error (mm) over x, y at one height."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(5.6, 4.6), layout="constrained")
    layer = ds["p95_error"].isel(z=z_index) * 1e3
    mesh = ax.pcolormesh(ds["x"] * 1e3, ds["y"] * 1e3, layer, shading="nearest", cmap="viridis")
    ax.figure.colorbar(mesh, ax=ax, label="95th-percentile tool-tip error (mm)")
    ax.set(xlabel="x (mm)", ylabel="y (mm)", aspect="equal",
           title=f"Tolerance map at z = {float(ds['z'][z_index]) * 1e3:.0f} mm")
    return ax


def plot_ranking(ds: xr.Dataset, ax=None):
    """The tolerances ranked by their share of the mean-square tool-tip error."""
    import matplotlib.pyplot as plt

    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 3.8), layout="constrained")
    order = np.argsort(ds["share"].values)
    ax.barh(ds["tolerance"].values[order], ds["share"].values[order] * 100)
    ax.set(xlabel="share of the mean-square tool-tip error (%)", ylabel="tolerance",
           title="Which tolerance matters most")
    return ax
