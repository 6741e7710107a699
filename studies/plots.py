"""Plots of workspace and cycle-time maps, on :class:`matplotlib.figure.Figure` objects.

Nothing here imports :mod:`matplotlib.pyplot` or shows a window: every helper draws on the axes
it is given (or on a new ``Figure``) and returns them; :func:`save_workspace_plots` and
:func:`save_cyclemap_plot` write PNG files, atomically
(:func:`hybrid5.kinematics.files.save_figure`). Axes carry their units (m, m/s², s; swing angles
in degrees, as users read them). Legends stay off the data.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from hybrid5.kinematics.files import save_figure

#: What each map variable is called on a colour bar, with its unit.
LABELS = {
    "inverse_condition": "inverse condition number 1/κ (-)",
    "accel_capability": "acceleration capability a_max (m/s²)",
    "torque_margin": "static torque margin (-)",
    "swing_min": "swing range lower end (deg)",
    "swing_max": "swing range upper end (deg)",
    "swing_width": "swing range width (deg)",
    "cycle_time": "standard cycle time (s)",
    "first_frequency": "first natural frequency f1 (Hz)",
    "min_stiffness": "smallest tool stiffness (N/m)",
}
#: Variables stored in rad and shown in degrees.
DEGREE_VARIABLES = ("swing_min", "swing_max", "swing_width")
SLICE_VARIABLES = ("inverse_condition", "accel_capability", "swing_width", "torque_margin")


def _figure(**kwargs):
    from matplotlib.figure import Figure

    return Figure(**kwargs)


def _values(ds, name: str):
    """A map variable as plotted: swing angles in degrees (:data:`DEGREE_VARIABLES`)."""
    data = ds["swing_max"] - ds["swing_min"] if name == "swing_width" else ds[name]
    return np.degrees(data) if name in DEGREE_VARIABLES else data


def _nearest(ds, axis: str, value: float) -> float:
    coords = ds[axis].values
    return float(coords[np.argmin(np.abs(coords - value))])


def busiest_z(ds) -> float:
    """The z node plane (m) with the most reachable nodes (a sensible default xy slice)."""
    counts = ds["reachable"].values.sum(axis=(0, 1))
    return float(ds["z"].values[int(np.argmax(counts))])


def plot_slice(ds, name: str, *, z: float | None = None, y: float | None = None, ax=None):
    """Colour map of one variable on the node plane nearest ``z`` (an xy slice) or ``y`` (xz).

    Give exactly one of ``z`` and ``y``. Unreachable nodes are blank; the black line is the
    reachable boundary. Returns the axes.
    """
    if (z is None) == (y is None):
        raise ValueError("give exactly one of z (xy slice) and y (xz slice)")
    if ax is None:
        ax = _figure(figsize=(5.5, 4.5), layout="constrained").add_subplot()
    if z is not None:
        plane, first, second, where = "z", "x", "y", _nearest(ds, "z", z)
    else:
        plane, first, second, where = "y", "x", "z", _nearest(ds, "y", y)
    data = _values(ds, name).sel({plane: where}).transpose(second, first)
    reach = ds["reachable"].sel({plane: where}).transpose(second, first).astype(float)
    u, v = ds[first].values, ds[second].values
    mesh = ax.pcolormesh(u, v, np.ma.masked_invalid(data.values), shading="nearest",
                         cmap="viridis")
    if 0 < reach.values.mean() < 1:
        ax.contour(u, v, reach.values, levels=[0.5], colors="k", linewidths=0.8)
    ax.figure.colorbar(mesh, ax=ax, label=LABELS.get(name, name))
    ax.set_xlabel(f"{first} (m)")
    ax.set_ylabel(f"{second} (m)")
    ax.set_aspect("equal")
    ax.set_title(f"{plane} = {where:.3f} m", fontsize=9)
    return ax


def slice_figure(ds, *, z: float | None = None, y: float | None = None,
                 names=SLICE_VARIABLES):
    """A figure of 2 x 2 slices (default: conditioning, a_max, swing width, torque margin)."""
    fig = _figure(figsize=(11, 8.5), layout="constrained")
    axes = fig.subplots(2, 2).ravel()
    for ax, name in zip(axes, names, strict=True):
        plot_slice(ds, name, z=z, y=y, ax=ax)
    alpha, beta = ds.attrs.get("alpha", np.nan), ds.attrs.get("beta", np.nan)
    fig.suptitle(f"workspace of {ds.attrs.get('design', '?')}, alpha = {np.degrees(alpha):.4g}°, "
                 f"beta = {np.degrees(beta):.4g}° (blank: unreachable; black line: its boundary)")
    return fig


def plot_region_3d(ds, mask: np.ndarray, *, summary=None, ax=None, max_points: int = 30_000,
                   seed: int = 0):
    """3-D view of a region of the map (e.g. the torque-limited workspace ``region_mask``).

    Draws the region's surface nodes (nodes with a neighbour outside), coloured by a_max, at
    most ``max_points`` of them (a seeded subsample), and the largest cylinder of ``summary``
    and box of ``summary`` as wire frames (crimson, black). Returns the 3-D axes.
    """
    if ax is None:
        ax = _figure(figsize=(7, 6), layout="constrained").add_subplot(projection="3d")
    padded = np.pad(mask, 1, constant_values=False)
    interior = padded[1:-1, 1:-1, 1:-1].copy()
    for axis in range(3):
        for shift in (-1, 1):
            interior &= np.roll(padded, shift, axis=axis)[1:-1, 1:-1, 1:-1]
    surface = np.argwhere(mask & ~interior)
    if surface.shape[0] > max_points:
        pick = np.random.default_rng(seed).choice(surface.shape[0], max_points, replace=False)
        surface = surface[pick]
    x, y, z = (ds[a].values[surface[:, k]] for k, a in enumerate("xyz"))
    acc = ds["accel_capability"].values[tuple(surface.T)]
    points = ax.scatter(x, y, z, c=acc, s=2, cmap="viridis", depthshade=False, alpha=0.35)
    ax.figure.colorbar(points, ax=ax, shrink=0.6, label=LABELS["accel_capability"])
    parts = []
    if summary is not None and summary.cylinder is not None:
        cyl = summary.cylinder
        phi = np.linspace(0, 2 * np.pi, 60)
        for k, zc in enumerate((cyl.z_min, cyl.z_max)):
            ax.plot(cyl.centre[0] + cyl.radius * np.cos(phi), cyl.centre[1] + cyl.radius * np.sin(phi),
                    np.full_like(phi, zc), color="crimson", lw=1.5,
                    label="largest cylinder" if k == 0 else None)
        for p in phi[::10]:
            ax.plot([cyl.centre[0] + cyl.radius * np.cos(p)] * 2,
                    [cyl.centre[1] + cyl.radius * np.sin(p)] * 2, [cyl.z_min, cyl.z_max],
                    color="crimson", lw=1)
        parts.append(f"cylinder r = {cyl.radius:.3f} m, h = {cyl.height:.3f} m")
    if summary is not None and summary.box is not None:
        lo, hi = np.asarray(summary.box.lower), np.asarray(summary.box.upper)
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1])
                            for z in (lo[2], hi[2])])
        first = True
        for i in range(8):
            for j in range(i + 1, 8):
                if np.count_nonzero(corners[i] != corners[j]) == 1:  # an edge
                    ax.plot(*corners[[i, j]].T, color="k", lw=1.2,
                            label="largest box" if first else None)
                    first = False
        size = summary.box.size
        parts.append(f"box {size[0]:.3f} x {size[1]:.3f} x {size[2]:.3f} m")
    if parts:
        ax.set_title("largest " + "; ".join(parts), fontsize=9)
        ax.legend(loc="upper left", fontsize="small")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_box_aspect((np.ptp(ds["x"].values), np.ptp(ds["y"].values), np.ptp(ds["z"].values)))
    return ax


def save_workspace_plots(ds, folder: str | Path, *, summary=None, mask=None,
                         z: float | None = None, dpi: int = 110) -> list[Path]:
    """Write ``slice_xy.png`` (at ``z``, default :func:`busiest_z`), ``slice_xz.png`` (y = 0) and,
    with a region ``mask``, ``region_3d.png``; return the paths."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    z = busiest_z(ds) if z is None else z
    out = []
    for name, fig in (("slice_xy.png", slice_figure(ds, z=z)),
                      ("slice_xz.png", slice_figure(ds, y=0.0))):
        out.append(save_figure(fig, folder / name, dpi=dpi))
    if mask is not None and mask.any():
        ax = plot_region_3d(ds, mask, summary=summary)
        if summary is not None:
            ax.figure.suptitle(f"torque-limited workspace: 1/κ >= {summary.k_min:g}, "
                               f"a_max >= {summary.a_req:.4g} m/s²")
        out.append(save_figure(ax.figure, folder / "region_3d.png", dpi=dpi))
    return out


#: How the cycle map shows the centres without a time: status code -> (colour, label).
STATUS_STYLES = {1: ("0.85", "outside the workspace"), 2: ("tab:red", "infeasible (limits)"),
                 3: ("deepskyblue", "solver failed")}


def plot_cycle_map(ds, ax=None):
    """Heat map of the standard cycle time (s) over the cycle centres; the centres without a
    time in the colours of :data:`STATUS_STYLES` (outside the workspace, infeasible, failed),
    with a legend outside the map."""
    from matplotlib.colors import ListedColormap
    from matplotlib.patches import Patch

    if ax is None:
        ax = _figure(figsize=(7.2, 4.8), layout="constrained").add_subplot()
    cx, cy = ds["cx"].values, ds["cy"].values
    status = ds["status"].transpose("cy", "cx").values
    handles = []
    for code, (colour, label) in STATUS_STYLES.items():
        cells = np.ma.masked_where(status != code, np.ones(status.shape))
        ax.pcolormesh(cx, cy, cells, shading="nearest", cmap=ListedColormap([colour]))
        count = int(np.count_nonzero(status == code))
        handles.append(Patch(facecolor=colour, edgecolor="0.5", label=f"{label} ({count})"))
    data = ds["cycle_time"].transpose("cy", "cx")
    mesh = ax.pcolormesh(cx, cy, np.ma.masked_invalid(data.values), shading="nearest",
                         cmap="magma_r")
    ax.figure.colorbar(mesh, ax=ax, label=LABELS["cycle_time"])
    ax.set_xlabel("cycle centre x (m)")
    ax.set_ylabel("cycle centre y (m)")
    ax.set_aspect("equal")
    ax.set_title(f"{ds.attrs.get('design', '?')}: A->B->A time, centre z = "
                 f"{ds.attrs.get('cz', np.nan):.3f} m", fontsize=9)
    ax.legend(handles=handles, loc="upper center", bbox_to_anchor=(0.5, -0.12), ncol=3,
              fontsize="small", title="centres without a time")
    return ax


def save_cyclemap_plot(ds, folder: str | Path, *, dpi: int = 110) -> Path:
    """Write ``cyclemap.png`` in ``folder``; return its path."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    return save_figure(plot_cycle_map(ds).figure, folder / "cyclemap.png", dpi=dpi)
