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
    TORQUE_RATIO_TOLERANCE,
)

MASS_RELATIVE_TOLERANCE: float = 1e-6
"""Largest relative difference (dimensionless) between the plan's mass and the URDF's."""

MAX_FAILURE_MESSAGES: int = 300
"""Violation messages kept in :attr:`VerifyReport.failures`; the rest are only counted."""

KINDS: dict[str, tuple[str, str]] = {
    "contact": ("m", f"tolerance {CONTACT_TOLERANCE:g} m"),
    "sole tilt": ("deg", f"tolerance {math.degrees(SOLE_TILT_TOLERANCE):g} deg"),
    "patch": ("m outside", f"tolerance {CONTACT_TOLERANCE:g} m"),
    "joint limit": ("rad or m", f"tolerance {LIMIT_TOLERANCE:g}"),
    "terrain penetration": ("m deep", f"tolerance {SURFACE_TOLERANCE:g} m; "
                            f"{PENETRATION_TOLERANCE:g} m within {FEATURE_RADIUS:g} m of an "
                            "active contact feature"),
    "self collision": ("pairs", "coal on the exact geometry"),
    "equilibrium": ("", "fresh SOCP at the CM"),
    "margin": ("certificate points outside",
               f"disc of (1 - {MARGIN_RELATIVE_TOLERANCE:g}) x margin about the CM"),
    "continuity": ("m or rad", f"tolerance {MAX_CONFIGURATION_STEP:g} between "
                   f"configurations, {CONTACT_TOLERANCE:g} at step boundaries"),
    "stance sequence": ("contacts differing", "one contact added or removed per step; "
                        "the first stance is the start"),
    "empty steps": ("", "at least one step"),
    "mass": ("relative difference", f"tolerance {MASS_RELATIVE_TOLERANCE:g}"),
    "torque": ("ratio |τ|/τ_max", f"tolerance 1 + {TORQUE_RATIO_TOLERANCE:g}; fresh SOCP of "
               "contact forces and joint torques, plans made with torque limits"),
    "solver failure": ("SOCPs", "Clarabel status other than solved or primal infeasible"),
    "model": ("", "the robot's own definition, every geometry sampled, gravity along -z"),
    "scenario": ("", "the plan's robot, holds, boxes and start are the scenario's; it ends at "
                     "the goal, each limb on holds [limb_holds] allows"),
}
"""Kinds of violation → (unit of their worst value, the rule and tolerance), for
:meth:`VerifyReport.lines`."""

MEASURED: frozenset[str] = frozenset({"contact", "sole tilt", "patch", "joint limit",
                                      "continuity", "mass", "torque"})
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
    skipped: dict[str, str] = field(default_factory=dict)
    """Kinds not checked → why (``torque`` for a plan made without torque limits)."""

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
    def worst_torque_ratio(self) -> float:
        """Largest |τ_j| / τ_max,j needed (0 if torques were not checked)."""
        return self.tallies["torque"].largest_seen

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
        for kind, (unit, rule) in KINDS.items():
            t = self.tallies[kind]
            if kind in self.skipped and not t.count:
                out.append(f"{kind}: not checked ({self.skipped[kind]})")
            elif t.count:
                plural = "violation" if t.count == 1 else "violations"
                worst = f"{t.worst:.3g} {unit}".rstrip()
                out.append(f"{kind}: {t.count} {plural}, worst {worst} ({rule}): "
                           f"{t.worst_message}")
            elif kind in MEASURED:
                out.append(f"{kind}: ok, largest {t.largest_seen:.3g} {unit} ({rule})")
            else:
                out.append(f"{kind}: ok ({rule})")
        out.append(f"terrain depth: worst {self.worst_depth_outside_features:.3g} m outside "
                   f"contact features, {self.worst_depth_inside_features:.3g} m inside")
        out.extend(f"note: {n}" for n in self.notes)
        if self.omitted_failures:
            out.append(f"violations: {self.violations} in total; failures lists the first "
                       f"{len(self.failures)}")
        return out
