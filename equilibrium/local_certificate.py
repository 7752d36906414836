"""Exact margin certificates from the few wedges a disc meets (TEST-SAMPLE, Fig. 7, with a disc).

:class:`equilibrium.polygons.PolygonPair` locates points by angle around a fixed point c
inside Y_inner: wedge k, between the rays from c through v_k and v_{k+1}, holds inner edge k
and outer triangle k (paper, Fig. 8), and inside it

* Y_inner ∩ W_k = W_k ∩ {z on the inner side of edge k's line},
* Y_outer ∩ W_k = W_k ∩ {z on the inner side of both sides (v_k, w_k), (w_k, v_{k+1})}.

So a disc D(y, r) lies in Y_inner if and only if its centre is at least r from the line of
inner edge k for every wedge k that D meets (each such line supports Y_inner, hence the "only
if"; D ∩ W_k lies in W_k ∩ that half-plane, hence the "if"); and D leaves Y_outer if and only if
its centre is closer than r to the line of one outer side in a wedge that D meets. These are
exactly the certificates "y in Y_inner eroded by r" and "y outside Y_outer eroded by r" of
:mod:`equilibrium.margins`, but with the polygons as they are now, in O(log N + m) scalar
operations for a disc meeting m wedges (one to three for a margin small against the region),
instead of O(N) array work. The outer triangles a disc meets lie in those wedges too, which is
where :func:`nearest_refinable` looks for the next triangle to refine.
"""

from __future__ import annotations

import math
from bisect import bisect_right

from .polygons import PolygonPair
from .tolerances import WEDGE_ANGLE_SLACK

ALL_WEDGES_HALF_ANGLE: float = math.pi / 3
"""Half-angle (rad) seen from c beyond which a disc is taken to meet every wedge (its centre
is then within r / sin(π/3) ≈ 1.15 r of c): the wedge range is only computed for discs that
subtend less, so that it can never wrap the long way round."""


def wedges_meeting_disc(pair: PolygonPair, x: float, y: float,
                        radius: float) -> tuple[int, int]:
    """(first wedge j0, count m): wedges j0, j0 + 1, ..., j0 + m − 1 (mod N) contain every
    wedge that the closed disc of ``radius`` (m) around (x, y) meets (all N when it subtends
    ALL_WEDGES_HALF_ANGLE or more seen from the pair's centre)."""
    ang = pair.ang
    n = len(ang)
    dx = x - pair.cx
    dy = y - pair.cy
    rho = math.hypot(dx, dy)
    if radius >= rho * math.sin(ALL_WEDGES_HALF_ANGLE):
        return 0, n
    phi = math.asin(radius / rho) + WEDGE_ANGLE_SLACK
    theta = math.atan2(dy, dx)
    lo = theta - phi
    if lo < -math.pi:
        lo += 2.0 * math.pi
    hi = theta + phi
    if hi > math.pi:
        hi -= 2.0 * math.pi
    j0 = bisect_right(ang, lo) - 1
    if j0 < 0:
        j0 = n - 1
    j1 = bisect_right(ang, hi) - 1
    if j1 < 0:
        j1 = n - 1
    m = j1 - j0 + 1 if j1 >= j0 else j1 - j0 + 1 + n
    return j0, m


def certify_disc(pair: PolygonPair, x: float, y: float, r: float) -> bool | None:
    """True if the disc of radius r (m) around (x, y) lies in Y_inner (so in Y), False if it
    leaves Y_outer (so leaves Y), None if the current polygons cannot tell."""
    j0, m = wedges_meeting_disc(pair, x, y, r)
    vx, vy, wx, wy = pair.vx, pair.vy, pair.wx, pair.wy
    # An outer side shorter than this is a repeated point (a closed triangle's apex a
    # round-off from its vertex): its line points anywhere, so it certifies nothing.
    tiny = pair.repeated_vertex
    n = len(vx)
    inside = True
    leaves = False
    k = j0
    for _ in range(m):
        k1 = k + 1 if k + 1 < n else 0
        ax, ay, bx, by = vx[k], vy[k], vx[k1], vy[k1]
        px, py = wx[k], wy[k]
        # Outer sides a→w and w→b: left of each by at least r, or the disc leaves Y_outer.
        ex, ey = px - ax, py - ay
        length = math.hypot(ex, ey)
        if length > tiny and ex * (y - ay) - ey * (x - ax) < r * length:
            leaves = True
        ex, ey = bx - px, by - py
        length = math.hypot(ex, ey)
        if length > tiny and ex * (y - py) - ey * (x - px) < r * length:
            leaves = True
        if inside:
            ex, ey = bx - ax, by - ay
            length = math.hypot(ex, ey)
            if length > 0.0 and ex * (y - ay) - ey * (x - ax) < r * length:
                inside = False
        if leaves and not inside:
            return False
        k = k1
    if inside:
        return True
    return False if leaves else None


def _segment_distance(x: float, y: float, ax: float, ay: float, bx: float,
                      by: float) -> float:
    dx, dy = bx - ax, by - ay
    rx, ry = x - ax, y - ay
    dd = dx * dx + dy * dy
    s = (rx * dx + ry * dy) / dd if dd > 0.0 else 0.0
    s = 0.0 if s < 0.0 else (1.0 if s > 1.0 else s)
    return math.hypot(rx - s * dx, ry - s * dy)


def triangle_distance(x: float, y: float, ax: float, ay: float, wx: float, wy: float,
                      bx: float, by: float) -> float:
    """Distance (m) from (x, y) to the counter-clockwise triangle (a, w, b); 0 inside it."""
    if ((wx - ax) * (y - ay) - (wy - ay) * (x - ax) >= 0.0
            and (bx - wx) * (y - wy) - (by - wy) * (x - wx) >= 0.0
            and (ax - bx) * (y - by) - (ay - by) * (x - bx) >= 0.0):
        return 0.0
    return min(_segment_distance(x, y, ax, ay, wx, wy), _segment_distance(x, y, wx, wy, bx, by),
               _segment_distance(x, y, bx, by, ax, ay))


def nearest_refinable(pair: PolygonPair, x: float, y: float, reach: float,
                      eps: float) -> int | None:
    """The outer triangle of area > ``eps`` (m²) nearest to (x, y) among those closer than
    ``reach`` (m) (the largest of the nearest on a tie), or None: the next triangle a margin
    query refines."""
    j0, m = wedges_meeting_disc(pair, x, y, reach)
    vx, vy, wx, wy, area = pair.vx, pair.vy, pair.wx, pair.wy, pair.area
    n = len(vx)
    best: int | None = None
    best_d = reach
    best_a = 0.0
    k = j0
    for _ in range(m):
        a = area[k]
        k1 = k + 1 if k + 1 < n else 0
        if a > eps:
            d = triangle_distance(x, y, vx[k], vy[k], wx[k], wy[k], vx[k1], vy[k1])
            if d < best_d or (d == best_d and best is not None and a > best_a):
                best, best_d, best_a = k, d, a
        k = k1
    return best
