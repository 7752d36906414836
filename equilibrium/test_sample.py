"""TEST-SAMPLE (paper, Fig. 7): amortised static-equilibrium tests for one stance.

A :class:`TestSampleCache` answers "is the CM at y in static equilibrium?" one query at a time.
It keeps inner and outer approximations of the support region; a query inside Y_inner is
feasible and one outside Y_outer is not, with no SOCP (a *cache hit*). Otherwise the query lies
in the outer triangle of exactly one inner edge; the cache solves (7) along that edge's normal,
splits the triangle (Fig. 8) and looks again, until the query is decided or its triangle has
area ≤ ε, when it is declared feasible. By Theorem 2 one query costs at most ln(α0/ε)/ln 4
SOCPs, and every update makes later updates less likely.
"""

from __future__ import annotations

import logging
import math
import time
from pathlib import Path

import numpy as np

from .approximation import (
    RegionApproximation,
    RegionStatus,
    Shape,
    UpdateRecord,
    check_eps,
)
from .clarabel_solver import FeasibilitySolver
from .exceptions import InvalidQuery, InvalidStance
from .friction_models import FrictionModel
from .local_certificate import certify_disc, nearest_refinable
from .margins import (
    ErosionPair,
    MarginBounds,
    check_length,
    erode,
    signed_distance,
)
from .polygons import IN_GAP, INSIDE, OUTSIDE, distance_to_segment
from .stance import Stance
from .tolerances import DEFAULT_MARGIN_ACCURACY, DEFAULT_TEST_EPS

log = logging.getLogger(__name__)

MAX_ITERATIONS_PER_QUERY: int = 200
"""Safety net (SOCPs) for one query; Theorem 2 keeps real counts far below it. Reaching it
falls back to one SOCP (8) for that query."""

MAX_ITERATIONS_PER_MARGIN_QUERY: int = 2000
"""Safety net (SOCPs) for one margin query (:meth:`TestSampleCache.contains` with a margin, or
:meth:`TestSampleCache.margin`), which may refine every outer triangle the disc meets.
Reaching it answers ``False`` (not certified) or returns the bounds reached so far."""


def default_test_eps(stance: Stance) -> float:
    """TEST-SAMPLE's default ε (m²): DEFAULT_TEST_EPS, scaled by L² for stances under 1 m."""
    return DEFAULT_TEST_EPS * min(1.0, stance.length_scale ** 2)


def default_margin_accuracy(stance: Stance) -> float:
    """Default accuracy (m) of :meth:`TestSampleCache.margin`: DEFAULT_MARGIN_ACCURACY × L."""
    return DEFAULT_MARGIN_ACCURACY * stance.length_scale


class _Erosion:
    """Y_inner and Y_outer eroded by one margin r, for O(log N) certificates (built lazily).

    Built from the polygons of one :attr:`PolygonPair.version`, it stays a *sound* certificate
    after later refinements (Y_inner only grows and Y_outer only shrinks), if a less tight
    one; ``misses`` counts the queries it failed to decide since, each then checked exactly
    against the current polygons (:func:`certify_disc`). Before its first build it decides
    nothing (``version`` −1).
    """

    __slots__ = ("locate", "locate_many", "misses", "r", "version")

    def __init__(self, r: float):
        self.r = r
        self.version = -1
        self.misses = 0
        self.locate = _undecided
        self.locate_many = _undecided_many

    def build(self, pair) -> None:
        """Erode the current polygons (O(N) array work)."""
        lookup = ErosionPair(erode(pair.inner_vertices(), self.r),
                             erode(pair.outer_vertices(), self.r))
        self.locate = lookup.locate
        self.locate_many = lookup.locate_many
        self.version = pair.version
        self.misses = 0


def _undecided(x: float, y: float) -> bool | None:
    return None


def _undecided_many(points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    k = len(points)
    return np.zeros(k, dtype=bool), np.zeros(k, dtype=bool)


REBUILD_MISSES: int = 2
"""A stale erosion (the polygons were refined since it was built) is rebuilt, at O(N) cost
(about as much as 2N exact wedge checks), once it has left this many queries per polygon
vertex N undecided since its last build: until then each such query is checked exactly with
the current polygons (:func:`certify_disc`, O(log N) plus a few wedges). A rent-or-buy rule:
rebuilds cost at most about as much as the stale lookups they save, however the refinements
and queries interleave."""


def query_point(point) -> tuple[float, float]:
    """A query's horizontal CM position ``point`` = (x, y) (m) as two floats; raises
    :class:`InvalidQuery` unless it is two finite numbers (the check of every single query:
    :meth:`TestSampleCache.contains`, :meth:`~TestSampleCache.margin_test`,
    :meth:`~TestSampleCache.margin`)."""
    try:
        x = float(point[0])
        y = float(point[1])
        if len(point) != 2:
            raise IndexError
    except (TypeError, ValueError, IndexError):
        raise InvalidQuery(f"a query must be (x, y), got {point!r}", value=point) from None
    if not (math.isfinite(x) and math.isfinite(y)):
        raise InvalidQuery(f"a query must be finite, got {point!r}", value=point)
    return x, y


class TestSampleCache:
    """Per-stance TEST-SAMPLE cache (Fig. 7) with counters.

    Args:
        stance: the contacts.
        eps: ε (m²): a query whose outer triangle has at most this area is declared feasible;
            default :func:`default_test_eps` (1e-8 m² for stances of a metre or more).
        friction: friction model (default: exact cone).
        box_half_width: initial bounding box (m): it grows while a bounded region reaches it
            (:mod:`equilibrium.bounding_box`); a region certified unbounded is clipped to it,
            and queries outside it are then answered ``False``.

    Counters: ``queries``, ``hits`` (answered without an SOCP), ``updates`` (queries that
    needed SOCPs), ``declared`` (queries declared feasible by the ε rule), ``socps`` (all SOCPs,
    the three to five of the initialisation included), and ``update_log`` (α0 and SOCPs per
    update, for Theorem 2; plain queries only: a margin query may refine several triangles, to
    which Theorem 2's per-triangle bound does not apply). Margin queries (:meth:`contains`
    with ``margin``, :meth:`margin`) share the polygons and these counters with plain ones.
    """

    __test__ = False  # not a pytest test class

    def __init__(self, stance: Stance, eps: float | None = None, *,
                 friction: FrictionModel | None = None, box_half_width: float | None = None,
                 approximation: RegionApproximation | None = None):
        if not isinstance(stance, Stance):
            raise InvalidStance(f"TestSampleCache takes an equilibrium.Stance, got "
                                f"{type(stance).__name__}")
        self.stance = stance
        self.eps = default_test_eps(stance) if eps is None else check_eps(eps)
        self.approx = approximation or RegionApproximation(stance, friction, box_half_width)
        self.queries = 0
        self.hits = 0
        self.updates = 0
        self.declared = 0
        self.fallbacks = 0
        self.update_log: list[UpdateRecord] = []
        self.solve_time = 0.0
        self._pair = self.approx.pair
        self._feasibility: FeasibilitySolver | None = None
        self._erosions: dict[float, _Erosion] = {}
        self._last_erosion: _Erosion | None = None

    # ------------------------------------------------------------------ properties
    @property
    def socps(self) -> int:
        """SOCPs solved by this cache so far (fallback SOCPs (8) and the bounding box's
        certificates included)."""
        return self.approx.socps + self.approx.box_socps + self.fallbacks

    @property
    def status(self) -> RegionStatus:
        """The region's status (solving the initial SOCPs if not done yet)."""
        return self.approx.status

    @property
    def inner(self) -> np.ndarray:
        """Current Y_inner, counter-clockwise (m)."""
        return self.approx.inner_vertices()

    @property
    def outer(self) -> np.ndarray:
        """Current Y_outer, counter-clockwise (m)."""
        return self.approx.outer_vertices()

    @property
    def refinements(self) -> int:
        """Polygon refinements so far: SOCPs (7) after the initial ones (one split each)."""
        return self.approx.socps - self.approx.initial_socps

    @property
    def hit_rate(self) -> float:
        """Fraction of queries answered without an SOCP."""
        return self.hits / self.queries if self.queries else 0.0

    def stats(self) -> dict[str, float]:
        """Counters as a dictionary."""
        return {"queries": self.queries, "hits": self.hits, "updates": self.updates,
                "declared": self.declared, "socps": self.socps, "fallbacks": self.fallbacks,
                "refinements": self.refinements, "hit_rate": self.hit_rate}

    # ------------------------------------------------------------------ queries
    def contains(self, point, margin: float = 0.0) -> bool:
        """Whether the CM at horizontal position ``point`` = (x, y) (m) is in equilibrium.

        With ``margin`` = r > 0 (m): whether the whole disc of radius r around the point is
        (certified to be) in the support region Y. Yes is certified by the point lying in
        Y_inner eroded by r, no by it lying outside Y_outer eroded by r; otherwise the outer
        triangles the disc meets are refined (nearest first, one SOCP (7) each, kept for
        every later query) until one certificate holds. The ε rule applies as in Fig. 7: when
        every triangle the disc still meets outside Y_inner has area ≤ ε, the answer is yes,
        so a "yes" certifies that every point of the disc lies in Y or in an outer triangle of
        area ≤ ε (exactly in Y for ε → 0); a "no" is always exact. ``margin = 0`` is the plain
        test, at the plain cost. For degenerate regions (a segment or a point) and empty ones
        every positive margin is answered ``False``; an unbounded region is replaced by its
        intersection with the bounding box, whose sides then count as boundary.
        """
        x, y = query_point(point)
        if margin:
            if not (margin.__class__ is float and 0.0 < margin < math.inf):
                margin = check_length(margin, "margin")
            return self._contains_margin(x, y, margin)
        self.queries += 1
        pair = self._pair
        if pair is None:
            return self._contains_slow(x, y)
        code, j = pair.locate(x, y)
        if code == INSIDE:
            self.hits += 1
            return True
        if code == OUTSIDE:
            self.hits += 1
            return False
        return self._update(x, y, j)

    __contains__ = contains

    def margin_test(self, margin: float):
        """:meth:`contains` at a fixed ``margin`` (m, > 0) as one callable on a point
        ``(x, y)``, for a caller that asks it many times (the planner's validity check): the
        margin is checked once, not per query; the point as :meth:`contains` checks it
        (:func:`query_point`). The same answers, counters and errors as :meth:`contains`."""
        r = check_length(margin, "margin", allow_zero=False)
        contains_margin = self._contains_margin

        def test(point) -> bool:
            x, y = query_point(point)
            return contains_margin(x, y, r)

        return test

    def contains_many(self, points, margin: float = 0.0) -> np.ndarray:
        """Answer a batch of queries (k×2, m) in input order; returns a boolean array.

        Points inside Y_inner or outside Y_outer are decided in one vectorised pass; the rest
        go one by one through TEST-SAMPLE's update, in input order. With ``margin`` r > 0
        (m), each answer is that of :meth:`contains` with that margin (the eroded polygons
        decide most points in one vectorised pass).
        """
        try:
            pts = np.asarray(points, dtype=float)
        except (TypeError, ValueError):
            raise InvalidQuery("a batch must be a k×2 array of numbers") from None
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise InvalidQuery(f"a batch must be a k×2 array, got shape {pts.shape}",
                               value=pts.shape)
        if not np.isfinite(pts).all():
            bad = int(np.flatnonzero(~np.all(np.isfinite(pts), axis=1))[0])
            raise InvalidQuery(f"query {bad} is not finite: {pts[bad].tolist()}",
                               value=pts[bad])
        if margin:
            return self._contains_many_margin(pts, check_length(margin, "margin"))
        if self._pair is None:
            self.approx.initialize()
            self._pair = self.approx.pair
        pair = self._pair
        k = len(pts)
        self.queries += k
        if pair is None:
            self.hits += k
            return self.approx.degenerate_contains(pts)
        result, in_gap, _ = pair.locate_many(pts)
        undecided = np.flatnonzero(in_gap)
        self.hits += k - len(undecided)
        for i in undecided:
            x, y = float(pts[i, 0]), float(pts[i, 1])
            code, j = pair.locate(x, y)
            if code == IN_GAP:
                result[i] = self._update(x, y, j)
            else:
                self.hits += 1
                result[i] = code == INSIDE
        return result

    def _contains_slow(self, x: float, y: float) -> bool:
        """A query before initialisation, or on an empty, point or segment region."""
        approx = self.approx
        approx.initialize()
        self._pair = approx.pair
        if self._pair is not None:
            self.queries -= 1
            return self.contains((x, y))
        self.hits += 1
        seg = approx.segment
        if seg is None:
            return False
        px, py = float(seg[0, 0]), float(seg[0, 1])
        dx, dy = float(seg[-1, 0]) - px, float(seg[-1, 1]) - py
        dd = dx * dx + dy * dy
        s = 0.0 if dd == 0.0 else min(1.0, max(0.0, ((x - px) * dx + (y - py) * dy) / dd))
        return math.hypot(x - px - s * dx, y - py - s * dy) <= approx.width_tolerance

    def _update(self, x: float, y: float, j: int) -> bool:
        """TEST-SAMPLE's loop (Fig. 7) for a query in the outer triangle of edge j."""
        pair = self._pair
        assert pair is not None
        start = time.perf_counter()
        self.updates += 1
        alpha0 = pair.area[j]
        iterations = 0
        answer = False
        while True:
            if pair.area[j] <= self.eps:
                self.declared += 1
                answer = True
                break
            if iterations >= MAX_ITERATIONS_PER_QUERY:
                log.warning("query (%g, %g) not decided after %d SOCPs; solving (8)", x, y,
                            iterations)
                answer = self._feasible(x, y)
                break
            self.approx.refine_edge(j)
            iterations += 1
            code, j = pair.locate(x, y)
            if code != IN_GAP:
                answer = code == INSIDE
                break
        self.update_log.append(UpdateRecord(alpha0, iterations))
        self.solve_time += time.perf_counter() - start
        return answer

    def _feasible(self, x: float, y: float) -> bool:
        if self._feasibility is None:
            self._feasibility = FeasibilitySolver(self.stance, self.approx.friction)
        self.fallbacks += 1
        return self._feasibility.feasible((x, y))

    # ------------------------------------------------------------------ margins
    def _erosion(self, r: float) -> _Erosion:
        er = self._erosions.get(r)
        if er is None:
            if len(self._erosions) >= 64:
                self._erosions.clear()
            er = self._erosions[r] = _Erosion(r)
        self._last_erosion = er
        return er

    def _contains_margin(self, x: float, y: float, r: float) -> bool:
        self.queries += 1
        pair = self._pair
        if pair is None:
            self.approx.initialize()
            pair = self._pair = self.approx.pair
            if pair is None:  # empty, a point or a segment: no disc fits
                self.hits += 1
                return False
        er = self._last_erosion
        if er is None or er.r != r:
            er = self._erosion(r)
        answer = er.locate(x, y)
        if answer is not None:
            self.hits += 1
            return answer
        if er.version != pair.version:
            er.misses += 1
            if er.misses >= REBUILD_MISSES * len(pair):
                er.build(pair)
                answer = er.locate(x, y)
                if answer is not None:
                    self.hits += 1
                    return answer
        return self._update_margin(x, y, r)

    def _contains_many_margin(self, pts: np.ndarray, r: float) -> np.ndarray:
        if self._pair is None:
            self.approx.initialize()
            self._pair = self.approx.pair
        k = len(pts)
        if self._pair is None:
            self.queries += k
            self.hits += k
            return np.zeros(k, dtype=bool)
        er = self._erosion(r)
        if er.version != self._pair.version and k + er.misses >= REBUILD_MISSES * len(self._pair):
            er.build(self._pair)  # one O(N) build for a batch that large
        yes, no = er.locate_many(pts)
        result = yes.copy()
        undecided = np.flatnonzero(~yes & ~no)
        self.queries += k - len(undecided)
        self.hits += k - len(undecided)
        for i in undecided:
            result[i] = self._contains_margin(float(pts[i, 0]), float(pts[i, 1]), r)
        return result

    def _refinable(self, x: float, y: float, reach: float) -> int | None:
        """The outer triangle of area > ε nearest to (x, y) among those closer than
        ``reach`` (m), or None."""
        pair = self._pair
        assert pair is not None
        return nearest_refinable(pair, x, y, reach, self.eps)

    def _update_margin(self, x: float, y: float, r: float) -> bool:
        """Refine the outer triangles the disc D((x, y), r) meets until a certificate holds."""
        pair = self._pair
        assert pair is not None
        start = time.perf_counter()
        iterations = 0
        while True:
            answer = certify_disc(pair, x, y, r)
            if answer is not None:
                break
            j = nearest_refinable(pair, x, y, r, self.eps)
            if j is None:
                self.declared += 1  # the ε rule: every triangle the disc meets is ≤ ε
                answer = True
                break
            if iterations >= MAX_ITERATIONS_PER_MARGIN_QUERY:
                log.warning("margin query (%g, %g, r=%g) not decided after %d SOCPs; "
                            "answering not certified", x, y, r, iterations)
                answer = False
                break
            self.approx.refine_edge(j)
            iterations += 1
        if iterations:
            self.updates += 1
            self.solve_time += time.perf_counter() - start
        else:  # decided by the current polygons (the erosion was stale or on its boundary)
            self.hits += 1
        return answer

    def margin(self, point, accuracy: float | None = None) -> MarginBounds:
        """Certified bounds on the signed distance (m) from ``point`` to Y's boundary.

        The signed distance d(y) is positive inside Y (the radius of the largest disc around
        y inside Y), negative outside (minus the distance to Y). Since it grows with the set,
        ``lower`` = d to Y_inner and ``upper`` = d to Y_outer bracket it; the outer triangles
        nearest y (those within max(upper, −lower), where Y's nearest boundary point lies) are
        refined until ``upper − lower ≤ accuracy`` (m, default
        :func:`default_margin_accuracy`), or until all of them have area ≤ ε (the ε rule:
        then ``converged`` is False; the bounds stay certified).

        Special regions: empty → (−inf, −inf); degenerate (a segment or a point, no interior)
        → d(y) = −dist(y, segment), bracketed within the degenerate-width tolerance, so a
        point on the segment gets upper = 0; unbounded → the distance to the boundary of Y ∩
        the bounding box.
        """
        x, y = query_point(point)
        acc = (DEFAULT_MARGIN_ACCURACY * self.approx.length_scale if accuracy is None
               else check_length(accuracy, "accuracy", allow_zero=False))
        self.queries += 1
        if self._pair is None:
            self.approx.initialize()
            self._pair = self.approx.pair
        pair = self._pair
        if pair is None:
            self.hits += 1
            seg = self.approx.segment
            if seg is None:
                return MarginBounds(-math.inf, -math.inf)
            d = float(distance_to_segment(np.array([[x, y]]), seg[0], seg[-1])[0])
            tol = self.approx.width_tolerance
            return MarginBounds(-(d + tol), -max(d - tol, 0.0))
        iterations = 0
        converged = True
        start = time.perf_counter()
        while True:
            lower = signed_distance(pair.inner_vertices(), x, y)
            upper = signed_distance(pair.outer_vertices(), x, y)
            lower = min(lower, upper)  # one shared vertex can differ by round-off
            if upper - lower <= acc:
                break
            j = self._refinable(x, y, max(upper, -lower) + acc)
            if j is None or iterations >= MAX_ITERATIONS_PER_MARGIN_QUERY:
                converged = False
                break
            self.approx.refine_edge(j)
            iterations += 1
        if iterations:
            self.updates += 1
            self.solve_time += time.perf_counter() - start
        else:
            self.hits += 1
        return MarginBounds(lower, upper, converged)

    def margin_many(self, points, accuracy: float | None = None) -> list[MarginBounds]:
        """:meth:`margin` for each of k×2 points, in input order."""
        pts = np.asarray(points, dtype=float).reshape(-1, 2)
        return [self.margin(p, accuracy) for p in pts]

    # ------------------------------------------------------------------ whole region
    def refine_to(self, eps: float) -> None:
        """Run PROJECT on the cache's own polygons until their gap is at most ``eps`` (m²)."""
        self.approx.refine_to(eps)
        self._pair = self.approx.pair

    @property
    def shape(self) -> Shape:
        """The region's representation (polygon, segment, point, empty)."""
        self.approx.initialize()
        return self.approx.shape

    # ------------------------------------------------------------------ files
    def save(self, path: str | Path) -> None:
        """Save the polygons to ``path`` (``.npz`` or ``.json``; never pickle)."""
        from .cache_file import save_cache

        save_cache(self, Path(path))

    @classmethod
    def load(cls, path: str | Path, stance: Stance) -> TestSampleCache:
        """Load a cache saved by :meth:`save`; the stance must be the one it was built for."""
        from .cache_file import load_cache

        return load_cache(Path(path), stance)
