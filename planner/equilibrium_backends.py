"""Interchangeable equilibrium tests for the planner's state-validity checker.

Every backend answers "is the CM at (x, y) in static equilibrium for stance σ?" and keeps one
object per stance for the whole search, keyed by the stance's (limb, hold) pairs:

* ``test-sample`` (default): a TEST-SAMPLE cache per stance (paper, Fig. 7) — exact up to ε,
  most queries cost no SOCP;
* ``socp``: one SOCP (8) per query — exact, slow;
* ``project``: PROJECT's inner polygon per stance, precomputed at ε (misses the gap);
* ``polygon``: the support polygon — the classical approximation, wrong on steep terrain;
* ``linear``: inscribed k-sided friction pyramids (default 6), projected exactly.

The approximate ones exist to measure how often they accept postures that are not in
equilibrium (``stanceplan verify`` finds them).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Hashable
from dataclasses import dataclass
from functools import partial

from equilibrium import (
    PolygonLookup,
    SocpPerQuery,
    Stance,
    TestSampleCache,
    linearized_region,
    project,
    support_polygon,
)

from .exceptions import UnknownBackend

DEFAULT_PROJECT_EPS: float = 1e-4
"""ε (m²) of the ``project`` backend's precomputation."""

DEFAULT_LINEAR_SIDES: int = 6
"""Pyramid sides of the ``linear`` backend."""


@dataclass
class BackendStats:
    """Counters over all stances: queries, SOCPs, cache hits, time in queries (s)."""

    queries: int = 0
    socps: int = 0
    hits: int = 0
    lookups: int = 0
    """Queries the testers answered themselves: :attr:`queries` plus the planner's own look-ups
    in the same caches (CM targets); ``hits`` counts among these."""
    stances: int = 0
    time: float = 0.0

    def to_dict(self) -> dict[str, float]:
        """Plain-data form."""
        return {"queries": self.queries, "socps": self.socps, "hits": self.hits,
                "lookups": self.lookups, "stances": self.stances, "time_s": self.time,
                "socp_fraction": self.socps / self.queries if self.queries else 0.0}


class EquilibriumBackend:
    """Base class: one tester per stance, built on first use by :meth:`_build`."""

    name = "base"
    exact = False

    def __init__(self) -> None:
        self._testers: dict[Hashable, object] = {}
        self._stats = BackendStats()

    def _build(self, stance: Stance) -> object:
        raise NotImplementedError

    def tester(self, key: Hashable, stance: Stance) -> object:
        """The per-stance tester (built once per key)."""
        t = self._testers.get(key)
        if t is None:
            t = self._build(stance)
            self._testers[key] = t
            self._stats.stances += 1
        return t

    def contains(self, key: Hashable, stance: Stance, cm_xy, margin: float = 0.0) -> bool:
        """Whether the CM at ``cm_xy`` (m) is in equilibrium for the stance ``key``, at least
        ``margin`` (m) inside this backend's region."""
        query = self.query(key, stance, margin)
        start = time.perf_counter()
        answer = bool(query(cm_xy))
        self._stats.time += time.perf_counter() - start
        self._stats.queries += 1
        return answer

    def query(self, key: Hashable, stance: Stance, margin: float = 0.0) -> Callable[..., bool]:
        """The stance's test at this margin as one callable on ``cm_xy``, for a caller that
        asks it many times (the validity check): it counts each query and its time in
        :attr:`counters` itself, as :meth:`contains` does."""
        t = self.tester(key, stance)
        if margin:
            return partial(t.contains, margin=margin)  # type: ignore[attr-defined]
        return t.contains  # type: ignore[attr-defined]

    @property
    def counters(self) -> BackendStats:
        """The live counters (queries, time) that :meth:`contains`, or a caller of
        :meth:`query`, updates; :attr:`stats` adds the testers' SOCPs and hits."""
        return self._stats

    @property
    def stats(self) -> BackendStats:
        """Counters, with SOCPs and hits read from the testers."""
        s = self._stats
        s.socps = sum(int(getattr(t, "socps", 0)) for t in self._testers.values())
        s.hits = sum(int(getattr(t, "hits", 0)) for t in self._testers.values())
        s.lookups = sum(int(getattr(t, "queries", 0)) for t in self._testers.values())
        return s


class TestSampleBackend(EquilibriumBackend):
    """A TEST-SAMPLE cache per stance (exact up to ε)."""

    __test__ = False
    name = "test-sample"
    exact = True

    def __init__(self, eps: float | None = None):
        super().__init__()
        self.eps = eps

    def _build(self, stance: Stance) -> object:
        return TestSampleCache(stance, self.eps)

    def cache(self, key: Hashable, stance: Stance) -> TestSampleCache:
        """The stance's TEST-SAMPLE cache (the planner samples CM targets from it)."""
        return self.tester(key, stance)  # type: ignore[return-value]

    def query(self, key: Hashable, stance: Stance, margin: float = 0.0) -> Callable[..., bool]:
        """As :meth:`EquilibriumBackend.query`; with a margin, the cache's
        :meth:`equilibrium.TestSampleCache.margin_test` (the margin checked once, not per
        query)."""
        if margin:
            return self.cache(key, stance).margin_test(margin)
        return super().query(key, stance, margin)


class SocpBackend(EquilibriumBackend):
    """One SOCP (8) per query (exact)."""

    name = "socp"
    exact = True

    def _build(self, stance: Stance) -> object:
        return SocpPerQuery(stance)

    @property
    def stats(self) -> BackendStats:
        s = super().stats
        s.hits = 0
        return s


class _Lookup(PolygonLookup):
    def __init__(self, lookup: PolygonLookup, socps: int):
        self.__dict__.update(lookup.__dict__)
        self.socps = socps


class ProjectBackend(EquilibriumBackend):
    """PROJECT's inner polygon per stance, precomputed at ε (m²)."""

    name = "project"

    def __init__(self, eps: float = DEFAULT_PROJECT_EPS):
        super().__init__()
        self.eps = eps

    def _build(self, stance: Stance) -> object:
        result = project(stance, self.eps)
        return _Lookup(PolygonLookup.from_project(result, stance), result.socps)


class PolygonBackend(EquilibriumBackend):
    """The support polygon (convex hull of the contacts' horizontal positions)."""

    name = "polygon"

    def _build(self, stance: Stance) -> object:
        return PolygonLookup(support_polygon(stance))


class LinearBackend(EquilibriumBackend):
    """Inscribed k-sided pyramids, projected exactly."""

    name = "linear"

    def __init__(self, sides: int = DEFAULT_LINEAR_SIDES):
        super().__init__()
        self.sides = sides

    def _build(self, stance: Stance) -> object:
        result = linearized_region(stance, self.sides)
        return _Lookup(PolygonLookup(result.inner), result.socps)


BACKENDS: dict[str, Callable[[], EquilibriumBackend]] = {
    "test-sample": TestSampleBackend, "socp": SocpBackend, "project": ProjectBackend,
    "polygon": PolygonBackend, "linear": LinearBackend,
}


def make_backend(name: str) -> EquilibriumBackend:
    """A backend by its command-line name."""
    try:
        return BACKENDS[name]()
    except KeyError:
        raise UnknownBackend(name, sorted(BACKENDS)) from None
