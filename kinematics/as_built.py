r"""As-built geometry: the robot as it was made, not as it was drawn.

A design file may carry an optional ``[as_built]`` table (absent = the ideal robot of
``[geometry]``). It gives, per arm ``i = 1, 2, 3``,

* the drive hinge ``A_i = R_i (\cos\varphi_i, \sin\varphi_i, 0)``: ``base_radius`` ``R_i`` (m) and
  ``base_azimuth`` ``\varphi_i`` (rad, nominal ``(i-1) 120°``); the arm turns in the vertical
  plane through ``A_i`` at azimuth ``\varphi_i`` (its hinge axis is
  ``h_i = (-\sin\varphi_i, \cos\varphi_i, 0)``; a tilted hinge axis is not modelled);
* the platform joint ``C_i = p + r_i (\cos\psi_i, \sin\psi_i, 0)``: ``platform_radius`` ``r_i``
  and ``platform_azimuth`` ``\psi_i``;
* ``L1`` and ``L2``, the drive-arm and forearm lengths;

and for the whole robot

* ``encoder_offset`` (5, rad): the true joint angle is the commanded one plus the offset,
  ``\theta_i = \theta_{i,\mathrm{cmd}} + \delta_i`` (joint order theta1, theta2, theta3, alpha,
  beta); the pose's wrist angles are the true ones, the joints' the commanded ones;
* ``swing_centre`` (3, m): the swing-axis point ``G - O_3`` (nominal ``(0, 0, -L_3)``);
* ``tool_length`` (m): ``G`` to the tool tip along the tool axis (nominal ``L_4 + L_5``).

The delta's kinematics stay exact: with ``d_i = p + j_i - A_i`` (``j_i`` the platform joint's
offset) written in arm ``i``'s frame, ``a = u_i\cdot d_i``, ``e = h_i\cdot d_i``, ``b = d_{i,z}``,
each arm is the circle-sphere problem of :func:`.delta.arm_angle` with its own ``L1_i``, ``L2_i``;
the forward kinematics is the three-sphere intersection (:func:`.delta.trilaterate`) about the
virtual elbows ``S_i = A_i - j_i + L1_i(\cos\theta_i u_i - \sin\theta_i e_z)`` with radii
``L2_i``.

Every kernel below takes the 27 parameters as one vector ``v`` (:data:`PARAMETER_NAMES`, numpy or
CasADi), so the calibration differentiates the same formulas the robot evaluates.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from . import delta, wrist
from . import ops as op
from .errors import DesignError, check_table

#: The per-arm keys of ``[as_built]`` (each a list of three numbers, arms 1, 2, 3).
ARM_KEYS = ("base_radius", "base_azimuth", "platform_radius", "platform_azimuth", "L1", "L2")
#: Every key of ``[as_built]`` with its length (1 = a number).
KEY_SIZES = {**{k: 3 for k in ARM_KEYS}, "encoder_offset": 5, "swing_centre": 3, "tool_length": 1}
_JOINTS = ("theta1", "theta2", "theta3", "alpha", "beta")
_LABELS = {"encoder_offset": _JOINTS, "swing_centre": ("x", "y", "z")}
#: Names of the 27 entries of the parameter vector, in its order.
PARAMETER_NAMES = tuple(
    [f"{key}[{i + 1}]" for i in range(3) for key in ARM_KEYS]
    + [f"encoder_offset[{j}]" for j in _JOINTS]
    + [f"swing_centre[{c}]" for c in ("x", "y", "z")] + ["tool_length"])
N_PARAMETERS = len(PARAMETER_NAMES)
#: The kind of each parameter: "length" (m) or "angle" (rad).
PARAMETER_KINDS = tuple("angle" if ("azimuth" in n or "encoder" in n) else "length"
                        for n in PARAMETER_NAMES)
_ENC, _SWING, _TOOL = 6 * 3, 6 * 3 + 5, 6 * 3 + 8
#: Largest accepted deviation of an azimuth or an encoder zero from nominal (rad): an as-built
#: table describes the drawn robot with small errors; the forward kinematics needs the arms in
#: their order around the axis.
MAX_ANGLE_DEVIATION = math.radians(10.0)
#: Largest accepted relative deviation of a length from nominal.
MAX_LENGTH_DEVIATION = 0.1


def nominal_vector(geometry) -> np.ndarray:
    """The parameter vector (27,) of the ideal robot of a :class:`.design.Geometry`."""
    arms = [[geometry.R, phi, geometry.r, phi, geometry.L1, geometry.L2]
            for phi in delta.ARM_AZIMUTHS]
    return np.array([x for arm in arms for x in arm]
                    + [0.0] * 5 + [0.0, 0.0, -geometry.L3, geometry.tool_length])


@dataclass(frozen=True, eq=False)
class AsBuilt:
    """The ``[as_built]`` table: the 27 parameters of :data:`PARAMETER_NAMES` as one vector.

    Build with :meth:`from_dict` (validated against the design's geometry and joint ranges) or
    :meth:`from_vector`; ``vector`` is read-only, shape (27,), SI (m, rad).
    """

    vector: np.ndarray

    @classmethod
    def from_vector(cls, vector, geometry, limits, *, source: str = "[as_built]") -> AsBuilt:
        """Validate a parameter vector (27,) against the nominal geometry and joint ranges."""
        v = np.array(vector, dtype=float).reshape(-1)
        if v.shape != (N_PARAMETERS,):
            raise DesignError(f"{source}: expected {N_PARAMETERS} parameters {list(PARAMETER_NAMES)}, "
                              f"got {v.shape[0]}")
        nominal = nominal_vector(geometry)
        for k, (name, kind) in enumerate(zip(PARAMETER_NAMES, PARAMETER_KINDS, strict=True)):
            value, ref = float(v[k]), float(nominal[k])
            if not math.isfinite(value):
                raise DesignError(f"{source} {name} = {value!r}: must be finite")
            if kind == "angle" and abs(value - ref) > MAX_ANGLE_DEVIATION:
                raise DesignError(
                    f"{source} {name} = {value!r} rad: more than {MAX_ANGLE_DEVIATION:.6g} rad "
                    f"(10 deg) from its nominal {ref!r} rad")
            if kind == "length" and abs(value - ref) > MAX_LENGTH_DEVIATION * geometry.L1:
                raise DesignError(
                    f"{source} {name} = {value!r} m: more than {MAX_LENGTH_DEVIATION * geometry.L1:.6g} m "
                    f"(0.1 L1) from its nominal {ref!r} m")
        for i in range(3):
            # the virtual elbows stay on their own side of the axis (see Design's own check)
            base, plat = float(v[6 * i]), float(v[6 * i + 2])
            lowest = base - plat + v[6 * i + 4] * min(math.cos(limits.theta_min + v[_ENC + i]),
                                                      math.cos(limits.theta_max + v[_ENC + i]))
            if base <= 0 or plat <= 0 or lowest <= 0:
                raise DesignError(
                    f"{source} arm {i + 1}: base_radius = {base!r} m, platform_radius = {plat!r} m: "
                    f"both must be > 0 and R_i - r_i + L1_i*cos(theta) > 0 over the drive range")
        v.setflags(write=False)
        return cls(vector=v)

    @classmethod
    def from_dict(cls, data: Any, geometry, limits, *, source: str = "[as_built]") -> AsBuilt:
        """Validate the ``[as_built]`` table: every key of :data:`KEY_SIZES`, none other."""
        check_table(data, KEY_SIZES, source, required=KEY_SIZES, error=DesignError)
        values = {}
        for key, size in KEY_SIZES.items():
            seq = [data[key]] if size == 1 else data[key]
            if not isinstance(seq, list | tuple) or len(seq) != size:
                raise DesignError(f"{source} {key} = {data[key]!r}: expected "
                                  + ("a number" if size == 1 else f"a list of {size} numbers"))
            for j, item in enumerate(seq):
                if isinstance(item, bool) or not isinstance(item, int | float):
                    label = key if size == 1 else f"{key}[{_label(key, j)}]"
                    raise DesignError(f"{source} {label} = {item!r}: expected a number")
            values[key] = [float(x) for x in seq]
        arms = [values[key][i] for i in range(3) for key in ARM_KEYS]
        vector = arms + values["encoder_offset"] + values["swing_centre"] + values["tool_length"]
        return cls.from_vector(vector, geometry, limits, source=source)

    @classmethod
    def ideal(cls, geometry, limits) -> AsBuilt:
        """The as-built table of the drawn robot (every deviation zero)."""
        return cls.from_vector(nominal_vector(geometry), geometry, limits)

    def to_dict(self) -> dict[str, Any]:
        """The table :meth:`from_dict` reads (lists of floats; ``tool_length`` a float)."""
        v = [float(x) for x in self.vector]
        out: dict[str, Any] = {key: [v[6 * i + k] for i in range(3)] for k, key in enumerate(ARM_KEYS)}
        out["encoder_offset"] = v[_ENC:_SWING]
        out["swing_centre"] = v[_SWING:_TOOL]
        out["tool_length"] = v[_TOOL]
        return out

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, AsBuilt):
            return NotImplemented
        return bool(np.array_equal(self.vector, other.vector))

    __hash__ = None  # an array inside: not hashable


def _label(key: str, j: int) -> str:
    return _LABELS.get(key, ("1", "2", "3"))[j]


# --- kernels on the parameter vector (numpy or CasADi) --------------------------------------------


def arm_parameters(v, arm: int):
    """Arm ``arm``'s (0..2) hinge ``A_i``, plane direction ``(cos φ_i, sin φ_i)``, platform-joint
    offset ``j_i``, ``L1_i``, ``L2_i`` and encoder offset, from the parameter vector ``v``."""
    base, phi, plat, psi, L1, L2 = (v[6 * arm + k] for k in range(6))
    direction = (op.cos(phi), op.sin(phi))
    hinge = (base * direction[0], base * direction[1], 0.0 * base)
    joint = (plat * op.cos(psi), plat * op.sin(psi), 0.0 * plat)
    return hinge, direction, joint, L1, L2, v[_ENC + arm]


def swing_rotation(alpha_cmd, v):
    """True swing angle ``α = α_cmd + δ_α`` (rad)."""
    return alpha_cmd + v[_ENC + 3]


def wrist_offsets(v):
    """The wrist's encoder offsets ``(δ_α, δ_β)`` (rad): pose angle = commanded + offset."""
    return v[_ENC + 3], v[_ENC + 4]


def platform_from_tip(tip, alpha, v):
    """Platform centre ``O3 = P - g - l a(α)`` (m) for the true swing ``α``; ``g = G - O3``."""
    g = tuple(v[_SWING + k] for k in range(3))
    return op.sub3(op.sub3(tip, g), op.scale3(v[_TOOL], wrist.tool_axis(alpha)))


def tool_tip(p, alpha, v):
    """Tool tip ``P = O3 + g + l a(α)`` (m) for the true swing ``α``."""
    g = tuple(v[_SWING + k] for k in range(3))
    return op.add3(op.add3(p, g), op.scale3(v[_TOOL], wrist.tool_axis(alpha)))


def forearm_base(p, arm: int, v):
    """``d_i = C_i - A_i = p + j_i - A_i`` (m) as ``(a, e, b)`` in arm ``i``'s frame."""
    hinge, (c, s), joint, *_ = arm_parameters(v, arm)
    d = op.sub3(op.add3(p, joint), hinge)
    return c * d[0] + s * d[1], -s * d[0] + c * d[1], d[2]


def arm_angles(p, v, *, elbow_out: bool = True):
    """Commanded drive angles and ``K/ρ`` of the three arms: three ``(theta_cmd, ratio)`` pairs.

    Each arm is :func:`.delta.arm_angle` with its own frame and lengths; the encoder offset is
    subtracted (``θ_cmd = θ - δ_i``).
    """
    out = []
    for i in range(3):
        a, e, b = forearm_base(p, i, v)
        _, _, _, L1, L2, offset = arm_parameters(v, i)
        theta, ratio = delta.arm_angle(a, e, b, L1, L2, elbow_out=elbow_out)
        out.append((theta - offset, ratio))
    return tuple(out)


def virtual_elbows(thetas_cmd, v):
    """Virtual elbows ``S_i = A_i - j_i + L1_i (cos θ_i u_i - sin θ_i e_z)`` (three 3-tuples)."""
    out = []
    for i in range(3):
        hinge, (c, s), joint, L1, _, offset = arm_parameters(v, i)
        theta = thetas_cmd[i] + offset
        radial, down = L1 * op.cos(theta), L1 * op.sin(theta)
        out.append((hinge[0] - joint[0] + radial * c, hinge[1] - joint[1] + radial * s, -down))
    return tuple(out)


def platform_fk(thetas_cmd, v):
    """Platform centre and discriminant from commanded drive angles (three-sphere intersection
    with radii ``L2_i``, :func:`.delta.trilaterate`)."""
    radii = tuple(v[6 * i + 5] for i in range(3))
    return delta.trilaterate(*virtual_elbows(thetas_cmd, v), radii)


def tip_of_joints(joints, v):
    """Tool tip (m, 3-tuple) of commanded joints ``(θ1, θ2, θ3, α)`` (components): the as-built
    forward kinematics that the calibration fits."""
    p, _ = platform_fk(joints[:3], v)
    return tool_tip(p, swing_rotation(joints[3], v), v)


def branch_indicators(p, thetas_cmd, v):
    r"""``w_i·t_i`` (m²/rad) per arm, positive on the elbow-out branch (see
    :func:`.delta.branch_indicator_trig`), with ``w_i = p - S_i`` and
    ``t_i = L1_i(-\sin θ_i u_i - \cos θ_i e_z)``."""
    elbows = virtual_elbows(thetas_cmd, v)
    out = []
    for i in range(3):
        _, (c, s), _, L1, _, offset = arm_parameters(v, i)
        theta = thetas_cmd[i] + offset
        st, ct = op.sin(theta), op.cos(theta)
        w = op.sub3(p, elbows[i])
        out.append(op.dot3(w, (-L1 * st * c, -L1 * st * s, -L1 * ct)))
    return tuple(out)


def leans(p, v):
    """``|h_i·(C_i - B_i)| / L2_i`` per arm: the sine of each forearm's lean out of its plane."""
    return tuple(op.fabs(forearm_base(p, i, v)[1]) / v[6 * i + 5] for i in range(3))
