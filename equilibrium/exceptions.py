"""Errors raised by the equilibrium package.

Every error carries the offending value so that a caller (or the command line) can say what to
fix. Expected outcomes of the algorithms — an empty, degenerate or unbounded support region —
are *not* errors: they are statuses on result objects (see :class:`equilibrium.RegionStatus`).
"""

from __future__ import annotations


class EquilibriumError(Exception):
    """Base class of every error raised by :mod:`equilibrium`."""


class InvalidContact(EquilibriumError, ValueError):
    """A contact's data is not usable (non-finite, zero normal, negative friction, ...)."""

    def __init__(self, message: str, *, field: str | None = None, value: object = None):
        super().__init__(message)
        self.field = field
        self.value = value


class InvalidStance(EquilibriumError, ValueError):
    """A stance's data is not usable (no contacts, non-positive mass, tilted gravity, ...)."""

    def __init__(self, message: str, *, field: str | None = None, value: object = None):
        super().__init__(message)
        self.field = field
        self.value = value


class StanceFileError(EquilibriumError, ValueError):
    """A stance file cannot be read: malformed JSON, a missing or unknown field, a bad value."""

    def __init__(self, message: str, *, path: str | None = None):
        super().__init__(f"{path}: {message}" if path else message)
        self.path = path


class InvalidQuery(EquilibriumError, ValueError):
    """A query point is not a finite 2-vector (or a batch is not a finite k×2 array)."""

    def __init__(self, message: str, *, value: object = None):
        super().__init__(message)
        self.value = value


class InvalidParameter(EquilibriumError, ValueError):
    """An algorithm parameter (ε, bounding box, number of pyramid sides, ...) is out of range."""

    def __init__(self, name: str, value: object, requirement: str):
        super().__init__(f"{name} must be {requirement}, got {value!r}")
        self.name = name
        self.value = value
        self.requirement = requirement


class NotAPolygon(EquilibriumError, ValueError):
    """Extremal points that do not span a polygon with non-empty interior (internal: the region
    is then degenerate, a segment or a point)."""

    def __init__(self, distinct_points: int):
        super().__init__(f"support points do not span a polygon ({distinct_points} distinct)")
        self.distinct_points = distinct_points


class SolverError(EquilibriumError, RuntimeError):
    """Clarabel ended with a status the algorithms cannot interpret (e.g. a numerical error)."""

    def __init__(self, message: str, *, status: str | None = None):
        super().__init__(message)
        self.status = status


class CacheFileError(EquilibriumError, ValueError):
    """A saved TEST-SAMPLE cache is corrupt, of an unknown format, or of another stance."""

    def __init__(self, message: str, *, path: str | None = None):
        super().__init__(f"{path}: {message}" if path else message)
        self.path = path
