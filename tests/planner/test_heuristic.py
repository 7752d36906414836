"""The goal heuristic (planner/heuristic.py): units from the robot's reach, and the stance's vote
for where the CM is going."""

from __future__ import annotations

import numpy as np
import pytest

from planner.heuristic import GoalHeuristic, typical_advance
from robots import find_start_configuration, load_scenario


@pytest.fixture(scope="module")
def walk():
    sc = load_scenario("talos-walk")
    q, _ = find_start_configuration(sc)
    return sc, q


def test_the_unit_is_a_step_over_two_changes_per_limb(walk):
    sc, _ = walk
    robot = sc.robot()
    assert typical_advance(robot) == pytest.approx(
        0.5 * np.median(list(robot.limb_reach.values())) / (2 * len(robot.limbs)))


def test_a_step_towards_the_goal_counts_before_the_cm_follows(walk):
    sc, q = walk
    robot, terrain = sc.robot(), sc.terrain
    h = GoalHeuristic(sc.goal)
    before = h(robot, terrain, sc.start_stance, q)
    assert before > 0
    # Without an anchor the estimate is the CM alone: a stance change at the same q is free.
    H = np.array([hold.position for hold in terrain.holds])
    limb = "left_foot"
    here = H[sc.start_stance[limb]]
    ahead = next(i for i in np.argsort(np.linalg.norm(H - (here + [0.2, 0.0, 0.0]), axis=1))
                 if i not in sc.start_stance.values())
    stepped = {**sc.start_stance, limb: int(ahead)}
    assert h(robot, terrain, stepped, q) == pytest.approx(before)
    # With the start recorded, the stance votes: the step forward lowers h at the same q,
    # half of the step's share (two feet, stance weight 1/2).
    h.anchor(robot, terrain, sc.start_stance, q)
    assert h(robot, terrain, sc.start_stance, q) == pytest.approx(before)
    after = h(robot, terrain, stepped, q)
    assert after < before
    advance = typical_advance(robot)
    dx = float(H[ahead][0] - here[0])
    assert (before - after) * advance == pytest.approx(0.5 * dx / 2, rel=0.05)
