"""Contact geometry per limb: a point (a foot sphere's contact point) or a surface (a sole).

One model for both kinds (:mod:`robots.physical_rules`, rule 1):

* a **point** contact is one point ``p`` of the end frame (a foot sphere's centre) and a radius
  ``r`` ≥ 0: on a hold, ``p`` lies at ``hold + r·normal``, so that the sphere rests on the hold
  and touches it at the hold's position — the contact point of eq. (6);
* a **surface** contact is a convex polygon of ≥ 3 corner points of the end frame in a plane
  z = z0 of the frame, counter-clockwise about its +z axis (the sole's outward normal). On a
  hold it fixes the end frame's pose: +z along the hold's normal, the corners' centroid on the
  hold's position, the frame's x axis along the hold's heading
  (:func:`robots.physical_rules.hold_frame`). Each corner is a point contact of eq. (6) with
  the hold's normal and friction, so two flat soles on level ground have the convex hull of
  their corners as support region.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from equilibrium import Contact

from .exceptions import ModelDataError
from .physical_rules import hold_frame
from .terrain import Hold

PLANARITY_TOLERANCE: float = 1e-9
"""Largest distance (m) of a surface contact's corner from the plane z = z0 of its frame."""


@dataclass(frozen=True)
class ContactGeometry:
    """How a limb touches a hold.

    Attributes:
        frame: the end frame's name.
        points: one point (a point contact) or ≥ 3 corners (a surface contact), in the frame (m).
        radius: foot sphere radius (m) of a point contact; 0 for a bare point or a surface.
    """

    frame: str
    points: tuple[tuple[float, float, float], ...] = ((0.0, 0.0, 0.0),)
    radius: float = 0.0

    def __post_init__(self) -> None:
        pts = np.asarray(self.points, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3 or not np.all(np.isfinite(pts)) or len(pts) == 0:
            raise ModelDataError(f"contact {self.frame}: points must be finite (x, y, z) "
                                 f"triples, got {self.points!r}")
        if len(pts) == 2:
            raise ModelDataError(f"contact {self.frame}: one point (a point contact) or at "
                                 f"least 3 corners (a surface), got 2")
        if not (math.isfinite(self.radius) and self.radius >= 0):
            raise ModelDataError(f"contact {self.frame}: radius must be ≥ 0, got {self.radius}")
        if len(pts) >= 3:
            if self.radius:
                raise ModelDataError(f"contact {self.frame}: a surface contact has no radius")
            if float(np.ptp(pts[:, 2])) > PLANARITY_TOLERANCE:
                raise ModelDataError(f"contact {self.frame}: a surface's corners must lie in a "
                                     "plane z = const of its frame")
            xy = pts[:, :2]
            for k in range(len(xy)):
                a, b, c = xy[k], xy[(k + 1) % len(xy)], xy[(k + 2) % len(xy)]
                if (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) <= 0:
                    raise ModelDataError(f"contact {self.frame}: a surface's corners must be "
                                         "a convex polygon, counter-clockwise about +z")
        object.__setattr__(self, "points", tuple(tuple(float(v) for v in p) for p in pts))
        object.__setattr__(self, "radius", float(self.radius))

    @property
    def kind(self) -> str:
        """``"point"`` or ``"surface"``."""
        return "point" if len(self.points) == 1 else "surface"

    @property
    def is_surface(self) -> bool:
        """Whether this is a surface contact."""
        return len(self.points) >= 3

    @property
    def local_points(self) -> np.ndarray:
        """The points (k × 3, m) in the end frame."""
        return np.array(self.points)

    @property
    def centre(self) -> np.ndarray:
        """The point of a point contact; the corners' centroid of a surface (m, frame)."""
        return self.local_points.mean(axis=0)

    @property
    def residual_size(self) -> int:
        """Scalar closure constraints: 3 for a point, 6 (the frame's pose) for a surface."""
        return 6 if self.is_surface else 3

    # ------------------------------------------------------------------ on a hold
    def target_position(self, hold: Hold) -> np.ndarray:
        """Where the contact puts its frame point (point contact: the sphere's centre; surface:
        the frame's origin), world (m)."""
        if self.is_surface:
            return hold.r - self.target_rotation(hold) @ self.centre
        return hold.r + self.radius * hold.nu

    def target_rotation(self, hold: Hold) -> np.ndarray:
        """The end frame's orientation a surface contact imposes on this hold."""
        return hold_frame(hold.normal, hold.yaw)

    def world_points(self, hold: Hold) -> np.ndarray:
        """The contact points of eq. (6) on this hold (k × 3, world, m): the hold's position for
        a point contact, the corners placed on the hold for a surface."""
        if not self.is_surface:
            return hold.r[None, :]
        R = self.target_rotation(hold)
        return (self.local_points - self.centre) @ R.T + hold.r

    def fits(self, hold: Hold) -> bool:
        """Whether the contact lies inside the hold's patch (always, without a patch)."""
        if hold.patch is None:
            return True
        return _fits(self, hold)

    def contacts(self, hold: Hold) -> list[Contact]:
        """The frictional point contacts of eq. (6) this contact makes on the hold. A surface's
        corners share the hold's force limit (each gets 1/k of it: conservative)."""
        pts = self.world_points(hold)
        limit = hold.max_normal_force
        if limit is not None:
            limit = limit / len(pts)
        return [Contact((float(p[0]), float(p[1]), float(p[2])), hold.normal, hold.friction,
                        limit) for p in pts]

    def to_plan(self) -> str | dict:
        """The plan file's form (a bare frame name for a point at the origin)."""
        if not self.is_surface and self.radius == 0.0 and not any(self.points[0]):
            return self.frame
        out: dict = {"frame": self.frame, "points": [list(p) for p in self.points]}
        if not self.is_surface:
            out["radius"] = self.radius
        return out


def rectangle(frame: str, x: tuple[float, float], y: tuple[float, float],
              z: float = 0.0) -> ContactGeometry:
    """A rectangular sole: x ∈ [x0, x1], y ∈ [y0, y1] in the plane z of the frame (m)."""
    (x0, x1), (y0, y1) = x, y
    return ContactGeometry(frame, ((x0, y0, z), (x1, y0, z), (x1, y1, z), (x0, y1, z)))


@functools.lru_cache(maxsize=65536)
def _fits(geometry: ContactGeometry, hold: Hold) -> bool:
    """:meth:`ContactGeometry.fits` with a patch, remembered (both are immutable): the search
    asks it of every candidate hold at every expansion."""
    return bool(np.all(hold.patch_contains(geometry.world_points(hold))))
