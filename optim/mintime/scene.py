r"""The scene of a minimum-time motion: keep-out boxes, the tool and wrist bodies (capsules), the
standard obstacle and the warm-start path through the gate over them.

Bodies (capsules from the design's geometry)
--------------------------------------------
With the tip :math:`P`, the tool axis :math:`a(\alpha) = (-\sin\alpha, 0, -\cos\alpha)`, the
swing centre :math:`G = P - (L_4 + L_5)\,a` and the platform centre :math:`O_3 = G + L_3 e_z`
(:mod:`hybrid5.kinematics.wrist`, the conventions' wrist), the **tool** is the capsule of
radius :math:`r_t` around the segment from :math:`P - r_t a` to :math:`G` (its end cap reaches
the tip exactly, so a tip on a box top is not a collision) and the **wrist** the capsule of
radius :math:`r_w` around :math:`G O_3`; the radii are the design's ``[bodies]`` table
(:class:`hybrid5.kinematics.design.BodyShapes`, defaults 10 and 30 mm). A capsule (segment
:math:`[a, b]`, radius :math:`r`) clears a box by :math:`c` when the segment is at distance
:math:`\ge r + c` from it, and a floor :math:`z_{min}` when its lowest point,
:math:`\min(a_z, b_z) - r`, is above it (:func:`capsule_lowest`). The exact
check (:meth:`KeepOutBox.capsule_depth`) minimises the box's signed distance
:math:`\phi(p) = \|\max(|p - m| - e, 0)\| + \min(\max_i(|p_i - m_i| - e_i), 0)` (centre
:math:`m`, half sizes :math:`e`; Quilez, "distance functions", the standard box SDF) along the
segment: :math:`\phi` is convex, so its restriction to the segment is a convex function of
the segment parameter and a golden-section search finds its minimum.

How a box is kept out of the motion (separating planes with dual multipliers) is part of the
transcription (:mod:`hybrid5.optim.mintime.transcription`); here are the boxes themselves, their
penetration depth (used by the input checks and by
:func:`~hybrid5.optim.mintime.verify_trajectory`) and the path the TOPP warm start follows.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics import wrist
from hybrid5.kinematics.design import BODY_DEFAULTS, Design
from hybrid5.kinematics.errors import InvalidInputError

from ..paths import CYCLE_BLEND, CYCLE_CENTRE, CYCLE_HALF_WIDTH, CYCLE_RISE, line, waypoint_path

__all__ = ["BODY_NAMES", "GOLDEN_ITERATIONS", "OBSTACLE_HALF_DEPTH", "TOOL_RADIUS",
           "WRIST_RADIUS", "Bodies", "KeepOutBox", "as_boxes", "body_segments", "capsule_lowest",
           "standard_obstacle", "warm_start_path"]

#: The standard obstacle: 25 mm high, from the floor of the cycle, spanning this y range (m).
OBSTACLE_HALF_DEPTH = 0.1
#: Default capsule radii (m) of the tool and the wrist, those of a design without a ``[bodies]``
#: table: ASSUMPTIONS, a 20 mm tool and a 60 mm wrist housing.
TOOL_RADIUS = BODY_DEFAULTS["tool_radius"]
WRIST_RADIUS = BODY_DEFAULTS["wrist_radius"]
#: The bodies in the order of :func:`body_segments`.
BODY_NAMES = ("tool", "wrist")
#: Golden-section steps of :meth:`KeepOutBox.capsule_depth`: the bracket shrinks by 0.618 per
#: step, to 1e-13 of the segment after 64.
GOLDEN_ITERATIONS = 64


@dataclass(frozen=True)
class Bodies:
    """Capsule radii (m) of the tool and the wrist (:func:`body_segments`).

    Raises
    ------
    InvalidInputError
        A radius not finite, negative, or (tool) not below the tool length.
    """

    tool_radius: float = TOOL_RADIUS
    wrist_radius: float = WRIST_RADIUS

    def __post_init__(self):
        for name in ("tool_radius", "wrist_radius"):
            v = float(getattr(self, name))
            if not (math.isfinite(v) and 0.0 <= v <= 1.0):
                raise InvalidInputError(f"bodies: {name} = {getattr(self, name)!r} m must be "
                                        "finite, >= 0 and <= 1 m")
            object.__setattr__(self, name, v)

    @classmethod
    def from_design(cls, design: Design) -> Bodies:
        """The radii of the design's ``[bodies]`` table (:attr:`Design.body_shapes`)."""
        shapes = design.body_shapes
        return cls(shapes.tool_radius, shapes.wrist_radius)

    @property
    def radii(self) -> tuple[float, float]:
        """``(tool_radius, wrist_radius)`` in the order of :data:`BODY_NAMES`."""
        return (self.tool_radius, self.wrist_radius)

    def as_dict(self) -> dict:
        return {"tool_radius_m": self.tool_radius, "wrist_radius_m": self.wrist_radius}


def body_segments(pose, geometry, tool_radius: float):
    r"""Axis segments of the tool and wrist capsules at tool poses (numpy or CasADi).

    Parameters
    ----------
    pose : sequence
        ``(x, y, z, alpha, ...)`` components (m, rad): arrays (n,) or CasADi scalars.
    geometry : Geometry
        The design's ``L3``, ``L4 + L5``.
    tool_radius : float or CasADi scalar
        :math:`r_t` (m): the tool segment starts :math:`r_t` behind the tip.

    Returns
    -------
    tuple
        ``((P - r_t a, G), (G, O3))``, each end a 3-tuple of components.
    """
    x, y, z, alpha = pose[0], pose[1], pose[2], pose[3]
    a = wrist.tool_axis(alpha)
    tip = (x, y, z)
    near = tuple(tip[i] - tool_radius * a[i] for i in range(3))
    g = tuple(tip[i] - geometry.tool_length * a[i] for i in range(3))
    o3 = (g[0], g[1], g[2] + geometry.L3)
    return ((near, g), (g, o3))


def capsule_lowest(segment, radius: float) -> np.ndarray:
    r"""Lowest z (m) of capsules around axis segments ``(a, b)`` (ends as 3-tuples of (n,)
    arrays, :func:`body_segments`): :math:`\min(a_z, b_z) - r`, exact (a segment is lowest at
    an end)."""
    a, b = segment
    return np.minimum(np.asarray(a[2], dtype=float), np.asarray(b[2], dtype=float)) - radius


@dataclass(frozen=True)
class KeepOutBox:
    """An axis-aligned keep-out box for the tool tip, ``lo <= p <= hi`` (m).

    Raises
    ------
    InvalidInputError
        Non-finite corners or ``lo >= hi`` on an axis (value and axis named).
    """

    lo: np.ndarray
    hi: np.ndarray
    name: str = "box"

    def __post_init__(self):
        lo = np.asarray(self.lo, dtype=float).reshape(-1)
        hi = np.asarray(self.hi, dtype=float).reshape(-1)
        if lo.shape != (3,) or hi.shape != (3,):
            raise InvalidInputError(f"keep-out {self.name}: lo and hi need 3 values (x, y, z), got "
                                    f"shapes {lo.shape} and {hi.shape}")
        for k, axis in enumerate("xyz"):
            if not (math.isfinite(lo[k]) and math.isfinite(hi[k])):
                raise InvalidInputError(f"keep-out {self.name}: {axis} range [{lo[k]!r}, {hi[k]!r}] "
                                        "must be finite")
            if lo[k] >= hi[k]:
                raise InvalidInputError(f"keep-out {self.name}: {axis}_min = {lo[k]!r} must be below "
                                        f"{axis}_max = {hi[k]!r} (m)")
        lo.setflags(write=False)
        hi.setflags(write=False)
        object.__setattr__(self, "lo", lo)
        object.__setattr__(self, "hi", hi)

    @classmethod
    def from_bounds(cls, values, name: str = "box") -> KeepOutBox:
        """From ``(x_min, y_min, z_min, x_max, y_max, z_max)`` (m)."""
        v = np.asarray(values, dtype=float).reshape(-1)
        if v.shape != (6,):
            raise InvalidInputError(f"keep-out {name}: expected 6 values x_min y_min z_min x_max "
                                    f"y_max z_max, got {v.shape[0]}")
        return cls(v[:3], v[3:], name)

    def depth(self, points) -> np.ndarray:
        r"""Penetration depth (m) of points (n, 3): :math:`\min_i \min(p_i - lo_i, hi_i - p_i)`.

        Positive inside (how far to the nearest face), zero on the surface, negative outside
        (then minus the largest face distance, a lower bound of the distance).
        """
        p = np.atleast_2d(np.asarray(points, dtype=float))
        return np.minimum(p - self.lo, self.hi - p).min(axis=1)

    def signed_distance(self, points) -> np.ndarray:
        r"""Exact signed distance (m) of points (n, 3) to the box, negative inside:
        :math:`\|\max(d, 0)\| + \min(\max_i d_i, 0)`, :math:`d = |p - m| - e`."""
        p = np.atleast_2d(np.asarray(points, dtype=float))
        d = np.abs(p - 0.5 * (self.lo + self.hi)) - 0.5 * (self.hi - self.lo)
        return np.linalg.norm(np.maximum(d, 0.0), axis=1) + np.minimum(d.max(axis=1), 0.0)

    def capsule_depth(self, a, b, radius: float) -> np.ndarray:
        r"""Penetration depth (m) of capsules (segments ``a``-``b``, each (n, 3), radius ``radius``)
        into the box, :math:`r - \min_{s \in [0, 1]} \phi(a + s(b - a))`: positive when they
        overlap, minus the clearance when apart; exact to :data:`GOLDEN_ITERATIONS` golden-section
        steps (:math:`\phi` convex along the segment)."""
        a = np.atleast_2d(np.asarray(a, dtype=float))
        d = np.atleast_2d(np.asarray(b, dtype=float)) - a
        lo, hi = np.zeros(a.shape[0]), np.ones(a.shape[0])
        ratio = 0.5 * (math.sqrt(5.0) - 1.0)
        for _ in range(GOLDEN_ITERATIONS):
            s1, s2 = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
            left = (self.signed_distance(a + s1[:, None] * d)
                    <= self.signed_distance(a + s2[:, None] * d))
            hi, lo = np.where(left, s2, hi), np.where(left, lo, s1)
        s = np.concatenate([np.zeros_like(lo), 0.5 * (lo + hi), np.ones_like(lo)])
        phi = self.signed_distance(np.tile(a, (3, 1)) + s[:, None] * np.tile(d, (3, 1)))
        return radius - phi.reshape(3, -1).min(axis=0)

    def as_dict(self) -> dict:
        return {"name": self.name, "lo": self.lo.tolist(), "hi": self.hi.tolist()}


def standard_obstacle(centre=CYCLE_CENTRE, *, half_width: float = CYCLE_HALF_WIDTH,
                      rise: float = CYCLE_RISE, blend_radius: float = CYCLE_BLEND) -> KeepOutBox:
    r"""The obstacle of the standard pick-and-place cycle: 25 mm high, between pick and place.

    The box the standard gate path (:func:`hybrid5.optim.paths.standard_cycle`) just clears:
    :math:`|x - c_x| \le w - r_b` (inside the corner blends, ±0.14 m by default),
    :math:`|y - c_y| \le` ``OBSTACLE_HALF_DEPTH`` (0.1 m), and from ``rise`` below the floor of
    the cycle (so nothing passes under it when the floor is at :math:`c_z`) up to
    :math:`c_z +` ``rise`` (-0.825 m), where the gate path's horizontal stretch runs along its top.
    """
    c = np.asarray(centre, dtype=float).reshape(-1)
    if c.shape != (3,) or not np.isfinite(c).all():
        raise InvalidInputError(f"centre = {centre!r}: expected 3 finite values (m)")
    reach = half_width - blend_radius
    if not (reach > 0.0 and rise > 0.0):
        raise InvalidInputError(f"standard_obstacle: half_width - blend_radius = {reach!r} m and "
                                f"rise = {rise!r} m must be > 0")
    return KeepOutBox(c + np.array([-reach, -OBSTACLE_HALF_DEPTH, -rise]),
                      c + np.array([reach, OBSTACLE_HALF_DEPTH, rise]), "standard obstacle")


def as_boxes(keep_out) -> tuple[KeepOutBox, ...]:
    """Keep-out boxes from a sequence of :class:`KeepOutBox` or of 6 values
    ``(x_min, y_min, z_min, x_max, y_max, z_max)`` (m; the k-th named ``"box k"``); None is none.

    Shared by :func:`warm_start_path` and :meth:`~hybrid5.optim.mintime.MinTimePlanner.solve`.
    """
    boxes = []
    for k, item in enumerate(keep_out or ()):
        if isinstance(item, KeepOutBox):
            boxes.append(item)
        else:
            boxes.append(KeepOutBox.from_bounds(item, f"box {k}"))
    return tuple(boxes)


def warm_start_path(start, goal, keep_out=(), *, clearance: float = 0.0,
                    blend_radius: float | None = None):
    r"""The path of the warm start: the straight line, or a gate path over the boxes.

    If the straight line from ``start`` to ``goal`` (sampled every 1 mm) keeps the tip out of
    every box, it is the line (:func:`hybrid5.optim.paths.line`). Otherwise it goes straight up
    from ``start`` to the height :math:`z_g` of the highest box top the line crosses plus
    ``clearance``, across at that height, and straight down to ``goal``, corners blended with
    radius ``blend_radius`` (default half the smaller rise), as the standard cycle does; the
    wrist angles move linearly in the path parameter (:func:`hybrid5.optim.paths.waypoint_path`).

    Returns
    -------
    ToolPath
    """
    a = np.asarray(start, dtype=float)
    b = np.asarray(goal, dtype=float)
    boxes = as_boxes(keep_out)
    n = max(2, math.ceil(np.linalg.norm(b[:3] - a[:3]) / 1e-3) + 1)
    tips = a[:3] + np.linspace(0.0, 1.0, n)[:, None] * (b[:3] - a[:3])
    hit = [box for box in boxes if (box.depth(tips) > -clearance).any()]
    if not hit:
        return line(a, b)
    top = max(float(box.hi[2]) for box in hit) + clearance
    rise = min(top - a[2], top - b[2])
    if rise <= 0.0:
        return line(a, b)
    radius = 0.5 * rise if blend_radius is None else blend_radius
    up_a, up_b = a.copy(), b.copy()
    up_a[2] = up_b[2] = top
    up_a[3:] = a[3:]
    up_b[3:] = b[3:]
    return waypoint_path(np.vstack([a, up_a, up_b, b]), blend_radius=radius)
