"""Rule 2 on the exact geometry (robots.collision's feature rule, planner.verify's terrain
check): a terrain box's edge crossing a limb's cylinder between surface samples is caught by
both, and a box just clear of it by neither."""

from __future__ import annotations

import itertools

import coal
import numpy as np
import pinocchio as pin
import pytest

from planner.verify.exact_penetration import ExactTerrain, bound_corners
from planner.verify.penetration import TerrainBoxes
from robots import CollisionChecker, find_start_configuration, load_scenario
from robots.collision import (
    ConvexPolygon,
    all_within_polygon,
    distance_to_polygon,
    stance_features,
    within_polygon,
)
from robots.physical_rules import FEATURE_RADIUS, PENETRATION_TOLERANCE, SURFACE_TOLERANCE
from robots.terrain import Box, Terrain


@pytest.fixture(scope="module")
def climber():
    sc = load_scenario("climber-wall")
    robot = sc.robot()
    q, _ = find_start_configuration(sc, seed=0)
    return sc, robot, q


def _tibia(robot, q):
    """The front-right tibia (a cylinder of the fr leg's end body) placed at q: its index,
    geometry, placement."""
    model, cm = robot.model, robot.collision_model
    data, gdata = model.createData(), pin.GeometryData(cm)
    pin.framesForwardKinematics(model, data, q)
    pin.updateGeometryPlacements(model, data, cm, gdata)
    g = cm.getGeometryId("fr_tibia_0")
    return g, cm.geometryObjects[g].geometry, gdata.oMg[g]


def _edge_box(M: pin.SE3, radius: float, depth: float) -> Box:
    """A 4 cm cube with one edge tangent to the tibia's side, at mid-length, and ``depth`` (m)
    inside it (negative: clear of it by that much): its two faces at 45° to the radius, so the
    cylinder's deepest part in the cube is depth/√2 deep."""
    axis = M.rotation[:, 2]          # the cylinder's axis
    out = M.rotation[:, 0]           # a radial direction
    along = np.cross(axis, out)      # the edge's direction, tangent to the side
    half = 0.02
    # The cube's frame: x towards the cylinder's axis turned 45° about `along`, so that an
    # edge (not a face) faces the cylinder.
    u = (out + axis) / np.sqrt(2.0)
    R = np.column_stack([u, along, np.cross(u, along)])
    # Where the edge crosses: at mid-length, between two rings of the cylinder's surface
    # samples (5 mm apart along its axis), which the sampled rule stepped over.
    edge_point = M.translation + (radius - depth) * out + 0.0025 * axis
    centre = edge_point + half * np.sqrt(2.0) * out        # the edge is the cube's nearest
    rotation = pin.log3(R)
    return Box(tuple(centre), (2 * half, 2 * half, 2 * half), tuple(rotation), name="edge")


def _for_verify(box: Box, shape, M: pin.SE3) -> tuple[TerrainBoxes, np.ndarray]:
    """``box`` as verify's terrain, and the shape's bounding-box corners placed at M."""
    boxes = TerrainBoxes(np.array([box.center]), np.array([box.rotation_matrix()]),
                         np.array([box.size]) / 2)
    return boxes, bound_corners(shape) @ M.rotation.T + M.translation


@pytest.mark.parametrize("depth,violates", [(0.001, True), (0.0005, True), (-0.001, False)])
def test_a_box_edge_into_a_tibia_is_a_collision_for_planner_and_verify(climber, depth, violates):
    sc, robot, q = climber
    g, shape, M = _tibia(robot, q)
    box = _edge_box(M, shape.radius, depth)
    terrain = Terrain(sc.terrain.holds, (box,))
    features = stance_features(terrain, sc.start_stance)
    # The crossing is more than the feature radius from the fr foot's contact point.
    foot = terrain.hold(sc.start_stance["fr"]).r
    assert np.linalg.norm(M.translation - foot) > FEATURE_RADIUS + 0.05
    checker = CollisionChecker(robot, terrain)
    assert checker.in_collision(q, features) is violates
    boxes, corners = _for_verify(box, shape, M)
    hold_points = [terrain.hold(h).r[None, :] for h in sc.start_stance.values()]
    verdict = ExactTerrain(boxes).pair_verdict(shape, M, corners, 0, hold_points)
    if violates:
        assert verdict is not None and verdict.violation
        assert verdict.outside_depth == pytest.approx(depth / np.sqrt(2.0), abs=2e-5)
    else:
        assert verdict is None


def test_a_part_deeper_than_the_penetration_tolerance_is_refused_even_at_a_feature(climber):
    sc, robot, q = climber
    g, shape, M = _tibia(robot, q)
    box = _edge_box(M, shape.radius, np.sqrt(2.0) * (PENETRATION_TOLERANCE + 0.001))
    boxes, corners = _for_verify(box, shape, M)
    at_the_crossing = [(M.translation + shape.radius * M.rotation[:, 0]
                        + 0.0025 * M.rotation[:, 2])[None, :]]
    verdict = ExactTerrain(boxes).pair_verdict(shape, M, corners, 0, at_the_crossing)
    assert verdict is not None and verdict.violation
    assert verdict.depth == pytest.approx(PENETRATION_TOLERANCE + 0.001, abs=2e-5)
    shallow = _edge_box(M, shape.radius, np.sqrt(2.0) * 0.002)  # 2 mm at a feature: allowed
    boxes, _ = _for_verify(shallow, shape, M)
    verdict = ExactTerrain(boxes).pair_verdict(shape, M, corners, 0, at_the_crossing)
    assert verdict is not None and not verdict.violation
    assert verdict.depth == pytest.approx(0.002, abs=2e-5) and verdict.depth > SURFACE_TOLERANCE


@pytest.mark.parametrize("scenario", ["climber-wall", "talos-walk"])
def test_the_cell_test_agrees_with_the_cells_corners(scenario):
    """The planner's test of a cell against a limb's feature (scalar in the box's frame for a
    point feature, by the cell's corners in the sole's frames and the polygon tables for a
    sole) against the definition computed here: every one of the cell's 8 corners within the
    radius of the feature on one hold, on random cells around each foot, of every size from
    the rule's resolution to a few feature radii."""
    sc = load_scenario(scenario)
    robot = sc.robot()
    q, _ = find_start_configuration(sc, seed=0)
    checker = CollisionChecker(robot, sc.terrain)
    features = stance_features(sc.terrain, sc.start_stance)
    checker.in_collision(q, features)  # places the end frames at q
    rng = np.random.default_rng(11)
    radius = FEATURE_RADIUS
    model = robot.model
    data = model.createData()
    pin.framesForwardKinematics(model, data, q)

    def near_in_world(limb, hold, points):
        """The definition in world coordinates, with this test's own kinematics: a point
        contact's point (where q puts it) and its hold both within the radius; a sole's
        polygon where q puts it and where the hold places it both within the radius
        (``distance_to_polygon``, a formula of its own)."""
        geometry = robot.contact_geometry[limb]
        M = data.oMf[robot.limb_frames[limb]]
        if geometry.is_surface:
            placed = geometry.local_points @ M.rotation.T + M.translation
            target = (geometry.local_points @ geometry.target_rotation(hold).T
                      + geometry.target_position(hold))
            return ((distance_to_polygon(points, placed) <= radius)
                    & (distance_to_polygon(points, target) <= radius))
        contact = M.rotation @ geometry.centre + M.translation - geometry.radius * hold.nu
        return ((np.linalg.norm(points - contact, axis=1) <= radius)
                & (np.linalg.norm(points - hold.r, axis=1) <= radius))
    unit = np.array(list(itertools.product((0.0, 1.0), repeat=3)))
    agreed = {True: 0, False: 0}
    for limb, holds in features.items():
        for b in range(len(sc.terrain.boxes)):
            test = checker._cell_test(limb, holds, b, radius)
            R, c = checker._box_rotation[b], checker._box_centre[b]
            foot = (holds[0].r - c) @ R
            for _ in range(60):
                size = np.exp(rng.uniform(np.log(5e-4), np.log(3 * radius), 3))
                a = foot + rng.normal(0.0, radius, 3) - 0.5 * size
                z = a + size
                corners = c + (a + unit * (z - a)) @ R.T
                want = any(bool(np.all(near_in_world(limb, hold, corners)))
                           for hold in holds)
                assert test(a, z) is want
                agreed[want] += 1
    assert agreed[True] > 10 and agreed[False] > 10  # both verdicts were exercised


def test_all_within_polygon_is_every_point_within_it():
    """The cell test's set answer (cheap exits first: a point too high, one beyond an edge's
    line by more than the radius, all points inside) is ``within_polygon`` on every point, on
    random convex polygons (rectangles and hexagons) and point sets around them, in and out
    of the plane, with both answers exercised."""
    rng = np.random.default_rng(7)
    answers = {True: 0, False: 0}
    for _ in range(400):
        k = int(rng.choice([4, 6]))
        angles = np.sort(rng.uniform(0.0, 2.0 * np.pi, k)) if k == 6 else \
            np.array([0.25, 0.75, 1.25, 1.75]) * np.pi
        scale = rng.uniform(0.02, 0.15, 2)
        corners = np.column_stack([scale[0] * np.cos(angles), scale[1] * np.sin(angles),
                                   np.full(k, rng.normal(0.0, 0.01))])
        polygon = ConvexPolygon.of(corners)
        radius = float(rng.uniform(0.005, 0.03))
        n = int(rng.integers(1, 9))
        points = rng.normal(0.0, 1.0, (n, 3)) * np.r_[0.7 * scale, 0.4 * radius]
        points[:, 2] += polygon.z0
        want = bool(np.all(within_polygon(points, polygon, radius)))
        assert all_within_polygon(points, polygon, radius) is want
        answers[want] += 1
        nan = points.copy()
        nan[0, 2] = np.nan  # a NaN height fails the set, as within_polygon says
        assert all_within_polygon(nan, polygon, radius) is bool(
            np.all(within_polygon(nan, polygon, radius))) is False
    assert min(answers.values()) > 50, answers
    square = ConvexPolygon.of(np.array([[-0.1, -0.1, 0.0], [0.1, -0.1, 0.0], [0.1, 0.1, 0.0],
                                        [-0.1, 0.1, 0.0]]))
    assert all_within_polygon(np.empty((0, 3)), square, 0.02)  # no points: none outside
    for point, inside in (([0.0, 0.0, 0.019], True), ([0.0, 0.0, 0.021], False),
                          ([0.119, 0.0, 0.0], True), ([0.121, 0.0, 0.0], False),
                          ([0.11, 0.11, 0.0], True), ([0.115, 0.115, 0.0], False)):
        p = np.array([point])
        assert all_within_polygon(p, square, 0.02) is inside
        assert bool(within_polygon(p, square, 0.02)[0]) is inside


@pytest.mark.parametrize("scenario", ["climber-wall-90", "talos-stairs"])
def test_witnesses_change_no_verdict_and_lie_on_the_geometry(scenario):
    """The exact rule's witnesses (coal's contact points on the geometry, FEATURE_WITNESSES)
    only shortcut the cells: on configurations pressed into the terrain (the start stance's,
    lowered by up to 6 mm, and bent a little or a lot), the rule with them refuses exactly
    what it refuses without them, and they settle some of its calls; and each witness point
    lies on its geometry (its signed distance to the
    placed shape is zero), so a violation it reports is a point of the robot. Compared on the
    whole query and on every feature pair coal reports (:meth:`CollisionChecker.
    feature_violations`)."""
    sc = load_scenario(scenario)
    robot = sc.robot()
    q0, _ = find_start_configuration(sc, seed=0)
    features = stance_features(sc.terrain, sc.start_stance)
    with_witnesses = CollisionChecker(robot, sc.terrain)
    without = CollisionChecker(robot, sc.terrain)
    without._witness_request = coal.CollisionRequest()  # no contacts asked: the cells alone
    # Count the calls the witnesses settled: those that asked no cell test at all.
    settled = []
    real = with_witnesses._cell_test
    calls = {"cells": 0}

    def counting_cell_test(*args):
        calls["cells"] += 1
        return real(*args)
    with_witnesses._cell_test = counting_cell_test
    real_rule = with_witnesses._exact_feature_violation

    def counting_rule(*args):
        before = calls["cells"]
        out = real_rule(*args)
        settled.append(out is not None and calls["cells"] == before
                       and out.depth < PENETRATION_TOLERANCE)
        return out
    with_witnesses._exact_feature_violation = counting_rule
    rng = np.random.default_rng(4)
    verdicts = []
    for k in range(80):
        q = q0.copy()
        q[2] -= rng.uniform(0.0, 0.006)
        q[7:] += rng.normal(0.0, 0.03 if k % 2 else 0.2, len(q) - 7)  # pressed; and bent
        a = with_witnesses.in_collision(q, features)
        assert a == without.in_collision(q, features)
        verdicts.append(a)
        # Every feature pair coal reports, judged by the rule (a query stops at its first
        # violation, which a cheaper test may find before the exact rule runs).
        assert ([(v.geometry, v.terrain) for v in with_witnesses.feature_violations(features)]
                == [(v.geometry, v.terrain) for v in without.feature_violations(features)])
    assert 0 < sum(verdicts) < len(verdicts)  # both verdicts exercised
    assert sum(settled) > 0  # the witnesses did settle some calls
    # Witness points on the geometry: the tibia (a cylinder) pressed 2 mm into a cube's edge.
    climber = load_scenario("climber-wall")
    q, _ = find_start_configuration(climber, seed=0)
    g, shape, M = _tibia(climber.robot(), q)
    box = _edge_box(M, shape.radius, 0.002)
    result = coal.CollisionResult()
    coal.collide(shape, coal.Transform3s(M.rotation, M.translation),
                 coal.Box(*box.size), coal.Transform3s(box.rotation_matrix(), np.array(box.center)),
                 with_witnesses._witness_request, result)
    assert result.numContacts() > 0
    for contact in result.getContacts():
        p = (np.asarray(contact.getNearestPoint1()) - M.translation) @ M.rotation
        on_side = abs(np.hypot(p[0], p[1]) - shape.radius) < 1e-6
        on_cap = abs(abs(p[2]) - shape.halfLength) < 1e-6
        assert on_side or on_cap
