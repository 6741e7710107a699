r"""Identification of the base parameters from a torque log: weighted least squares and a
physically consistent solution.

With the log stacked, :math:`y = \tau - Y_{known}\pi_{known}` (the torques of the parameters
held known subtracted) and the base regressor :math:`Y_b` (:mod:`.base`):

1. **Ordinary least squares** :math:`\hat\beta_0 = \arg\min |Y_b\beta - y|^2`, then the noise of
   each joint from its residual, :math:`\hat\sigma_j^2 = |r_j|^2 / (N - n_b/5)`.
2. **Weighted least squares** (Gautier & Poignet 2001): every row of joint :math:`j` divided by
   :math:`\hat\sigma_j`, :math:`\hat\beta = (A^TA)^{-1}A^Tb`; the covariance
   :math:`\Sigma = \hat s^2(A^TA)^{-1}` with :math:`\hat s^2 = |A\hat\beta - b|^2/(5N - n_b)`,
   standard errors :math:`\sqrt{\Sigma_{kk}}`.
3. **Physically consistent** standard parameters (Sousa & Cortesão 2014; Wensing et al. 2017 for
   the semidefinite form): the same weighted residual over :math:`\pi` (:math:`Y\pi = Y_b\beta`),
   (divided by the weighted torques' sum of squares), plus a small pull
   :math:`\rho|(\pi_d - \pi_{0,d})/\pi_{0,d}|^2` of the dependent parameters
   (and the arm mass) to the prior design, which fixes the directions the data cannot see,
   subject to positive masses (:data:`MIN_MASS`), and for each body with a point mass
   :math:`m` at distance :math:`c = h/m` and an inertia :math:`I` about its centre
   (:math:`K = I + mc^2`), the linear matrix inequality

   .. math::
       \begin{bmatrix} K & h \\ h & m \end{bmatrix} \succeq 0
       \;\Leftrightarrow\; I = K - h^2/m \ge 0,

   (solved as the equivalent cone :math:`|(2h, K - m)| \le K + m`), with the centre inside the
   body, :math:`0 \le h \le m\,\ell` (:math:`\ell = L_1` for the
   arm, :math:`L_4 + L_5` for the swing body and the tool), the tool's triangle inequality
   :math:`I_\parallel \le 2I_\perp` (as the LMI with :math:`K_t - I_\parallel/2`), and
   non-negative rotor inertias and friction. Solved by cvxpy with Clarabel; the arm's mass
   itself never enters the torques and is a variable of the LMI only.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import cvxpy as cp
import numpy as np

from hybrid5.kinematics.design import JOINT_NAMES, Design
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.kinematics.regressor import (
    N_PARAMETERS,
    PARAMETER_NAMES,
    Regressor,
    design_from_parameters,
    standard_parameters,
)

from ..status import SolveResult, SolveStats, Status, check_status, from_cvxpy
from .base import BaseParameters, base_parameters, parameter_indices

__all__ = ["MIN_MASS", "MIN_RANGE", "PRIOR_WEIGHT", "Identification", "identify",
           "log_condition"]

#: Smallest mass (kg) the consistent solution may give a body that must have one.
MIN_MASS = 1e-3
#: A joint that moves less than this (rad, peak to peak) is still.
MIN_RANGE = 1e-4
#: Weight of the pull to the prior design, per parameter (relative change squared), against
#: the weighted torque residual divided by the weighted torques' sum of squares.
PRIOR_WEIGHT = 1e-8
#: Smallest torque noise assumed, as a fraction of each joint's RMS torque.
SIGMA_FLOOR = 1e-4
#: A log's base regressor is rank deficient when a singular value of its column-normalised
#: stack is below this fraction of the largest.
LOG_RANK_TOL = 1e-6

_P = {n: i for i, n in enumerate(PARAMETER_NAMES)}
_MUST_HAVE_MASS = ("forearm_mass", "platform_mass", "swing_mass", "tool_mass")
_NONNEGATIVE = ("elbow_mass", "payload_mass", "tool_inertia_axial",
                *(n for n in PARAMETER_NAMES if n.startswith(("reflected", "viscous", "coulomb"))))


@dataclass
class Identification(SolveResult):
    r"""Identified base and standard parameters of a log, with their uncertainty.

    Attributes
    ----------
    base : BaseParameters
    beta : (nb,) array
        Weighted least-squares base parameters (units of :attr:`BaseParameters.names`).
    standard_error : (nb,) array
        Their standard errors.
    beta_consistent : (nb,) array
        The base parameters of the physically consistent solution.
    pi : (28,) array
        The physically consistent standard parameters (:data:`PARAMETER_NAMES`).
    arm_mass : float
        The consistent solution's arm mass (kg; it enters the torques only through ``pi``).
    sigma : (5,) array
        Torque noise per joint estimated from the OLS residual (N·m).
    residual_rms : (5,) array
        RMS of the consistent solution's torque residual per joint (N·m).
    condition : float
        Condition number of the log's weighted, column-normalised base regressor.
    design : Design
        The prior design with the identified body model and friction.
    """

    base: BaseParameters = None
    beta: np.ndarray = field(default_factory=lambda: np.zeros(0))
    standard_error: np.ndarray = field(default_factory=lambda: np.zeros(0))
    beta_consistent: np.ndarray = field(default_factory=lambda: np.zeros(0))
    pi: np.ndarray = field(default_factory=lambda: np.zeros(0))
    arm_mass: float = float("nan")
    sigma: np.ndarray = field(default_factory=lambda: np.zeros(5))
    residual_rms: np.ndarray = field(default_factory=lambda: np.zeros(5))
    condition: float = float("nan")
    design: Design | None = None

    @property
    def relative_error(self) -> np.ndarray:
        """Standard error over ``|beta|`` (inf where beta is zero)."""
        with np.errstate(divide="ignore"):
            return self.standard_error / np.abs(self.beta)

    def summary(self) -> dict:
        out = super().summary()
        out.update({
            "condition": self.condition,
            "sigma_Nm": dict(zip(JOINT_NAMES, self.sigma.tolist(), strict=True)),
            "residual_rms_Nm": dict(zip(JOINT_NAMES, self.residual_rms.tolist(), strict=True)),
            "base_parameters": [
                {**d, "wls": float(b), "standard_error": float(s), "consistent": float(c)}
                for d, b, s, c in zip(self.base.describe(), self.beta, self.standard_error,
                                      self.beta_consistent, strict=True)],
            "standard_parameters": dict(zip(PARAMETER_NAMES, self.pi.tolist(), strict=True)),
            "arm_mass": self.arm_mass,
        })
        return out


def log_condition(Yb: np.ndarray, weights) -> float:
    r"""Condition number of a stacked base regressor ``Yb`` (N, 5, nb), rows of joint ``j``
    times ``weights[j]``, columns normalised to unit length (a choice of parameter units that
    does not favour any). :math:`\kappa = \sigma_{max}/\sigma_{min}`."""
    A = (Yb * np.asarray(weights, dtype=float)[None, :, None]).reshape(-1, Yb.shape[-1])
    s = np.linalg.svd(A / np.linalg.norm(A, axis=0), compute_uv=False)
    return float(s[0] / s[-1]) if s[-1] > 0 else float("inf")


def _check_log(q, qd, qdd, tau) -> tuple[np.ndarray, ...]:
    arrays = []
    for what, a in (("q", q), ("qd", qd), ("qdd", qdd), ("tau", tau)):
        a = np.asarray(a, dtype=float)
        if a.ndim != 2 or a.shape[1] != 5:
            raise InvalidInputError(f"log {what}: expected shape (N, 5), got {a.shape}")
        bad = np.argwhere(~np.isfinite(a))
        if bad.size:
            k, j = bad[0]
            raise InvalidInputError(f"log {what}: row {k}, {JOINT_NAMES[j]} is {a[k, j]}; every "
                                    f"value must be finite")
        arrays.append(a)
    if len({a.shape[0] for a in arrays}) != 1:
        raise InvalidInputError(f"log: q, qd, qdd, tau have {[a.shape[0] for a in arrays]} rows; "
                                f"expected the same number")
    span = np.ptp(arrays[0], axis=0)
    if (span < MIN_RANGE).all():
        raise InvalidInputError(f"log: the motion excites nothing: every joint moves less than "
                                f"{MIN_RANGE} rad (peak to peak {span.max():.3g} rad)")
    return tuple(arrays)


def _unexcited(A: np.ndarray, names: tuple[str, ...]) -> list[str]:
    """Base parameters in the numerical null space of the column-normalised ``A``."""
    norms = np.linalg.norm(A, axis=0)
    dead = [n for n, v in zip(names, norms, strict=True) if v <= LOG_RANK_TOL * norms.max()]
    live = norms > LOG_RANK_TOL * norms.max()
    _, s, vt = np.linalg.svd(A[:, live] / norms[live], full_matrices=False)
    null = vt[s < LOG_RANK_TOL * s[0]]
    involved = np.abs(null).max(axis=0) > 0.1 if null.size else np.zeros(live.sum(), bool)
    return dead + [n for n, hit in zip(np.array(names)[live], involved, strict=True) if hit]


def identify(regressor: Regressor, q, qd, qdd, tau, *, prior: Design | None = None,
             unknown=None, base: BaseParameters | None = None,
             prior_weight: float = PRIOR_WEIGHT) -> Identification:
    r"""Identify the body model and friction from a log of joint states and torques.

    Parameters
    ----------
    regressor : Regressor
        Of the robot's geometry.
    q, qd, qdd, tau : (N, 5) arrays
        Logged joints (rad), rates (rad/s), accelerations (rad/s²) and joint-side torques (N·m).
    prior : Design, optional
        Values of the known parameters and the prior of the consistent solution (default: the
        regressor's design).
    unknown : sequence of str, optional
        Standard parameters to identify (:data:`PARAMETER_NAMES`); default all, lumped into base
        parameters. An explicit list must be separately identifiable.
    base : BaseParameters, optional
        Precomputed :func:`.base_parameters` for ``unknown`` (saves the QR).
    prior_weight : float
        :math:`\rho`, the pull to the prior per parameter.

    Returns
    -------
    Identification

    Raises
    ------
    InvalidInputError
        A non-finite value (names row and joint), mismatched rows, a still motion, parameters
        that cannot be determined (named: lumped with others, or not excited by the log).
    UnreachablePoseError
        A logged row outside the workspace (names the row).
    SolverError
        The consistent solve failed.
    """
    stats = SolveStats(solver="numpy lstsq + cvxpy/Clarabel")
    prior = regressor.design if prior is None else prior
    q, qd, qdd, tau = _check_log(q, qd, qdd, tau)
    if unknown is not None:
        unknown = [PARAMETER_NAMES[i] for i in parameter_indices(unknown)]
    with stats.timer("base parameters"):
        base = base if base is not None else base_parameters(regressor, unknown=unknown)
    if unknown is not None and base.dependent.size:
        raise InvalidInputError(
            "cannot determine " + ", ".join(PARAMETER_NAMES[i] for i in base.dependent)
            + " separately: with the other parameters known they enter the torques only as "
            + "; ".join(c for c in base.combinations() if " + " in c or " - " in c))
    with stats.timer("regressor"):
        Y = regressor(q, qd, qdd)
    pi0 = standard_parameters(prior)
    known = np.setdiff1d(np.arange(N_PARAMETERS), base.unknown)
    y = tau - Y[..., known] @ pi0[known]
    Yb = base.columns(Y)
    n, nb = Yb.shape[0], base.count
    if 5 * n <= nb:
        raise InvalidInputError(f"log: {n} rows give {5 * n} equations for {nb} base parameters")
    missing = _unexcited(Yb.reshape(-1, nb), base.names)
    if missing:
        raise InvalidInputError(f"the log does not excite {', '.join(missing)}: these base "
                                f"parameters cannot be determined from it (move the joints "
                                f"they act on, in both directions)")

    with stats.timer("least squares"):
        A0, b0 = Yb.reshape(-1, nb), y.reshape(-1)
        beta0 = np.linalg.lstsq(A0, b0, rcond=None)[0]
        r0 = (A0 @ beta0 - b0).reshape(n, 5)
        sigma = np.sqrt((r0**2).sum(axis=0) / (n - nb / 5))
        # a noise-free log: the noise is taken as no less than 1e-4 of each joint's torque
        sigma = np.maximum(sigma, SIGMA_FLOOR * np.sqrt((tau**2).mean(axis=0)) + 1e-300)
        w = 1.0 / sigma
        A, b = (Yb * w[None, :, None]).reshape(-1, nb), (y * w).reshape(-1)
        beta, *_ = np.linalg.lstsq(A, b, rcond=None)
        s2 = float(np.sum((A @ beta - b) ** 2) / (5 * n - nb))
        cov = s2 * np.linalg.inv(A.T @ A)
    with stats.timer("consistent"):
        pi, arm_mass, status, iterations = _consistent(Y, y, w, pi0, prior, base, known,
                                                        prior_weight)
    stats.iterations = iterations
    stats.attempts = 1
    message = f"{nb} base parameters from {n} samples; consistent solve {status.value}"
    check_status(status, message)
    residual = tau - Y @ pi
    design = design_from_parameters(prior, pi, arm_mass=arm_mass)
    return Identification(
        status=status, message=message, stats=stats, base=base, beta=beta,
        standard_error=np.sqrt(np.diag(cov)), beta_consistent=base.of(pi), pi=pi,
        arm_mass=arm_mass, sigma=sigma, residual_rms=np.sqrt((residual**2).mean(axis=0)),
        condition=log_condition(Yb, w), design=design)


def _consistent(Y, y, w, pi0, prior, base, known, prior_weight):
    """The physically consistent standard parameters (cvxpy + Clarabel); see the module notes."""
    # the data term over the base parameters beta(pi) = pi_b + K pi_d (full column rank, so
    # the problem is well posed); |A beta - b|^2 = |R beta - Q^T b|^2 + const, A's columns unit
    Ab = (base.columns(Y) * w[None, :, None]).reshape(-1, base.count)
    norms = np.linalg.norm(Ab, axis=0)
    Q, R = np.linalg.qr(Ab / norms)
    b = (y * w).reshape(-1)
    rhs = Q.T @ b
    size = float(np.linalg.norm(rhs))  # the data term divided by the weighted torques' size
    R, rhs = R / size, rhs / size
    # the variables in units of the prior's values (z = pi / |pi_0|)
    scale = np.where(np.abs(pi0) > 0, np.abs(pi0), 1e-3)
    z = cp.Variable(N_PARAMETERS)
    x = cp.multiply(scale, z)
    beta = x[base.independent] + (base.K @ x[base.dependent] if base.dependent.size else 0.0)
    arm_mass = cp.Variable()
    m0 = prior.body.arm_mass
    # the pull acts on the dependent parameters only: the data fix beta = pi_b + K pi_d
    pull = base.dependent
    cost = cp.sum_squares(R @ cp.multiply(norms, beta) - rhs) + prior_weight * (
        cp.sum_squares(z[pull] - pi0[pull] / scale[pull]) + cp.square(arm_mass / m0 - 1.0))
    g = prior.geometry
    p = {k: x[i] for k, i in _P.items()}
    cons = [z[known] == pi0[known] / scale[known], arm_mass >= MIN_MASS]
    cons += [p[k] >= MIN_MASS for k in _MUST_HAVE_MASS]
    cons += [p[k] >= 0 for k in _NONNEGATIVE]
    bodies = ((p["arm_inertia"], p["arm_moment"], arm_mass, g.L1),
              (p["swing_inertia"], p["swing_moment"], p["swing_mass"], g.L4 + g.L5),
              (p["tool_inertia_transverse"] - 0.5 * p["tool_inertia_axial"], p["tool_moment"],
               p["tool_mass"], g.L4 + g.L5))
    for inertia, moment, mass, length in bodies:
        # the 2 x 2 LMI as its equivalent second-order cone |(2h, K - m)| <= K + m
        cons += [cp.SOC(inertia + mass, cp.hstack([2 * moment, inertia - mass])),
                 moment >= 0, moment <= mass * length]
    problem = cp.Problem(cp.Minimize(cost), cons)
    try:
        problem.solve(solver=cp.CLARABEL)
    except cp.error.SolverError:
        return pi0, m0, Status.NUMERICAL_ERROR, 0
    status = from_cvxpy(problem.status)
    iterations = int(problem.solver_stats.num_iters or 0)
    if not status.is_success:
        return pi0, m0, status, iterations
    pi = np.asarray(z.value, dtype=float) * scale
    pi[known] = pi0[known]
    return pi, float(arm_mass.value), status, iterations
