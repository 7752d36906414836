"""A frictional point contact (paper, Section II: r_i, ν_i, μ_i)."""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .exceptions import InvalidContact

Vector3 = tuple[float, float, float]

_UNIT_TOLERANCE = 4e-16
"""A normal whose length is within this of 1 (a few ulps) is kept as given."""


def _vector3(name: str, value: object) -> Vector3:
    try:
        items = list(value)  # type: ignore[call-overload]
    except TypeError:
        raise InvalidContact(f"{name} must be a list of 3 numbers, got {value!r}",
                             field=name, value=value) from None
    if len(items) != 3:
        raise InvalidContact(f"{name} must have 3 components, got {len(items)}",
                             field=name, value=value)
    out = []
    for item in items:
        if isinstance(item, bool) or not isinstance(item, (int, float, np.integer, np.floating)):
            raise InvalidContact(f"{name} must hold numbers, got {item!r}", field=name, value=value)
        f = float(item)
        if not math.isfinite(f):
            raise InvalidContact(f"{name} must be finite, got {item!r}", field=name, value=value)
        out.append(f)
    return (out[0], out[1], out[2])


def _scalar(name: str, value: object) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise InvalidContact(f"{name} must be a number, got {value!r}", field=name, value=value)
    f = float(value)
    if not math.isfinite(f):
        raise InvalidContact(f"{name} must be finite, got {value!r}", field=name, value=value)
    return f


@dataclass(frozen=True)
class Contact:
    """A frictional point contact on the terrain.

    Attributes:
        position: contact point r_i (m), world frame.
        normal: outward unit normal ν_i of the terrain (normalised on input; a zero normal is
            rejected).
        friction: static Coulomb friction coefficient μ_i ≥ 0 (dimensionless); the reaction
            force x_i must satisfy ‖(I − ν_i ν_iᵀ) x_i‖ ≤ μ_i ν_iᵀ x_i (paper, eq. 3).
        max_normal_force: optional upper bound on the normal force ν_iᵀ x_i (N); ``None`` means
            unlimited.
    """

    position: Vector3
    normal: Vector3
    friction: float
    max_normal_force: float | None = None

    def __post_init__(self) -> None:
        position = _vector3("position", self.position)
        normal = _vector3("normal", self.normal)
        norm = math.sqrt(sum(c * c for c in normal))
        if norm == 0.0 or not math.isfinite(norm) or norm < 1e-300:
            raise InvalidContact(f"normal must be non-zero, got {list(self.normal)!r}",
                                 field="normal", value=self.normal)
        if abs(norm - 1.0) > _UNIT_TOLERANCE:  # keeps normalisation idempotent
            normal = (normal[0] / norm, normal[1] / norm, normal[2] / norm)
        friction = _scalar("friction", self.friction)
        if friction < 0.0:
            raise InvalidContact(f"friction must be non-negative, got {friction!r}",
                                 field="friction", value=self.friction)
        fmax = self.max_normal_force
        if fmax is not None:
            fmax = _scalar("max_normal_force", fmax)
            if fmax < 0.0:
                raise InvalidContact(f"max_normal_force must be non-negative, got {fmax!r}",
                                     field="max_normal_force", value=self.max_normal_force)
        object.__setattr__(self, "position", position)
        object.__setattr__(self, "normal", normal)
        object.__setattr__(self, "friction", friction)
        object.__setattr__(self, "max_normal_force", fmax)

    @property
    def r(self) -> np.ndarray:
        """Contact position as a numpy array (m)."""
        return np.array(self.position)

    @property
    def nu(self) -> np.ndarray:
        """Unit normal as a numpy array."""
        return np.array(self.normal)

    def tangent_basis(self) -> tuple[np.ndarray, np.ndarray]:
        """Two unit tangents (t1, t2) with (t1, t2, ν) a right-handed orthonormal frame."""
        nu = self.nu
        axis = np.zeros(3)
        axis[int(np.argmin(np.abs(nu)))] = 1.0
        t1 = np.cross(nu, axis)
        t1 /= np.linalg.norm(t1)
        t2 = np.cross(nu, t1)
        return t1, t2

    def to_dict(self) -> dict[str, object]:
        """The stance-file form of this contact."""
        d: dict[str, object] = {
            "position": list(self.position),
            "normal": list(self.normal),
            "friction": self.friction,
        }
        if self.max_normal_force is not None:
            d["max_normal_force"] = self.max_normal_force
        return d

    @classmethod
    def make(cls, position: Sequence[float], normal: Sequence[float], friction: float,
             max_normal_force: float | None = None) -> Contact:
        """Build a contact from any sequences (lists, arrays)."""
        return cls(tuple(position), tuple(normal), friction, max_normal_force)  # type: ignore[arg-type]
