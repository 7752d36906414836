"""The bounding box of problem (7), and how a bounded region is told from an unbounded one.

PROJECT and TEST-SAMPLE need a finite extremal point of the support region Y in every
direction a (paper, eq. 7). For an unbounded Y (two opposing frictional walls, say) some
directions have none, so (7) is solved in Y ∩ B, with B the square |ỹ_k| ≤ b around the
contacts' centroid; b enters Clarabel's data as four entries of the right-hand side, which
``DefaultSolver.update(b=...)`` can change without rebuilding the problem.

An extremal point on B's boundary means either that Y is unbounded, or that Y is bounded but
larger than B (e.g. between two opposing steep slopes at different heights, where contact forces
many times the weight carry the CM metres beyond the contacts). The two are told apart by the
solver's own certificate: (7) without the box is solved in that direction; Clarabel reports
dual infeasibility (``DualInfeasible`` / ``AlmostDualInfeasible``: a ray of the convex set of
eq. 6 along which aᵀy grows without bound) exactly when Y is unbounded in direction a. A
bounded region instead yields the true extremal point, and B grows geometrically
(BOX_GROWTH_FACTOR, up to BOX_GROWTH_LIMIT length scales) until that point lies strictly inside
it, so that later directions seldom touch B again. Only a certified region is reported
``unbounded``, and only then is it clipped to B.
"""

from __future__ import annotations

from .stance import Stance
from .tolerances import BOX_TOUCH, DEFAULT_BOX_FACTOR

MAX_BOX_FACTOR: float = 1e6
"""Largest bounding-box half-width a caller may ask for, in stance length scales: beyond it
the normalised SOCP loses its precision."""

BOX_GROWTH_FACTOR: float = 4.0
"""Factor (dimensionless) by which the box's half-width grows, as many times as needed, when a
bounded region's extremal point lies on or beyond it."""

BOX_GROWTH_LIMIT: float = 1e4
"""Half-width (in stance length scales) beyond which the box is not grown: a bounded region
reaching farther (contact forces some 10⁴ times the weight) still gets its exact extremal
points from (7) without the box, at two SOCPs per direction."""


def default_box_half_width(stance: Stance) -> float:
    """Default initial half-width (m): DEFAULT_BOX_FACTOR length scales, at least 1 m."""
    return max(DEFAULT_BOX_FACTOR * stance.length_scale, 1.0)


def grown_half_width(current: float, needed: float, length_scale: float) -> float:
    """The half-width (m) after growing ``current`` (m) by BOX_GROWTH_FACTOR until a point
    ``needed`` (m, max-norm from the centroid) lies strictly inside (by more than BOX_TOUCH
    relative), capped at BOX_GROWTH_LIMIT length scales (never below ``current``)."""
    limit = max(current, BOX_GROWTH_LIMIT * length_scale)
    target = needed + 2.0 * BOX_TOUCH * length_scale
    half = current
    while half <= target and half < limit:
        half = min(half * BOX_GROWTH_FACTOR, limit)
    return half
