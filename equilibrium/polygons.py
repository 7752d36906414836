"""Inner and outer polygonal approximations of a support region (paper, Figs. 3, 4, 7, 8).

The inner polygon Y_inner is the convex hull of extremal points v_0..v_{N-1} (counter-
clockwise). Each v_j lies on the boundary of the outer polygon Y_outer, the intersection of the
half-planes {z : aᵀz ≤ aᵀv} found with them, so Y_outer − Y_inner is the union of N triangles,
one outside each inner edge (v_j, v_{j+1}), with apex w_j (paper, Appendix I-A). This module
stores exactly that: vertices, apexes and triangle areas, and one operation, :meth:`split`,
which is one iteration of PROJECT or TEST-SAMPLE: given the point v farthest outside edge j,
it replaces triangle j by the two triangles of Lemma 3 (total area at most a quarter).

Queries are located by angle around a fixed point c inside the inner polygon: triangle j lies
inside the wedge from c through v_j and v_{j+1}, so one bisection and three cross products
answer "inside inner", "inside triangle j" or "outside outer".
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np

from .exceptions import NotAPolygon
from .tolerances import REPEATED_VERTEX

INSIDE = 0
"""Location code: the point is in the inner polygon (so in the region)."""
IN_GAP = 1
"""Location code: the point is in an outer triangle (undecided)."""
OUTSIDE = 2
"""Location code: the point is outside the outer polygon (so not in the region)."""


@dataclass(frozen=True)
class SupportPoint:
    """An extremal point v of the region in direction a (so aᵀz ≤ aᵀv supports it)."""

    direction: tuple[float, float]
    point: tuple[float, float]


def _cross(ax: float, ay: float, bx: float, by: float) -> float:
    return ax * by - ay * bx


def _line_intersection(p: Sequence[float], a: Sequence[float], q: Sequence[float],
                       b: Sequence[float]) -> tuple[float, float] | None:
    """Intersection of {z: aᵀz = aᵀp} and {z: bᵀz = bᵀq}, or None if parallel."""
    det = a[0] * b[1] - a[1] * b[0]
    if abs(det) < 1e-14 * math.hypot(*a) * math.hypot(*b):
        return None
    ca = a[0] * p[0] + a[1] * p[1]
    cb = b[0] * q[0] + b[1] * q[1]
    return ((ca * b[1] - cb * a[1]) / det, (a[0] * cb - b[0] * ca) / det)


class PolygonPair:
    """Y_inner and Y_outer with every inner vertex on the outer boundary.

    Build it with :meth:`from_support_points`; refine with :meth:`split`; query with
    :meth:`locate` (one point) or :meth:`locate_many` (a batch).

    Args:
        vertices: inner vertices, counter-clockwise (N×2, N ≥ 3).
        apexes: apex w_j of the outer triangle over edge (v_j, v_{j+1}) (N×2).
        exact_height: height (m) under which a new point counts as on its edge (closing it).
    """

    def __init__(self, vertices: np.ndarray, apexes: np.ndarray, exact_height: float):
        vertices = np.asarray(vertices, dtype=float)
        apexes = np.asarray(apexes, dtype=float)
        self.exact_height = float(exact_height)
        self.repeated_vertex = REPEATED_VERTEX * float(np.max(np.ptp(vertices, axis=0)))
        """Sides shorter than this (m) are repeated points (:data:`REPEATED_VERTEX`)."""
        self.cx = float(vertices[:, 0].mean())
        self.cy = float(vertices[:, 1].mean())
        angles = np.arctan2(vertices[:, 1] - self.cy, vertices[:, 0] - self.cx)
        start = int(np.argmin(angles))
        order = np.roll(np.arange(len(vertices)), -start)
        self.vx: list[float] = vertices[order, 0].tolist()
        self.vy: list[float] = vertices[order, 1].tolist()
        self.wx: list[float] = apexes[order, 0].tolist()
        self.wy: list[float] = apexes[order, 1].tolist()
        self.ang: list[float] = angles[order].tolist()
        self.area: list[float] = []
        self.uid: list[int] = []
        self._next_uid = 0
        for j in range(len(self.vx)):
            self.area.append(self._triangle_area(j))
            self.uid.append(self._new_uid())
        self._arrays: tuple[np.ndarray, np.ndarray, np.ndarray, int, int] | None = None
        self.version = 0
        """Incremented by every change of the polygons (a split or a closed triangle)."""

    # ------------------------------------------------------------------ construction
    @classmethod
    def from_support_points(cls, points: Sequence[SupportPoint], merge_distance: float,
                            exact_height: float) -> PolygonPair:
        """Build the pair from extremal points and their directions.

        Directions must go all the way round, with gaps below π between consecutive ones; the
        points must span a polygon with non-empty interior. A point found in several
        consecutive directions (a corner of the region) becomes one vertex.
        """
        items = sorted(points, key=lambda s: math.atan2(s.direction[1], s.direction[0]))
        # Merge consecutive coincident points; remember the first and last direction of each.
        groups: list[list[SupportPoint]] = []
        for s in items:
            if groups and math.dist(groups[-1][0].point, s.point) <= merge_distance:
                groups[-1].append(s)
            else:
                groups.append([s])
        if len(groups) > 1 and math.dist(groups[0][0].point, groups[-1][0].point) <= merge_distance:
            groups[0] = groups[-1] + groups[0]
            groups.pop()
        if len(groups) < 3:
            raise NotAPolygon(len(groups))
        vertices = np.array([g[0].point for g in groups])
        apexes = np.zeros_like(vertices)
        for j, g in enumerate(groups):
            nxt = groups[(j + 1) % len(groups)]
            last, first = g[-1], nxt[0]
            w = _line_intersection(last.point, last.direction, first.point, first.direction)
            mid = 0.5 * (vertices[j] + vertices[(j + 1) % len(groups)])
            apexes[j] = mid if w is None else w
        pair = cls(vertices, apexes, exact_height)
        for j in range(len(pair.vx)):  # an apex on the wrong side (round-off) closes the edge
            if pair.area[j] <= 0.0:
                pair._close(j)
        return pair

    def _new_uid(self) -> int:
        self._next_uid += 1
        return self._next_uid

    # ------------------------------------------------------------------ geometry
    def __len__(self) -> int:
        return len(self.vx)

    def _triangle_area(self, j: int) -> float:
        k = (j + 1) % len(self.vx)
        ax, ay = self.vx[j], self.vy[j]
        # Triangle (v_j, w_j, v_k) is counter-clockwise when the apex is outside edge j.
        doubled = _cross(self.wx[j] - ax, self.wy[j] - ay, self.vx[k] - ax, self.vy[k] - ay)
        return max(0.0, 0.5 * doubled)

    def _close(self, j: int) -> None:
        k = (j + 1) % len(self.vx)
        self.wx[j] = 0.5 * (self.vx[j] + self.vx[k])
        self.wy[j] = 0.5 * (self.vy[j] + self.vy[k])
        self.area[j] = 0.0
        self._arrays = None
        self.version += 1

    def edge_normal(self, j: int) -> tuple[float, float]:
        """Outward unit normal a_j of inner edge j (the direction of the next SOCP)."""
        k = (j + 1) % len(self.vx)
        dx, dy = self.vx[k] - self.vx[j], self.vy[k] - self.vy[j]
        length = math.hypot(dx, dy)
        return (dy / length, -dx / length)

    @property
    def gap(self) -> float:
        """area(Y_outer) − area(Y_inner) (m²): the sum of the triangle areas."""
        return math.fsum(self.area)

    @property
    def inner_area(self) -> float:
        """area(Y_inner) (m²)."""
        return polygon_area(self.inner_vertices())

    def inner_vertices(self) -> np.ndarray:
        """Y_inner's vertices, counter-clockwise (N×2)."""
        return np.column_stack([self.vx, self.vy])

    def outer_vertices(self) -> np.ndarray:
        """Y_outer's vertices, counter-clockwise: v_0, w_0, v_1, w_1, ... (closed triangles'
        apexes, which lie on their edges, are left out)."""
        out = []
        for j in range(len(self.vx)):
            out.append((self.vx[j], self.vy[j]))
            if self.area[j] > 0.0:
                out.append((self.wx[j], self.wy[j]))
        return np.array(out)

    def apexes(self) -> np.ndarray:
        """The apex w_j of every outer triangle (N×2; on the edge when closed)."""
        return np.column_stack([self.wx, self.wy])

    def areas(self) -> np.ndarray:
        """The area of every outer triangle (N, m²)."""
        return np.array(self.area)

    # ------------------------------------------------------------------ queries
    def locate(self, x: float, y: float) -> tuple[int, int]:
        """(code, j): INSIDE, IN_GAP or OUTSIDE, and the wedge's edge j."""
        ang = self.ang
        j = bisect_right(ang, math.atan2(y - self.cy, x - self.cx)) - 1
        n = len(ang)
        if j < 0:
            j = n - 1
        k = j + 1 if j + 1 < n else 0
        ax = self.vx[j]
        ay = self.vy[j]
        if (self.vx[k] - ax) * (y - ay) - (self.vy[k] - ay) * (x - ax) >= 0.0:
            return INSIDE, j
        wx = self.wx[j]
        wy = self.wy[j]
        if ((wx - ax) * (y - ay) - (wy - ay) * (x - ax) >= 0.0
                and (self.vx[k] - wx) * (y - wy) - (self.vy[k] - wy) * (x - wx) >= 0.0):
            return IN_GAP, j
        return OUTSIDE, j

    def _as_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, int, int]:
        """Per-edge line coefficients and an angular bucket table, for :meth:`locate_many`.

        Edge j's three lines (inner edge, and the outer triangle's two sides) are stored as
        (e_x, e_y, c) with "left of the line" ⟺ e_x y − e_y x ≥ c. The bucket table gives, for
        each of M equal angular buckets, the number of vertex angles below the bucket's start.
        """
        if self._arrays is None:
            n = len(self.vx)
            ang = np.array(self.ang)
            vx, vy = np.array(self.vx), np.array(self.vy)
            kx, ky = np.roll(vx, -1), np.roll(vy, -1)
            wx, wy = np.array(self.wx), np.array(self.wy)
            ex, ey = kx - vx, ky - vy
            f1x, f1y = wx - vx, wy - vy
            f2x, f2y = kx - wx, ky - wy
            coef = np.column_stack([ex, ey, ex * vy - ey * vx, f1x, f1y, f1x * vy - f1y * vx,
                                    f2x, f2y, f2x * wy - f2y * wx])
            buckets = int(min(max(1024, 16 * n), 1 << 20))
            starts = -math.pi + (2.0 * math.pi / buckets) * np.arange(buckets) - 1e-12
            table = np.searchsorted(ang, starts, side="right")
            self._arrays = (coef, table, np.append(ang, np.inf), buckets, n)
        return self._arrays

    def locate_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Vectorised :meth:`locate` for a k×2 array: (inside, in_gap, edge) arrays."""
        coef, table, ang_pad, buckets, n = self._as_arrays()
        px = points[:, 0]
        py = points[:, 1]
        theta = np.arctan2(py - self.cy, px - self.cx)
        b = ((theta + math.pi) * (buckets / (2.0 * math.pi))).astype(np.intp)
        np.minimum(b, buckets - 1, out=b)
        k = table[b]
        while True:  # advance past vertex angles inside the bucket
            step = theta >= ang_pad[k]
            if not step.any():
                break
            k += step
        j = k - 1
        j[j < 0] = n - 1
        c = coef.take(j, axis=0)
        inside = c[:, 0] * py - c[:, 1] * px >= c[:, 2]
        in_gap = (c[:, 3] * py - c[:, 4] * px >= c[:, 5]) & (c[:, 6] * py - c[:, 7] * px >= c[:, 8])
        in_gap &= ~inside
        return inside, in_gap, j

    # ------------------------------------------------------------------ refinement
    def split(self, j: int, v: Sequence[float]) -> list[int]:
        """One iteration at edge j with v, the region's farthest point outside it (Lemma 3).

        Y_outer is cut by the line through v parallel to edge j and v joins Y_inner. The
        height of v is clamped to the triangle (so round-off in v never grows the gap); a
        point on the edge closes the triangle. Returns the indices of the new edges (none when
        the edge was closed, else j and j+1, or the two edges around the wrap).
        """
        n = len(self.vx)
        k = (j + 1) % n
        ax, ay, cxx, cyy = self.vx[j], self.vy[j], self.vx[k], self.vy[k]
        wx, wy = self.wx[j], self.wy[j]
        nx, ny = self.edge_normal(j)
        h0 = nx * (wx - ax) + ny * (wy - ay)
        h1 = nx * (float(v[0]) - ax) + ny * (float(v[1]) - ay)
        if h1 <= self.exact_height or h0 <= self.exact_height:
            self._close(j)
            return []
        ratio = min(h1 / h0, 1.0)
        p1x, p1y = ax + (wx - ax) * ratio, ay + (wy - ay) * ratio
        p2x, p2y = cxx + (wx - cxx) * ratio, cyy + (wy - cyy) * ratio
        # v projected on the cut segment p1-p2 (inside the triangle).
        dx, dy = p2x - p1x, p2y - p1y
        seg = dx * dx + dy * dy
        s = ((float(v[0]) - p1x) * dx + (float(v[1]) - p1y) * dy) / seg if seg > 0.0 else 0.5
        s = min(max(s, 0.0), 1.0)
        nvx, nvy = p1x + s * dx, p1y + s * dy
        theta = math.atan2(nvy - self.cy, nvx - self.cx)
        self._arrays = None
        self.version += 1
        if k == 0 and theta < self.ang[0]:
            # v lands after the angular wrap: it becomes vertex 0.
            at, first, second = 0, j + 1, 0
        else:
            at, first, second = j + 1, j, j + 1
        self.wx[j], self.wy[j] = p1x, p1y
        self.uid[j] = self._new_uid()
        self._insert(at, nvx, nvy, p2x, p2y, theta)
        self.area[first] = self._triangle_area(first)
        self.area[second] = self._triangle_area(second)
        return [first, second]

    def _insert(self, at: int, vx: float, vy: float, wx: float, wy: float,
                theta: float) -> None:
        self.vx.insert(at, vx)
        self.vy.insert(at, vy)
        self.wx.insert(at, wx)
        self.wy.insert(at, wy)
        self.ang.insert(at, theta)
        self.area.insert(at, 0.0)
        self.uid.insert(at, self._new_uid())

    def index_of(self, uid: int) -> int | None:
        """Current index of the edge with identifier ``uid`` (None if it was split)."""
        try:
            return self.uid.index(uid)
        except ValueError:  # list.index: the only error it raises is "not in list"
            return None

    def triangles(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The outer triangles (v_j, w_j, v_{j+1}) as three N×2 arrays (m)."""
        v = np.column_stack([self.vx, self.vy])
        return v, np.column_stack([self.wx, self.wy]), np.roll(v, -1, axis=0)


def polygon_area(vertices: np.ndarray) -> float:
    """Area (m²) of a simple polygon given counter-clockwise (shoelace formula)."""
    if len(vertices) < 3:
        return 0.0
    x = vertices[:, 0]
    y = vertices[:, 1]
    return float(0.5 * (np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1))))


def convex_hull(points: np.ndarray) -> np.ndarray:
    """Convex hull (counter-clockwise, no repeated or collinear vertices) of k×2 points.

    Andrew's monotone chain; returns 1 or 2 points for degenerate input.
    """
    pts = sorted({(float(p[0]), float(p[1])) for p in np.asarray(points, dtype=float)})
    if len(pts) <= 2:
        return np.array(pts).reshape(-1, 2)

    def half(seq: list[tuple[float, float]]) -> list[tuple[float, float]]:
        out: list[tuple[float, float]] = []
        for p in seq:
            while len(out) >= 2 and _cross(out[-1][0] - out[-2][0], out[-1][1] - out[-2][1],
                                           p[0] - out[-2][0], p[1] - out[-2][1]) <= 0.0:
                out.pop()
            out.append(p)
        return out

    lower = half(pts)
    upper = half(pts[::-1])
    hull = lower[:-1] + upper[:-1]
    return np.array(hull).reshape(-1, 2)


def points_in_convex_polygon(points: np.ndarray, vertices: np.ndarray,
                             tolerance: float = 0.0) -> np.ndarray:
    """Boolean mask: which of k×2 ``points`` lie in the convex CCW polygon (within
    ``tolerance`` m of it). Polygons of 1 or 2 vertices are a point or a segment."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    vertices = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(vertices) == 0:
        return np.zeros(len(points), dtype=bool)
    if len(vertices) <= 2:
        return distance_to_segment(points, vertices[0], vertices[-1]) <= tolerance
    a = vertices
    b = np.roll(vertices, -1, axis=0)
    edge = b - a
    length = np.linalg.norm(edge, axis=1)
    keep = length > REPEATED_VERTEX * float(np.max(np.ptp(vertices, axis=0)))
    a, edge, length = a[keep], edge[keep], length[keep]
    # Signed distance to the left of each edge (positive inside).
    rel_x = points[:, None, 0] - a[None, :, 0]
    rel_y = points[:, None, 1] - a[None, :, 1]
    dist = (edge[None, :, 0] * rel_y - edge[None, :, 1] * rel_x) / length[None, :]
    # The bounding box too: short edges left out, a sliver would be an unbounded strip.
    lo, hi = vertices.min(axis=0) - tolerance, vertices.max(axis=0) + tolerance
    boxed = np.all((points >= lo) & (points <= hi), axis=1)
    return np.all(dist >= -tolerance, axis=1) & boxed


def distance_to_segment(points: np.ndarray, p: np.ndarray, q: np.ndarray) -> np.ndarray:
    """Distance (m) of each of k×2 points to the segment [p, q] (a point when p = q)."""
    points = np.asarray(points, dtype=float).reshape(-1, 2)
    d = np.asarray(q, dtype=float) - np.asarray(p, dtype=float)
    rel = points - np.asarray(p, dtype=float)
    dd = float(d @ d)
    s = np.clip(rel @ d / dd, 0.0, 1.0) if dd > 0 else np.zeros(len(points))
    return np.linalg.norm(rel - s[:, None] * d[None, :], axis=1)


def clip_half_plane(poly: np.ndarray, n: np.ndarray, c: float) -> np.ndarray:
    """Part of a convex polygon (k×2, counter-clockwise) on the side nᵀz ≥ c: one step of
    Sutherland–Hodgman clipping, vectorised over the polygon's vertices."""
    if len(poly) == 0:
        return poly
    side = poly @ n - c
    nxt, side_n = np.roll(poly, -1, axis=0), np.roll(side, -1)
    keep = side >= 0.0
    crosses = keep != (side_n >= 0.0)
    with np.errstate(divide="ignore", invalid="ignore"):
        t = np.where(crosses, side / (side - side_n), 0.0)
    both = np.empty((2 * len(poly), 2))
    both[0::2] = poly
    both[1::2] = poly + t[:, None] * (nxt - poly)
    mask = np.empty(2 * len(poly), dtype=bool)
    mask[0::2] = keep
    mask[1::2] = crosses
    return both[mask]


def convex_intersection(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Intersection of two convex counter-clockwise polygons (Sutherland–Hodgman clipping of
    ``a`` by each edge of ``b``: :func:`clip_half_plane` with the edge's inward normal)."""
    out = np.asarray(a, dtype=float).reshape(-1, 2)
    clip = np.asarray(b, dtype=float).reshape(-1, 2)
    for i in range(len(clip)):
        if len(out) == 0:
            break
        p, q = clip[i], clip[(i + 1) % len(clip)]
        n = np.array([p[1] - q[1], q[0] - p[0]])  # inward (left) normal of the edge p → q
        out = clip_half_plane(out, n, float(n @ p))
    return out


def symmetric_difference_area(a: np.ndarray, b: np.ndarray) -> float:
    """area(a Δ b) (m²) of two convex counter-clockwise polygons."""
    both = convex_intersection(a, b)
    return polygon_area(a) + polygon_area(b) - 2.0 * polygon_area(both)
