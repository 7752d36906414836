"""verify's exact rule 2 (planner.verify.exact_penetration) against a second formulation:
the depth of a solid cylinder in a box from a dense grid of its interior points."""

from __future__ import annotations

import coal
import numpy as np
import pinocchio as pin
import pytest

from planner.verify.exact_penetration import ExactTerrain, bound_corners
from planner.verify.penetration import TerrainBoxes
from robots.physical_rules import SURFACE_TOLERANCE

GRID = 0.0004
"""Spacing (m) of the cylinder's interior grid: the grid's depth is within GRID·√3/2 of the
solid's."""


def _cylinder_grid(radius: float, half: float) -> np.ndarray:
    axis = np.arange(-radius, radius + GRID / 2, GRID)
    x, y, z = np.meshgrid(axis, axis, np.arange(-half, half + GRID / 2, GRID), indexing="ij")
    pts = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    return pts[np.hypot(pts[:, 0], pts[:, 1]) <= radius]


@pytest.mark.parametrize("seed", range(8))
def test_the_exact_depth_matches_a_dense_grid_of_the_solid(seed: int) -> None:
    rng = np.random.default_rng(seed)
    radius, half = 0.008, 0.012
    shape = coal.Cylinder(radius, 2 * half)
    grid = _cylinder_grid(radius, half)
    R_box = pin.exp3(rng.normal(0.0, 1.0, 3))
    halves = rng.uniform(0.02, 0.05, 3)
    boxes = TerrainBoxes(np.zeros((1, 3)), R_box[None], halves[None])
    # The cylinder's centre just outside a random face, pushed in by up to 4 mm.
    face = int(rng.integers(3))
    normal = R_box[:, face] * rng.choice([-1.0, 1.0])
    R = pin.exp3(rng.normal(0.0, 1.0, 3))
    extent = float(np.max(np.abs(np.array([radius, radius, half]) @ np.abs(R.T @ normal))))
    # The cylinder's support along the normal: its centre at the face plus that, less a push.
    support = radius * np.linalg.norm((R.T @ normal)[:2]) + half * abs((R.T @ normal)[2])
    push = rng.uniform(0.0005, 0.004)
    centre = normal * (halves[face] + support - push) + R_box @ (rng.uniform(-0.3, 0.3, 3)
                                                                 * halves * (np.arange(3) != face))
    M = pin.SE3(R, centre)
    want = float(np.max(boxes.depth(grid @ R.T + centre)))
    corners = bound_corners(shape) @ R.T + centre
    verdict = ExactTerrain(boxes).pair_verdict(shape, M, corners, 0, [])
    assert extent > 0
    if want <= SURFACE_TOLERANCE - GRID:
        assert verdict is None
        return
    assert verdict is not None and verdict.violation  # no features: any deep part is away
    assert verdict.depth == pytest.approx(want, abs=GRID)
    assert verdict.outside_depth == pytest.approx(verdict.depth, abs=1e-5)


def test_a_deep_part_within_a_features_reach_passes_and_beyond_it_does_not() -> None:
    """A 1 cm cube's corner region 2 mm into the ground: with a feature point at the deep
    part it passes; with the feature 5 cm away it is a violation away from the features."""
    boxes = TerrainBoxes(np.array([[0.0, 0.0, -0.5]]), np.eye(3)[None], np.array([[1.0, 1.0, 0.5]]))
    shape = coal.Box(0.01, 0.01, 0.01)
    M = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.005 - 0.002]))
    corners = np.array([[i, j, m] for i in (-0.005, 0.005) for j in (-0.005, 0.005)
                        for m in (-0.005, 0.005)]) + M.translation
    exact = ExactTerrain(boxes)
    near = exact.pair_verdict(shape, M, corners, 0, [np.zeros((1, 3))])
    assert near is not None and not near.violation
    assert near.depth == pytest.approx(0.002, abs=1e-5)
    far = exact.pair_verdict(shape, M, corners, 0, [np.array([[0.05, 0.0, 0.0]])])
    assert far is not None and far.violation
    assert far.outside_depth == pytest.approx(0.002, abs=1e-5)


def test_a_flat_mesh_deep_in_a_box_is_seen() -> None:
    """A planar mesh parallel to a box face has a bounding box of no thickness: it is still
    tested (it passed at any depth when a cell of zero side was taken for an empty one)."""
    mesh = coal.BVHModelOBBRSS()
    mesh.beginModel(2, 4)
    mesh.addVertices(np.array([[-0.01, -0.01, 0.0], [0.01, -0.01, 0.0], [0.01, 0.01, 0.0],
                               [-0.01, 0.01, 0.0]]))
    mesh.addTriangles(np.array([[0, 1, 2], [0, 2, 3]]))
    mesh.endModel()
    boxes = TerrainBoxes(np.array([[0.0, 0.0, -0.5]]), np.eye(3)[None],
                         np.array([[1.0, 1.0, 0.5]]))
    M = pin.SE3(np.eye(3), np.array([0.0, 0.0, -0.005]))
    corners = bound_corners(mesh) + M.translation
    verdict = ExactTerrain(boxes).pair_verdict(mesh, M, corners, 0, [])
    assert verdict is not None and verdict.violation
    assert verdict.depth == pytest.approx(0.005, abs=1e-5)


def test_a_sphere_just_past_the_penetration_tolerance_is_a_violation() -> None:
    """3.0002 mm at its own feature: the bisection starts at the tolerance, so the depth it
    reports may be the tolerance itself; the verdict says violation all the same."""
    boxes = TerrainBoxes(np.array([[0.0, 0.0, -0.5]]), np.eye(3)[None],
                         np.array([[1.0, 1.0, 0.5]]))
    sphere = coal.Sphere(0.02)
    M = pin.SE3(np.eye(3), np.array([0.0, 0.0, 0.02 - 0.0030002]))
    corners = np.array([[i, j, m] for i in (-0.02, 0.02) for j in (-0.02, 0.02)
                        for m in (-0.02, 0.02)]) + M.translation
    verdict = ExactTerrain(boxes).pair_verdict(sphere, M, corners, 0,
                                               [np.array([[0.0, 0.0, 0.0]])])
    assert verdict is not None and verdict.violation and verdict.outside_depth == 0.0
