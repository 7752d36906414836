"""Rule 2, robot against terrain, on the exact geometry: coal's narrow phase against boxes.

A point is deeper than t inside a terrain box exactly when it lies inside the box shrunk by t on
every side. So whether any part of a robot geometry (a primitive as a solid, a mesh as its
triangles) is deeper than t is one boolean ``coal.collide`` of the geometry with the shrunk
box, and the depth of its deepest part is found by bisection on t. Where a part deeper than
SURFACE_TOLERANCE lies is found by splitting the shrunk box (in its own frame) into cells: a
cell that the geometry does not touch holds none of it; a cell whose every corner lies within
FEATURE_RADIUS of one active contact feature lies wholly within it (the distance to a point or
to a convex polygon is convex, so its largest value over a cell is at a corner); a cell no
larger than LOCATION_RESOLUTION that the geometry touches is judged by its centre.

This replaces surface samples (5 mm apart), which a terrain box's edge can cross between:
an independent exact check found climber tibias up to 1.3 mm inside ledges and an ANYmal foot
cylinder 0.55 mm inside a stair's nose that the samples missed (docs/NOTES.md, session 23).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from robots.physical_rules import (
    FEATURE_LOCATION_RESOLUTION,
    FEATURE_RADIUS,
    PENETRATION_TOLERANCE,
    SURFACE_TOLERANCE,
)

from .penetration import TerrainBoxes, distance_to_polygon

LOCATION_RESOLUTION: float = FEATURE_LOCATION_RESOLUTION
"""Largest cell (m, any side) in which a deep part's place is judged by the cell's centre: a
deep part within FEATURE_RADIUS plus half this cell's diagonal of a feature may pass (the
rule's :data:`robots.physical_rules.FEATURE_LOCATION_RESOLUTION`)."""

CELL_FLOOR: float = 1e-9
"""Least side (m) of a cell handed to coal: a flat geometry (a planar mesh) has a bounding box
of no thickness, which must still be tested."""

DEPTH_RESOLUTION: float = 1e-6
"""Bisection stops when the depth (m) is known to this."""

MAX_CELLS: int = 20000
"""Cells examined per geometry and box before a deep part not shown to be within a feature's
reach is reported as a violation (never reached on the shipped scenarios' plans)."""

_REQUEST = coal.CollisionRequest()


@dataclass(frozen=True)
class PairVerdict:
    """One robot geometry against one terrain box.

    Attributes:
        depth: depth (m) of the geometry's deepest part in the box (0 when none is deeper
            than SURFACE_TOLERANCE).
        violation: whether rule 2 is broken (deeper than PENETRATION_TOLERANCE anywhere, or
            deeper than SURFACE_TOLERANCE away from every active feature).
        outside_depth: the depth (m) of the deepest part found away from the features (0 when
            every deep part is within their reach).
        at: the centre (world, m) of the cell holding that part, or ``None``.
    """

    depth: float
    violation: bool
    outside_depth: float = 0.0
    at: tuple[float, float, float] | None = None


_UNIT_CORNERS = np.array([[i, j, m] for i in (0, 1) for j in (0, 1) for m in (0, 1)],
                         dtype=float)


def bound_corners(shape) -> np.ndarray:
    """The 8 corners (m, the shape's own frame) of a coal shape's local bounding box:
    :meth:`ExactTerrain.pair_verdict` takes them placed in the world."""
    shape.computeLocalAABB()
    low = np.array(shape.aabb_local.min_, dtype=float)
    high = np.array(shape.aabb_local.max_, dtype=float)
    return low + _UNIT_CORNERS * (high - low)


class ExactTerrain:
    """The terrain boxes for exact queries (:func:`pair_verdict`)."""

    def __init__(self, boxes: TerrainBoxes):
        self.boxes = boxes

    def _touches(self, shape, tf: coal.Transform3s, k: int, lo: np.ndarray,
                 hi: np.ndarray) -> bool:
        """Whether ``shape`` (placed by ``tf``) touches the cell [lo, hi] of box k's frame."""
        if np.any(hi < lo):
            return False  # clipped away
        R, c = self.boxes.rotations[k], self.boxes.centers[k]
        centre = c + R @ (0.5 * (lo + hi))
        size = np.maximum(hi - lo, CELL_FLOOR)  # a flat geometry's bound has no thickness
        cell = coal.Box(float(size[0]), float(size[1]), float(size[2]))
        return coal.collide(shape, tf, cell, coal.Transform3s(R, centre), _REQUEST,
                            coal.CollisionResult()) > 0

    def _depth(self, shape, tf, k: int, lo: np.ndarray, hi: np.ndarray, deeper: float) -> float:
        """Depth (m) of the shape's deepest part inside box k within the cell [lo, hi], known
        to exceed ``deeper``: bisection on the shrunk box intersected with the cell."""
        h = self.boxes.halves[k]
        low, high = deeper, float(np.min(h))
        while high - low > DEPTH_RESOLUTION:
            t = 0.5 * (low + high)
            if self._touches(shape, tf, k, np.maximum(lo, -(h - t)), np.minimum(hi, h - t)):
                low = t
            else:
                high = t
        return low

    def pair_verdict(self, shape, M: pin.SE3, corners: np.ndarray, k: int,
                     features: Sequence[np.ndarray]) -> PairVerdict | None:
        """Rule 2 for one geometry (``shape``, placed at ``M``, inside the box whose world
        ``corners`` (8 × 3) are given: its local bounding box placed) against box k, the
        active features being points (1 × 3) or polygons (k × 3), world (m). ``None`` when no
        part is deeper than SURFACE_TOLERANCE."""
        h, R, c = self.boxes.halves[k], self.boxes.rotations[k], self.boxes.centers[k]
        if np.any(h <= SURFACE_TOLERANCE):
            return None  # too thin for any point to be that deep
        tf = coal.Transform3s(M.rotation, M.translation)
        local = (corners - c) @ R  # the geometry's bound in the box's frame
        lo = np.maximum(local.min(axis=0), -(h - SURFACE_TOLERANCE))
        hi = np.minimum(local.max(axis=0), h - SURFACE_TOLERANCE)
        if not self._touches(shape, tf, k, lo, hi):
            return None
        too_deep = bool(np.all(h > PENETRATION_TOLERANCE) and self._touches(
            shape, tf, k, np.maximum(lo, -(h - PENETRATION_TOLERANCE)),
            np.minimum(hi, h - PENETRATION_TOLERANCE)))
        depth = self._depth(shape, tf, k, lo, hi,
                            PENETRATION_TOLERANCE if too_deep else SURFACE_TOLERANCE)
        outside = self._outside_cells(shape, tf, k, lo, hi, features, first_only=True)
        if not outside:
            return PairVerdict(depth, too_deep)
        # The deepest part away from the features: bisection on the depth t, each step asking
        # whether a part deeper than t lies away from them.
        low, high = SURFACE_TOLERANCE, depth + DEPTH_RESOLUTION
        where = outside[0]
        while high - low > DEPTH_RESOLUTION:
            t = 0.5 * (low + high)
            found = self._outside_cells(shape, tf, k, np.maximum(lo, -(h - t)),
                                        np.minimum(hi, h - t), features, first_only=True)
            if found:
                low, where = t, found[0]
            else:
                high = t
        a, b = where
        return PairVerdict(depth, True, low, tuple((c + R @ (0.5 * (a + b))).tolist()))

    def _outside_cells(self, shape, tf, k: int, lo: np.ndarray, hi: np.ndarray,
                       features: Sequence[np.ndarray], first_only: bool = False
                       ) -> list[tuple[np.ndarray, np.ndarray]]:
        """The cells of [lo, hi] (box k's frame, within the box shrunk by SURFACE_TOLERANCE)
        holding a part of the shape away from every feature (see the module docstring); none
        when every part lies within FEATURE_RADIUS of one."""
        R, c = self.boxes.rotations[k], self.boxes.centers[k]
        stack = [(lo, hi)]
        found: list[tuple[np.ndarray, np.ndarray]] = []
        cells = 0
        while stack:
            a, b = stack.pop()
            cells += 1
            if cells > MAX_CELLS:
                return found + [(a, b)]  # not resolved: reported, not passed
            if not self._touches(shape, tf, k, a, b):
                continue
            corners = c + (a + _UNIT_CORNERS * (b - a)) @ R.T
            if any(float(np.max(_distance(corners, f))) <= FEATURE_RADIUS for f in features):
                continue
            size = b - a
            axis = int(np.argmax(size))
            if size[axis] <= LOCATION_RESOLUTION:
                middle = c + R @ (0.5 * (a + b))
                if all(float(_distance(middle[None, :], f)[0]) > FEATURE_RADIUS
                       for f in features):
                    found.append((a, b))
                    if first_only:
                        return found
                continue
            split = a[axis] + 0.5 * size[axis]
            b1, a2 = b.copy(), a.copy()
            b1[axis] = a2[axis] = split
            stack += [(a2, b), (a, b1)]
        return found


def _distance(points: np.ndarray, feature: np.ndarray) -> np.ndarray:
    """Distance (m) of points to a feature: a point (1 × 3) or a filled convex polygon."""
    if len(feature) == 1:
        return np.linalg.norm(points - feature[0], axis=1)
    return distance_to_polygon(points, feature)
