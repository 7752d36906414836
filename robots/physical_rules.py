"""The physical rules a plan must obey, and their named tolerances (one specification).

The planner's state-validity checker and ``stanceplan verify`` both apply these rules with
these tolerances; ``verify`` implements them with its own code on the exact geometry.

1. **Contacts stay put.** A *point* contact puts its contact point on the hold: the limb's
   point (a foot sphere's centre, in the end frame) lies at ``hold + radius · normal`` (the
   sphere rests on the hold's plane), within :data:`CONTACT_TOLERANCE`. A *surface* contact
   (a sole, a palm: a polygon of corner points in the end frame, in the frame's plane z = z0)
   fixes the end frame's pose: the frame's z axis is the hold's normal (within
   :data:`SOLE_TILT_TOLERANCE`), the polygon's centroid lies on the hold's position, and the
   frame's x axis points along the hold's heading (:func:`hold_frame`). Every corner lies on
   the hold's plane (within :data:`CONTACT_TOLERANCE`) and, if the hold has a ``patch``, inside
   it.
2. **Only the contact feature touches.** A robot geometry may be inside the terrain only
   within :data:`FEATURE_RADIUS` of an *active contact feature* (a point contact's contact
   point; a surface contact's polygon), and there no deeper than :data:`PENETRATION_TOLERANCE`.
   Active features are those of the stance's contacts and, during a step, the feature of the
   limb that lifts off at its start (at its old hold) or touches down at its end (at its new
   hold). Anywhere else any depth beyond :data:`SURFACE_TOLERANCE` is a collision. Both are
   judged on the exact geometry, the place of a deep part to
   :data:`FEATURE_LOCATION_RESOLUTION`. Self
   collisions are checked on every pair the URDF/SRDF does not disable, except pairs already
   in contact at the reference posture (the SRDF's, or the robot file's ``reference`` and
   ``reference_joints``, clipped into the joint limits: overlapping, or within
   :data:`REFERENCE_CONTACT_DISTANCE` of each other), which the model's meshes overlap or
   touch by design (Solo-8's hips: its base and upper-leg meshes touch at every hip angle),
   and, for a robot without an SRDF, pairs of adjacent bodies (:func:`adjacent_bodies`:
   one joint apart, whose joint and its limits keep them apart; the default of MoveIt's setup
   assistant).
3. **Equilibrium with a margin.** The horizontal CM lies in the support region of the stance
   (eq. 6: every point contact, and every corner of every surface contact, a frictional point
   contact with the hold's normal and friction), at distance at least the plan's ``margin``
   from its boundary (checked by ``verify`` to within :data:`MARGIN_RELATIVE_TOLERANCE`).
4. **Joints** within their limits (:data:`LIMIT_TOLERANCE`).
5. **Continuity.** Consecutive configurations of a path are at most
   :data:`MAX_CONFIGURATION_STEP` apart (:func:`planner.plan.configuration_distance`), and
   consecutive steps share their boundary configuration.
6. **Stance sequence.** A plan has at least one step; its first stance is the scenario's start;
   consecutive stances differ by exactly one contact added or removed.
7. **Joint torques** (plans made with torque limits only; :mod:`robots.torques`). Some contact
   forces in their friction cones and force limits balance gravity (eqs. 1–3) with joint
   torques τ = g(q) − Σ J_iᵀ f_i within the limits, |τ_j| ≤ τ_max,j: the smallest achievable
   largest ratio |τ_j| / τ_max,j is at most 1 (the planner) or 1 + :data:`TORQUE_RATIO_TOLERANCE`
   (``verify``).
"""

from __future__ import annotations

import math

import numpy as np

CONTACT_TOLERANCE: float = 1e-4
"""Largest distance (m) between a contact point (or a sole's corner) and where it must be."""

SOLE_TILT_TOLERANCE: float = math.radians(1.0)
"""Largest angle (rad) between a standing sole's normal (its frame's z axis) and its hold's."""

PENETRATION_TOLERANCE: float = 0.003
"""Deepest penetration (m) of a contact feature into the terrain."""

FEATURE_RADIUS: float = 0.02
"""Distance (m) from an active contact point, or from a sole's polygon, within which the
robot's geometry may touch the terrain (the foot's cap, the sole's rim)."""

SURFACE_TOLERANCE: float = 1e-4
"""Depth (m) inside the terrain below which a point counts as on its surface, not in it."""

REFERENCE_CONTACT_DISTANCE: float = 1e-4
"""Distance (m) within which two self-collision geometries count as in contact at the
reference posture (rule 2): coal's collide calls touching meshes apart, and a pair that touches
by design is reported within any margin at every posture (Solo-8's base and upper legs, 0.000 mm
apart at every hip angle: 5.7 ms of exact-mesh confirmations per validity check)."""

FEATURE_LOCATION_RESOLUTION: float = 5e-4
"""Size (m) of the cells in which the place of a part deeper than SURFACE_TOLERANCE is resolved
(rule 2 on the exact geometry): ``verify`` judges a cell this small by its centre, so a deep part
within FEATURE_RADIUS plus half the cell's diagonal of a feature passes; the planner requires
its cells to lie wholly within FEATURE_RADIUS less that half-diagonal."""

LIMIT_TOLERANCE: float = 1e-6
"""Largest accepted joint-limit violation (rad or m)."""

MAX_CONFIGURATION_STEP: float = 0.05
"""Largest distance (m or rad, :func:`planner.plan.configuration_distance`) between consecutive
configurations of a path; collisions between them are not checked."""

MARGIN_RELATIVE_TOLERANCE: float = 0.01
"""``verify`` certifies a margin of (1 − this) × the plan's margin (dimensionless): its
polygonal certificate of a disc needs that slack."""

HEADING_FALLBACK_COSINE: float = 0.5
"""When world x projected on a hold's plane is shorter than this (dimensionless; the normal
within 60° of ±x), the hold's reference heading is world z projected instead."""


TORQUE_RATIO_TOLERANCE: float = 1e-4
"""Largest excess (dimensionless) of a joint's torque ratio |τ_j| / τ_max,j over 1 that
``verify`` accepts (0.01 % of the limit): the planner's own test accepts a ratio of at most 1,
so this only covers the two solvers' accuracy."""


def adjacent_bodies(parents, joint_a: int, joint_b: int) -> bool:
    """Whether two bodies (their joints' indices; ``parents``: each joint's parent joint, as
    ``pinocchio.Model.parents``) are one joint apart: a parent link and its child. Siblings
    (two legs on one pelvis) are not adjacent."""
    return joint_a == joint_b or parents[joint_a] == joint_b or parents[joint_b] == joint_a


def hold_frame(normal, yaw: float = 0.0) -> np.ndarray:
    """Orientation (3×3, columns x y z) a surface contact takes on a hold.

    z is the hold's unit normal. The reference heading t0 is world x projected on the hold's
    plane, or world z projected when that is shorter than :data:`HEADING_FALLBACK_COSINE`
    (walls facing ±x); x = cos(yaw)·t0 + sin(yaw)·(z × t0), y = z × x.

    In scalar arithmetic: every stance's kinematics and every virtual hold of a swing ask for
    it, and NumPy's ``cross`` on 3-vectors cost most of a TALOS stance's set-up (docs/NOTES.md,
    session 24).
    """
    nx, ny, nz = (float(v) for v in normal)
    n = math.sqrt(nx * nx + ny * ny + nz * nz)
    zx, zy, zz = nx / n, ny / n, nz / n
    tx, ty, tz = 1.0 - zx * zx, -zx * zy, -zx * zz  # world x less its normal part
    if math.sqrt(tx * tx + ty * ty + tz * tz) < HEADING_FALLBACK_COSINE:
        tx, ty, tz = -zz * zx, -zz * zy, 1.0 - zz * zz  # world z less its normal part
    t = math.sqrt(tx * tx + ty * ty + tz * tz)
    tx, ty, tz = tx / t, ty / t, tz / t
    c, s = math.cos(yaw), math.sin(yaw)
    # z × t0
    ux, uy, uz = zy * tz - zz * ty, zz * tx - zx * tz, zx * ty - zy * tx
    xx, xy, xz = c * tx + s * ux, c * ty + s * uy, c * tz + s * uz
    # y = z × x
    yx, yy, yz = zy * xz - zz * xy, zz * xx - zx * xz, zx * xy - zy * xx
    return np.array([[xx, yx, zx], [xy, yy, zy], [xz, yz, zz]])
