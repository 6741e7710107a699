r"""MJCF (MuJoCo) model of any design, and the map from hybrid5 states to MuJoCo states.

The model (:func:`mjcf_xml`) has the bodies of the dynamics' body model
(``kinematics/dynamics.py``), with the closed loops of the delta cut at the platform joints and
closed again by equality constraints:

* ``arm{i}``: drive arm on hinge ``theta{i}`` (axis :math:`h_i` at :math:`A_i`); its inertial
  lumps the arm and the elbow point mass (exact: both turn rigidly about the hinge).
* ``forearm{i}``: the forearm as one slender rod from :math:`B_i` to :math:`C_i` on a ball joint
  ``ball{i}`` at the elbow; mass ``forearm_mass`` at its middle, transverse inertia
  :math:`mL_2^2/12`, and a tiny axial inertia :math:`\varepsilon = 10^{-3}\,mL_2^2/12` (the body
  model has none). The spin about its own axis is a free, unactuated degree of freedom that
  nothing drives: the ball joint and the loop closure transmit forces only, applied on the axis,
  so Euler's equation for the axisymmetric rod keeps :math:`\varepsilon\omega_\parallel`
  constant, zero from rest, and :math:`\varepsilon` never enters the motion of the robot.
* ``platform``: three slide joints ``x0, y0, z0`` (it only translates), mass ``platform_mass``.
* ``swing``: hinge ``alpha`` about :math:`y` through :math:`G`; ``tool``: hinge ``beta`` about
  the tool axis; the tool's inertial lumps the payload point mass at the tip (exact, on the axis).
* equality ``connect`` constraints tie the site at each forearm's end to the platform joint
  site :math:`C_i = O_3 + r u_i`; their softness is ``solref``/``solimp`` (defaults chosen near
  hard for validation: ``timeconst`` 1 ms at a 0.1 ms step, impedance 0.9999).
* rotor inertia: joint ``armature`` :math:`N_j^2 J_j`; viscous friction: joint ``damping``;
  Coulomb friction: joint ``frictionloss`` (MuJoCo's soft dry friction).
* drives: five ``motor`` actuators with ``gear`` :math:`N_j`, so that ``ctrl`` is the motor
  torque (:meth:`MujocoModel.ctrl` converts joint-side torques); ``ctrlrange`` and
  ``forcerange`` :math:`\pm` ``motor_peak_torque`` and the joint's ``actuatorfrcrange``
  :math:`\pm N_j\,` ``motor_peak_torque`` (``Drives.peak_torque``): MuJoCo saturates a drive
  where the real one does.
* joint ranges: ``theta1..3`` in ``[theta_min, theta_max]``, ``alpha`` in
  ``[alpha_min, alpha_max]`` (``Design.limits``; the roll is unlimited); MuJoCo's limit
  constraints act only once a joint leaves its range, so inside it the model is unchanged.
* a keyframe ``home`` at the reference posture, at rest (``mj_resetDataKeyframe``).
* contacts off by default; with ``floor`` a plane at that height (m) that the moving bodies'
  geoms collide with (and not with each other), e.g. a table under the tool.

The model is written assembled at a reference joint vector (default: the symmetric posture in
the middle of the drive range); hinge and slide ``ref`` values make MuJoCo's joint values equal
to the hybrid5 joints :math:`\theta_i, \alpha, \beta` and platform coordinates.
"""

from __future__ import annotations

import os
import sys
from dataclasses import dataclass
from functools import cached_property

import casadi as ca
import numpy as np

from . import delta
from .derivatives import chain_derivatives
from .design import JOINT_NAMES, Design
from .dynamics import GRAVITY
from .errors import DesignError, InvalidInputError
from .files import write_text
from .robot import Robot, as_rows

# MuJoCo picks its OpenGL backend when first imported: without a display, render off screen
# through EGL (Mesa's, present on the toolkit's machines) unless the user chose a backend.
if "DISPLAY" not in os.environ:
    os.environ.setdefault("MUJOCO_GL", "egl")

#: Relative axial inertia of the forearm rods (see the module notes).
AXIAL_INERTIA_RATIO = 1e-3
DEFAULT_TIMESTEP = 1e-4
DEFAULT_SOLREF = (1e-3, 1.0)
DEFAULT_SOLIMP = (0.9999, 0.9999, 0.001, 0.5, 2.0)


def _mujoco_warning(message: str) -> None:
    # called from C inside mj_step: must not raise (a Python warning may, under -W error)
    sys.stderr.write(f"MuJoCo warning: {message}\n")


def _route_mujoco_warnings(mujoco) -> None:
    """MuJoCo's warnings (e.g. a diverging simulation) on stderr only: its default handler
    also appends them to ``MUJOCO_LOG.TXT`` in the working folder, a file no command may leave
    behind. Installed once per process, unless another handler is set; divergence itself is
    detected by the callers from the model's state."""
    if mujoco.get_mju_user_warning() is None:
        mujoco.set_mju_user_warning(_mujoco_warning)


def _fmt(values) -> str:
    return " ".join(repr(float(v)) for v in np.atleast_1d(values))


def _arm_rotation(arm: int, theta) -> np.ndarray:
    """World rotation of arm ``arm``'s frame: x along the arm, y = h_i, at drive angle theta."""
    c, s = delta.ARM_DIRECTIONS[arm]
    u, h, ez = np.array([c, s, 0.0]), np.array([-s, c, 0.0]), np.array([0.0, 0.0, 1.0])
    theta = np.asarray(theta, dtype=float)[..., None]
    x = np.cos(theta) * u - np.sin(theta) * ez
    z = np.sin(theta) * u + np.cos(theta) * ez
    return np.stack(np.broadcast_arrays(x, h, z), axis=-1)  # columns x, y, z


def _align_z(direction: np.ndarray) -> np.ndarray:
    """Rotations (..., 3, 3) taking e_z to the unit vectors ``direction`` (..., 3) (Rodrigues)."""
    v = np.stack([-direction[..., 1], direction[..., 0], np.zeros(direction.shape[:-1])], -1)
    c = direction[..., 2]
    k = np.zeros((*direction.shape[:-1], 3, 3))
    k[..., 0, 2], k[..., 1, 2] = v[..., 1], -v[..., 0]
    k[..., 2, 0], k[..., 2, 1] = -v[..., 1], v[..., 0]
    return np.eye(3) + k + (k @ k) / (1.0 + c)[..., None, None]


def _mat2quat(mat: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions (w, x, y, z) of rotation matrices (..., 3, 3)."""
    from scipy.spatial.transform import Rotation

    xyzw = Rotation.from_matrix(mat.reshape(-1, 3, 3)).as_quat()
    return np.concatenate([xyzw[:, 3:], xyzw[:, :3]], axis=1).reshape(*mat.shape[:-2], 4)


def _reference_joints(robot: Robot) -> np.ndarray:
    """The symmetric posture nearest the middle of the drive range that the robot reaches."""
    lim = robot.design.limits
    mid = 0.5 * (lim.theta_min + lim.theta_max)
    candidates = np.linspace(lim.theta_min, lim.theta_max, 201)
    candidates = candidates[np.argsort(np.abs(candidates - mid))]
    rows = np.column_stack([candidates, candidates, candidates, np.zeros((201, 2))])
    ok = robot.joint_reachability(rows).reachable
    if not ok.any():
        raise DesignError(f"design {robot.design.name!r}: no symmetric posture is reachable")
    return rows[int(np.argmax(ok))]


@dataclass(frozen=True)
class MujocoState:
    """MuJoCo state arrays for hybrid5 joint states, (N, nq) / (N, nv) (or 1-D for one row)."""

    qpos: np.ndarray
    qvel: np.ndarray
    qacc: np.ndarray


class MujocoModel:
    r"""MJCF export of a design with the map between hybrid5 and MuJoCo states.

    Parameters
    ----------
    design : Design
    q_ref : (5,) array, optional
        Joints (rad) at which the model is written assembled (MuJoCo's ``qpos0``); default the
        reachable symmetric posture nearest the middle of the drive range, wrist at zero.
    timestep : float
        Integration step (s) of the model's ``<option>``.
    solref, solimp : tuples
        Softness of the loop-closure constraints (MuJoCo's ``solref``, ``solimp``).
    floor : float, optional
        Height (m, world z) of a contact plane, e.g. a table under the tool; default none and
        contacts off.

    Attributes
    ----------
    xml : str
        The MJCF text. :meth:`save` writes it; :attr:`model` compiles it.
    """

    def __init__(self, design: Design, *, q_ref=None, timestep: float = DEFAULT_TIMESTEP,
                 solref=DEFAULT_SOLREF, solimp=DEFAULT_SOLIMP, floor: float | None = None):
        if not isinstance(design, Design):
            raise InvalidInputError(f"design: expected a Design, got {type(design).__name__}")
        if not (np.isfinite(timestep) and timestep > 0):
            raise InvalidInputError(f"timestep = {timestep!r}: must be a finite number > 0 (s)")
        self.design = design
        self.robot = Robot(design)
        if q_ref is None:
            q_ref = _reference_joints(self.robot)
        rows, _ = as_rows(q_ref, 5, "q_ref", JOINT_NAMES)
        self.robot.fk(rows, strict=True)
        self.q_ref = rows[0]
        self.timestep = float(timestep)
        self.solref, self.solimp = tuple(solref), tuple(solimp)
        if floor is not None and not np.isfinite(floor):
            raise InvalidInputError(f"floor = {floor!r}: must be a finite height (m) or None")
        self.floor = None if floor is None else float(floor)
        self.xml = self._build_xml()

    def __repr__(self) -> str:
        return f"MujocoModel(design={self.design.name!r})"

    # --- the MJCF text -----------------------------------------------------------------------------

    def _build_xml(self) -> str:
        d = self.design
        g, b, dr = d.geometry, d.body, d.drives
        q_ref = [float(v) for v in self.q_ref]
        p_ref = self.robot.fk_platform(q_ref[:3])
        armature = [float(v) for v in dr.gear_ratio**2 * dr.rotor_inertia]
        arm_mass = b.arm_mass + b.elbow_mass
        arm_com = (b.arm_mass * b.arm_com + b.elbow_mass * g.L1) / arm_mass
        arm_inertia = (b.arm_inertia_com + b.arm_mass * (b.arm_com - arm_com) ** 2
                       + b.elbow_mass * (g.L1 - arm_com) ** 2)
        rod = b.forearm_mass * g.L2**2 / 12.0
        tool_mass = b.tool_mass + b.payload_mass
        tool_com = (b.tool_mass * b.tool_com + b.payload_mass * g.tool_length) / tool_mass
        tool_transverse = (b.tool_inertia_transverse + b.tool_mass * (b.tool_com - tool_com) ** 2
                           + b.payload_mass * (g.tool_length - tool_com) ** 2)
        if b.tool_inertia_axial > 2.0 * tool_transverse:
            raise DesignError(
                f"design {d.name!r}: [body] tool_inertia_axial = {b.tool_inertia_axial!r} exceeds "
                f"twice the tool's transverse inertia {tool_transverse!r} (kg m^2, payload "
                f"included): no rigid body has it")

        lim = d.limits
        ranges = [(lim.theta_min, lim.theta_max)] * 3 + [(lim.alpha_min, lim.alpha_max), None]
        peak = dr.peak_torque

        def joint_attrs(j):
            limits = "" if ranges[j] is None else f'range="{_fmt(ranges[j])}" '
            return (f'{limits}armature="{armature[j]!r}" '
                    f'damping="{float(dr.viscous_friction[j])!r}" '
                    f'frictionloss="{float(dr.coulomb_friction[j])!r}" '
                    f'actuatorfrcrange="{_fmt([-peak[j], peak[j]])}"')

        lines = [
            f'<mujoco model="hybrid5 {d.name}">',
            '  <compiler angle="radian" inertiafromgeom="false" autolimits="true"/>',
            f'  <option timestep="{self.timestep!r}" gravity="0 0 {-GRAVITY!r}" '
            'integrator="RK4">',
            *([] if self.floor is not None else ['    <flag contact="disable"/>']),
            '  </option>',
            # moving geoms collide with the floor only (contype 2 meets its conaffinity 2)
            '  <default><geom contype="2" conaffinity="0" rgba="0.7 0.7 0.75 1"/></default>',
            # for viewing only: a light sky, a bright headlight, a light from the side
            '  <visual><headlight ambient="0.4 0.4 0.4" diffuse="0.6 0.6 0.6"/></visual>',
            '  <asset><texture type="skybox" builtin="gradient" rgb1="1 1 1" rgb2="0.75 0.8 0.88" '
            'width="64" height="64"/></asset>',
            '  <worldbody>',
            '    <light pos="0 0 1.5" dir="0 0 -1"/>',
            '    <light pos="1.5 -1.5 0" dir="-1 1 -0.5" diffuse="0.4 0.4 0.4"/>',
            f'    <geom name="base" type="cylinder" size="{g.R * 1.2!r} 0.01" pos="0 0 0.01" '
            'contype="0"/>',
            *([] if self.floor is None else [
                f'    <geom name="floor" type="plane" size="1 1 0.01" pos="0 0 {self.floor!r}" '
                'contype="1" conaffinity="2" rgba="0.85 0.85 0.8 1"/>']),
        ]
        motor_range = [(-t, t) for t in dr.motor_peak_torque]
        # qpos at the reference posture, in MuJoCo's tree order: per arm its hinge and ball
        # (identity: the forearm is written along its reference direction), then the platform
        # slides and the wrist hinges
        home = [v for i in range(3) for v in (q_ref[i], 1.0, 0.0, 0.0, 0.0)]
        home += [*p_ref, q_ref[3], q_ref[4]]
        platform_c = []
        for i in range(3):
            c, s = delta.ARM_DIRECTIONS[i]
            theta = q_ref[i]
            rot = _arm_rotation(i, theta)
            elbow = np.array([g.R * c, g.R * s, 0.0]) + g.L1 * rot[:, 0]
            platform_c.append(p_ref + g.r * np.array([c, s, 0.0]))
            w = (platform_c[-1] - elbow) / g.L2
            fore_rel = rot.T @ _align_z(w)  # forearm frame in the arm frame
            lines += [
                f'    <body name="arm{i + 1}" pos="{_fmt([g.R * c, g.R * s, 0.0])}" '
                f'quat="{_fmt(_mat2quat(rot))}">',
                f'      <joint name="theta{i + 1}" type="hinge" axis="0 1 0" ref="{theta!r}" '
                f'{joint_attrs(i)}/>',
                f'      <inertial pos="{arm_com!r} 0 0" mass="{arm_mass!r}" '
                f'diaginertia="{_fmt([arm_inertia] * 3)}"/>',
                f'      <geom type="capsule" fromto="0 0 0 {g.L1!r} 0 0" size="0.012"/>',
                f'      <body name="forearm{i + 1}" pos="{g.L1!r} 0 0" '
                f'quat="{_fmt(_mat2quat(fore_rel))}">',
                f'        <joint name="ball{i + 1}" type="ball"/>',
                f'        <inertial pos="0 0 {g.L2 / 2!r}" mass="{b.forearm_mass!r}" '
                f'diaginertia="{_fmt([rod, rod, AXIAL_INERTIA_RATIO * rod])}"/>',
                f'        <geom type="capsule" fromto="0 0 0 0 0 {g.L2!r}" size="0.006" '
                'rgba="0.3 0.5 0.8 1"/>',
                f'        <site name="forearm{i + 1}_end" pos="0 0 {g.L2!r}"/>',
                '      </body>',
                '    </body>',
            ]
        lines += [
            f'    <body name="platform" pos="{_fmt(p_ref)}">',
            *(f'      <joint name="{n}0" type="slide" axis="{ax}" ref="{float(p_ref[k])!r}"/>'
              for k, (n, ax) in enumerate((("x", "1 0 0"), ("y", "0 1 0"), ("z", "0 0 1")))),
            f'      <inertial pos="0 0 0" mass="{b.platform_mass!r}" '
            f'diaginertia="{_fmt([b.platform_mass * g.r**2 / 4] * 3)}"/>',
            f'      <geom type="cylinder" size="{g.r * 1.2!r} 0.01" rgba="0.8 0.5 0.3 1"/>',
            f'      <geom type="capsule" fromto="0 0 0 0 0 {-g.L3!r}" size="0.01"/>',
            *(f'      <site name="platform_c{i + 1}" pos="{_fmt(platform_c[i] - p_ref)}"/>'
              for i in range(3)),
            f'      <body name="swing" pos="0 0 {-g.L3!r}">',
            f'        <joint name="alpha" type="hinge" axis="0 1 0" ref="0" {joint_attrs(3)}/>',
            f'        <inertial pos="0 0 {-b.swing_com!r}" mass="{b.swing_mass!r}" '
            f'diaginertia="{_fmt([b.swing_inertia_com] * 3)}"/>',
            '        <geom type="sphere" size="0.018" rgba="0.8 0.5 0.3 1"/>',
            '        <body name="tool" quat="0 1 0 0">',
            f'          <joint name="beta" type="hinge" axis="0 0 1" ref="0" {joint_attrs(4)}/>',
            f'          <inertial pos="0 0 {tool_com!r}" mass="{tool_mass!r}" diaginertia='
            f'"{_fmt([tool_transverse, tool_transverse, b.tool_inertia_axial])}"/>',
            f'          <geom type="cylinder" fromto="0 0 0 0 0 {g.tool_length!r}" size="0.008" '
            'rgba="0.2 0.7 0.3 1"/>',
            f'          <site name="tip" pos="0 0 {g.tool_length!r}"/>',
            '        </body>',
            '      </body>',
            '    </body>',
            '  </worldbody>',
            '  <equality>',
            *(f'    <connect name="loop{i + 1}" site1="forearm{i + 1}_end" '
              f'site2="platform_c{i + 1}" solref="{_fmt(self.solref)}" '
              f'solimp="{_fmt(self.solimp)}"/>' for i in range(3)),
            '  </equality>',
            '  <actuator>',
            *(f'    <motor name="{n}" joint="{n}" gear="{float(dr.gear_ratio[j])!r}" '
              f'ctrlrange="{_fmt(motor_range[j])}" forcerange="{_fmt(motor_range[j])}"/>'
              for j, n in enumerate(JOINT_NAMES)),
            '  </actuator>',
            '  <keyframe>',
            f'    <key name="home" qpos="{_fmt(home)}"/>',
            '  </keyframe>',
            '</mujoco>',
        ]
        return "\n".join(lines) + "\n"

    def save(self, path):
        """Write the MJCF text to ``path`` atomically (:func:`.files.write_text`); return the path."""
        return write_text(path, self.xml)

    @cached_property
    def model(self):
        """The compiled ``mujoco.MjModel`` (MuJoCo's warnings routed to Python's,
        :func:`_route_mujoco_warnings`)."""
        import mujoco

        _route_mujoco_warnings(mujoco)
        return mujoco.MjModel.from_xml_string(self.xml)

    @cached_property
    def addresses(self) -> dict[str, tuple[int, int]]:
        """``{joint name: (qpos address, dof address)}`` for every joint of the model."""
        m = self.model
        return {m.joint(j).name: (int(m.jnt_qposadr[j]), int(m.jnt_dofadr[j]))
                for j in range(m.njnt)}

    def ctrl(self, tau) -> np.ndarray:
        r"""MuJoCo ``ctrl`` (motor torques, N·m) of joint-side torques ``tau`` (N·m), (5,) or
        (N, 5): :math:`\tau_j / N_j`, since each actuator's ``gear`` is the gear ratio."""
        return np.asarray(tau, dtype=float) / self.design.drives.gear_ratio

    @property
    def actuated_dofs(self) -> np.ndarray:
        """Dof indices of ``theta1, theta2, theta3, alpha, beta`` (in that order), (5,)."""
        return np.array([self.addresses[n][1] for n in JOINT_NAMES])

    # --- states --------------------------------------------------------------------------------------

    @cached_property
    def _kinematics(self) -> ca.Function:
        """``(q, qd, qdd) -> (p, pd, pdd, w, wd, wdd)``: platform and forearm directions."""
        g = self.design.geometry
        q, qd, qdd = (ca.SX.sym(n, 5) for n in ("q", "qd", "qdd"))
        thetas = (q[0], q[1], q[2])
        p, _ = delta.platform_fk(*thetas, g.delta_offset, g.L1, g.L2)
        w = ca.vertcat(*(ca.vertcat(*wi) for wi in delta.forearm_vectors(p, thetas, g.delta_offset,
                                                                           g.L1))) / g.L2
        out = []
        for x in (ca.vertcat(*p), w):
            out += [x, *chain_derivatives(x, q, qd, qdd)]
        return ca.Function("mujoco_kinematics", [q, qd, qdd], out)

    def state(self, q, qd, qdd=None) -> MujocoState:
        r"""MuJoCo ``qpos, qvel, qacc`` of hybrid5 joint states.

        The platform slides take :math:`O_3` and its derivatives; each forearm's ball joint the
        rotation that turns its rod onto :math:`\hat w_i = (C_i - B_i)/L_2` with no spin about
        it: world angular velocity :math:`\omega = \hat w\times\dot{\hat w}` and acceleration
        :math:`\dot\omega = \hat w\times\ddot{\hat w}`. MuJoCo's ball velocity is the angular
        velocity relative to the arm in the forearm's frame,
        :math:`R_f^T(\omega - \dot\theta_i h_i)`, and its acceleration the derivative of those
        components, :math:`R_f^T(\dot\omega - \ddot\theta_i h_i + \omega\times\dot\theta_i h_i)`.

        Parameters
        ----------
        q, qd : (5,) or (N, 5) arrays
            Joints (rad) and rates (rad/s), reachable (checked).
        qdd : (5,) or (N, 5) array, optional
            Accelerations (rad/s²); zero if omitted.
        """
        rows, single = as_rows(q, 5, "joints", JOINT_NAMES)
        self.robot.fk(rows, strict=True)
        n = rows.shape[0]
        rates, _ = as_rows(qd, 5, "qd", JOINT_NAMES)
        accs = np.zeros_like(rows) if qdd is None else as_rows(qdd, 5, "qdd", JOINT_NAMES)[0]
        if rates.shape[0] != n or accs.shape[0] != n:
            raise InvalidInputError(f"qd, qdd: expected {n} row(s) like the joints")
        p, pd, pdd, w, wd, wdd = (np.asarray(o).T for o in self._kinematics.call(
            [ca.DM(rows.T), ca.DM(rates.T), ca.DM(accs.T)]))
        m = self.model
        qpos, qvel, qacc = np.zeros((n, m.nq)), np.zeros((n, m.nv)), np.zeros((n, m.nv))
        for k, name in enumerate(("x0", "y0", "z0")):
            a, v = self.addresses[name]
            qpos[:, a], qvel[:, v], qacc[:, v] = p[:, k], pd[:, k], pdd[:, k]
        for j, name in enumerate(JOINT_NAMES):
            a, v = self.addresses[name]
            qpos[:, a], qvel[:, v], qacc[:, v] = rows[:, j], rates[:, j], accs[:, j]
        for i in range(3):
            c, s = delta.ARM_DIRECTIONS[i]
            h = np.array([-s, c, 0.0])
            wi, wdi, wddi = (x[:, 3 * i:3 * i + 3] for x in (w, wd, wdd))
            arm = _arm_rotation(i, rows[:, i])
            fore = _align_z(wi)
            omega, omega_dot = np.cross(wi, wdi), np.cross(wi, wddi)
            arm_rate = rates[:, i, None] * h
            rel = np.einsum("nji,nj->ni", fore, omega - arm_rate)
            rel_dot = np.einsum("nji,nj->ni", fore, omega_dot - accs[:, i, None] * h
                                + np.cross(omega, arm_rate))
            body0 = _arm_rotation(i, self.q_ref[i]).T @ _align_z(self._reference_direction(i))
            ball = np.einsum("ji,njk->nik", body0, np.einsum("nji,njk->nik", arm, fore))
            a, v = self.addresses[f"ball{i + 1}"]
            qpos[:, a:a + 4] = _mat2quat(ball)
            qvel[:, v:v + 3], qacc[:, v:v + 3] = rel, rel_dot
        out = MujocoState(qpos, qvel, qacc)
        return MujocoState(qpos[0], qvel[0], qacc[0]) if single else out

    def _reference_direction(self, arm: int) -> np.ndarray:
        """Unit forearm direction of arm ``arm`` at ``q_ref``."""
        g = self.design.geometry
        p = self.robot.fk_platform(self.q_ref[:3])
        s_i = np.array(delta.virtual_elbow(self.q_ref[arm], arm, g.delta_offset, g.L1))
        return (p - s_i) / g.L2

    def joints(self, qpos, qvel) -> tuple[np.ndarray, np.ndarray]:
        """hybrid5 joints and rates ``(q, qd)``, each (5,), from MuJoCo ``qpos, qvel``."""
        idx = [self.addresses[n] for n in JOINT_NAMES]
        return (np.array([qpos[a] for a, _ in idx]), np.array([qvel[v] for _, v in idx]))


@dataclass(frozen=True)
class FeedforwardRun:
    r"""A MuJoCo simulation driven by planned torques alone, beside the plan.

    Attributes
    ----------
    t : (n,) array
        Times (s) at the end of each MuJoCo step.
    q, qd : (n, 5) arrays
        Simulated joints (rad) and rates (rad/s).
    q_plan : (n, 5) array
        The plan's joints at the same times.
    joint_error : (n,) array
        :math:`\max_j |q_j - q_{plan,j}|` (rad).
    tool_error : (n,) array
        Distance between the simulated and planned tool tips (m).
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    q_plan: np.ndarray
    joint_error: np.ndarray
    tool_error: np.ndarray


def simulate_feedforward(model: MujocoModel, plan, duration: float, dynamics) -> FeedforwardRun:
    r"""Run a planned motion in MuJoCo with its own inverse-dynamics torques and no feedback.

    MuJoCo starts in the plan's state at :math:`t = 0`; each step of length ``dt`` holds the
    torque :math:`\tau(t_k + dt/2)` of the plan at the middle of the step (second-order accurate
    with the model's RK4 integrator). Any drift is the disagreement between the two models (ours
    and MuJoCo's, including its soft loop constraints) accumulated over the move.

    Parameters
    ----------
    model : MujocoModel
    plan : callable
        ``plan(t) -> (q, qd, qdd)`` for times ``t`` (n,), each (n, 5) (e.g. a ``ToppResult``).
    duration : float
        Length of the run (s).
    dynamics : Dynamics
        Gives the torques, ``dynamics.inverse_dynamics(q, qd, qdd)``.

    Returns
    -------
    FeedforwardRun
    """
    import mujoco

    if not (np.isfinite(duration) and duration > 0):
        raise InvalidInputError(f"duration = {duration!r} s: must be finite and > 0")
    m = model.model
    data = mujoco.MjData(m)
    dt = m.opt.timestep
    steps = max(1, round(duration / dt))
    ctrl = model.ctrl(dynamics.inverse_dynamics(*plan((np.arange(steps) + 0.5) * dt)))
    q0, qd0, _ = plan(np.zeros(1))
    start = model.state(q0[0], qd0[0])
    data.qpos[:], data.qvel[:] = start.qpos, start.qvel
    q, qd = np.empty((steps, 5)), np.empty((steps, 5))
    for k in range(steps):  # MuJoCo integrates step by step: this loop is the simulation itself
        data.ctrl[:] = ctrl[k]
        mujoco.mj_step(m, data)
        q[k], qd[k] = model.joints(data.qpos, data.qvel)
    t = (np.arange(steps) + 1) * dt
    q_plan = plan(t)[0]
    robot = model.robot
    tool = np.linalg.norm(robot.fk(q)[:, :3] - robot.fk(q_plan)[:, :3], axis=1)
    return FeedforwardRun(t, q, qd, q_plan, np.abs(q - q_plan).max(axis=1), tool)


def free_camera(model: MujocoModel, tip, *, azimuth: float = 135.0, elevation: float = -10.0,
                distance: float | None = None):
    """A ``mujoco.MjvCamera`` looking at the middle between the base and the tool tip ``tip``
    (3,) (m) from ``azimuth`` and ``elevation`` (deg), at ``distance`` (m; default enough to
    show the base and the tool)."""
    import mujoco

    g = model.design.geometry
    tip = np.asarray(tip, dtype=float)
    camera = mujoco.MjvCamera()
    camera.lookat[:] = 0.5 * tip
    span = max(float(np.linalg.norm(tip)), g.L1 + g.R)
    camera.azimuth, camera.elevation = azimuth, elevation
    camera.distance = 2.1 * span if distance is None else distance
    return camera


def render(model: MujocoModel, q, *, width: int = 640, height: int = 480, azimuth: float = 135.0,
           elevation: float = -10.0, distance: float | None = None) -> np.ndarray:
    """An RGB picture (height, width, 3) uint8 of the robot at joints ``q``, rendered by MuJoCo.

    Off screen through EGL when there is no display (``MUJOCO_GL=egl``, set when this module is
    imported unless MuJoCo was imported before or the user chose a backend); the camera is
    :func:`free_camera` at the tool tip of ``q``.
    """
    import mujoco

    state = model.state(q, np.zeros(5))
    m = model.model
    data = mujoco.MjData(m)
    data.qpos[:] = state.qpos
    mujoco.mj_forward(m, data)
    camera = free_camera(model, model.robot.fk(q, strict=True)[:3], azimuth=azimuth,
                         elevation=elevation, distance=distance)
    with mujoco.Renderer(m, height, width) as renderer:
        renderer.update_scene(data, camera)
        return renderer.render().copy()
