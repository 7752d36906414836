"""The plan's world against its scenario's (``stanceplan verify PLAN --scenario S``).

A plan carries its world: the holds (positions, normals, friction, patches), the terrain boxes
and the start stance, and ``verify`` checks the motion in that world. On its own it cannot
tell a world edited after planning (holds raised off the slope with the robot, the boxes
removed) from the scenario's. Given the scenario's world (:func:`planner.scenario_world`: the
scenario's robot, holds, boxes and start in the plan file's form), every difference is a
``scenario`` violation; without one the kind is reported as not checked. The plan must also
end at the scenario's goal (the limb on the goal hold in the last stance, or the CM of the
last configuration, computed by ``verify``'s own model, in the goal box) and keep each limb to
the holds ``[limb_holds]`` allows it (:func:`check_goal`).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np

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
            report.violation("scenario", 1.0, f"{key}{where}: not {name}'s {key}")
        else:
            report.measure("scenario", 0.0)


def check_goal(plan: Plan, world: Mapping[str, Any] | None, final_com: np.ndarray | None,
               report: VerifyReport) -> None:
    """The plan's end against ``world``'s ``goal`` and its stances against its ``limb_holds``
    (either key may be absent: a world written before they were). ``final_com``: the CM (m)
    of the plan's last configuration, or ``None`` when it could not be computed."""
    if world is None:
        return
    name = world.get("name", "the scenario")
    goal = world.get("goal")
    if goal is not None:
        last = plan.stances[plan.steps[-1].stance] if plan.steps else []
        if "limb" in goal:
            reached = any(str(c["limb"]) == goal["limb"] and int(c["hold"]) == int(goal["hold"])
                          for c in last)
            why = f"goal: the last stance does not have {goal['limb']} on hold {goal['hold']}"
        else:
            low = np.asarray(goal["cm_min"], dtype=float) - WORLD_TOLERANCE
            high = np.asarray(goal["cm_max"], dtype=float) + WORLD_TOLERANCE
            reached = final_com is not None and bool(np.all(final_com >= low)
                                                      and np.all(final_com <= high))
            at = "unknown" if final_com is None else np.round(final_com, 4).tolist()
            why = f"goal: the plan ends with the CM at {at}, outside {name}'s goal box"
        if reached:
            report.measure("scenario", 0.0)
        else:
            report.violation("scenario", 1.0, why)
    allowed = world.get("limb_holds") or {}
    for i, step in enumerate(plan.steps):
        for c in plan.stances[step.stance]:
            limb, hold = str(c["limb"]), int(c["hold"])
            if limb in allowed and hold not in allowed[limb]:
                report.violation("scenario", 1.0, f"limb_holds: step {i} puts {limb} on hold "
                                                  f"{hold}, which {name} does not allow it")
                return
