"""Errors of the robots package, each carrying what the user has to fix."""

from __future__ import annotations

from collections.abc import Iterable

from equilibrium import SolverError


class RobotError(Exception):
    """Base class of every error raised by :mod:`robots`."""


class UnknownRobot(RobotError, KeyError):
    """No robot of that name; ``available`` lists the names that exist."""

    def __init__(self, name: str, available: Iterable[str]):
        self.name = name
        self.available = sorted(available)
        super().__init__(f"unknown robot {name!r}; available: {', '.join(self.available)}")

    def __str__(self) -> str:
        return self.args[0]


class UnknownLimb(RobotError, KeyError):
    """No limb of that name on this robot."""

    def __init__(self, robot: str, limb: str, available: Iterable[str]):
        self.robot, self.limb, self.available = robot, limb, sorted(available)
        super().__init__(f"robot {robot!r} has no limb {limb!r}; limbs: "
                         f"{', '.join(self.available)}")

    def __str__(self) -> str:
        return self.args[0]


class UnknownHold(RobotError, IndexError):
    """No hold with that index (or name) in the terrain."""

    def __init__(self, hold: object, count: int):
        self.hold, self.count = hold, count
        super().__init__(f"no hold {hold!r}: the terrain has {count} holds "
                         f"(indices 0..{count - 1})")

    def __str__(self) -> str:
        return self.args[0]


class ModelDataError(RobotError, FileNotFoundError):
    """The robot description files (example-robot-data, our URDFs) cannot be found or read."""


class ScenarioError(RobotError, ValueError):
    """A scenario file is malformed: names the file and the field."""

    def __init__(self, message: str, *, path: str | None = None, field: str | None = None):
        self.path, self.field = path, field
        where = f"{path}: " if path else ""
        what = f"{field}: " if field else ""
        super().__init__(f"{where}{what}{message}")


class RobotFileError(RobotError, ValueError):
    """A robot file is malformed: names the file and the field."""

    def __init__(self, message: str, *, path: str | None = None, field: str | None = None):
        self.path, self.field = path, field
        where = f"{path}: " if path else ""
        what = f"{field}: " if field else ""
        super().__init__(f"{where}{what}{message}")


class NoFeasibleConfiguration(RobotError, RuntimeError):
    """No configuration satisfying a stance's constraints was found (says which failed)."""

    def __init__(self, message: str, *, reason: str = ""):
        self.reason = reason
        super().__init__(message)


class InvalidConfiguration(RobotError, ValueError):
    """A configuration vector has the wrong size or non-finite entries."""


class TerrainError(RobotError, ValueError):
    """A hold or an obstacle is malformed (a bad patch, a non-finite yaw, a bad box size).

    Attributes:
        field: the offending attribute (``"patch"``, ``"yaw"``, ``"size"``, ...).
        value: its value as given.
    """

    def __init__(self, message: str, *, field: str | None = None, value: object = None):
        self.field, self.value = field, value
        super().__init__(message)


class ContactDoesNotFit(RobotError, ValueError):
    """A surface contact's corners do not lie inside its hold's patch (a sole too large for a
    stair tread, say).

    Attributes:
        limb: the limb.
        hold: the hold (index or name).
    """

    def __init__(self, limb: str, hold: object, message: str = ""):
        self.limb, self.hold = limb, hold
        super().__init__(message or f"the contact of {limb} does not fit in the patch of hold "
                                    f"{hold!r}")


class TorqueLimitError(RobotError, ValueError):
    """Joint-torque limits that cannot be used: a joint without a positive finite limit (the
    URDF's effort missing or 0), a negative or non-finite value, an unknown joint.

    Attributes:
        joint: the offending joint (``None`` when the problem is not one joint's).
        value: its value as given (N·m), if any.
    """

    def __init__(self, message: str, *, joint: str | None = None, value: object = None):
        self.joint, self.value = joint, value
        super().__init__(message)


class TorqueSolverError(RobotError, SolverError):
    """Clarabel ended the torque-limited equilibrium SOCP with a status that says nothing about
    feasibility (maximum iterations with a large residual, a numerical error), even after a
    fresh solve: a failure, never an "infeasible" answer.

    Attributes:
        status: Clarabel's status, as text.
    """

    def __init__(self, message: str, *, status: str | None = None):
        SolverError.__init__(self, message, status=status)
