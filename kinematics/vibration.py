r"""Free vibration of the compliant robot in MuJoCo: the cross-check of the first frequency.

The MJCF model of :mod:`.mjcf` (rigid bodies, loops closed by ``connect`` constraints) gets the
elastic elements of :mod:`.stiffness` as MuJoCo springs; the model file of :mod:`.mjcf` is not
changed, only this check's copy of its text and the compiled model's fields:

``links="rigid"`` (the default)
    Each drive hinge gets a joint spring (``jnt_stiffness``) of the drive in series with the
    arm's in-plane bending, :math:`1/k = 1/k_d + L_1/(3EI)` (the bending moves the elbow along
    its path as a drive rotation :math:`b_i/L_1` does; the wrist hinges their drives'
    stiffness), resting (``qpos_spring``) at the posture; forearms, ball joints and the arms'
    out-of-plane bending stay rigid (:func:`rigid_links` for the model's parameters). Started
    at the posture with the rate of the first mode shape :math:`v_1` (:meth:`.Stiffness.modes`).
``links="compliant"``
    Every element of the model is a MuJoCo spring (:func:`compliant_links_xml`): the drive
    hinges the drives alone, a body at each elbow with two slide joints (in-plane bending along
    the elbow's path, out-of-plane along the hinge axis), a body at each forearm's end with a
    slide joint along the rod (the forearm with its ball joints); these bodies weigh 10 g. The
    robot is first held deflected by the static load :math:`W = K_X J v_1` (which deflects it
    along the first mode alone), damped to rest, then released.

Both without rotor inertia (``dof_armature = 0``), friction, damping or gravity, as in the
frequency model, and with stiffer loop constraints (time constant 0.2 ms at a 20 µs step). The
modal coordinate :math:`\eta(t)` (:math:`v_1^T M (q - q_0)`, or :math:`W^T \Delta X` for a
release) is sampled each step and its frequency taken from the mean spacing of its zero
crossings (linearly interpolated).
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

import numpy as np

from .design import JOINT_NAMES, Design
from .errors import InvalidInputError
from .mjcf import MujocoModel
from .robot import Robot
from .stiffness import EquilibriumError, Stiffness, spring_compliances
from .stiffness_params import StiffnessParameters

__all__ = ["FreeVibration", "compliant_links_xml", "free_vibration", "hinge_stiffness",
           "rigid_links"]

TIMESTEP = 2e-5
SOLREF = (2e-4, 1.0)
#: Time (s) the loaded compliant model is given to come to rest before its release.
SETTLE = 0.15
_LIGHT_BODY = '<inertial pos="0 0 0" mass="0.01" diaginertia="1e-9 1e-9 1e-9"/>'


def rigid_links(params: StiffnessParameters) -> StiffnessParameters:
    """``params`` with rigid forearms, ball joints and out-of-plane arm bending (MuJoCo's model)."""
    return params.replace(arm_lateral_bending=math.inf, forearm_axial=math.inf,
                          ball_joint=math.inf)


def hinge_stiffness(params: StiffnessParameters, L1: float) -> np.ndarray:
    """Joint spring stiffness (N·m/rad) per joint: drive in series with in-plane arm bending."""
    k = np.array(params.drive, dtype=float)
    k[:3] = 1.0 / (1.0 / k[:3] + L1 / (3.0 * params.arm_bending))
    return k


@dataclass(frozen=True)
class FreeVibration:
    """A free-vibration run (:func:`free_vibration`).

    Attributes
    ----------
    frequency : float
        Measured frequency of the modal coordinate (Hz).
    predicted : float
        First natural frequency of :class:`.Stiffness` with the same parameters (Hz).
    t, eta : (n,) arrays
        Time (s) and modal coordinate :math:`\\eta` (kg·m²·rad).
    crossings : int
        Zero crossings counted.
    """

    frequency: float
    predicted: float
    t: np.ndarray
    eta: np.ndarray
    crossings: int

    @property
    def relative_error(self) -> float:
        """``frequency / predicted - 1``."""
        return self.frequency / self.predicted - 1.0


def compliant_links_xml(xml: str, params: StiffnessParameters, L1: float, L2: float) -> str:
    """The MJCF text ``xml`` of :class:`.mjcf.MujocoModel` with the arms' bending and the
    forearms' extension as slide joints with springs (see the module notes)."""
    comp = spring_compliances(params, L1, L2)
    out, open_elbow = [], False
    for line in xml.splitlines():
        fore = re.match(r'(\s*)<body name="forearm(\d)" pos="[^"]*" (quat="[^"]*")>', line)
        end = re.match(r'(\s*)<site name="forearm(\d)_end" pos="0 0 ([^"]*)"/>', line)
        if fore:
            ind, arm, quat = fore.group(1), int(fore.group(2)) - 1, fore.group(3)
            out += [f'{ind}<body name="elbow{arm + 1}" pos="{L1!r} 0 0">',
                    _slide(ind, f"bend{arm + 1}", "0 0 -1", comp[4 * arm + 1]),
                    _slide(ind, f"lateral{arm + 1}", "0 1 0", comp[4 * arm + 2]),
                    f'{ind}  {_LIGHT_BODY}',
                    f'{ind}<body name="forearm{arm + 1}" pos="0 0 0" {quat}>']
            open_elbow = True
        elif end:
            ind, arm = end.group(1), int(end.group(2)) - 1
            out += [f'{ind}<body name="tip{arm + 1}" pos="0 0 {end.group(3)}">',
                    _slide(ind, f"strut{arm + 1}", "0 0 1", comp[4 * arm + 3]),
                    f'{ind}  {_LIGHT_BODY}',
                    f'{ind}  <site name="forearm{arm + 1}_end" pos="0 0 0"/>',
                    f'{ind}</body>']
        else:
            out.append(line)
            if open_elbow and line.strip() == "</body>":  # the forearm's end closes the elbow too
                out.append(line)
                open_elbow = False
    return "\n".join(out) + "\n"


def _slide(indent: str, name: str, axis: str, compliance: float) -> str:
    return (f'{indent}  <joint name="{name}" type="slide" axis="{axis}" '
            f'stiffness="{1.0 / compliance!r}"/>')


def _zero_crossing_frequency(t: np.ndarray, eta: np.ndarray) -> tuple[float, int]:
    sign = np.signbit(eta)
    idx = np.flatnonzero(sign[1:] != sign[:-1])
    zeros = t[idx] - eta[idx] * (t[idx + 1] - t[idx]) / (eta[idx + 1] - eta[idx])
    return float(0.5 * (len(zeros) - 1) / (zeros[-1] - zeros[0])), len(zeros)


def free_vibration(design: Design, q, params: StiffnessParameters | None = None, *,
                   links: str = "rigid", periods: float = 6.0,
                   amplitude: float | None = None) -> FreeVibration:
    """Simulate the free vibration in MuJoCo at joints ``q`` (5,) and measure its frequency.

    Parameters
    ----------
    design : Design
    q : (5,) array
        Posture (rad), reachable.
    params : StiffnessParameters, optional
        Default the design's table or the defaults; with ``links="rigid"`` the forearms, ball
        joints and lateral bending are made rigid.
    links : {"rigid", "compliant"}
        See the module notes.
    periods : float
        Length of the free run in predicted periods.
    amplitude : float, optional
        Largest initial joint rate (rad/s, rigid links; default 1e-4) or tool-tip deflection
        (m, compliant; default 1e-5).

    Raises
    ------
    EquilibriumError
        The loaded compliant model did not come to rest before its release.
    """
    import mujoco

    if links not in ("rigid", "compliant"):
        raise InvalidInputError(f"links = {links!r}: expected 'rigid' or 'compliant'")
    params = params or design.stiffness or StiffnessParameters.default()
    if links == "rigid":
        params = rigid_links(params)
    amplitude = (1e-4 if links == "rigid" else 1e-5) if amplitude is None else amplitude
    robot = Robot(design)
    stiffness = Stiffness(robot, params)
    q = np.asarray(q, dtype=float).reshape(5)
    freqs, shapes = stiffness.modes(q)
    mode = shapes[:, 0]
    k_x, _, mass = stiffness.matrices(q)
    geo = design.geometry
    mj = MujocoModel(design, q_ref=q, timestep=TIMESTEP, solref=SOLREF)
    if links == "compliant":
        mj.xml = compliant_links_xml(mj.xml, params, geo.L1, geo.L2)
    model = mj.model
    model.opt.gravity[:] = 0.0
    model.dof_armature[:] = 0.0
    model.dof_damping[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    k = hinge_stiffness(params, geo.L1) if links == "rigid" else np.array(params.drive)
    for j, name in enumerate(JOINT_NAMES):
        joint = model.joint(name).id
        model.jnt_stiffness[joint] = k[j]
        model.qpos_spring[model.jnt_qposadr[joint]] = q[j]
    data = mujoco.MjData(model)
    steps = math.ceil(periods / freqs[0] / TIMESTEP)
    t, eta = np.empty(steps), np.empty(steps)
    if links == "rigid":
        start = mj.state(q, amplitude * mode / np.abs(mode).max())
        data.qpos[:], data.qvel[:] = start.qpos, start.qvel
        weights = mass @ mode

        def measure():
            return weights @ (mj.joints(data.qpos, data.qvel)[0] - q)
    else:
        measure = _release(mujoco, mj, data, q, k_x, robot.tool_jacobian(q) @ mode, amplitude,
                           2.0 * math.pi * freqs[0])
    for n in range(steps):
        mujoco.mj_step(model, data)
        t[n], eta[n] = data.time, measure()
    frequency, crossings = _zero_crossing_frequency(t, eta)
    return FreeVibration(frequency, float(freqs[0]), t, eta, crossings)


def _release(mujoco, mj: MujocoModel, data, q, k_x, shape, amplitude, omega):
    """Hold the compliant model under the load ``W = K_X shape`` (scaled to ``amplitude`` m at
    the tip), damped (each spring near critically, within the step's stability) until every
    rate is below 5 % of the mode's velocity scale ``amplitude omega``, then take the load and
    the damping off; return the measurement ``W^T (X - X_0)``."""
    model = mj.model
    load = k_x @ shape * (amplitude / np.abs(shape[:3]).max())
    start = mj.state(q, np.zeros(5))
    data.qpos[:], data.qvel[:] = start.qpos, 0.0
    mujoco.mj_forward(model, data)
    site = model.site("tip").id
    tip0 = data.site_xpos[site].copy()
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jacSite(model, data, jacp, None, site)
    wrist = [mj.addresses[n][1] for n in ("alpha", "beta")]
    data.qfrc_applied[:] = jacp.T @ load[:3]
    data.qfrc_applied[wrist] += load[3:]
    full = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, full)
    for joint in range(model.njnt):
        dof, k = model.jnt_dofadr[joint], model.jnt_stiffness[joint]
        if k > 0:
            model.dof_damping[dof] = min(2.0 * math.sqrt(k * full[dof, dof]), full[dof, dof] / TIMESTEP)
    for _ in range(math.ceil(SETTLE / TIMESTEP)):
        mujoco.mj_step(model, data)
    if np.abs(data.qvel).max() > 0.05 * amplitude * omega:
        raise EquilibriumError(f"the loaded compliant model did not come to rest in {SETTLE} s")
    data.qfrc_applied[:] = 0.0
    model.dof_damping[:] = 0.0
    data.qvel[:] = 0.0
    data.time = 0.0

    def measure():
        joints = mj.joints(data.qpos, data.qvel)[0]
        return load @ np.concatenate([data.site_xpos[site] - tip0, joints[3:] - q[3:]])
    return measure
