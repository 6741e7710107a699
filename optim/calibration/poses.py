r"""Measurement design: which N poses to measure so that the fit is best conditioned.

Greedy D-optimal selection (Atkinson, Donev & Tobias, *Optimum Experimental Designs*, 2007,
ch. 11; for robot calibration Sun & Hollerbach 2008): with the information matrix
:math:`M = \sum_k J_k^T J_k / \sigma^2` of the poses chosen so far (identifiable columns, scaled),
adding candidate ``c`` multiplies :math:`\det M` by
:math:`\det(I_3 + J_c M^{-1} J_c^T/\sigma^2)` (matrix determinant lemma), evaluated for every
candidate at once. The E-optimal variant adds, once :math:`M` is regular, the candidate that
raises its smallest eigenvalue most. Both are compared with random poses by the held-out error
(:func:`predicted_error`).
"""

from __future__ import annotations

import numpy as np

from hybrid5.kinematics import InvalidInputError, Robot

CRITERIA = ("D", "E")


def candidate_joints(robot: Robot, n: int, rng: np.random.Generator, *, margin: float = 0.1,
                     ) -> np.ndarray:
    """``n`` random reachable joint vectors (n, 5) of ``robot`` (rad): drive angles and swing
    uniform inside their ranges shrunk by ``margin`` (rad) at each end, roll uniform; rows that
    fail :meth:`Robot.joint_reachability` are drawn again."""
    lim = robot.design.limits
    out = np.empty((0, 5))
    while out.shape[0] < n:
        m = 4 * (n - out.shape[0]) + 16
        draw = np.column_stack([
            rng.uniform(lim.theta_min + margin, lim.theta_max - margin, (m, 3)),
            rng.uniform(lim.alpha_min + margin, lim.alpha_max - margin, m),
            rng.uniform(-np.pi, np.pi, m)])
        out = np.vstack([out, draw[robot.joint_reachability(draw).reachable]])
    return out[:n]


def select_poses(jacobians, n: int, *, criterion: str = "D", noise: float = 1.0) -> np.ndarray:
    """Indices (n,) of the candidates to measure, greedy D- or E-optimal.

    Parameters
    ----------
    jacobians : (M, 3, p) array
        Scaled tool-tip Jacobians of the M candidates over the p identifiable parameters.
    n : int
        Poses to choose, ``1 <= n <= M``.
    criterion : {"D", "E"}
    noise : float
        Tracker noise (same unit as the Jacobian's rows); scales :math:`M`, not the choice.
    """
    jac = np.asarray(jacobians, dtype=float) / noise
    if criterion not in CRITERIA:
        raise InvalidInputError(f"criterion = {criterion!r}: expected one of {list(CRITERIA)}")
    m, _, p = jac.shape
    if not 1 <= n <= m:
        raise InvalidInputError(f"n = {n}: must be between 1 and the {m} candidates")
    info = 1e-9 * np.trace(np.einsum("mki,mkj->ij", jac, jac)) / m * np.eye(p)
    chosen = np.zeros(m, dtype=bool)
    order = []
    for _ in range(n):
        if criterion == "E" and len(order) >= p:
            trial = info[None] + np.einsum("mki,mkj->mij", jac, jac)
            score = np.linalg.eigvalsh(trial)[:, 0]
        else:
            gain = np.eye(3) + np.einsum("mki,ij,mlj->mkl", jac, np.linalg.inv(info), jac)
            score = np.linalg.slogdet(gain)[1]
        score[chosen] = -np.inf
        best = int(np.argmax(score))
        chosen[best] = True
        order.append(best)
        info = info + jac[best].T @ jac[best]
    return np.array(order)


def predicted_error(fit_jacobians, test_jacobians, noise: float) -> float:
    r"""Predicted held-out tool-tip RMS error (m) of a least-squares fit at poses with Jacobians
    ``fit_jacobians`` (N, 3, p), at poses ``test_jacobians`` (K, 3, p), for tracker noise
    ``noise`` (m): :math:`\sqrt{\operatorname{tr}(J_t \Sigma J_t^T)/K}` with
    :math:`\Sigma = \sigma^2 (J^T J)^{-1}` (first order, unbiased model)."""
    a = np.asarray(fit_jacobians, dtype=float).reshape(-1, np.shape(fit_jacobians)[-1])
    cov = noise**2 * np.linalg.inv(a.T @ a)
    t = np.asarray(test_jacobians, dtype=float)
    return float(np.sqrt(np.einsum("kai,ij,kaj->", t, cov, t) / t.shape[0]))
