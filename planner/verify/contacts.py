"""Rule 1, contacts stay put, on the plan's holds and the limbs' contact geometry.

* A point contact's point p (frame origin + offset in the frame) must lie at
  ``hold + radius · normal``; its contact point is ``p − radius · normal``.
* A surface contact (corners c_k at z = z0 in the frame) must have the frame's z axis within
  :data:`SOLE_TILT_TOLERANCE` of the hold's normal, and each corner at
  ``hold + R_hold (c_k − c̄)_xy`` where c̄ is the corners' mean and
  ``R_hold = hold_frame(normal, yaw)``: on the hold's plane, centred on it, heading along it.
* With a ``patch``, every corner (a point contact: its contact point) inside the patch.

The same placement gives the *contact feature* of rule 2 (the hold's position for a point
contact, the corner polygon placed on the hold for a surface).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from robots.physical_rules import hold_frame

from ..plan import LimbContact


@dataclass(frozen=True)
class HoldGeometry:
    """A hold as verify reads it: position (m), unit normal, friction, force limit (N or
    ``None``), heading yaw (rad), patch polygon (k × 3, world, m) or ``None``."""

    position: np.ndarray
    normal: np.ndarray
    friction: float
    max_normal_force: float | None
    yaw: float
    patch: np.ndarray | None

    @classmethod
    def from_plan(cls, hold: dict) -> HoldGeometry:
        """A plan's hold entry (validated by :class:`planner.plan.Plan`)."""
        n = np.asarray(hold["normal"], dtype=float)
        fmax = hold.get("max_normal_force")
        patch = hold.get("patch")
        return cls(np.asarray(hold["position"], dtype=float), n / np.linalg.norm(n),
                   float(hold["friction"]), None if fmax is None else float(fmax),
                   float(hold.get("yaw", 0.0)),
                   None if patch is None else np.asarray(patch, dtype=float))


def feature(contact: LimbContact, hold: HoldGeometry) -> np.ndarray:
    """The contact feature of ``contact`` on ``hold``: its contact point (1 × 3) or its corner
    polygon placed on the hold (k × 3), world (m)."""
    if contact.kind == "point":
        return hold.position[None, :]
    corners = contact.local_points
    offsets = corners - corners.mean(axis=0)
    offsets[:, 2] = 0.0
    return hold.position + offsets @ hold_frame(hold.normal, hold.yaw).T


@dataclass(frozen=True)
class ContactErrors:
    """How far a limb is from where its hold wants it.

    Attributes:
        position: largest distance (m) of the contact point, or of a corner, from its place.
        tilt: angle (rad) between a surface's normal and the hold's (0 for a point).
        patch: largest distance (m) of a corner / the contact point outside the hold's patch.
        points: the actual contact points (k × 3, world, m): equilibrium uses the corners.
    """

    position: float
    tilt: float
    patch: float
    points: np.ndarray


def outside_patch(points: np.ndarray, patch: np.ndarray, normal: np.ndarray) -> float:
    """Largest distance (m, in the patch's plane) of ``points`` outside the convex ``patch``
    (counter-clockwise about ``normal``); 0 if all are inside."""
    worst = 0.0
    for a, b in zip(patch, np.roll(patch, -1, axis=0), strict=True):
        edge = b - a
        out = np.cross(normal, edge)  # in-plane, pointing inwards for a ccw polygon
        out = -out / np.linalg.norm(out)
        worst = max(worst, float(np.max((points - a) @ out)))
    return worst


def contact_errors(contact: LimbContact, hold: HoldGeometry, rotation: np.ndarray,
                   translation: np.ndarray) -> ContactErrors:
    """Errors of ``contact`` on ``hold`` with its frame at (rotation, translation)."""
    world = contact.local_points @ rotation.T + translation
    if contact.kind == "point":
        target = hold.position + contact.radius * hold.normal
        position = float(np.linalg.norm(world[0] - target))
        points = world - contact.radius * hold.normal
        tilt = 0.0
    else:
        position = float(np.max(np.linalg.norm(world - feature(contact, hold), axis=1)))
        points = world
        tilt = math.acos(max(-1.0, min(1.0, float(rotation[:, 2] @ hold.normal))))
    patch = 0.0 if hold.patch is None else outside_patch(points, hold.patch, hold.normal)
    return ContactErrors(position, tilt, patch, points)
