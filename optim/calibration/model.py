r"""The error model of the as-built robot and its identifiability.

The tool tip as a function of the commanded joints ``q`` and the 27 as-built parameters ``v``
(:data:`hybrid5.kinematics.as_built.PARAMETER_NAMES`) is the as-built forward kinematics
:func:`hybrid5.kinematics.as_built.tip_of_joints`; its Jacobian :math:`\partial P/\partial v`
(3 x 27 per pose) comes from CasADi on that same formula, built once per process.

Identifiability (Hollerbach & Wampler, "The calibration index and taxonomy for robot kinematic
calibration methods", IJRR 15(6), 1996; Sun & Hollerbach, "Observability index selection for
robot calibration", ICRA 2008): the stacked Jacobian of N poses, its columns scaled by the
parameters' tolerances, has singular values :math:`\sigma_1 \ge \dots \ge \sigma_P`; its rank is
the number of parameter combinations that tool-tip positions can tell apart. A QR factorisation
of the columns in the parameters' order picks that many parameters as the identifiable set; each
other parameter's effect is a combination of theirs (coefficients in physical units, m/rad where
a length stands for an angle) (printed by name, e.g. ``platform_radius[1]`` acts as
``-1 base_radius[1]``).
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import casadi as ca
import numpy as np
import scipy.linalg

from hybrid5.kinematics import InvalidInputError, as_built
from hybrid5.kinematics.as_built import N_PARAMETERS, PARAMETER_KINDS, PARAMETER_NAMES
from hybrid5.kinematics.design import JOINT_NAMES, Design
from hybrid5.kinematics.robot import as_rows

#: Default parameter scales (m, rad) for the identifiability: the tolerances of issue 15.
LENGTH_SCALE, ANGLE_SCALE = 1e-3, math.radians(0.3)
#: Singular values below this fraction of the largest count as zero (unidentifiable).
RANK_RTOL = 1e-6


def parameter_scales(length: float = LENGTH_SCALE, angle: float = ANGLE_SCALE) -> np.ndarray:
    """Scale (27,) of each parameter by its kind: ``length`` (m) or ``angle`` (rad)."""
    return np.array([length if k == "length" else angle for k in PARAMETER_KINDS])


def parameter_vector(design: Design) -> np.ndarray:
    """The design's as-built parameters (27,), the nominal ones for an ideal design."""
    if design.as_built is not None:
        return np.array(design.as_built.vector)
    return as_built.nominal_vector(design.geometry)


@functools.lru_cache(maxsize=1)
def _symbolic_jacobian() -> ca.Function:
    q = ca.SX.sym("q", 4)
    v = ca.SX.sym("v", N_PARAMETERS)
    tip = ca.vertcat(*as_built.tip_of_joints(tuple(q[i] for i in range(4)), v))
    return ca.Function("tip_jacobian", [q, v], [ca.jacobian(tip, v)], ["q", "v"], ["J"])


def check_joints(joints) -> np.ndarray:
    """Joint rows (N, 5) (rad), validated finite (:func:`hybrid5.kinematics.robot.as_rows`)."""
    return as_rows(joints, 5, "joints", JOINT_NAMES)[0]


def tips(joints, v) -> np.ndarray:
    """Tool tips (N, 3) (m) of commanded joints (N, 5) for parameters ``v`` (27,); NaN rows where
    the as-built delta does not assemble."""
    rows = check_joints(joints)
    with np.errstate(invalid="ignore"):
        out = as_built.tip_of_joints(tuple(rows[:, :4].T), np.asarray(v, dtype=float))
    return np.column_stack(out)


def tip_jacobian(joints, v) -> np.ndarray:
    r""":math:`\partial P/\partial v` (N, 3, 27) (m per unit of each parameter), by CasADi."""
    rows = check_joints(joints)
    n = rows.shape[0]
    jac = _symbolic_jacobian().map(n)(rows[:, :4].T, np.asarray(v, dtype=float))
    return np.asarray(jac).reshape(3, n, N_PARAMETERS).transpose(1, 0, 2)


@dataclass(frozen=True)
class Identifiability:
    r"""What tool-tip positions at a set of poses can tell about the 27 parameters.

    Attributes
    ----------
    n_poses, rank : int
        Poses and identifiable combinations (rank of the scaled stacked Jacobian).
    singular_values : (27,) array
        Of the scaled stacked Jacobian (m per scale), descending.
    identifiable : tuple of str
        The parameters kept (``rank`` of them, :func:`_independent_columns`), in order.
    unidentifiable : tuple of str
        The others (kept nominal by the calibration).
    combinations : dict of str to dict of str to float
        For each unidentifiable parameter, the identifiable ones with the same effect and their
        coefficients (physical units): ``{"platform_radius[1]": {"base_radius[1]": -1.0}}``; an
        empty dict means no effect at all (e.g. the roll encoder offset).
    null_space : (27, 27 - rank) array
        Parameter directions (physical units, unit norm after scaling) that move no tool tip.
    o1 : float
        Observability index :math:`(\sigma_1\cdots\sigma_r)^{1/r}/\sqrt{3N}` (D-optimality,
        Borm & Menq 1991) over the identifiable set (m per scale).
    o3 : float
        :math:`\sigma_r`, the smallest identifiable singular value (E-optimality, m per scale).
    """

    n_poses: int
    rank: int
    singular_values: np.ndarray
    identifiable: tuple[str, ...]
    unidentifiable: tuple[str, ...]
    combinations: dict[str, dict[str, float]]
    null_space: np.ndarray

    @property
    def o1(self) -> float:
        s = self.singular_values[: self.rank]
        return float(np.exp(np.mean(np.log(s))) / math.sqrt(3 * self.n_poses))

    @property
    def o3(self) -> float:
        return float(self.singular_values[self.rank - 1])

    @property
    def free_index(self) -> np.ndarray:
        """Indices (rank,) of the identifiable parameters in :data:`PARAMETER_NAMES`, sorted."""
        return np.array(sorted(PARAMETER_NAMES.index(n) for n in self.identifiable))

    def text(self) -> str:
        """A plain-text report: rank, indices, and every unidentifiable parameter's equivalent."""
        lines = [f"{self.n_poses} poses, {N_PARAMETERS} parameters, rank {self.rank} "
                 f"(identifiable combinations); O1 = {self.o1:.4g}, O3 = {self.o3:.4g} mm per "
                 f"tolerance unit", "kept nominal (not identifiable from tool-tip positions):"]
        for name in self.unidentifiable:
            combo = self.combinations[name]
            same = " ".join(f"{c:+.4g} {n}" for n, c in combo.items()) if combo else "no effect"
            lines.append(f"  {name}: acts as {same}")
        return "\n".join(lines)


def _independent_columns(scaled: np.ndarray, rank: int) -> np.ndarray:
    """``rank`` columns spanning the column space, taken in the parameters' order when possible
    (so that ``base_radius[i]`` is kept and ``platform_radius[i]`` is the one fixed).

    Gram-Schmidt in that order (a QR of the kept columns, twice orthogonalised): a column is kept
    when its part outside the span so far exceeds :data:`RANK_RTOL` of the largest singular value.
    Should round-off make the count differ from the SVD's rank, the columns of a pivoted QR
    (Businger & Golub 1965) are returned instead.
    """
    basis = np.zeros((scaled.shape[0], 0))
    keep = []
    threshold = RANK_RTOL * np.linalg.norm(scaled, 2)
    for k in range(scaled.shape[1]):
        rest = scaled[:, k] - basis @ (basis.T @ scaled[:, k])
        rest = rest - basis @ (basis.T @ rest)
        size = np.linalg.norm(rest)
        if size > threshold:
            basis = np.column_stack([basis, rest / size])
            keep.append(k)
    if len(keep) != rank:
        return scipy.linalg.qr(scaled, mode="economic", pivoting=True)[2][:rank]
    return np.array(keep)


def identifiability(joints, v, *, scales=None, rtol: float = RANK_RTOL,
                    jacobian: np.ndarray | None = None) -> Identifiability:
    """SVD and pivoted QR of the scaled stacked Jacobian at poses ``joints`` (N, 5), parameters
    ``v`` (27,); ``scales`` (27,) defaults to :func:`parameter_scales`. ``jacobian`` (N, 3, 27)
    may be passed when already computed (e.g. by finite differences, to cross-check)."""
    scales = parameter_scales() if scales is None else np.asarray(scales, dtype=float)
    jac = tip_jacobian(joints, v) if jacobian is None else np.asarray(jacobian, dtype=float)
    if not np.isfinite(jac).all():
        raise InvalidInputError("identifiability: the Jacobian is not finite at some pose "
                                "(a pose where the delta does not assemble)")
    phys = jac.reshape(-1, N_PARAMETERS)
    scaled = phys * scales * 1e3  # mm per tolerance unit
    # A = QR has A's singular values and right vectors in R (27 x 27): SVD of R, not of A
    square = np.linalg.qr(scaled, mode="r") if scaled.shape[0] >= N_PARAMETERS else scaled
    _, sigma, vt = np.linalg.svd(square, full_matrices=True)
    sigma = np.concatenate([sigma, np.zeros(N_PARAMETERS - sigma.size)])
    rank = int(np.sum(sigma > rtol * sigma[0]))
    keep = _independent_columns(scaled, rank)
    drop = np.array([k for k in range(N_PARAMETERS) if k not in set(keep)], dtype=int)
    combinations = {}
    coefs = np.linalg.lstsq(phys[:, keep], phys[:, drop], rcond=None)[0].reshape(len(keep), -1)
    for col, k in enumerate(drop):
        coef = coefs[:, col]
        big = np.abs(coef * scales[keep] / scales[k]) > 1e-3
        combinations[PARAMETER_NAMES[k]] = {PARAMETER_NAMES[j]: float(c)
                                            for j, c, b in zip(keep, coef, big, strict=True) if b}
    return Identifiability(
        n_poses=jac.shape[0], rank=rank, singular_values=sigma,
        identifiable=tuple(PARAMETER_NAMES[k] for k in keep),
        unidentifiable=tuple(PARAMETER_NAMES[k] for k in drop),
        combinations=combinations, null_space=(vt[rank:].T * scales[:, None]))
