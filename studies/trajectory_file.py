"""Trajectory CSV files: one format for every command that writes or reads a joint trajectory.

A file is a block of metadata lines, then a CSV table in SI units whose header names carry the
unit (docs/trajectory-files.md)::

    # format: "hybrid5-trajectory 1"
    # generator: "hybrid5 0.1.0"
    # design: "wu2017"
    # design_digest: "3f0c..."
    # rate_hz: 1000.0
    # limits: {...}
    # command: "hybrid5 topp --cycle ..."
    t_s,theta1_rad,...,beta_rad,theta1_dot_rad_s,...,tau1_Nm,...,tau5_Nm
    0.0,...

Each metadata line is ``# key: <JSON value>``. The columns are, joint by joint in the order
:data:`JOINT_NAMES`: time ``t_s``; joints ``<joint>_rad``; rates ``<joint>_dot_rad_s``;
accelerations ``<joint>_ddot_rad_s2``; jerks ``<joint>_dddot_rad_s3`` (jerk-limited motions);
joint-side torques ``tau1_Nm..tau5_Nm``; optionally the motor side ``motor<j>_angle_rad``,
``motor<j>_speed_rad_s`` and ``motor<j>_torque_Nm`` through the gear ratios :math:`N_j`
(:func:`motor_side`). The former header ``t, q1..q5, qd1..qd5, qdd1..qdd5, qddd1..qddd5,
tau1..tau5`` (SI, no metadata) is still read, as is a bare name (``theta1``, SI by the toolkit's
convention); a name with another unit (``theta1_deg``, ``t_ms``) is an error.
"""

from __future__ import annotations

import csv
import io
import json
import math
import re
from dataclasses import dataclass, field, fields, replace
from importlib import metadata as _pkg_metadata
from pathlib import Path
from typing import Any

import numpy as np

from hybrid5.kinematics import files
from hybrid5.kinematics.design import JOINT_NAMES, Design, Drives
from hybrid5.kinematics.errors import InvalidInputError

__all__ = [
    "FORMAT",
    "JOINT_NAMES",
    "METADATA_KEYS",
    "MotorSide",
    "Trajectory",
    "TrajectoryFileError",
    "column_names",
    "design_metadata",
    "generator",
    "motor_side",
    "read_trajectory",
    "write_trajectory",
]

#: Value of the ``format`` metadata key of the files this module writes.
FORMAT = "hybrid5-trajectory 1"
#: Metadata keys the writer fills, in the order they are written (others follow, sorted).
METADATA_KEYS = ("format", "generator", "design", "design_digest", "rate_hz", "limits", "command")

#: Joint quantities: field -> (new column stem per joint, SI unit, former column stem, unit text).
_JOINT_QUANTITIES = {
    "q": ("{name}", "rad", "q{j}", "rad"),
    "qd": ("{name}_dot", "rad_s", "qd{j}", "rad/s"),
    "qdd": ("{name}_ddot", "rad_s2", "qdd{j}", "rad/s^2"),
    "qddd": ("{name}_dddot", "rad_s3", "qddd{j}", "rad/s^3"),
    "tau": ("tau{j}", "Nm", "tau{j}", "N m"),
}
#: Motor-side quantities: field of :class:`MotorSide` -> (column stem, SI unit, unit text).
_MOTOR_QUANTITIES = {
    "angle": ("motor{j}_angle", "rad", "rad"),
    "speed": ("motor{j}_speed", "rad_s", "rad/s"),
    "torque": ("motor{j}_torque", "Nm", "N m"),
}
_METADATA_LINE = re.compile(r"#\s*([A-Za-z_][A-Za-z0-9_]*)\s*:\s*(.*)$")
#: Relative tolerance on ``t_k = k / rate`` (of one period) for a file to count as uniform.
_UNIFORM_TOL = 1e-9


class TrajectoryFileError(InvalidInputError):
    """A trajectory file cannot be read or written; the message names the file, the line or
    column, and what is expected."""


@dataclass(frozen=True, eq=False)  # arrays: compare fields with numpy
class MotorSide:
    r"""Motor-side motion of the five drives, each (N, 5), through the gear ratios :math:`N_j`.

    .. math:: \varphi_j = N_j q_j, \qquad \dot\varphi_j = N_j \dot q_j, \qquad
              \tau_{m,j} = \tau_j / N_j

    (an ideal gear: the joint-side torque :math:`\tau_j` already holds the reflected rotor
    inertia :math:`N_j^2 J_j \ddot q_j`, docs/dynamics.md). ``angle`` (rad) is measured from the
    joint's zero, ``speed`` in rad/s, ``torque`` in N·m.
    """

    angle: np.ndarray
    speed: np.ndarray
    torque: np.ndarray


def motor_side(q, qd, tau, drives: Drives) -> MotorSide:
    """The :class:`MotorSide` of joint motion ``q, qd, tau`` (each (N, 5), SI) for ``drives``."""
    n = np.asarray(drives.gear_ratio, dtype=float)
    return MotorSide(np.asarray(q, dtype=float) * n, np.asarray(qd, dtype=float) * n,
                     np.asarray(tau, dtype=float) / n)


@dataclass(frozen=True, eq=False)  # arrays: compare fields with numpy
class Trajectory:
    """A sampled joint trajectory, N samples, SI units, joints in the order :data:`JOINT_NAMES`.

    Attributes
    ----------
    t : (N,) array
        Times (s), strictly increasing.
    q : (N, 5) array
        Joints (rad).
    qd, qdd, qddd : (N, 5) arrays or None
        Rates (rad/s), accelerations (rad/s²), jerks (rad/s³); None when absent.
    tau : (N, 5) array or None
        Joint-side torques (N·m).
    motor : MotorSide or None
        Motor-side angle, speed and torque.
    metadata : dict
        The file's metadata (``format``, ``generator``, ``design``, ``design_digest``,
        ``rate_hz``, ``limits``, ``command``...), JSON values.
    """

    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray | None = None
    qdd: np.ndarray | None = None
    qddd: np.ndarray | None = None
    tau: np.ndarray | None = None
    motor: MotorSide | None = None
    metadata: dict = field(default_factory=dict)

    def __post_init__(self):
        t = np.asarray(self.t, dtype=float)
        if t.ndim != 1 or t.shape[0] == 0:
            raise InvalidInputError(f"Trajectory.t: expected shape (N,) with N >= 1, got {t.shape}")
        object.__setattr__(self, "t", t)
        for name in _JOINT_QUANTITIES:
            value = getattr(self, name)
            if value is None:
                if name == "q":
                    raise InvalidInputError("Trajectory.q is required")
                continue
            arr = np.asarray(value, dtype=float)
            if arr.shape != (t.shape[0], len(JOINT_NAMES)):
                raise InvalidInputError(f"Trajectory.{name}: expected shape ({t.shape[0]}, 5), "
                                        f"got {arr.shape}")
            object.__setattr__(self, name, arr)

    @classmethod
    def from_samples(cls, samples, *, design: Design | None = None,
                     metadata: dict | None = None) -> Trajectory:
        """The joint quantities of sampled motion (:class:`hybrid5.optim.topp.TrajectorySamples`,
        from ``ToppResult.sample`` or ``MinTimeResult.sample``): ``t, q, qd, qdd``, ``qddd``
        where it has one, ``tau`` unless it is NaN (no dynamics model); ``design`` adds its
        name and digest to the metadata (:func:`design_metadata`)."""
        tau = samples.tau
        if tau is not None and np.isnan(tau).all():
            tau = None
        meta = design_metadata(design) | dict(metadata or {})
        return cls(samples.t, samples.q, samples.qd, samples.qdd, samples.qddd, tau,
                   metadata=meta)

    @property
    def rate(self) -> float | None:
        """Sample rate (Hz) when the samples are uniform, ``t_k = k / rate`` from 0; else None.

        The rate is the metadata's ``rate_hz`` when given, else ``(N - 1) / t[-1]``; uniform
        means every ``|t_k - k / rate|`` within 1e-9 of a period (a file written by this
        module holds the exact ``k / rate``).
        """
        n = self.t.shape[0]
        rate = self.metadata.get("rate_hz")
        if not isinstance(rate, int | float) or isinstance(rate, bool):
            if n < 2 or not self.t[-1] > 0.0:
                return None
            rate = float(f"{(n - 1) / self.t[-1]:.12g}")  # 1000, not 999.9999999999999
        rate = float(rate)
        if not (math.isfinite(rate) and rate > 0.0):
            return None
        ideal = np.arange(n) / rate
        return rate if np.all(np.abs(self.t - ideal) <= _UNIFORM_TOL / rate) else None

    @property
    def duration(self) -> float:
        """Time of the last sample (s)."""
        return float(self.t[-1])


# --- column names --------------------------------------------------------------------------------


def column_names(quantity: str) -> list[str]:
    """The five column names written for a quantity (``"t"`` gives one): ``"q"`` ->
    ``theta1_rad..beta_rad``, ``"tau"`` -> ``tau1_Nm..``, ``"motor.angle"`` ->
    ``motor1_angle_rad..``."""
    if quantity == "t":
        return ["t_s"]
    if quantity.startswith("motor."):
        stem, unit, _ = _MOTOR_QUANTITIES[quantity.removeprefix("motor.")]
        return [f"{stem.format(j=j)}_{unit}" for j in range(1, 6)]
    stem, unit, _, _ = _JOINT_QUANTITIES[quantity]
    return [f"{stem.format(name=n, j=j)}_{unit}" for j, n in enumerate(JOINT_NAMES, start=1)]


@dataclass(frozen=True)
class _Column:
    key: tuple[str, int]  # (quantity, joint index); ("t", 0) for time
    stems: tuple[str, ...]  # accepted names without unit (lower case)
    unit: str
    unit_text: str

    @property
    def name(self) -> str:
        return f"{self.stems[0]}_{self.unit}"


def _columns() -> list[_Column]:
    cols = [_Column(("t", 0), ("t",), "s", "s")]
    for quantity, (stem, unit, old, text) in _JOINT_QUANTITIES.items():
        for j, n in enumerate(JOINT_NAMES):
            cols.append(_Column((quantity, j), (stem.format(name=n, j=j + 1),
                                                old.format(j=j + 1)), unit, text))
    for quantity, (stem, unit, text) in _MOTOR_QUANTITIES.items():
        for j in range(5):
            cols.append(_Column((f"motor.{quantity}", j), (stem.format(j=j + 1),), unit, text))
    return cols


_COLUMNS = _columns()
#: Accepted stem (lower case) -> its column; longest stems first so ``theta1_dot`` wins.
_STEMS = sorted(((s.lower(), c) for c in _COLUMNS for s in c.stems), key=lambda x: -len(x[0]))


def _match(header: str, path: Path) -> _Column | None:
    """The column a header names (None for a column of another kind, which is ignored)."""
    h = header.strip().lower()
    for stem, col in _STEMS:
        if h == stem or h == f"{stem}_{col.unit.lower()}":
            return col
        if h.startswith(f"{stem}_"):
            raise TrajectoryFileError(
                f"{path}: column {header.strip()!r} is not in the unit the format expects: "
                f"expected {col.name!r} ({col.unit_text}, SI); convert the values and rename it")
    return None


# --- reading -------------------------------------------------------------------------------------


def _text(path: Path) -> str:
    data = path.read_bytes()
    if b"\x00" in data:
        raise TrajectoryFileError(f"{path}: binary data (NUL bytes), expected a trajectory CSV "
                                  f"text file")
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as err:
        raise TrajectoryFileError(f"{path}: not UTF-8 text ({err.reason} at byte {err.start}), "
                                  f"expected a trajectory CSV") from None


def _metadata(lines: list[str], path: Path) -> tuple[dict, int]:
    """The leading ``# key: JSON`` lines and the number of lines they take."""
    meta: dict[str, Any] = {}
    k = 0
    for k, line in enumerate(lines):  # after the loop, k counts metadata lines
        stripped = line.strip()
        if not stripped:
            continue
        if not stripped.startswith("#"):
            break
        match = _METADATA_LINE.match(stripped)
        if match is None:
            raise TrajectoryFileError(f"{path} line {k + 1}: metadata line {stripped[:60]!r}: "
                                      f"expected '# key: <JSON value>'")
        key, value = match.groups()
        try:
            meta[key] = json.loads(value)
        except json.JSONDecodeError as err:
            raise TrajectoryFileError(f"{path} line {k + 1}: metadata {key!r} = {value[:60]!r}: "
                                      f"not a JSON value ({err.msg})") from None
    else:
        k = len(lines)
    fmt = meta.get("format", FORMAT)
    if fmt != FORMAT:
        raise TrajectoryFileError(f"{path}: metadata format = {fmt!r}: this version reads "
                                  f"{FORMAT!r}")
    return meta, k


def _parse_column(values: list[str], lines: list[int], header: str, path: Path) -> np.ndarray:
    try:
        out = np.array(values, dtype=float)
    except ValueError:
        out = None
    if out is None or not np.all(np.isfinite(out)):
        for value, line in zip(values, lines, strict=True):
            try:
                number = float(value)
            except ValueError:
                number = None
            if number is None or not math.isfinite(number):
                raise TrajectoryFileError(f"{path} line {line}, column {header!r}: {value!r} is "
                                          f"not a finite number")
    return out


def read_trajectory(path, *, need=("q", "qd", "qdd")) -> Trajectory:
    """Read a trajectory CSV (this format or the former ``t, q1..`` one), checking its units.

    Parameters
    ----------
    path : str or Path
    need : sequence of str
        Quantities that must be present, among ``"q", "qd", "qdd", "qddd", "tau", "motor"``;
        ``t`` and ``q`` always are. Quantities present but not needed are read too.

    Returns
    -------
    Trajectory
        With the file's metadata; columns of other names are ignored.

    Raises
    ------
    TrajectoryFileError
        Naming the file and the line or column: not text, malformed CSV or metadata, a column
        in another unit (``theta1_deg``, ``t_ms``), a missing or repeated column, a value that
        is not a finite number, times not strictly increasing, no data.
    """
    path = Path(path)
    unknown = sorted(set(need) - set(_JOINT_QUANTITIES) - {"t", "motor"})
    if unknown:
        raise InvalidInputError(f"need = {list(need)}: unknown quantity {unknown}; expected "
                                f"{[*_JOINT_QUANTITIES, 'motor']}")
    lines = _text(path).splitlines()
    meta, skip = _metadata(lines, path)
    try:
        reader = csv.reader(io.StringIO("\n".join(lines[skip:])), strict=True)
        table = [(skip + reader.line_num, row) for row in reader if any(f.strip() for f in row)]
    except csv.Error as err:
        raise TrajectoryFileError(f"{path}: malformed CSV: {err}") from None
    if not table:
        raise TrajectoryFileError(f"{path}: no header line; expected one naming "
                                  f"{column_names('t') + column_names('q')}...")
    header_line, header = table[0]
    found: dict[tuple[str, int], int] = {}
    for index, name in enumerate(header):
        col = _match(name, path)
        if col is None:
            continue
        if col.key in found:
            raise TrajectoryFileError(f"{path} line {header_line}: column {col.name!r} given "
                                      f"twice ({header[found[col.key]]!r} and {name!r})")
        found[col.key] = index
    rows = table[1:]
    if not rows:
        raise TrajectoryFileError(f"{path}: no data line after the header (line {header_line})")
    for line, row in rows:
        if len(row) != len(header):
            raise TrajectoryFileError(f"{path} line {line}: {len(row)} field(s), the header "
                                      f"(line {header_line}) has {len(header)}")
    numbers = [line for line, _ in rows]

    def column(key) -> np.ndarray:
        index = found[key]
        return _parse_column([row[index].strip() for _, row in rows], numbers,
                             header[index].strip(), path)

    def quantity(name: str, stems: list[str], required: bool) -> np.ndarray | None:
        keys = [(name, j) for j in range(5)]
        present = [k in found for k in keys]
        if not any(present) and not required:
            return None
        if not all(present):
            missing = [s for s, p in zip(stems, present, strict=True) if not p]
            raise TrajectoryFileError(
                f"{path} line {header_line}: missing column(s) {missing}"
                f"{' (needed)' if required else ' (the others of the group are given)'}; the "
                f"header is {[h.strip() for h in header]}; expected {stems} (or the former "
                f"names, docs/trajectory-files.md)")
        return np.column_stack([column(k) for k in keys])

    if ("t", 0) not in found:
        raise TrajectoryFileError(f"{path} line {header_line}: missing column 't_s' (time, s); "
                                  f"the header is {[h.strip() for h in header]}")
    t = column(("t", 0))
    steps = np.diff(t)
    if np.any(steps <= 0.0):
        k = int(np.argmax(steps <= 0.0))
        raise TrajectoryFileError(f"{path} line {numbers[k + 1]}: t_s = {float(t[k + 1])!r} after "
                                  f"{float(t[k])!r}: times must be strictly increasing")
    values = {q: quantity(q, column_names(q), q == "q" or q in need) for q in _JOINT_QUANTITIES}
    motor = [quantity(f"motor.{m}", column_names(f"motor.{m}"), "motor" in need)
             for m in _MOTOR_QUANTITIES]
    if any(m is not None for m in motor) and not all(m is not None for m in motor):
        given = [m for m, v in zip(_MOTOR_QUANTITIES, motor, strict=True) if v is not None]
        raise TrajectoryFileError(f"{path} line {header_line}: motor columns {given} given "
                                  f"without the others; expected angle, speed and torque")
    traj = Trajectory(t, **values, motor=MotorSide(*motor) if motor[0] is not None else None,
                      metadata=meta)
    if "rate_hz" in meta and traj.rate is None:
        raise TrajectoryFileError(f"{path}: metadata rate_hz = {meta['rate_hz']!r} but the times "
                                  f"are not k / rate_hz (t from {float(t[0])!r} to {float(t[-1])!r}, "
                                  f"{t.shape[0]} samples)")
    return traj


# --- writing -------------------------------------------------------------------------------------


def generator() -> str:
    """``"hybrid5 <version>"`` of the installed package."""
    try:
        return f"hybrid5 {_pkg_metadata.version('hybrid5')}"
    except _pkg_metadata.PackageNotFoundError:
        return "hybrid5 (not installed)"


def _metadata_lines(meta: dict) -> list[str]:
    order = [k for k in METADATA_KEYS if k in meta] + sorted(set(meta) - set(METADATA_KEYS))
    out = []
    for key in order:
        if not re.fullmatch(r"[A-Za-z_][A-Za-z0-9_]*", str(key)):
            raise InvalidInputError(f"metadata key {key!r}: expected letters, digits and _")
        out.append(f"# {key}: {files.json_text(meta[key], indent=None).strip()}")
    return out


def design_metadata(design: Design | None) -> dict:
    """The metadata ``design`` (name) and ``design_digest`` (:attr:`Design.digest`) of a design;
    empty for None."""
    return {} if design is None else {"design": design.name, "design_digest": design.digest}


def write_trajectory(path, trajectory: Trajectory, *, design: Design | None = None,
                     motor: bool = False, metadata: dict | None = None,
                     extra: dict[str, Any] | None = None) -> Path:
    """Write ``trajectory`` to ``path`` in this format, atomically; return the path.

    Parameters
    ----------
    path : str or Path
        The target; its folder must exist. On any error it is left as it was.
    trajectory : Trajectory
        Every quantity it holds is written (``repr`` floats: read back bit for bit).
    design : Design, optional
        Adds the metadata ``design`` (name) and ``design_digest`` (:attr:`Design.digest`).
    motor : bool
        Add the motor-side columns (:func:`motor_side`, through ``design.drives``); needs
        ``design``, ``qd`` and ``tau``.
    metadata : dict, optional
        More metadata (``limits``, ``command``...), JSON values; overrides the trajectory's.
        ``format``, ``generator`` and ``rate_hz`` (when uniform) are always set.
    extra : dict of name -> (N,) array, optional
        More columns after the trajectory's (e.g. the tool tip ``x_m, y_m, z_m`` of a
        simulation), in their order; readers ignore them. A name must not be a trajectory
        column.

    Raises
    ------
    InvalidInputError
        A non-finite value, motor columns without a design or torques, a bad metadata key.
    """
    traj = trajectory
    if motor:
        if design is None or traj.qd is None or traj.tau is None:
            raise InvalidInputError("motor columns need a design (its gear ratios) and a "
                                    "trajectory with qd and tau")
        traj = replace(traj, motor=motor_side(traj.q, traj.qd, traj.tau, design.drives))
    meta = dict(traj.metadata)
    meta.update({"format": FORMAT, "generator": generator()})
    meta.update(design_metadata(design))
    meta.pop("rate_hz", None)
    meta.update(metadata or {})
    rate = replace(traj, metadata=meta).rate
    meta.pop("rate_hz", None)
    if rate is not None:
        meta["rate_hz"] = rate
    header = column_names("t")
    blocks = [traj.t[:, None]]
    for name in _JOINT_QUANTITIES:
        if getattr(traj, name) is not None:
            header += column_names(name)
            blocks.append(getattr(traj, name))
    if traj.motor is not None:
        for f in fields(MotorSide):
            header += column_names(f"motor.{f.name}")
            blocks.append(np.asarray(getattr(traj.motor, f.name), dtype=float))
    for name, values in (extra or {}).items():
        column = np.asarray(values, dtype=float)
        if name in header or column.shape != traj.t.shape:
            raise InvalidInputError(f"{path}: extra column {name!r} of shape {column.shape}: "
                                    f"expected a new name and shape {traj.t.shape}")
        header.append(name)
        blocks.append(column[:, None])
    data = np.hstack(blocks)
    if not np.all(np.isfinite(data)):
        r, c = np.argwhere(~np.isfinite(data))[0]
        raise InvalidInputError(f"{path}: sample {r}, column {header[c]!r} = {float(data[r, c])!r}: "
                                f"every value written must be finite")
    buffer = io.StringIO()
    buffer.write("".join(f"{line}\n" for line in _metadata_lines(meta)))
    writer = csv.writer(buffer, lineterminator="\n")
    writer.writerow(header)
    writer.writerows([repr(v) for v in row] for row in data.tolist())
    return files.write_text(path, buffer.getvalue())
