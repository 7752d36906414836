"""Plan assembly: a chain of search nodes becomes a :class:`planner.Plan` (the file format of
:mod:`planner.plan`).

Each node of the stance-graph search holds the one-step paths from its parent (planner
coordinates, one or two steps per node); the plan lists the distinct stances, the steps as
Pinocchio configurations, and ends standing in the final stance (one configuration), so that
every stance change appears as a change of step.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from robots import Robot, Terrain
from robots.torques import joint_torque_limits

from .plan import Plan, PlanStep
from .validity import stance_key

Contacts = dict[str, int]


def assemble_plan(robot: Robot, terrain: Terrain,
                  steps: Sequence[tuple[Mapping[str, int], Sequence[np.ndarray]]],
                  final: tuple[Mapping[str, int], np.ndarray], *, start: Mapping[str, int],
                  margin: float, resolution: float, stats: dict[str, Any],
                  torque_limits: bool = False) -> Plan:
    """The plan of a search's steps (stance, path in planner coordinates), ending standing at
    ``final`` (stance, coordinates); ``stats`` gets its ``stance_changes``. With
    ``torque_limits`` the plan records the robot's limits (:func:`robots.torques.
    joint_torque_limits`), joint → N·m."""
    stances: list[Contacts] = []
    index: dict[tuple, int] = {}
    out: list[PlanStep] = []

    def stance_index(contacts: Mapping[str, int]) -> int:
        key = stance_key(dict(contacts))
        if key not in index:
            index[key] = len(stances)
            stances.append(dict(contacts))
        return index[key]

    for contacts, path in steps:
        out.append(PlanStep(stance_index(contacts), [robot.to_q(x) for x in path]))
    if not out or out[-1].stance != stance_index(final[0]):
        out.append(PlanStep(stance_index(final[0]), [robot.to_q(final[1])]))
    # else: the last step is a move within the final stance (the CM into the goal), ending at
    # the final configuration.
    stats["stance_changes"] = max(0, len(out) - 1)
    srdf = robot.spec.srdf_path()
    return Plan(
        robot=robot.load_name, urdf=str(robot.spec.urdf_path()), mass=robot.mass,
        gravity=[0.0, 0.0, -9.81], holds=[h.to_dict() for h in terrain.holds],
        limbs={limb: g.to_plan() for limb, g in robot.contact_geometry.items()},
        stances=[[{"limb": k, "hold": v} for k, v in sorted(s.items())] for s in stances],
        steps=out, boxes=[b.to_dict() for b in terrain.boxes],
        package_dirs=robot.spec.package_dirs(), srdf=str(srdf) if srdf else None,
        ignored_pairs=[list(p) for p in robot.ignored_pairs],
        extra_frames={name: {"parent": parent, "offset": list(offset)}
                      for name, (parent, offset) in robot.spec.extra_frames.items()},
        resolution=resolution, stats=stats, margin=margin,
        start=[{"limb": k, "hold": v} for k, v in sorted(start.items())],
        reference=robot.spec.reference, reference_joints=dict(robot.spec.reference_joints),
        torque_limits=torque_limits,
        joint_torque_limits=joint_torque_limits(robot).as_dict() if torque_limits else {})


def scenario_world(scenario) -> dict:
    """A scenario's world in the plan file's form: its name, robot (as a plan records it),
    holds, boxes, start stance, goal and each listed limb's allowed holds, for
    ``verify_plan(plan, world)`` (:mod:`planner.verify.world`)."""
    terrain = scenario.terrain
    return {"name": scenario.name, "robot": scenario.robot_name,
            "holds": [h.to_dict() for h in terrain.holds],
            "boxes": [b.to_dict() for b in terrain.boxes],
            "start": [{"limb": k, "hold": v} for k, v in sorted(scenario.start_stance.items())],
            "goal": scenario.goal.to_dict(),
            "limb_holds": {limb: sorted(holds) for limb, holds in scenario.limb_holds.items()}}

