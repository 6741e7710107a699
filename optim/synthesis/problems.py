r"""The two synthesis problems, validated: :class:`KinematicProblem` and :class:`CycleProblem`.

Both choose some design variables (:data:`~.space.VARIABLES`) within bounds so that every sample
of a :class:`~.space.PrescribedCylinder` is reachable with inverse condition number
:math:`\ge k_\min`; the kinematic problem minimises :math:`L_1 + L_2` (or maximises the
conditioning at a given :math:`L_1 + L_2`), the cycle problem the standard-cycle time. The
classes hold and check the data only; the NLPs are :mod:`.nlp` and :mod:`.codesign`.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from hybrid5.kinematics.design import Design
from hybrid5.kinematics.errors import InvalidInputError, finite_float

from ..cycle import require_frictionless
from ..paths import CYCLE_HALF_WIDTH, CYCLE_RISE, standard_cycle
from .space import PrescribedCylinder, check_bounds, design_values, parse_vary

__all__ = [
    "CYCLE_GRIDPOINTS",
    "OBJECTIVES",
    "CycleProblem",
    "KinematicProblem",
    "default_centres",
]

#: Objectives of the kinematic problem.
OBJECTIVES = ("length", "conditioning")
#: Uniform gridpoints per cycle centre in the cycle NLP (the path's breakpoints are added): the
#: default of :class:`CycleProblem`, of the cycle study and of ``hybrid5 synth --gridpoints``.
CYCLE_GRIDPOINTS = 60


class _ProblemBase:
    """Checks and values the two synthesis problems share (frozen dataclasses with the fields
    ``design``, ``workspace``, ``k_min``, ``vary`` and ``bounds``)."""

    def _check_common(self) -> tuple[str, ...]:
        """Check the shared fields, normalise ``vary``, ``bounds`` and ``k_min``; return ``vary``.

        Raises
        ------
        InvalidInputError
            Wrong types, an unknown variable, bad bounds, ``k_min`` outside [0, 1), or a swing
            range without alpha = 0 (the prescribed workspace's).
        """
        if not isinstance(self.design, Design):
            raise InvalidInputError(f"design: expected a Design, got {type(self.design).__name__}")
        if not isinstance(self.workspace, PrescribedCylinder):
            raise InvalidInputError(f"workspace: expected a PrescribedCylinder, got "
                                    f"{type(self.workspace).__name__}")
        vary = parse_vary(self.vary)
        object.__setattr__(self, "vary", vary)
        object.__setattr__(self, "bounds", check_bounds(vary, self.bounds))
        k = finite_float(self.k_min, "k_min")
        if not 0.0 <= k < 1.0:
            raise InvalidInputError(f"k_min = {self.k_min!r}: must lie in [0, 1)")
        object.__setattr__(self, "k_min", k)
        lim = self.design.limits
        if not lim.alpha_min <= 0.0 <= lim.alpha_max:
            raise InvalidInputError(f"the prescribed workspace has alpha = 0, outside the swing "
                                    f"range [{lim.alpha_min!r}, {lim.alpha_max!r}] rad")
        return vary

    def _check_min_frequency(self) -> None:
        """Normalise ``min_frequency`` (Hz): None or a finite value > 0."""
        if self.min_frequency is not None:
            f_min = finite_float(self.min_frequency, "min_frequency")
            if not f_min > 0:
                raise InvalidInputError(f"min_frequency = {self.min_frequency!r} Hz: must be > 0")
            object.__setattr__(self, "min_frequency", f_min)

    @property
    def base_values(self) -> dict[str, float]:
        """Every variable's value in the base design (:func:`~.space.design_values`), a new dict."""
        return design_values(self.design)

    def full_values(self, x: Sequence[float]) -> dict[str, float]:
        """Every variable's value, with ``x`` (in the order of :attr:`vary`) replacing the base."""
        out = self.base_values
        out.update({n: float(v) for n, v in zip(self.vary, x, strict=True)})
        return out

    def with_base(self, values: Mapping[str, float]) -> dict[str, float]:
        """Every variable's value, ``values`` (by name, some variables) replacing the base."""
        out = self.base_values
        out.update(values)
        return out


@dataclass(frozen=True)
class KinematicProblem(_ProblemBase):
    """The kinematic synthesis problem (see :mod:`hybrid5.optim.synthesis`).

    Parameters
    ----------
    design : Design
        Base design: fixed values (limits, drives, every length not varied) and the default
        starting point.
    workspace : PrescribedCylinder
        The prescribed workspace (tool tip, alpha = 0).
    k_min : float
        Lowest admissible inverse condition number, in [0, 1) (``objective="length"``).
    vary : str or sequence of str
        Design variables among ``R-r, L1, L2, L3`` (``gear`` has no kinematic effect and is
        refused).
    bounds : mapping, optional
        ``name -> (min, max)``; defaults :data:`~.space.DEFAULT_BOUNDS`.
    objective : {"length", "conditioning"}
    total_length : float, optional
        ``L1 + L2`` (m) imposed with ``objective="conditioning"``.
    min_frequency : float, optional
        Lowest admissible first natural frequency (Hz) on every sample
        (:mod:`hybrid5.kinematics.stiffness`, the design's ``[stiffness]`` table); none if None.
    """

    design: Design
    workspace: PrescribedCylinder
    k_min: float = 0.3
    vary: tuple[str, ...] = ("R-r", "L1", "L2")
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    objective: str = "length"
    total_length: float | None = None
    min_frequency: float | None = None

    def __post_init__(self):
        vary = self._check_common()
        if "gear" in vary:
            raise InvalidInputError("vary: 'gear' has no effect on the kinematic problem (it only "
                                    "enters the dynamics); use the cycle problem to size it")
        if self.objective not in OBJECTIVES:
            raise InvalidInputError(f"objective = {self.objective!r}: expected one of "
                                    f"{list(OBJECTIVES)}")
        self._check_min_frequency()
        if self.objective == "conditioning":
            if self.total_length is None or not (math.isfinite(self.total_length)
                                                 and self.total_length > 0):
                raise InvalidInputError(f"total_length = {self.total_length!r} m: the "
                                        "conditioning objective needs L1 + L2 > 0")
            if "L1" not in vary and "L2" not in vary:
                raise InvalidInputError("objective 'conditioning' with L1 + L2 fixed needs L1 or "
                                        "L2 among the varied variables")

    def objective_value(self, values: Mapping[str, float]) -> float:
        """``L1 + L2`` (m) of a full value dictionary (``objective="length"``)."""
        return float(values["L1"] + values["L2"])

    def as_dict(self) -> dict[str, Any]:
        return {"problem": "kinematic", "design": self.design.name,
                "workspace": self.workspace.as_dict(), "k_min": self.k_min,
                "vary": list(self.vary), "bounds": {k: list(v) for k, v in self.bounds.items()},
                "objective": self.objective, "total_length": self.total_length,
                "min_frequency": self.min_frequency}


# --- the cycle (co-design) problem ----------------------------------------------------------------


def _cycle_fits(workspace: PrescribedCylinder, centre) -> str:
    """Why the standard cycle at ``centre`` leaves the cylinder (empty when it fits).

    The path spans ``cx +- w`` in x at ``y = cy`` and ``cz .. cz + rise`` in z, so it lies in
    the cylinder iff ``(|cx| + w)^2 + cy^2 <= radius^2``, ``cz >= z_bottom`` and
    ``cz + rise <= z_top``.
    """
    cx, cy, cz = centre
    w, h = CYCLE_HALF_WIDTH, CYCLE_RISE
    reach = math.hypot(abs(cx) + w, cy)
    if reach > workspace.radius * (1.0 + 1e-12):
        return (f"its ends reach {reach:.6g} m from the axis, beyond the radius "
                f"{workspace.radius:.6g} m (the move is {2 * w} m wide along x)")
    if cz < workspace.z_bottom - 1e-12:
        return f"its bottom z = {cz:.6g} m is below the bottom face z = {workspace.z_bottom:.6g} m"
    if cz + h > workspace.z_top + 1e-12:
        return (f"its top z = {cz + h:.6g} m (centre + {h} m rise) is above the top face "
                f"z = {workspace.z_top:.6g} m")
    return ""


def default_centres(workspace: PrescribedCylinder) -> tuple[tuple[float, float, float], ...]:
    r"""Two cycle centres in the cylinder: on the axis at mid-height, and at the bottom rim.

    :math:`(0, 0, z_\text{mid} - h/2)` (the move centred in height, :math:`h` = 25 mm rise) and
    :math:`(0, \sqrt{\rho^2 - w^2}, z_\text{bottom})` (the move's ends on the rim of the bottom
    face, :math:`w` = 0.1525 m, :math:`\rho` the radius), the farthest a 305 mm move along x can
    go from the axis.

    Raises
    ------
    InvalidInputError
        The cylinder is narrower than the move (radius < w) or lower than its rise.
    """
    w, h = CYCLE_HALF_WIDTH, CYCLE_RISE
    if workspace.radius < w or workspace.height < h:
        raise InvalidInputError(
            f"workspace radius {workspace.radius!r} m, height {workspace.height!r} m: the standard "
            f"cycle ({2 * w} m along x, {h} m rise) needs radius >= {w} m and height >= {h} m")
    mid = workspace.z_top - 0.5 * workspace.height - 0.5 * h
    return ((0.0, 0.0, mid), (0.0, math.sqrt(workspace.radius**2 - w**2), workspace.z_bottom))


@dataclass(frozen=True)
class CycleProblem(_ProblemBase):
    r"""The cycle (co-design) synthesis problem: the fastest standard cycle under the kinematic
    constraints of :class:`KinematicProblem`.

    Minimise the mean, over the cycle centres, of the standard-cycle time (A -> B and back,
    time-optimal under the joint torque and speed limits of the drives), subject to the
    kinematic constraints (every sample of the cylinder reachable, inverse condition >= k_min).

    Parameters
    ----------
    design : Design
        Base design (fixed values, default start), without friction: the cycle time is twice
        the outward move only then (:mod:`hybrid5.optim.cycle`), and the NLP's dynamics leave
        friction out.
    workspace : PrescribedCylinder
        The prescribed workspace.
    k_min : float
        Lowest admissible inverse condition number, in [0, 1).
    vary : str or sequence of str
        Among ``R-r, L1, L2, L3, gear`` (``gear``: the gear ratio of the three delta axes).
    bounds : mapping, optional
        ``name -> (min, max)``; defaults :data:`~.space.DEFAULT_BOUNDS`.
    centres : sequence of (3,) floats, optional
        Cycle centres (m, tool tip); default :func:`default_centres`. Each move must lie in the
        cylinder.
    n_gridpoints : int
        Uniform TOPP gridpoints per centre in the NLP, 10 .. 400 (default
        :data:`CYCLE_GRIDPOINTS`).
    max_length : float, optional
        Upper bound on ``L1 + L2`` (m), for a Pareto front of cycle time against compactness.
    min_frequency : float, optional
        Lowest admissible first natural frequency (Hz) on every sample, as
        :class:`KinematicProblem`'s (the gear ratio enters through the drives' stiffness).

    Raises
    ------
    InvalidInputError
        Bad fields (as :class:`KinematicProblem`), a centre whose cycle leaves the cylinder, or a
        base design with friction.
    """

    design: Design
    workspace: PrescribedCylinder
    k_min: float = 0.3
    vary: tuple[str, ...] = ("R-r", "L1", "L2", "gear")
    bounds: dict[str, tuple[float, float]] = field(default_factory=dict)
    centres: tuple[tuple[float, float, float], ...] | None = None
    n_gridpoints: int = CYCLE_GRIDPOINTS
    max_length: float | None = None
    min_frequency: float | None = None

    #: The problem's objective (read by the NLPs' list of binding constraints).
    objective = "cycle"

    def __post_init__(self):
        vary = self._check_common()
        require_frictionless(self.design)
        n = self.n_gridpoints
        if isinstance(n, bool) or not isinstance(n, int) or not 10 <= n <= 400:
            raise InvalidInputError(f"n_gridpoints = {n!r}: expected an integer in [10, 400]")
        centres = default_centres(self.workspace) if self.centres is None else self.centres
        rows = []
        for i, c in enumerate(centres):
            try:
                row = tuple(float(v) for v in c)
            except (TypeError, ValueError):
                raise InvalidInputError(f"centres[{i}] = {c!r}: expected (cx, cy, cz) in m") from None
            if len(row) != 3 or not all(math.isfinite(v) for v in row):
                raise InvalidInputError(f"centres[{i}] = {c!r}: expected 3 finite values (m)")
            why = _cycle_fits(self.workspace, row)
            if why:
                raise InvalidInputError(f"centres[{i}] = {row}: the standard cycle there leaves "
                                        f"the prescribed cylinder: {why}")
            rows.append(row)
        if not 1 <= len(rows) <= 5:
            raise InvalidInputError(f"centres: {len(rows)} given; expected 1 to 5")
        object.__setattr__(self, "centres", tuple(rows))
        if self.max_length is not None:
            cap = float(self.max_length)
            if not (math.isfinite(cap) and cap > 0.0):
                raise InvalidInputError(f"max_length = {self.max_length!r} m: must be finite and > 0")
            if "L1" not in vary and "L2" not in vary:
                raise InvalidInputError("max_length: L1 + L2 is fixed (neither L1 nor L2 varies)")
            object.__setattr__(self, "max_length", cap)
        self._check_min_frequency()

    def tool_paths(self) -> list:
        """The standard cycle (:func:`hybrid5.optim.paths.standard_cycle`) at each centre."""
        return [standard_cycle(c) for c in self.centres]

    def as_dict(self) -> dict[str, Any]:
        return {"problem": "cycle", "design": self.design.name,
                "workspace": self.workspace.as_dict(), "k_min": self.k_min,
                "vary": list(self.vary), "bounds": {k: list(v) for k, v in self.bounds.items()},
                "centres": [list(c) for c in self.centres], "n_gridpoints": self.n_gridpoints,
                "max_length": self.max_length, "min_frequency": self.min_frequency}
