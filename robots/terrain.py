"""Terrain: holds (frictional contacts with a heading and an optional flat patch) and obstacle
boxes, with seeded generators.

A hold is where an end-effector can be placed: position, outward normal, friction coefficient,
optional maximum normal force; a *surface* contact (a sole) on it also takes its heading
(``yaw``, :func:`robots.physical_rules.hold_frame`) and must lie inside its ``patch`` (a convex
polygon in the hold's plane) when it has one. Obstacles are boxes (a plane is a large thin
box), used for robot–terrain collision checks. Every generator places its holds on the surface
of its boxes: a foot sphere resting on a hold (centre ``hold + r · normal``) touches the
terrain there and is not inside it (``tests/robots/test_terrain.py`` checks it).
"""

from __future__ import annotations

import inspect
import math
import numbers
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from equilibrium import Contact

from .exceptions import TerrainError, UnknownHold
from .physical_rules import CONTACT_TOLERANCE, hold_frame

PATCH_TOLERANCE: float = 1e-6
"""Slack (m) of a patch's validation: each point may lie this far off the hold's plane, a
vertex this far on the wrong side of an edge's line (convexity), and the hold's position this
far outside the polygon."""

LEDGE_EMBEDDING: float = 0.01
"""Depth (m) to which a climbing-wall ledge box reaches into the wall box (so that no ledge
floats in front of the wall)."""

LEDGE_MAX_DEPTH: float = 0.08
"""Largest extent (m) of a ledge box below its top face; ledges nearly parallel to the wall's
normal reach the wall with a longer top face instead."""

LEDGE_MIN_DEPTH: float = 0.02
"""Smallest extent (m) of a ledge box below its top face."""

_ROUND_OFF: float = 1e-9
"""Slack (m, or dimensionless for ratios) against floating-point round-off in grid counts and
near-parallel directions."""

STAIR_PATCH_INSET: float = 0.01
"""Distance (m) by which a tread's patch keeps inside the tread: from its nose, from the next
riser and from the stairs' sides."""


def _plane_coordinates(points: np.ndarray, origin: np.ndarray, normal: np.ndarray) -> np.ndarray:
    """Coordinates (k×2, m) of world points projected on the plane through ``origin`` with
    ``normal``, along the x and y axes of ``hold_frame(normal)``."""
    return (points - origin) @ hold_frame(normal)[:, :2]


def _edge_offsets(polygon: np.ndarray, points: np.ndarray) -> np.ndarray:
    """Signed distances (m, m×k) of 2-D ``points`` to the left of each edge of ``polygon``."""
    edges = np.roll(polygon, -1, axis=0) - polygon
    lengths = np.linalg.norm(edges, axis=1)
    rel = points[None, :, :] - polygon[:, None, :]
    cross = edges[:, None, 0] * rel[:, :, 1] - edges[:, None, 1] * rel[:, :, 0]
    return cross / lengths[:, None]


def _validated_patch(patch, position: np.ndarray, normal: np.ndarray,
                     name: str) -> tuple[tuple[float, float, float], ...]:
    who = f"hold {name!r}" if name else "hold"

    def bad(why: str) -> TerrainError:
        return TerrainError(f"{who}: patch {why}", field="patch", value=patch)

    try:
        arr = np.asarray(patch, dtype=float)
    except (TypeError, ValueError):
        raise bad(f"must be a list of points [x, y, z] (m), got {patch!r}") from None
    if arr.ndim != 2 or arr.shape[1] != 3 or arr.shape[0] < 3:
        raise bad(f"must be at least 3 points [x, y, z] (m), got {patch!r}")
    if not np.all(np.isfinite(arr)):
        raise bad(f"must have finite coordinates, got {patch!r}")
    off = (arr - position) @ normal
    k = int(np.argmax(np.abs(off)))
    if abs(off[k]) > PATCH_TOLERANCE:
        raise bad(f"is not planar: point {k} {arr[k].tolist()} is {off[k]:.3g} m off the hold's "
                  f"plane (through its position with its normal; at most {PATCH_TOLERANCE} m)")
    uv = _plane_coordinates(arr, position, normal)
    gaps = np.linalg.norm(uv[:, None, :] - uv[None, :, :], axis=2)
    gaps[np.diag_indices(len(uv))] = np.inf
    if np.min(gaps) <= PATCH_TOLERANCE:
        i, j = np.unravel_index(int(np.argmin(gaps)), gaps.shape)
        raise bad(f"has two coincident points ({min(i, j)} and {max(i, j)})")
    nxt = np.roll(uv, -1, axis=0)
    area = 0.5 * float(np.sum(uv[:, 0] * nxt[:, 1] - uv[:, 1] * nxt[:, 0]))
    if area <= 0.0:
        raise bad("is clockwise (or has no area) seen from the hold's normal: list its points "
                  "counter-clockwise about the normal")
    offsets = _edge_offsets(uv, uv)
    if np.min(offsets) < -PATCH_TOLERANCE:
        e, v = (int(i) for i in np.unravel_index(int(np.argmin(offsets)), offsets.shape))
        raise bad(f"is not convex: point {v} lies {-offsets[e, v]:.3g} m right of edge "
                  f"{e}->{(e + 1) % len(uv)}")
    inside = _edge_offsets(uv, np.zeros((1, 2)))
    if np.min(inside) < -PATCH_TOLERANCE:
        raise bad(f"does not contain the hold's position {position.tolist()} (it lies "
                  f"{-float(np.min(inside)):.3g} m outside)")
    return tuple((float(p[0]), float(p[1]), float(p[2])) for p in arr)


@dataclass(frozen=True)
class Hold:
    """A place for an end-effector: a frictional point contact (see :class:`equilibrium.Contact`),
    with a heading and an optional patch for surface contacts (soles).

    Attributes:
        position: m, world frame.
        normal: outward unit normal (normalised on input).
        friction: Coulomb coefficient μ ≥ 0.
        max_normal_force: N, or ``None`` for unlimited.
        name: optional label.
        yaw: rad, finite: the heading a surface contact takes on this hold; its frame is
            :func:`robots.physical_rules.hold_frame` ``(normal, yaw)`` (:meth:`frame`).
        patch: ``None``, or the flat region a sole must lie in: at least 3 world points (m),
            in the plane through ``position`` with ``normal`` (within :data:`PATCH_TOLERANCE`),
            forming a convex polygon listed counter-clockwise seen from the normal's side, that
            contains ``position``. Stored as a tuple of 3-tuples. Violations raise
            :class:`robots.exceptions.TerrainError` (``field="patch"``).
    """

    position: tuple[float, float, float]
    normal: tuple[float, float, float]
    friction: float
    max_normal_force: float | None = None
    name: str = ""
    yaw: float = 0.0
    patch: tuple[tuple[float, float, float], ...] | None = None

    def __post_init__(self) -> None:
        c = self.contact()  # validates (finite, non-zero normal, μ ≥ 0, ...)
        object.__setattr__(self, "position", c.position)
        object.__setattr__(self, "normal", c.normal)
        object.__setattr__(self, "friction", c.friction)
        object.__setattr__(self, "max_normal_force", c.max_normal_force)
        try:
            yaw = float(self.yaw)
        except (TypeError, ValueError):
            yaw = math.nan
        if isinstance(self.yaw, bool) or not math.isfinite(yaw):
            raise TerrainError(f"hold {self.name!r}: yaw must be a finite number (rad), got "
                               f"{self.yaw!r}", field="yaw", value=self.yaw)
        object.__setattr__(self, "yaw", yaw)
        if self.patch is not None:
            object.__setattr__(self, "patch", _validated_patch(
                self.patch, np.array(c.position), np.array(c.normal), self.name))

    def contact(self) -> Contact:
        """The equilibrium model's contact at this hold."""
        return Contact(tuple(self.position), tuple(self.normal), self.friction,  # type: ignore[arg-type]
                       self.max_normal_force)

    @property
    def r(self) -> np.ndarray:
        """Position as an array (m)."""
        return np.array(self.position)

    @property
    def nu(self) -> np.ndarray:
        """Normal as an array."""
        return np.array(self.normal)

    def frame(self) -> np.ndarray:
        """Orientation (3×3, columns x y z; z the normal) a surface contact takes on this hold:
        :func:`robots.physical_rules.hold_frame` ``(normal, yaw)``."""
        return hold_frame(self.normal, self.yaw)

    def patch_contains(self, points, tolerance: float = CONTACT_TOLERANCE) -> np.ndarray:
        """Whether world points (k×3, or one point of 3, m), projected on the hold's plane, lie
        inside the patch or at most ``tolerance`` (m) outside it.

        Returns:
            A boolean array of length k, all True when the hold has no patch.
        """
        pts = np.asarray(points, dtype=float)
        if pts.ndim == 1:
            pts = pts.reshape(1, -1)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise TerrainError(f"points must be k×3 (m), got shape {pts.shape}", field="points",
                               value=points)
        if self.patch is None:
            return np.ones(len(pts), dtype=bool)
        origin, normal = self.r, self.nu
        polygon = _plane_coordinates(np.array(self.patch), origin, normal)
        offsets = _edge_offsets(polygon, _plane_coordinates(pts, origin, normal))
        return np.all(offsets >= -float(tolerance), axis=0)

    def to_dict(self) -> dict:
        """Plain-data form (plan and scenario files); ``yaw`` and ``patch`` only when set."""
        out = {"position": list(self.position), "normal": list(self.normal),
               "friction": self.friction, "max_normal_force": self.max_normal_force}
        if self.yaw != 0.0:
            out["yaw"] = self.yaw
        if self.patch is not None:
            out["patch"] = [list(p) for p in self.patch]
        return out


@dataclass(frozen=True)
class Box:
    """A box obstacle: centre (m), full size (m) along its axes, rotation vector (rad)."""

    center: tuple[float, float, float]
    size: tuple[float, float, float]
    rotation: tuple[float, float, float] = (0.0, 0.0, 0.0)
    name: str = "box"

    def __post_init__(self) -> None:
        for label, v in (("center", self.center), ("size", self.size),
                         ("rotation", self.rotation)):
            try:
                arr = np.asarray(v, dtype=float)
            except (TypeError, ValueError):
                arr = np.full(1, np.nan)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise TerrainError(f"box {label} must be 3 finite numbers, got {v!r}",
                                   field=label, value=v)
        if min(self.size) <= 0:
            raise TerrainError(f"box size must be positive, got {self.size!r}", field="size",
                               value=self.size)
        object.__setattr__(self, "center", tuple(float(c) for c in self.center))
        object.__setattr__(self, "size", tuple(float(c) for c in self.size))
        object.__setattr__(self, "rotation", tuple(float(c) for c in self.rotation))

    def rotation_matrix(self) -> np.ndarray:
        """The box's orientation."""
        import pinocchio as pin

        return pin.exp3(np.array(self.rotation))

    def to_dict(self) -> dict:
        """Plain-data form."""
        return {"center": list(self.center), "size": list(self.size),
                "rotation": list(self.rotation), "name": self.name}


@dataclass(frozen=True)
class Terrain:
    """Holds and obstacles."""

    holds: tuple[Hold, ...]
    boxes: tuple[Box, ...] = field(default_factory=tuple)

    def hold(self, index: int) -> Hold:
        """Hold ``index`` (:class:`UnknownHold` if out of range)."""
        if isinstance(index, bool) or not isinstance(index, (int, np.integer)) \
                or not 0 <= index < len(self.holds):
            raise UnknownHold(index, len(self.holds))
        return self.holds[int(index)]

    def to_dict(self) -> dict:
        """Plain-data form."""
        return {"holds": [h.to_dict() for h in self.holds],
                "boxes": [b.to_dict() for b in self.boxes]}


def _xyz(v) -> tuple[float, float, float]:
    return (float(v[0]), float(v[1]), float(v[2]))


def _unit(v) -> tuple[float, float, float]:
    v = np.asarray(v, dtype=float)
    v = v / np.linalg.norm(v)
    return (float(v[0]), float(v[1]), float(v[2]))


def _tilt(normal: np.ndarray, angle: float, azimuth: float) -> np.ndarray:
    """``normal`` tilted by ``angle`` towards ``azimuth`` in its tangent plane."""
    axis = np.array([1.0, 0.0, 0.0]) if abs(normal[0]) < 0.9 else np.array([0.0, 1.0, 0.0])
    t1 = np.cross(normal, axis)
    t1 /= np.linalg.norm(t1)
    t2 = np.cross(normal, t1)
    return normal * math.cos(angle) + math.sin(angle) * (math.cos(azimuth) * t1
                                                         + math.sin(azimuth) * t2)


def _rotation_vector(rotation: np.ndarray) -> tuple[float, float, float]:
    import pinocchio as pin

    r = pin.log3(np.asarray(rotation, dtype=float))
    return (float(r[0]), float(r[1]), float(r[2]))


def _ledge(hold: np.ndarray, normal: np.ndarray, wall_normal: np.ndarray, protrusion: float,
           size: float, name: str) -> Box:
    """The box of a climbing-wall ledge: its top face (``size`` wide) lies in the hold's plane
    with the hold at its centre, and the box reaches :data:`LEDGE_EMBEDDING` into the wall
    (whose face is ``protrusion`` behind the hold along ``wall_normal``).

    The box's frame is ``hold_frame(normal, yaw)`` with x along the face's steepest descent
    towards the wall. Its depth below the face is what reaches the wall, at most
    :data:`LEDGE_MAX_DEPTH`; beyond that the face is lengthened along x instead.
    """
    cos_phi = float(normal @ wall_normal)
    towards = -(wall_normal - cos_phi * normal)  # in the face's plane, towards the wall
    sin_phi = float(np.linalg.norm(towards))
    frame0 = hold_frame(normal)
    yaw = 0.0 if sin_phi < _ROUND_OFF else math.atan2(float(towards @ frame0[:, 1]),
                                                 float(towards @ frame0[:, 0]))
    frame = hold_frame(normal, yaw)
    half = size / 2
    # The wall-normal coordinate of the box's deepest corner, protrusion − half_x·sin φ −
    # depth·cos φ, must be −LEDGE_EMBEDDING.
    reach = protrusion + LEDGE_EMBEDDING
    depth = (reach - half * sin_phi) / cos_phi if cos_phi > 0 else math.inf
    half_x = half
    if depth > LEDGE_MAX_DEPTH:
        depth = LEDGE_MAX_DEPTH
        half_x = max(half, (reach - depth * max(cos_phi, 0.0)) / sin_phi)
    depth = max(depth, LEDGE_MIN_DEPTH)
    centre = hold - (depth / 2) * normal
    return Box(tuple(centre), (2 * half_x, size, depth), _rotation_vector(frame), name=name)


def _number(value: object) -> bool:
    return isinstance(value, numbers.Real) and not isinstance(value, (bool, np.bool_)) \
        and math.isfinite(value)


def _check_lengths(**lengths: object) -> None:
    """Each option a finite number > 0 (m), else a :class:`TerrainError` naming it."""
    for label, value in lengths.items():
        if not (_number(value) and value > 0):  # type: ignore[operator]
            raise TerrainError(f"{label} must be a number > 0 (m), got {value!r}",
                               field=label, value=value)


def _check_between(label: str, value: object, low: float, high: float, unit: str,
                   closed: bool = True) -> None:
    """The option a finite number in [low, high] (``closed``) or (low, high), else a
    :class:`TerrainError` naming it."""
    inside = _number(value) and ((low <= value <= high) if closed  # type: ignore[operator]
                                 else (low < value < high))  # type: ignore[operator]
    if not inside:
        bounds = f"[{low:g}, {high:g}]" if closed else f"({low:g}, {high:g})"
        raise TerrainError(f"{label} must be a number in {bounds} ({unit}), got {value!r}",
                           field=label, value=value)


def _check_range(label: str, value: object, low: float, high: float, unit: str) -> None:
    """The option a pair [lo, hi] with low ≤ lo ≤ hi ≤ high (a uniform draw's bounds), else a
    :class:`TerrainError` naming it."""
    ok = isinstance(value, (tuple, list, np.ndarray)) and len(value) == 2 \
        and all(map(_number, value)) and low <= value[0] <= value[1] <= high
    if not ok:
        raise TerrainError(f"{label} must be [lo, hi] with {low:g} ≤ lo ≤ hi ≤ {high:g} "
                           f"({unit}), got {value!r}", field=label, value=value)


def climbing_wall(seed: int = 0, *, width: float = 1.2, height: float = 3.0,
                  steepness_deg: float = 80.0, spacing: float = 0.25,
                  ledge_deg: tuple[float, float] = (45.0, 80.0),
                  friction: tuple[float, float] = (0.8, 1.1), jitter: float = 0.05,
                  ledge_protrusion: float = 0.04, ledge_size: float = 0.06) -> Terrain:
    """A near-vertical wall facing +x (leaning back by 90° − steepness) with a grid of ledges.

    Each hold is on a small ledge: its normal is the wall's, tilted upwards by a random angle
    in ``ledge_deg`` (and sideways up to 10°); friction uniform in ``friction``. Holds are on a
    jittered grid of ``spacing`` over the wall, from 0.2 m up to ``height``, ``ledge_protrusion``
    (m) in front of the wall's face. Each ledge is a box (``ledge_{i}_{j}``) whose top face,
    ``ledge_size`` (m) wide, lies in its hold's plane with the hold at its centre, and which
    reaches back into the wall (:func:`_ledge`): a foot sphere resting on a hold touches its
    ledge only.
    """
    if not (math.isfinite(ledge_protrusion) and ledge_protrusion >= 0):
        raise TerrainError(f"ledge_protrusion must be ≥ 0 (m), got {ledge_protrusion!r}",
                           field="ledge_protrusion", value=ledge_protrusion)
    if not (math.isfinite(ledge_size) and ledge_size > 0):
        raise TerrainError(f"ledge_size must be > 0 (m), got {ledge_size!r}",
                           field="ledge_size", value=ledge_size)
    _check_lengths(width=width, height=height, spacing=spacing)
    _check_between("steepness_deg", steepness_deg, 0.0, 180.0, "degrees", closed=False)
    _check_range("ledge_deg", ledge_deg, 0.0, 90.0, "degrees")
    _check_range("friction", friction, 0.0, math.inf, "Coulomb coefficients")
    _check_between("jitter", jitter, 0.0, 0.5 * spacing, "m, at most half the spacing")
    rng = np.random.default_rng(seed)
    lean = math.radians(90.0 - steepness_deg)
    wall_n = np.array([math.cos(lean), 0.0, math.sin(lean)])  # outward, tilted up
    up = np.array([-math.sin(lean), 0.0, math.cos(lean)])  # along the wall, upwards
    side = np.array([0.0, 1.0, 0.0])
    holds = []
    ledges = []
    rows = int(height / spacing)
    cols = int(width / spacing) + 1
    for i in range(rows):
        for j in range(cols):
            s = 0.2 + i * spacing + rng.uniform(-jitter, jitter)
            w = -width / 2 + j * spacing + rng.uniform(-jitter, jitter)
            pos = s * up + w * side + ledge_protrusion * wall_n
            ledge = math.radians(rng.uniform(*ledge_deg))
            n = wall_n * math.cos(ledge) + up * math.sin(ledge)
            n = _tilt(n, math.radians(rng.uniform(0, 10)), rng.uniform(0, 2 * math.pi))
            hold = Hold(tuple(pos), _unit(n), float(rng.uniform(*friction)), name=f"h{i}_{j}")
            holds.append(hold)
            ledges.append(_ledge(hold.r, hold.nu, wall_n, ledge_protrusion, ledge_size,
                                 f"ledge_{i}_{j}"))
    thickness = 0.1
    centre = (height / 2) * up - (thickness / 2) * wall_n
    box = Box(tuple(centre), (thickness, width + 1.0, height + 1.0),
              (0.0, -lean, 0.0), name="wall")
    ground = Box((0.5, 0.0, -0.05), (3.0, 3.0, 0.1), name="ground")
    return Terrain(tuple(holds), (box, ground, *ledges))


def rough_slope(seed: int = 0, *, slope_deg: float = 25.0, length: float = 3.0,
                width: float = 1.2, spacing: float = 0.2, roughness_deg: float = 10.0,
                friction: tuple[float, float] = (0.6, 0.9), bumps: float = 0.03) -> Terrain:
    """A slope rising along +x by ``slope_deg`` with footholds on a jittered grid.

    Normals lean up to ``roughness_deg`` away from the slope's; heights vary by ``bumps``.
    """
    _check_lengths(length=length, width=width, spacing=spacing)
    _check_between("slope_deg", slope_deg, -90.0, 90.0, "degrees", closed=False)
    _check_between("roughness_deg", roughness_deg, 0.0, 90.0, "degrees")
    _check_range("friction", friction, 0.0, math.inf, "Coulomb coefficients")
    _check_between("bumps", bumps, 0.0, math.inf, "m")
    rng = np.random.default_rng(seed)
    a = math.radians(slope_deg)
    n0 = np.array([-math.sin(a), 0.0, math.cos(a)])
    holds = []
    for i in range(int(length / spacing) + 1):
        for j in range(int(width / spacing) + 1):
            x = -0.6 + i * spacing + rng.uniform(-0.04, 0.04)
            y = -width / 2 + j * spacing + rng.uniform(-0.04, 0.04)
            z = math.tan(a) * x + rng.uniform(-bumps, bumps)
            n = _tilt(n0, math.radians(rng.uniform(0, roughness_deg)), rng.uniform(0, 2 * math.pi))
            holds.append(Hold((x, y, z), _unit(n), float(rng.uniform(*friction)),
                              name=f"f{i}_{j}"))
    thick = 0.2
    centre = np.array([length / 2 - 0.6, 0.0, math.tan(a) * (length / 2 - 0.6)]) - (
        thick / 2 + bumps + 0.02) * n0
    box = Box(tuple(centre), (length / math.cos(a) + 1.0, width + 1.0, thick), (0.0, -a, 0.0),
              name="slope")
    return Terrain(tuple(holds), (box,))


def chimney(seed: int = 0, *, gap: float = 0.7, height: float = 2.5, spacing: float = 0.25,
            friction: tuple[float, float] = (0.8, 1.1)) -> Terrain:
    """Two facing vertical walls at x = ±gap/2 with holds on both (normals towards the gap)."""
    _check_lengths(gap=gap, height=height, spacing=spacing)
    _check_range("friction", friction, 0.0, math.inf, "Coulomb coefficients")
    rng = np.random.default_rng(seed)
    holds = []
    for sign, label in ((-1.0, "L"), (1.0, "R")):
        n_wall = np.array([-sign, 0.0, 0.0])
        for i in range(int(height / spacing)):
            for j in range(3):
                pos = (sign * gap / 2, -0.25 + 0.25 * j + rng.uniform(-0.03, 0.03),
                       0.2 + i * spacing + rng.uniform(-0.04, 0.04))
                n = _tilt(n_wall, math.radians(rng.uniform(0, 15)), rng.uniform(0, 2 * math.pi))
                holds.append(Hold(pos, _unit(n), float(rng.uniform(*friction)),
                                  name=f"{label}{i}_{j}"))
    boxes = (Box((-gap / 2 - 0.05, 0.0, height / 2), (0.1, 2.0, height + 1.0), name="left"),
             Box((gap / 2 + 0.05, 0.0, height / 2), (0.1, 2.0, height + 1.0), name="right"))
    return Terrain(tuple(holds), boxes)


def flat_ground(seed: int = 0, *, length: float = 3.0, width: float = 1.2,
                spacing: float = 0.15, friction: float = 0.7) -> Terrain:
    """Level ground with footholds on a jittered grid (normals +z)."""
    _check_lengths(length=length, width=width, spacing=spacing)
    _check_between("friction", friction, 0.0, math.inf, "Coulomb coefficient")
    rng = np.random.default_rng(seed)
    holds = []
    for i in range(int(length / spacing) + 1):
        for j in range(int(width / spacing) + 1):
            holds.append(Hold((-0.6 + i * spacing + rng.uniform(-0.02, 0.02),
                               -width / 2 + j * spacing + rng.uniform(-0.02, 0.02), 0.0),
                              (0.0, 0.0, 1.0), friction, name=f"g{i}_{j}"))
    return Terrain(tuple(holds), (Box((length / 2 - 0.6, 0.0, -0.05),
                                      (length + 1.0, width + 1.0, 0.1), name="ground"),))


def _centred_grid(lo: float, hi: float, spacing: float) -> np.ndarray:
    """Points ``spacing`` apart centred in [lo, hi] (as many as fit; at least the centre)."""
    count = math.floor((hi - lo) / spacing + _ROUND_OFF) + 1 if hi >= lo else 1
    return 0.5 * (lo + hi) + (np.arange(count) - (count - 1) / 2) * spacing


_HANDRAIL_SIDES = {True: (1.0,), "left": (1.0,), "right": (-1.0,), "both": (1.0, -1.0),
                   False: (), None: ()}


def stairs(seed: int = 0, *, steps: int = 3, rise: float = 0.15, run: float = 0.30,
           width: float = 1.0, landing: float = 0.8, friction: tuple[float, float] = (0.7, 0.9),
           foothold_spacing: float = 0.1, foothold_jitter: float = 0.01,
           handrail: bool | str = True, rail_height: float = 0.9, rail_offset: float = 0.45,
           rail_spacing: float = 0.12, rail_friction: float = 0.8, rail_width: float = 0.06,
           rail_thickness: float = 0.04, rail_yaw: float = 0.0) -> Terrain:
    """A straight flight of solid stairs going up along +x, with footholds and a handrail.

    Step 0 is the bottom landing, level ground at z = 0 for x in [−landing, 0]. Step k = 1 …
    ``steps`` is a box from the ground up to its tread at z = k·``rise`` whose nose (front
    edge) is at x = (k − 1)·``run``; treads are ``run`` deep, except the top one, which goes on
    for ``landing`` more (the top landing). The stairs span y in ±``width``/2, on a ground box.

    Every tread's footholds (normal +z, yaw 0: heading +x, up the stairs; friction uniform in
    ``friction``) carry the tread's rectangle as their ``patch``, inset by
    :data:`STAIR_PATCH_INSET` from the nose, the next riser and the sides. They lie on a grid
    ``foothold_spacing`` apart, centred along x in the patch and symmetric about y = 0,
    jittered by up to ``foothold_jitter`` (m), and are named ``s{k}_{i}_{j}`` (step k, i
    along x, j along y, both from 0 at the lowest coordinate).

    ``handrail`` (True or "left": y = +``rail_offset``; "right": y = −``rail_offset``;
    "both"; False) adds a straight rail box, ``rail_width`` wide (across, along y) and
    ``rail_thickness`` high, whose flat top runs ``rail_height`` above the line of the noses,
    from x = −run to x = steps·run. Holds along its top, about ``rail_spacing`` apart, have the
    rail top's normal (+z tilted back by atan(rise/run): a surface contact on a hold lies in
    the hold's plane, which must be the rail's top), friction ``rail_friction``, heading
    ``rail_yaw`` (rad; 0: along the rail, uphill) and the rail's top (inset by
    :data:`STAIR_PATCH_INSET`) as their patch; they are named ``rail_{k}`` on the left rail and
    ``rail_r_{k}`` on the right one, k from the bottom.
    """
    if isinstance(steps, bool) or not isinstance(steps, int) or steps < 1:
        raise TerrainError(f"steps must be an integer ≥ 1, got {steps!r}", field="steps",
                           value=steps)
    inset = STAIR_PATCH_INSET
    for label, value, low in (("rise", rise, 0.0), ("run", run, 2 * inset),
                              ("width", width, 2 * inset), ("landing", landing, 2 * inset),
                              ("foothold_spacing", foothold_spacing, 0.0),
                              ("rail_height", rail_height, 0.0),
                              ("rail_spacing", rail_spacing, 0.0),
                              ("rail_width", rail_width, 2 * inset),
                              ("rail_thickness", rail_thickness, 0.0)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > low):
            raise TerrainError(f"{label} must be a number > {low:g} (m), got {value!r}",
                               field=label, value=value)
    _check_range("friction", friction, 0.0, math.inf, "Coulomb coefficients")
    _check_between("rail_friction", rail_friction, 0.0, math.inf, "Coulomb coefficient")
    if not (0.0 <= foothold_jitter < foothold_spacing / 2 and 2 * (inset + foothold_jitter) < run):
        raise TerrainError(f"foothold_jitter must be in [0, foothold_spacing/2) and leave room on "
                           f"a tread, got {foothold_jitter!r}", field="foothold_jitter",
                           value=foothold_jitter)
    if not (handrail is None or isinstance(handrail, bool)
            or handrail in ("left", "right", "both")):
        raise TerrainError(f"handrail must be true, false, 'left', 'right' or 'both', got "
                           f"{handrail!r}", field="handrail", value=handrail)
    rng = np.random.default_rng(seed)
    up = (0.0, 0.0, 1.0)
    holds: list[Hold] = []
    boxes: list[Box] = []
    top_end = steps * run + landing
    half_w = width / 2
    for k in range(steps + 1):
        x0, x1 = (-landing, 0.0) if k == 0 else ((k - 1) * run, k * run if k < steps else top_end)
        z = k * rise
        if k > 0:
            boxes.append(Box((0.5 * (x0 + x1), 0.0, z / 2), (x1 - x0, width, z), name=f"step{k}"))
        patch = ((x0 + inset, -half_w + inset, z), (x1 - inset, -half_w + inset, z),
                 (x1 - inset, half_w - inset, z), (x0 + inset, half_w - inset, z))
        margin = inset + foothold_jitter
        xs = _centred_grid(x0 + margin, x1 - margin, foothold_spacing)
        count_y = math.floor((half_w - margin) / foothold_spacing + _ROUND_OFF)
        ys = np.arange(-count_y, count_y + 1) * foothold_spacing
        for i, x in enumerate(xs):
            for j, y in enumerate(ys):
                pos = (float(x + rng.uniform(-foothold_jitter, foothold_jitter)),
                       float(y + rng.uniform(-foothold_jitter, foothold_jitter)), z)
                holds.append(Hold(pos, up, float(rng.uniform(*friction)), name=f"s{k}_{i}_{j}",
                                  patch=patch))
    boxes.append(Box((0.5 * (top_end - landing), 0.0, -0.05),
                     (top_end + landing + 1.0, width + 1.0, 0.1), name="ground"))
    slope = math.atan2(rise, run)
    along = np.array([math.cos(slope), 0.0, math.sin(slope)])
    top_normal = np.array([-math.sin(slope), 0.0, math.cos(slope)])
    start = np.array([-run, 0.0, rail_height])  # the nose line is at z = 0 one run before x = 0
    length = (steps + 1) * run / math.cos(slope)
    count = max(1, round(length / rail_spacing))
    across = np.array([0.0, 1.0, 0.0])
    for sign in _HANDRAIL_SIDES[handrail]:
        label = "rail" if sign > 0 else "rail_r"
        side = start + sign * rail_offset * across
        centre = side + 0.5 * length * along - 0.5 * rail_thickness * top_normal
        boxes.append(Box(tuple(centre), (length, rail_width, rail_thickness),
                         (0.0, -slope, 0.0), name=label))
        w = rail_width / 2 - inset
        rail_top = tuple(_xyz(side + t * along + v * across)
                         for t, v in ((inset, -w), (length - inset, -w), (length - inset, w),
                                      (inset, w)))  # counter-clockwise about top_normal
        for k in range(count):
            holds.append(Hold(_xyz(side + (k + 0.5) * (length / count) * along),
                              _unit(top_normal), float(rail_friction), name=f"{label}_{k}",
                              yaw=rail_yaw, patch=rail_top))
    return Terrain(tuple(holds), tuple(boxes))


def stepping_stones(seed: int = 0, *, length: float = 2.0, width: float = 0.8,
                    stone_size: float = 0.12, gap: float = 0.06, height_jitter: float = 0.02,
                    friction: tuple[float, float] = (0.7, 0.9), pit_depth: float = 0.5) -> Terrain:
    """A grid of square stepping stones standing in a pit: only the stones can be stood on.

    Stone (i, j) (i along x, j along y, both from 0 at the lowest coordinate) is a box
    ``stone_{i}_{j}``, ``stone_size`` (m) square, rising from the pit's floor at
    z = −``pit_depth`` to its top face at a height uniform in ±``height_jitter`` (m). Stones are
    ``gap`` (m) apart; they fill x in [−0.6, length − 0.6] from its start (as many as fit) and
    are centred across y in ±``width``/2. Each stone carries one hold ``st{i}_{j}`` at the centre
    of its top face: normal +z, yaw 0, friction uniform in ``friction``, the top face as its
    ``patch``. A foot sphere resting on a hold touches its stone only (up to a radius of
    ``gap``/2 and of ``stone_size``/2, and of ``pit_depth`` − ``height_jitter``).
    """
    for label, value, low in (("length", length, 0.0), ("width", width, 0.0),
                              ("stone_size", stone_size, 0.0), ("gap", gap, 0.0),
                              ("pit_depth", pit_depth, 0.0)):
        if not (isinstance(value, (int, float)) and math.isfinite(value) and value > low):
            raise TerrainError(f"{label} must be a number > {low:g} (m), got {value!r}",
                               field=label, value=value)
    _check_range("friction", friction, 0.0, math.inf, "Coulomb coefficients")
    if not (isinstance(height_jitter, (int, float)) and 0.0 <= height_jitter < pit_depth):
        raise TerrainError(f"height_jitter must be in [0, pit_depth) (m), got {height_jitter!r}",
                           field="height_jitter", value=height_jitter)
    if stone_size > min(length, width) + _ROUND_OFF:
        raise TerrainError(f"stone_size must fit in length and width, got {stone_size!r}",
                           field="stone_size", value=stone_size)
    rng = np.random.default_rng(seed)
    pitch = stone_size + gap
    half = stone_size / 2
    x0 = -0.6
    count_x = math.floor((length - stone_size) / pitch + _ROUND_OFF) + 1
    xs = x0 + half + np.arange(count_x) * pitch
    ys = _centred_grid(-width / 2 + half, width / 2 - half, pitch)
    up = (0.0, 0.0, 1.0)
    holds: list[Hold] = []
    boxes: list[Box] = []
    for i, x in enumerate(xs):
        for j, y in enumerate(ys):
            top = float(rng.uniform(-height_jitter, height_jitter))
            x, y = float(x), float(y)
            boxes.append(Box((x, y, 0.5 * (top - pit_depth)), (stone_size, stone_size,
                                                               top + pit_depth),
                             name=f"stone_{i}_{j}"))
            patch = ((x - half, y - half, top), (x + half, y - half, top),
                     (x + half, y + half, top), (x - half, y + half, top))
            holds.append(Hold((x, y, top), up, float(rng.uniform(*friction)), name=f"st{i}_{j}",
                              patch=patch))
    boxes.append(Box((x0 + length / 2, 0.0, -pit_depth - 0.05), (length + 1.0, width + 1.0, 0.1),
                     name="pit"))
    return Terrain(tuple(holds), tuple(boxes))


GENERATORS: dict[str, Callable[..., Terrain]] = {
    "climbing_wall": climbing_wall, "rough_slope": rough_slope, "chimney": chimney,
    "flat_ground": flat_ground, "stairs": stairs, "stepping_stones": stepping_stones}
"""Terrain generators by name (scenario files use these names)."""


def _generator(name: str) -> Callable[..., Terrain]:
    try:
        return GENERATORS[name]
    except KeyError:
        raise TerrainError(f"unknown generator {name!r}; available: "
                           f"{', '.join(sorted(GENERATORS))}") from None


def generator_options(name: str) -> dict[str, object]:
    """A terrain generator's options (its keyword arguments) and their defaults, in order
    (:class:`TerrainError` for an unknown generator)."""
    return {p.name: p.default for p in inspect.signature(_generator(name)).parameters.values()
            if p.kind is inspect.Parameter.KEYWORD_ONLY}


def generator_summary(name: str) -> str:
    """The first line of a terrain generator's docstring."""
    doc = (_generator(name).__doc__ or "").strip()
    return doc.splitlines()[0] if doc else ""
