"""Self- and terrain collisions under one rule: only the contact feature may touch.

The rule is :mod:`robots.physical_rules`' rule 2: a robot geometry may be inside the terrain
only within :data:`~robots.physical_rules.FEATURE_RADIUS` of an *active contact feature* and
there no deeper than :data:`~robots.physical_rules.PENETRATION_TOLERANCE`; anywhere else a
collision is a collision. Active features are those of the stance's contacts and of a swinging
limb at the hold it lifts off or touches down on (:class:`ActiveFeatures`).

How it is checked (the planner's implementation; ``stanceplan verify`` has its own): a broad
phase (coal's, through Pinocchio, stopping at the first reported pair: the robot's geometries
against themselves and against the terrain's, :meth:`CollisionChecker._broad_phases`) over
every self pair and every robot–terrain pair, on the convex hulls of the meshes
(:mod:`robots.simplified_geometry`: free with hulls implies free with meshes). A reported pair
is judged by its own test; if it passes it is set aside and the broad phase asked again at the
same placements, so a check that reports nothing costs one pass in C++:

* a self pair, or a terrain pair of a body that is not an active limb's end body: reported
  when their bounds overlap and the hulls are within their security margin (every pair has
  it: coal's boolean query misses shallow penetrations of primitives as well as of hulls),
  a collision when its exact geometries
  collide (coal's collide with contacts); so the hulls are a filter and never reject what the
  meshes accept;
* a terrain pair of an active limb's end body (the body carrying its end frame and any body
  below it) is reported when a sphere is more than the surface tolerance into the box or
  another geometry within :data:`COAL_DISTANCE_TOLERANCE` of it, and goes to the feature rule
  on its exact geometry (:meth:`CollisionChecker._exact_feature_violation`): coal's narrow
  phase against the box shrunk by the surface and penetration tolerances says whether any
  part is that deep, and the parts deeper than the surface tolerance must lie in cells wholly
  within the feature radius of the limb's feature (as it is at q, and as the hold places it);
  a sphere is judged exactly from its nearest box point
  (:meth:`CollisionChecker._sphere_verdict`).

Terrain boxes out of the robot's reach are set aside (:meth:`CollisionChecker._cull`: a bound
on the distance from the root to any geometry, :func:`_reach`, and a centre moved only when the
root has gone CULL_SLACK from it): they could never be reported, and each kept one costs the
terrain's broad phase a place in its sorted lists, which every query scans (the climber's 62–86
boxes, of which about 30 stay). A box whose world bounding box reaches far beyond it (a long tilted
box: the 80° wall, a slope's slab) is tiled by pieces that hug it (:func:`box_pieces`), so that
far pieces are culled and near ones are not reported for links that only overlap the whole
box's bounding box; the feature rule judges the whole box, so verdicts do not change.

Before any configuration exists, :meth:`CollisionChecker.contact_bodies_clash` tells whether a
stance is out of the question: two soles whose holds fix their poses so that the bodies
carrying them intersect (the planner skips such candidate holds).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import coal
import numpy as np
import pinocchio as pin

from .contact_model import ContactGeometry
from .physical_rules import (
    CONTACT_TOLERANCE,
    FEATURE_LOCATION_RESOLUTION,
    FEATURE_RADIUS,
    PENETRATION_TOLERANCE,
    SOLE_TILT_TOLERANCE,
    SURFACE_TOLERANCE,
)
from .robot import Robot
from .simplified_geometry import (
    EXACT_SUFFIX,
    SimplifiedGeometry,
    apply_hull_margin,
    convex_hull_model,
)
from .terrain import Hold, Terrain

COAL_DISTANCE_TOLERANCE: float = 1e-5
"""Security margin (m) of an active limb's end-body geometry (not a sphere) against a terrain
box: coal reports the pair, and the feature rule examines it, when they are closer than this (a
margin over the accuracy of coal's GJK); farther apart, no part of the geometry can be inside."""

CELL_FLOOR: float = 1e-9
"""Least side (m) of a cell handed to coal (:meth:`CollisionChecker._cell_touches`): a flat
geometry's bounding box has no thickness and must still be tested."""

FEATURE_CELL_LIMIT: int = 4000
"""Cells the exact feature rule examines per geometry and box (:meth:`CollisionChecker.
_exact_feature_violation`) before it calls the pair a violation (the planner may be stricter
than the rule, never laxer)."""

FEATURE_WITNESSES: int = 4
"""Contacts (coal's ``num_max_contacts``) the exact feature rule asks of its first narrow-phase
test, whose points on the geometry are witnesses: one inside the shrunk box and farther than
FEATURE_RADIUS from every feature is a violation of rule 2 itself, found without the cells
(:meth:`CollisionChecker._exact_feature_violation`). Most calls of the rule end in a violation
(454 of 528 on talos-stairs seed 4): with 4 witnesses 477 of 567 recorded calls ended there,
with 16 or 128 no more (docs/NOTES.md, session 24)."""

_CELL_CORNERS = np.array([[i, j, m] for i in (0, 1) for j in (0, 1) for m in (0, 1)],
                         dtype=float)


CULL_SLACK: float = 0.1
"""Distance (m) the robot's root may move from where the terrain boxes were last culled
(:meth:`CollisionChecker._cull`) before they are culled again; a box is kept when it is within
the robot's reach plus this slack of that point, so a larger slack culls less but less often."""

CULL_CUSHION: float = 0.01
"""Distance (m) added to the bound of a culled box, beyond the largest security margin, so that
a box set aside is farther than any margin from every robot point by more than GJK's accuracy."""

MAX_BOX_PIECES: int = 64
"""At most this many pieces per terrain box (:func:`box_pieces`): each adds a broad-phase
object and a pair per robot geometry."""

BROAD_PHASE = pin.BroadPhaseManager_SSaPCollisionManager
"""Coal's broad phase for the checker's pairs: static sweep and prune. On start-stance samples
it took 12.6 µs per climber query against the dynamic AABB tree's 21.7 µs (TALOS 40 against
49 µs), with the same verdicts."""

_update_placements = pin.updateGeometryPlacements
"""Looked up once for the hot path (a module global, not an attribute of ``pin``)."""

ActiveFeatures = Mapping[str, Sequence[Hold]]
"""Limb → the holds at which its contact feature may touch the terrain (a standing limb: its
hold; a swinging limb: the hold it lifts off and/or the one it touches down on)."""


def simplified_geometry(robot: Robot) -> SimplifiedGeometry:
    """The robot's convex-hull collision model (:mod:`robots.simplified_geometry`), built once
    per robot."""
    cached = getattr(robot, "_simplified_geometry", None)
    if cached is None:
        cached = convex_hull_model(robot.model, robot.collision_model, robot.q_ref)
        robot._simplified_geometry = cached  # type: ignore[attr-defined]
    return cached


def box_looseness(rotation: np.ndarray, half: np.ndarray) -> float:
    """How far (m) the world-axis bounding box of a box (rotation, half sizes) reaches beyond
    it: the distance from the box to the bounding box's farthest corner (0 when the box is
    axis-aligned)."""
    reach = np.abs(rotation) @ half  # the bounding box's half sizes
    corners = np.array([[1, 1, 1], [1, 1, -1], [1, -1, 1], [-1, 1, 1]], dtype=float) * reach
    excess = np.maximum(np.abs(corners @ rotation) - half, 0.0)
    return float(np.max(np.linalg.norm(excess, axis=1)))


def box_pieces(centre: np.ndarray, rotation: np.ndarray, half: np.ndarray, looseness: float,
               max_pieces: int = MAX_BOX_PIECES) -> list[tuple[np.ndarray, np.ndarray]]:
    """A grid of equal boxes that tiles the box (centre, rotation, half sizes): their union is
    the box, each with the box's rotation, and each one's world bounding box reaching at most
    ``looseness`` (m) beyond it (:func:`box_looseness`), with at most ``max_pieces``.

    The broad phase compares world bounding boxes: a long tilted box (the climber's 80° wall,
    a slope's slab) has one that every link near the terrain overlaps, and each overlap costs
    a GJK test. Cut into pieces, the wall's pieces far from the robot are culled and the near
    ones' bounding boxes hug the face. Axis-aligned boxes stay whole. Counts grow one axis at a
    time, the one whose cut leaves the least looseness (the longest pieces' axis among equals).
    Returns (centre, half sizes) pairs."""
    counts, loose = [1, 1, 1], box_looseness(rotation, half)
    while loose > looseness:
        # Every round cuts once more (ties, and cuts that do not help yet, as a cube turned
        # about a diagonal has: the longest pieces first), until the looseness or the count.
        options = []
        for axis in range(3):
            trial = list(counts)
            trial[axis] += 1
            if math.prod(trial) <= max_pieces:
                options.append((box_looseness(rotation, half / trial),
                                -float(half[axis]) / counts[axis], trial))
        if not options:
            break
        loose, _, counts = min(options)
    piece = half / counts
    offsets = [(2 * np.arange(n) - (n - 1)) * p for n, p in zip(counts, piece, strict=True)]
    return [(centre + rotation @ np.array([x, y, z]), piece.copy())
            for x in offsets[0] for y in offsets[1] for z in offsets[2]]


def piece_looseness(gm: pin.GeometryModel) -> float:
    """The looseness (m) allowed to a terrain piece (:func:`box_pieces`): the median diameter
    of the robot's geometries in ``gm`` (twice their bounding radius).

    Each piece costs the broad phase a place in its sorted lists (and, when this was measured,
    a pair per robot geometry in Pinocchio's margin pass, about 45 instructions a pair per
    check; the terrain's broad phase is now static), each link its loose bounding box overlaps
    a GJK test. On climber-wall plan replays (callgrind, instructions per check) a half, one, two,
    three and four median radii gave 249 k, 202 k, 199 k, 202 k and 212 k (whole boxes 232 k),
    on hyq-slope's one and two radii 258 k and 267 k (whole 294 k): a flat optimum between one
    radius and a few (docs/NOTES.md, session 13)."""
    radii = []
    for obj in gm.geometryObjects:
        obj.geometry.computeLocalAABB()
        radii.append(float(obj.geometry.aabb_radius))
    return 2.0 * float(np.median(radii)) if radii else 0.0


def _subtree(robot: Robot, joint: int) -> set[int]:
    """``joint`` and every joint below it (a hand's fingers, say)."""
    out = {joint}
    for j in range(joint + 1, robot.model.njoints):
        if robot.model.parents[j] in out:
            out.add(j)
    return out


def _reach(robot: Robot, gm: pin.GeometryModel) -> float | None:
    """An upper bound (m) on the distance from the root joint's origin (``q[:3]``) to any point
    of the robot's geometries in ``gm``, over all configurations: along each kinematic chain,
    the lengths of the joint placements' translations (a revolute joint turns about its
    origin), then the geometry's placement and bounding radius. ``None`` unless the root is a
    free flyer placed at the origin and every other joint is revolute."""
    model = robot.model
    if (model.njoints < 2 or model.joints[1].shortname() != "JointModelFreeFlyer"
            or not model.jointPlacements[1].isIdentity()):
        return None
    chain = [0.0] * model.njoints
    for j in range(2, model.njoints):
        if not model.joints[j].shortname().startswith("JointModelR"):
            return None
        chain[j] = chain[model.parents[j]] + float(np.linalg.norm(
            model.jointPlacements[j].translation))
    reach = 0.0
    for obj in gm.geometryObjects:
        if obj.parentJoint == 0:
            continue
        obj.geometry.computeLocalAABB()
        P = obj.placement
        centre = P.translation + P.rotation @ np.asarray(obj.geometry.aabb_center, dtype=float)
        reach = max(reach, chain[obj.parentJoint] + float(np.linalg.norm(centre))
                    + float(obj.geometry.aabb_radius))
    return reach


def bounding_radius(geometry) -> float:
    """Radius (m) of the smallest sphere about a coal geometry's own origin that holds it: a
    mesh's farthest vertex (a point of a triangle is no farther than its corners), a
    primitive's farthest point."""
    kind = type(geometry).__name__
    if kind == "Sphere":
        return float(geometry.radius)
    if kind == "Cylinder":
        return math.hypot(geometry.radius, geometry.halfLength)
    if kind == "Capsule":
        return float(geometry.radius + geometry.halfLength)
    if kind == "Box":
        return float(np.linalg.norm(geometry.halfSide))
    if hasattr(geometry, "vertices"):
        return float(np.max(np.linalg.norm(np.asarray(geometry.vertices(), dtype=float),
                                           axis=1)))
    raise NotImplementedError(f"no bounding radius for {kind} geometries")


def distance_to_polygon(points: np.ndarray, corners: np.ndarray) -> np.ndarray:
    """Distance (m) from each point to a planar convex polygon (its corners, k × 3, in order)."""
    c0 = corners[0]
    n = np.cross(corners[1] - c0, corners[2] - c0)
    n /= np.linalg.norm(n)
    height = (points - c0) @ n
    flat = points - np.outer(height, n)
    inside = np.ones(len(points), dtype=bool)
    edge = np.full(len(points), np.inf)
    for a, b in zip(corners, np.roll(corners, -1, axis=0), strict=True):
        ab = b - a
        inside &= (np.cross(ab, flat - a) @ n) >= 0
        s = np.clip(((flat - a) @ ab) / float(ab @ ab), 0.0, 1.0)
        edge = np.minimum(edge, np.linalg.norm(flat - a - np.outer(s, ab), axis=1))
    return np.sqrt(height ** 2 + np.where(inside, 0.0, edge) ** 2)


@dataclass(frozen=True)
class ConvexPolygon:
    """A planar convex polygon in its own frame (the plane z = ``z0``) with what the distance
    to it needs, computed once: its corners' x y (k × 2, counter-clockwise about +z), its
    edges, their outward unit normals and offsets (a point p is inside when every
    ``normals @ p − offsets`` ≤ 0), and 1 / each edge's squared length."""

    corners: np.ndarray
    z0: float
    edges: np.ndarray
    normals: np.ndarray
    offsets: np.ndarray
    inverse_squared_lengths: np.ndarray

    @classmethod
    def of(cls, corners: np.ndarray) -> ConvexPolygon:
        """The polygon of ``corners`` (k × 3, in order, in the plane z = their first z)."""
        c2 = np.array(corners, dtype=float)[:, :2]
        edges = np.roll(c2, -1, axis=0) - c2
        normals = np.column_stack([edges[:, 1], -edges[:, 0]])
        normals /= np.linalg.norm(normals, axis=1)[:, None]
        return cls(c2, float(corners[0][2]), edges, normals, np.sum(normals * c2, axis=1),
                   1.0 / np.sum(edges * edges, axis=1))


def within_polygon(local: np.ndarray, polygon: ConvexPolygon, radius: float) -> np.ndarray:
    """Whether points (n × 3), in the frame of a convex polygon, are within ``radius`` (m) of
    it: their height over its plane and, outside it, their distance in the plane to its
    nearest edge, all edges at once (a Python loop over the edges cost 170 µs for a cell's 8
    corners, this 20 µs)."""
    room = radius * radius - (local[:, 2] - polygon.z0) ** 2
    xy = local[:, :2]
    outside = np.max(xy @ polygon.normals.T - polygon.offsets, axis=1) > 0.0
    rel = xy[:, None, :] - polygon.corners[None, :, :]                       # n × k × 2
    t = np.clip(np.einsum("nkj,kj->nk", rel, polygon.edges)
                * polygon.inverse_squared_lengths, 0.0, 1.0)
    gap = rel - t[:, :, None] * polygon.edges
    plane = np.where(outside, np.min(np.einsum("nkj,nkj->nk", gap, gap), axis=1), 0.0)
    return plane <= room


def all_within_polygon(local: np.ndarray, polygon: ConvexPolygon, radius: float) -> bool:
    """``np.all(within_polygon(local, polygon, radius))``, with the cheap answers first: a
    point higher (or lower) over the plane than ``radius`` fails the set, and so does one
    farther outside an edge's line than the room its height leaves, √(radius² − height²)
    (that distance is a lower bound of its distance to the polygon); points inside the
    polygon in the plane need no edge distances. The answer is ``within_polygon``'s, a NaN
    height included (it fails), but at an exact tie the edge-line test may round the other
    way, towards the stricter answer. The cells of the exact feature rule ask this of their
    8 corners thousands of times a search (a sole's cells on TALOS: 230 µs per cell with the
    whole test on every corner)."""
    if not len(local):
        return True
    room = radius * radius - (local[:, 2] - polygon.z0) ** 2
    if not room.min() >= 0.0:  # a NaN height fails too
        return False
    side = np.max(local[:, :2] @ polygon.normals.T - polygon.offsets, axis=1)
    out = side > 0.0
    if not out.any():
        return True
    if np.any(side[out] ** 2 > room[out]):
        return False
    return bool(np.all(within_polygon(local[out], polygon, radius)))


@dataclass(frozen=True)
class FeatureViolation:
    """A point of a limb's geometry inside the terrain where the rule forbids it."""

    geometry: str
    terrain: str
    depth: float
    """How deep (m) the worst point is."""
    near_feature: bool
    """Whether it is within the feature radius (then it is too deep)."""


class CollisionChecker:
    """Collision queries for one robot in one terrain under the contact-feature rule.

    Args:
        robot: the robot.
        terrain: obstacles (boxes) and holds.
        simplified: the broad phase on the hulls (:mod:`robots.simplified_geometry`), not the
            meshes.
        split_boxes: loose terrain boxes tiled by pieces (:func:`box_pieces`); the verdicts
            are the same either way.
    """

    def __init__(self, robot: Robot, terrain: Terrain, *, simplified: bool = True,
                 split_boxes: bool = True):
        self.robot = robot
        self.terrain = terrain
        exact = robot.collision_model
        gm = simplified_geometry(robot).model.clone() if simplified else exact.clone()
        self.simplified = simplified
        self.self_pairs = len(gm.collisionPairs)
        robot_geoms = list(range(exact.ngeoms))
        # Each terrain box as the pieces that tile it (box_pieces; most boxes are one piece),
        # all named after the box; the feature rule judges the whole box (_piece_box).
        self.terrain_geoms: list[int] = []
        self._piece_box: list[int] = []
        pieces = []
        looseness = piece_looseness(gm) if split_boxes else math.inf
        for b, box in enumerate(terrain.boxes):
            R = box.rotation_matrix()
            for centre, half in box_pieces(np.array(box.center, dtype=float), R,
                                           np.array(box.size, dtype=float) / 2, looseness):
                obj = pin.GeometryObject(f"terrain_{box.name}", 0, 0, pin.SE3(R, centre),
                                         coal.Box(*(2 * half)))
                self.terrain_geoms.append(gm.addGeometryObject(obj))
                self._piece_box.append(b)
                pieces.append((centre, R, half))
        for t in self.terrain_geoms:
            for g in robot_geoms:
                gm.addCollisionPair(pin.CollisionPair(g, t))
        self.geometry_model = gm
        self.geometry_data = pin.GeometryData(gm)
        # Coal's boolean collision query (GJK without contacts, the broad phase's) misses
        # shallow penetrations of convex shapes: of hulls (a 0.04-0.7 mm torso-arm one, session
        # 4), and of primitives too (the climber's coxa cylinder 0.5 mm into a ledge box,
        # reported free; climber-traverse seed 3, session 11). So every pair whose bounds
        # overlap is reported within HULL_SECURITY_MARGIN and confirmed by coal's collide with
        # contacts (GJK and EPA); a pair whose bounds do not overlap is apart.
        apply_hull_margin(gm, self.geometry_data, every_pair=True)
        self._model = robot.model
        self._data = robot.model.createData()
        self._pair_index = {(p.first, p.second): k for k, p in enumerate(gm.collisionPairs)}
        self._box_centre = np.array([b.center for b in terrain.boxes]).reshape(-1, 3)
        self._box_rotation = [b.rotation_matrix() for b in terrain.boxes]
        self._box_half = np.array([b.size for b in terrain.boxes]).reshape(-1, 3) / 2
        self._box_half_list = self._box_half.tolist()
        self._box_names = [b.name for b in terrain.boxes]
        self._piece_centre = np.array([c for c, _, _ in pieces]).reshape(-1, 3)
        self._piece_rotation = np.array([R for _, R, _ in pieces]).reshape(-1, 3, 3)
        self._piece_half = np.array([h for _, _, h in pieces]).reshape(-1, 3)
        # Geometries of each limb's end body: the exact ones the feature rule tests, their
        # bounding radii and local bounding boxes.
        self.limb_bodies: dict[str, list[int]] = {}
        self._bounding_radius: dict[int, float] = {}
        self._sphere_radius: dict[int, float] = {}
        self._feature_shape: dict[int, tuple[coal.CollisionGeometry, np.ndarray]] = {}
        for limb, fid in robot.limb_frames.items():
            subtree = _subtree(robot, robot.model.frames[fid].parentJoint)
            self.limb_bodies[limb] = [g for g in robot_geoms
                                      if gm.geometryObjects[g].parentJoint in subtree]
            for g in self.limb_bodies[limb]:
                geo = exact.geometryObjects[g].geometry
                self._bounding_radius[g] = bounding_radius(geo)
                if type(geo).__name__ == "Sphere":
                    self._sphere_radius[g] = float(geo.radius)
                geo.computeLocalAABB()
                low = np.array(geo.aabb_local.min_, dtype=float)
                high = np.array(geo.aabb_local.max_, dtype=float)
                self._feature_shape[g] = (geo, low + _CELL_CORNERS * (high - low))
        self._feature_tables()
        self._broad_phases()
        self._first_hit = pin.CollisionCallBackDefault(gm, self.geometry_data, True)
        # A pair is confirmed on the exact geometries when the broad phase reports it within
        # the security margin: hulls (and the margin) are the filter, the meshes and
        # primitives, with contacts, the verdict.
        self._exact_geometry: list[coal.CollisionGeometry] = [
            exact.geometryObjects[g].geometry
            if g < exact.ngeoms and isinstance(gm.geometryObjects[g].geometry, coal.ConvexBase)
            else gm.geometryObjects[g].geometry for g in range(gm.ngeoms)]
        self._exact_request = coal.CollisionRequest()
        self._witness_request = coal.CollisionRequest()
        self._witness_request.enable_contact = True
        self._witness_request.num_max_contacts = FEATURE_WITNESSES
        self.hull_confirmations = 0
        """Reported pairs (hulls or primitives, within the security margin) the exact
        geometries were asked to confirm."""
        self.hull_false_hits = 0
        """Of those, the ones the exact geometries found apart (the margin's price, not
        paid)."""
        self._frames = dict(robot.limb_frames)
        # Contact geometry as arrays, made once (the properties build them per call).
        self._contact_centre = {limb: g.centre for limb, g in robot.contact_geometry.items()}
        self._contact_polygons = {limb: ConvexPolygon.of(g.local_points)
                                  for limb, g in robot.contact_geometry.items() if g.is_surface}
        self._normals: dict[tuple[float, float, float], np.ndarray] = {}
        self._targets: dict[tuple[str, int], tuple[np.ndarray, np.ndarray, Hold]] = {}
        self._active: frozenset[str] | None = None
        self.checks = 0
        self._culling_tables()
        self._clash_tables()

    # ------------------------------------------------------------------ broad phase
    def _broad_phases(self) -> None:
        """Two broad phases over the one geometry model's indexing, whose objects the
        callback on that model (:attr:`geometry_model`, :attr:`geometry_data`) judges: the
        robot's (:attr:`broadphase`: its geometries, no pairs), updated at every query, and
        the terrain's (:attr:`terrain_broadphase`: the kept pieces), static, updated only when
        culling changes what it holds. A query asks the robot's against itself and against
        the terrain's, and places only the robot's geometries (the terrain's placements in
        :attr:`geometry_data` are set once, here).

        Why: Pinocchio's update walks every pair of its model to find each object's
        security margin, about 45 instructions a pair: on climber-wall (1 281 pairs, 21
        robot geometries, 69 terrain pieces) a third of the whole validity check, and the
        terrain pieces' bounds were recomputed at every query although they never move.

        Each has a model of its own that shares the whole model's geometries (which the
        callback checks) and numbering. The robot's holds the robot's geometries, which come
        first, and no pairs: its objects are not inflated, so a self pair is reported when
        the bounds of its two geometries overlap, and the callback (which knows the whole
        model's pairs) judges it. A pair whose bounds do not overlap is apart, and a pair is a
        collision only when its exact geometries collide at no margin
        (:meth:`_exact_pair_collides`), so no verdict changes: the security margin is there
        for coal's boolean test, which misses shallow penetrations (whose bounds overlap),
        not for pairs apart (the verdicts of 52 000 plan and perturbed configurations of
        seven scenarios were unchanged, docs/NOTES.md, session 27). The update walks no
        pairs: with the robot's geometries alone placed, 8 k instructions a check fewer on
        the climber and 52 k on TALOS. The robot's model holds copies of the whole model's
        robot geometry objects (their placements copied, their geometries shared): a
        geometry's placement changed in :attr:`geometry_model` after construction would not
        be seen.

        The terrain's is a copy of the whole model (``pin.GeometryModel``'s copy shares the
        geometries and has its own flags) whose robot geometries are zero-volume spheres,
        which the broad phase leaves out, so that a pair (one per piece, with such a sphere)
        can give every piece its inflation, in a data of its own: the largest security
        margin plus break distance of any terrain pair in either of its states (collision or
        feature rule). A robot geometry and a piece are then reported whenever their bounds
        are closer than any margin of theirs."""
        gm, gd = self.geometry_model, self.geometry_data
        pairs = list(gm.collisionPairs)
        terrain = set(self.terrain_geoms)
        robot_side = [g for g in range(gm.ngeoms) if g not in terrain]  # exact copies too
        if robot_side != list(range(len(robot_side))) or any(
                p.first in terrain or p.second in terrain for p in pairs[:self.self_pairs]):
            raise AssertionError("the robot's geometries and self pairs must come first")
        # The robot's: its geometries alone (the same indices: they come first), sharing
        # the geometries.
        robot_gm = pin.GeometryModel()
        for g in robot_side:
            robot_gm.addGeometryObject(gm.geometryObjects[g])
        requests = gd.collisionRequests
        inflation = max([0.0] + [requests[k].break_distance + max(m, 0.0)
                                 for k in range(self.self_pairs, len(pairs))
                                 for m in (self._collision_margin[k], self._feature_margin[k])])
        terrain_gm = pin.GeometryModel(gm)
        terrain_gm.removeAllCollisionPairs()
        point = coal.Sphere(0.0)
        point.computeLocalAABB()
        for g in robot_side:
            terrain_gm.geometryObjects[g].geometry = point
        if robot_side:
            for t in self.terrain_geoms:
                terrain_gm.addCollisionPair(pin.CollisionPair(robot_side[0], t))
        terrain_gd = pin.GeometryData(terrain_gm)
        for r in terrain_gd.collisionRequests:
            # Pinocchio inflates by half of security margin plus break distance.
            r.security_margin = r.break_distance = inflation
        pin.updateGeometryPlacements(self._model, self._data, terrain_gm, terrain_gd)
        self._robot_gm, self._terrain_gm, self._terrain_gd = robot_gm, terrain_gm, terrain_gd
        self.broadphase = BROAD_PHASE(self._model, robot_gm, gd)
        self.terrain_broadphase = BROAD_PHASE(self._model, terrain_gm, terrain_gd)
        self.terrain_broadphase.update(False)
        # The terrain's placements in the whole model's data, once: they never move (on the
        # universe joint), and a query updates the robot's geometries alone.
        pin.updateGeometryPlacements(self._model, self._data, gm, gd, self.robot.q_ref)

    def _broad_phase_hit(self) -> bool:
        """Whether the broad phases report a pair (its index in :attr:`_first_hit`) at the
        placements of the last query: the robot against the terrain, then against itself.
        The managers' own collide, not pin.computeCollisions(manager, callback): the same
        pass (coal resets the callback; its pair index is read from the callback, not from
        GeometryData), without Boost.Python trying that function's dozen overloads first
        (~2.5 µs a call on the climber)."""
        hit, robot = self._first_hit, self.broadphase
        return robot.collide(self.terrain_broadphase, hit) or robot.collide(hit)

    # ------------------------------------------------------------------ pairs
    def _feature_tables(self) -> None:
        """Each limb's terrain pairs (its end-body geometries × the boxes) and their two
        security margins: the collision one (the hulls' margin, or none) while the limb is not
        active, and the feature rule's while it is: a sphere is reported when more than
        SURFACE_TOLERANCE into a box, another geometry (its hull) when within
        COAL_DISTANCE_TOLERANCE of one (apart, no part of it can be inside)."""
        gd = self.geometry_data
        npairs = len(self.geometry_model.collisionPairs)
        self._feature_of_pair: list[tuple[str, int, int] | None] = [None] * npairs
        self._feature_on = [False] * npairs
        self._limb_pairs: dict[str, list[int]] = {}
        self._collision_margin = [r.security_margin for r in gd.collisionRequests]
        self._feature_margin = list(self._collision_margin)
        for limb, geoms in self.limb_bodies.items():
            ks = self._limb_pairs[limb] = []
            for g in geoms:
                for t, b in zip(self.terrain_geoms, self._piece_box, strict=True):
                    k = self._pair_index[(g, t)]
                    if self._feature_of_pair[k] is not None:  # a body shared by two limbs
                        continue
                    self._feature_of_pair[k] = (limb, g, b)
                    self._feature_margin[k] = (-SURFACE_TOLERANCE if g in self._sphere_radius
                                               else COAL_DISTANCE_TOLERANCE)
                    ks.append(k)

    def _culling_tables(self) -> None:
        """What :meth:`_cull` needs: the radius (m) around its centre within which a box is
        kept (the robot's reach, the slack, the largest security margin or break distance of
        any pair, the cushion; ``None``, no culling, when :func:`_reach` has no bound)."""
        reach = _reach(self.robot, self.geometry_model)
        requests = self.geometry_data.collisionRequests
        margin = max([*self._collision_margin, *self._feature_margin,
                      *(r.break_distance for r in requests)])
        self._cull_radius = (None if reach is None
                             else reach + CULL_SLACK + max(margin, 0.0) + CULL_CUSHION)
        self._box_kept = np.ones(len(self.terrain_geoms), dtype=bool)
        self._cull_centre: list[float] | None = None

    def _cull(self, q: np.ndarray) -> None:
        """Set aside (out of the terrain's broad phase) the terrain boxes out of the robot's reach
        at q.

        Boxes are culled around a centre, the root's position when it was last done, and
        kept when within :attr:`_cull_radius` of it; while the root stays within CULL_SLACK of
        the centre, every robot point is within its reach plus the slack of it, so a box set
        aside is farther than any pair's security margin from the robot and could never be
        reported: verdicts are those of the whole terrain."""
        radius = self._cull_radius
        if radius is None:
            return
        root = q[:3].tolist()
        centre = self._cull_centre
        if centre is not None and math.dist(root, centre) <= CULL_SLACK:
            return
        local = np.einsum("kji,kj->ki", self._piece_rotation,
                          np.array(root) - self._piece_centre)
        excess = np.maximum(np.abs(local) - self._piece_half, 0.0)
        kept = np.sum(excess ** 2, axis=1) <= radius ** 2
        self._set_kept(kept)
        self._cull_centre = root

    def _set_kept(self, kept: np.ndarray) -> None:
        """Register the terrain pieces flagged in ``kept`` in the terrain's broad phase,
        unregister the others (:attr:`terrain_broadphase`, which is updated only here).

        A manager unregisters a disabled object after it has recomputed the bounds of the
        others, and coal's SSaP finds the object by a binary search over the bounds as they
        were last sorted: were they to have moved since, the search could miss it and the
        manager's lists go corrupt (a segmentation fault). The pieces never move, but the
        manager is first updated (sorted) at their placements all the same, then again with
        the new flags."""
        changed = np.flatnonzero(kept != self._box_kept)
        self._box_kept = kept
        if not len(changed):
            return
        terrain = self.terrain_broadphase
        terrain.update(False)
        objects = self._terrain_gm.geometryObjects
        for b in changed:
            objects[self.terrain_geoms[b]].disableCollision = not bool(kept[b])
        terrain.update(False)

    def _activate(self, limbs: frozenset[str]) -> None:
        """Put the terrain pairs of these limbs' end bodies under the feature rule."""
        if limbs == self._active:
            return
        requests, on = self.geometry_data.collisionRequests, self._feature_on
        previous = self._active or frozenset()
        for limb in previous - limbs:
            for k in self._limb_pairs[limb]:
                requests[k].security_margin = self._collision_margin[k]
                on[k] = False
        for limb in limbs - previous:
            for k in self._limb_pairs[limb]:
                requests[k].security_margin = self._feature_margin[k]
                on[k] = True
        self._active = limbs

    # ------------------------------------------------------------------ placed end bodies
    def _clash_tables(self) -> None:
        """Per surface-contact limb, the exact geometries carried rigidly by its end frame
        (same parent joint), their placement in that frame, and how far (m) a point of each
        can be from where the hold's pose puts it in any configuration that keeps the contact
        (:func:`_placement_slack`); and the self pairs the checker tests."""
        exact, model = self.robot.collision_model, self.robot.model
        self._rigid_end: dict[str, list[tuple[int, pin.SE3, float]]] = {}
        self._end_radius: dict[str, float] = {}  # a sphere about the end frame holding them all
        for limb, fid in self._frames.items():
            if not self.robot.contact_geometry[limb].is_surface:
                continue  # a point contact leaves its end body free to turn
            frame = model.frames[fid]
            bodies = []
            for g in self.limb_bodies[limb]:
                obj = exact.geometryObjects[g]
                if obj.parentJoint != frame.parentJoint:
                    continue
                fMg = frame.placement.actInv(obj.placement)
                reach = float(np.linalg.norm(fMg.translation)) + self._bounding_radius[g]
                bodies.append((g, fMg, _placement_slack(reach)))
                self._end_radius[limb] = max(self._end_radius.get(limb, 0.0), reach)
            self._rigid_end[limb] = bodies
        active = self.geometry_data.activeCollisionPairs
        self._self_pairs_tested = {
            frozenset((p.first, p.second)) for k, p in
            enumerate(self.geometry_model.collisionPairs[:self.self_pairs]) if active[k]}
        self._clashes: dict[tuple[tuple[str, int], tuple[str, int]], bool] = {}
        self._placements: dict[tuple[str, int], tuple[list[float], list]] = {}
        self._clash_request = coal.CollisionRequest(coal.CollisionRequestFlag.CONTACT, 1)

    def _placed_end(self, limb: str, h: int) -> tuple[list[float], list]:
        """Where limb's rigid end bodies are with its sole on hold h: the end frame's position
        (the centre of their bounding sphere) and each body's placement and slack (cached)."""
        key = (limb, h)
        found = self._placements.get(key)
        if found is None:
            geometry, hold = self.robot.contact_geometry[limb], self.terrain.hold(h)
            oMf = pin.SE3(geometry.target_rotation(hold), geometry.target_position(hold))
            bodies = [(g, oMf.act(fMg), slack) for g, fMg, slack in self._rigid_end[limb]]
            found = self._placements[key] = (oMf.translation.tolist(), bodies)
        return found

    def _end_bodies_clash(self, a: tuple[str, int], b: tuple[str, int]) -> bool:
        """Whether limb a on its hold and limb b on its hold put rigid end bodies into each
        other deeper than both bodies' placement slack (cached per pair of placements)."""
        key = (a, b) if a < b else (b, a)
        hit = self._clashes.get(key)
        if hit is not None:
            return hit
        (ca, placed_a), (cb, placed_b) = self._placed_end(*a), self._placed_end(*b)
        if math.dist(ca, cb) > self._end_radius[a[0]] + self._end_radius[b[0]]:
            self._clashes[key] = False  # the two limbs' bounding spheres apart
            return False
        exact = self.robot.collision_model.geometryObjects
        hulls = self.geometry_model.geometryObjects
        hit = False
        for ga, Ma, sa in placed_a:
            for gb, Mb, sb in placed_b:
                if frozenset((ga, gb)) not in self._self_pairs_tested or \
                        math.dist(Ma.translation, Mb.translation) > \
                        self._bounding_radius[ga] + self._bounding_radius[gb]:
                    continue  # not tested, or their bounding spheres apart
                Ta = coal.Transform3s(Ma.rotation, Ma.translation)
                Tb = coal.Transform3s(Mb.rotation, Mb.translation)
                # The exact geometries (a mesh's surface) must intersect; the depth, which a
                # mesh pair does not measure, is the hulls' (EPA), beyond both slacks.
                if not coal.collide(exact[ga].geometry, Ta, exact[gb].geometry, Tb,
                                    self._exact_request, coal.CollisionResult()):
                    continue
                result = coal.CollisionResult()
                coal.collide(hulls[ga].geometry, Ta, hulls[gb].geometry, Tb,
                             self._clash_request, result)
                depths = [-c.penetration_depth for c in result.getContacts()]
                if depths and max(depths) > sa + sb:
                    hit = True
                    break
            if hit:
                break
        self._clashes[key] = hit
        return hit

    def contact_bodies_clash(self, contacts: Mapping[str, int]) -> bool:
        """Whether the stance cannot be taken without a self collision: two surface contacts
        whose soles, lying at the poses their holds impose (rule 1), put the bodies that carry
        them into each other (two feet on overlapping footholds), whatever the rest of the
        robot does. The test: the exact geometries intersect there (what the checker calls a
        collision), and too deeply for any configuration within the contact tolerances to
        separate them: the hulls' penetration depth (EPA; coal does not measure a mesh pair's)
        beyond both bodies' placement slack (:func:`_placement_slack`). The hulls' depth stands
        in for the meshes', so a sole body far from convex could be rejected where a slight
        shift frees it: the search uses this to skip candidate holds, never to judge a plan.
        Point contacts leave their end bodies free to turn and are never rejected here."""
        placed = [(limb, h) for limb, h in contacts.items() if self._rigid_end.get(limb)]
        return any(self._end_bodies_clash(a, b)
                   for i, a in enumerate(placed) for b in placed[i + 1:])

    # ------------------------------------------------------------------ the feature rule
    def _near_feature(self, limb: str, hold: Hold, points: np.ndarray,
                      radius: float = FEATURE_RADIUS) -> np.ndarray:
        """Whether points are within ``radius`` (m) of the limb's feature on ``hold``, both
        where q puts it and where the hold places it."""
        geometry: ContactGeometry = self.robot.contact_geometry[limb]
        M = self._feature_placement(limb)
        R2 = radius ** 2
        if geometry.is_surface:
            corners = self._contact_polygons[limb]
            near = within_polygon((points - M.translation) @ M.rotation, corners, radius)
            if near.any():
                idx = np.flatnonzero(near)
                p_t, R_t = self._sole_target(limb, hold)
                near[idx] = within_polygon((points[idx] - p_t) @ R_t, corners, radius)
            return near
        contact = self._contact_point(limb, hold, M)
        near = np.sum((points - contact) ** 2, axis=1) <= R2
        return near & (np.sum((points - hold.r) ** 2, axis=1) <= R2)

    def _sole_target(self, limb: str, hold: Hold) -> tuple[np.ndarray, np.ndarray]:
        """Where ``hold`` places a surface limb's end frame (rule 1): position and rotation,
        computed once per limb and hold."""
        key = (limb, id(hold))
        target = self._targets.get(key)
        if target is None:
            geometry = self.robot.contact_geometry[limb]
            target = (geometry.target_position(hold), geometry.target_rotation(hold),
                      hold)  # the hold is kept so that its id stays unique
            self._targets[key] = target
        return target[0], target[1]

    def _sphere_verdict(self, limb: str, g: int, M: pin.SE3, b: int,
                        holds: Sequence[Hold]) -> tuple[bool, float, bool] | None:
        """Exact-or-stricter verdict for a sphere against box b, from the point c of the box
        nearest to the sphere's centre (``None`` for a geometry that is not a sphere).

        With the centre at distance e > 0 from the box, every point of the sphere inside the
        box is less than r − e deep and within √(r² − e²) of c (a cap around c when the centre
        is over a face); with the centre inside, less than its depth + r deep and within r of
        it. The sphere passes when that depth is at most SURFACE_TOLERANCE, or at most
        PENETRATION_TOLERANCE with the whole region within FEATURE_RADIUS of an active feature.
        Otherwise it fails, even when only part of the region lies outside the features: the
        planner may be stricter than the rule, never laxer. (Samples 5 mm apart can miss the
        cap of a 5 mm sphere entirely.) Returns (passes, depth bound m, near a feature)."""
        radius = self._sphere_radius.get(g)
        if radius is None:
            return None
        R = self._box_rotation[b]
        local = ((M.translation - self._box_centre[b]) @ R).tolist()
        half = self._box_half_list[b]
        nearest = [min(max(v, -h), h) for v, h in zip(local, half, strict=True)]
        e = math.dist(local, nearest)
        if e > 0.0:
            depth = radius - e
            if depth <= SURFACE_TOLERANCE:
                return True, max(depth, 0.0), True
            spread = math.sqrt(max(radius * radius - e * e, 0.0))
            centre = self._box_centre[b] + R @ np.array(nearest)
        else:
            depth = min(h - abs(v) for v, h in zip(local, half, strict=True)) + radius
            spread = radius
            centre = M.translation
        # Within the feature radius less the half-diagonal of verify's cells (it judges a
        # cell by its centre): what passes here passes there (FEATURE_LOCATION_RESOLUTION).
        reach = FEATURE_RADIUS - 0.5 * math.sqrt(3.0) * FEATURE_LOCATION_RESOLUTION
        near = spread < reach and any(
            self._point_near_feature(limb, hold, centre, reach - spread) for hold in holds)
        return near and depth <= PENETRATION_TOLERANCE, depth, near

    def _feature_placement(self, limb: str) -> pin.SE3:
        """The limb's end frame at the last query's kinematics."""
        frame = self.robot.model.frames[self._frames[limb]]
        return self._data.oMi[frame.parentJoint] * frame.placement

    def _contact_point(self, limb: str, hold: Hold, M: pin.SE3) -> np.ndarray:
        """Where a point contact's foot sphere meets ``hold`` with its end frame at M."""
        nu = self._normals.get(hold.normal)
        if nu is None:
            nu = self._normals[hold.normal] = hold.nu
        return (M.rotation @ self._contact_centre[limb] + M.translation
                - self.robot.contact_geometry[limb].radius * nu)

    def _point_near_feature(self, limb: str, hold: Hold, point: np.ndarray,
                            radius: float) -> bool:
        """:meth:`_near_feature` for one point (a point contact in scalar arithmetic)."""
        if self.robot.contact_geometry[limb].is_surface:
            return bool(self._near_feature(limb, hold, point[None, :], radius)[0])
        contact = self._contact_point(limb, hold, self._feature_placement(limb))
        p = point.tolist()
        return (math.dist(p, contact.tolist()) <= radius
                and math.dist(p, hold.position) <= radius)

    def _pair_violation(self, k: int, features: ActiveFeatures) -> FeatureViolation | None:
        """The feature rule on feature pair k (one end-body geometry, one box), at the
        configuration of the last collision query."""
        limb, g, b = self._feature_of_pair[k]  # type: ignore[misc]
        gm = self.geometry_model
        M = self.geometry_data.oMg[g]
        verdict = self._sphere_verdict(limb, g, M, b, features[limb])
        if verdict is not None:
            passes, sphere_depth, near = verdict
            return None if passes else FeatureViolation(
                gm.geometryObjects[g].name, self._box_names[b], sphere_depth, near)
        return self._exact_feature_violation(limb, g, b, M, features[limb])

    def _cell_touches(self, shape, tf: coal.Transform3s, b: int, lo: np.ndarray,
                      hi: np.ndarray, request: coal.CollisionRequest | None = None,
                      result: coal.CollisionResult | None = None) -> bool:
        """Whether ``shape`` (placed by ``tf``) touches the cell [lo, hi] of box b's frame
        (coal's contacts, if ``request`` asks for them, in ``result``)."""
        if np.any(hi < lo):
            return False  # clipped away
        size = np.maximum(hi - lo, CELL_FLOOR)  # a flat geometry's bound has no thickness
        R = self._box_rotation[b]
        centre = self._box_centre[b] + R @ (0.5 * (lo + hi))
        return coal.collide(shape, tf, coal.Box(float(size[0]), float(size[1]), float(size[2])),
                            coal.Transform3s(R, centre), request or self._exact_request,
                            coal.CollisionResult() if result is None else result) > 0

    def _cell_test(self, limb: str, holds: Sequence[Hold], b: int, radius: float
                   ) -> Callable[[np.ndarray, np.ndarray], bool]:
        """Whether a cell [a, z] of box b's frame lies wholly within ``radius`` (m) of the
        limb's feature on one of ``holds``, as a function of (a, z). A point feature (its
        contact point where q puts it and the hold, both within the radius,
        :meth:`_near_feature`) in scalar arithmetic in the box's frame: the corner farthest
        from a point is, per axis, the farther of the cell's two faces. A surface feature by
        the cell's 8 corners (:func:`all_within_polygon`), both in the sole's frame where q
        puts it and in the frame one of the holds places it in: the distance to a convex
        polygon is convex, so its largest value over the cell is at a corner."""
        R, c = self._box_rotation[b], self._box_centre[b]
        M = self._feature_placement(limb)
        if self.robot.contact_geometry[limb].is_surface:
            # Box-frame points to each frame the sole is judged in (where q puts it, where
            # each hold places it): local = box_point @ rotation + offset.
            polygon = self._contact_polygons[limb]
            frames = [((c - M.translation) @ M.rotation, R.T @ M.rotation)]
            frames += [((c - p_t) @ R_t, R.T @ R_t)
                       for p_t, R_t in (self._sole_target(limb, hold) for hold in holds)]
            placed, targets = frames[0], frames[1:]

            def near_sole(a: np.ndarray, z: np.ndarray) -> bool:
                corners = a + _CELL_CORNERS * (z - a)
                return all_within_polygon(corners @ placed[1] + placed[0], polygon, radius) \
                    and any(all_within_polygon(corners @ rot + offset, polygon, radius)
                            for offset, rot in targets)
            return near_sole
        features = [(((self._contact_point(limb, hold, M) - c) @ R).tolist(),
                     ((hold.r - c) @ R).tolist()) for hold in holds]
        r2 = radius * radius

        def near(a: np.ndarray, z: np.ndarray) -> bool:
            al, zl = a.tolist(), z.tolist()
            return any(_farthest_squared(p, al, zl) <= r2 and _farthest_squared(h, al, zl) <= r2
                       for p, h in features)
        return near

    def _exact_feature_violation(self, limb: str, g: int, b: int, M: pin.SE3,
                                 holds: Sequence[Hold]) -> FeatureViolation | None:
        """Rule 2 on the exact geometry g (an active limb's end body) against box b: a point
        is deeper than t in the box exactly when it lies in the box shrunk by t, so coal's
        narrow phase against the shrunk box (from g's placed bounding box inwards) says
        whether any part is deeper than SURFACE_TOLERANCE, or PENETRATION_TOLERANCE (a
        violation); where a part is deep is found by halving the shrunk box into cells: a cell
        g does not touch holds none of it, one wholly within the feature radius (less the
        rule's FEATURE_LOCATION_RESOLUTION half-diagonal, so that ``verify``'s judgement by
        cell centres passes whatever this passes) of the limb's feature on one of ``holds``
        is allowed, and a touched cell at that resolution that is not is a violation.
        Surface samples (the former test) let a box edge cross a cylinder between them: a
        climber tibia 1.3 mm into a ledge passed (docs/NOTES.md, session 23)."""
        shape, local_corners = self._feature_shape[g]
        R, c, h = self._box_rotation[b], self._box_centre[b], self._box_half[b]
        if np.any(h <= SURFACE_TOLERANCE):
            return None
        tf = coal.Transform3s(M.rotation, M.translation)
        local = (local_corners @ M.rotation.T + M.translation - c) @ R
        lo = np.maximum(local.min(axis=0), -(h - SURFACE_TOLERANCE))
        hi = np.minimum(local.max(axis=0), h - SURFACE_TOLERANCE)
        witnesses = coal.CollisionResult()
        if not self._cell_touches(shape, tf, b, lo, hi, self._witness_request, witnesses):
            return None
        name = self.geometry_model.geometryObjects[g].name
        if np.all(h > PENETRATION_TOLERANCE) and self._cell_touches(
                shape, tf, b, np.maximum(lo, -(h - PENETRATION_TOLERANCE)),
                np.minimum(hi, h - PENETRATION_TOLERANCE)):
            return FeatureViolation(name, self._box_names[b], PENETRATION_TOLERANCE, True)
        # Witnesses: coal's points on g of its contacts with the shrunk box (clipped to g's
        # bound). One inside it and not within FEATURE_RADIUS of a feature breaks the rule.
        points = np.array([contact.getNearestPoint1() for contact in witnesses.getContacts()])
        if len(points):
            inside = points[np.all(np.abs((points - c) @ R) <= h - SURFACE_TOLERANCE, axis=1)]
            if len(inside):
                held = np.zeros(len(inside), dtype=bool)
                for hold in holds:
                    held |= self._near_feature(limb, hold, inside, FEATURE_RADIUS)
                if not held.all():
                    return FeatureViolation(name, self._box_names[b], SURFACE_TOLERANCE, False)
        radius = FEATURE_RADIUS - 0.5 * math.sqrt(3.0) * FEATURE_LOCATION_RESOLUTION
        near = self._cell_test(limb, holds, b, radius)
        near_first = not self.robot.contact_geometry[limb].is_surface
        stack = [(lo, hi)]
        cells = 0
        while stack:
            a, z = stack.pop()
            cells += 1
            if cells > FEATURE_CELL_LIMIT:
                return FeatureViolation(name, self._box_names[b], SURFACE_TOLERANCE, False)
            # A cell wholly near a feature passes whether g touches it or not, and one g does
            # not touch passes: the cheaper test first (the scalar one for a point feature;
            # coal's for a sole, whose corner test costs 2-5 times coal's on TALOS's feet).
            if near_first:
                if near(a, z) or not self._cell_touches(shape, tf, b, a, z):
                    continue
            elif not self._cell_touches(shape, tf, b, a, z) or near(a, z):
                continue
            size = z - a
            axis = int(np.argmax(size))
            if size[axis] <= FEATURE_LOCATION_RESOLUTION:
                return FeatureViolation(name, self._box_names[b], SURFACE_TOLERANCE, False)
            split = a[axis] + 0.5 * size[axis]
            z1, a2 = z.copy(), a.copy()
            z1[axis] = a2[axis] = split
            stack += [(a2, z), (a, z1)]
        return None

    def feature_violations(self, features: ActiveFeatures, first_only: bool = False
                           ) -> list[FeatureViolation]:
        """Points of the active limbs' end bodies inside the terrain against the rule, at the
        configuration of the last collision query (every feature pair coal reports)."""
        out: list[FeatureViolation] = []
        self._activate(frozenset(features))
        gm, gd = self.geometry_model, self.geometry_data
        for limb in features:
            for k in self._limb_pairs[limb]:
                if pin.computeCollision(gm, gd, k):
                    violation = self._pair_violation(k, features)
                    if violation is not None:
                        out.append(violation)
                        if first_only:
                            return out
        return out

    # ------------------------------------------------------------------ queries
    @property
    def data(self) -> pin.Data:
        """The Pinocchio data whose kinematics place the geometries (see
        :meth:`in_collision_at_kinematics`)."""
        return self._data

    def in_collision(self, q: np.ndarray, features: ActiveFeatures | None = None) -> bool:
        """Whether q breaks the rule: a collision outside the active features (``features``:
        limb → holds, see :data:`ActiveFeatures`; none: no geometry may touch)."""
        features = self._prepare(q, features)
        _update_placements(self._model, self._data, self._robot_gm, self.geometry_data, q)
        self.broadphase.update(False)
        return self._broad_phase_hit() and self._confirmed(features)

    def in_collision_at_kinematics(self, q: np.ndarray,
                                   features: ActiveFeatures | None = None) -> bool:
        """:meth:`in_collision` at q whose forward kinematics are already in :attr:`data`
        (``pin.centerOfMass(model, checker.data, q, False)`` computes them, say): the joint
        placements are not computed again, only the geometries' from them."""
        features = self._prepare(q, features)
        _update_placements(self._model, self._data, self._robot_gm, self.geometry_data)
        self.broadphase.update(False)
        return self._broad_phase_hit() and self._confirmed(features)

    def _prepare(self, q: np.ndarray, features: ActiveFeatures | None) -> ActiveFeatures:
        """Before a query at q: the features' limbs activated (compared by their keys, no set
        built when they are unchanged), the terrain culled, the query counted."""
        features = features or {}
        if features.keys() != self._active:
            self._activate(frozenset(features))
        self._cull(q)
        self.checks += 1
        return features

    def _exact_pair_collides(self, k: int) -> bool:
        """Whether pair k's exact geometries collide where the last query placed them."""
        pair = self.geometry_model.collisionPairs[k]
        oMg = self.geometry_data.oMg
        a, b = pair.first, pair.second
        Ma, Mb = oMg[a], oMg[b]
        result = coal.CollisionResult()
        return coal.collide(self._exact_geometry[a], coal.Transform3s(Ma.rotation, Ma.translation),
                            self._exact_geometry[b], coal.Transform3s(Mb.rotation, Mb.translation),
                            self._exact_request, result) > 0

    def _confirmed(self, features: ActiveFeatures) -> bool:
        """After the broad phase found a pair: whether the rule is broken once each reported
        pair is judged by its own test. A feature pair goes to the feature rule, a hull pair to
        its exact geometries; a pair that passes is set aside and the broad phase asked again,
        at the same placements."""
        gd = self.geometry_data
        set_aside: list[int] = []
        try:
            while True:
                k = self._first_hit.collisionPairIndex
                if self._feature_on[k]:
                    if self._pair_violation(k, features) is not None:
                        return True
                else:
                    self.hull_confirmations += 1
                    if self._exact_pair_collides(k):
                        return True
                    self.hull_false_hits += 1
                gd.deactivateCollisionPair(k)
                set_aside.append(k)
                if not self._broad_phase_hit():
                    return False
        finally:
            for k in set_aside:
                gd.activateCollisionPair(k)

    def colliding_pairs(self, q: np.ndarray, features: ActiveFeatures | None = None
                        ) -> list[tuple[str, str]]:
        """Names of the geometry pairs breaking the rule at q (for messages and tests), each
        once (a box cut in pieces is named once)."""
        features = features or {}
        self._activate(frozenset(features))
        pin.computeCollisions(self.robot.model, self._data, self.geometry_model,
                              self.geometry_data, q, False)
        out = []
        gm = self.geometry_model
        for k, res in enumerate(self.geometry_data.collisionResults):
            if not (res.isCollision() and self.geometry_data.activeCollisionPairs[k]):
                continue
            if self._feature_on[k]:
                violation = self._pair_violation(k, features)
                if violation is not None:
                    out.append((violation.geometry, f"terrain_{violation.terrain}"))
            elif self._exact_pair_collides(k):
                p = gm.collisionPairs[k]
                out.append(tuple(gm.geometryObjects[g].name.removesuffix(EXACT_SUFFIX)
                                 for g in (p.first, p.second)))
        return list(dict.fromkeys(out))


def _farthest_squared(p: list[float], a: list[float], z: list[float]) -> float:
    """Squared distance (m²) from point p to the farthest corner of the cell [a, z]."""
    return sum(max((pi - ai) ** 2, (pi - zi) ** 2) for pi, ai, zi in zip(p, a, z, strict=True))


def _placement_slack(reach: float) -> float:
    """How far (m) a point ``reach`` (m) from a surface contact's end frame can be from where the
    hold's pose puts it while the contact holds (rule 1): the frame within CONTACT_TOLERANCE of
    its place and turned by at most SOLE_TILT_TOLERANCE (the planner's closure is tighter)."""
    return CONTACT_TOLERANCE + reach * SOLE_TILT_TOLERANCE


def stance_features(terrain: Terrain, contacts: Mapping[str, int]) -> dict[str, list[Hold]]:
    """The active features of a stance: each contact limb at its hold."""
    return {limb: [terrain.hold(h)] for limb, h in contacts.items()}
