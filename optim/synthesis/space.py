r"""The design space of the synthesis: the prescribed workspace, the design variables, their bounds.

* :class:`PrescribedCylinder`: the upright cylinder of tool-tip positions every design must reach,
  and its samples;
* :data:`VARIABLES` and :data:`DEFAULT_BOUNDS`: ``R-r`` (the delta offset :math:`R - r`, m;
  :math:`r` stays fixed), ``L1``, ``L2``, ``L3`` (m) and ``gear`` (the gear ratio of the three
  delta axes); :func:`parse_vary` and :func:`check_bounds` validate a choice of them;
* :func:`design_with` writes values into a complete design, :func:`design_values` reads them
  back; :func:`latin_hypercube` spreads designs over the bounds.
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics.design import Design
from hybrid5.kinematics.errors import InvalidInputError, finite_float

__all__ = [
    "DEFAULT_BOUNDS",
    "VARIABLES",
    "Cylinder",
    "PrescribedCylinder",
    "check_bounds",
    "design_values",
    "design_with",
    "latin_hypercube",
    "parse_vary",
]

#: Names of the design variables, in the order of every value vector.
VARIABLES = ("R-r", "L1", "L2", "L3", "gear")
#: Default bounds of each variable (m, or - for the gear ratio). R - r reaches 0.40 m so that the
#: wu2017 co-design optimum (R - r = 0.321 m) is interior; with 0.30 m it sat on that bound
#: (docs/pareto.md).
DEFAULT_BOUNDS = {
    "R-r": (0.01, 0.40),
    "L1": (0.10, 0.80),
    "L2": (0.20, 1.50),
    "L3": (0.02, 0.40),
    "gear": (5.0, 80.0),
}


# --- the prescribed workspace -------------------------------------------------------------------


@dataclass(frozen=True)
class PrescribedCylinder:
    r"""An upright cylinder of tool-tip positions, axis on the robot's axis ``x = y = 0``: the
    workspace a synthesised design must reach (swing :math:`\alpha = 0`).

    Not the workspace study's largest *inscribed* cylinder, which is measured in a design's
    workspace map: this one is prescribed, and the design is chosen to contain it.

    Parameters
    ----------
    radius, height : float
        m, both > 0.
    z_top : float
        z of the top face (m), < 0 (the robot works below its base); the bottom face is at
        ``z_top - height``.

    Raises
    ------
    InvalidInputError
        A non-finite value, ``radius <= 0``, ``height <= 0`` or ``z_top >= 0``.
    """

    radius: float
    height: float
    z_top: float

    def __post_init__(self):
        for key in ("radius", "height", "z_top"):
            object.__setattr__(self, key, finite_float(getattr(self, key), f"workspace {key}"))
        if self.radius <= 0.0:
            raise InvalidInputError(f"workspace radius = {self.radius!r} m: must be > 0")
        if self.height <= 0.0:
            raise InvalidInputError(f"workspace height = {self.height!r} m: must be > 0")
        if self.z_top >= 0.0:
            raise InvalidInputError(f"workspace z_top = {self.z_top!r} m: must be < 0 (the robot "
                                    "works below its base, z = 0)")

    @property
    def z_bottom(self) -> float:
        return self.z_top - self.height

    def samples(self, level: int = 1, *, sector: float = 360.0) -> np.ndarray:
        r"""Tool poses sampling the cylinder, boundary and interior, shape (N, 5).

        ``6·4·level`` azimuths (so every multiple of 60°, the directions toward and between the
        arms, is included), ``2·level`` rings at radii :math:`j\,\text{radius}/(2\,\text{level})`,
        :math:`j = 1 \dots 2\,\text{level}`, plus the axis, at ``4·level + 1`` heights from the
        bottom to the top face; :math:`\alpha = \beta = 0`. Level ``n`` has every spacing
        ``n`` times finer than level 1 (and contains level 1's points), so level 4 is a 4x
        denser sampling in each direction (N = 245 at level 1, 13 073 at level 4).

        ``sector`` (degrees, a multiple of 60 in (0, 360]) keeps the azimuths in
        :math:`[0, \text{sector}]` only: the samples the NLPs impose their constraints on, by the
        delta's symmetry (:func:`hybrid5.optim.synthesis.constraints.symmetric_samples`).
        """
        if isinstance(level, bool) or not isinstance(level, int) or level < 1:
            raise InvalidInputError(f"sampling level = {level!r}: expected an integer >= 1")
        if sector not in (60.0, 120.0, 180.0, 240.0, 300.0, 360.0):
            raise InvalidInputError(f"sector = {sector!r} deg: expected a multiple of 60 in "
                                    "(0, 360]")
        n_az, n_ring, n_z = 24 * level, 2 * level, 4 * level + 1
        # A full turn keeps n_az azimuths; a sector keeps both of its edges.
        kept = n_az if sector == 360.0 else round(n_az * sector / 360.0) + 1
        az = np.arange(kept) * (2.0 * math.pi / n_az)
        radii = self.radius * np.arange(1, n_ring + 1) / n_ring
        zs = np.linspace(self.z_bottom, self.z_top, n_z)
        rr, aa = np.meshgrid(radii, az, indexing="ij")
        xy = np.concatenate([np.zeros((1, 2)),
                             np.column_stack([(rr * np.cos(aa)).ravel(), (rr * np.sin(aa)).ravel()])])
        n_xy = xy.shape[0]
        poses = np.zeros((n_xy * n_z, 5))
        poses[:, 0] = np.tile(xy[:, 0], n_z)
        poses[:, 1] = np.tile(xy[:, 1], n_z)
        poses[:, 2] = np.repeat(zs, n_xy)
        return poses

    def as_dict(self) -> dict[str, float]:
        return {"radius": self.radius, "height": self.height, "z_top": self.z_top}


#: The former name of :class:`PrescribedCylinder`, kept so that existing callers keep working.
Cylinder = PrescribedCylinder


# --- design variables -----------------------------------------------------------------------------


def parse_vary(vary: str | Iterable[str]) -> tuple[str, ...]:
    """The design variables to vary, from ``"L1,L2,R-r"`` or a sequence of names.

    Returns them in the canonical order of :data:`VARIABLES`.

    Raises
    ------
    InvalidInputError
        An unknown or repeated name, or an empty list.
    """
    names = [n.strip() for n in vary.split(",")] if isinstance(vary, str) else [str(n) for n in vary]
    unknown = [n for n in names if n not in VARIABLES]
    if unknown:
        raise InvalidInputError(f"vary: unknown design variable(s) {unknown}; known variables are "
                                f"{list(VARIABLES)}")
    repeated = sorted({n for n in names if names.count(n) > 1})
    if repeated:
        raise InvalidInputError(f"vary: variable(s) {repeated} given more than once")
    if not names:
        raise InvalidInputError(f"vary: no design variable given; choose among {list(VARIABLES)}")
    return tuple(n for n in VARIABLES if n in names)


def check_bounds(vary: Sequence[str],
                 bounds: Mapping[str, Sequence[float]] | None) -> dict[str, tuple[float, float]]:
    """``name -> (min, max)`` for every varied variable: the given pair, else
    :data:`DEFAULT_BOUNDS`.

    Raises
    ------
    InvalidInputError
        A bound for an unknown variable, or a pair that is not two finite numbers with
        ``0 < min < max``.
    """
    given = dict(bounds or {})
    unknown = sorted(set(given) - set(VARIABLES))
    if unknown:
        raise InvalidInputError(f"bounds: unknown design variable(s) {unknown}; known variables "
                                f"are {list(VARIABLES)}")
    out = {}
    for name in vary:
        pair = given.get(name, DEFAULT_BOUNDS[name])
        try:
            lo, hi = (float(v) for v in pair)
        except (TypeError, ValueError):
            raise InvalidInputError(f"bounds[{name!r}] = {pair!r}: expected (min, max)") from None
        if not (math.isfinite(lo) and math.isfinite(hi)):
            raise InvalidInputError(f"bounds[{name!r}] = ({lo!r}, {hi!r}): must be finite")
        if not lo < hi:
            raise InvalidInputError(f"bounds[{name!r}]: min = {lo!r} must be < max = {hi!r}")
        if lo <= 0.0:
            raise InvalidInputError(f"bounds[{name!r}]: min = {lo!r} must be > 0")
        out[name] = (lo, hi)
    return out


def design_values(design: Design) -> dict[str, float]:
    """Every design variable's value in ``design`` (the inverse of :func:`design_with`):
    ``R-r`` = R - r, the lengths ``L1``, ``L2``, ``L3`` (m), and ``gear``, the gear ratio of
    the first delta axis."""
    g = design.geometry
    return {"R-r": g.delta_offset, "L1": g.L1, "L2": g.L2, "L3": g.L3,
            "gear": float(design.drives.gear_ratio[0])}


def design_with(design: Design, values: Mapping[str, float], *, name: str | None = None) -> Design:
    """A full copy of ``design`` with some design variables replaced, validated like a file.

    ``R-r`` moves ``R`` (``r`` fixed); ``gear`` sets the gear ratio of the three delta axes.

    Raises
    ------
    DesignError
        The new values make an invalid design (e.g. no reachable pose at all).
    """
    data = design.to_dict()
    data["name"] = name or design.name
    for key, value in values.items():
        if key == "R-r":
            data["geometry"]["R"] = data["geometry"]["r"] + float(value)
        elif key == "gear":
            data["drives"]["gear_ratio"][:3] = [float(value)] * 3
        elif key in ("L1", "L2", "L3"):
            data["geometry"][key] = float(value)
        else:
            raise InvalidInputError(f"design variable {key!r}: known variables are {list(VARIABLES)}")
    return Design.from_dict(data, source=f"{data['name']} (synthesis)")


def latin_hypercube(bounds: Mapping[str, tuple[float, float]], n: int, seed: int) -> np.ndarray:
    """``(n, len(bounds))`` Latin-hypercube sample of the box ``bounds`` (scipy.stats.qmc)."""
    from scipy.stats import qmc

    lo = np.array([b[0] for b in bounds.values()])
    hi = np.array([b[1] for b in bounds.values()])
    return qmc.scale(qmc.LatinHypercube(d=len(bounds), seed=seed).random(n), lo, hi)
