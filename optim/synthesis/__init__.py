r"""Dimensional synthesis of the hybrid robot: one CasADi/IPOPT problem per call.

A *prescribed workspace* is an upright cylinder of tool-tip positions
(:class:`PrescribedCylinder`: radius, height, top z; swing :math:`\alpha = 0`). The *kinematic
problem* (:class:`KinematicProblem`) chooses some of the design variables

* ``R-r``: the delta offset :math:`R - r` (m; :math:`r` stays fixed, since the delta's
  kinematics depend on :math:`R - r`, :math:`L_1`, :math:`L_2` only),
* ``L1``, ``L2``: drive arm and forearm (m),
* ``L3``: platform centre to swing axis (m),
* ``gear``: the gear ratio of the three delta axes (only the cycle problem depends on it),

within bounds so that every sampled point of the cylinder is reachable (every reachability margin
of :meth:`hybrid5.kinematics.Robot.reachability` >= 0: assembly :math:`1 - |K/\rho|`, drive range,
ball-joint cone :math:`\sin(\text{cone}) - |h_i\cdot p|/L_2`) with inverse condition number
:math:`\kappa^{-1} = \sigma_\min(J_p)/\sigma_\max(J_p) \ge k_\min`, and

* ``objective="length"``: minimises :math:`L_1 + L_2` (compactness), or
* ``objective="conditioning"``: maximises the smallest inverse condition number over the
  samples for a given :math:`L_1 + L_2`.

The *cycle problem* (:class:`CycleProblem`) minimises the standard-cycle time under the same
constraints, the design and the TOPP transcription in one NLP.

Every solve returns a :class:`SynthesisResult` (or :class:`CycleResult`); an infeasible problem
raises :class:`~hybrid5.optim.status.InfeasibleError`, a solver failure
:class:`~hybrid5.optim.status.SolverError`, an inaccurate solution warns. The result carries
a complete :class:`~hybrid5.kinematics.Design` (every key of the base design, the chosen
lengths replaced) that every other part of the toolkit reads.

Modules
-------
:mod:`.space`
    The prescribed cylinder, the design variables, their bounds, ``design_with``.
:mod:`.problems`
    ``KinematicProblem`` and ``CycleProblem``: validated data.
:mod:`.constraints`
    The NLPs' rows on symbolic geometry (CasADi): reachability margins, the smooth
    conditioning constraint, the D3 reduction of the samples, the cycle's torque and speed rows.
:mod:`.judge`
    The numpy checks of a design (``evaluate``, ``recheck``, ``evaluate_cycle``).
:mod:`.nlp`
    The NLPs' shared machinery, the IPOPT run, the starting points, the kinematic NLP.
:mod:`.codesign`
    The cycle (co-design) NLP.
:mod:`.multipliers`
    The price of every bound and constraint at an optimum (IPOPT's multipliers).
:mod:`.pareto`
    Epsilon-constraint Pareto fronts of the co-design (warm-started chains).

The standard-cycle timer the cycle problem is checked with (``cycle_check``) is
:mod:`hybrid5.optim.cycle`, shared with the cycle-time map. Every name below is importable from
``hybrid5.optim.synthesis``.
"""

from __future__ import annotations

from ..cycle import CYCLE_CHECK_GRIDPOINTS, CycleCheck, cycle_check
from .codesign import (
    BINDING_TOL,
    CYCLE_IPOPT_OPTIONS,
    CYCLE_THREADS,
    SD_MIN,
    CycleNLP,
    CycleResult,
    default_cycle_start,
    solve_cycle,
)
from .constraints import (
    CYCLE_ROW_NAMES,
    MARGIN_SAFETY,
    N_CONDITION,
    N_MARGINS,
    OFFSET_CLEARANCE,
    symmetric_samples,
)
from .judge import (
    FEASIBILITY_TOL,
    RECHECK_LEVEL,
    CycleEvaluation,
    DesignEvaluation,
    Recheck,
    evaluate,
    evaluate_cycle,
    evaluate_values,
    n_unassembled,
    recheck,
)
from .multipliers import ACTIVE_TOL, Multipliers, Price
from .nlp import (
    IPOPT_OPTIONS,
    START_CANDIDATES,
    KinematicNLP,
    SynthesisNLP,
    SynthesisResult,
    default_start,
    solve_kinematic,
)
from .problems import CYCLE_GRIDPOINTS, OBJECTIVES, CycleProblem, KinematicProblem, default_centres
from .space import (
    DEFAULT_BOUNDS,
    VARIABLES,
    Cylinder,
    PrescribedCylinder,
    design_values,
    design_with,
    latin_hypercube,
    parse_vary,
)

__all__ = [
    "ACTIVE_TOL",
    "BINDING_TOL",
    "CYCLE_CHECK_GRIDPOINTS",
    "CYCLE_GRIDPOINTS",
    "CYCLE_IPOPT_OPTIONS",
    "CYCLE_ROW_NAMES",
    "CYCLE_THREADS",
    "DEFAULT_BOUNDS",
    "FEASIBILITY_TOL",
    "IPOPT_OPTIONS",
    "MARGIN_SAFETY",
    "N_CONDITION",
    "N_MARGINS",
    "OBJECTIVES",
    "OFFSET_CLEARANCE",
    "RECHECK_LEVEL",
    "SD_MIN",
    "START_CANDIDATES",
    "VARIABLES",
    "CycleCheck",
    "CycleEvaluation",
    "CycleNLP",
    "CycleProblem",
    "CycleResult",
    "Cylinder",
    "DesignEvaluation",
    "KinematicNLP",
    "KinematicProblem",
    "Multipliers",
    "PrescribedCylinder",
    "Price",
    "Recheck",
    "SynthesisNLP",
    "SynthesisResult",
    "cycle_check",
    "default_centres",
    "default_cycle_start",
    "default_start",
    "design_values",
    "design_with",
    "evaluate",
    "evaluate_cycle",
    "evaluate_values",
    "latin_hypercube",
    "n_unassembled",
    "parse_vary",
    "recheck",
    "solve_cycle",
    "solve_kinematic",
    "symmetric_samples",
]
