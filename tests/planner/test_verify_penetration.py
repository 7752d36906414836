"""The verifier's penetration test (planner.verify.penetration) against brute force: the
cells and the broad phase skip only samples that cannot be deep in any box."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from planner.verify.penetration import SampledGeometry, TerrainBoxes, deep_samples


def _boxes(rng: np.random.Generator, count: int) -> TerrainBoxes:
    centres = rng.uniform(-0.5, 0.5, (count, 3))
    centres[0] = 0.0
    rotations = np.array([pin.exp3(rng.normal(0.0, 1.0, 3)) for _ in range(count)])
    halves = rng.uniform(0.02, 0.3, (count, 3))
    halves[0] = 0.15
    return TerrainBoxes(centres, rotations, halves)


def _brute_force(points: np.ndarray, M: pin.SE3, boxes: TerrainBoxes, threshold: float
                 ) -> tuple[np.ndarray, np.ndarray]:
    world = points @ M.rotation.T + M.translation
    depth = boxes.depth(world)
    deep = depth > threshold
    return world[deep], depth[deep]


@pytest.mark.parametrize("seed", range(12))
def test_deep_samples_match_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    boxes = _boxes(rng, int(rng.integers(1, 12)))
    # A body's surface samples: a noisy ellipsoid shell, some inside the boxes.
    directions = rng.normal(0.0, 1.0, (3000, 3))
    directions /= np.linalg.norm(directions, axis=1)[:, None]
    points = directions * rng.uniform(0.05, 0.4, 3) + rng.normal(0.0, 0.005, (3000, 3))
    geometry = SampledGeometry.of(points)
    assert sum(len(m) for m in geometry.cluster_members) == len(points)
    for threshold in (1e-4, 0.0, 0.02):
        M = pin.SE3(pin.exp3(rng.normal(0.0, 1.0, 3)), rng.uniform(-0.1, 0.1, 3))
        got_p, got_d = deep_samples([geometry], [M], boxes, threshold)
        want_p, want_d = _brute_force(points, M, boxes, threshold)
        assert len(want_p) > 0  # the first box, at the origin, cuts the shell
        order_got, order_want = np.lexsort(got_p.T), np.lexsort(want_p.T)
        np.testing.assert_allclose(got_p[order_got], want_p[order_want], atol=1e-12)
        np.testing.assert_allclose(got_d[order_got], want_d[order_want], atol=1e-12)


def test_inside_depth_is_depth_inside_boxes() -> None:
    rng = np.random.default_rng(7)
    boxes = _boxes(rng, 6)
    points = rng.uniform(-0.8, 0.8, (5000, 3))
    depth, inside = boxes.depth(points), boxes.inside_depth(points)
    assert np.any(depth > 0)
    np.testing.assert_allclose(inside[depth > 0], depth[depth > 0], atol=1e-12)
    assert np.all(inside[depth <= 0] <= 1e-12)


def test_signed_distances_match_one_point_form() -> None:
    rng = np.random.default_rng(3)
    boxes = _boxes(rng, 5)
    points = rng.uniform(-0.8, 0.8, (40, 3))
    which = np.array([True, False, True, True, False])
    table = boxes.signed_distances(points, which)
    for n, p in enumerate(points):
        np.testing.assert_allclose(table[:, n], boxes.signed_distance(p)[which], atol=1e-12)
