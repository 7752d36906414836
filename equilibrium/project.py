"""PROJECT (paper, Fig. 3): the support region to within an area gap ε.

Inner polygon: convex hull of extremal points from SOCPs (7). Outer polygon: intersection of
the supporting half-planes found with them. Each iteration solves (7) along the outward normal
of the inner edge whose outer triangle is largest, until area(outer) − area(inner) ≤ ε; by
Theorem 1 this takes at most η0(√(cα0/ε) − 1) iterations (:func:`equilibrium.theorem1_bound`).
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from .approximation import RegionApproximation, RegionStatus, check_eps
from .exceptions import InvalidParameter
from .friction_models import FrictionModel, FrictionPyramid
from .polygons import polygon_area
from .stance import Stance
from .tolerances import DEFAULT_PROJECT_RELATIVE_EPS


@dataclass
class ProjectResult:
    """What PROJECT returns.

    Attributes:
        status: ok, empty, degenerate or unbounded (certified by the solver; the region is
            then clipped to the box).
        inner: Y_inner's vertices, counter-clockwise (m); 2 or 1 points if degenerate.
        outer: Y_outer's vertices, counter-clockwise (m).
        area_inner: area(Y_inner) (m²).
        area_outer: area(Y_outer) (m²).
        socps: number of SOCPs solved, initialisation and the box's certificates included.
        iterations: PROJECT iterations η (SOCPs after the initial polygon), as in Theorem 1.
        eta0: number of edges of the initial inner polygon (η0).
        alpha0: initial gap α0 (m²).
        eps: the ε used (m²).
        converged: the gap criterion was met (``False`` if ``max_socps`` stopped it).
        time: wall time (s).
        approximation: the refined approximation, reusable by a TEST-SAMPLE cache.
        box_half_width: the bounding box's final half-width (m): grown past the initial one
            when a bounded region reached it; the clipping box of an unbounded region.
        box_socps: SOCPs of ``socps`` that the bounding box cost (certificates of (7)
            without the box, re-solves in a grown box).
    """

    status: RegionStatus
    inner: np.ndarray
    outer: np.ndarray
    area_inner: float
    area_outer: float
    socps: int
    iterations: int
    eta0: int
    alpha0: float
    eps: float
    converged: bool
    time: float
    approximation: RegionApproximation = field(repr=False)
    box_half_width: float = float("inf")
    box_socps: int = 0

    @property
    def gap(self) -> float:
        """area_outer − area_inner (m²)."""
        return self.area_outer - self.area_inner

    def to_json_dict(self) -> dict[str, Any]:
        """The ``stanceplan region`` output format."""
        return {
            "status": self.status.value,
            "inner": self.inner.tolist(),
            "outer": self.outer.tolist(),
            "area_inner": self.area_inner,
            "area_outer": self.area_outer,
            "socps": self.socps,
            "iterations": self.iterations,
            "eps": self.eps,
            "box_half_width": self.box_half_width,
        }


def project(stance: Stance, eps: float | None = None, *, friction: FrictionModel | None = None,
            box_half_width: float | None = None, max_socps: int | None = None,
            approximation: RegionApproximation | None = None) -> ProjectResult:
    """Compute the support region of ``stance`` with PROJECT (Fig. 3).

    Args:
        stance: the contacts.
        eps: the area gap ε (m²) to reach; default DEFAULT_PROJECT_RELATIVE_EPS times the area
            of the initial outer polygon. ``0`` with a polyhedral friction model computes the
            exact (linear) projection.
        friction: friction model (default: exact cone).
        box_half_width: initial bounding box half-width (m): grown while a bounded region
            reaches it, the clipping box of an unbounded one (default
            :func:`equilibrium.default_box_half_width`).
        max_socps: stop after this many refinement SOCPs (``converged`` is then ``False``).
        approximation: continue refining an existing approximation of this stance (e.g. a
            TEST-SAMPLE cache's) instead of starting afresh.
    """
    start = time.perf_counter()
    approx = approximation or RegionApproximation(stance, friction, box_half_width)
    approx.initialize()
    before = approx.socps
    if eps is None:
        eps = DEFAULT_PROJECT_RELATIVE_EPS * (approx.gap() + polygon_area(approx.inner_vertices()))
        eps = eps if eps > 0 else 1.0
    eps = check_eps(eps, allow_zero=True)
    if eps == 0.0 and not isinstance(approx.friction, FrictionPyramid):
        raise InvalidParameter("eps", eps, "positive for the exact friction cone (the region is "
                               "then not a polygon; eps = 0 is for polyhedral models)")
    converged = approx.refine_to(eps, max_socps)
    inner = approx.inner_vertices()
    outer = approx.outer_vertices()
    area_inner = polygon_area(inner)
    area_outer = area_inner + approx.gap()
    iterations = approx.socps - approx.initial_socps if approximation is None else \
        approx.socps - before
    return ProjectResult(
        status=approx.status, inner=inner, outer=outer, area_inner=area_inner,
        area_outer=area_outer, socps=approx.socps + approx.box_socps, iterations=iterations,
        eta0=approx.eta0, alpha0=approx.alpha0, eps=eps, converged=converged,
        time=time.perf_counter() - start, approximation=approx,
        box_half_width=approx.box_half_width, box_socps=approx.box_socps)
