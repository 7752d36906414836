"""Certified equilibrium margins: is a disc of CM positions inside the support region?

The paper tests whether one CM position y is in the support region Y. A robot whose CM stands
on Y's boundary is in equilibrium but not robustly so: a small disturbance tips it. This module
holds the geometry that lets TEST-SAMPLE's polygons Y_inner ⊆ Y ⊆ Y_outer (both convex)
*certify* margins:

* the disc D(y, r) lies in Y if y lies in Y_inner eroded by r (its distance to every inner edge
  line is at least r);
* it does not if y lies outside Y_outer eroded by r (Y ⊆ Y_outer, so no disc that leaves
  Y_outer fits in Y);
* the signed distance from y to Y's boundary (positive inside, negative outside) is bracketed
  by the signed distances to the two polygons, since that distance grows with the set.

:func:`erode` computes the erosion of a convex polygon (the intersection of its edges'
half-planes moved inwards by r); :class:`ConvexLookup` answers membership in it in O(log N).
"""

from __future__ import annotations

import math
from bisect import bisect_right
from dataclasses import dataclass

import numpy as np

from .exceptions import InvalidQuery
from .polygons import clip_half_plane
from .tolerances import REPEATED_VERTEX


@dataclass(frozen=True)
class MarginBounds:
    """Certified bounds (m) on the signed distance from a CM position to Y's boundary.

    The signed distance is positive inside the support region Y (the radius of the largest disc
    around y inside Y), negative outside (minus the distance from y to Y), and 0 on the
    boundary: ``lower ≤ d(y) ≤ upper``.

    Attributes:
        lower: a lower bound (m); ``-inf`` for an empty region.
        upper: an upper bound (m); ``-inf`` for an empty region.
        converged: ``upper - lower`` reached the requested accuracy (``False`` when refinement
            stopped at outer triangles of area ≤ ε, or at the safety limit of SOCPs).
    """

    lower: float
    upper: float
    converged: bool = True

    @property
    def width(self) -> float:
        """``upper - lower`` (m); 0 for an empty region."""
        if self.lower == self.upper:
            return 0.0
        return self.upper - self.lower

    def certifies(self, margin: float) -> bool | None:
        """True if a disc of radius ``margin`` (m) is certified inside Y, False if certified
        not, None if these bounds cannot tell."""
        if self.lower >= margin:
            return True
        if self.upper < margin:
            return False
        return None


def check_length(value, name: str, *, allow_zero: bool = True) -> float:
    """Validate a margin or an accuracy (m): a finite number ≥ 0 (> 0 without ``allow_zero``);
    raises :class:`InvalidQuery` otherwise."""
    if isinstance(value, bool):
        raise InvalidQuery(f"{name} must be a number of metres, got {value!r}", value=value)
    try:
        r = float(value)
    except (TypeError, ValueError):
        raise InvalidQuery(f"{name} must be a number of metres, got {value!r}",
                           value=value) from None
    if not math.isfinite(r) or r < 0.0 or (r == 0.0 and not allow_zero):
        requirement = "non-negative and finite" if allow_zero else "positive and finite"
        raise InvalidQuery(f"{name} must be {requirement} (m), got {value!r}", value=value)
    return r


# ---------------------------------------------------------------------- signed distances
def _lines(vertices: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Unit inward normals (M×2) and offsets (M) of a CCW polygon's edges, but for those
    shorter than :data:`REPEATED_VERTEX` of its extent: a point z is on the inner side of edge i
    when n_iᵀz ≥ c_i."""
    a = vertices
    e = np.roll(vertices, -1, axis=0) - a
    length = np.hypot(e[:, 0], e[:, 1])
    extent = float(np.max(np.ptp(a, axis=0))) if len(a) else 0.0
    keep = length > REPEATED_VERTEX * extent
    n = np.column_stack([-e[keep, 1], e[keep, 0]]) / length[keep, None]
    c = np.einsum("ij,ij->i", n, a[keep])
    return n, c


def _segment_distances(px: float, py: float, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance (m) from (px, py) to each segment [a_i, b_i]."""
    d = b - a
    rx, ry = px - a[:, 0], py - a[:, 1]
    dd = d[:, 0] ** 2 + d[:, 1] ** 2
    with np.errstate(divide="ignore", invalid="ignore"):
        s = np.where(dd > 0.0, (rx * d[:, 0] + ry * d[:, 1]) / dd, 0.0)
    s = np.clip(s, 0.0, 1.0)
    return np.hypot(rx - s * d[:, 0], ry - s * d[:, 1])


def signed_distance(vertices: np.ndarray, x: float, y: float) -> float:
    """Signed distance (m) from (x, y) to the boundary of a convex CCW polygon: the distance to
    its nearest edge, positive inside (every edge line's inner side, edges shorter than
    :data:`REPEATED_VERTEX` of the extent left out), negative outside. The distance is to the
    edges' segments, not their lines, so a repeated vertex is just a boundary point. Polygons
    of fewer than three vertices (a segment or a point, no interior) give minus the distance to
    them; an empty one gives ``-inf``."""
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) == 0:
        return -math.inf
    if len(v) < 3:
        return -float(_segment_distances(x, y, v[:1], v[-1:])[0])
    n, c = _lines(v)
    # Within the bounding box too: with its short edges left out, a polygon narrower than
    # REPEATED_VERTEX of its extent would otherwise be an unbounded strip.
    lo, hi = v.min(axis=0), v.max(axis=0)
    inside = bool((n[:, 0] * x + n[:, 1] * y - c).min() >= 0.0) and \
        lo[0] <= x <= hi[0] and lo[1] <= y <= hi[1]
    d = float(_segment_distances(x, y, v, np.roll(v, -1, axis=0)).min())
    return d if inside else -d


def triangle_distances(x: float, y: float, a: np.ndarray, w: np.ndarray,
                       b: np.ndarray) -> np.ndarray:
    """Distance (m) from (x, y) to each triangle (a_i, w_i, b_i) (0 inside one)."""
    d = np.minimum(np.minimum(_segment_distances(x, y, a, w), _segment_distances(x, y, w, b)),
                   _segment_distances(x, y, b, a))
    # Inside a counter-clockwise triangle: left of its three sides.
    def left(p: np.ndarray, q: np.ndarray) -> np.ndarray:
        return (q[:, 0] - p[:, 0]) * (y - p[:, 1]) - (q[:, 1] - p[:, 1]) * (x - p[:, 0]) >= 0.0

    inside = left(a, w) & left(w, b) & left(b, a)
    d[inside] = 0.0
    return d


# ---------------------------------------------------------------------- erosion
PARALLEL_SINE: float = 1e-12
"""Sine of the angle (dimensionless) under which two consecutive edges of a polygon count as
lying on one line when it is eroded (the less restrictive of the two is dropped)."""


def erode(vertices: np.ndarray, r: float) -> np.ndarray:
    """The convex CCW polygon eroded by r (m): {z : n_iᵀz ≥ c_i + r for every edge i}.

    Points of the result are exactly those whose disc of radius r lies in the polygon. The
    edges of the result are a cyclic subsequence of the moved edges: an edge whose segment
    between its neighbours' lines is empty cannot be one (its neighbours alone already exclude
    its whole line), so such edges are dropped, all at once, until none is left; when that
    breaks down (two consecutive remaining normals a half-turn or more apart) the polygon is
    clipped by every moved half-plane instead. Returns an N×2 array, empty (0×2) when no disc
    of radius r fits with a non-empty interior.
    """
    v = np.asarray(vertices, dtype=float).reshape(-1, 2)
    if len(v) < 3:
        return np.zeros((0, 2))
    origin = v.mean(axis=0)  # work relative to the centroid: better-conditioned intersections
    v = v - origin
    return origin + _erode_centred(v, r)


def _erode_centred(v: np.ndarray, r: float) -> np.ndarray:
    n, c = _lines(v)
    c = c + r
    idx = np.arange(len(n))
    while True:
        m = len(idx)
        if m < 3:
            return np.zeros((0, 2))
        nn, cc = n[idx], c[idx]
        pn, pc = np.roll(nn, 1, axis=0), np.roll(cc, 1)
        qn, qc = np.roll(nn, -1, axis=0), np.roll(cc, -1)
        turn_in = pn[:, 0] * nn[:, 1] - pn[:, 1] * nn[:, 0]
        flat = turn_in <= PARALLEL_SINE
        if flat.any():
            same = flat & (np.einsum("ij,ij->i", pn, nn) > 0.0)
            if not np.array_equal(same, flat):
                return _erode_by_clipping(v, n, c)
            # Consecutive edges on (numerically) one line: keep the more restrictive one.
            drop = same & (cc <= pc)
            drop_prev = np.roll(same & (cc > pc), -1)
            idx = idx[~(drop | drop_prev)]
            continue
        # Intersections of line i with its predecessor (start) and successor (end), as
        # positions along the edge's direction t_i = (n_y, -n_x) (counter-clockwise).
        start = _intersect(pn, pc, nn, cc)
        end = _intersect(nn, cc, qn, qc)
        tx, ty = nn[:, 1], -nn[:, 0]
        s0 = start[:, 0] * tx + start[:, 1] * ty
        s1 = end[:, 0] * tx + end[:, 1] * ty
        empty = s1 - s0 <= 0.0
        if not empty.any():
            out = end
            if polygon_is_flat(out):
                return np.zeros((0, 2))
            return out
        idx = idx[~empty]


def _intersect(n1: np.ndarray, c1: np.ndarray, n2: np.ndarray, c2: np.ndarray) -> np.ndarray:
    """Intersections of the lines n1_iᵀz = c1_i and n2_iᵀz = c2_i (assumed not parallel)."""
    det = n1[:, 0] * n2[:, 1] - n1[:, 1] * n2[:, 0]
    x = (c1 * n2[:, 1] - c2 * n1[:, 1]) / det
    y = (n1[:, 0] * c2 - n2[:, 0] * c1) / det
    return np.column_stack([x, y])


def _erode_by_clipping(v: np.ndarray, n: np.ndarray, c: np.ndarray) -> np.ndarray:
    out = v
    for i in range(len(n)):
        out = clip_half_plane(out, n[i], float(c[i]))
        if len(out) < 3:
            return np.zeros((0, 2))
    return np.zeros((0, 2)) if polygon_is_flat(out) else out


def polygon_is_flat(vertices: np.ndarray) -> bool:
    """Whether a polygon has (numerically) no interior."""
    if len(vertices) < 3:
        return True
    x, y = vertices[:, 0], vertices[:, 1]
    area = 0.5 * float(np.dot(x, np.roll(y, -1)) - np.dot(y, np.roll(x, -1)))
    span = float(np.ptp(vertices, axis=0).max())
    return not area > 1e-12 * span * span


class ConvexLookup:
    """Membership in a convex CCW polygon (m) by one bisection on angle and one cross product.

    An empty vertex array is the empty set.
    """

    def __init__(self, vertices: np.ndarray):
        v = np.asarray(vertices, dtype=float).reshape(-1, 2)
        self.vertices = v
        self.empty = len(v) < 3
        if self.empty:
            return
        self.cx = float(v[:, 0].mean())
        self.cy = float(v[:, 1].mean())
        ang = np.arctan2(v[:, 1] - self.cy, v[:, 0] - self.cx)
        order = np.roll(np.arange(len(v)), -int(np.argmin(ang)))
        self.vx: list[float] = v[order, 0].tolist()
        self.vy: list[float] = v[order, 1].tolist()
        self.ang: list[float] = ang[order].tolist()
        self._ang = ang[order]
        self._v = v[order]

    def contains(self, x: float, y: float) -> bool:
        """Whether (x, y) lies in the polygon (boundary included)."""
        if self.empty:
            return False
        j = bisect_right(self.ang, math.atan2(y - self.cy, x - self.cx)) - 1
        n = len(self.vx)
        if j < 0:
            j = n - 1
        k = j + 1 if j + 1 < n else 0
        ax, ay = self.vx[j], self.vy[j]
        return (self.vx[k] - ax) * (y - ay) - (self.vy[k] - ay) * (x - ax) >= 0.0

    def contains_many(self, points: np.ndarray) -> np.ndarray:
        """Vectorised :meth:`contains` for a k×2 array."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        if self.empty:
            return np.zeros(len(pts), dtype=bool)
        theta = np.arctan2(pts[:, 1] - self.cy, pts[:, 0] - self.cx)
        j = np.searchsorted(self._ang, theta, side="right") - 1
        n = len(self._v)
        j[j < 0] = n - 1
        a = self._v[j]
        b = self._v[(j + 1) % n]
        return ((b[:, 0] - a[:, 0]) * (pts[:, 1] - a[:, 1])
                - (b[:, 1] - a[:, 1]) * (pts[:, 0] - a[:, 0])) >= 0.0


class ErosionPair:
    """Y_inner and Y_outer eroded by one r, located by one angle around a common centre.

    ``locate(x, y)`` returns True (certified inside: in the eroded inner polygon), False
    (certified not: outside the eroded outer one) or None. The centre lies inside the eroded
    inner polygon when it is not empty (so inside the eroded outer one, which contains it),
    else inside the eroded outer polygon.
    """

    __slots__ = ("cx", "cy", "inner", "outer")

    def __init__(self, inner: np.ndarray, outer: np.ndarray):
        inner = np.asarray(inner, dtype=float).reshape(-1, 2)
        outer = np.asarray(outer, dtype=float).reshape(-1, 2)
        ref = inner if len(inner) >= 3 else outer
        if len(ref) >= 3:
            self.cx, self.cy = float(ref[:, 0].mean()), float(ref[:, 1].mean())
        else:
            self.cx = self.cy = 0.0
        self.inner = self._table(inner)
        self.outer = self._table(outer)

    def _table(self, v: np.ndarray):
        if len(v) < 3:
            return None
        ang = np.arctan2(v[:, 1] - self.cy, v[:, 0] - self.cx)
        order = np.roll(np.arange(len(v)), -int(np.argmin(ang)))
        v = v[order]
        return (ang[order].tolist(), v[:, 0].tolist(), v[:, 1].tolist(), ang[order], v)

    def locate(self, x: float, y: float) -> bool | None:
        """True, False or None (see the class docstring)."""
        outer = self.outer
        if outer is None:
            return False
        theta = math.atan2(y - self.cy, x - self.cx)
        ang, vx, vy = outer[0], outer[1], outer[2]
        j = bisect_right(ang, theta) - 1
        k = j + 1 if j + 1 < len(ang) else 0
        ax, ay = vx[j], vy[j]
        if (vx[k] - ax) * (y - ay) - (vy[k] - ay) * (x - ax) < 0.0:
            return False
        inner = self.inner
        if inner is None:
            return None
        ang, vx, vy = inner[0], inner[1], inner[2]
        j = bisect_right(ang, theta) - 1
        k = j + 1 if j + 1 < len(ang) else 0
        ax, ay = vx[j], vy[j]
        if (vx[k] - ax) * (y - ay) - (vy[k] - ay) * (x - ax) >= 0.0:
            return True
        return None

    def locate_many(self, points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Vectorised :meth:`locate`: (certified yes, certified no) boolean arrays."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        k = len(pts)
        if self.outer is None:
            return np.zeros(k, dtype=bool), np.ones(k, dtype=bool)
        theta = np.arctan2(pts[:, 1] - self.cy, pts[:, 0] - self.cx)
        no = ~self._inside(self.outer, pts, theta)
        yes = (self._inside(self.inner, pts, theta) & ~no if self.inner is not None
               else np.zeros(k, dtype=bool))
        return yes, no

    @staticmethod
    def _inside(table, pts: np.ndarray, theta: np.ndarray) -> np.ndarray:
        ang, v = table[3], table[4]
        n = len(v)
        j = np.searchsorted(ang, theta, side="right") - 1
        j[j < 0] = n - 1
        a = v[j]
        b = v[(j + 1) % n]
        return ((b[:, 0] - a[:, 0]) * (pts[:, 1] - a[:, 1])
                - (b[:, 1] - a[:, 1]) * (pts[:, 0] - a[:, 0])) >= 0.0
