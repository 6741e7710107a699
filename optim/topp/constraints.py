r"""The TOPP rows of a joint path on a grid, from the limit model (:mod:`hybrid5.optim.limits`).

With :math:`x = \dot s^2` and :math:`u = \ddot s`, every limit of order 2 is a row
:math:`a u + b x + c \le 0` scaled to a unit limit (:meth:`~hybrid5.optim.limits.Limit.topp_rows`)
and every limit of order 1 a bound :math:`0 \le x \le x^{max}`
(:meth:`~hybrid5.optim.limits.Limit.speed_bounds`). All coefficients are computed for the whole
grid at once (numpy arrays, one CasADi call for the joint path).

The discretisation is toppra's first-order interpolation: on interval ``i`` the rows are imposed
at :math:`s_i` with the right-sided path derivatives and at :math:`s_{i+1}` with the left-sided
ones and :math:`x_{i+1} = x_i + 2\Delta_i u_i`, so every breakpoint is seen from both sides.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics.errors import InvalidInputError

from ..limits import MotionLimits, PathPoint
from ..paths import JointPath
from .grid import check_grid

__all__ = ["SCHEMES", "X_STOP", "PathConstraints", "path_constraints", "path_point"]

#: Discretisation schemes of the constraints.
SCHEMES = ("interpolation", "collocation")
#: Bound on x at a stop (sharp corner), m²/s²: a zero-width controllable set there makes the
#: seidel forward pass fail on rounding, so the path is crossed at sd <= 1e-6 m/s instead.
X_STOP = 1e-12


@dataclass(frozen=True)
class PathConstraints:
    """TOPP coefficients on a grid, rows scaled to unit limits.

    Rows: :math:`a_i u + b_i x + c_i \\le 0` for every gridpoint ``i`` (interpolation scheme:
    the first half of the rows at :math:`s_i`, the second at :math:`s_{i+1}`); speed bounds
    :math:`0 \\le x_i \\le x^{max}_i`.

    Attributes
    ----------
    s : (N+1,) array
        Gridpoints (m).
    a, b, c : (N+1, m) arrays
    labels : tuple of str
        (m,) name of each row (e.g. ``"joint torque theta2 (+)"``).
    xmax : (N+1,) array
        Bound on :math:`x = \\dot s^2` (m²/s²); ``inf`` when nothing bounds it.
    xmax_label : tuple of str
        (N+1,) limit giving ``xmax`` there.
    """

    s: np.ndarray
    a: np.ndarray
    b: np.ndarray
    c: np.ndarray
    labels: tuple[str, ...]
    xmax: np.ndarray
    xmax_label: tuple[str, ...]

    @property
    def n_stages(self) -> int:
        return self.s.shape[0] - 1

    def row_values(self, u: np.ndarray, x: np.ndarray) -> np.ndarray:
        """Scaled row values ``a u + b x + c + 1`` (1 is on the limit) at gridpoints, (N+1, m)."""
        return self.a * u[:, None] + self.b * x[:, None] + self.c + 1.0


def path_point(joint_path: JointPath, s: np.ndarray, side: str = "right", dynamics=None) -> PathPoint:
    """The path derivatives of a joint path at positions ``s`` (n,) as a :class:`PathPoint`."""
    return PathPoint(*joint_path.derivatives(s, side=side), dynamics=dynamics)


def _rows_at(point: PathPoint, limits: MotionLimits, n: int):
    """Rows (n, m) and labels of every order-2 limit, and the x bound (n,) with its source."""
    a, b, c, labels = [np.zeros((n, 0))], [np.zeros((n, 0))], [np.zeros((n, 0))], []
    for term in limits.of_order(2):
        ta, tb, tc, tl = term.topp_rows(point)
        a.append(ta)
        b.append(tb)
        c.append(tc)
        labels += tl
    bounds, names = [np.full((n, 1), np.inf)], ["none"]
    for term in limits.of_order(1):
        xb, xl = term.speed_bounds(point)
        bounds.append(xb)
        names += list(xl)
    stack = np.hstack(bounds)
    k = np.argmin(stack, axis=1)
    return (np.hstack(a), np.hstack(b), np.hstack(c), labels), \
        (stack[np.arange(n), k], [names[i] for i in k])


def path_constraints(joint_path: JointPath, gridpoints, limits: MotionLimits, dynamics=None, *,
                     scheme: str = "interpolation") -> PathConstraints:
    """All TOPP coefficients of a joint path on a grid, vectorised (see :class:`PathConstraints`).

    Parameters
    ----------
    joint_path : JointPath
    gridpoints : (N+1,) array
        Strictly increasing, 0 to the path length, containing every breakpoint.
    limits : MotionLimits
    dynamics : object, optional
        ``path_coefficients(q, dq, ddq) -> (A, B, C)`` each (n, 5) with
        :math:`\\tau = A\\ddot s + B\\dot s^2 + C` (joint side); required for torque limits.
    scheme : {"interpolation", "collocation"}
        ``"interpolation"`` (default) imposes the rows of interval ``i`` at both its ends;
        ``"collocation"`` only at :math:`s_i` (both one-sided values), which is cheaper but lets
        the limits be exceeded inside the intervals (see :mod:`hybrid5.optim.verify`).
    """
    if scheme not in SCHEMES:
        raise InvalidInputError(f"scheme = {scheme!r}: expected one of {list(SCHEMES)}")
    s = check_grid(joint_path, gridpoints)

    def at(points, side):
        return _rows_at(path_point(joint_path, points, side, dynamics), limits, points.shape[0])

    (ar, br, cr, labels), (xr, lr) = at(s, "right")
    # the left-sided values differ from the right-sided ones only at interior breakpoints
    inner = np.flatnonzero(np.isin(s, joint_path.breakpoints[1:-1]))
    al, bl, cl, xl, ll = ar.copy(), br.copy(), cr.copy(), xr.copy(), list(lr)
    if inner.size:
        (al[inner], bl[inner], cl[inner], _), (xl[inner], ll_inner) = at(s[inner], "left")
        for k, name in zip(inner, ll_inner, strict=True):
            ll[k] = name
    delta = np.diff(s)
    if scheme == "interpolation":
        # second block on interval i: the rows at s_{i+1} (left side), x_{i+1} = x_i + 2 delta u
        a2 = np.vstack([al[1:] + 2.0 * delta[:, None] * bl[1:], ar[-1:]])
        b2 = np.vstack([bl[1:], br[-1:]])
        c2 = np.vstack([cl[1:], cr[-1:]])
        where = ("s_i", "s_i+1")
    else:  # collocation: both one-sided row sets at s_i only
        a2, b2, c2 = al, bl, cl
        where = ("s_i (right)", "s_i (left)")
    xmax = np.minimum(xr, xl)
    xlabel = [lr_ if xr_ <= xl_ else ll_ for xr_, xl_, lr_, ll_ in zip(xr, xl, lr, ll,
                                                                       strict=True)]
    for stop in joint_path.stops:
        k = int(np.argmin(np.abs(s - stop)))
        xmax[k] = X_STOP
        xlabel[k] = "stop (sharp corner)"
    return PathConstraints(s, np.hstack([ar, a2]), np.hstack([br, b2]), np.hstack([cr, c2]),
                           tuple(f"{n} at {where[0]}" for n in labels) +
                           tuple(f"{n} at {where[1]}" for n in labels),
                           xmax, tuple(xlabel))
