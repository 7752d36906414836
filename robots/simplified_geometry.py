"""Conservative simplified collision geometry for the planner's checks: convex hulls.

Every mesh of a robot's collision model is replaced by its convex hull (coal's qhull). A hull
contains its mesh, so two hulls apart implies two meshes apart, and a hull clear of a terrain box
implies the mesh clear of it: a configuration free with the hulls is free with the meshes. The
converse fails where a hull fills a mesh's concavity, so a pair whose hulls touch in the
robot's reference posture while its exact geometries do not (a thigh's hull reaching into the
hip's recess, say), and a pair of kinematic neighbours (bodies one joint apart or siblings: a
gripper's fingers, whose hulls overlap as they close), keeps its exact test: such a pair is
checked on two exact copies of its geometries instead (:func:`convex_hull_model`). Geometric
primitives (spheres, capsules, boxes, cylinders) are kept as they are.

Hull-versus-hull and hull-versus-box tests are GJK on a few hundred points instead of a
bounding-volume hierarchy traversal of triangles: on TALOS all 887 self pairs cost ~33 µs
instead of ~460 µs (``experiments/bench_robots.py`` measures it per robot).

``stanceplan verify`` never uses this module: it checks the exact meshes
(:mod:`planner.verify.penetration`).
"""

from __future__ import annotations

import logging
from dataclasses import dataclass

import coal
import pinocchio as pin

log = logging.getLogger(__name__)

HULL_SECURITY_MARGIN: float = 1e-3
"""Distance (m) under which a pair with a convex hull counts as colliding in the planner's checks.
Coal's GJK on two hulls, without contact computation (Pinocchio's request), answered "apart"
for TALOS's torso and upper arm 0.04–0.7 mm into each other in a talos-stairs plan that
``verify`` then rejected; with this margin those configurations are rejected, and no hull pair
comes within it at the reference posture."""

EXACT_SUFFIX = "/exact"
"""Name suffix of the exact copy of a geometry kept for a pair whose hulls touch at the
reference posture."""


@dataclass(frozen=True)
class SimplifiedGeometry:
    """A collision model with hulls, and what was simplified.

    Attributes:
        model: the geometry model (hulls, and exact copies for the pairs that need them).
        hulls: how many meshes became hulls.
        exact_pairs: names of the self pairs checked on exact geometry (hulls touch at the
            reference posture, or kinematic neighbours). Hulls replace meshes in place (same
            indices); the exact copies are appended after the robot's geometries.
    """

    model: pin.GeometryModel
    hulls: int
    exact_pairs: tuple[tuple[str, str], ...]


def _hull(geometry) -> coal.CollisionGeometry | None:
    """The convex hull of a mesh geometry (None for a primitive or a degenerate mesh)."""
    if not hasattr(geometry, "buildConvexHull"):
        return None
    try:
        geometry.buildConvexHull(False, "Qt")
    except Exception as exc:  # qhull refuses flat or tiny meshes: keep the mesh
        log.info("no convex hull (%s): the mesh is kept", exc)
        return None
    return geometry.convex


def apply_hull_margin(gm: pin.GeometryModel, gd: pin.GeometryData,
                      every_pair: bool = False) -> None:
    """Give every pair with a convex hull (``every_pair``: every pair) the
    HULL_SECURITY_MARGIN (in ``gd``'s requests)."""
    for k, pair in enumerate(gm.collisionPairs):
        if every_pair or any(isinstance(gm.geometryObjects[g].geometry, coal.ConvexBase)
                             for g in (pair.first, pair.second)):
            gd.collisionRequests[k].security_margin = HULL_SECURITY_MARGIN


def _neighbours(model: pin.Model, gm: pin.GeometryModel, pair: pin.CollisionPair) -> bool:
    """Whether a pair's bodies are kinematic neighbours (one joint apart, or siblings): a
    hand's fingers and its palm, say, whose hulls reach into each other's recesses as the
    joint between them moves."""
    a = gm.geometryObjects[pair.first].parentJoint
    b = gm.geometryObjects[pair.second].parentJoint
    parents = model.parents
    return a == b or parents[a] == b or parents[b] == a or parents[a] == parents[b]


def convex_hull_model(model: pin.Model, exact: pin.GeometryModel, q_ref) -> SimplifiedGeometry:
    """``exact`` with every mesh replaced by its convex hull, same pairs (see the module
    docstring for the pairs whose hulls touch at ``q_ref``)."""
    gm = exact.clone()
    hulls = 0
    for go in gm.geometryObjects:
        hull = _hull(go.geometry)
        if hull is not None:
            go.geometry = hull
            hulls += 1
    data = model.createData()
    hull_data = pin.GeometryData(gm)
    apply_hull_margin(gm, hull_data)
    pin.computeCollisions(model, data, gm, hull_data, q_ref, False)
    touching = [k for k, r in enumerate(hull_data.collisionResults)
                if r.isCollision() or _neighbours(model, gm, gm.collisionPairs[k])]
    exact_pairs: list[tuple[str, str]] = []
    copies: dict[int, int] = {}

    def exact_copy(g: int) -> int:
        if g not in copies:
            original = exact.geometryObjects[g]
            copy = pin.GeometryObject(original)
            copy.name = original.name + EXACT_SUFFIX
            copies[g] = gm.addGeometryObject(copy)
        return copies[g]

    replaced = []
    for k in touching:
        pair = gm.collisionPairs[k]
        a, b = int(pair.first), int(pair.second)  # copies: removals shift the pair vector
        replaced.append((pin.CollisionPair(a, b), pin.CollisionPair(exact_copy(a), exact_copy(b))))
        exact_pairs.append((exact.geometryObjects[a].name, exact.geometryObjects[b].name))
    for old, new in replaced:
        gm.removeCollisionPair(old)
        gm.addCollisionPair(new)
    if exact_pairs:
        log.info("%d self pairs keep their exact geometry (hulls touch at the reference "
                 "posture)", len(exact_pairs))
    return SimplifiedGeometry(gm, hulls, tuple(exact_pairs))
