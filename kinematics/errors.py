"""The toolkit's exception hierarchy.

Every error a user can provoke with bad input derives from :class:`Hybrid5Error` and from
``ValueError``, and its message names the offending value, the key or axis, and the limit.
"""

from __future__ import annotations

import math


class Hybrid5Error(Exception):
    """Base class of every error raised on purpose by hybrid5."""


class InvalidInputError(Hybrid5Error, ValueError):
    """An argument has the wrong shape, is not finite or is outside its documented domain."""


class DesignError(Hybrid5Error, ValueError):
    """A design file or dictionary is malformed: unknown or missing key, value out of range."""


class UnreachablePoseError(Hybrid5Error, ValueError):
    """A pose or joint vector lies outside the workspace.

    Attributes
    ----------
    row : int
        Index of the first failing row of the batch (0 for a single pose).
    arm : int
        Arm number 1..3 that fails, or 0 when the wrist (swing range) fails.
    reason : Reason
        The failing condition.
    excess : float
        By how much the condition fails, in the condition's unit (rad for angle limits,
        dimensionless for the assembly condition).
    """

    def __init__(self, message: str, *, row: int, arm: int, reason, excess: float):
        super().__init__(message)
        self.row = row
        self.arm = arm
        self.reason = reason
        self.excess = excess


def check_table(data, allowed, where: str, *, required=(), error=InvalidInputError) -> dict:
    """``data`` if it is a table (dict) whose keys are among ``allowed`` and include every key of
    ``required``; else ``error`` saying which keys are unknown or missing.

    ``where`` starts each message: ``"[drives]"`` or ``"file.toml:"``.
    """
    if not isinstance(data, dict):
        raise error(f"{where} must be a table, got {type(data).__name__}")
    allowed = list(allowed)
    unknown = sorted(set(data) - set(allowed))
    if unknown:
        raise error(f"{where} unknown key(s) {unknown}; allowed keys are {allowed}")
    missing = [k for k in required if k not in data]
    if missing:
        raise error(f"{where} missing key(s) {missing}")
    return data


def finite_float(value, what: str) -> float:
    """``value`` as a finite float; else :class:`InvalidInputError` naming ``what`` and the value.

    A bool or a string is not a number here (``float(True)`` and ``float("1")`` would pass).
    """
    if isinstance(value, bool | str):
        raise InvalidInputError(f"{what} = {value!r}: not a number")
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise InvalidInputError(f"{what} = {value!r}: not a number") from None
    if not math.isfinite(v):
        raise InvalidInputError(f"{what} = {value!r}: must be finite")
    return v
