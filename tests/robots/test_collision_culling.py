"""Terrain culling in the collision checker: the reach bound holds, and verdicts are those of
the whole terrain."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from robots import CollisionChecker, find_start_configuration, load_scenario
from robots.collision import _reach, stance_features

REACH_ROUNDING: float = 1e-9
"""Rounding (m) allowed between the reach bound and a geometry's distance computed by FK."""


def _random_configuration(robot, rng, centre):
    q = pin.randomConfiguration(robot.model)
    q[:3] = centre + rng.uniform(-1.0, 1.0, 3)
    q[7:] = rng.uniform(robot.lower, robot.upper)
    return q


@pytest.mark.parametrize("name", ["climber-traverse", "talos-stairs", "anymal-slope"])
def test_no_geometry_reaches_farther_from_the_root_than_the_bound(name):
    sc = load_scenario(name)
    robot = sc.robot()
    checker = CollisionChecker(robot, sc.terrain)
    gm = checker.geometry_model
    reach = _reach(robot, gm)
    assert reach is not None
    data = robot.model.createData()
    gd = pin.GeometryData(gm)
    rng = np.random.default_rng(11)
    robot_geoms = [g for g in range(gm.ngeoms) if gm.geometryObjects[g].parentJoint != 0]
    farthest = 0.0
    for _ in range(200):
        q = _random_configuration(robot, rng, np.zeros(3))
        pin.updateGeometryPlacements(robot.model, data, gm, gd, q)
        for g in robot_geoms:
            geometry = gm.geometryObjects[g].geometry
            centre = gd.oMg[g].act(np.asarray(geometry.aabb_center, dtype=float))
            farthest = max(farthest, float(np.linalg.norm(centre - q[:3]))
                           + float(geometry.aabb_radius))
    assert farthest <= reach + REACH_ROUNDING
    assert farthest > 0.5 * reach  # the bound is not vacuous


@pytest.mark.parametrize("name", ["climber-traverse", "talos-stairs"])
def test_culled_verdicts_are_those_of_the_whole_terrain(name):
    sc = load_scenario(name)
    robot = sc.robot()
    culled, whole = CollisionChecker(robot, sc.terrain), CollisionChecker(robot, sc.terrain)
    q0, _ = find_start_configuration(sc)
    contacts = dict(sc.start_stance)
    rng = np.random.default_rng(7)
    rejected = set_aside = 0
    for i in range(1000):
        q = q0.copy()
        if i % 2:  # near the start: contacts and self collisions
            q[:3] += rng.normal(0.0, 0.02, 3)
            q[7:] = np.clip(q[7:] + rng.normal(0.0, 0.3, robot.n_joints), robot.lower,
                            robot.upper)
        else:  # across the terrain: culled around another centre
            q = _random_configuration(robot, rng, q0[:3])
        features = stance_features(sc.terrain, contacts) if i % 3 else {}
        expected = bool(whole.colliding_pairs(q, features))
        if i % 4 < 2:
            verdict = culled.in_collision(q, features)
        else:
            pin.forwardKinematics(robot.model, culled.data, q)
            verdict = culled.in_collision_at_kinematics(q, features)
        assert verdict == expected, i
        assert culled.broadphase.check()  # its object lists match the enabled boxes
        if i % 10 == 8:
            _assert_pairs_follow_the_kept_boxes(culled)
        if i % 10 == 9:  # every box back, and placed at q without the broad phase
            assert bool(culled.colliding_pairs(q, features)) == expected
        rejected += verdict
        set_aside += int(not culled._box_kept.all())
    assert 50 < rejected < 950  # both verdicts occur
    if len(sc.terrain.boxes) > 10:
        assert set_aside > 250  # boxes were culled: the test tests it


def _assert_pairs_follow_the_kept_boxes(checker: CollisionChecker) -> None:
    """A set-aside box's pairs are inactive (the broad phase's margin pass skips them), every
    other pair is active: none left inactive by a reported pair set aside in a query."""
    box_of = {t: b for b, t in enumerate(checker.terrain_geoms)}
    active = checker.geometry_data.activeCollisionPairs
    for k, pair in enumerate(checker.geometry_model.collisionPairs):
        boxes = [box_of[g] for g in (pair.first, pair.second) if g in box_of]
        assert active[k] == all(bool(checker._box_kept[b]) for b in boxes), k
