"""A stance: fixed frictional point contacts, a mass and gravity (paper, Section II).

Stance files are JSON::

    {"mass": m, "gravity": [0, 0, -9.81],            # gravity optional
     "contacts": [{"position": [x, y, z], "normal": [nx, ny, nz], "friction": mu,
                   "max_normal_force": F}, ...]}       # max_normal_force optional
"""

from __future__ import annotations

import hashlib
import json
import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from .contact import Contact, Vector3
from .exceptions import InvalidContact, InvalidStance, StanceFileError
from .tolerances import GRAVITY_ALIGNMENT

STANDARD_GRAVITY: Vector3 = (0.0, 0.0, -9.81)
"""Default gravity vector (m/s²)."""

_STANCE_KEYS = {"mass", "gravity", "contacts"}
_CONTACT_KEYS = {"position", "normal", "friction", "max_normal_force"}
_REQUIRED_CONTACT_KEYS = ("position", "normal", "friction")


@dataclass(frozen=True)
class Stance:
    """Fixed contacts of a robot of mass m under gravity g = −|g| e3.

    Attributes:
        contacts: the contacts (at least one).
        mass: total mass m (kg), positive.
        gravity: gravity vector g (m/s²); it must point along −z, since the support region is
            the set of CM positions in the horizontal plane (paper, y = P c).
    """

    contacts: tuple[Contact, ...]
    mass: float
    gravity: Vector3 = STANDARD_GRAVITY

    def __post_init__(self) -> None:
        contacts = tuple(self.contacts)
        if not contacts:
            raise InvalidStance("a stance needs at least one contact", field="contacts",
                                value=self.contacts)
        for i, c in enumerate(contacts):
            if not isinstance(c, Contact):
                raise InvalidStance(f"contact {i} is not a Contact: {c!r}", field="contacts",
                                    value=c)
        if isinstance(self.mass, bool) or not isinstance(self.mass, (int, float, np.number)):
            raise InvalidStance(f"mass must be a number, got {self.mass!r}", field="mass",
                                value=self.mass)
        mass = float(self.mass)
        if not math.isfinite(mass) or mass <= 0.0:
            raise InvalidStance(f"mass must be positive and finite, got {self.mass!r}",
                                field="mass", value=self.mass)
        try:
            gx, gy, gz = (float(v) for v in self.gravity)
        except (TypeError, ValueError):
            raise InvalidStance(f"gravity must be 3 numbers, got {self.gravity!r}",
                                field="gravity", value=self.gravity) from None
        gnorm = math.sqrt(gx * gx + gy * gy + gz * gz)
        if not math.isfinite(gnorm) or gnorm == 0.0:
            raise InvalidStance(f"gravity must be finite and non-zero, got {self.gravity!r}",
                                field="gravity", value=self.gravity)
        if gz >= 0.0 or math.hypot(gx, gy) > GRAVITY_ALIGNMENT * gnorm:
            raise InvalidStance(
                f"gravity must point along -z (the support region lies in the horizontal "
                f"plane), got {list(self.gravity)!r}", field="gravity", value=self.gravity)
        object.__setattr__(self, "contacts", contacts)
        object.__setattr__(self, "mass", mass)
        object.__setattr__(self, "gravity", (0.0, 0.0, gz))

    # ----------------------------------------------------------------- derived quantities
    @property
    def n_contacts(self) -> int:
        """Number of contacts n."""
        return len(self.contacts)

    @property
    def weight(self) -> float:
        """m|g| (N): the force unit in which the solver works."""
        return self.mass * abs(self.gravity[2])

    @property
    def positions(self) -> np.ndarray:
        """Contact positions r_i as an n×3 array (m)."""
        return np.array([c.position for c in self.contacts])

    @property
    def normals(self) -> np.ndarray:
        """Unit normals ν_i as an n×3 array."""
        return np.array([c.normal for c in self.contacts])

    @property
    def frictions(self) -> np.ndarray:
        """Friction coefficients μ_i as an array of n."""
        return np.array([c.friction for c in self.contacts])

    @property
    def centroid(self) -> np.ndarray:
        """Mean contact position (m): the origin of the solver's normalised coordinates."""
        return self.positions.mean(axis=0)

    @property
    def length_scale(self) -> float:
        """Largest distance of a contact from the centroid (m), or 1 m for a single point.

        The solver divides lengths by it, so that millimetre and 100 m stances are equally well
        conditioned; relative tolerances are multiplied by it.
        """
        spread = float(np.max(np.linalg.norm(self.positions - self.centroid, axis=1)))
        return spread if spread > 0.0 else 1.0

    def fingerprint(self) -> str:
        """SHA-256 of the stance's canonical JSON: identifies the stance of a saved cache."""
        text = json.dumps(self.to_dict(), sort_keys=True, separators=(",", ":"))
        return hashlib.sha256(text.encode()).hexdigest()

    def socp_data(self):  # -> EquilibriumSOCP (import cycle avoided)
        """The data A1, A2, t, B, u of the paper's eq. (6) for this stance (physical units)."""
        from .socp_data import EquilibriumSOCP

        return EquilibriumSOCP.from_stance(self)

    def without(self, index: int) -> Stance:
        """The stance with contact ``index`` removed."""
        if not 0 <= index < self.n_contacts:
            raise InvalidStance(f"no contact {index} in a stance of {self.n_contacts}",
                                field="contacts", value=index)
        rest = self.contacts[:index] + self.contacts[index + 1:]
        return Stance(rest, self.mass, self.gravity)

    # ----------------------------------------------------------------- files
    def to_dict(self) -> dict[str, Any]:
        """The stance-file form of this stance."""
        return {"mass": self.mass, "gravity": list(self.gravity),
                "contacts": [c.to_dict() for c in self.contacts]}

    @classmethod
    def from_dict(cls, data: Mapping[str, Any], *, source: str | None = None) -> Stance:
        """Build a stance from the stance-file form, naming the bad field on error."""
        if not isinstance(data, Mapping):
            raise StanceFileError("a stance must be a JSON object", path=source)
        unknown = sorted(set(data) - _STANCE_KEYS)
        if unknown:
            raise StanceFileError(f"unknown field {unknown[0]!r} (expected one of "
                                  f"{sorted(_STANCE_KEYS)})", path=source)
        for key in ("mass", "contacts"):
            if key not in data:
                raise StanceFileError(f"missing field {key!r}", path=source)
        raw_contacts = data["contacts"]
        if not isinstance(raw_contacts, list):
            raise StanceFileError("'contacts' must be a list", path=source)
        if not raw_contacts:
            raise StanceFileError("'contacts' is empty: a stance needs at least one contact",
                                  path=source)
        contacts = []
        for i, raw in enumerate(raw_contacts):
            if not isinstance(raw, Mapping):
                raise StanceFileError(f"contacts[{i}] must be an object", path=source)
            unknown = sorted(set(raw) - _CONTACT_KEYS)
            if unknown:
                raise StanceFileError(f"contacts[{i}]: unknown field {unknown[0]!r} (expected "
                                      f"one of {sorted(_CONTACT_KEYS)})", path=source)
            for key in _REQUIRED_CONTACT_KEYS:
                if key not in raw:
                    raise StanceFileError(f"contacts[{i}]: missing field {key!r}", path=source)
            try:
                contacts.append(Contact(raw["position"], raw["normal"], raw["friction"],
                                        raw.get("max_normal_force")))
            except InvalidContact as exn:
                raise StanceFileError(f"contacts[{i}]: {exn}", path=source) from exn
        try:
            gravity = data.get("gravity", STANDARD_GRAVITY)
            if not isinstance(gravity, (list, tuple)) or len(gravity) != 3 or any(
                isinstance(g, bool) or not isinstance(g, (int, float)) for g in gravity
            ):
                raise InvalidStance(f"gravity must be a list of 3 numbers, got {gravity!r}",
                                    field="gravity", value=gravity)
            return cls(tuple(contacts), data["mass"], tuple(gravity))
        except InvalidStance as exn:
            raise StanceFileError(str(exn), path=source) from exn

    @classmethod
    def load(cls, path: str | Path) -> Stance:
        """Read a stance file (JSON); raises :class:`StanceFileError` with the path."""
        path = Path(path)
        try:
            text = path.read_text()
        except OSError as exn:
            raise StanceFileError(f"cannot read: {exn.strerror or exn}", path=str(path)) from exn
        try:
            data = json.loads(text, parse_constant=_reject_constant)
        except json.JSONDecodeError as exn:
            raise StanceFileError(f"malformed JSON at line {exn.lineno} column {exn.colno}: "
                                  f"{exn.msg}", path=str(path)) from exn
        except _NonFiniteConstant as exn:
            raise StanceFileError(str(exn), path=str(path)) from exn
        except ValueError as exn:  # json.loads: e.g. an integer literal over Python's limit
            raise StanceFileError(f"unreadable number: {exn}", path=str(path)) from exn
        return cls.from_dict(data, source=str(path))

    def save(self, path: str | Path) -> None:
        """Write this stance as a stance file."""
        Path(path).write_text(json.dumps(self.to_dict(), indent=1) + "\n")

    @classmethod
    def make(cls, contacts: Iterable[Contact], mass: float,
             gravity: Iterable[float] = STANDARD_GRAVITY) -> Stance:
        """Build a stance from any iterables."""
        return cls(tuple(contacts), mass, tuple(gravity))  # type: ignore[arg-type]


class _NonFiniteConstant(ValueError):
    """NaN, Infinity or -Infinity in a stance file."""


def _reject_constant(name: str) -> float:
    raise _NonFiniteConstant(f"non-finite number {name} is not allowed")
