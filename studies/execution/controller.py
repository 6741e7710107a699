r"""The control law of the closed-loop execution and the validated configuration of a run.

A run (:func:`.simulate.simulate`) is configured by a :class:`SimulationConfig`: the controller
(:class:`ControllerConfig`), the plant's departures from the model the controller knows
(:class:`MismatchConfig`), the encoders (:class:`EncoderConfig`) and how long to watch after the
motion. Each is a frozen dataclass validated on construction; :meth:`SimulationConfig.from_dict`
and :meth:`SimulationConfig.from_toml` read the TOML layout of ``docs/simulate.md`` and reject
unknown keys, wrong types and non-finite values, naming the key.

The law (:class:`ControlLaw`), per joint, sampled every control period :math:`T` with the torque
held over the period (zero-order hold):

.. math::

    \tau_k = \operatorname{sat}\big(\tau_{ff,k} + K_p e_k + K_d (e_k - e_{k-1})/T\big),
    \qquad e_k = q_{ref}(t_k) - q_{meas,k},

with :math:`\operatorname{sat}` the clip at the drives' peak joint torques
(``Drives.peak_torque``). The error rate is the error's own difference, so the half-period lag
of a differenced encoder hits the reference and the measurement alike (comparing a differenced
measurement with the reference's rate at :math:`t_k` would feed :math:`\ddot q_{ref} T/2` back,
some 0.15 rad/s on the standard cycle). ``computed_torque`` feeds forward the inverse dynamics
of the reference (:mod:`.simulate`: its mean over the period); ``pd`` has no model,
:math:`\tau_{ff} = 0`.

Default gains place each joint, seen as its own inertia :math:`M_{jj}` (the diagonal of the
nominal mass matrix at the start posture), at natural frequency :math:`\omega_n = 2\pi f_n` and
damping ratio :math:`\zeta`: :math:`K_p = M_{jj}\omega_n^2`, :math:`K_d = 2\zeta M_{jj}\omega_n`
(Spong, Hutchinson, Vidyasagar, *Robot Modeling and Control*, 2006, sec. 8.3).
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass, field, fields
from typing import Any, ClassVar

import numpy as np

from hybrid5.kinematics import Design, InvalidInputError
from hybrid5.kinematics.design import JOINT_NAMES
from hybrid5.kinematics.errors import check_table

#: The control laws by name.
LAWS = ("computed_torque", "pd")
DEFAULT_RATE_HZ = 1000.0
#: Physics steps per control period: 0.1 ms at 1 kHz, the step the MJCF model was validated at.
DEFAULT_SUBSTEPS = 10
DEFAULT_BANDWIDTH_HZ = 20.0


def _number(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise InvalidInputError(f"{key} = {value!r}: expected a number")
    value = float(value)
    if not math.isfinite(value):
        raise InvalidInputError(f"{key} = {value!r}: must be a finite number")
    return value


def _bounded(key: str, value: Any, *, low: float = 0.0, strict: bool = True,
             unit: str = "") -> float:
    value = _number(key, value) + 0.0  # -0.0 is 0 (numpy refuses a scale of -0.0)
    if value < low or (strict and value == low):
        raise InvalidInputError(f"{key} = {value!r}{unit}: must be {'>' if strict else '>='} "
                                f"{low:g}{unit}")
    return value


def _per_joint(key: str, value: Any, *, unit: str) -> tuple[float, ...]:
    """Five values >= 0 in joint order (a single number applies to every joint)."""
    seq = [value] * 5 if isinstance(value, int | float) and not isinstance(value, bool) else value
    if not isinstance(seq, list | tuple | np.ndarray) or len(seq) != 5:
        raise InvalidInputError(f"{key} = {value!r}: expected a number or a list of 5 numbers "
                                f"({unit}) in joint order {list(JOINT_NAMES)}")
    return tuple(_bounded(f"{key}[{j}] ({JOINT_NAMES[j]})", v, strict=False, unit=f" {unit}")
                 for j, v in enumerate(seq))


class _Table:
    """A TOML table of a frozen dataclass: :meth:`from_dict` rejects unknown keys."""

    table: ClassVar[str] = ""

    @classmethod
    def from_dict(cls, data: Any):
        return cls(**check_table(data, [f.name for f in fields(cls)], f"[{cls.table}]"))

    def as_dict(self) -> dict[str, Any]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


@dataclass(frozen=True)
class ControllerConfig(_Table):
    """The controller.

    Attributes
    ----------
    law : str
        ``"computed_torque"`` (inverse-dynamics feedforward plus PD) or ``"pd"``.
    rate_hz : float
        Control rate (Hz); the torque is held over each period.
    substeps : int
        Physics steps per control period (MuJoCo's timestep is ``1 / (rate_hz substeps)``).
    bandwidth_hz, damping_ratio : float
        Natural frequency :math:`f_n` (Hz) and damping ratio of the default gains.
    kp, kd : tuple of 5 floats, optional
        Explicit gains (N·m/rad, N·m·s/rad per joint) instead of the default ones.
    """

    table: ClassVar[str] = "controller"
    law: str = "computed_torque"
    rate_hz: float = DEFAULT_RATE_HZ
    substeps: int = DEFAULT_SUBSTEPS
    bandwidth_hz: float = DEFAULT_BANDWIDTH_HZ
    damping_ratio: float = 1.0
    kp: tuple[float, ...] | None = None
    kd: tuple[float, ...] | None = None

    def __post_init__(self):
        if self.law not in LAWS:
            raise InvalidInputError(f"[controller] law = {self.law!r}: expected one of "
                                    f"{list(LAWS)}")
        object.__setattr__(self, "rate_hz", _bounded("[controller] rate_hz", self.rate_hz,
                                                     unit=" Hz"))
        if isinstance(self.substeps, bool) or not isinstance(self.substeps, int | np.integer) \
                or self.substeps < 1:
            raise InvalidInputError(f"[controller] substeps = {self.substeps!r}: expected an "
                                    f"integer >= 1")
        for key in ("bandwidth_hz", "damping_ratio"):
            object.__setattr__(self, key, _bounded(f"[controller] {key}", getattr(self, key)))
        if (self.kp is None) != (self.kd is None):
            raise InvalidInputError("[controller] kp and kd: give both or neither")
        for key, unit in (("kp", "N m/rad"), ("kd", "N m s/rad")):
            value = getattr(self, key)
            if value is not None:
                object.__setattr__(self, key, _per_joint(f"[controller] {key}", value,
                                                         unit=unit))

    @property
    def period(self) -> float:
        """Control period :math:`T = 1/f` (s)."""
        return 1.0 / self.rate_hz

    @property
    def timestep(self) -> float:
        """Physics timestep ``T / substeps`` (s)."""
        return self.period / self.substeps


@dataclass(frozen=True)
class MismatchConfig(_Table):
    """How the simulated robot (the plant) differs from the model the controller uses.

    Attributes
    ----------
    payload_mass : float
        Mass added to the plant's payload at the tool tip (kg; negative removes, down to none),
        after the scaling.
    mass_scale : float
        Factor on every body mass and inertia of the plant (-), rotors excluded.
    viscous_friction, coulomb_friction : tuple of 5 floats
        Joint friction added to the plant (N·m·s/rad, N·m), unknown to the controller; one
        number applies to every joint.
    """

    table: ClassVar[str] = "mismatch"
    payload_mass: float = 0.0
    mass_scale: float = 1.0
    viscous_friction: tuple[float, ...] | float = 0.0
    coulomb_friction: tuple[float, ...] | float = 0.0

    def __post_init__(self):
        object.__setattr__(self, "payload_mass", _number("[mismatch] payload_mass",
                                                         self.payload_mass))
        object.__setattr__(self, "mass_scale", _bounded("[mismatch] mass_scale", self.mass_scale))
        for key, unit in (("viscous_friction", "N m s/rad"), ("coulomb_friction", "N m")):
            object.__setattr__(self, key, _per_joint(f"[mismatch] {key}", getattr(self, key),
                                                     unit=unit))

    def plant(self, design: Design) -> Design:
        """The plant's design: ``design`` with this mismatch applied (validated)."""
        data = design.to_dict()
        body = data["body"]
        for key in body:
            if key.endswith(("_mass", "_inertia_com")) or key.startswith("tool_inertia"):
                body[key] *= self.mass_scale
        payload = body["payload_mass"] + self.payload_mass
        if payload < 0:
            raise InvalidInputError(
                f"[mismatch] payload_mass = {self.payload_mass!r} kg: removes more than the "
                f"plant's payload of {body['payload_mass']!r} kg")
        body["payload_mass"] = payload
        drives = data["drives"]
        for key in ("viscous_friction", "coulomb_friction"):
            drives[key] = np.add(drives[key], getattr(self, key)).tolist()
        return Design.from_dict(data, source=f"{design.name} (plant)")


@dataclass(frozen=True)
class EncoderConfig(_Table):
    r"""The joint encoders.

    Attributes
    ----------
    counts_per_rev : int
        Counts per motor revolution (0: ideal). The joint-side step is
        :math:`2\pi/(\text{counts}\,N_j)`; a reading is rounded to it.
    noise_rad : float
        Standard deviation of white Gaussian noise on each joint reading (rad, joint side),
        added before the rounding.
    seed : int
        Seed of the noise.
    """

    table: ClassVar[str] = "encoder"
    counts_per_rev: int = 0
    noise_rad: float = 0.0
    seed: int = 0

    def __post_init__(self):
        for key in ("counts_per_rev", "seed"):
            value = getattr(self, key)
            if isinstance(value, bool) or not isinstance(value, int | np.integer) or value < 0:
                raise InvalidInputError(f"[encoder] {key} = {value!r}: expected an integer >= 0")
        object.__setattr__(self, "noise_rad", _bounded("[encoder] noise_rad", self.noise_rad,
                                                       strict=False, unit=" rad"))

    def resolution(self, design: Design) -> np.ndarray:
        """Joint-side step (rad) per joint, (5,); zeros when ideal."""
        if self.counts_per_rev == 0:
            return np.zeros(5)
        return 2.0 * np.pi / (self.counts_per_rev * design.drives.gear_ratio)


@dataclass(frozen=True)
class SimulationConfig:
    """A closed-loop run: controller, plant mismatch, encoders and the watch after the motion.

    Attributes
    ----------
    controller : ControllerConfig
    mismatch : MismatchConfig
    encoder : EncoderConfig
    hold_s : float
        How long the run goes on after the motion's last sample, the reference held (s).
    settle_s : float
        Settling time (s): the summary's ``settled`` error is the largest from
        ``t_end + settle_s`` on; at most ``hold_s``.
    """

    controller: ControllerConfig = field(default_factory=ControllerConfig)
    mismatch: MismatchConfig = field(default_factory=MismatchConfig)
    encoder: EncoderConfig = field(default_factory=EncoderConfig)
    hold_s: float = 0.1
    settle_s: float = 0.05

    _TABLES: ClassVar[dict[str, type]] = {
        "controller": ControllerConfig, "mismatch": MismatchConfig, "encoder": EncoderConfig}

    def __post_init__(self):
        for key, kind in self._TABLES.items():
            if not isinstance(getattr(self, key), kind):
                raise InvalidInputError(f"{key}: expected a {kind.__name__}")
        object.__setattr__(self, "hold_s", _bounded("hold_s", self.hold_s, unit=" s"))
        object.__setattr__(self, "settle_s", _bounded("settle_s", self.settle_s, strict=False,
                                                      unit=" s"))
        if self.settle_s > self.hold_s:
            raise InvalidInputError(f"settle_s = {self.settle_s!r} s: must be <= hold_s = "
                                    f"{self.hold_s!r} s (the run ends hold_s after the motion)")

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "<dict>") -> SimulationConfig:
        """From the TOML layout: tables ``[controller]``, ``[mismatch]``, ``[encoder]`` and the
        top-level ``hold_s``, ``settle_s``; every key optional, none unknown."""
        check_table(data, [*cls._TABLES, "hold_s", "settle_s"], f"{source}:")
        try:
            parts = {k: t.from_dict(data[k]) for k, t in cls._TABLES.items() if k in data}
            return cls(**parts, **{k: data[k] for k in ("hold_s", "settle_s") if k in data})
        except InvalidInputError as err:
            raise InvalidInputError(f"{source}: {err}") from None

    @classmethod
    def from_toml(cls, text: str, *, source: str = "<toml>") -> SimulationConfig:
        """Parse and validate TOML text (``nan`` and ``inf`` are rejected by name)."""
        try:
            data = tomllib.loads(text)
        except tomllib.TOMLDecodeError as err:
            raise InvalidInputError(f"{source}: not valid TOML: {err}") from None
        return cls.from_dict(data, source=source)

    def as_dict(self) -> dict[str, Any]:
        """The TOML layout as a dict (JSON-ready)."""
        return {**{k: getattr(self, k).as_dict() for k in self._TABLES},
                "hold_s": self.hold_s, "settle_s": self.settle_s}


@dataclass(frozen=True)
class ControlLaw:
    """The discrete PD (plus feedforward) law of the module notes, with its gains.

    Attributes
    ----------
    kp, kd : (5,) arrays
        Gains (N·m/rad, N·m·s/rad).
    period : float
        Control period T (s).
    peak : (5,) array
        Saturation, the drives' peak joint torques (N·m).
    """

    kp: np.ndarray
    kd: np.ndarray
    period: float
    peak: np.ndarray

    @classmethod
    def from_config(cls, config: ControllerConfig, design: Design,
                    inertia: np.ndarray) -> ControlLaw:
        """Gains from ``config``, or from the joint inertias ``inertia`` (5,) (kg·m²)."""
        if config.kp is not None:
            kp, kd = np.array(config.kp), np.array(config.kd)
        else:
            w = 2.0 * np.pi * config.bandwidth_hz
            kp, kd = inertia * w**2, 2.0 * config.damping_ratio * inertia * w
        return cls(kp, kd, config.period, np.asarray(design.drives.peak_torque, dtype=float))

    def torque(self, feedforward: np.ndarray, error: np.ndarray,
               previous_error: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The held torque (5,) (N·m) and which joints the saturation clipped (5,) bool."""
        wanted = feedforward + self.kp * error + self.kd * (error - previous_error) / self.period
        return np.clip(wanted, -self.peak, self.peak), np.abs(wanted) > self.peak
