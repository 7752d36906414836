"""The state-validity check's verdicts against an independent evaluation of its stages.

The check shares one forward-kinematics pass between the CM and the collision checker (the
checker's data), compares the active limbs by their keys, and culls far terrain boxes; the
reference below does each stage on its own: joint limits as plain comparisons, the CM on fresh
Pinocchio data, and the collisions by :meth:`robots.CollisionChecker.colliding_pairs` of
another checker (every pair of the whole terrain, no broad phase).
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from planner import StancePlanner
from planner.validity import StanceValidity
from robots import (
    CollisionChecker,
    StanceKinematics,
    find_start_configuration,
    load_scenario,
    project_to_manifold,
)
from robots.physical_rules import LIMIT_TOLERANCE


def reference_verdict(check: StanceValidity, reference: CollisionChecker, q: np.ndarray
                      ) -> tuple[bool, str]:
    """(valid, the stage that rejects it or "valid"), each stage evaluated apart."""
    robot = check.robot
    j = q[7:]
    if np.any(j < robot.lower - LIMIT_TOLERANCE) or np.any(j > robot.upper + LIMIT_TOLERANCE):
        return False, "limits"
    com = pin.centerOfMass(robot.model, robot.model.createData(), q, False)
    if not check.backend.contains(check.key, check.stance, (float(com[0]), float(com[1])),
                                  check.margin):
        return False, "equilibrium"
    if reference.colliding_pairs(q, check.features):
        return False, "collisions"
    return True, "valid"


def _configurations(sc, robot, contacts, q0, rng, count):
    """Configurations around q0: projected onto the stance manifold, raw perturbations of
    growing size (collisions, the CM off the region), joints past their limits, and the root
    moved up to a metre away (the terrain culled around another centre)."""
    kin = StanceKinematics(robot, sc.terrain, contacts)
    x0 = robot.to_x(q0)
    out = []
    for i in range(count):
        kind = i % 5
        if kind == 0:
            x = x0.copy()
            x[:3] += rng.normal(0.0, 0.05, 3)
            x[3:6] += rng.normal(0.0, 0.1, 3)
            x[6:] = np.clip(x[6:] + rng.normal(0.0, 0.3, robot.n_joints), robot.lower,
                            robot.upper)
            res = project_to_manifold(kin, x)
            q = robot.to_q(res.x if res.success else x)
        elif kind in (1, 2):
            scale = (0.005, 0.03)[kind - 1]
            q = q0.copy()
            q[:3] += rng.normal(0.0, scale, 3)
            q[7:] = np.clip(q[7:] + rng.normal(0.0, 10 * scale, robot.n_joints), robot.lower,
                            robot.upper)
        elif kind == 3:
            q = q0.copy()
            k = rng.integers(robot.n_joints)
            q[7 + k] = (robot.upper[k] if rng.random() < 0.5 else robot.lower[k]) + rng.choice(
                [-1.0, 1.0]) * rng.uniform(0.5, 2.0) * LIMIT_TOLERANCE
        else:
            q = q0.copy()
            q[:3] += rng.uniform(-1.0, 1.0, 3)
        out.append(q)
    return out


@pytest.mark.parametrize("name", ["climber-wall", "talos-walk"])
def test_the_checks_verdicts_are_those_of_each_stage_evaluated_apart(name):
    sc = load_scenario(name)
    planner = StancePlanner(sc)
    robot = planner.robot
    q0, _ = find_start_configuration(sc)
    start = dict(sc.start_stance)
    limb = sorted(start)[0]
    three = {k: v for k, v in start.items() if k != limb}
    other_hold = (start[limb] + 1) % len(sc.terrain.holds)
    standing, swinging = planner.validity(start), planner.validity(three)
    reference = CollisionChecker(robot, sc.terrain)
    rng = np.random.default_rng(3)
    qs = _configurations(sc, robot, start, q0, rng, 600)
    stages: dict[str, int] = {}
    for i, q in enumerate(qs):
        # Alternate stances, and a swinging limb, so that the shared data, the active limbs
        # and the culling centre change between checks.
        if i % 3 == 0:
            verdict = standing.valid_q(q)
            expected, stage = reference_verdict(standing, reference, q)
        else:
            holds = [start[limb]] if i % 3 == 1 else [start[limb], other_hold]
            with swinging.swinging(limb, holds):
                verdict = swinging.valid_q(q)
                expected, stage = reference_verdict(swinging, reference, q)
        assert verdict == expected, (i, stage)
        stages[stage] = stages.get(stage, 0) + 1
    stats = planner.validity_stats
    assert stats.checks == len(qs)
    assert stats.limit_failures == stages.get("limits", 0)
    assert stats.equilibrium_failures == stages.get("equilibrium", 0)
    assert stats.collision_failures == stages.get("collisions", 0)
    # Each configuration within its limits was asked of the backend twice: by the check
    # (through its bound query) and by the reference (through contains); both are counted.
    assert planner.backend.stats.queries == 2 * (len(qs) - stages["limits"])
    # Every stage rejects some configuration and some pass: the test can fail at each.
    assert set(stages) == {"limits", "equilibrium", "collisions", "valid"}, stages


def test_a_checker_of_another_robot_is_refused():
    wall, walk = load_scenario("climber-wall"), load_scenario("talos-walk")
    robot = wall.robot()
    planner = StancePlanner(wall)
    contacts = dict(wall.start_stance)
    with pytest.raises(ValueError, match="collision checker"):
        StanceValidity(robot, wall.terrain, contacts, planner.equilibrium_stance(contacts),
                       planner.backend, CollisionChecker(walk.robot(), walk.terrain),
                       planner.validity_stats)
