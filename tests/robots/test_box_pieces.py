"""Loose terrain boxes tiled by pieces (robots.collision.box_pieces): the pieces tile the box,
hug it, and change no verdict."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from robots import CollisionChecker, find_start_configuration, load_scenario
from robots.collision import MAX_BOX_PIECES, box_looseness, box_pieces, stance_features

ROUNDING: float = 1e-9
"""Rounding (m) allowed on piece corners and volumes."""


def _inside(points, centre, rotation, half, slack=ROUNDING):
    return np.all(np.abs((points - centre) @ rotation) <= half + slack, axis=1)


@settings(max_examples=60, deadline=None)
@given(rotation=st.lists(st.floats(-math.pi, math.pi), min_size=3, max_size=3),
       half=st.lists(st.floats(0.005, 3.0), min_size=3, max_size=3),
       looseness=st.floats(0.01, 0.5), seed=st.integers(0, 2 ** 16))
def test_pieces_tile_the_box_and_hug_it(rotation, half, looseness, seed):
    R = pin.exp3(np.array(rotation))
    half = np.array(half)
    centre = np.array([0.3, -1.0, 2.0])
    pieces = box_pieces(centre, R, half, looseness)
    assert 1 <= len(pieces) <= MAX_BOX_PIECES
    # Equal pieces inside the box whose volumes add up to it: a tiling.
    volume = sum(float(np.prod(2 * h)) for _, h in pieces)
    assert volume == pytest.approx(float(np.prod(2 * half)), rel=1e-9)
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)])
    for c, h in pieces:
        corners = c + (signs * h) @ R.T
        assert _inside(corners, centre, R, half).all()
    # Every point of the box is in a piece.
    rng = np.random.default_rng(seed)
    points = centre + (rng.uniform(-1, 1, (200, 3)) * half) @ R.T
    covered = np.zeros(len(points), dtype=bool)
    for c, h in pieces:
        covered |= _inside(points, c, R, h)
    assert covered.all()
    # Each piece hugs the box as asked, unless the count ran out.
    if len(pieces) * 2 <= MAX_BOX_PIECES:
        assert box_looseness(R, pieces[0][1]) <= looseness + ROUNDING


def test_an_axis_aligned_box_stays_whole():
    pieces = box_pieces(np.zeros(3), np.eye(3), np.array([3.0, 2.0, 0.05]), 0.01)
    assert len(pieces) == 1
    assert box_looseness(np.eye(3), np.array([3.0, 2.0, 0.05])) == 0.0


def test_the_80_degree_wall_is_cut_and_the_verdicts_are_those_of_the_whole_boxes():
    sc = load_scenario("climber-wall")
    robot = sc.robot()
    cut = CollisionChecker(robot, sc.terrain)
    whole = CollisionChecker(robot, sc.terrain, split_boxes=False)
    wall = [b.name for b in sc.terrain.boxes].index("wall")
    assert len(whole.terrain_geoms) == len(sc.terrain.boxes)
    assert cut._piece_box.count(wall) > 1  # the tilted wall is in pieces: the test tests it
    q0, _ = find_start_configuration(sc)
    features = stance_features(sc.terrain, dict(sc.start_stance))
    rng = np.random.default_rng(3)
    rejected = 0
    for i in range(600):
        q = q0.copy()
        q[:3] += rng.normal(0.0, 0.02 if i % 2 else 0.2, 3)
        q[7:] = np.clip(q[7:] + rng.normal(0.0, 0.3, robot.n_joints), robot.lower,
                        robot.upper)
        active = features if i % 3 else {}
        verdict = cut.in_collision(q, active)
        assert verdict == whole.in_collision(q, active), i
        if i % 20 == 0:
            assert sorted(cut.colliding_pairs(q, active)) == sorted(
                whole.colliding_pairs(q, active))
        rejected += verdict
    assert 30 < rejected < 570  # both verdicts occur
