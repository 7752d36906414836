"""The planner's convex-hull collision geometry is conservative: free with hulls ⇒ free with
the exact meshes, pair by pair, on random configurations of every catalogued robot."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

import robots
from robots.collision import CollisionChecker, simplified_geometry
from robots.simplified_geometry import EXACT_SUFFIX
from robots.terrain import flat_ground

MESH_ROBOTS = ("solo12", "hyq", "talos", "go2")


def _colliding(model: pin.Model, gm: pin.GeometryModel, q: np.ndarray) -> set[tuple[str, str]]:
    gd = pin.GeometryData(gm)
    pin.computeCollisions(model, model.createData(), gm, gd, q, False)
    out = set()
    for k, res in enumerate(gd.collisionResults):
        if res.isCollision():
            p = gm.collisionPairs[k]
            names = sorted(gm.geometryObjects[i].name.removesuffix(EXACT_SUFFIX)
                           for i in (p.first, p.second))
            out.add((names[0], names[1]))
    return out


@pytest.mark.parametrize("name", MESH_ROBOTS)
def test_hulls_replace_meshes_and_keep_every_pair(name):
    robot = robots.load(name)
    simple = simplified_geometry(robot)
    assert simple.hulls > 0
    exact_pairs = {tuple(sorted((robot.collision_model.geometryObjects[p.first].name,
                                 robot.collision_model.geometryObjects[p.second].name)))
                   for p in robot.collision_model.collisionPairs}
    gm = simple.model
    simple_pairs = {tuple(sorted(gm.geometryObjects[i].name.removesuffix(EXACT_SUFFIX)
                                 for i in (p.first, p.second))) for p in gm.collisionPairs}
    assert simple_pairs == exact_pairs
    # Nothing touches at the reference posture, as with the exact geometry.
    assert not _colliding(robot.model, gm, robot.q_ref)


@pytest.mark.parametrize("name", MESH_ROBOTS)
def test_free_with_hulls_implies_free_with_meshes(name):
    robot = robots.load(name)
    gm = simplified_geometry(robot).model
    rng = np.random.default_rng(7)
    exact_hits = 0
    for _ in range(60):
        q = robot.q_ref.copy()
        q[7:] = rng.uniform(robot.lower, robot.upper)
        exact = _colliding(robot.model, robot.collision_model, q)
        exact_hits += len(exact)
        assert exact <= _colliding(robot.model, gm, q)
    assert exact_hits > 0  # the random postures do collide: the test can fail


@pytest.mark.parametrize("name", ("solo12", "talos"))
def test_checker_with_hulls_never_accepts_what_the_exact_checker_rejects(name):
    robot = robots.load(name)
    terrain = flat_ground(0, spacing=0.1)
    hulls, exact = CollisionChecker(robot, terrain), CollisionChecker(robot, terrain,
                                                                      simplified=False)
    rng = np.random.default_rng(3)
    rejected = 0
    for _ in range(80):
        q = robot.q_ref.copy()
        q[2] += rng.uniform(-0.3, 0.1)  # into and above the ground
        q[7:] = robot.q_ref[7:] + rng.normal(0.0, 0.4, robot.n_joints)
        q[7:] = np.clip(q[7:], robot.lower, robot.upper)
        if exact.in_collision(q):
            rejected += 1
            assert hulls.in_collision(q)
    assert rejected > 0


@pytest.mark.parametrize("name", MESH_ROBOTS)
def test_every_mesh_vertex_lies_inside_its_hull(name):
    """Containment, checked directly: each mesh's vertices satisfy every facet inequality of the
    hull that replaces it (facets from scipy's qhull on the hull's points)."""
    from scipy.spatial import ConvexHull

    robot = robots.load(name)
    simple = simplified_geometry(robot).model
    checked = 0
    for g, go in enumerate(robot.collision_model.geometryObjects):
        hull = simple.geometryObjects[g].geometry
        if not hasattr(go.geometry, "vertices") or type(hull).__name__ not in ("Convex",
                                                                                "ConvexBase"):
            continue
        mesh = np.asarray(go.geometry.vertices(), dtype=float)
        points = np.asarray(hull.points(), dtype=float)
        facets = ConvexHull(points).equations  # n·x + c ≤ 0 inside
        scale = float(np.ptp(points, axis=0).max())
        assert (mesh @ facets[:, :3].T + facets[:, 3]).max() <= 1e-9 * scale, go.name
        checked += 1
    assert checked == simplified_geometry(robot).hulls


# A talos-stairs configuration (seed 1) with TALOS's torso and left upper arm 0.04-0.7 mm into
# each other: coal's GJK on their hulls, without contacts, answered "apart" before the hull
# security margin; verify (and the exact meshes) reject it.
SHALLOW_TORSO_ARM = [
    0.147980345275, 0.020843641605, 1.208756808695, -0.170030882656, 0.144769966635,
    0.089648719103, 0.970615404198, -0.089103766781, 0.50513279798, -0.457826466846,
    0.000291909668, 0.167169511548, -0.146850781685, -0.15555058117, 0.289479577525,
    -0.840786792395, 1.12066e-07, 0.576290551921, 0.077287497536, 0.850584778745,
    -0.154633194874, -1.570710961392, 2.535817987424, -0.901735236339, -1.210000701081,
    2.479674671435, -0.339682891554, 0.698070308328, -0.775597885395, 1.472476690416,
    -2.497671594523, 1.007331315851, -0.824510663396, 0.055649328251, 1.318639727982,
    -0.698083477463, -1.011961410788, -0.092735834527, -0.011019923559]


def test_a_shallow_self_penetration_is_caught_with_hulls_as_with_meshes():
    from robots import load_scenario
    from robots.collision import stance_features

    sc = load_scenario("talos-stairs")
    robot = sc.robot()
    q = np.array(SHALLOW_TORSO_ARM)
    q[3:7] /= np.linalg.norm(q[3:7])
    features = stance_features(sc.terrain, {"left_foot": 86, "left_hand": 233,
                                            "right_foot": 110, "right_hand": 234})
    exact = CollisionChecker(robot, sc.terrain, simplified=False)
    assert ("torso_2_link_0", "arm_left_2_link_0") in exact.colliding_pairs(q, features)
    assert CollisionChecker(robot, sc.terrain).in_collision(q, features)


@pytest.mark.parametrize("name", ("talos", "hyq"))
def test_hulls_filter_and_the_meshes_decide(name):
    """The hull checker's verdict is the exact checker's: a hull hit the meshes do not confirm
    is set aside (so the hulls reject nothing the meshes accept), at postures where hulls do
    touch without their meshes."""
    robot = robots.load(name)
    terrain = flat_ground(0, spacing=0.1)
    hulls, exact = CollisionChecker(robot, terrain), CollisionChecker(robot, terrain,
                                                                      simplified=False)
    rng = np.random.default_rng(11)
    verdicts = []
    for _ in range(150):
        q = robot.q_ref.copy()
        q[2] += 0.5  # clear of the ground: self pairs only
        q[7:] = np.clip(robot.q_ref[7:] + rng.normal(0.0, 0.6, robot.n_joints),
                        robot.lower, robot.upper)
        verdicts.append(exact.in_collision(q))
        assert hulls.in_collision(q) == verdicts[-1]
        assert sorted(hulls.colliding_pairs(q)) == sorted(exact.colliding_pairs(q))
    assert any(verdicts) and not all(verdicts)  # both verdicts occur: the test can fail
    assert hulls.hull_false_hits > 0  # hulls touched where the meshes did not
