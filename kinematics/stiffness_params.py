"""The design file's optional ``[stiffness]`` table: the elastic parameters of the structure.

Every key is optional and falls back to its documented default (:data:`DEFAULTS`); unknown keys
are refused. A value must be a number > 0; ``inf`` (TOML ``inf``) makes that element rigid.
The model that uses them is :mod:`.stiffness`.

========================  ==========  ================================================================
key                       unit        meaning (default)
========================  ==========  ================================================================
``drive``                 N·m/rad     torsional stiffness of each gear/drive, joint side, joint order
                                      ``theta1..3, alpha, beta`` (3e4 for the arms, about 9 N·m/arcmin,
                                      a size-100 planetary gear; 5e3 for the wrist)
``arm_bending``           N·m²        bending stiffness ``EI`` of a drive arm in its own plane (3e3: a
                                      carbon tube 40 x 2 mm, E = 70 GPa)
``arm_lateral_bending``   N·m²        bending stiffness ``EI`` of a drive arm out of its plane (3e3)
``forearm_axial``         N           axial stiffness ``EA`` of one forearm rod; a parallelogram has
                                      two (6.8e6: carbon tube 16 x 1.5 mm, E = 100 GPa)
``ball_joint``            N/m         stiffness of one ball joint along its rod (2e6: spring-held
                                      ball cups); each rod has one at each end
========================  ==========  ================================================================

The defaults are assumptions of the hybrid5 developers (typical catalogue values), not measured
data of any robot.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np

from .errors import DesignError, check_table

N_DRIVES = 5

#: Default values of every key (SI units, see the module table).
DEFAULTS: dict[str, Any] = {
    "drive": (3.0e4, 3.0e4, 3.0e4, 5.0e3, 5.0e3),
    "arm_bending": 3.0e3,
    "arm_lateral_bending": 3.0e3,
    "forearm_axial": 6.8e6,
    "ball_joint": 2.0e6,
}


def _stiffness_value(key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float):
        raise DesignError(f"[stiffness] {key} = {value!r}: expected a number")
    value = float(value)
    if math.isnan(value) or not value > 0:
        raise DesignError(f"[stiffness] {key} = {value!r}: must be > 0 (inf for rigid)")
    return value


@dataclass(frozen=True)
class StiffnessParameters:
    """Elastic parameters of a design (the ``[stiffness]`` table); see the module table.

    Attributes
    ----------
    drive : (5,) array
        Gear/drive torsional stiffness per joint (N·m/rad), joint side.
    arm_bending, arm_lateral_bending : float
        Drive-arm bending stiffness ``EI`` in and out of the arm's plane (N·m²).
    forearm_axial : float
        ``EA`` of one forearm rod (N).
    ball_joint : float
        Stiffness of one ball joint along its rod (N/m).
    """

    table: ClassVar[str] = "stiffness"
    drive: np.ndarray
    arm_bending: float
    arm_lateral_bending: float
    forearm_axial: float
    ball_joint: float

    @classmethod
    def from_dict(cls, data: Any) -> StiffnessParameters:
        """Validate a ``[stiffness]`` table; missing keys take :data:`DEFAULTS`."""
        check_table(data, DEFAULTS, "[stiffness]", error=DesignError)
        values = {**DEFAULTS, **data}
        drive = values.pop("drive")
        if not isinstance(drive, list | tuple | np.ndarray) or len(drive) != N_DRIVES:
            raise DesignError(f"[stiffness] drive = {drive!r}: expected a list of {N_DRIVES} "
                              f"numbers (theta1, theta2, theta3, alpha, beta)")
        arr = np.array([_stiffness_value(f"drive[{j}]", v) for j, v in enumerate(drive)])
        arr.setflags(write=False)
        return cls(drive=arr, **{k: _stiffness_value(k, v) for k, v in values.items()})

    @classmethod
    def default(cls) -> StiffnessParameters:
        """The documented defaults."""
        return cls.from_dict({})

    def to_dict(self) -> dict[str, Any]:
        """The table as :meth:`from_dict` reads it (the drive as a list)."""
        return {"drive": [float(v) for v in self.drive],
                **{k: float(getattr(self, k)) for k in DEFAULTS if k != "drive"}}

    def replace(self, **values: Any) -> StiffnessParameters:
        """A copy with some values replaced, validated."""
        return StiffnessParameters.from_dict({**self.to_dict(), **values})

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, StiffnessParameters):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # holds an array
