r"""Time-optimal path parameterisation (TOPP) of a joint path, through toppra's TOPP-RA.

Given a :class:`~hybrid5.optim.paths.JointPath` :math:`q(s)`, find the fastest
:math:`s(t)` from rest to rest (or between given boundary path speeds) that respects the limits.
With :math:`x = \dot s^2` and :math:`u = \ddot s`, every limit of the limit model
(:mod:`hybrid5.optim.limits`) is linear in :math:`(u, x)` (Pham & Pham 2018, "A new approach to
time-optimal path parameterization based on reachability analysis", IEEE T-RO 34(3),
doi:10.1109/TRO.2018.2819195):

- joint torque (seed paper's dynamics, eq. 24 family, through ``dynamics.path_coefficients``):
  :math:`|A(s)u + B(s)x + C(s)| \le \tau_{max}`,
- joint acceleration :math:`|q'u + q''x| \le \ddot q_{max}`,
- tool-tip acceleration :math:`|p'u + p''x| \le a_{max}`: the vector lies in the plane of
  :math:`p', p''`, where the disc is replaced by the inscribed regular polygon of
  ``NORM_SIDES`` sides (conservative by at most :math:`1 - \cos(\pi/M)` = 0.48 %),
- joint speed :math:`x \le (\dot q_{max}/|q'|)^2` and tool-tip speed
  :math:`x \le (v_{max}/|p'|)^2` as bounds on :math:`x`,
- and any further :class:`~hybrid5.optim.limits.Limit` given in ``MotionLimits.extra``.

The package, by module: :mod:`.grid` (gridpoints, interval times), :mod:`.constraints` (the rows
on a grid), :mod:`.solvers` (TOPP-RA and the diagnosis of infeasibility), :mod:`.socp` (the
convex cross-check and fallback), :mod:`.solve` (:func:`topp`: retry ladder, verification,
refinement), :mod:`.result` (:class:`ToppResult`, samples), :mod:`.plots`.

Robustness (see ``docs/topp.md``): the grid always contains every breakpoint and keeps no
gridpoint closer than a quarter spacing to one; the rows are scaled to unit limits; a failed
seidel solve is retried on the SOCP; a true infeasibility raises
:class:`~hybrid5.optim.status.InfeasibleError` naming the path position and the constraint.
Every solution is verified between gridpoints (:mod:`hybrid5.optim.verify`) and the grid is
refined where a limit is exceeded by more than 1 %, until the check passes.
"""

from ..limits import NORM_SIDES, MotionLimits
from ..paths import JointPath
from ..timing import X_REST, interval_times, sample_times
from .constraints import SCHEMES, X_STOP, PathConstraints, path_constraints, path_point
from .grid import DEFAULT_GRIDPOINTS, MIN_GAP_FRACTION, check_grid, clean_grid, make_grid
from .plots import plot_phase_plane, plot_tool_speed, plot_topp_torques, plot_torques
from .result import ToppResult, TrajectorySamples
from .socp import solve_socp
from .solve import MAX_REFINEMENTS, MAX_SHRINKS, TOPP_TOL, topp

#: Kept for existing code: the motion limits were called ``Limits`` before the joint ranges of
#: the design got the name ``JointLimits``.
Limits = MotionLimits
#: Kept for existing code: the polygon of the tool-acceleration disc (now any norm limit's).
TOOL_ACC_SIDES = NORM_SIDES

__all__ = [
    "DEFAULT_GRIDPOINTS",
    "MAX_REFINEMENTS",
    "MAX_SHRINKS",
    "MIN_GAP_FRACTION",
    "SCHEMES",
    "TOPP_TOL",
    "X_REST",
    "X_STOP",
    "JointPath",
    "Limits",
    "MotionLimits",
    "PathConstraints",
    "ToppResult",
    "TrajectorySamples",
    "check_grid",
    "clean_grid",
    "interval_times",
    "make_grid",
    "path_constraints",
    "path_point",
    "plot_phase_plane",
    "plot_tool_speed",
    "plot_topp_torques",
    "plot_torques",
    "sample_times",
    "solve_socp",
    "topp",
]
