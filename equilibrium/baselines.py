"""The approximations and the brute-force test the paper compares against.

* :func:`support_polygon`: the convex hull of the contacts' horizontal positions (Section I-A),
  exact only when every friction cone contains the vertical.
* :func:`linearized_region`: each friction cone replaced by an inscribed k-sided pyramid, then
  projected exactly (Section I-E, Fig. 6).
* :class:`SocpPerQuery`: one SOCP (8) per query (Section IV-B).
* :class:`PolygonLookup`: membership in a fixed polygon, e.g. PROJECT's inner polygon computed
  once (the "precompute" strategy of Fig. 9).
"""

from __future__ import annotations

import math

import numpy as np

from .clarabel_solver import FeasibilitySolver
from .exceptions import InvalidQuery
from .friction_models import FrictionModel, FrictionPyramid
from .margins import check_length, erode, signed_distance
from .polygons import INSIDE, PolygonPair, convex_hull, points_in_convex_polygon
from .project import ProjectResult, project
from .stance import Stance
from .tolerances import DEGENERATE_WIDTH, MARGIN_POLYGON_SIDES


def support_polygon(stance: Stance) -> np.ndarray:
    """Convex hull of the contacts' horizontal positions, counter-clockwise (m)."""
    return convex_hull(stance.positions[:, :2])


def linearized_region(stance: Stance, sides: int = 6, *, inscribed: bool = True,
                      box_half_width: float | None = None,
                      max_socps: int | None = 100_000) -> ProjectResult:
    """Support region with each friction cone replaced by a k-sided pyramid, projected exactly.

    The projection of the resulting polytope is a polygon; PROJECT with ε = 0 finds it exactly
    (each edge's outer triangle closes once the LP's extremal point lies on the edge).
    """
    return project(stance, 0.0, friction=FrictionPyramid(sides, inscribed),
                   box_half_width=box_half_width, max_socps=max_socps)


def _as_points(points) -> np.ndarray:
    pts = np.asarray(points, dtype=float)
    if pts.ndim == 1 and pts.shape == (2,):
        pts = pts[None, :]
    if pts.ndim != 2 or pts.shape[1] != 2:
        raise InvalidQuery(f"queries must be a k×2 array, got shape {pts.shape}")
    if not np.all(np.isfinite(pts)):
        raise InvalidQuery("queries must be finite")
    return pts


class SocpPerQuery:
    """Decide each query with its own SOCP (8); counts ``queries`` and ``socps``."""

    def __init__(self, stance: Stance, friction: FrictionModel | None = None):
        self.solver = FeasibilitySolver(stance, friction)
        self.queries = 0

    @property
    def socps(self) -> int:
        """SOCPs solved (one per query)."""
        return self.solver.solves

    def contains(self, point, margin: float = 0.0) -> bool:
        """Whether the CM at ``point`` (m) is in equilibrium: one SOCP (8).

        With ``margin`` r > 0 (m): a sufficient test that the disc of radius r around the
        point is in the region: the point and the MARGIN_POLYGON_SIDES vertices of the regular
        polygon circumscribing the disc (at r / cos(π/N) from the point) are all feasible,
        stopping at the first infeasible one (the region is convex, so it then contains the
        polygon and the disc). Conservative: it may answer ``False`` for a disc inside the
        region when the polygon is not, i.e. it certifies radius r · 1/cos(π/N) (+2 % for
        N = 16). Costs up to N + 1 SOCPs.
        """
        pts = _as_points(point)
        r = check_length(margin, "margin") if margin else 0.0
        self.queries += 1
        return self._feasible_disc(pts[0], r)

    def contains_many(self, points, margin: float = 0.0) -> np.ndarray:
        """One SOCP per point (up to N + 1 with a margin), in order."""
        pts = _as_points(points)
        r = check_length(margin, "margin") if margin else 0.0
        self.queries += len(pts)
        return np.array([self._feasible_disc(p, r) for p in pts], dtype=bool)

    def _feasible_disc(self, p: np.ndarray, r: float) -> bool:
        if not self.solver.feasible(p):
            return False
        if r == 0.0:
            return True
        n = MARGIN_POLYGON_SIDES
        rho = r / math.cos(math.pi / n)
        for k in range(n):
            angle = 2.0 * math.pi * k / n
            q = (float(p[0]) + rho * math.cos(angle), float(p[1]) + rho * math.sin(angle))
            if not self.solver.feasible(q):
                return False
        return True


class PolygonLookup:
    """Membership in a fixed convex polygon (m), counter-clockwise.

    Args:
        vertices: the polygon; 2 or 1 vertices for a segment or a point, none for empty.
        tolerance: distance (m) within which a point on a degenerate polygon counts as inside.
    """

    def __init__(self, vertices: np.ndarray, tolerance: float = 0.0,
                 pair: PolygonPair | None = None):
        self.vertices = np.asarray(vertices, dtype=float).reshape(-1, 2)
        self.tolerance = tolerance
        self.queries = 0
        self.socps = 0
        self._pair = pair
        # Scalar fast path for proper polygons: e_x y − e_y x ≥ c − tolerance·|e| per edge.
        self._edges: list[tuple[float, float, float]] = []
        v = self.vertices
        if len(v) >= 3:
            for (ax, ay), (bx, by) in zip(v.tolist(), np.roll(v, -1, axis=0).tolist(),
                                          strict=True):
                ex, ey = bx - ax, by - ay
                norm = math.hypot(ex, ey)
                if norm > 0:
                    self._edges.append((ex, ey, ex * ay - ey * ax - tolerance * norm))

    @classmethod
    def from_project(cls, result: ProjectResult, stance: Stance) -> PolygonLookup:
        """Lookup in PROJECT's inner polygon (the precomputation strategy); uses the result's
        polygon pair for an O(log N) angular lookup when it has one."""
        pair = result.approximation.pair
        return cls(result.inner, DEGENERATE_WIDTH * stance.length_scale
                   if len(result.inner) <= 2 else 0.0, pair)

    def contains(self, point, margin: float = 0.0) -> bool:
        """Whether ``point`` lies in the polygon; with ``margin`` r > 0 (m), whether the disc
        of radius r around it does (its distance to every edge line is at least r: the exact
        erosion of the convex polygon). A segment, a point or an empty polygon holds no disc.
        """
        if margin:
            pts = _as_points(point)
            r = check_length(margin, "margin")
            self.queries += 1
            return self._disc_inside(float(pts[0, 0]), float(pts[0, 1]), r)
        self.queries += 1
        if self._pair is not None:
            x, y = float(point[0]), float(point[1])
            if not (math.isfinite(x) and math.isfinite(y)):
                raise InvalidQuery(f"a query must be finite, got {point!r}", value=point)
            return self._pair.locate(x, y)[0] == INSIDE
        if self._edges:
            x, y = float(point[0]), float(point[1])
            if not (math.isfinite(x) and math.isfinite(y)):
                raise InvalidQuery(f"a query must be finite, got {point!r}", value=point)
            return all(ex * y - ey * x >= c for ex, ey, c in self._edges)
        return bool(points_in_convex_polygon(_as_points(point), self.vertices,
                                             self.tolerance)[0])

    def _disc_inside(self, x: float, y: float, r: float) -> bool:
        if len(self.vertices) < 3:
            return False
        return signed_distance(self.vertices, x, y) >= r

    def contains_many(self, points, margin: float = 0.0) -> np.ndarray:
        """Vectorised membership (of discs of radius ``margin`` m when positive)."""
        pts = _as_points(points)
        if margin:
            r = check_length(margin, "margin")
            self.queries += len(pts)
            eroded = erode(self.vertices, r) if len(self.vertices) >= 3 else np.zeros((0, 2))
            if len(eroded) < 3:
                return np.zeros(len(pts), dtype=bool)
            return points_in_convex_polygon(pts, eroded)
        self.queries += len(pts)
        if self._pair is not None:
            return self._pair.locate_many(pts)[0]
        return points_in_convex_polygon(pts, self.vertices, self.tolerance)
