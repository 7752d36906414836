"""The examples of the paper's figures, built for this reproduction.

* :func:`paper_tripod` (Figs. 2, 5, 6, 9, 10): a three-legged robot at frictional point contacts
  on steep, uneven terrain, whose friction cones do not contain the vertical, so that its
  support region lies entirely outside its support polygon (the situation of Fig. 1(c)).
* :func:`tight_example` (Figs. 12–13): a convex set on which Theorem 1 holds with equality.
* :func:`slope_quadruped`, :func:`wall_climber`: the stances of the "beyond the paper"
  comparisons (a quadruped on a 35° slope, a four-limbed climber on a steep wall).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import clarabel
import numpy as np

from equilibrium import (
    Contact,
    ConvexProjection,
    RegionApproximation,
    Stance,
    SupportPoint,
)

STANCE_DIR = Path(__file__).resolve().parent.parent / "stances"


def _tilted(tilt_deg: float, azimuth_deg: float) -> tuple[float, float, float]:
    t, a = math.radians(tilt_deg), math.radians(azimuth_deg)
    return (math.sin(t) * math.cos(a), math.sin(t) * math.sin(a), math.cos(t))


def paper_tripod() -> Stance:
    """Three legs on steep uneven terrain, 20 kg, μ = 0.3 (friction angle 16.7°).

    The two hind feet stand on a slope rising towards −x (normals tilted 40° towards +x),
    the fore foot high on the ledge of a step facing −x (normal tilted 45° towards −x, 1.2 m
    up). No cone contains the vertical, and the lines of action meet ahead of the fore foot:
    the support region lies beyond x = 0.48 m, entirely outside the support polygon
    (x ≤ 0.45 m), as in the paper's Figs. 1(c) and 6.
    """
    return Stance.make([
        Contact.make((0.0, 0.3, 0.1), _tilted(40, 10), 0.3),
        Contact.make((0.05, -0.3, 0.0), _tilted(40, -10), 0.3),
        Contact.make((0.45, 0.02, 1.2), _tilted(45, 180), 0.3),
    ], 20.0)


def slope_quadruped() -> Stance:
    """A 30 kg quadruped on a rough 35° slope, μ = 0.6 (friction angle 31°).

    On a planar 35° slope such a stance has no equilibrium at all (μ < tan 35°; with μ ≥ tan 35°
    the region is exactly the support polygon). Rough footholds change that: each foot's
    normal leans a further 8–15° from the slope's normal, in a different direction, and the
    feet stand up to 4 cm off the plane. The region is then neither empty nor the polygon.
    """
    slope = math.radians(35)
    normal = np.array([-math.sin(slope), 0.0, math.cos(slope)])
    up_slope = np.array([math.cos(slope), 0.0, math.sin(slope)])
    across = np.array([0.0, 1.0, 0.0])
    feet = [((0.35, 0.2), 0.03, (12, 0)), ((0.35, -0.2), -0.02, (10, 200)),
            ((-0.35, 0.2), 0.04, (15, 90)), ((-0.35, -0.2), -0.03, (8, 270))]
    contacts = []
    for (x, y), dz, (lean, azimuth) in feet:
        e, a = math.radians(lean), math.radians(azimuth)
        n = normal * math.cos(e) + math.sin(e) * (math.cos(a) * up_slope + math.sin(a) * across)
        contacts.append(Contact.make((x, y, math.tan(slope) * x + dz), n.tolist(), 0.6))
    return Stance.make(contacts, 30.0)


def wall_climber() -> Stance:
    """A 7 kg four-limbed climber on a steep wall (shipped as climber_wall)."""
    return Stance.load(STANCE_DIR / "climber_wall.json")


@dataclass(frozen=True)
class TightExample:
    """A set Y bounded by n congruent parabolic arcs, and the initial approximation.

    Attributes:
        n: number of arcs (η0, the initial inner polygon's edges).
        radius: R, the distance of each parabola's vertex from the centre.
        curvature: κ, each arc is {n_i·y = R − κ (t_i·y)²} in its own frame.
        corners: the n corners where consecutive arcs meet (counter-clockwise).
    """

    n: int
    radius: float
    curvature: float
    corners: np.ndarray

    def oracle(self) -> ConvexProjection:
        """Clarabel oracle of (7) over Y: one 3-D second-order cone per arc."""
        rows, rhs, cones = [], [], []
        root = math.sqrt(self.curvature)
        for i in range(self.n):
            phi = 2 * math.pi * i / self.n
            nrm = np.array([math.cos(phi), math.sin(phi)])
            tan = np.array([-math.sin(phi), math.cos(phi)])
            # κ (t·y)² ≤ R − n·y  ⟺  ‖(2√κ t·y, R − n·y − 1)‖ ≤ R − n·y + 1.
            rows += [nrm, -2 * root * tan, nrm]
            rhs += [self.radius + 1.0, 0.0, self.radius - 1.0]
            cones.append(clarabel.SecondOrderConeT(3))
        return ConvexProjection(np.zeros((3 * self.n, 0)), np.array(rows), np.array(rhs),
                                cones)

    def support_points(self) -> list[SupportPoint]:
        """Each corner with the normals of the two arcs' tangents there."""
        out = []
        k, _R = self.curvature, self.radius
        for i in range(self.n):
            phi = 2 * math.pi * i / self.n
            nrm = np.array([math.cos(phi), math.sin(phi)])
            tan = np.array([-math.sin(phi), math.cos(phi)])
            for corner in (self.corners[i - 1], self.corners[i]):
                u = float(tan @ corner)
                normal = nrm + 2 * k * u * tan  # gradient of n·y + κ (t·y)² − R
                out.append(SupportPoint((float(normal[0]), float(normal[1])),
                                        (float(corner[0]), float(corner[1]))))
        return out

    def approximation(self) -> RegionApproximation:
        """PROJECT's starting point: inner polygon = the corners, outer apexes = where the
        tangents at both ends of an arc meet. All n triangles have the same area."""
        approx = RegionApproximation.from_oracle(self.oracle(), self.radius)
        approx.initialize_from(self.support_points())
        return approx

    @property
    def triangle_area(self) -> float:
        """Area of one initial outer triangle: 2κa³ for an arc spanning u ∈ [−a, a]."""
        a = float(np.linalg.norm(self.corners[0] - self.corners[-1])) / 2
        return 2.0 * self.curvature * a ** 3


def tight_example(n: int = 9, radius: float = 1.0, curvature: float = 0.3) -> TightExample:
    """Y = ∩_i {y : n_i·y ≤ R − κ (t_i·y)²}: n parabolic arcs meeting at n corners.

    Why it is tight: the farthest point of a parabolic arc beyond a chord is the point whose
    tangent is parallel to the chord, at the middle parameter; it lies halfway between the
    chord and the tangents' intersection, and the two new tangent triangles have exactly 1/8
    of the old one's area each (Archimedes' quadrature of the parabola), and are again
    triangles over parabolic arcs. So every PROJECT iteration replaces a triangle of area p by
    two of area p/8, and the n initial triangles are equal by symmetry: the gap follows
    α_k = α0 (1 − 3k/(4n)) for k ≤ n, then repeats at 1/4 the scale, and meets Lemma 7 with
    equality at k = 5n/9, 5n/9 + (14n/9)(2^l − 1) (Appendix I), i.e. η = η0(√(cα0/ε) − 1).
    """
    if n < 3:
        raise ValueError("n must be at least 3")
    half = math.pi / n
    if curvature <= 0:
        raise ValueError("curvature must be positive")
    # Corner between arcs i and i+1 at angle φ_i + π/n, radius ρ: κ ρ² sin² + ρ cos − R = 0.
    a, b, c = curvature * math.sin(half) ** 2, math.cos(half), -radius
    rho = (-b + math.sqrt(b * b - 4 * a * c)) / (2 * a)
    corners = np.array([[rho * math.cos(2 * math.pi * i / n + half),
                         rho * math.sin(2 * math.pi * i / n + half)] for i in range(n)])
    if math.atan(2 * curvature * rho * math.sin(half)) >= half:
        raise ValueError("curvature too large: the arcs would not meet at convex corners")
    return TightExample(n, radius, curvature, corners)
