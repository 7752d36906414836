"""Named numerical tolerances of the equilibrium package, each with its unit.

Lengths marked *relative* are multiplied by the stance's length scale
(:attr:`equilibrium.Stance.length_scale`, metres), so that a stance in millimetres and one of
100 m behave alike; areas marked relative are multiplied by its square.
"""

from __future__ import annotations

SOLVER_TOLERANCE: float = 1e-9
"""Clarabel's gap and feasibility tolerances (dimensionless: the SOCP is solved with forces in
units of m|g| and lengths in units of the stance's length scale)."""

SOLVER_MAX_ITERATIONS: int = 200
"""Clarabel's iteration limit for one SOCP (interior-point iterations)."""

ACCEPT_RESIDUAL: float = 1e-6
"""Relative residual (dimensionless) under which the iterate of an SOCP that stopped early
(maximum iterations, insufficient progress) is still accepted as a solution."""

EDGE_EXACT: float = 1e-9
"""Relative height (× length scale, m) under which a new extremal point is taken to lie on the
inner edge it was sought beyond: that edge is then part of the region's boundary and its outer
triangle is closed (area 0)."""

DEGENERATE_WIDTH: float = 1e-7
"""Relative width (× length scale, m) under which a support region is taken to have an empty
interior (a segment or a point). Membership in such a region is decided with this tolerance."""

BOX_TOUCH: float = 1e-7
"""Relative distance (× length scale, m) within which an extremal point counts as lying on the
bounding box: (7) is then solved without the box, whose dual infeasibility certifies the region
unbounded; otherwise the box grows (:mod:`equilibrium.bounding_box`)."""

GRAVITY_ALIGNMENT: float = 1e-9
"""Largest horizontal fraction of the gravity vector (dimensionless) accepted: the support
region is defined in the plane perpendicular to gravity, which must be −z."""

DEFAULT_TEST_EPS: float = 1e-8
"""Default ε of TEST-SAMPLE (m²): a query whose outer triangle has at most this area is
declared feasible (paper, Fig. 7 and Section IV-C). For stances smaller than 1 m it is scaled by
the square of the length scale, so that it stays negligible against the region."""

DEFAULT_PROJECT_RELATIVE_EPS: float = 1e-4
"""Default ε of PROJECT when none is given, as a fraction (dimensionless) of the area of the
initial outer approximation."""

DEFAULT_BOX_FACTOR: float = 10.0
"""Default initial half-width of the bounding box, in multiples of the stance's length scale
(and at least 1 m), centred on the contacts' centroid. It grows while a bounded region reaches
it; regions certified unbounded are computed inside it."""

EXACT_AREA_FLOOR: float = 1e-18
"""Relative area (× length scale², m²) under which an outer triangle counts as closed when a
region is projected exactly (polyhedral friction models, ε = 0)."""

DEFAULT_MARGIN_ACCURACY: float = 1e-4
"""Default accuracy of certified margin bounds, relative (× length scale, m): TestSampleCache.
margin refines until upper − lower is at most this (0.1 mm for a stance of 1 m)."""

WEDGE_ANGLE_SLACK: float = 1e-9
"""Angle (rad) added on each side of the angular range a disc subtends, seen from the polygon
pair's centre, when the wedges it meets are looked up: round-off in atan2 and asin can then
only add a wedge to the check (harmless), never leave one out."""

REPEATED_VERTEX: float = 1e-9
"""Relative length (dimensionless, × a polygon's extent) under which a polygon's edge, or an
outer triangle's side, is a repeated point, not an edge: PROJECT can return one vertex twice, a
round-off apart (1e-16 of the extent), and the line through two such points points anywhere
(it once cut a region's certified margin from 25 to 17 mm). Dropping it moves a distance by at
most its length."""

MARGIN_POLYGON_SIDES: int = 16
"""Sides N of the regular polygon circumscribing a disc of radius r, whose vertices (at r /
cos(π/N) from its centre) SocpPerQuery tests with one SOCP (8) each to certify a margin:
conservative by the factor 1/cos(π/N) (2 % for N = 16) on r."""
