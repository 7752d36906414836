"""Terrain boxes and contact-feature distances for ``verify``'s rule 2
(:mod:`planner.verify.exact_penetration` checks the exact geometry against the boxes)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin


@dataclass(frozen=True)
class TerrainBoxes:
    """Terrain boxes: centres (k × 3, m), rotations (k × 3 × 3), half sizes (k × 3, m)."""

    centers: np.ndarray
    rotations: np.ndarray
    halves: np.ndarray

    @classmethod
    def from_plan(cls, boxes: list[dict]) -> TerrainBoxes:
        """The plan's ``boxes`` (center, full size, rotation vector)."""
        c = np.array([b["center"] for b in boxes], dtype=float).reshape(-1, 3)
        h = np.array([b["size"] for b in boxes], dtype=float).reshape(-1, 3) / 2
        R = np.array([pin.exp3(np.asarray(b.get("rotation", [0, 0, 0]), dtype=float))
                      for b in boxes]).reshape(-1, 3, 3)
        return cls(c, R, h)

    def depth(self, points: np.ndarray, which: np.ndarray | None = None) -> np.ndarray:
        """Largest depth (m) of each point inside any box (≤ 0 outside: minus the distance),
        over the boxes selected by the boolean mask ``which`` (default all)."""
        out = np.full(len(points), -np.inf)
        for k, (c, R, h) in enumerate(zip(self.centers, self.rotations, self.halves,
                                          strict=True)):
            if which is not None and not which[k]:
                continue
            local = np.abs((points - c) @ R) - h
            outside = np.sqrt(np.einsum("ij,ij->i", *(2 * [np.maximum(local, 0.0)])))
            inside = np.minimum(local.max(axis=1), 0.0)
            out = np.maximum(out, -(outside + inside))
        return out

    def signed_distance(self, point: np.ndarray) -> np.ndarray:
        """Signed distance (m) of one point to each box (negative inside)."""
        local = np.abs(np.einsum("kji,kj->ki", self.rotations, point - self.centers)) - self.halves
        return (np.linalg.norm(np.maximum(local, 0.0), axis=1)
                + np.minimum(local.max(axis=1), 0.0))


def distance_to_polygon(points: np.ndarray, polygon: np.ndarray) -> np.ndarray:
    """Distance (m) of 3-D points to a planar convex polygon (k × 3, counter-clockwise about
    its normal), the polygon being a filled surface."""
    centroid = polygon.mean(axis=0)
    normal = np.cross(polygon[1] - polygon[0], polygon[2] - polygon[0])
    normal /= np.linalg.norm(normal)
    height = (points - centroid) @ normal
    inside = np.ones(len(points), dtype=bool)
    edge = np.full(len(points), np.inf)
    for a, b in zip(polygon, np.roll(polygon, -1, axis=0), strict=True):
        ab = b - a
        inside &= (np.cross(ab, points - a) @ normal) >= 0
        t = np.clip((points - a) @ ab / float(ab @ ab), 0.0, 1.0)
        edge = np.minimum(edge, np.linalg.norm(points - (a + t[:, None] * ab), axis=1))
    return np.where(inside, np.abs(height), edge)
