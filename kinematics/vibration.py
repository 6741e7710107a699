r"""Free vibration of the compliant robot in MuJoCo: the cross-check of the first frequency.

The MJCF model of :mod:`.mjcf` (rigid bodies, loops closed by ``connect`` constraints) gets the
elastic elements of :mod:`.stiffness` as MuJoCo springs, after compiling (the model file is not
changed):

* each drive hinge a joint spring (``jnt_stiffness``) of the drive in series with the arm's
  in-plane bending, :math:`1/k = 1/k_d + L_1/(3EI)` (the bending moves the elbow along its
  path as a drive rotation :math:`b_i/L_1` does; the wrist hinges their drives' stiffness),
  with its rest position (``qpos_spring``) at the posture;
* no rotor inertia (``dof_armature = 0``), friction, damping or gravity, as in the frequency
  model; stiffer loop constraints (time constant 0.2 ms at a 20 µs step) so that their softness
  does not lower the frequency.

Started at the posture with the rate of the first mode shape :math:`v_1`
(:meth:`.Stiffness.modes`), the robot swings freely; the modal coordinate
:math:`\eta(t) = v_1^T M (q(t) - q_0)` is sampled each step and its frequency taken from the mean
spacing of its zero crossings (linearly interpolated). The forearms, ball joints and the arms'
out-of-plane bending stay rigid in MuJoCo, so compare with the model of the same parameters
(:func:`rigid_links`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .design import JOINT_NAMES, Design
from .mjcf import MujocoModel
from .robot import Robot
from .stiffness import Stiffness
from .stiffness_params import StiffnessParameters

__all__ = ["FreeVibration", "free_vibration", "hinge_stiffness", "rigid_links"]

TIMESTEP = 2e-5
SOLREF = (2e-4, 1.0)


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


def free_vibration(design: Design, q, params: StiffnessParameters | None = None, *,
                   periods: float = 6.0, amplitude: float = 1e-4) -> FreeVibration:
    """Simulate the free vibration in MuJoCo at joints ``q`` (5,) and measure its frequency.

    Parameters
    ----------
    design : Design
    q : (5,) array
        Posture (rad), reachable.
    params : StiffnessParameters, optional
        Default the design's; forearms, ball joints and lateral bending are made rigid.
    periods : float
        Length of the run in predicted periods.
    amplitude : float
        Initial joint-rate amplitude (rad/s, largest component of the mode shape's rate).
    """
    import mujoco

    params = rigid_links(params or design.stiffness or StiffnessParameters.default())
    stiffness = Stiffness(Robot(design), params)
    q = np.asarray(q, dtype=float).reshape(5)
    freqs, shapes = stiffness.modes(q)
    mode = shapes[:, 0]
    _, _, mass = stiffness.matrices(q)
    mj = MujocoModel(design, q_ref=q, timestep=TIMESTEP, solref=SOLREF)
    model = mj.model
    model.opt.gravity[:] = 0.0
    model.dof_armature[:] = 0.0
    model.dof_damping[:] = 0.0
    model.dof_frictionloss[:] = 0.0
    k = hinge_stiffness(params, design.geometry.L1)
    for j, name in enumerate(JOINT_NAMES):
        joint = model.joint(name).id
        model.jnt_stiffness[joint] = k[j]
        model.qpos_spring[model.jnt_qposadr[joint]] = q[j]
    data = mujoco.MjData(model)
    start = mj.state(q, amplitude * mode / np.abs(mode).max())
    data.qpos[:], data.qvel[:] = start.qpos, start.qvel
    weights = mass @ mode
    steps = math.ceil(periods / freqs[0] / TIMESTEP)
    t, eta = np.empty(steps), np.empty(steps)
    for n in range(steps):
        mujoco.mj_step(model, data)
        joints, _ = mj.joints(data.qpos, data.qvel)
        t[n], eta[n] = data.time, weights @ (joints - q)
    sign = np.signbit(eta)
    idx = np.flatnonzero(sign[1:] != sign[:-1])
    zeros = t[idx] - eta[idx] * (t[idx + 1] - t[idx]) / (eta[idx + 1] - eta[idx])
    frequency = 0.5 * (len(zeros) - 1) / (zeros[-1] - zeros[0])
    return FreeVibration(float(frequency), float(freqs[0]), t, eta, len(zeros))
