r"""Elastostatics and first natural frequencies of the hybrid robot (virtual-joint model).

Elastic elements (parameters: :class:`.stiffness_params.StiffnessParameters`, the design's
``[stiffness]`` table), each a linear spring on one elastic coordinate :math:`e_k`:

* per arm :math:`i`: the gear/drive torsion :math:`\varphi_i` (rad, stiffness :math:`k_{d,i}`),
  the arm's bending at the elbow in its plane :math:`b_i` (m, along the elbow's path
  :math:`n_i = -\sin\theta_i u_i - \cos\theta_i e_z`, :math:`3EI/L_1^3`) and out of it
  :math:`c_i` (m, along the hinge axis :math:`h_i`, :math:`3EI_\perp/L_1^3`), and the forearm
  extension :math:`l_i` (m): two rods in parallel, each its axial stiffness :math:`EA/L_2` in
  series with two ball joints :math:`k_b`, so :math:`k_{f} = 2/(L_2/EA + 2/k_b)`;
* the wrist's gear torsions :math:`\varphi_\alpha, \varphi_\beta` (rad).

With the motors held, the elbow is
:math:`B_i = A_i + L_1(\cos\vartheta_i u_i - \sin\vartheta_i e_z) + b_i n_i + c_i h_i`,
:math:`\vartheta_i = \theta_i + \varphi_i`, the platform centre :math:`p` closes
:math:`\Phi_i = |p + r u_i - B_i|^2 - (L_2 + l_i)^2 = 0` and the pose is
:math:`X = (P(p, \alpha + \varphi_\alpha), \alpha + \varphi_\alpha, \beta + \varphi_\beta)`.
The 14 coordinates are independent, so the elastic energy is
:math:`U = \tfrac12 e^T K_e e` and the equilibrium under a generalised tool load :math:`W`
(force on the tip, N, and torques about the swing and roll axes, N·m) minimises
:math:`U - W^T X(e)`. Linearised at :math:`e = 0`, with
:math:`J_e = \partial X/\partial e` (:math:`\partial p/\partial e = -\Phi_p^{-1}\Phi_e`, implicit
differentiation), this is the virtual-joint model of Klimchik et al., *Mech. Mach. Theory* 70
(2013) 254, doi:10.1016/j.mechmachtheory.2013.07.005 (Pashkevich, Klimchik, Chablat, *Mech.
Mach. Theory* 46 (2011) 1843 for the delta):

.. math::
    C_X = J_e K_e^{-1} J_e^T, \qquad K_X = C_X^{-1}, \qquad \Delta X = C_X W .

No preload (gravity) stiffness is included. The natural frequencies are those of the rigid
model's bodies on these springs (massless elastic elements, Hoevenaars et al., *Mech. Mach.
Theory* 98 (2016), doi:10.1016/j.mechmachtheory.2015.11.016): with the tool Jacobian
:math:`J = \partial X/\partial q`, :math:`K_q = J^T K_X J`, and the mass matrix :math:`M(q)` of
:mod:`.dynamics` without the rotor inertias (the rotors sit behind the gear springs and are held
by the servo),

.. math::
    K_q v = \omega^2 M v, \qquad f_k = \omega_k / 2\pi .

Everything is one CasADi graph of the joints (and, for synthesis, of the design values):
:class:`Stiffness` evaluates it for numpy batches, :func:`frequency_rows` turns
:math:`f_1 \ge f_\min` into smooth rows >= 0 for an NLP.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from . import delta, wrist
from .design import JOINT_NAMES
from .dynamics import body_values, compile_function, energies
from .errors import Hybrid5Error, InvalidInputError
from .robot import Robot, as_rows
from .stiffness_params import StiffnessParameters

__all__ = ["ELASTIC_NAMES", "Equilibrium", "Stiffness", "design_frequency_function",
           "frequency_rows"]

#: The elastic coordinates, in the order of :attr:`Stiffness.elastic_jacobian`'s columns.
ELASTIC_NAMES = (*(f"{k}{i}" for i in (1, 2, 3) for k in ("drive", "bend", "lateral", "strut")),
                 "drive_alpha", "drive_beta")
_NEWTON_MAX = 30


def spring_compliances(params: StiffnessParameters, L1, L2) -> list:
    """Compliances ``1/k`` of the 14 elastic coordinates (0 for a rigid element), in
    :data:`ELASTIC_NAMES` order: rad/(N·m) for the drives, m/N for the others."""
    strut = 0.5 * (L2 / params.forearm_axial + 2.0 / params.ball_joint)
    bend = L1**3 / (3.0 * params.arm_bending)
    lateral = L1**3 / (3.0 * params.arm_lateral_bending)
    out = []
    for i in range(3):
        out += [1.0 / params.drive[i], bend, lateral, strut]
    return [*out, 1.0 / params.drive[3], 1.0 / params.drive[4]]


def elastic_pose(q, p, e, v):
    r"""Loop residuals :math:`\Phi` (m², 3) and pose :math:`X` (5) with elastic coordinates.

    ``q`` (5) joints, ``p`` (3) platform centre, ``e`` (14) elastic coordinates
    (:data:`ELASTIC_NAMES`), ``v`` the geometry (floats or CasADi symbols); CasADi in, CasADi out.
    """
    phi = []
    for i in range(3):
        drive, bend, lateral, strut = (e[4 * i + k] for k in range(4))
        theta = q[i] + drive
        c, s = delta.ARM_DIRECTIONS[i]
        u, h = (c, s, 0.0), (-s, c, 0.0)
        path = (-ca.sin(theta) * c, -ca.sin(theta) * s, -ca.cos(theta))
        elbow = delta.elbow(theta, i, v.R, v.L1)
        elbow = tuple(elbow[k] + bend * path[k] + lateral * h[k] for k in range(3))
        w = tuple(p[k] + v.r * u[k] - elbow[k] for k in range(3))
        phi.append(w[0] ** 2 + w[1] ** 2 + w[2] ** 2 - (v.L2 + strut) ** 2)
    alpha, beta = q[3] + e[12], q[4] + e[13]
    tip = wrist.tool_tip((p[0], p[1], p[2]), alpha, v.L3, v.L4 + v.L5)
    return ca.vertcat(*phi), ca.vertcat(*tip, alpha, beta)


def stiffness_expressions(q, v, params: StiffnessParameters):
    r"""``(K_X, K_q, M, J_e)`` at joints ``q`` (CasADi (5, 1)) for geometry/body values ``v``.

    ``K_X`` (5 x 5) the tool stiffness (N/m, N/rad, N·m/rad blocks of ``(x, y, z, alpha,
    beta)``), ``K_q = J^T K_X J`` (joint space, N·m/rad), ``M`` the mass matrix without rotor
    inertias (kg·m²), ``J_e`` (5 x 14) the pose Jacobian of the elastic coordinates.
    """
    offset = v.R - v.r
    p = ca.vertcat(*delta.platform_fk(q[0], q[1], q[2], offset, v.L1, v.L2)[0])
    ps, es = ca.SX.sym("p", 3), ca.SX.sym("e", 14)
    phi, pose = elastic_pose(q, ps, es, v)
    dp_de = -ca.solve(ca.jacobian(phi, ps), ca.jacobian(phi, es))
    jac_e = ca.jacobian(pose, ps) @ dp_de + ca.jacobian(pose, es)
    jac_e = ca.substitute(jac_e, ca.vertcat(ps, es), ca.vertcat(p, ca.DM.zeros(14)))
    comp = ca.diag(ca.vertcat(*spring_compliances(params, v.L1, v.L2)))
    k_x = ca.inv(jac_e @ comp @ jac_e.T)
    k_x = 0.5 * (k_x + k_x.T)
    x_of_q = ca.vertcat(*wrist.tool_tip((p[0], p[1], p[2]), q[3], v.L3, v.L4 + v.L5), q[3], q[4])
    jac = ca.jacobian(x_of_q, q)
    k_q = jac.T @ k_x @ jac
    qd = ca.SX.sym("qd", 5)
    rigid = body_values_without_rotors(v)
    kinetic, _ = energies(q, qd, rigid)
    mass = ca.jacobian(ca.gradient(kinetic, qd), qd)
    return k_x, 0.5 * (k_q + k_q.T), mass, jac_e


def body_values_without_rotors(v):
    """``v`` with zero reflected rotor inertias (the rotors are behind the gear springs)."""
    out = type(v)(**vars(v))
    out.reflected_inertia = (0.0,) * 5
    return out


def generalized_eigenvalues(k, m) -> np.ndarray:
    r"""Eigenvalues (ascending) of :math:`K v = \lambda M v`, batches ``(N, n, n)`` -> ``(N, n)``.

    :math:`M = LL^T` (Cholesky), :math:`\lambda = \operatorname{eig}(L^{-1} K L^{-T})`.
    """
    chol = np.linalg.cholesky(m)
    inv = np.linalg.inv(chol)
    return np.linalg.eigvalsh(inv @ k @ np.swapaxes(inv, -1, -2))


def frequency_rows(k, m, f_min: float):
    r"""Rows >= 0 exactly when the first natural frequency :math:`f_1 \ge f_\min` (smooth).

    :math:`f_1 \ge f_\min \iff A = K - (2\pi f_\min)^2 M \succeq 0`. With
    :math:`D = \operatorname{diag}(K)^{-1/2}` (congruence keeps the inertia) :math:`S = DAD`
    is dimensionless, and a symmetric matrix is positive semidefinite iff every coefficient
    :math:`c_k` of :math:`\det(tI + S) = t^n + c_1 t^{n-1} + \dots + c_n` is >= 0 (they are the
    elementary symmetric polynomials of its eigenvalues; as in
    :mod:`hybrid5.optim.synthesis.constraints`). The :math:`c_k` follow from the power sums
    :math:`p_j = \operatorname{tr} S^j` by Newton's identities,
    :math:`k c_k = \sum_{j=1}^k (-1)^{j-1} c_{k-j} p_j`, :math:`c_0 = 1`.

    Parameters
    ----------
    k, m : (n, n) numpy arrays or CasADi matrices
        Stiffness and mass matrix in the same coordinates (e.g. ``K_q`` and ``M``).
    f_min : float
        Hz.

    Returns
    -------
    list of n
        ``c_1 ... c_n`` (dimensionless), numpy floats or CasADi expressions.
    """
    omega2 = (2.0 * math.pi * f_min) ** 2
    n = k.shape[0]
    symbolic = isinstance(k, ca.SX | ca.MX | ca.DM) or isinstance(m, ca.SX | ca.MX | ca.DM)
    diag = ca.diag(k) if symbolic else np.diag(k)
    scale = 1.0 / (ca.sqrt(diag) if symbolic else np.sqrt(diag))
    d = ca.diag(scale) if symbolic else np.diag(scale)
    s = d @ (k - omega2 * m) @ d
    powers, power = [], s
    for _ in range(n):
        powers.append(ca.trace(power) if symbolic else np.trace(power))
        power = power @ s
    coeffs = [1.0]
    for kk in range(1, n + 1):
        coeffs.append(sum((-1) ** (j - 1) * coeffs[kk - j] * powers[j - 1]
                          for j in range(1, kk + 1)) / kk)
    return coeffs[1:]


@dataclass(frozen=True)
class Equilibrium:
    """Static equilibrium of the compliant model under a tool load (:meth:`Stiffness.equilibrium`).

    Attributes
    ----------
    deflection : (5,) array
        Pose change :math:`\\Delta X` (m, rad).
    elastic : (14,) array
        Elastic coordinates at equilibrium (:data:`ELASTIC_NAMES`).
    gradient_norm : float
        Norm of the energy gradient at the solution (N or N·m), the equilibrium residual.
    iterations : int
        Newton iterations.
    """

    deflection: np.ndarray
    elastic: np.ndarray
    gradient_norm: float
    iterations: int


class EquilibriumError(Hybrid5Error, RuntimeError):
    """The Newton solve of the compliant model's equilibrium did not converge."""


class Stiffness:
    """Tool stiffness, deflection and natural frequencies of one design.

    Parameters
    ----------
    robot : Robot
    params : StiffnessParameters, optional
        Defaults to the design's ``[stiffness]`` table, else :meth:`StiffnessParameters.default`.
    jit : bool
        Compile the function with the system C compiler (:func:`.dynamics.compile_function`,
        about 2 s once; same values, about 10 times faster on large batches such as maps).

    Notes
    -----
    Every method takes joints ``(5,)`` or ``(N, 5)`` (checked with :meth:`Robot.fk`,
    ``strict=True``) and returns the matching shape. The CasADi function is built once.
    """

    def __init__(self, robot: Robot, params: StiffnessParameters | None = None, *,
                 jit: bool = False):
        if not isinstance(robot, Robot):
            raise InvalidInputError(f"robot: expected a Robot, got {type(robot).__name__}")
        self.robot = robot
        self.params = params or robot.design.stiffness or StiffnessParameters.default()
        if not isinstance(self.params, StiffnessParameters):
            raise InvalidInputError(f"params: expected StiffnessParameters, got "
                                    f"{type(self.params).__name__}")
        self._values = body_values(robot.design)
        q = ca.SX.sym("q", 5)
        k_x, k_q, mass, jac_e = stiffness_expressions(q, self._values, self.params)
        #: ``q -> (K_X, K_q, M, J_e)`` (CasADi), see :func:`stiffness_expressions`.
        self.symbolic = ca.Function("stiffness", [q], [k_x, k_q, mass, jac_e],
                                    ["q"], ["K_X", "K_q", "M", "J_e"])
        self._function = compile_function(self.symbolic, jit)

    def __repr__(self) -> str:
        return f"Stiffness(design={self.robot.design.name!r})"

    def _evaluate(self, q):
        rows, single = as_rows(q, 5, "joints", JOINT_NAMES)
        self.robot.fk(rows, strict=True)
        out = self._function.map(rows.shape[0])(rows.T)
        mats = [np.asarray(o).reshape(o.shape[0], rows.shape[0], o.shape[1] // rows.shape[0])
                .transpose(1, 0, 2) for o in out]
        return mats, single

    def matrices(self, q):
        """``(K_X, K_q, M)``: tool stiffness, joint-space stiffness, mass matrix without rotors,
        each (5, 5) or (N, 5, 5); see :func:`stiffness_expressions` for the units."""
        (k_x, k_q, mass, _), single = self._evaluate(q)
        return tuple(a[0] if single else a for a in (k_x, k_q, mass))

    def cartesian(self, q) -> np.ndarray:
        """Tool stiffness :math:`K_X` (5, 5) or (N, 5, 5), rows/columns ``(x, y, z, alpha, beta)``."""
        return self.matrices(q)[0]

    def translational(self, q) -> np.ndarray:
        r"""Stiffness of the tool tip under a pure force, :math:`(C_X[:3, :3])^{-1}` (N/m)."""
        k_x = self.cartesian(q)
        return np.linalg.inv(np.linalg.inv(k_x)[..., :3, :3])

    def deflection(self, q, load) -> np.ndarray:
        r""":math:`\Delta X = K_X^{-1} W` (m, rad) for loads ``W`` (5,) or (N, 5) (N, N·m)."""
        k_x = self.cartesian(q)
        w = np.broadcast_to(np.asarray(load, dtype=float), k_x.shape[:-1])
        if not np.all(np.isfinite(w)):
            raise InvalidInputError(f"load = {load!r}: must be finite")
        return np.linalg.solve(k_x, w[..., None])[..., 0]

    def frequencies(self, q) -> np.ndarray:
        r"""Natural frequencies (Hz, ascending), (5,) or (N, 5): :math:`K_q v = \omega^2 M v`."""
        (_, k_q, mass, _), single = self._evaluate(q)
        f = np.sqrt(np.maximum(generalized_eigenvalues(k_q, mass), 0.0)) / (2.0 * math.pi)
        return f[0] if single else f

    def modes(self, q) -> tuple[np.ndarray, np.ndarray]:
        """Frequencies (Hz, (5,)) and M-normalised mode shapes (columns, (5, 5)) at one joint row."""
        _, k_q, mass = self.matrices(np.asarray(q, dtype=float).reshape(5))
        chol = np.linalg.cholesky(mass)
        inv = np.linalg.inv(chol)
        lam, vec = np.linalg.eigh(inv @ k_q @ inv.T)
        return np.sqrt(np.maximum(lam, 0.0)) / (2.0 * math.pi), inv.T @ vec

    @cached_property
    def _energy(self) -> ca.Function:
        # unknowns y: the platform displacement (3), each arm's drive, bend and lateral
        # coordinates (9) and the wrist's two (2); the forearm extensions follow from the
        # geometry, l_i = |C_i - B_i| - L2, so e carries 0 in their places
        q, y, w = ca.SX.sym("q", 5), ca.SX.sym("y", 14), ca.SX.sym("w", 5)
        v = self._values
        p0 = ca.vertcat(*delta.platform_fk(q[0], q[1], q[2], v.R - v.r, v.L1, v.L2)[0])
        zero = ca.SX.zeros(1)
        e = ca.vertcat(*(ca.vertcat(y[3 + 3 * i:6 + 3 * i], zero) for i in range(3)), y[12:14])
        phi, pose = elastic_pose(q, p0 + y[:3], e, v)
        pose0 = ca.vertcat(*wrist.tool_tip((p0[0], p0[1], p0[2]), q[3], v.L3, v.L4 + v.L5),
                           q[3], q[4])
        comp = spring_compliances(self.params, v.L1, v.L2)
        stretch = ca.sqrt(phi + v.L2**2) - v.L2
        energy = sum(0.5 * stretch[i] ** 2 / comp[4 * i + 3] for i in range(3))
        energy += sum(0.5 * e[k] ** 2 / comp[k] for k in range(14) if k % 4 != 3 or k >= 12)
        total = energy - ca.dot(w, pose - pose0)
        elastic = ca.vertcat(*(ca.vertcat(y[3 + 3 * i:6 + 3 * i], stretch[i]) for i in range(3)),
                             y[12:14])
        return ca.Function("equilibrium", [q, y, w], [ca.gradient(total, y),
                                                     ca.hessian(total, y)[0], pose - pose0,
                                                     elastic])

    def equilibrium(self, q, load, *, rtol: float = 1e-10) -> Equilibrium:
        r"""Exact static equilibrium under a tool load ``W`` (5,): Newton on :math:`U - W^T X`.

        An independent check of :meth:`deflection`: the unknowns are the platform displacement
        and the elastic coordinates other than the forearm extensions, which follow from the
        geometry (:math:`l_i = |C_i - B_i| - L_2`); nothing is linearised and no Jacobian of
        :math:`X(e)` is formed. Every element must be compliant (no ``inf``). Converged when a
        Newton step is below ``rtol`` times the solution plus the rounding of the positions,
        :math:`64\varepsilon(L_1 + L_2)`.

        Raises
        ------
        EquilibriumError
            Not converged in 30 Newton steps.
        """
        q = np.asarray(q, dtype=float).reshape(5)
        self.robot.fk(q, strict=True)
        w = np.asarray(load, dtype=float).reshape(5)
        if not np.all(np.isfinite(w)):
            raise InvalidInputError(f"load = {load!r}: must be finite")
        if min(spring_compliances(self.params, self._values.L1, self._values.L2)) <= 0:
            raise InvalidInputError("equilibrium: every element must be compliant (no inf)")
        y = np.zeros(14)
        rounding = 64.0 * np.finfo(float).eps * (self._values.L1 + self._values.L2)
        for it in range(1, _NEWTON_MAX + 1):
            grad, hess = (np.asarray(a) for a in self._energy(q, y, w)[:2])
            step = np.linalg.solve(hess, grad[:, 0])
            y = y - step
            if np.linalg.norm(step) <= rtol * np.linalg.norm(y) + rounding:
                grad, _, dx, elastic = (np.asarray(a) for a in self._energy(q, y, w))
                return Equilibrium(dx[:, 0], elastic[:, 0], float(np.linalg.norm(grad)), it)
        raise EquilibriumError(f"equilibrium: Newton step {np.linalg.norm(step):.3g} after "
                               f"{_NEWTON_MAX} steps, above rtol = {rtol:g} of the solution")


def design_frequency_function(design, f_min: float, params: StiffnessParameters | None = None
                              ) -> ca.Function:
    r"""``(q (5), design (5) = (R-r, L1, L2, L3, gear)) -> rows (5)``: :func:`frequency_rows` of
    :math:`K_q, M` with the geometry as CasADi inputs (the synthesis NLP's design vector,
    :data:`hybrid5.kinematics.dynamics.DESIGN_PATH_VALUES`; ``gear`` enters only the rotor
    inertias, which the frequency model leaves out). Rows >= 0 iff :math:`f_1 \ge f_\min` (Hz).
    """
    if not (isinstance(f_min, int | float) and math.isfinite(f_min) and f_min > 0):
        raise InvalidInputError(f"f_min = {f_min!r} Hz: must be a finite number > 0")
    q, x = ca.SX.sym("q", 5), ca.SX.sym("design", 5)
    v = body_values(design)
    v.R = v.r + x[0]
    v.L1, v.L2, v.L3 = x[1], x[2], x[3]
    params = params or design.stiffness or StiffnessParameters.default()
    _, k_q, mass, _ = stiffness_expressions(q, v, params)
    return ca.Function("frequency_rows", [q, x], [ca.vertcat(*frequency_rows(k_q, mass, f_min))],
                       ["q", "design"], ["rows"])
