"""Robot designs: geometry, joint limits, body model and drives, loaded from validated TOML.

A design file has four tables, ``[geometry]``, ``[limits]``, ``[body]`` and ``[drives]``, plus a
top-level ``name``, and optionally ``[as_built]`` (:mod:`.as_built`: the robot as it was made;
absent = the ideal robot), ``[stiffness]`` (:mod:`.stiffness_params`, whose keys have
defaults) and ``[bodies]`` (:class:`BodyShapes`: capsule radii of the tool and the wrist, whose
keys have defaults). Every key of the four is required, no other key is accepted, and every value is checked
(finite, within its plausible range of :data:`PLAUSIBLE` so that nothing downstream overflows,
ranges with min < max, a reachable workspace). The file is UTF-8 text (a leading byte-order mark
is allowed) of at most :data:`MAX_FILE_BYTES`; numbers are TOML numbers (``1_000`` is 1000, as
TOML says; digits are ASCII only). The shipped designs live in ``hybrid5/kinematics/designs``;
``Design.load("wu2017")`` reads one by name, ``Design.load(path)`` reads any file.
"""

from __future__ import annotations

import hashlib
import math
import tomllib
from dataclasses import asdict, dataclass, fields
from importlib import resources
from pathlib import Path
from typing import Any, ClassVar

import numpy as np

from .as_built import AsBuilt
from .errors import DesignError, check_table
from .files import write_text
from .stiffness_params import StiffnessParameters

N_JOINTS = 5
#: Largest design file read (bytes): a design is a few kB; anything bigger is not one.
MAX_FILE_BYTES = 1_000_000

#: Plausible range ``(low, high, unit)`` of every kind of design value. Outside it a value is
#: refused with its key, its unit and the range: far beyond any real five-axis robot (a 10 m
#: arm, a 10 t platform, a gear ratio of 10^4) and far from the float limits, so that the
#: products and powers the kinematics and dynamics form (``N^2 J``, ``m L^2``, ``L^4``) stay
#: finite for every design that passes. A key that may be zero is ``0`` or within the range.
PLAUSIBLE: dict[str, tuple[float, float, str]] = {
    "length": (1e-4, 10.0, "m"),
    "offset": (1e-4, 10.0, "m"),  # centres of mass from their axis
    "angle": (-2 * math.pi, 2 * math.pi, "rad"),
    "cone": (1e-3, math.pi, "rad"),  # and < pi/2, checked with the other limits
    "mass": (1e-6, 1e4, "kg"),
    "inertia": (1e-12, 1e3, "kg*m^2"),
    "gear_ratio": (1e-2, 1e4, "-"),
    "rotor_inertia": (1e-12, 1.0, "kg*m^2"),
    "motor_peak_torque": (1e-4, 1e5, "N*m"),
    "motor_max_speed": (1e-2, 1e5, "rad/s"),
    "viscous_friction": (1e-12, 1e5, "N*m*s/rad"),
    "coulomb_friction": (1e-12, 1e5, "N*m"),
    "max_jerk": (1e-2, 1e10, "rad/s^3"),
    "body_radius": (1e-4, 1.0, "m"),  # capsules around the tool and the wrist (or 0: a line)
}


def _check_real(table: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise DesignError(f"[{table}] {key} = {value!r}: expected a number")
    try:
        value = float(value)
    except OverflowError:  # a TOML integer beyond any float
        raise DesignError(f"[{table}] {key} = {str(value)[:12]}... ({len(str(value))} digits): "
                          "too large for a float") from None
    if not math.isfinite(value):
        raise DesignError(f"[{table}] {key} = {value!r}: must be finite")
    return value


def _check_positive(table: str, key: str, value: float, *, allow_zero: bool = False) -> None:
    if value < 0 or (value == 0 and not allow_zero):
        bound = ">= 0" if allow_zero else "> 0"
        raise DesignError(f"[{table}] {key} = {value!r}: must be {bound}")


def _check_plausible(table: str, key: str, value: float, kind: str, *,
                     allow_zero: bool = False) -> None:
    """``value`` within ``PLAUSIBLE[kind]`` (or exactly 0 when ``allow_zero``)."""
    low, high, unit = PLAUSIBLE[kind]
    if (allow_zero and value == 0.0) or low <= value <= high:
        return
    zero = "0 or " if allow_zero else ""
    raise DesignError(f"[{table}] {key} = {value!r} {unit}: outside the plausible range "
                      f"{zero}{low:g} .. {high:g} {unit}")


@dataclass(frozen=True)
class _Table:
    """A flat table of named reals; subclasses list which may be zero."""

    table: ClassVar[str] = ""
    may_be_zero: ClassVar[frozenset[str]] = frozenset()
    may_be_negative: ClassVar[frozenset[str]] = frozenset()
    #: The :data:`PLAUSIBLE` kind of each key; the others are of ``default_kind``.
    kinds: ClassVar[dict[str, str]] = {}
    default_kind: ClassVar[str] = "length"

    @classmethod
    def from_dict(cls, data: Any):
        names = [f.name for f in fields(cls)]
        check_table(data, names, f"[{cls.table}]", required=names, error=DesignError)
        values = {}
        for name in names:
            value = _check_real(cls.table, name, data[name])
            if name not in cls.may_be_negative:
                _check_positive(cls.table, name, value, allow_zero=name in cls.may_be_zero)
            _check_plausible(cls.table, name, value, cls.kinds.get(name, cls.default_kind),
                             allow_zero=name in cls.may_be_zero)
            values[name] = value
        return cls(**values)


@dataclass(frozen=True)
class Geometry(_Table):
    """Link lengths in m (seed notation: O1A = R, O3C = r, AB = L1, BC = L2, O3G = L3, GH = L4,
    HP = L5)."""

    table: ClassVar[str] = "geometry"
    R: float
    r: float
    L1: float
    L2: float
    L3: float
    L4: float
    L5: float

    @property
    def delta_offset(self) -> float:
        """``R - r`` (m): the delta's kinematics depend on ``R - r``, ``L1`` and ``L2`` only."""
        return self.R - self.r

    @property
    def tool_length(self) -> float:
        """``L4 + L5`` (m): swing axis G to tool tip P."""
        return self.L4 + self.L5


@dataclass(frozen=True)
class JointLimits(_Table):
    """Joint ranges (rad): drive angle, swing angle and the ball-joint cone half-angle.

    The design's ``[limits]`` table; not the motion limits of the planners
    (:class:`hybrid5.optim.topp.Limits`: torques, speeds, accelerations).
    """

    table: ClassVar[str] = "limits"
    default_kind: ClassVar[str] = "angle"
    kinds: ClassVar[dict[str, str]] = {"cone": "cone"}
    may_be_negative: ClassVar[frozenset[str]] = frozenset(
        {"theta_min", "theta_max", "alpha_min", "alpha_max"}
    )
    theta_min: float
    theta_max: float
    alpha_min: float
    alpha_max: float
    cone: float


#: The former name of :class:`JointLimits`, kept for existing code.
Limits = JointLimits


@dataclass(frozen=True)
class Body(_Table):
    """Body model for the dynamics (kg, m, kg·m²); see ``docs/conventions.md``."""

    table: ClassVar[str] = "body"
    default_kind: ClassVar[str] = "mass"
    kinds: ClassVar[dict[str, str]] = {
        "arm_com": "offset", "swing_com": "offset", "tool_com": "offset",
        "arm_inertia_com": "inertia", "swing_inertia_com": "inertia",
        "tool_inertia_axial": "inertia", "tool_inertia_transverse": "inertia"}
    may_be_zero: ClassVar[frozenset[str]] = frozenset(
        {"elbow_mass", "payload_mass", "arm_inertia_com", "swing_inertia_com",
         "tool_inertia_axial", "tool_inertia_transverse", "swing_com", "tool_com", "arm_com"}
    )
    arm_mass: float
    arm_com: float
    arm_inertia_com: float
    elbow_mass: float
    forearm_mass: float
    platform_mass: float
    swing_mass: float
    swing_com: float
    swing_inertia_com: float
    tool_mass: float
    tool_com: float
    tool_inertia_axial: float
    tool_inertia_transverse: float
    payload_mass: float


@dataclass(frozen=True)
class BodyShapes(_Table):
    """Capsule radii (m) of the tool and the wrist, the optional ``[bodies]`` table.

    The free-path planner keeps these capsules out of keep-out boxes and above the floor
    (:mod:`hybrid5.optim.mintime.scene`: the tool around the tool axis from the tip to the swing
    axis G, the wrist around G to the platform centre O3). Missing keys take
    :data:`BODY_DEFAULTS`, ASSUMPTIONS of the hybrid5 developers (a 20 mm tool, a 60 mm wrist
    housing); each radius is 0 or within ``PLAUSIBLE["body_radius"]``, and the tool's below
    ``L4 + L5``.
    """

    table: ClassVar[str] = "bodies"
    default_kind: ClassVar[str] = "body_radius"
    may_be_zero: ClassVar[frozenset[str]] = frozenset({"tool_radius", "wrist_radius"})
    tool_radius: float = 0.010
    wrist_radius: float = 0.030

    @classmethod
    def from_dict(cls, data: Any) -> BodyShapes:
        """Validate a ``[bodies]`` table; missing keys take :data:`BODY_DEFAULTS`."""
        check_table(data, BODY_DEFAULTS, "[bodies]", error=DesignError)
        return super().from_dict({**BODY_DEFAULTS, **data})


#: Defaults of the ``[bodies]`` keys (m).
BODY_DEFAULTS = {f.name: f.default for f in fields(BodyShapes)}


_DRIVE_KEYS = ("gear_ratio", "rotor_inertia", "motor_peak_torque", "motor_max_speed",
               "viscous_friction", "coulomb_friction")
_DRIVE_MAY_BE_ZERO = frozenset({"rotor_inertia", "viscous_friction", "coulomb_friction"})
#: Optional drive keys (each a list of five numbers when present).
_DRIVE_OPTIONAL = ("max_jerk",)
JOINT_NAMES = ("theta1", "theta2", "theta3", "alpha", "beta")


@dataclass(frozen=True)
class Drives:
    """Per-joint drive data, joint order ``(theta1, theta2, theta3, alpha, beta)``.

    ``gear_ratio`` N_j (-), ``rotor_inertia`` J_j (kg·m², motor side), ``motor_peak_torque``
    (N·m, motor side), ``motor_max_speed`` (rad/s, motor side), ``viscous_friction``
    (N·m·s/rad, joint side) and ``coulomb_friction`` (N·m, joint side). Each is a ``(5,)`` array.
    Optional: ``max_jerk`` (rad/s³, joint side), the jerk the drives are allowed (None when the
    file gives none); jerk-limited planning uses it unless told otherwise.
    """

    table: ClassVar[str] = "drives"
    gear_ratio: np.ndarray
    rotor_inertia: np.ndarray
    motor_peak_torque: np.ndarray
    motor_max_speed: np.ndarray
    viscous_friction: np.ndarray
    coulomb_friction: np.ndarray
    max_jerk: np.ndarray | None = None

    @classmethod
    def from_dict(cls, data: Any) -> Drives:
        check_table(data, _DRIVE_KEYS + _DRIVE_OPTIONAL, "[drives]", required=_DRIVE_KEYS,
                    error=DesignError)
        values = {}
        for key in _DRIVE_KEYS + tuple(k for k in _DRIVE_OPTIONAL if k in data):
            seq = data[key]
            if not isinstance(seq, list | tuple | np.ndarray) or len(seq) != N_JOINTS:
                raise DesignError(f"[drives] {key} = {seq!r}: expected a list of {N_JOINTS} numbers "
                                  f"in joint order {list(JOINT_NAMES)}")
            arr = np.empty(N_JOINTS)
            for j, item in enumerate(seq):
                name = f"{key}[{j}] ({JOINT_NAMES[j]})"
                value = _check_real("drives", name, item)
                _check_positive("drives", name, value, allow_zero=key in _DRIVE_MAY_BE_ZERO)
                _check_plausible("drives", name, value, key, allow_zero=key in _DRIVE_MAY_BE_ZERO)
                arr[j] = value
            arr.setflags(write=False)
            values[key] = arr
        return cls(**values)

    @property
    def peak_torque(self) -> np.ndarray:
        """Joint-side torque limit ``N_j · motor_peak_torque_j`` (N·m), shape (5,)."""
        return self.gear_ratio * self.motor_peak_torque

    @property
    def max_speed(self) -> np.ndarray:
        """Joint-side speed limit ``motor_max_speed_j / N_j`` (rad/s), shape (5,)."""
        return self.motor_max_speed / self.gear_ratio

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Drives):
            return NotImplemented
        return all(_same(getattr(self, k), getattr(other, k)) for k in _DRIVE_KEYS + _DRIVE_OPTIONAL)

    __hash__ = None  # mutable-looking arrays: not hashable


def _same(a, b) -> bool:
    if a is None or b is None:
        return a is None and b is None
    return bool(np.array_equal(a, b))


@dataclass(frozen=True)
class Design:
    """A complete robot design. Load with :meth:`Design.load`; build with :meth:`from_dict`.

    Examples
    --------
    >>> from hybrid5.kinematics import Design
    >>> d = Design.load("wu2017")
    >>> d.geometry.L2
    0.7
    """

    name: str
    geometry: Geometry
    limits: JointLimits
    body: Body
    drives: Drives
    #: The as-built geometry (:class:`.as_built.AsBuilt`), None for the ideal robot.
    as_built: AsBuilt | None = None
    #: The optional ``[stiffness]`` table (None when the file has none: the defaults apply).
    stiffness: StiffnessParameters | None = None
    #: The optional ``[bodies]`` table (None when the file has none: :attr:`body_shapes` gives
    #: the defaults).
    bodies: BodyShapes | None = None

    _TABLES: ClassVar[dict[str, type]] = {
        "geometry": Geometry, "limits": JointLimits, "body": Body, "drives": Drives,
    }

    # --- construction -----------------------------------------------------------------------

    @classmethod
    def from_dict(cls, data: Any, *, source: str = "<dict>") -> Design:
        """Build and validate a design from a nested dictionary (the TOML's structure)."""
        check_table(data, ["name", *cls._TABLES, "as_built", "stiffness", "bodies"], f"{source}:",
                    required=["name", *cls._TABLES], error=DesignError)
        name = data["name"]
        if not isinstance(name, str) or not name.strip():
            raise DesignError(f"{source}: name = {name!r}: expected a non-empty string")
        if len(name) > 200 or not name.isprintable():
            raise DesignError(f"{source}: name = {name[:40]!r}...: expected at most 200 printable "
                              "characters (it names the design in every output)")
        try:
            parts = {key: table.from_dict(data[key]) for key, table in cls._TABLES.items()}
            if "stiffness" in data:
                parts["stiffness"] = StiffnessParameters.from_dict(data["stiffness"])
            if "bodies" in data:
                parts["bodies"] = BodyShapes.from_dict(data["bodies"])
        except DesignError as err:
            raise DesignError(f"{source}: {err}") from None
        design = cls(name=name, **parts)
        design._check_consistency(source)
        if "as_built" not in data:
            return design
        as_built = AsBuilt.from_dict(data["as_built"], design.geometry, design.limits,
                                     source=f"{source}: [as_built]")
        return cls(name=name, **parts, as_built=as_built)

    @classmethod
    def load(cls, name_or_path: str | Path) -> Design:
        """Load a shipped design by name (``"wu2017"``) or any design file by path."""
        path = Path(name_or_path)
        if path.suffix != ".toml" and not path.exists():
            shipped = resources.files(__package__) / "designs" / f"{name_or_path}.toml"
            if not shipped.is_file():
                raise DesignError(
                    f"design {str(name_or_path)!r}: no such file and no shipped design of that "
                    f"name; shipped designs are {cls.shipped()}"
                )
            return cls.from_toml(shipped.read_text(), source=f"design {name_or_path!r}")
        if not str(name_or_path).strip():
            raise DesignError("design: empty name; give a shipped design name or a file path")
        if path.is_dir():
            raise DesignError(f"design file {str(path)!r} is a folder, not a design file")
        if path.exists() and not path.is_file():
            raise DesignError(f"design file {str(path)!r} is not a regular file")
        if not path.is_file():
            raise DesignError(f"design file {str(path)!r} does not exist")
        if path.stat().st_size > MAX_FILE_BYTES:
            raise DesignError(f"design file {str(path)!r}: {path.stat().st_size} bytes, more than "
                              f"the {MAX_FILE_BYTES} of any design file; not a design")
        try:
            text = path.read_bytes().decode("utf-8-sig")
        except UnicodeDecodeError as err:
            raise DesignError(f"design file {str(path)!r}: not UTF-8 text ({err.reason} at byte "
                              f"{err.start}); a design is a TOML text file") from None
        return cls.from_toml(text, source=str(path))

    @classmethod
    def from_toml(cls, text: str, *, source: str = "<toml>") -> Design:
        """Parse and validate a design from TOML text (a leading byte-order mark is ignored)."""
        try:
            data = tomllib.loads(text.removeprefix("\ufeff"))
        except tomllib.TOMLDecodeError as err:
            raise DesignError(f"{source}: not valid TOML: {err}") from None
        return cls.from_dict(data, source=source)

    @staticmethod
    def shipped() -> list[str]:
        """Names of the designs shipped with the package."""
        folder = resources.files(__package__) / "designs"
        return sorted(p.name.removesuffix(".toml") for p in folder.iterdir()
                      if p.name.endswith(".toml"))

    def _check_consistency(self, source: str) -> None:
        lim, geo = self.limits, self.geometry
        for low, high in (("theta_min", "theta_max"), ("alpha_min", "alpha_max")):
            lo, hi = getattr(lim, low), getattr(lim, high)
            if not lo < hi:
                raise DesignError(f"{source}: [limits] {low} = {lo!r} must be < {high} = {hi!r}")
        if not lim.theta_min > -math.pi / 2:
            raise DesignError(f"{source}: [limits] theta_min = {lim.theta_min!r} rad must be > -pi/2")
        if not lim.theta_max < math.pi:
            raise DesignError(f"{source}: [limits] theta_max = {lim.theta_max!r} rad must be < pi")
        if not lim.cone < math.pi / 2:
            raise DesignError(f"{source}: [limits] cone = {lim.cone!r} rad must be < pi/2")
        # The forward kinematics orients the three-sphere intersection by the triangle of the
        # virtual elbows, which stays counter-clockwise only while R - r + L1 cos(theta) > 0.
        # cos(theta) is smallest at an end of the range (which lies inside (-pi/2, pi)).
        lowest = geo.delta_offset + geo.L1 * min(math.cos(lim.theta_min), math.cos(lim.theta_max))
        if lowest <= 0:
            raise DesignError(
                f"{source}: [geometry] R - r = {geo.delta_offset!r} m with L1 = {geo.L1!r} m: "
                f"R - r + L1*cos(theta) must stay > 0 over the drive range")
        # Some pose is reachable iff the symmetric posture theta1 = theta2 = theta3 = t assembles
        # for some t in range (L2 > R - r + L1 cos t): the platform is then on the axis, the cone
        # is met, and no other posture brings all three virtual elbows closer to one point (the
        # smallest circle around them has at least the radius of the smallest R - r + L1 cos t).
        if lowest >= geo.L2:
            raise DesignError(
                f"{source}: [geometry] L2 = {geo.L2!r} m is too short: it must exceed "
                f"R - r + L1*cos(theta) = {lowest!r} m for some drive angle in range, else no "
                f"pose is reachable")
        shapes = self.body_shapes
        if not shapes.tool_radius < geo.tool_length:
            raise DesignError(f"{source}: [bodies] tool_radius = {shapes.tool_radius!r} m must be "
                              f"below the tool length L4 + L5 = {geo.tool_length!r} m")

    @property
    def body_shapes(self) -> BodyShapes:
        """The ``[bodies]`` table, or its defaults when the file has none."""
        return BodyShapes() if self.bodies is None else self.bodies

    # --- output -------------------------------------------------------------------------------

    def to_dict(self) -> dict[str, Any]:
        """The nested dictionary that :meth:`from_dict` accepts (lists for the drives)."""
        out: dict[str, Any] = {"name": self.name}
        for key in ("geometry", "limits", "body"):
            out[key] = asdict(getattr(self, key))
        out["drives"] = {k: [float(v) for v in getattr(self.drives, k)]
                         for k in _DRIVE_KEYS + _DRIVE_OPTIONAL if getattr(self.drives, k) is not None}
        if self.as_built is not None:
            out["as_built"] = self.as_built.to_dict()
        if self.stiffness is not None:
            out["stiffness"] = self.stiffness.to_dict()
        if self.bodies is not None:
            out["bodies"] = asdict(self.bodies)
        return out

    def to_toml(self) -> str:
        """TOML text that :meth:`from_toml` reads back to an equal design (floats by ``repr``)."""
        data = self.to_dict()
        lines = ["# hybrid5 design, SI units (m, rad, kg, kg*m^2, N*m, rad/s)",
                 f"name = {_toml_string(data['name'])}"]
        for table in ("geometry", "limits", "body", "drives", "as_built", "stiffness",
                      "bodies"):
            if table not in data:
                continue
            lines += ["", f"[{table}]"]
            for key, value in data[table].items():
                text = ("[" + ", ".join(repr(float(v)) for v in value) + "]"
                        if isinstance(value, list) else repr(float(value)))
                lines.append(f"{key} = {text}")
        return "\n".join(lines) + "\n"

    @property
    def digest(self) -> str:
        """SHA-256 (hex) of :meth:`to_toml`: equal designs have equal digests, any change of a
        value changes it. Names the design in file metadata and keys compiled-code caches."""
        return hashlib.sha256(self.to_toml().encode()).hexdigest()

    def save(self, path: str | Path) -> Path:
        """Write the design as TOML to ``path`` atomically (:func:`.files.write_text`); return it."""
        return write_text(path, self.to_toml())

    def with_as_built(self, as_built: AsBuilt | None) -> Design:
        """A copy with this as-built table (None: the ideal robot), validated like a loaded file."""
        data = self.to_dict()
        data.pop("as_built", None)
        if as_built is not None:
            data["as_built"] = as_built.to_dict()
        return Design.from_dict(data, source=f"{self.name} (as built)")

    def with_geometry(self, **lengths: float) -> Design:
        """A copy with some geometry values replaced, validated like a loaded file."""
        data = self.to_dict()
        unknown = sorted(set(lengths) - set(data["geometry"]))
        if unknown:
            raise DesignError(f"unknown geometry key(s) {unknown}")
        data["geometry"].update(lengths)
        return Design.from_dict(data, source=f"{self.name} (modified)")


def _toml_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'
