r"""Numbers derived from a workspace map: volumes, GCI, the region and its inscribed shapes.

The *region* is the set of reachable nodes with :math:`1/\kappa \ge k_\min` and
:math:`a_\max \ge a_\text{req}` (:func:`region_mask`). :func:`summarize` gives the reachable,
statically held and region volumes, the global conditioning index, and the largest upright
cylinder (:func:`largest_cylinder`, an :class:`InscribedCylinder`) and axis-aligned box
(:func:`largest_box`, an :class:`InscribedBox`) of grid nodes inside the region, both exact on
the grid; :func:`describe` puts them in a few lines of text.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics import InvalidInputError
from hybrid5.kinematics.dynamics import GRAVITY
from hybrid5.kinematics.errors import finite_float

from .grid import AXIS_NAMES

#: Default thresholds of the derived region: inverse condition number and a_max (m/s²).
DEFAULT_K_MIN = 0.3
DEFAULT_A_REQ = 5.0 * GRAVITY


@dataclass(frozen=True)
class InscribedCylinder:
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
class InscribedBox:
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
    cylinder : InscribedCylinder or None
        Largest upright cylinder in the region (None if the region is empty).
    box : InscribedBox or None
        Largest axis-aligned box in the region.
    """

    k_min: float
    a_req: float
    reachable_volume: float
    static_volume: float
    region_volume: float
    gci: float
    cylinder: InscribedCylinder | None
    box: InscribedBox | None

    def as_attrs(self) -> dict:
        """Flat netCDF-ready attributes (NaN for a missing cylinder or box), each number with its
        unit in ``<key>_units`` (:data:`SUMMARY_UNITS`)."""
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
        out.update({f"{key}_units": unit for key, unit in SUMMARY_UNITS.items()})
        return out


#: Units (CF spelling) of the summary's netCDF attributes, written beside each as ``<key>_units``.
SUMMARY_UNITS = {
    "k_min": "1", "a_req": "m s-2", "reachable_volume": "m3", "static_volume": "m3",
    "region_volume": "m3", "gci": "1", "cylinder_radius": "m", "cylinder_height": "m",
    "cylinder_centre": "m", "cylinder_z_range": "m", "cylinder_volume": "m3", "box_lower": "m",
    "box_upper": "m", "box_volume": "m3",
}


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


def largest_cylinder(mask: np.ndarray, axes) -> InscribedCylinder | None:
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
                best = InscribedCylinder(radius, float(z[k2] - z[k1]), (float(x[i]), float(y[j])),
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


def largest_box(mask: np.ndarray, axes) -> InscribedBox | None:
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
                best = InscribedBox(lower, upper, tuple(u - lo for lo, u in zip(lower, upper, strict=True)),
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
