"""Rule 2, robot against terrain: points sampled on the robot's surface, exact box distances.

Every collision geometry is sampled on its surface — mesh vertices and points along mesh edges,
parametric grids on spheres, capsules, cylinders, cones and boxes — at most
:data:`SAMPLE_SPACING` apart. The samples are placed with Pinocchio's geometry placements and
their signed distance to every terrain box is computed analytically (vectorised). The check is
exact at the samples: a terrain edge may poke into a face between samples by at most about
the spacing's sagitta, and a terrain box thinner than the spacing may pass between them.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

SAMPLE_SPACING: float = 0.005
"""Largest distance (m) between neighbouring surface samples of a robot geometry (along mesh
edges, on parametric surfaces)."""


class UnsupportedGeometry(Exception):
    """A collision geometry type the sampler does not know."""


def _circle(radius: float, spacing: float) -> np.ndarray:
    n = max(8, math.ceil(2 * math.pi * radius / spacing))
    a = np.linspace(0.0, 2 * math.pi, n, endpoint=False)
    return np.column_stack([radius * np.cos(a), radius * np.sin(a)])


def _disc(radius: float, spacing: float) -> np.ndarray:
    rings = [np.zeros((1, 2))]
    m = max(1, math.ceil(radius / spacing))
    rings += [_circle(radius * k / m, spacing) for k in range(1, m + 1)]
    return np.vstack(rings)


def _sphere(radius: float, spacing: float) -> np.ndarray:
    """Fibonacci points on a sphere, about one per spacing² of area."""
    n = max(20, math.ceil(4 * math.pi * radius ** 2 / spacing ** 2))
    k = np.arange(n) + 0.5
    z = 1 - 2 * k / n
    phi = math.pi * (1 + 5 ** 0.5) * k
    rho = np.sqrt(1 - z ** 2)
    return radius * np.column_stack([rho * np.cos(phi), rho * np.sin(phi), z])


def _side(radius_bottom: float, radius_top: float, half: float, spacing: float) -> np.ndarray:
    m = max(1, math.ceil(2 * half / spacing))
    rings = []
    for k in range(m + 1):
        t = k / m
        r = radius_bottom + (radius_top - radius_bottom) * t
        if r <= 0:
            rings.append(np.array([[0.0, 0.0, -half + 2 * half * t]]))
            continue
        c = _circle(r, spacing)
        rings.append(np.column_stack([c, np.full(len(c), -half + 2 * half * t)]))
    return np.vstack(rings)


def _box(half: np.ndarray, spacing: float) -> np.ndarray:
    axes = [np.linspace(-h, h, max(2, math.ceil(2 * h / spacing) + 1)) for h in half]
    out = []
    for i in range(3):
        j, k = [a for a in range(3) if a != i]
        u, v = np.meshgrid(axes[j], axes[k], indexing="ij")
        for sign in (-1.0, 1.0):
            face = np.zeros((u.size, 3))
            face[:, i] = sign * half[i]
            face[:, j], face[:, k] = u.ravel(), v.ravel()
            out.append(face)
    return np.unique(np.vstack(out), axis=0)


def _edges(vertices: np.ndarray, triangles: np.ndarray, spacing: float) -> np.ndarray:
    """Points along the edges of a triangle mesh, at most ``spacing`` apart (endpoints not
    included)."""
    if len(triangles) == 0:
        return np.zeros((0, 3))
    e = np.vstack([triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]])
    e = np.unique(np.sort(e, axis=1), axis=0)
    a, b = vertices[e[:, 0]], vertices[e[:, 1]]
    n = np.ceil(np.linalg.norm(b - a, axis=1) / spacing).astype(int)
    long = n > 1
    if not np.any(long):
        return np.zeros((0, 3))
    a, b, n = a[long], b[long], n[long]
    idx = np.repeat(np.arange(len(n)), n - 1)
    k = np.concatenate([np.arange(1, m) for m in n])
    t = (k / n[idx])[:, None]
    return a[idx] + t * (b[idx] - a[idx])


def surface_samples(geometry: object, spacing: float = SAMPLE_SPACING) -> np.ndarray:
    """Points (n × 3, m) on the surface of a coal geometry, in its own frame."""
    if isinstance(geometry, coal.Sphere):
        return _sphere(geometry.radius, spacing)
    if isinstance(geometry, coal.Box):
        return _box(np.asarray(geometry.halfSide, dtype=float), spacing)
    if isinstance(geometry, coal.Capsule):
        r, h = geometry.radius, geometry.halfLength
        s = _sphere(r, spacing)
        caps = np.vstack([s[s[:, 2] >= 0] + [0, 0, h], s[s[:, 2] < 0] - [0, 0, h]])
        return np.vstack([_side(r, r, h, spacing), caps])
    if isinstance(geometry, coal.Cylinder):
        r, h = geometry.radius, geometry.halfLength
        d = _disc(r, spacing)
        ends = [np.column_stack([d, np.full(len(d), z)]) for z in (-h, h)]
        return np.vstack([_side(r, r, h, spacing), *ends])
    if isinstance(geometry, coal.Cone):
        r, h = geometry.radius, geometry.halfLength
        d = _disc(r, spacing)
        return np.vstack([_side(r, 0.0, h, spacing), np.column_stack([d, np.full(len(d), -h)])])
    if isinstance(geometry, coal.Ellipsoid):
        return _sphere(1.0, spacing / max(geometry.radii)) * np.asarray(geometry.radii)
    if isinstance(geometry, coal.BVHModelBase):
        v = np.asarray(geometry.vertices(), dtype=float).reshape(-1, 3)
        tris = [geometry.tri_indices(i) for i in range(geometry.num_tris)]
        t = np.array([[tr[0], tr[1], tr[2]] for tr in tris], dtype=int).reshape(-1, 3)
        return np.vstack([v, _edges(v, t, spacing)])
    if isinstance(geometry, coal.ConvexBase):
        return np.asarray(geometry.points(), dtype=float).reshape(-1, 3)
    raise UnsupportedGeometry(type(geometry).__name__)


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

    def inside_depth(self, points: np.ndarray, which: np.ndarray | None = None) -> np.ndarray:
        """:meth:`depth` where it is positive (the point inside a box: its depth in the deepest
        one), ≤ 0 elsewhere (there not minus a distance): what a test for depth above a
        threshold ≥ 0 needs, with every selected box in one array pass and no distances
        outside the boxes."""
        index = np.arange(len(self.centers)) if which is None else np.flatnonzero(which)
        if not len(index):
            return np.full(len(points), -np.inf)
        R, c, h = self.rotations[index], self.centers[index], self.halves[index]
        offset = np.einsum("kj,kji->ki", c, R)  # (points − c) R = points R − c R
        local = np.abs(points @ R - offset[:, None, :]) - h[:, None, :]  # k × n × 3
        return -np.min(np.max(local, axis=2), axis=0)

    def signed_distances(self, points: np.ndarray, which: np.ndarray) -> np.ndarray:
        """Signed distance (m) of each point to each box selected by the boolean mask
        ``which`` (selected boxes × points; negative inside)."""
        index = np.flatnonzero(which)
        R, c, h = self.rotations[index], self.centers[index], self.halves[index]
        local = np.abs(points @ R - np.einsum("kj,kji->ki", c, R)[:, None, :]) - h[:, None, :]
        return (np.linalg.norm(np.maximum(local, 0.0), axis=2)
                + np.minimum(local.max(axis=2), 0.0))

    def signed_distance(self, point: np.ndarray) -> np.ndarray:
        """Signed distance (m) of one point to each box (negative inside)."""
        local = np.abs(np.einsum("kji,kj->ki", self.rotations, point - self.centers)) - self.halves
        return (np.linalg.norm(np.maximum(local, 0.0), axis=1)
                + np.minimum(local.max(axis=1), 0.0))


CLUSTER_CELLS_PER_RADIUS: int = 4
"""A geometry's samples are grouped in cubic cells of its bounding radius / this
(dimensionless): each cell's samples, with their own bounding sphere, are tested against a box
only when that sphere reaches it (:func:`deep_samples`)."""


@dataclass(frozen=True)
class SampledGeometry:
    """Surface samples of one geometry (n × 3, its frame, m), their bounding sphere, and the
    samples grouped in cells (:data:`CLUSTER_CELLS_PER_RADIUS`), each with its bounding
    sphere (``cluster_centres`` m × 3, ``cluster_radii`` m, ``cluster_members``: indices)."""

    points: np.ndarray
    centre: np.ndarray
    radius: float
    cluster_centres: np.ndarray
    cluster_radii: np.ndarray
    cluster_members: tuple[np.ndarray, ...]

    @classmethod
    def of(cls, points: np.ndarray) -> SampledGeometry:
        """Wrap samples with their bounding sphere (about their mean) and their cells."""
        if len(points) == 0:
            return cls(points, np.zeros(3), 0.0, np.zeros((0, 3)), np.zeros(0), ())
        centre = points.mean(axis=0)
        radius = float(np.max(np.linalg.norm(points - centre, axis=1)))
        cell = max(radius / CLUSTER_CELLS_PER_RADIUS, 1e-9)
        keys = np.floor((points - points.min(axis=0)) / cell).astype(np.int64)
        _, label = np.unique(keys, axis=0, return_inverse=True)
        label = label.ravel()
        order = np.argsort(label, kind="stable")
        bounds = np.flatnonzero(np.diff(label[order])) + 1
        members = tuple(np.split(order, bounds))
        centres = np.array([points[m].mean(axis=0) for m in members])
        radii = np.array([float(np.max(np.linalg.norm(points[m] - c, axis=1)))
                          for m, c in zip(members, centres, strict=True)])
        return cls(points, centre, radius, centres, radii, members)


def deep_samples(geometries: list[SampledGeometry], placements: list[pin.SE3],
                 terrain: TerrainBoxes, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """World samples deeper than ``threshold`` (m) in the terrain, and their depths. A
    geometry whose bounding sphere is outside a box (exactly: the box's signed distance to the
    sphere's centre exceeds its radius and |threshold|) is not tested against that box, nor
    are the samples of a cell whose own sphere is outside every box left."""
    found_p, found_d = [], []
    if len(terrain.centers) == 0:
        return np.zeros((0, 3)), np.zeros(0)
    reach = abs(threshold)
    for g, M in zip(geometries, placements, strict=True):
        if len(g.points) == 0:
            continue
        R, t = M.rotation, M.translation
        near = terrain.signed_distance(R @ g.centre + t) <= g.radius + reach
        if not np.any(near):
            continue
        cells = terrain.signed_distances(g.cluster_centres @ R.T + t, near)  # boxes × cells
        hit = np.flatnonzero(np.any(cells <= g.cluster_radii + reach, axis=0))
        if not len(hit):
            continue
        index = np.concatenate([g.cluster_members[c] for c in hit])
        world = g.points[index] @ R.T + t
        depth = terrain.inside_depth(world, near) if threshold >= 0 else terrain.depth(world, near)
        deep = depth > threshold
        if np.any(deep):
            found_p.append(world[deep])
            found_d.append(depth[deep])
    if not found_p:
        return np.zeros((0, 3)), np.zeros(0)
    return np.vstack(found_p), np.concatenate(found_d)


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
