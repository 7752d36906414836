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
    # With the start recorded, the stance votes with its laggard: one foot ahead alone does
    # not lower h at the same q (the other foot must still come along) ...
    h.anchor(robot, terrain, sc.start_stance, q)
    assert h(robot, terrain, sc.start_stance, q) == pytest.approx(before)
    assert h(robot, terrain, stepped, q) == pytest.approx(before)
    # ... the other foot's step does, by the stance's share (weight 1/2) of the laggard's.
    other = "right_foot"
    there = H[sc.start_stance[other]]
    used = set(stepped.values())
    ahead2 = next(i for i in np.argsort(np.linalg.norm(H - (there + [0.2, 0.0, 0.0]), axis=1))
                  if i not in used)
    both = {**stepped, other: int(ahead2)}
    after = h(robot, terrain, both, q)
    assert after < before
    advance = typical_advance(robot)
    dx = min(float(H[ahead][0] - here[0]), float(H[ahead2][0] - there[0]))
    assert (before - after) * advance == pytest.approx(0.5 * dx, rel=0.05)


def test_the_laggard_votes_for_the_stance():
    """h is the gap of the blended CM estimate, whose stance part is the vote (hold plus its
    start offset) farthest from the goal: moving any other limb ahead leaves it unchanged,
    moving the laggard ahead lowers it."""
    sc = load_scenario("hyq-flat-sparse")
    q, _ = find_start_configuration(sc)
    robot, terrain = sc.robot(), sc.terrain
    h = GoalHeuristic(sc.goal)
    h.anchor(robot, terrain, sc.start_stance, q)
    H = np.array([hold.position for hold in terrain.holds])
    base = h(robot, terrain, sc.start_stance, q)
    direction = np.array([1.0, 0.0, 0.0])  # the goal: CM beyond x = 1.07 m
    stance = dict(sc.start_stance)
    values = []
    for limb in sorted(stance):
        here = H[stance[limb]]
        used = set(stance.values())
        ahead = next(i for i in np.argsort(np.linalg.norm(H - (here + 0.15 * direction), axis=1))
                     if i not in used)
        stance[limb] = int(ahead)
        values.append(h(robot, terrain, stance, q))
    # Until the last limb has stepped one of them lags where it stood.
    assert values[:-1] == pytest.approx([base] * (len(values) - 1))
    assert values[-1] < base


def test_lags_are_each_limbs_vote_distance_from_the_goal():
    """At the start every vote is the start CM, so every limb lags alike; a limb stepped dx
    towards the goal lags dx less (the goal is a box beyond x = const)."""
    sc = load_scenario("hyq-flat-sparse")
    q, _ = find_start_configuration(sc)
    robot, terrain = sc.robot(), sc.terrain
    h = GoalHeuristic(sc.goal)
    h.anchor(robot, terrain, sc.start_stance, q)
    lags = h.lags(robot, terrain, sc.start_stance)
    assert set(lags) == set(sc.start_stance)
    base = lags["lf"]
    assert list(lags.values()) == pytest.approx([base] * len(lags))
    assert base == pytest.approx(sc.goal.cm_min[0] - robot.com(q)[0])
    H = np.array([hold.position for hold in terrain.holds])
    here = H[sc.start_stance["lf"]]
    ahead = next(i for i in np.argsort(np.linalg.norm(H - (here + [0.15, 0.0, 0.0]), axis=1))
                 if i not in sc.start_stance.values())
    stepped = h.lags(robot, terrain, {**sc.start_stance, "lf": int(ahead)})
    assert stepped["lf"] == pytest.approx(base - (H[ahead][0] - here[0]))
    assert stepped["rh"] == pytest.approx(base)
