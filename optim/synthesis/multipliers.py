r"""The price of every bound and constraint at a synthesis optimum, from IPOPT's multipliers.

At a local optimum of :math:`\min f(w)` s.t. :math:`g_l \le g(w) \le g_u`,
:math:`w_l \le w \le w_u`, with parameters :math:`p`, IPOPT's multipliers as CasADi returns them
(``lam_x``, ``lam_g``, ``lam_p``; positive on an active upper bound, negative on an active lower
one) are the sensitivities of the optimal value to the data (Fiacco 1976; Nocedal & Wright,
*Numerical Optimization*, 2nd ed., Theorem 12.1 and §12.8):

.. math::

    \frac{\partial f^*}{\partial w_{u}} = -\lambda_x, \qquad
    \frac{\partial f^*}{\partial g_{l}} = -\lambda_g, \qquad
    \frac{\partial f^*}{\partial p} = -\lambda_p .

:func:`design_prices`, :func:`kinematic_prices` and :func:`row_prices` turn them into one
:class:`Price` per named bound or family of constraints, in the problem's own units: a design
variable's bound (the NLP divides each variable by its bound width ``h``, so
:math:`\partial f^*/\partial b = -\lambda_x/h`), the smallest reachability margin of each kind
(every row of that kind shifted together: :math:`-\sum \lambda_g`), the inverse-condition bound
:math:`k_\min` (a parameter of the NLP: :math:`-\lambda_p`), a cap on :math:`L_1 + L_2`, and each
cycle limit row (every torque or speed bound of one joint scaled by :math:`1 + \delta`:
:math:`\partial f^*/\partial\delta = -\sum |\lambda_g|`, since the rows are already divided by
their limits). Tests check the price of k_min, of an active variable bound (kinematic and
cycle problems) and of a torque-limit row against central finite differences of re-solved
optima; the margin and clearance prices are the same ``-lam_g`` sums, not checked separately.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

__all__ = [
    "ACTIVE_TOL",
    "MARGIN_UNITS",
    "Multipliers",
    "Price",
    "design_prices",
    "kinematic_prices",
    "row_prices",
]

#: A bound or constraint counts as active when its value is within this of its limit (in the
#: limit's units; for a variable bound, times the bound width).
ACTIVE_TOL = 1e-6
#: Units of each reachability margin (:func:`hybrid5.kinematics.robot.reachability_margins`).
MARGIN_UNITS = {"assembly": "-", "drive_min": "rad", "drive_max": "rad", "cone": "-"}


@dataclass(frozen=True)
class Price:
    """One bound or family of constraints at an optimum, with its price.

    Attributes
    ----------
    name : str
        What is bounded, e.g. ``"R-r <= 0.3"``, ``"drive_max margin >= 0"``,
        ``"joint torque theta1"``.
    kind : {"bound", "constraint", "limit"}
        A design variable's bound, a constraint of the synthesis, a motion limit row (cycle).
    value : float
        The bounded quantity at the optimum (its smallest or largest value over the rows).
    limit : float
        The bound (for a motion limit row, 1: the rows are fractions of the limit).
    unit : str
        Unit of ``value`` and ``limit``.
    sensitivity : float
        :math:`\\partial f^*/\\partial\\,\\text{limit}`: the change of the optimal objective per unit
        increase of the limit (objective unit per ``unit``; for a motion limit, per unit
        relative increase, i.e. per +100 % of the drive's torque or speed).
    active : bool
        ``value`` is within :data:`ACTIVE_TOL` of ``limit``.
    """

    name: str
    kind: str
    value: float
    limit: float
    unit: str
    sensitivity: float
    active: bool

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)

    def describe(self, objective_unit: str) -> str:
        """One line: the bound, its value and its price."""
        per = ("per +100 % of the limit" if self.kind == "limit"
               else "per unit" if self.unit == "-" else f"per {self.unit}")
        value = f"{self.value:.6g}" + ("" if self.unit == "-" else f" {self.unit}")
        return (f"{self.name} (at {value}): d objective / d limit = "
                f"{self.sensitivity:+.4g} {objective_unit} {per}")


@dataclass(frozen=True)
class Multipliers:
    """The prices of every bound and constraint of one solve (:class:`Price` records).

    Attributes
    ----------
    objective : str
        What the objective is (``"L1 + L2"``, ``"cycle time"``, ...).
    objective_unit : str
    prices : tuple of Price
    """

    objective: str
    objective_unit: str
    prices: tuple[Price, ...]

    @property
    def active(self) -> tuple[Price, ...]:
        """The active ones, the most expensive first."""
        return tuple(sorted((p for p in self.prices if p.active),
                            key=lambda p: -abs(p.sensitivity)))

    def lines(self) -> list[str]:
        """:meth:`Price.describe` of each active bound and constraint."""
        return [p.describe(self.objective_unit) for p in self.active]

    def price(self, name: str) -> Price:
        """The record named ``name`` (KeyError when there is none)."""
        for p in self.prices:
            if p.name == name:
                return p
        raise KeyError(f"no bound or constraint named {name!r}; have {[p.name for p in self.prices]}")

    def as_dict(self) -> dict[str, Any]:
        return {"objective": self.objective, "objective_unit": self.objective_unit,
                "active": [p.name for p in self.active],
                "prices": [p.as_dict() for p in self.prices]}


def design_prices(names: Sequence[str], bounds: Mapping[str, tuple[float, float]],
                  values: Mapping[str, float], lam_x: np.ndarray) -> list[Price]:
    """Both bounds of each varied design variable; ``lam_x`` holds IPOPT's multipliers of the
    scaled variables ``x / h`` (``h`` the bound width), in the order of ``names``."""
    out = []
    for i, nm in enumerate(names):
        lo, hi = bounds[nm]
        width = hi - lo
        unit = "-" if nm == "gear" else "m"
        lam = float(lam_x[i]) / width
        v = float(values[nm])
        # the multiplier belongs to the upper bound when positive, to the lower when negative
        out.append(Price(f"{nm} >= {lo:g}", "bound", v, lo, unit, -min(lam, 0.0),
                         abs(v - lo) <= ACTIVE_TOL * width))
        out.append(Price(f"{nm} <= {hi:g}", "bound", v, hi, unit, -max(lam, 0.0),
                         abs(v - hi) <= ACTIVE_TOL * width))
    return out


def kinematic_prices(g: np.ndarray, lam_g: np.ndarray, n_reach: int, n_condition_rows: int,
                     clearance: Sequence[tuple[str, float]], *, k_min: float | None,
                     min_condition: float, lam_k: float | None) -> list[Price]:
    """The kinematic block's prices (:func:`~.constraints.kinematic_block` row order).

    Parameters
    ----------
    g, lam_g : arrays
        The block's values and multipliers: ``4 n_reach`` margin rows (sample by sample, the
        kinds of :data:`MARGIN_UNITS` in turn), ``n_condition_rows`` conditioning rows, then
        the clearance rows.
    clearance : sequence of (name, limit)
        The clearance rows' names and lower bounds (m).
    k_min, lam_k : float or None
        The inverse-condition bound and the multiplier of its parameter (None when ``k`` is
        the objective).
    min_condition : float
        The smallest sampled inverse condition number at the optimum.
    """
    out = []
    margins = g[:4 * n_reach].reshape(n_reach, 4)
    lam = lam_g[:4 * n_reach].reshape(n_reach, 4)
    for j, (kind, unit) in enumerate(MARGIN_UNITS.items()):
        smallest = float(np.min(margins[:, j]))
        out.append(Price(f"{kind} margin >= 0", "constraint", smallest, 0.0, unit,
                         -float(np.sum(lam[:, j])), smallest <= ACTIVE_TOL))
    if k_min is not None:
        out.append(Price(f"inverse condition >= {k_min:g}", "constraint", min_condition, k_min, "-",
                         -float(lam_k), min_condition <= k_min + ACTIVE_TOL))
    i0 = 4 * n_reach + n_condition_rows
    for i, (name, limit) in enumerate(clearance):
        v = float(g[i0 + i])
        out.append(Price(name, "constraint", v, limit, "m", -float(lam_g[i0 + i]),
                         v <= limit + ACTIVE_TOL))
    return out


def row_prices(names: Sequence[str], g: np.ndarray, lam_g: np.ndarray) -> list[Price]:
    """Motion limit rows ``-1 <= g <= 1`` (fractions of their limits), ``(m, len(names))``
    each: one :class:`Price` per name, the largest :math:`|g|` and :math:`-\\sum|\\lambda|`."""
    g = np.abs(np.asarray(g).reshape(-1, len(names)))
    lam = np.abs(np.asarray(lam_g).reshape(-1, len(names)))
    out = []
    for j, nm in enumerate(names):
        peak = float(np.max(g[:, j])) if g.size else math.nan
        out.append(Price(nm, "limit", peak, 1.0, "-", -float(np.sum(lam[:, j])),
                         peak >= 1.0 - ACTIVE_TOL))
    return out
