r"""Robust least-squares calibration of the as-built parameters from tool-tip measurements.

The residuals are :math:`r_k(z) = (P(q_k; v_0 + S z) - P_k^\text{meas})/\sigma` for the
identifiable parameters only (:class:`.model.Identifiability`; the others stay nominal), with
``S`` the parameter scales and :math:`\sigma` the tracker noise. The fit is scipy's
``least_squares`` (trust-region reflective) with a robust loss (``soft_l1``, scale 3σ) and the
CasADi Jacobian; poses whose residual norm then exceeds ``outlier_sigma`` robust standard
deviations of a coordinate (estimated from the median residual norm, a chi(3) variable) are
flagged as outliers and the fit is repeated without them with the plain squared
loss, which gives the standard errors :math:`\operatorname{diag}(\hat\sigma^2 (J^TJ)^{-1})^{1/2}`
with :math:`\hat\sigma^2 = \lVert r\rVert^2/(3N - p)` (Gauss-Markov).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
import scipy.optimize
import scipy.stats

from hybrid5.kinematics import Design, InvalidInputError, Robot
from hybrid5.kinematics.as_built import PARAMETER_NAMES, AsBuilt
from hybrid5.kinematics.robot import as_rows
from hybrid5.optim.status import SolverError, SolveResult, SolveStats, Status

from .model import Identifiability, check_joints, identifiability, parameter_scales, parameter_vector
from .model import tip_jacobian as model_jacobian
from .model import tips as model_tips

#: Tracker noise assumed when none is given (m, one standard deviation per coordinate).
DEFAULT_NOISE = 1e-5
#: A pose is an outlier when its residual norm exceeds this many robust standard deviations of
#: one coordinate (a chi(3) variable exceeds 6 with probability 2e-7).
OUTLIER_SIGMA = 6.0
CHI3_MEDIAN = math.sqrt(scipy.stats.chi2.ppf(0.5, 3))
#: Largest median distance (m) between the measured and the nominal model's tool tips: beyond
#: it the file is in another unit or frame, not a robot built to tolerances.
MAX_NOMINAL_ERROR = 0.02
#: Largest accepted ratio of the fitted noise to the stated one: beyond it the measurements do
#: not fit the model (another frame, unmodelled errors, or a stated noise far too small).
MAX_NOISE_RATIO = 5.0
#: The robust losses of scipy's least_squares.
LOSSES = ("soft_l1", "huber", "cauchy", "arctan", "linear")


@dataclass
class Calibration(SolveResult):
    """A calibration: the fitted design, the estimates and the residuals.

    Attributes
    ----------
    design : Design
        The input design with ``[as_built]`` set to the estimates.
    identifiability : Identifiability
        At the nominal parameters and the measured poses; its identifiable set was fitted.
    names : tuple of str
        The fitted parameters.
    nominal, estimate, std_error : (p,) arrays
        Their nominal values, estimates and standard errors (m or rad).
    residual_before, residual_after : (N, 3) arrays
        Measured minus modelled tool tip (m), nominal and calibrated.
    outliers : (N,) bool
        Poses left out of the final fit.
    sigma : float
        Estimated noise (m) from the inliers' residuals.
    """

    design: Design | None = None
    identifiability: Identifiability | None = None
    names: tuple[str, ...] = ()
    nominal: np.ndarray = field(default_factory=lambda: np.zeros(0))
    estimate: np.ndarray = field(default_factory=lambda: np.zeros(0))
    std_error: np.ndarray = field(default_factory=lambda: np.zeros(0))
    residual_before: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    residual_after: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))
    outliers: np.ndarray = field(default_factory=lambda: np.zeros(0, dtype=bool))
    sigma: float = math.nan

    @property
    def rms_before(self) -> float:
        """Tool-tip RMS error (m, norm per pose) of the inliers, nominal model."""
        return _rms(self.residual_before[~self.outliers])

    @property
    def rms_after(self) -> float:
        """Tool-tip RMS error (m) of the inliers, calibrated model."""
        return _rms(self.residual_after[~self.outliers])


def _rms(residual) -> float:
    return float(np.sqrt(np.mean(np.sum(residual**2, axis=1)))) if len(residual) else math.nan


def check_measurements(design: Design, joints, measured) -> tuple[np.ndarray, np.ndarray]:
    """Validated commanded joints (N, 5) and measured tips (N, 3); every pose must be one the
    nominal robot reaches (:meth:`Robot.joint_reachability`), else an error naming the row."""
    q = check_joints(joints)
    tip = as_rows(measured, 3, "measured tips", ("x", "y", "z"))[0]
    if tip.shape[0] != q.shape[0]:
        raise InvalidInputError(f"{q.shape[0]} joint rows but {tip.shape[0]} measured tips")
    nominal = design.with_as_built(None)
    verdict = Robot(nominal).joint_reachability(q)
    bad = np.flatnonzero(~verdict.reachable)
    if bad.size:
        r = int(bad[0])
        raise InvalidInputError(
            f"measurement row {r}: joints {np.round(q[r], 6).tolist()} rad are not reachable by "
            f"the nominal robot ({verdict.describe(r)}; {bad.size} such row(s)): a wrong unit, a "
            f"wrong column order or a bad record")
    return q, tip


def calibrate(design: Design, joints, measured, *, noise: float = DEFAULT_NOISE,
              loss: str = "soft_l1", outlier_sigma: float = OUTLIER_SIGMA,
              structural_rank: int | None = None) -> Calibration:
    """Fit the identifiable as-built parameters to measured tool tips.

    Parameters
    ----------
    design : Design
        The nominal design (its ``[as_built]``, if any, is the starting point).
    joints : (N, 5) array
        Commanded joints (rad).
    measured : (N, 3) array
        Measured tool tips (m), in the robot's base frame.
    noise : float
        Tracker noise (m, one standard deviation per coordinate).
    loss : str
        scipy ``least_squares`` loss of the robust stage (``"soft_l1"``, ``"huber"``,
        ``"cauchy"``, ``"linear"``).
    outlier_sigma : float
        Outlier threshold in robust standard deviations of the per-pose residual norm.
    structural_rank : int, optional
        Rank the poses must reach (the model's rank over the workspace); a smaller rank at the
        given poses is an error listing the parameters they leave unidentified.

    Raises
    ------
    InvalidInputError
        Bad shapes, non-finite values, unreachable poses, fewer poses than identifiable
        parameters, or poses that cannot identify them.
    SolverError
        The least-squares solver did not converge.
    """
    if not (math.isfinite(noise) and noise > 0):
        raise InvalidInputError(f"noise = {noise!r} m: must be finite and > 0")
    if loss not in LOSSES:
        raise InvalidInputError(f"loss = {loss!r}: expected one of {list(LOSSES)}")
    if not (math.isfinite(outlier_sigma) and outlier_sigma > 0):
        raise InvalidInputError(f"outlier_sigma = {outlier_sigma!r}: must be finite and > 0")
    q, tip = check_measurements(design, joints, measured)
    v0 = parameter_vector(design)
    ident = identifiability(q, v0)
    need = ident.rank if structural_rank is None else structural_rank
    if q.shape[0] < need:
        raise InvalidInputError(f"{q.shape[0]} poses: at least {need} (the identifiable parameters) "
                                f"are needed, better three times as many")
    if ident.rank < need:
        raise InvalidInputError(f"the {q.shape[0]} poses identify only {ident.rank} of {need} "
                                f"parameter combinations (not identified: "
                                f"{', '.join(ident.unidentifiable)}): measure more varied poses")
    before = tip - model_tips(q, v0)
    median = float(np.median(np.linalg.norm(before, axis=1)))
    if median > MAX_NOMINAL_ERROR:
        raise InvalidInputError(
            f"measured tool tips are {median:.6g} m (median) from the nominal model's, more than "
            f"{MAX_NOMINAL_ERROR} m: are they in m, in the robot's base frame, in the column order "
            f"x, y, z?")
    free = ident.free_index
    scale = parameter_scales()[free]

    def vector(z):
        v = v0.copy()
        v[free] = v0[free] + scale * z
        return v

    def fun(z, rows):
        return ((model_tips(q[rows], vector(z)) - tip[rows]) / noise).ravel()

    def jac(z, rows):
        return (model_jacobian(q[rows], vector(z))[:, :, free] * scale / noise).reshape(-1, free.size)

    everything = np.ones(q.shape[0], dtype=bool)
    robust = scipy.optimize.least_squares(fun, np.zeros(free.size), jac=jac, loss=loss, f_scale=3.0,
                                          args=(everything,), x_scale=1.0)
    norms = np.linalg.norm(robust.fun.reshape(-1, 3), axis=1)  # in units of the noise
    # robust sigma of one coordinate: the norm of three N(0, s²) is s times a chi(3) variable,
    # whose median is sqrt(chi2.ppf(0.5, 3)); never below the stated tracker noise
    spread = max(float(np.median(norms)) / CHI3_MEDIAN, 1.0)
    outliers = norms > outlier_sigma * spread
    inliers = ~outliers
    if inliers.sum() < need:
        raise InvalidInputError(f"{int(outliers.sum())} of {q.shape[0]} poses are outliers; "
                                f"{need} good ones are needed")
    final = scipy.optimize.least_squares(fun, robust.x, jac=jac, loss="linear", args=(inliers,),
                                         x_scale=1.0)
    if final.status <= 0:
        raise SolverError(f"calibration: least_squares did not converge ({final.message})",
                          status=Status.ITERATION_LIMIT if final.status == 0 else Status.ERROR)
    dof = 3 * int(inliers.sum()) - free.size
    sigma2 = float(final.fun @ final.fun) / dof if dof > 0 else math.nan
    cov = sigma2 * np.linalg.inv(final.jac.T @ final.jac)
    if not sigma2 <= MAX_NOISE_RATIO**2:
        raise InvalidInputError(
            f"after calibration the residuals are {noise * math.sqrt(sigma2):.3g} m per "
            f"coordinate, more than {MAX_NOISE_RATIO:g} times the stated tracker noise {noise:g} m: "
            f"the measurements do not fit the model (frame, unmodelled errors) or the noise is "
            f"understated (--noise)")
    v = vector(final.x)
    calibrated = design.with_as_built(AsBuilt.from_vector(v, design.geometry, design.limits))
    stats = SolveStats(solver="scipy least_squares (trf)", iterations=robust.nfev + final.nfev,
                       attempts=2, notes=[f"robust stage loss={loss}", "final stage inliers, linear"])
    return Calibration(
        status=Status.OPTIMAL, message=final.message, stats=stats, design=calibrated, identifiability=ident,
        names=tuple(PARAMETER_NAMES[k] for k in free), nominal=v0[free], estimate=v[free],
        std_error=scale * np.sqrt(np.diag(cov)),
        residual_before=before, residual_after=tip - model_tips(q, v),
        outliers=outliers, sigma=noise * math.sqrt(sigma2))
