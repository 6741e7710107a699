r"""Identification study: MuJoCo-simulated torque logs of a robot that differs from the prior, the
identified model, and its prediction of a motion it has not seen.

The "real" robot is the prior design (``wu2017``) with its masses scaled
(:data:`TRUE_SCALES`: each body's inertias scale with its mass) and with friction. Its log is
computed by MuJoCo from the MJCF export (:mod:`hybrid5.kinematics.mjcf`), a formulation
independent of ours: ``mj_inverse`` on the open tree gives the generalised forces
:math:`Q = M\ddot x + b - Q_{passive}` (viscous friction is the joints' ``damping``), and
:math:`Q = S^T\tau + J_c^T\lambda` with the loop-closure Jacobian is solved for the drive
torques; Coulomb friction :math:`f_c\,\mathrm{sign}(\dot q)` is added (MuJoCo's
``frictionloss`` is a constraint, off in the inverse). Gaussian noise of a fraction of each
drive's torque limit is added to the logged torques.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from hybrid5.kinematics import Design, Robot
from hybrid5.kinematics.dynamics import Dynamics
from hybrid5.kinematics.errors import InvalidInputError
from hybrid5.kinematics.mjcf import MujocoModel
from hybrid5.kinematics.regressor import Regressor, with_body, with_drives
from hybrid5.optim.identification import (
    BaseParameters,
    ExcitationResult,
    FourierTrajectory,
    Identification,
    base_parameters,
    excite,
    identify,
    random_fourier,
)
from hybrid5.optim.identification.excitation import NLP_SAMPLES
from hybrid5.optim.limits import MotionLimits, MotionState
from hybrid5.optim.verify import Verification, check_motion

__all__ = ["SCALE_RANGE", "TRUE_COULOMB", "TRUE_SCALES", "TRUE_VISCOUS", "IdentificationConfig",
           "IdentificationStudy", "held_out_motion", "mujoco_torques", "plan_excitation",
           "random_scales", "run_identification", "simulated_log", "true_design"]

#: Mass factors of the default simulated robot against the prior (25-200 % different), per body.
TRUE_SCALES = {"payload": 3.0, "platform": 1.25, "arm": 1.3, "forearm": 1.5, "tool": 1.5}
#: Range of the mass factors of :func:`random_scales` (15-500 % different).
SCALE_RANGE = (1.15, 6.0)
#: Friction of the simulated robot, joint side: Coulomb (N·m) and viscous (N·m·s/rad).
TRUE_COULOMB = (0.3, 0.3, 0.3, 0.01, 0.01)
TRUE_VISCOUS = (0.05, 0.05, 0.05, 0.002, 0.002)
#: The masses (and the inertias that scale with them) of each scaled body.
_BODY_KEYS = {"payload": ("payload_mass",), "platform": ("platform_mass",),
              "arm": ("arm_mass", "arm_inertia_com"), "forearm": ("forearm_mass",),
              "tool": ("tool_mass", "tool_inertia_axial", "tool_inertia_transverse")}


def random_scales(seed: int, low: float = SCALE_RANGE[0], high: float = SCALE_RANGE[1]) -> dict:
    """Mass factors of a random robot: each body's factor log-uniform in [``low``, ``high``]."""
    if not 0 < low <= high:
        raise InvalidInputError(f"scale range ({low!r}, {high!r}): expected 0 < low <= high")
    f = np.exp(np.random.default_rng(seed).uniform(np.log(low), np.log(high), len(_BODY_KEYS)))
    return dict(zip(_BODY_KEYS, f.tolist(), strict=True))


def true_design(prior: Design, scales=None, *, coulomb=TRUE_COULOMB, viscous=TRUE_VISCOUS) -> Design:
    """The simulated robot: ``prior`` with the masses of ``scales`` scaled and friction set.

    ``coulomb`` (N·m) and ``viscous`` (N·m·s/rad) are per joint, joint side.
    """
    scales = TRUE_SCALES if scales is None else scales
    unknown = sorted(set(scales) - set(_BODY_KEYS))
    if unknown:
        raise InvalidInputError(f"scales: unknown bodies {unknown}; known are {sorted(_BODY_KEYS)}")
    body = prior.body
    values = {k: getattr(body, k) * float(f) for name, f in scales.items() for k in _BODY_KEYS[name]}
    return with_drives(with_body(prior, **values), coulomb_friction=coulomb,
                       viscous_friction=viscous)


def mujoco_torques(model: MujocoModel, q, qd, qdd) -> np.ndarray:
    r"""Drive torques (N, 5) of joint states (N, 5) by MuJoCo's inverse dynamics (module notes)."""
    st = model.state(q, qd, qdd)
    m, data = model.model, mujoco.MjData(model.model)
    select = np.zeros((m.nv, 5))
    select[model.actuated_dofs, np.arange(5)] = 1.0
    flags = m.opt.disableflags
    out = np.empty((st.qpos.shape[0], 5))
    try:
        for k in range(st.qpos.shape[0]):
            data.qpos[:], data.qvel[:] = st.qpos[k], st.qvel[k]
            m.opt.disableflags = flags
            mujoco.mj_forward(m, data)
            jac = data.efc_J.reshape(data.nefc, m.nv)
            loops = jac[data.efc_type == mujoco.mjtConstraint.mjCNSTR_EQUALITY]
            data.qacc[:] = st.qacc[k]
            m.opt.disableflags = flags | mujoco.mjtDisableBit.mjDSBL_CONSTRAINT
            mujoco.mj_inverse(m, data)
            sol = np.linalg.lstsq(np.hstack([select, loops.T]), data.qfrc_inverse, rcond=None)[0]
            out[k] = sol[:5]
    finally:
        m.opt.disableflags = flags
    coulomb = np.asarray(model.design.drives.coulomb_friction)
    return out + coulomb * np.sign(np.asarray(qd, dtype=float))


@dataclass(frozen=True)
class IdentificationConfig:
    """The validation study: prior, simulated robot, log and held-out motion.

    Attributes
    ----------
    design : str
        Prior design (name or path).
    scales : dict
        Mass factors of the simulated robot (:data:`TRUE_SCALES`).
    noise : float
        Torque noise, standard deviation as a fraction of each torque limit.
    rate, period : float
        Log rate (Hz) and length (s, one period of the excitation).
    harmonics : int
    max_iter : int
        IPOPT iterations of the excitation (0: the random series it would start from).
    samples : int
        Points of the period at which the excitation's NLP checks the limits (the result is
        verified at the log rate).
    swing_repeat : int
        The optimised swing series run this many times per period at that fraction of its
        amplitude (:func:`hybrid5.optim.identification.excite`).
    seed : int
        Of the excitation's random start, the log's noise (``seed + 1``) and the held-out
        motion (``seed + 101``).
    """

    design: str = "wu2017"
    scales: dict = field(default_factory=lambda: dict(TRUE_SCALES))
    noise: float = 0.005
    rate: float = 250.0
    period: float = 4.0
    harmonics: int = 5
    max_iter: int = 300
    samples: int = NLP_SAMPLES
    swing_repeat: int = 2
    seed: int = 0


@dataclass(frozen=True)
class IdentificationStudy:
    """Outcome of :func:`run_identification`.

    Attributes
    ----------
    prior, truth : Design
    excitation : ExcitationResult or None
        None when the random series was used (``max_iter = 0``).
    trajectory : FourierTrajectory
        The logged motion.
    log, held_out : dict of (N, 5) arrays (and ``t`` (N,))
        ``q, qd, qdd``, ``tau`` (measured, with noise) and ``tau_true`` (noise free).
    result : Identification
    predicted, nominal : (N, 5) arrays
        Held-out torques of the identified and of the prior model (N·m).
    truth_verification : Verification
        The simulated robot's torque and speed limits along the logged motion.
    """

    prior: Design
    truth: Design
    excitation: ExcitationResult | None
    trajectory: FourierTrajectory
    log: dict
    held_out: dict
    result: Identification
    predicted: np.ndarray
    nominal: np.ndarray
    truth_verification: Verification

    def rms_error(self, torques: np.ndarray) -> np.ndarray:
        """RMS error (5,) of ``torques`` against the held-out true torques, over their peak."""
        true = self.held_out["tau_true"]
        return np.sqrt(((torques - true) ** 2).mean(axis=0)) / np.abs(true).max(axis=0)

    def summary(self) -> dict:
        return {"identified_rms_over_peak": self.rms_error(self.predicted).tolist(),
                "nominal_rms_over_peak": self.rms_error(self.nominal).tolist(),
                "condition": self.result.condition,
                "excitation": None if self.excitation is None else self.excitation.summary(),
                "identification": self.result.summary()}


def simulated_log(model: MujocoModel, dynamics: Dynamics, trajectory: FourierTrajectory,
                  rate: float, noise: float, seed: int) -> dict:
    """Joint states of ``trajectory`` at ``rate`` with MuJoCo torques and noise (module notes)."""
    t = trajectory.times(rate)
    motion = dynamics.task_inverse_dynamics(*trajectory.poses(t))
    tau = mujoco_torques(model, motion.q, motion.qd, motion.qdd)
    sigma = noise * model.design.drives.peak_torque
    measured = tau + np.random.default_rng(seed).normal(0.0, 1.0, tau.shape) * sigma
    return {"t": t, "q": motion.q, "qd": motion.qd, "qdd": motion.qdd, "tau": measured,
            "tau_true": tau}


def held_out_motion(config: IdentificationConfig) -> FourierTrajectory:
    """The motion the identified model must predict: another random series, faster (2 s)."""
    return random_fourier(harmonics=5, period=2.0, seed=config.seed + 101, fill=0.5)


def plan_excitation(config: IdentificationConfig, regressor: Regressor,
                    base: BaseParameters | None = None) -> ExcitationResult | None:
    """The optimised excitation of ``config`` on the prior's ``regressor`` (None: ``max_iter = 0``)."""
    if config.max_iter <= 0:
        return None
    base = base_parameters(regressor) if base is None else base
    return excite(regressor, base, harmonics=config.harmonics, period=config.period,
                  rate=config.rate, seed=config.seed, max_iter=config.max_iter,
                  samples=config.samples, swing_repeat=config.swing_repeat)


def run_identification(config: IdentificationConfig = IdentificationConfig(), *,
                       excitation: ExcitationResult | None = None,
                       base: BaseParameters | None = None) -> IdentificationStudy:
    """Excite, log (MuJoCo), identify and predict a held-out motion; see the module notes.

    ``excitation`` (from :func:`plan_excitation`) and ``base`` (:func:`base_parameters` of the
    prior) are reused when given: several robots, one plan.

    Raises
    ------
    InvalidInputError
        The simulated robot would exceed a drive limit on the excitation planned on the prior.
    """
    prior = Design.load(config.design)
    truth = true_design(prior, config.scales)
    dyn = Dynamics(Robot(prior), jit=False)  # a few thousand states: compiling costs more
    reg = Regressor(dyn)
    base = base_parameters(reg) if base is None else base
    excitation = excitation if excitation is not None else plan_excitation(config, reg, base)
    if excitation is not None:
        trajectory = excitation.trajectory
    else:
        trajectory = random_fourier(harmonics=config.harmonics, period=config.period,
                                    seed=config.seed, fill=0.5)
    # the plan used the prior's torques: the heavier robot must stay within its drives too
    t = trajectory.times(config.rate)
    motion = dyn.task_inverse_dynamics(*trajectory.poses(t))
    state = MotionState(motion.q, motion.qd, motion.qdd, dynamics=Dynamics(Robot(truth), jit=False))
    checked = check_motion(MotionLimits.from_design(truth), state, t=t, interval=np.arange(t.size))
    if not checked.passed:
        raise InvalidInputError(f"the simulated robot exceeds its drives on the excitation: "
                                f"{checked.failure()} (plan with a lower margin)")
    model = MujocoModel(truth)
    log = simulated_log(model, dyn, trajectory, config.rate, config.noise, config.seed + 1)
    held = simulated_log(model, dyn, held_out_motion(config), config.rate, config.noise,
                         config.seed + 2)
    result = identify(reg, log["q"], log["qd"], log["qdd"], log["tau"], base=base)
    predicted = Dynamics(Robot(result.design), jit=False).inverse_dynamics(held["q"], held["qd"], held["qdd"])
    nominal = dyn.inverse_dynamics(held["q"], held["qd"], held["qdd"])
    return IdentificationStudy(prior, truth, excitation, trajectory, log, held, result,
                               predicted, nominal, checked)
