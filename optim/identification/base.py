r"""Base parameters: the identifiable combinations of the standard parameters.

Some columns of the regressor :math:`Y` (:mod:`hybrid5.kinematics.regressor`) are linear
combinations of others for every state of the closed chain: the elbow mass moves with the arm
tip, the swing body, tool and payload all translate with the platform and turn about the same
swing axis. Stacking :math:`Y` over random states and taking the QR decomposition of its columns
in a preferred order (Gautier 1990, "Numerical calculation of the base inertial parameters of
robots"; FIGAROH does the same for serial robots) splits the parameters into independent
:math:`\pi_b` and dependent :math:`\pi_d` with

.. math::
    Y\pi = Y_b\,\beta, \qquad \beta = \pi_b + K\pi_d, \qquad K = R_{11}^{-1}R_{12},

where :math:`Y = Q[R_{11}\ R_{12}]` over the two groups. The numerical rank is judged on the
column-normalised stack (relative tolerance :data:`RANK_TOL`). Which parameter of a group leads
is the preferred order :data:`PREFERRED_ORDER`: the reflected rotor inertias, then the platform,
then the bodies in order of their own column.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.kinematics.regressor import N_PARAMETERS, PARAMETER_NAMES, PARAMETER_UNITS

__all__ = ["MEANINGS", "PREFERRED_ORDER", "RANK_TOL", "BaseParameters", "base_parameters",
           "random_joint_states"]

#: Relative tolerance on the diagonal of R (column-normalised stack) for an independent column.
RANK_TOL = 1e-8
#: Coefficients of K below this are rounding and set to zero.
COEFF_TOL = 1e-9

#: Order in which parameters are taken as the leaders of their base combinations.
PREFERRED_ORDER = tuple(
    [n for n in PARAMETER_NAMES if n.startswith("reflected_inertia")]
    + ["platform_mass", "forearm_mass", "arm_moment", "swing_moment"]
    + [n for n in PARAMETER_NAMES if not n.startswith("reflected_inertia")
       and n not in ("platform_mass", "forearm_mass", "arm_moment", "swing_moment")]
)

#: What a base parameter led by each standard parameter means (wu2017's structure).
MEANINGS = {
    "reflected_inertia_theta1": "inertia about hinge 1: rotor, arm and elbow mass",
    "reflected_inertia_theta2": "inertia about hinge 2: rotor, arm and elbow mass",
    "reflected_inertia_theta3": "inertia about hinge 3: rotor, arm and elbow mass",
    "reflected_inertia_alpha": "inertia about the swing axis: rotor, swing body, tool, payload",
    "reflected_inertia_beta": "inertia about the roll axis: rotor and the tool's axial inertia",
    "platform_mass": "mass that translates with the platform: platform, swing body, tool, payload",
    "forearm_mass": "forearm mass (its own column: the rods' cross term v_B . v_C)",
    "arm_moment": "first moment of each arm about its hinge: arm and elbow mass",
    "swing_moment": "first moment of the wrist about the swing axis: swing body, tool, payload",
}


def random_joint_states(robot, n: int, seed: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``n`` seeded reachable joints (rad) with random rates (rad/s) and accelerations (rad/s²).

    Poses uniform in a box inside the reachable workspace, joints by the IK, rates normal with
    standard deviation 2 rad/s, accelerations 20 rad/s² (the scale does not matter for the rank).
    """
    rng = np.random.default_rng(seed)
    poses = np.column_stack([rng.uniform(-0.2, 0.2, 4 * n), rng.uniform(-0.2, 0.2, 4 * n),
                             rng.uniform(-1.0, -0.8, 4 * n), rng.uniform(-1.5, 1.5, 4 * n),
                             rng.uniform(-np.pi, np.pi, 4 * n)])
    q = robot.ik(poses)
    q = q[~np.isnan(q).any(axis=1)][:n]
    if q.shape[0] < n:
        raise InvalidInputError(f"random states: only {q.shape[0]} of {n} poses reachable")
    return q, rng.normal(0.0, 2.0, (n, 5)), rng.normal(0.0, 20.0, (n, 5))


@dataclass(frozen=True)
class BaseParameters:
    r"""The base parameters of a regressor: which standard parameters lead, and their combinations.

    Attributes
    ----------
    independent : (nb,) int array
        Indices into :data:`PARAMETER_NAMES` of :math:`\pi_b`, in preferred order.
    dependent : (nd,) int array
        Indices of :math:`\pi_d`.
    K : (nb, nd) array
        :math:`\beta = \pi_b + K\pi_d` (units: ratio of the parameters' units, e.g. m²).
    unknown : (nu,) int array
        The standard parameters treated as unknown (all by default); the others are known and
        their torques subtracted before the fit.
    """

    independent: np.ndarray
    dependent: np.ndarray
    K: np.ndarray
    unknown: np.ndarray

    @property
    def count(self) -> int:
        """Number of base parameters :math:`n_b`."""
        return int(self.independent.size)

    @property
    def names(self) -> tuple[str, ...]:
        """Each base parameter named by its leading standard parameter."""
        return tuple(PARAMETER_NAMES[i] for i in self.independent)

    def of(self, pi) -> np.ndarray:
        r""":math:`\beta = \pi_b + K\pi_d` (nb,) of standard parameters ``pi`` (28,)."""
        pi = np.asarray(pi, dtype=float)
        return pi[self.independent] + self.K @ pi[self.dependent]

    def columns(self, Y: np.ndarray) -> np.ndarray:
        r""":math:`Y_b` (..., nb): the independent columns of a regressor (..., 28)."""
        return Y[..., self.independent]

    def combinations(self) -> tuple[str, ...]:
        """Each base parameter in words: the sum of standard parameters it stands for."""
        out = []
        for row, lead in zip(self.K, self.independent, strict=True):
            terms = [PARAMETER_NAMES[lead]]
            for c, j in zip(row, self.dependent, strict=True):
                if c != 0.0:
                    coeff = "" if abs(c - 1.0) < 1e-12 else f"{c:.6g} * "
                    terms.append(f"{coeff}{PARAMETER_NAMES[j]}")
            out.append(" + ".join(terms).replace("+ -", "- "))
        return tuple(out)

    def describe(self) -> list[dict]:
        """One record per base parameter: name, unit, combination and meaning (JSON-ready)."""
        return [{"name": n, "unit": PARAMETER_UNITS[n], "combination": c,
                 "meaning": MEANINGS.get(n, "its own standard parameter")}
                for n, c in zip(self.names, self.combinations(), strict=True)]


def base_parameters(regressor, *, n_states: int = 300, seed: int = 0, unknown=None
                    ) -> BaseParameters:
    r"""The base parameters of ``regressor`` by QR over random states.

    Parameters
    ----------
    regressor : hybrid5.kinematics.regressor.Regressor
    n_states : int
        Random states stacked (each gives 5 rows); 300 is ample for 28 columns.
    seed : int
    unknown : sequence of str, optional
        The standard parameters to identify; the rest are known (default: all unknown).

    Returns
    -------
    BaseParameters
    """
    idx = parameter_indices(unknown)
    q, qd, qdd = random_joint_states(regressor.dynamics.robot, n_states, seed)
    stack = regressor(q, qd, qdd).reshape(-1, N_PARAMETERS)
    order = [PARAMETER_NAMES.index(n) for n in PREFERRED_ORDER if PARAMETER_NAMES.index(n) in idx]
    A = stack[:, order]
    norms = np.linalg.norm(A, axis=0)
    zero = norms <= RANK_TOL * norms.max()
    _, r = np.linalg.qr(np.where(zero, 0.0, A / np.where(zero, 1.0, norms)))
    keep = (np.abs(np.diag(r)) > RANK_TOL) & ~zero
    independent = np.array(order)[keep]
    dependent = np.array(order)[~keep]
    # beta = pi_b + K pi_d from the least-squares fit of the dependent columns on the independent
    K = np.linalg.lstsq(stack[:, independent], stack[:, dependent], rcond=None)[0]
    K[np.abs(K) < COEFF_TOL] = 0.0
    return BaseParameters(independent, dependent, K, np.array(sorted(idx)))


def parameter_indices(names) -> list[int]:
    """Indices of standard parameter ``names`` (all when None); unknown names are an error."""
    if names is None:
        return list(range(N_PARAMETERS))
    names = list(names)
    bad = [n for n in names if n not in PARAMETER_NAMES]
    if bad:
        raise InvalidInputError(f"unknown parameter(s) {bad}; known parameters are "
                                f"{list(PARAMETER_NAMES)}")
    if not names:
        raise InvalidInputError("no parameter to identify: give at least one name")
    return sorted(PARAMETER_NAMES.index(n) for n in names)
