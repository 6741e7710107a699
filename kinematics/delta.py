r"""Closed-form kinematics of the rotary delta: one formula each, for numpy and for CasADi.

Notation (``docs/conventions.md``): arm ``i`` at azimuth :math:`\varphi_i = (i-1)\,120°`, radial
direction :math:`u_i = (\cos\varphi_i, \sin\varphi_i, 0)`, hinge axis
:math:`h_i = (-\sin\varphi_i, \cos\varphi_i, 0)`. With :math:`D = R - r` the *virtual elbow*

.. math:: S_i(\theta_i) = B_i - r\,u_i = (D + L_1\cos\theta_i)\,u_i - L_1\sin\theta_i\,e_z

is the point from which the platform centre :math:`O_3 = p` is at distance :math:`L_2`:
:math:`|p - S_i| = L_2` (the parallelogram seen as one rod, translated by ``-r u_i``).

Every function takes components (numpy arrays of any broadcastable shape, or CasADi scalars) and
geometry values that may themselves be CasADi symbols (for synthesis). Nothing here validates:
:class:`hybrid5.kinematics.Robot` does that at the boundary.
"""

from __future__ import annotations

import math

import numpy as np

from . import ops as op

#: Azimuths of the three arms (rad), fixed by the conventions.
ARM_AZIMUTHS = (0.0, 2.0 * math.pi / 3.0, 4.0 * math.pi / 3.0)
ARM_DIRECTIONS = tuple((math.cos(phi), math.sin(phi)) for phi in ARM_AZIMUTHS)
#: Rows per block of :func:`ik_blocks`: its 15 buffers of this size (2 MB) stay in L2/L3 cache,
#: and the ~90 numpy calls a block cost ~5 ns a pose (16384 measured ~7 % faster than 8192).
IK_BLOCK = 16384


def arm_frame_coordinates(p, arm: int, offset):
    """Platform centre in arm ``arm``'s frame: ``a = u_i·p - (R - r)``, ``e = h_i·p``, ``b = z0``.

    Parameters
    ----------
    p : tuple of 3
        Platform centre components (m).
    arm : int
        0, 1 or 2.
    offset : float or symbol
        ``R - r`` (m).
    """
    c, s = ARM_DIRECTIONS[arm]
    a = c * p[0] + s * p[1] - offset
    e = -s * p[0] + c * p[1]
    return a, e, p[2]


def arm_ik(p, arm: int, offset, L1, L2, *, elbow_out: bool = True):
    r"""Drive angle of one arm for a platform centre (closed form, both branches).

    With :math:`a = u_i\cdot p + r - R`, :math:`b = z_0`, :math:`e = h_i\cdot p`, the loop closure
    :math:`|B_i - C_i|^2 = L_2^2` reads
    :math:`(L_1\cos\theta - a)^2 + (L_1\sin\theta + b)^2 + e^2 = L_2^2`, i.e.

    .. math::
        a\cos\theta - b\sin\theta = K, \qquad K = \frac{L_1^2 + a^2 + b^2 + e^2 - L_2^2}{2L_1},

    so :math:`\sin(\psi - \theta) = K/\rho` with :math:`\psi = \operatorname{atan2}(a, b)`,
    :math:`\rho = \sqrt{a^2 + b^2}`. Writing :math:`\psi_0 = \operatorname{atan2}(-a, -b)`
    (continuous for :math:`z_0 < 0`), the two solutions are

    .. math::
        \theta_\text{out} = \psi_0 + \arcsin(K/\rho), \qquad
        \theta_\text{in} = \psi_0 + \pi - \arcsin(K/\rho).

    For :math:`z_0 < 0` the first has the larger :math:`\cos\theta` (elbow farther from the axis):
    :math:`\cos\theta_\text{out} - \cos\theta_\text{in} = 2\sin(\psi_0 + \pi/2)\cos(\arcsin(K/\rho))
    = -2 (b/\rho) \sqrt{1 - (K/\rho)^2} \ge 0`. This is the classical arm equation of the rotary
    delta (Williams, *The Delta Parallel Robot: Kinematics Solutions*, 2016, eq. for
    :math:`\theta_i`), and the seed's eq. (15) with its passive angle :math:`\theta_6` eliminated.

    Returns
    -------
    theta : like the inputs
        Drive angle (rad); NaN (numpy) where :math:`|K/\rho| > 1`.
    ratio : like the inputs
        :math:`K/\rho`; the arm assembles iff :math:`|K/\rho| \le 1`.
    """
    a, e, b = arm_frame_coordinates(p, arm, offset)
    return arm_angle(a, e, b, L1, L2, elbow_out=elbow_out)


def arm_angle(a, e, b, L1, L2, *, elbow_out: bool = True):
    r"""The circle-sphere solution of :func:`arm_ik` from the arm-frame coordinates ``(a, e, b)``
    of the forearm's far end relative to the hinge (m): ``(theta, K/rho)``.

    Shared by the ideal arms (:func:`arm_ik`) and the as-built ones
    (:func:`hybrid5.kinematics.as_built.arm_angles`), each with its own ``L1``, ``L2``.
    """
    k = (L1**2 + a**2 + b**2 + e**2 - L2**2) / (2.0 * L1)
    ratio = k / op.sqrt(a**2 + b**2)
    psi0 = op.atan2(-a, -b)
    theta = psi0 + op.asin(ratio) if elbow_out else psi0 + math.pi - op.asin(ratio)
    return theta, ratio


def arm_angles(p, offset, L1, L2, *, elbow_out: bool = True):
    """:func:`arm_ik` of the three arms: a tuple of three ``(theta, ratio)`` pairs."""
    return tuple(arm_ik(p, i, offset, L1, L2, elbow_out=elbow_out) for i in range(3))


def ik_blocks(rows, design, tol, *, elbow_out: bool = True):
    """Inverse kinematics of an ideal design and its verdict, in blocks of :data:`IK_BLOCK` rows.

    Each block is copied once into contiguous columns (numpy's SIMD loops need them), the
    platform centre is :func:`hybrid5.kinematics.wrist.platform_from_tip` written in place
    (``P - l a(α) = (x + l sin α, y, z + l cos α)``: negating a product is exact, so the bits
    are the same), then :func:`arm_angles_met`; the swing range is checked as in
    :func:`hybrid5.kinematics.robot.reachability_margins`. The fast path of
    :meth:`hybrid5.kinematics.Robot.ik`, bit-identical to its full path.

    Parameters
    ----------
    rows : (N, 5) float array
        Tool poses ``(x, y, z, alpha, beta)`` (m, rad), finite.
    design : Design
        Its ``geometry`` (``delta_offset``, ``L1``, ``L2``, ``L3``, ``tool_length``, m) and
        ``limits``.
    tol : float
        Allowed negative margin.

    Returns
    -------
    joints : (N, 5) array
        ``(theta1, theta2, theta3, alpha, beta)`` (rad), NaN rows where unreachable.
    met : (N,) bool array
        The row is reachable.
    """
    n = rows.shape[0]
    joints = np.empty_like(rows)
    met = np.empty(n, dtype=bool)
    g, limits = design.geometry, design.limits
    size = min(IK_BLOCK, n)
    block = np.empty((8, size))  # x y z alpha beta (the platform centre in place), theta 1-3
    worst, trig = np.empty(size), np.empty(size)
    work = tuple(np.empty(size) for _ in range(5))
    with np.errstate(all="ignore"):  # unreachable rows become NaN angles and fail
        for lo in range(0, n, IK_BLOCK):
            m = min(IK_BLOCK, n - lo)
            cols = block[:, :m]
            np.copyto(cols[:5], rows[lo:lo + m].T)
            x, y, z, alpha = cols[:4]
            w, s = worst[:m], trig[:m]
            np.subtract(alpha, limits.alpha_min, out=w)  # the swing range first, as the
            np.subtract(limits.alpha_max, alpha, out=s)  # smallest margin (NaN-propagating)
            np.minimum(w, s, out=w)
            np.sin(alpha, out=s)
            s *= g.tool_length
            x += s
            np.cos(alpha, out=s)
            s *= g.tool_length
            z += s
            z += g.L3
            arm_angles_met((x, y, z), g.delta_offset, g.L1, g.L2, limits, tol,
                           elbow_out=elbow_out, out=(cols[5:], met[lo:lo + m]),
                           worst=w, work=tuple(b[:m] for b in work))
            out, ok = joints[lo:lo + m], met[lo:lo + m]
            for k, row in enumerate((5, 6, 7, 3, 4)):  # by column: faster than one .T copy
                out[:, k] = cols[row]
            if not ok.all():
                out[~ok] = np.nan
    return joints, met


def arm_angles_met(p, offset, L1, L2, limits, tol, *, elbow_out: bool = True, out=None,
                   worst=None, work=None):
    r"""Numpy fast path of :func:`arm_angles` with the verdict of the per-arm margins.

    The same floating-point operations in the same order as :func:`arm_ik` and the per-arm
    margins of :func:`hybrid5.kinematics.robot.reachability_margins` (drive range, cone
    :math:`\sin(\mathrm{cone}) - |h_i\cdot p|/L_2`), so the angles are bit-identical, but in
    place in a few reused ``(N,)`` buffers: :math:`b^2 = z_0^2` and :math:`-b` once for the
    three arms, :math:`-a = (R - r) - (c x + s y)` directly (negation is exact; arm 1 has
    :math:`c = 1, s = 0`, so :math:`-a = (R - r) - x` and :math:`e = y` exactly), :math:`a^2`
    once per arm, and the margins reduced to their running minimum (``np.minimum`` keeps NaN)
    compared once with ``-tol``. The assembly margin :math:`1 - |K/\rho| \ge -tol` is not
    evaluated: where :math:`|K/\rho| > 1` (or it is NaN) ``arcsin`` gives NaN, so the drive
    range fails anyway, and where :math:`|K/\rho| \le 1` it holds; the verdict is the same.

    Parameters
    ----------
    p : 3-tuple of (N,) float arrays
        Platform centre (m).
    offset, L1, L2 : float
        ``R - r``, upper-arm and forearm lengths (m).
    limits : JointLimits
        ``theta_min``, ``theta_max``, ``cone`` (rad).
    tol : float
        Allowed negative margin.
    out : tuple (thetas, met), optional
        Where to write the result: a (3, N) float array and an (N,) bool array.
    worst : (N,) float array, optional
        The smallest margin of other conditions (rad or -, NaN where failed); it is lowered in
        place to the smallest of all. Default: no other condition.
    work : tuple of 5 (N,) float arrays, optional
        Scratch buffers (default: allocated here).

    Returns
    -------
    thetas : (3, N) array
        Drive angles (rad), NaN where an arm does not assemble.
    met : (N,) bool array
        Every margin (these and those in ``worst``) is ``>= -tol``.
    """
    x, y, z = p
    shape = np.shape(x)
    thetas, met = (np.empty((3, *shape)), np.empty(shape, dtype=bool)) if out is None else out
    worst = np.full(shape, np.inf) if worst is None else worst
    na, e, aa, ratio, t = (np.empty(shape) for _ in range(5)) if work is None else work
    bb, nb = np.multiply(z, z), np.negative(z)
    sin_cone = np.sin(limits.cone)  # as op.sin in reachability_margins (numpy's, not libm's)
    for arm, ((c, s), theta) in enumerate(zip(ARM_DIRECTIONS, thetas, strict=True)):
        if arm == 0:  # c = 1, s = 0 exactly (arm_frame_coordinates)
            np.subtract(offset, x, out=na)
            ee = y
        else:
            np.multiply(c, x, out=na)  # -a = offset - (c x + s y), e = -s x + c y
            np.multiply(s, y, out=t)
            na += t
            np.subtract(offset, na, out=na)
            np.multiply(-s, x, out=e)
            np.multiply(c, y, out=t)
            e += t
            ee = e
        np.multiply(na, na, out=aa)  # a^2, once for k and rho
        np.add(aa, L1**2, out=ratio)  # k = (L1^2 + a^2 + b^2 + e^2 - L2^2) / (2 L1) (arm_angle)
        ratio += bb
        np.multiply(ee, ee, out=t)
        ratio += t
        ratio -= L2**2
        ratio /= 2.0 * L1
        aa += bb
        np.sqrt(aa, out=aa)
        ratio /= aa  # K / rho
        np.arctan2(na, nb, out=na)  # psi0
        np.arcsin(ratio, out=t)
        if elbow_out:
            np.add(na, t, out=theta)
        else:
            na += math.pi
            np.subtract(na, t, out=theta)
        np.subtract(theta, limits.theta_min, out=t)
        np.minimum(worst, t, out=worst)
        np.subtract(limits.theta_max, theta, out=t)
        np.minimum(worst, t, out=worst)
        np.abs(ee, out=t)
        t /= L2
        np.subtract(sin_cone, t, out=t)
        np.minimum(worst, t, out=worst)
    np.greater_equal(worst, -tol, out=met)
    return thetas, met


def virtual_elbow(theta, arm: int, offset, L1):
    """Virtual elbow ``S_i = B_i - r u_i`` (m) as a 3-tuple, for drive angle ``theta``."""
    return virtual_elbow_trig(op.cos(theta), op.sin(theta), arm, offset, L1)


def virtual_elbow_trig(cos_theta, sin_theta, arm: int, offset, L1):
    """:func:`virtual_elbow` from ``cos θ`` and ``sin θ`` already computed."""
    c, s = ARM_DIRECTIONS[arm]
    radial = offset + L1 * cos_theta
    return (radial * c, radial * s, -L1 * sin_theta)


def branch_indicator_trig(p, cos_theta, sin_theta, arm: int, offset, L1):
    r""":math:`w_i\cdot t_i = -L_1(\sin\theta_i(u_i\cdot p - R + r) + \cos\theta_i z_0)` (m²/rad).

    Positive on the elbow-out branch, zero at the inverse (serial) singularity, negative on the
    elbow-in branch (:func:`arm_ik`); the :math:`L_1^2\sin\theta\cos\theta` terms of
    :math:`w_i = p - S_i` and :math:`t_i = dB_i/d\theta_i` cancel.
    """
    c, s = ARM_DIRECTIONS[arm]
    return -L1 * (sin_theta * (c * p[0] + s * p[1] - offset) + cos_theta * p[2])


def elbow(theta, arm: int, R, L1):
    """Elbow ``B_i = A_i + L1 (cos θ u_i - sin θ e_z)`` (m) as a 3-tuple."""
    return virtual_elbow(theta, arm, R, L1)


def platform_fk(theta1, theta2, theta3, offset, L1, L2):
    r"""Platform centre from the three drive angles, by three-sphere intersection (trilateration).

    The platform centre is at distance :math:`L_2` from the three virtual elbows :math:`S_i`. In
    the frame :math:`e_x = (S_2 - S_1)/d`, :math:`e_y \perp e_x` in the plane of the centres,
    :math:`e_z = e_x \times e_y`, with :math:`d = |S_2 - S_1|`, :math:`i = e_x\cdot(S_3 - S_1)`,
    :math:`j = e_y\cdot(S_3 - S_1)` and equal radii,

    .. math::
        x = d/2, \quad y = \frac{i^2 + j^2 - 2 i x}{2j}, \quad
        z = \sqrt{L_2^2 - x^2 - y^2}, \quad p = S_1 + x e_x + y e_y - z e_z.

    Nothing is divided by a difference of heights, so the solution stays exact when the centres
    are level (the case that breaks the textbook elimination, which divides by
    :math:`z_i - z_j`). The centres are at azimuths 0°, 120°, 240° at radii
    :math:`R - r + L_1\cos\theta_i > 0`, so their triangle is counter-clockwise seen from above,
    :math:`e_z` points up, and ``- z e_z`` picks the platform below the elbows (the forward
    branch of the conventions). The seed's geometric FK (circumcentre of the pyramid O3-BCD) is
    the same intersection.

    Returns
    -------
    p : tuple of 3
        Platform centre (m); NaN (numpy) where the spheres do not meet.
    discriminant : like the inputs
        :math:`L_2^2 - x^2 - y^2` (m²); the arms assemble iff it is >= 0.
    """
    centres = (virtual_elbow(theta1, 0, offset, L1), virtual_elbow(theta2, 1, offset, L1),
               virtual_elbow(theta3, 2, offset, L1))
    return trilaterate(*centres, L2)


def trilaterate(s1, s2, s3, L2):
    r"""The lower intersection of three spheres of radius ``L2`` centred at ``s1, s2, s3``.

    See :func:`platform_fk` for the construction and the choice of the lower point (the
    centres must be counter-clockwise seen from above). Returns ``(p, discriminant)``.
    ``L2`` may be a 3-tuple of radii :math:`(\rho_1, \rho_2, \rho_3)` (an as-built robot); then
    :math:`x = d/2 + (\rho_1^2 - \rho_2^2)/(2d)`, :math:`y` gains
    :math:`(\rho_1^2 - \rho_3^2)/(2j)` and the discriminant is :math:`\rho_1^2 - x^2 - y^2`
    (subtracting the first sphere's equation from the others; Fang, "Trilateration and
    extension to global positioning system navigation", J. Guid. Control Dyn. 9, 1986).
    """
    radii = L2 if isinstance(L2, tuple) else None
    d12 = op.sub3(s2, s1)
    d13 = op.sub3(s3, s1)
    d = op.norm3(d12)
    ex = op.scale3(1.0 / d, d12)
    i = op.dot3(ex, d13)
    ey_raw = op.sub3(d13, op.scale3(i, ex))
    j = op.norm3(ey_raw)
    ey = op.scale3(1.0 / j, ey_raw)
    ez = op.cross3(ex, ey)
    x = 0.5 * d
    if radii is not None:
        x = x + (radii[0] ** 2 - radii[1] ** 2) / (2.0 * d)
    y = (i**2 + j**2 - 2.0 * i * x) / (2.0 * j)
    if radii is not None:
        y = y + (radii[0] ** 2 - radii[2] ** 2) / (2.0 * j)
        L2 = radii[0]
    discriminant = L2**2 - x**2 - y**2
    z = op.sqrt(discriminant)
    p = op.sub3(op.add3(s1, op.add3(op.scale3(x, ex), op.scale3(y, ey))), op.scale3(z, ez))
    return p, discriminant


def forearm_vectors(p, thetas, offset, L1):
    """Forearm vectors ``w_i = C_i - B_i = p - S_i`` (m), a tuple of three 3-tuples."""
    return tuple(op.sub3(p, virtual_elbow(thetas[i], i, offset, L1)) for i in range(3))


def elbow_tangents(thetas, L1):
    r"""``t_i = dB_i/dθ_i = L_1(-\sin θ_i u_i - \cos θ_i e_z)`` (m/rad), a tuple of 3-tuples."""
    out = []
    for i in range(3):
        c, s = ARM_DIRECTIONS[i]
        st, ct = op.sin(thetas[i]), op.cos(thetas[i])
        out.append((-L1 * st * c, -L1 * st * s, -L1 * ct))
    return tuple(out)


def platform_jacobian(p, thetas, offset, L1):
    r"""Platform Jacobian :math:`J_p = \partial p / \partial \theta` (m/rad), exact.

    Differentiating :math:`|p - S_i|^2 = L_2^2` gives :math:`w_i\cdot\dot p = (w_i\cdot t_i)\dot\theta_i`,
    i.e. :math:`A\dot p = B\dot\theta` with rows :math:`w_i^T` of :math:`A` and
    :math:`B = \operatorname{diag}(w_i\cdot t_i)`. Then :math:`J_p = A^{-1}B` with
    :math:`A^{-1} = [w_2\times w_3,\ w_3\times w_1,\ w_1\times w_2]/\det A` (columns). The
    inverse-kinematic (serial) singularity is :math:`w_i\cdot t_i = 0`, the direct (parallel)
    one :math:`\det A = 0` (Gosselin & Angeles 1990).

    Returns
    -------
    rows : tuple of 3 tuples of 3
        ``rows[r][c] = dp_r/dθ_c``.
    det_a : like the inputs
        :math:`\det A` (m³).
    diag_b : tuple of 3
        :math:`w_i\cdot t_i` (m²/rad).
    """
    w = forearm_vectors(p, thetas, offset, L1)
    t = elbow_tangents(thetas, L1)
    det_a = op.det3(w[0], w[1], w[2])
    cof = (op.cross3(w[1], w[2]), op.cross3(w[2], w[0]), op.cross3(w[0], w[1]))
    diag_b = tuple(op.dot3(w[i], t[i]) for i in range(3))
    rows = tuple(tuple(cof[c][r] * diag_b[c] / det_a for c in range(3)) for r in range(3))
    return rows, det_a, diag_b


def platform_jacobian_inverse(p, thetas, offset, L1):
    r"""Inverse platform Jacobian :math:`J_p^{-1} = \partial\theta/\partial p` (rad/m), exact.

    From the same differentiated loop closures as :func:`platform_jacobian`,
    :math:`A\dot p = B\dot\theta` with rows :math:`w_i^T` of :math:`A` and
    :math:`B = \operatorname{diag}(w_i\cdot t_i)`, the inverse needs no matrix inversion:

    .. math::
        J_p^{-1} = B^{-1}A, \qquad
        \frac{\partial\theta_i}{\partial p} = \frac{w_i^T}{w_i\cdot t_i},

    with the forearm vectors :math:`w_i = p - S_i` (:func:`forearm_vectors`, m) and the elbow
    tangents :math:`t_i = dB_i/d\theta_i` (:func:`elbow_tangents`, m/rad) (Gosselin & Angeles
    1990). It is finite wherever the arms are off the inverse (serial) singularity
    :math:`w_i\cdot t_i = 0`, also at the direct singularity :math:`\det A = 0`, where
    :math:`J_p` is not.

    Parameters
    ----------
    p : tuple of 3
        Platform centre components (m): numpy arrays of any broadcastable shape (e.g. ``(N,)``)
        or CasADi expressions.
    thetas : tuple of 3
        Drive angles (rad), same kind as ``p``.
    offset, L1 : float or symbol
        ``R - r`` and the drive-arm length (m).

    Returns
    -------
    rows : tuple of 3 tuples of 3
        ``rows[r][c] = dθ_r/dp_c`` (rad/m), each shaped like the inputs.
    diag_b : tuple of 3
        :math:`w_i\cdot t_i` (m²/rad).
    """
    w = forearm_vectors(p, thetas, offset, L1)
    t = elbow_tangents(thetas, L1)
    diag_b = tuple(op.dot3(w[i], t[i]) for i in range(3))
    rows = tuple(tuple(w[r][c] / diag_b[r] for c in range(3)) for r in range(3))
    return rows, diag_b


def singularity_measures(p, thetas, offset, L1, L2):
    r"""Distances to the two kinds of singularity, each in [0, 1], 0 at the singularity.

    * inverse (serial): :math:`\min_i |w_i\cdot t_i| / (L_1 L_2)`, the smallest
      :math:`|\cos|` of the angle between a forearm and its elbow's path: 0 when an arm is fully
      stretched or folded against its forearm (the workspace boundary).
    * direct (parallel): :math:`|\det A| / L_2^3 = |\det[\hat w_1, \hat w_2, \hat w_3]|`: 0 when
      the three forearms are parallel to one plane, where the platform gains a free motion.
    """
    _, det_a, diag_b = platform_jacobian(p, thetas, offset, L1)
    scale = L1 * L2
    serial = op.minimum(*(op.fabs(b) / scale for b in diag_b))
    parallel = op.fabs(det_a) / L2**3
    return serial, parallel


def symmetric_eigenvalues(m):
    r"""Eigenvalues (ascending) of a symmetric 3x3 matrix in closed form (Smith 1961).

    With :math:`q = \operatorname{tr}M/3`, :math:`p = \sqrt{\operatorname{tr}((M - qI)^2)/6}`,
    :math:`B = (M - qI)/p` and :math:`\phi = \arccos(\det B / 2)/3`, the eigenvalues are
    :math:`q + 2p\cos(\phi + 2\pi k/3)`. Near a repeated eigenvalue ``arccos`` is ill-conditioned,
    so eigenvalues there carry an error of about :math:`p\sqrt{\varepsilon}` (tested at 1e-7
    relative against LAPACK). ``m`` is a tuple of rows.
    """
    q = (m[0][0] + m[1][1] + m[2][2]) / 3.0
    off = m[0][1] ** 2 + m[0][2] ** 2 + m[1][2] ** 2
    p2 = (m[0][0] - q) ** 2 + (m[1][1] - q) ** 2 + (m[2][2] - q) ** 2 + 2.0 * off
    p = op.sqrt(p2 / 6.0)
    safe_p = op.where(p > 0, p, 1.0)
    b = tuple(tuple((m[r][c] - (q if r == c else 0.0)) / safe_p for c in range(3)) for r in range(3))
    half_det = op.det3(b[0], b[1], b[2]) / 2.0
    half_det = op.fmin(op.fmax(half_det, -1.0), 1.0)
    phi = op.acos(half_det) / 3.0
    largest = q + 2.0 * p * op.cos(phi)
    smallest = q + 2.0 * p * op.cos(phi + 2.0 * math.pi / 3.0)
    middle = 3.0 * q - largest - smallest
    return smallest, middle, largest


def singular_values(jac_rows):
    """Singular values (descending) of a 3x3 Jacobian, from the eigenvalues of :math:`J^TJ`."""
    gram = tuple(
        tuple(sum(jac_rows[k][r] * jac_rows[k][c] for k in range(3)) for c in range(3))
        for r in range(3)
    )
    smallest, middle, largest = symmetric_eigenvalues(gram)
    return tuple(op.sqrt(op.fmax(v, 0.0)) for v in (largest, middle, smallest))


def inverse_condition(jac_rows):
    r"""Inverse condition number :math:`\sigma_\min/\sigma_\max` of a 3x3 Jacobian, in [0, 1].

    Computed from :func:`singular_values`, so the same formula serves numpy batches and CasADi.
    1 is isotropic, 0 singular.
    """
    largest, _, smallest = singular_values(jac_rows)
    return smallest / largest


def cone_angle(p, arm: int, L2):
    r"""Lean of forearm ``i`` out of its arm's plane, :math:`\arcsin(|h_i\cdot p| / L_2)` (rad)."""
    c, s = ARM_DIRECTIONS[arm]
    return op.asin(op.fabs(-s * p[0] + c * p[1]) / L2)
