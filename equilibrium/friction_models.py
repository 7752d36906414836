"""Friction models: the exact second-order cone of eq. (3), or a polyhedral approximation.

The linearised support region of the paper's comparisons (Section I-E, Fig. 6) replaces each
friction cone by an inscribed k-sided pyramid; a circumscribed pyramid gives an outer bound.
"""

from __future__ import annotations

from dataclasses import dataclass

from .exceptions import InvalidParameter


@dataclass(frozen=True)
class FrictionCone:
    """The exact Coulomb cone ‖(I − ννᵀ) x‖ ≤ μ νᵀ x (paper, eq. 3)."""

    name: str = "cone"


@dataclass(frozen=True)
class FrictionPyramid:
    """A k-sided pyramid approximating the friction cone.

    Attributes:
        sides: number of faces k ≥ 3.
        inscribed: ``True`` for the pyramid whose edges lie on the cone (inside it: the
            linearised region is then a subset of the exact one), ``False`` for the pyramid
            whose faces are tangent to the cone (it contains the cone: an outer bound).
    """

    sides: int = 6
    inscribed: bool = True

    def __post_init__(self) -> None:
        if isinstance(self.sides, bool) or not isinstance(self.sides, int) or self.sides < 3:
            raise InvalidParameter("sides", self.sides, "an integer >= 3")

    @property
    def name(self) -> str:
        """A short label, e.g. ``pyramid6`` or ``pyramid6-outer``."""
        return f"pyramid{self.sides}" + ("" if self.inscribed else "-outer")


FrictionModel = FrictionCone | FrictionPyramid
