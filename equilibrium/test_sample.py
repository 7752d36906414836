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
from .exceptions import InvalidQuery
from .friction_models import FrictionModel
from .polygons import IN_GAP, INSIDE, OUTSIDE
from .stance import Stance
from .tolerances import DEFAULT_TEST_EPS

log = logging.getLogger(__name__)

MAX_ITERATIONS_PER_QUERY: int = 200
"""Safety net (SOCPs) for one query; Theorem 2 keeps real counts far below it. Reaching it
falls back to one SOCP (8) for that query."""


def default_test_eps(stance: Stance) -> float:
    """TEST-SAMPLE's default ε (m²): DEFAULT_TEST_EPS, scaled by L² for stances under 1 m."""
    return DEFAULT_TEST_EPS * min(1.0, stance.length_scale ** 2)


class TestSampleCache:
    """Per-stance TEST-SAMPLE cache (Fig. 7) with counters.

    Args:
        stance: the contacts.
        eps: ε (m²): a query whose outer triangle has at most this area is declared feasible;
            default :func:`default_test_eps` (1e-8 m² for stances of a metre or more).
        friction: friction model (default: exact cone).
        box_half_width: bounding box (m) for unbounded regions; queries outside it are
            answered ``False``.

    Counters: ``queries``, ``hits`` (answered without an SOCP), ``updates`` (queries that
    needed SOCPs), ``declared`` (queries declared feasible by the ε rule), ``socps`` (all SOCPs,
    the three to five of the initialisation included), and ``update_log`` (α0 and SOCPs per
    update, for Theorem 2).
    """

    __test__ = False  # not a pytest test class

    def __init__(self, stance: Stance, eps: float | None = None, *,
                 friction: FrictionModel | None = None, box_half_width: float | None = None,
                 approximation: RegionApproximation | None = None):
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

    # ------------------------------------------------------------------ properties
    @property
    def socps(self) -> int:
        """SOCPs solved by this cache so far (fallback SOCPs (8) included)."""
        return self.approx.socps + self.fallbacks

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
    def contains(self, point) -> bool:
        """Whether the CM at horizontal position ``point`` = (x, y) (m) is in equilibrium."""
        try:
            x = float(point[0])
            y = float(point[1])
        except (TypeError, ValueError, IndexError):
            raise InvalidQuery(f"a query must be (x, y), got {point!r}", value=point) from None
        if not (math.isfinite(x) and math.isfinite(y)):
            raise InvalidQuery(f"a query must be finite, got {point!r}", value=point)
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

    def contains_many(self, points) -> np.ndarray:
        """Answer a batch of queries (k×2, m) in input order; returns a boolean array.

        Points inside Y_inner or outside Y_outer are decided in one vectorised pass; the rest
        go one by one through TEST-SAMPLE's update, in input order.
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
