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
        if i % 10 == 8:
            _assert_broad_phases_follow_the_kept_boxes(culled)
            _assert_every_geometry_placed_at(culled, q)
        if i % 10 == 9:  # every pair, placed at q without the broad phase
            assert bool(culled.colliding_pairs(q, features)) == expected
        rejected += verdict
        set_aside += int(not culled._box_kept.all())
    assert 50 < rejected < 950  # both verdicts occur
    if len(sc.terrain.boxes) > 10:
        assert set_aside > 250  # boxes were culled: the test tests it


def _assert_broad_phases_follow_the_kept_boxes(checker: CollisionChecker) -> None:
    """The terrain's broad phase holds the kept pieces and nothing else, the robot's the
    robot's geometries and nothing else, both managers' lists are consistent, and every pair
    is active (none left inactive by a reported pair set aside in a query)."""
    terrain = set(checker.terrain_geoms)
    kept = {t for t, k in zip(checker.terrain_geoms, checker._box_kept, strict=True) if k}
    ngeoms = checker.geometry_model.ngeoms
    held = checker.terrain_broadphase.getCollisionObjectStatus()
    assert {g for g in range(ngeoms) if held[g]} == kept
    held = checker.broadphase.getCollisionObjectStatus()
    assert len(held) == ngeoms - len(terrain) and all(held)
    # The robot's objects are not inflated (its broad phase holds no pairs): a self pair is
    # reported when its bounds overlap, and the comparisons with colliding_pairs show no
    # verdict lost.
    assert not checker.broadphase.getCollisionObjectInflation().any()
    assert checker.broadphase.check() and checker.terrain_broadphase.check()
    assert all(checker.geometry_data.activeCollisionPairs)
    # Each kept piece inflated by the largest break distance plus margin (either state) of
    # any of its pairs, whole, not halved: a robot geometry's own inflation may be 0.
    requests, gm = checker.geometry_data.collisionRequests, checker.geometry_model
    want = {t: 0.0 for t in kept}
    for k in range(checker.self_pairs, len(gm.collisionPairs)):
        pair = gm.collisionPairs[k]
        t = pair.second if pair.second in terrain else pair.first
        if t in want:
            want[t] = max(want[t], requests[k].break_distance + max(
                checker._collision_margin[k], checker._feature_margin[k], 0.0))
    inflation = checker.terrain_broadphase.getCollisionObjectInflation()
    assert not want or max(want.values()) > 0.0
    for t, w in want.items():
        assert inflation[t] >= w - 1e-15, t


def test_bounding_radius_is_the_farthest_point_of_each_primitive_and_mesh():
    """``bounding_radius`` (the culling and clash filters' sphere about a geometry's origin)
    against points drawn on each primitive's surface here (their largest norm reaches it to
    within the sampling, none exceeds it) and on TALOS's foot mesh (its triangles' points)."""
    import coal

    from robots import load
    from robots.collision import bounding_radius

    rng = np.random.default_rng(0)
    u = rng.uniform(0.0, 2 * np.pi, 20000)
    s = rng.uniform(-1.0, 1.0, 20000)
    rim = np.column_stack([np.cos(u), np.sin(u), np.sign(s)])  # a cylinder's rims
    shapes = {
        "sphere": (coal.Sphere(0.03), 0.03 * np.column_stack(
            [np.sqrt(1 - s ** 2) * np.cos(u), np.sqrt(1 - s ** 2) * np.sin(u), s])),
        "cylinder": (coal.Cylinder(0.02, 0.3), rim * [0.02, 0.02, 0.15]),
        "capsule": (coal.Capsule(0.02, 0.3), np.column_stack(
            [0.02 * np.sqrt(1 - s ** 2) * np.cos(u), 0.02 * np.sqrt(1 - s ** 2) * np.sin(u),
             0.15 * np.sign(s) + 0.02 * s])),
        "box": (coal.Box(0.1, 0.2, 0.3), np.sign(rng.normal(size=(20000, 3))) * [0.05, 0.1, 0.15]),
    }
    for name, (shape, points) in shapes.items():
        norms = np.linalg.norm(points, axis=1)
        assert norms.max() <= bounding_radius(shape) + 1e-12, name
        assert norms.max() == pytest.approx(bounding_radius(shape), rel=1e-3), name
    robot = load("talos")
    cm = robot.collision_model
    mesh = next(o.geometry for o in cm.geometryObjects
                if "leg_left_6" in o.name and hasattr(o.geometry, "vertices"))
    vertices = np.asarray(mesh.vertices(), dtype=float)
    triangles = np.array([[t[0], t[1], t[2]] for t in map(mesh.tri_indices, range(mesh.num_tris))])
    w = rng.dirichlet(np.ones(3), len(triangles))
    inside = np.einsum("tk,tkj->tj", w, vertices[triangles])  # a point of every triangle
    assert np.linalg.norm(inside, axis=1).max() <= bounding_radius(mesh) + 1e-12
    assert np.linalg.norm(vertices, axis=1).max() == pytest.approx(bounding_radius(mesh))


def _assert_every_geometry_placed_at(checker: CollisionChecker, q: np.ndarray) -> None:
    """After a query at q, the checker's data places every geometry (the robot's, which a
    query moves, and the terrain's, placed once) where a whole update at q does."""
    model, gm = checker.robot.model, checker.geometry_model
    gd = pin.GeometryData(gm)
    pin.updateGeometryPlacements(model, model.createData(), gm, gd, q)
    for g in range(gm.ngeoms):
        assert np.allclose(checker.geometry_data.oMg[g].homogeneous, gd.oMg[g].homogeneous,
                           rtol=0.0, atol=1e-12), gm.geometryObjects[g].name
