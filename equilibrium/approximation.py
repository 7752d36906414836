"""The state PROJECT and TEST-SAMPLE share: a stance's solver and its polygon pair.

:class:`RegionApproximation` owns the Clarabel solver of (7) for one stance, initialises
Y_inner and Y_outer from a few extremal points (detecting empty, degenerate and unbounded
regions), and refines them one SOCP at a time. PROJECT (Fig. 3) refines the largest outer
triangle until the gap is at most ε (:meth:`RegionApproximation.refine_to`); TEST-SAMPLE
(Fig. 7) refines only the triangle that holds a query (:mod:`equilibrium.test_sample`).
"""

from __future__ import annotations

import enum
import heapq
import logging
import math
from dataclasses import dataclass
from typing import Protocol

import numpy as np

from .bounding_box import MAX_BOX_FACTOR, default_box_half_width
from .clarabel_solver import ExtremalPoint, ExtremalPointSolver, SolveStatus
from .exceptions import InvalidParameter, NotAPolygon, SolverError
from .friction_models import FrictionCone, FrictionModel
from .polygons import PolygonPair, SupportPoint, distance_to_segment
from .stance import Stance
from .tolerances import (
    DEGENERATE_WIDTH,
    EDGE_EXACT,
    EXACT_AREA_FLOOR,
)

log = logging.getLogger(__name__)

INITIAL_DIRECTIONS: tuple[float, ...] = (math.pi / 2, math.pi / 2 + 2 * math.pi / 3,
                                         math.pi / 2 + 4 * math.pi / 3)
"""Angles (rad) of the three SOCPs that start the approximation (η0 = 3 edges)."""


class RegionStatus(enum.Enum):
    """What kind of support region a stance has."""

    OK = "ok"
    """Bounded, with non-empty interior."""
    EMPTY = "empty"
    """No CM position is in equilibrium."""
    DEGENERATE = "degenerate"
    """Empty interior: a segment (e.g. two contacts on flat ground) or a point (one contact)."""
    UNBOUNDED = "unbounded"
    """Unbounded, as certified by the solver (e.g. two opposing frictional walls): (7) without
    the bounding box is dual infeasible in some direction. What is computed is the region's
    intersection with the box. A bounded region larger than the box is not this: the box
    grows until it holds it (:mod:`equilibrium.bounding_box`)."""


class Shape(enum.Enum):
    """The geometric representation in use."""

    UNKNOWN = "unknown"
    EMPTY = "empty"
    POINT = "point"
    SEGMENT = "segment"
    POLYGON = "polygon"


def check_eps(eps: float, name: str = "eps", *, allow_zero: bool = False) -> float:
    """Validate an area tolerance (m²)."""
    if isinstance(eps, bool) or not isinstance(eps, (int, float, np.floating)):
        raise InvalidParameter(name, eps, "a number")
    eps = float(eps)
    if not math.isfinite(eps) or eps < 0.0 or (eps == 0.0 and not allow_zero):
        raise InvalidParameter(name, eps, "positive and finite" if not allow_zero
                               else "non-negative and finite")
    return eps


class SupportOracle(Protocol):
    """Anything that solves (7): the farthest point of a convex set in a direction."""

    def solve(self, direction: tuple[float, float]) -> ExtremalPoint:
        """The extremal point in ``direction``."""
        ...


@dataclass
class UpdateRecord:
    """One TEST-SAMPLE update: the triangle area α0 that held the query, and the SOCPs spent."""

    alpha0: float
    iterations: int


class RegionApproximation:
    """Inner and outer approximations of one stance's support region, refined on demand.

    Args:
        stance: the contacts.
        friction: friction model (default: the exact cone of eq. 3).
        box_half_width: initial half-width (m) of the bounding box centred on the contacts'
            centroid, default :func:`default_box_half_width`: it grows while a bounded region
            reaches it, and clips a region certified unbounded.

    Counters: ``socps`` counts the problems (7) asked for, one per direction (what Theorems 1
    and 2 count); ``box_socps`` the SOCPs the bounding box cost on top (certificates of (7)
    without the box when a point reached it, re-solves in a grown box).
    """

    def __init__(self, stance: Stance, friction: FrictionModel | None = None,
                 box_half_width: float | None = None):
        if box_half_width is None:
            box_half_width = default_box_half_width(stance)
        if isinstance(box_half_width, bool) or not isinstance(box_half_width, (int, float)) \
                or not math.isfinite(box_half_width) or box_half_width <= 0:
            raise InvalidParameter("box_half_width", box_half_width, "positive and finite (m)")
        if box_half_width > MAX_BOX_FACTOR * stance.length_scale:
            raise InvalidParameter("box_half_width", box_half_width,
                                   f"at most {MAX_BOX_FACTOR:g} × the stance's size "
                                   f"({MAX_BOX_FACTOR * stance.length_scale:g} m)")
        self.stance: Stance | None = stance
        self.friction = friction or FrictionCone()
        self._box_half_width = float(box_half_width)
        self.solver: SupportOracle = ExtremalPointSolver(stance, self.friction,
                                                         self._box_half_width)
        self._setup(stance.length_scale)

    @classmethod
    def from_oracle(cls, oracle: SupportOracle, length_scale: float,
                    box_half_width: float = math.inf) -> RegionApproximation:
        """Approximate the projection of any convex set given by its extremal-point oracle.

        PROJECT and TEST-SAMPLE only need ``oracle.solve(a)``, returning the set's farthest
        point in direction a (paper, Section III-A: any A1, A2, t, B, u); see
        :class:`equilibrium.ConvexProjection`. ``length_scale`` (m) sets the tolerances.
        """
        self = cls.__new__(cls)
        self.stance = None
        self.friction = FrictionCone()
        self._box_half_width = float(box_half_width)
        self.solver = oracle
        self._setup(float(length_scale))
        return self

    def _setup(self, length_scale: float) -> None:
        self.length_scale = length_scale
        self.exact_height = EDGE_EXACT * length_scale
        self.width_tolerance = DEGENERATE_WIDTH * length_scale
        self.shape = Shape.UNKNOWN
        self.pair: PolygonPair | None = None
        self.segment: np.ndarray | None = None  # 2×2 endpoints, or 1×2 for a point
        self.unbounded = False
        self.socps = 0
        self.box_socps = 0
        self.initial_socps = 0
        self.eta0 = 0
        self.alpha0 = 0.0

    # ------------------------------------------------------------------ status
    @property
    def box_half_width(self) -> float:
        """The bounding box's current half-width (m): the initial one, grown while a bounded
        region reached it."""
        return float(getattr(self.solver, "box_half_width", self._box_half_width))

    @property
    def status(self) -> RegionStatus:
        """The region's status (initialising if needed)."""
        self.initialize()
        if self.shape is Shape.EMPTY:
            return RegionStatus.EMPTY
        if self.unbounded:
            return RegionStatus.UNBOUNDED
        if self.shape in (Shape.POINT, Shape.SEGMENT):
            return RegionStatus.DEGENERATE
        return RegionStatus.OK

    def _solve(self, direction: tuple[float, float]) -> ExtremalPoint:
        result = self.solver.solve(direction)
        self.socps += 1
        self.box_socps += result.extra_socps
        if result.status is SolveStatus.SOLVED and result.on_box:
            self.unbounded = True
        return result

    # ------------------------------------------------------------------ initialisation
    def initialize(self) -> None:
        """Find the first extremal points and the shape of the region (idempotent)."""
        if self.shape is not Shape.UNKNOWN:
            return
        support: list[SupportPoint] = []
        for theta in INITIAL_DIRECTIONS:
            a = (math.cos(theta), math.sin(theta))
            r = self._solve(a)
            if r.status is SolveStatus.INFEASIBLE:
                self._set_empty()
                return
            if r.status is not SolveStatus.SOLVED or r.point is None:
                raise SolverError(f"unexpected status {r.status} with a bounding box")
            support.append(SupportPoint(a, (float(r.point[0]), float(r.point[1]))))
        pts = np.array([s.point for s in support])
        tol = self.width_tolerance
        diam, (ip, iq) = max((float(np.linalg.norm(pts[i] - pts[j])), (i, j))
                              for i in range(3) for j in range(i + 1, 3))
        if diam <= tol:
            # All three supporting lines pass through one point: the region is that point.
            self._set_degenerate(pts.mean(axis=0, keepdims=True))
            return
        p, q = pts[ip], pts[iq]
        d = (q - p) / diam
        normal = np.array([-d[1], d[0]])
        heights = (pts - p) @ normal
        if np.max(np.abs(heights)) <= tol:
            extra = []
            for sign in (1.0, -1.0):
                a = (float(sign * normal[0]), float(sign * normal[1]))
                r = self._solve(a)
                if r.status is not SolveStatus.SOLVED or r.point is None:
                    raise SolverError(f"unexpected status {r.status} with a bounding box")
                extra.append(SupportPoint(a, (float(r.point[0]), float(r.point[1]))))
            ext = np.array([s.point for s in extra])
            if np.max(np.abs((ext - p) @ normal)) <= tol:
                ends: list[np.ndarray] = []
                for sign in (1.0, -1.0):
                    r = self._solve((float(sign * d[0]), float(sign * d[1])))
                    if r.status is not SolveStatus.SOLVED or r.point is None:
                        raise SolverError(f"unexpected status {r.status} with a bounding box")
                    ends.append(r.point)
                self._set_degenerate(np.array(ends))
                return
            support.extend(extra)
        try:
            self.pair = PolygonPair.from_support_points(support, tol, self.exact_height)
        except NotAPolygon:
            self._set_degenerate(pts[[ip, iq]])
            return
        self.shape = Shape.POLYGON
        self.initial_socps = self.socps
        self.eta0 = len(self.pair)
        self.alpha0 = self.pair.gap

    def initialize_from(self, support: list[SupportPoint]) -> None:
        """Start from given extremal points and their directions instead of solving SOCPs.

        The paper's algorithms start from any pair Y_inner ⊆ Y ⊆ Y_outer with every inner
        vertex on the outer boundary; this builds that pair from points v known to maximise
        aᵀz over Y in their directions a (e.g. an analytic construction).
        """
        if self.shape is not Shape.UNKNOWN:
            raise ValueError("the approximation is already initialised")
        self.pair = PolygonPair.from_support_points(support, self.width_tolerance,
                                                    self.exact_height)
        self.shape = Shape.POLYGON
        self.initial_socps = self.socps
        self.eta0 = len(self.pair)
        self.alpha0 = self.pair.gap

    def _set_empty(self) -> None:
        self.shape = Shape.EMPTY
        self.initial_socps = self.socps

    def _set_degenerate(self, points: np.ndarray) -> None:
        self.segment = np.asarray(points, dtype=float).reshape(-1, 2)
        if len(self.segment) == 2 and np.linalg.norm(
                self.segment[1] - self.segment[0]) <= self.width_tolerance:
            self.segment = self.segment.mean(axis=0, keepdims=True)
        self.shape = Shape.POINT if len(self.segment) == 1 else Shape.SEGMENT
        self.initial_socps = self.socps

    # ------------------------------------------------------------------ refinement
    def refine_edge(self, j: int) -> list[int]:
        """One iteration at edge j: solve (7) along its outward normal and split (Fig. 4)."""
        pair = self.pair
        assert pair is not None
        r = self._solve(pair.edge_normal(j))
        if r.status is not SolveStatus.SOLVED or r.point is None:
            raise SolverError(f"SOCP (7) failed during refinement: {r.status}")
        return pair.split(j, (float(r.point[0]), float(r.point[1])))

    def refine_to(self, eps: float, max_socps: int | None = None,
                  trace: list[float] | None = None) -> bool:
        """PROJECT's loop (Fig. 3): refine the largest outer triangle until the gap ≤ ε.

        Uses a max-heap of triangle areas. ``eps = 0`` asks for the exact polygon of a
        polyhedral friction model: it stops when every triangle is closed. Returns whether the
        criterion was met (``False`` when ``max_socps`` ran out first). With ``trace``, the
        gap after each iteration is appended to it (Fig. 5 is drawn from it).
        """
        eps = check_eps(eps, allow_zero=True)
        self.initialize()
        pair = self.pair
        if pair is None:
            return True
        floor = EXACT_AREA_FLOOR * self.length_scale ** 2
        heap = [(-a, uid) for a, uid in zip(pair.area, pair.uid, strict=True) if a > 0.0]
        heapq.heapify(heap)
        gap = pair.gap
        budget = math.inf if max_socps is None else max_socps
        spent = 0
        while heap and gap > eps:
            neg_area, uid = heapq.heappop(heap)
            j = pair.index_of(uid)
            if j is None:
                continue  # that triangle was split already
            if -neg_area <= floor:
                break
            if spent >= budget:
                return False
            new = self.refine_edge(j)
            spent += 1
            gap += neg_area + sum(pair.area[k] for k in new)
            for k in new:
                if pair.area[k] > 0.0:
                    heapq.heappush(heap, (-pair.area[k], pair.uid[k]))
            if spent % 256 == 0:
                gap = pair.gap  # resynchronise the running sum
            if trace is not None:
                trace.append(gap)
        return True

    # ------------------------------------------------------------------ results
    def inner_vertices(self) -> np.ndarray:
        """Y_inner (counter-clockwise; 2 or 1 points when degenerate; none when empty)."""
        self.initialize()
        if self.pair is not None:
            return self.pair.inner_vertices()
        return np.zeros((0, 2)) if self.segment is None else self.segment.copy()

    def outer_vertices(self) -> np.ndarray:
        """Y_outer (counter-clockwise; as :meth:`inner_vertices` when degenerate or empty)."""
        self.initialize()
        if self.pair is not None:
            return self.pair.outer_vertices()
        return self.inner_vertices()

    def gap(self) -> float:
        """area(Y_outer) − area(Y_inner) (m²)."""
        self.initialize()
        return self.pair.gap if self.pair is not None else 0.0

    def degenerate_contains(self, points: np.ndarray) -> np.ndarray:
        """Membership in an empty, point or segment region (within the width tolerance)."""
        points = np.asarray(points, dtype=float).reshape(-1, 2)
        if self.shape is Shape.EMPTY or self.segment is None:
            return np.zeros(len(points), dtype=bool)
        return distance_to_segment(points, self.segment[0], self.segment[-1]) \
            <= self.width_tolerance
