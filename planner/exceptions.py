"""Errors of the planner package."""

from __future__ import annotations


class PlannerError(Exception):
    """Base class of every error raised by :mod:`planner`."""


class PlanFileError(PlannerError, ValueError):
    """A plan file is malformed: names the file and the key."""

    def __init__(self, message: str, *, path: str | None = None):
        self.path = path
        super().__init__(f"{path}: {message}" if path else message)


class SettingsError(PlannerError, ValueError):
    """A :class:`planner.PlannerSettings` value is out of its range: names the setting."""


class UnknownBackend(PlannerError, KeyError):
    """No equilibrium backend of that name; lists the available ones."""

    def __init__(self, name: str, available: list[str]):
        self.name, self.available = name, available
        super().__init__(f"unknown equilibrium backend {name!r}; available: "
                         f"{', '.join(available)}")

    def __str__(self) -> str:
        return self.args[0]


class RaceError(PlannerError):
    """Parallel searches (:mod:`planner.racing`) could not be started: ``os.fork`` is
    unavailable or failed."""
