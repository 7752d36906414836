"""The contact model and the one collision rule (robots.physical_rules, rules 1 and 2)."""

from __future__ import annotations

import math

import numpy as np
import pytest

from equilibrium import convex_hull, polygon_area
from equilibrium import project as project_region
from robots import (
    CollisionChecker,
    Hold,
    StanceKinematics,
    Terrain,
    climbing_wall,
    find_start_configuration,
    flat_ground,
    load,
    load_scenario,
    project_to_manifold,
)
from robots.collision import stance_features
from robots.contact_model import ContactGeometry
from robots.exceptions import ModelDataError
from robots.physical_rules import hold_frame


def nearest(terrain, points):
    H = np.array([h.position for h in terrain.holds])
    return {limb: int(np.argmin(np.linalg.norm(H[:, :2] - p[:2], axis=1)))
            for limb, p in points.items()}


def standing(name, terrain, limbs=None):
    """A configuration of ``name`` standing on level ground: ``terrain``'s box, with holds added
    right under its feet (reference posture)."""
    robot = load(name)
    q = robot.q_ref.copy()
    limbs = limbs or [limb for limb in robot.limbs if "hand" not in limb]
    q[2] -= min(robot.limb_positions(q)[limb][2] for limb in limbs)
    start = len(terrain.holds)
    extra = tuple(Hold((float(p[0]), float(p[1]), 0.0), (0.0, 0.0, 1.0), 0.7, name=f"under_{limb}")
                  for limb, p in robot.limb_positions(q).items() if limb in limbs)
    terrain = Terrain(terrain.holds + extra, terrain.boxes)
    contacts = {limb: start + i for i, limb in enumerate(limbs)}
    kin = StanceKinematics(robot, terrain, contacts)
    res = project_to_manifold(kin, robot.to_x(q), max_iterations=200)
    assert res.success
    return robot, kin, contacts, robot.to_q(res.x), terrain


def test_a_point_contact_puts_its_foot_sphere_on_the_hold():
    robot, kin, contacts, q, terrain = standing("climber", flat_ground(0, spacing=0.1))
    radius = robot.contact_geometry["fl"].radius
    assert radius == pytest.approx(0.02)  # from the collision sphere of fl_foot
    for p in robot.limb_positions(q).values():
        assert p[2] == pytest.approx(radius, abs=1e-6)  # centre one radius above the ground


def test_a_sole_lies_flat_on_its_hold_with_the_holds_heading():
    terrain = flat_ground(0, spacing=0.1)
    robot, kin, contacts, q, terrain = standing("talos", terrain)
    robot.limb_positions(q)
    for limb in ("left_foot", "right_foot"):
        M = robot.data.oMf[robot.limb_frame(limb)]
        R = hold_frame(terrain.hold(contacts[limb]).normal)
        assert np.allclose(M.rotation, R, atol=1e-6)
        corners = robot.contact_geometry[limb].local_points @ M.rotation.T + M.translation
        assert np.allclose(corners[:, 2], 0.0, atol=1e-6)


def test_two_flat_soles_on_level_ground_have_the_hull_of_their_eight_corners():
    terrain = flat_ground(0, spacing=0.1)
    robot, kin, contacts, q, terrain = standing("talos", terrain)
    stance = kin.equilibrium_stance()
    assert len(stance.contacts) == 8
    region = project_region(stance, eps=1e-8)
    corners = np.array([c.position[:2] for c in stance.contacts])
    hull = convex_hull(corners)
    # Side by side and aligned, the soles' outer corners make a rectangle.
    assert polygon_area(hull) == pytest.approx(float(np.ptp(corners[:, 0]) * np.ptp(corners[:, 1])))
    assert polygon_area(region.inner) == pytest.approx(polygon_area(hull), rel=1e-4)


def test_surface_contacts_need_three_coplanar_convex_corners():
    with pytest.raises(ModelDataError):
        ContactGeometry("f", ((0, 0, 0), (1, 0, 0)))
    with pytest.raises(ModelDataError):
        ContactGeometry("f", ((0, 0, 0), (1, 0, 0), (0, 1, 0.01)))
    with pytest.raises(ModelDataError):
        ContactGeometry("f", ((0, 0, 0), (0, 1, 0), (1, 0, 0)))  # clockwise
    with pytest.raises(ModelDataError):
        ContactGeometry("f", radius=-1.0)


def test_standing_on_the_contact_features_only_is_accepted():
    for name in ("climber", "solo12", "hyq", "talos"):
        terrain = flat_ground(0, spacing=0.06)
        robot, kin, contacts, q, terrain = standing(name, terrain)
        checker = CollisionChecker(robot, terrain)
        assert not checker.in_collision(q, stance_features(terrain, contacts)), name


def test_a_swing_foot_two_centimetres_under_the_ground_is_rejected():
    terrain = flat_ground(0, spacing=0.06)
    robot, kin, contacts, q, terrain = standing("solo12", terrain)
    # The fl foot on a hold 2 cm below the ground, 4 cm from a real hold.
    sunk = terrain.hold(contacts["fl"])
    fake = Terrain(terrain.holds + (Hold((sunk.position[0] + 0.04, sunk.position[1], -0.02),
                                         (0, 0, 1), 0.7),), terrain.boxes)
    moved = dict(contacts, fl=len(terrain.holds))
    res = project_to_manifold(StanceKinematics(robot, fake, moved), robot.to_x(q),
                              max_iterations=200)
    assert res.success
    q2 = robot.to_q(res.x)
    checker = CollisionChecker(robot, terrain)
    rest = {k: v for k, v in contacts.items() if k != "fl"}
    features = stance_features(terrain, rest)
    assert checker.in_collision(q2, features)
    # ... even while it is touching down at the nearby hold.
    features["fl"] = [sunk]
    assert checker.in_collision(q2, features)


def test_a_sole_tilted_by_five_degrees_is_rejected():
    terrain = flat_ground(0, spacing=0.06)
    robot, kin, contacts, q, terrain = standing("talos", terrain)
    hold = terrain.hold(contacts["left_foot"])
    a = math.radians(5.0)
    tilted = Hold(hold.position, (math.sin(a), 0.0, math.cos(a)), hold.friction)
    fake = Terrain(terrain.holds + (tilted,), terrain.boxes)
    res = project_to_manifold(
        StanceKinematics(robot, fake, dict(contacts, left_foot=len(terrain.holds))),
        robot.to_x(q), max_iterations=200)
    assert res.success
    checker = CollisionChecker(robot, terrain)
    assert checker.in_collision(robot.to_q(res.x), stance_features(terrain, contacts))


def test_shins_through_a_wall_are_rejected():
    terrain = climbing_wall(11, steepness_deg=90.0)
    names = {h.name: i for i, h in enumerate(terrain.holds)}
    contacts = {"fl": names["h3_3"], "fr": names["h3_1"], "hl": names["h1_3"],
                "hr": names["h1_1"]}
    robot = load("climber")
    kin = StanceKinematics(robot, terrain, contacts)
    checker = CollisionChecker(robot, terrain)
    x = robot.to_x(robot.q_ref)
    x[:3] = (-0.25, -0.1, 0.72)  # behind the wall: every leg reaches through it
    x[3:6] = (0.0, -1.396, 0.0)
    res = project_to_manifold(kin, x, max_iterations=300)
    assert res.success
    assert res.x[0] < -0.1
    assert checker.in_collision(robot.to_q(res.x), stance_features(terrain, contacts))


def test_the_chassis_through_the_ground_is_a_collision_whatever_stands():
    terrain = flat_ground(0, spacing=0.06)
    robot, kin, contacts, q, terrain = standing("climber", terrain)
    checker = CollisionChecker(robot, terrain)
    sunk = q.copy()
    sunk[2] -= 0.25
    assert checker.in_collision(sunk, stance_features(terrain, contacts))


def test_standing_soles_pass_and_sunk_soles_pass_only_within_the_tolerance():
    """A sole resting on its hold passes; sunk 2 mm it is within the penetration tolerance at
    its feature and passes; sunk 4 mm it does not (the exact rule's depth tests)."""
    sc = load_scenario("talos-walk")
    q, _ = find_start_configuration(sc)
    checker = CollisionChecker(sc.robot(), sc.terrain)
    features = stance_features(sc.terrain, sc.start_stance)
    assert not checker.in_collision(q, features)
    for drop, collides in ((0.002, False), (0.004, True)):
        sunk = q.copy()
        sunk[2] -= drop
        assert checker.in_collision(sunk, features) is collides


# A G1 swing from g7_5 to g8_4 (hold 82 to 92) planned with one SOCP per query, right foot on
# g6_4 (70): the left foot's 5 mm sphere at its heel is 0.37 mm into the ground, 2.4 cm from
# both soles' places. Its cap (1.9 mm across) fell between the sphere's 5 mm samples, and the
# plan failed verify.
G1_HEEL_IN_GROUND = [
    0.000105683, -0.100674569, 0.739971907, -0.015882539, -0.032946489, -0.017141778,
    0.999183884, -0.466545858, -0.094466804, 0.107432808, 0.594854497, -0.069184708,
    0.168281103, -0.17247937, 0.244156039, -0.068335593, 0.642196277, -0.408268064,
    -0.220301255, -0.00376977, 0.038223884, -0.011821699, -0.043386769, 0.243371318,
    0.007470792, 0.903042916, 0.015195641, -0.032425008, -0.004100108, 0.035512868,
    -0.216280366, 0.013431608, 0.883956914, 0.016057755, 0.026694972, 0.004562897]


def test_a_small_foot_sphere_into_the_ground_away_from_the_features_is_caught():
    sc = load_scenario("g1-walk")
    checker = CollisionChecker(sc.robot(), sc.terrain)
    features = {"right_foot": [sc.terrain.hold(70)],
                "left_foot": [sc.terrain.hold(82), sc.terrain.hold(92)]}
    q = np.array(G1_HEEL_IN_GROUND)
    assert checker.in_collision(q, features)
    assert checker.colliding_pairs(q, features) == [("left_ankle_roll_link_0", "terrain_ground")]


def _rule_without_culling(checker, features) -> bool:
    """Whether the feature rule finds a violation when every (end-body geometry, box) pair is
    judged, with no broad phase and no culling: each sphere by its exact verdict, each other
    geometry by the exact narrow-phase rule on the whole box."""
    oMg = checker.geometry_data.oMg
    for limb, holds in features.items():
        for g in checker.limb_bodies[limb]:
            M = oMg[g]
            for b in range(len(checker.terrain.boxes)):
                sphere = checker._sphere_verdict(limb, g, M, b, holds)
                if sphere is not None:
                    if not sphere[0]:
                        return True
                    continue
                if checker._exact_feature_violation(limb, g, b, M, holds) is not None:
                    return True
    return False


@pytest.mark.parametrize("name", ("climber-wall-90", "talos-stairs", "g1-walk", "go2-stones"))
def test_the_feature_rule_culls_nothing_it_would_reject(name):
    """Cheapest test first, and never laxer: the rule's broad phase (coal, over the end bodies'
    hulls and the box pieces) and the culling only skip work, so its verdict is the one of
    every end-body geometry judged against every whole box (start-stance perturbations, some
    with one limb swinging between its hold and another)."""
    import pinocchio as pin

    sc = load_scenario(name)
    robot = sc.robot()
    q0, _ = find_start_configuration(sc)
    checker = CollisionChecker(robot, sc.terrain)
    contacts = dict(sc.start_stance)
    rng = np.random.default_rng(5)
    rejected = 0
    for i in range(60):
        q = q0.copy()
        scale = (0.003, 0.01, 0.03)[i % 3]
        q[:3] += rng.normal(0.0, scale, 3)
        q[7:] = np.clip(q[7:] + rng.normal(0.0, 10 * scale, robot.n_joints), robot.lower,
                        robot.upper)
        features = stance_features(sc.terrain, contacts)
        if i % 2:
            limb = sorted(contacts)[i % len(contacts)]
            features[limb].append(sc.terrain.hold((contacts[limb] + 1) % len(sc.terrain.holds)))
        pin.updateGeometryPlacements(robot.model, checker._data, checker.geometry_model,
                                     checker.geometry_data, q)
        violates = bool(checker.feature_violations(features, first_only=True))
        assert violates == _rule_without_culling(checker, features)
        rejected += violates
        # The same verdict as the path without the first broad phase (every pair).
        assert checker.in_collision(q, features) == bool(checker.colliding_pairs(q, features))
    assert 5 < rejected < 55  # both verdicts occur: the test can fail


SHALLOW_COXA_Q = [
    0.006377372566, -0.232038838096, 0.590763290333, -0.131361936923, 0.665650135297,
    0.072687988252, 0.731006426286, -0.609651447016, -0.911126542426, 1.662914044719,
    -0.653106675074, -0.503139211952, 1.742747632234, -0.358927361181, -1.078762367286,
    1.764131067462, 0.999603181477, 0.541829631153, 2.598640507546
]
"""A climber-traverse configuration (seed 3 of a session-11 search, standing on holds 3, 18
and 16, fr swinging from hold 1 to 9) whose hl_coxa cylinder is 0.5 mm inside the box of ledge
2_3: coal's boolean query (GJK without contacts) reports the pair free."""


@pytest.mark.parametrize("simplified", [True, False])
def test_a_shallow_primitive_penetration_is_a_collision(simplified):
    """Both checkers report the coxa cylinder 0.5 mm inside a ledge (coal's signed distance),
    though coal's boolean query, the broad phase's, misses it: every pair is reported within
    the security margin and confirmed with contacts. verify found it (0.42 mm)."""
    import coal
    import pinocchio as pin

    scenario = load_scenario("climber-traverse")
    robot = scenario.robot()
    checker = CollisionChecker(robot, scenario.terrain, simplified=simplified)
    q = np.array(SHALLOW_COXA_Q)
    features = stance_features(scenario.terrain, {"fl": 3, "hl": 18, "hr": 16})
    features["fr"] = [scenario.terrain.hold(1), scenario.terrain.hold(9)]
    gm, gd = checker.geometry_model, pin.GeometryData(checker.geometry_model)
    k = next(k for k, p in enumerate(gm.collisionPairs)
             if {gm.geometryObjects[p.first].name, gm.geometryObjects[p.second].name}
             == {"hl_coxa_0", "terrain_ledge_2_3"})
    pin.updateGeometryPlacements(robot.model, robot.model.createData(), gm, gd, q)
    assert pin.computeDistance(gm, gd, k).min_distance < -4e-4
    boolean = coal.CollisionRequest()
    boolean.enable_contact = False
    a, b = (gm.collisionPairs[k].first, gm.collisionPairs[k].second)
    placed = [coal.Transform3s(gd.oMg[g].rotation, gd.oMg[g].translation) for g in (a, b)]
    assert not coal.collide(gm.geometryObjects[a].geometry, placed[0],
                            gm.geometryObjects[b].geometry, placed[1], boolean,
                            coal.CollisionResult())
    assert checker.in_collision(q, features)
    assert ("hl_coxa_0", "terrain_ledge_2_3") in checker.colliding_pairs(q, features)
