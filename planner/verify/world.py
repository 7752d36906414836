"""The plan's world against its scenario's (``stanceplan verify PLAN --scenario S``).

A plan carries its world: the holds (positions, normals, friction, patches), the terrain boxes
and the start stance, and ``verify`` checks the motion in that world. On its own it cannot
tell a world edited after planning (holds raised off the slope with the robot, the boxes
removed) from the scenario's. Given the scenario's world (:func:`planner.scenario_world`: the
scenario's robot, holds, boxes and start in the plan file's form), every difference is a
``scenario`` violation; without one the kind is reported as not checked.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

from ..plan import Plan
from .report import VerifyReport

WORLD_TOLERANCE: float = 1e-9
"""Largest difference (m, or dimensionless for friction and normals) between a number of the
plan's world and the scenario's (the plan writes them to round-off)."""


def _differs(a: Any, b: Any) -> str | None:
    """Where two plain-data values differ (a key path), ``None`` when they agree."""
    if isinstance(a, Mapping) and isinstance(b, Mapping):
        for key in sorted(set(a) | set(b)):
            if key == "name" and key in a and key in b:
                continue  # names are labels, not geometry
            if key not in a or key not in b:
                return f".{key}"
            sub = _differs(a[key], b[key])
            if sub is not None:
                return f".{key}{sub}"
        return None
    if isinstance(a, (list, tuple)) and isinstance(b, (list, tuple)):
        if len(a) != len(b):
            return f" ({len(a)} entries, not {len(b)})"
        for i, (u, v) in enumerate(zip(a, b, strict=True)):
            sub = _differs(u, v)
            if sub is not None:
                return f"[{i}]{sub}"
        return None
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) \
            and not isinstance(a, bool) and not isinstance(b, bool):
        if math.isfinite(a) and math.isfinite(b):
            return None if abs(a - b) <= WORLD_TOLERANCE else f" ({a:g}, not {b:g})"
        return None if a == b else f" ({a}, not {b})"
    return None if a == b else f" ({a!r}, not {b!r})"


def check_world(plan: Plan, world: Mapping[str, Any] | None, report: VerifyReport) -> None:
    """Compare the plan's robot, holds, boxes and start with ``world`` (keys ``name``,
    ``robot``, ``holds``, ``boxes``, ``start``), or mark the kind not checked."""
    if world is None:
        report.skipped["scenario"] = ("no scenario given: the plan's holds, boxes and start "
                                      "are its world (verify --scenario S compares them)")
        return
    name = world.get("name", "the scenario")
    ours = {"robot": plan.robot, "holds": plan.holds, "boxes": plan.boxes,
            "start": sorted(plan.start or [], key=lambda c: str(c["limb"]))}
    theirs = {"robot": world["robot"], "holds": world["holds"], "boxes": world["boxes"],
              "start": sorted(world["start"], key=lambda c: str(c["limb"]))}
    for key in ("robot", "holds", "boxes", "start"):
        where = _differs(ours[key], theirs[key])
        if where is not None:
            report.violation("scenario", 1.0, f"{key}{where}: the plan's {key} is not "
                                              f"{name}'s")
        else:
            report.measure("scenario", 0.0)
