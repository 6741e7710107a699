"""A workspace map on Dask: the grid cut into chunks, each evaluated and saved as it finishes.

:func:`workspace_map` cuts the grid of a :class:`~.grid.WorkspaceConfig` into chunks of
``chunk_size`` nodes, evaluates them with :class:`~.fields.PointEvaluator` on Dask workers through
:func:`hybrid5.studies.sweep.run_and_load` (so an interrupted map resumes where it stopped) and
assembles the :class:`xarray.Dataset`; :func:`write_netcdf` saves it atomically.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import version
from pathlib import Path

import numpy as np
import xarray as xr

from hybrid5.kinematics import Design, InvalidInputError
from hybrid5.kinematics.files import atomic_path

from .. import sweep
from .fields import FIELDS, STIFFNESS_FIELDS, VARIABLE_ATTRS, PointEvaluator
from .grid import AXIS_NAMES, WorkspaceConfig


def cached_evaluator(design_toml: str, jit: bool = True) -> PointEvaluator:
    """The :class:`~.fields.PointEvaluator` of a design file's text, built once per worker thread
    (:func:`hybrid5.studies.sweep.per_thread`).

    Dask workers call it for every chunk, so each worker builds (and JIT-compiles) its dynamics
    once; call it in a worker beforehand (e.g. ``client.run(cached_evaluator,
    design.to_toml())``) to take that cost out of a timing.
    """
    return sweep.per_thread("workspace evaluator", (design_toml, bool(jit)), lambda: PointEvaluator(
        Design.from_toml(design_toml, source="workspace map"), jit=jit))


@dataclass(frozen=True)
class _ChunkSpec:
    design_toml: str
    config: WorkspaceConfig
    start: int
    stop: int
    jit: bool


def _map_chunk(spec: _ChunkSpec) -> dict[str, np.ndarray]:
    """One chunk of the map (runs in a Dask worker)."""
    evaluator = cached_evaluator(spec.design_toml, spec.jit)  # built once per worker process
    cfg = spec.config
    tips = cfg.grid.points(spec.start, spec.stop)
    return evaluator.fields(tips, cfg.alpha, cfg.beta, swing_step=cfg.swing_step,
                            swing_tol=cfg.swing_tol, stiffness=cfg.stiffness)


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
        Coordinates ``x, y, z`` (m), the variables of :data:`FIELDS` (and
        :data:`~.fields.STIFFNESS_FIELDS` with ``config.stiffness``) with ``units`` and
        ``long_name``, and attributes ``design`` (name), ``design_toml`` (the design file's
        text), ``alpha``, ``beta`` (rad), ``resolution`` (m), ``swing_step``, ``swing_tol``
        (rad), each number's unit in ``<name>_units``, ``hybrid5_version``.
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
    names = FIELDS + (STIFFNESS_FIELDS if config.stiffness else ())
    data = {name: np.concatenate([c[name] for c in chunks]).reshape(grid.shape)
            for name in names}
    x, y, z = grid.axes
    ds = xr.Dataset(
        {name: (AXIS_NAMES, data[name], dict(VARIABLE_ATTRS[name])) for name in names},
        coords={"x": ("x", x, {"units": "m", "long_name": "tool tip x"}),
                "y": ("y", y, {"units": "m", "long_name": "tool tip y"}),
                "z": ("z", z, {"units": "m", "long_name": "tool tip z"})},
        attrs={"title": f"hybrid5 workspace map of design {design.name!r}",
               "design": design.name, "design_toml": toml,
               "alpha": config.alpha, "beta": config.beta, "resolution": grid.resolution,
               "swing_step": config.swing_step, "swing_tol": config.swing_tol,
               "alpha_units": "rad", "beta_units": "rad", "resolution_units": "m",
               "swing_step_units": "rad", "swing_tol_units": "rad",
               "hybrid5_version": version("hybrid5")})
    return ds


def write_netcdf(ds, path: str | Path) -> Path:
    """Write a map to netCDF atomically (:func:`hybrid5.kinematics.files.atomic_path`)."""
    path = Path(path)
    with atomic_path(path) as tmp:
        ds.to_netcdf(tmp)
    return path

