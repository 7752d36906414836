"""The verification report: a counter and the worst value per kind of violation."""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from robots.physical_rules import (
    CONTACT_TOLERANCE,
    FEATURE_RADIUS,
    LIMIT_TOLERANCE,
    MARGIN_RELATIVE_TOLERANCE,
    MAX_CONFIGURATION_STEP,
    PENETRATION_TOLERANCE,
    SOLE_TILT_TOLERANCE,
    SURFACE_TOLERANCE,
)

MASS_RELATIVE_TOLERANCE: float = 1e-6
"""Largest relative difference (dimensionless) between the plan's mass and the URDF's."""

MAX_FAILURE_MESSAGES: int = 300
"""Violation messages kept in :attr:`VerifyReport.failures`; the rest are only counted."""

KINDS: dict[str, str] = {
    "contact": f"m (tolerance {CONTACT_TOLERANCE:g} m)",
    "sole tilt": f"deg (tolerance {math.degrees(SOLE_TILT_TOLERANCE):g} deg)",
    "patch": f"m outside (tolerance {CONTACT_TOLERANCE:g} m)",
    "joint limit": f"rad or m (tolerance {LIMIT_TOLERANCE:g})",
    "terrain penetration": f"m deep (tolerance {SURFACE_TOLERANCE:g} m; "
                           f"{PENETRATION_TOLERANCE:g} m within {FEATURE_RADIUS:g} m of an "
                           "active contact feature)",
    "self collision": "pairs in collision (coal, exact meshes)",
    "equilibrium": "configurations whose CM is outside the support region (fresh SOCP)",
    "margin": "of the certificate's points outside the support region "
              f"(radius (1 - {MARGIN_RELATIVE_TOLERANCE:g}) x margin)",
    "continuity": f"m or rad (tolerance {MAX_CONFIGURATION_STEP:g} between configurations, "
                  f"{CONTACT_TOLERANCE:g} at step boundaries)",
    "stance sequence": "stances (one contact added or removed per step; first = start)",
    "empty steps": "plans without steps",
    "mass": f"relative difference (tolerance {MASS_RELATIVE_TOLERANCE:g})",
    "solver failure": "SOCPs the solver did not settle",
    "model": "model problems (unsupported geometry, gravity not along -z)",
}
"""Kinds of violation → unit of their worst value and the tolerance, for :meth:`lines`."""

MEASURED: frozenset[str] = frozenset({"contact", "sole tilt", "patch", "joint limit",
                                      "continuity", "mass"})
"""Kinds whose largest value is measured on every configuration, violation or not."""


@dataclass
class Tally:
    """Violations of one kind: how many, the worst value and where it occurred."""

    count: int = 0
    worst: float = 0.0
    worst_message: str = ""
    largest_seen: float = 0.0
    """Largest value measured, violation or not (e.g. the largest contact error)."""


@dataclass
class VerifyReport:
    """What ``stanceplan verify`` found; :attr:`ok` when no violation of any kind."""

    configurations: int = 0
    tallies: dict[str, Tally] = field(default_factory=lambda: {k: Tally() for k in KINDS})
    failures: list[str] = field(default_factory=list)
    omitted_failures: int = 0
    notes: list[str] = field(default_factory=list)
    """Checks skipped, and facts about the check (certificate size, dropped pairs)."""
    worst_depth_outside_features: float = 0.0
    worst_depth_inside_features: float = 0.0

    # ------------------------------------------------------------------ recording
    def measure(self, kind: str, value: float) -> None:
        """Record a value measured for ``kind`` that is within its tolerance."""
        t = self.tallies[kind]
        t.largest_seen = max(t.largest_seen, float(value))

    def violation(self, kind: str, value: float, message: str) -> None:
        """Record one violation of ``kind`` with its value (the larger, the worse)."""
        t = self.tallies[kind]
        t.count += 1
        t.largest_seen = max(t.largest_seen, float(value))
        if t.count == 1 or value > t.worst:
            t.worst, t.worst_message = float(value), message
        if len(self.failures) < MAX_FAILURE_MESSAGES:
            self.failures.append(message)
        else:
            self.omitted_failures += 1

    # ------------------------------------------------------------------ reading
    @property
    def ok(self) -> bool:
        """No violation of any kind."""
        return self.violations == 0

    @property
    def violations(self) -> int:
        """Number of violations of every kind."""
        return sum(t.count for t in self.tallies.values())

    def count(self, kind: str) -> int:
        """Number of violations of ``kind`` (one of :data:`KINDS`)."""
        return self.tallies[kind].count

    @property
    def collisions(self) -> int:
        """Configurations in collision with the terrain or themselves (batch reports)."""
        return self.count("terrain penetration") + self.count("self collision")

    @property
    def not_in_equilibrium(self) -> int:
        """Configurations whose CM is outside the support region."""
        return self.count("equilibrium")

    @property
    def worst_contact_error(self) -> float:
        """Largest contact error seen (m)."""
        return self.tallies["contact"].largest_seen

    @property
    def worst_limit_violation(self) -> float:
        """Largest joint-limit violation seen (rad or m)."""
        return self.tallies["joint limit"].largest_seen

    @property
    def worst_step(self) -> float:
        """Largest distance between consecutive configurations (or boundary mismatch)."""
        return self.tallies["continuity"].largest_seen

    def lines(self) -> list[str]:
        """Human-readable summary: one line per kind with its count, the worst violation (or
        the largest value seen) and the tolerance; then notes."""
        out = [f"configurations: {self.configurations}"]
        for kind, unit in KINDS.items():
            t = self.tallies[kind]
            if t.count:
                out.append(f"{kind}: {t.count} violations, worst {t.worst:.3g} {unit}: "
                           f"{t.worst_message}")
            elif kind in MEASURED:
                out.append(f"{kind}: ok, largest {t.largest_seen:.3g} {unit}")
            else:
                out.append(f"{kind}: ok ({unit})")
        out.append(f"terrain depth: worst {self.worst_depth_outside_features:.3g} m outside "
                   f"contact features, {self.worst_depth_inside_features:.3g} m inside")
        out.extend(f"note: {n}" for n in self.notes)
        if self.omitted_failures:
            out.append(f"violations: {self.violations} in total; failures lists the first "
                       f"{len(self.failures)}")
        return out
