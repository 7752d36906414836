"""Terrain: holds (frictional contact points) and obstacle geometry, with seeded generators.

A hold is where an end-effector can be placed: position, outward normal, friction
coefficient, optional maximum normal force. Obstacles are boxes (a plane is a large thin box),
used for robot–terrain collision checks.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from equilibrium import Contact

from .exceptions import UnknownHold


@dataclass(frozen=True)
class Hold:
    """A place for an end-effector: a frictional point contact (see :class:`equilibrium.Contact`).

    Attributes:
        position: m, world frame.
        normal: outward unit normal (normalised on input).
        friction: Coulomb coefficient μ ≥ 0.
        max_normal_force: N, or ``None`` for unlimited.
        name: optional label.
    """

    position: tuple[float, float, float]
    normal: tuple[float, float, float]
    friction: float
    max_normal_force: float | None = None
    name: str = ""

    def __post_init__(self) -> None:
        c = self.contact()  # validates (finite, non-zero normal, μ ≥ 0, ...)
        object.__setattr__(self, "position", c.position)
        object.__setattr__(self, "normal", c.normal)
        object.__setattr__(self, "friction", c.friction)
        object.__setattr__(self, "max_normal_force", c.max_normal_force)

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

    def to_dict(self) -> dict:
        """Plain-data form (plan and scenario files)."""
        return {"position": list(self.position), "normal": list(self.normal),
                "friction": self.friction, "max_normal_force": self.max_normal_force}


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
            arr = np.asarray(v, dtype=float)
            if arr.shape != (3,) or not np.all(np.isfinite(arr)):
                raise ValueError(f"box {label} must be 3 finite numbers, got {v!r}")
        if min(self.size) <= 0:
            raise ValueError(f"box size must be positive, got {self.size!r}")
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


def climbing_wall(seed: int = 0, *, width: float = 1.2, height: float = 3.0,
                  steepness_deg: float = 80.0, spacing: float = 0.25,
                  ledge_deg: tuple[float, float] = (45.0, 80.0),
                  friction: tuple[float, float] = (0.8, 1.1), jitter: float = 0.05) -> Terrain:
    """A near-vertical wall facing +x (leaning back by 90° − steepness) with a grid of holds.

    Each hold is a small ledge: its normal is the wall's, tilted upwards by a random angle in
    ``ledge_deg`` (and sideways a little); friction uniform in ``friction``. Holds are on a
    jittered grid of ``spacing`` over the wall, from 0.2 m up to ``height``.
    """
    rng = np.random.default_rng(seed)
    lean = math.radians(90.0 - steepness_deg)
    wall_n = np.array([math.cos(lean), 0.0, math.sin(lean)])  # outward, tilted up
    up = np.array([-math.sin(lean), 0.0, math.cos(lean)])  # along the wall, upwards
    side = np.array([0.0, 1.0, 0.0])
    holds = []
    rows = int(height / spacing)
    cols = int(width / spacing) + 1
    for i in range(rows):
        for j in range(cols):
            s = 0.2 + i * spacing + rng.uniform(-jitter, jitter)
            w = -width / 2 + j * spacing + rng.uniform(-jitter, jitter)
            pos = s * up + w * side
            ledge = math.radians(rng.uniform(*ledge_deg))
            n = wall_n * math.cos(ledge) + up * math.sin(ledge)
            n = _tilt(n, math.radians(rng.uniform(0, 10)), rng.uniform(0, 2 * math.pi))
            holds.append(Hold(tuple(pos), _unit(n), float(rng.uniform(*friction)),
                              name=f"h{i}_{j}"))
    thickness = 0.1
    centre = (height / 2) * up - (thickness / 2) * wall_n
    box = Box(tuple(centre), (thickness, width + 1.0, height + 1.0),
              (0.0, -lean, 0.0), name="wall")
    ground = Box((0.5, 0.0, -0.05), (3.0, 3.0, 0.1), name="ground")
    return Terrain(tuple(holds), (box, ground))


def rough_slope(seed: int = 0, *, slope_deg: float = 25.0, length: float = 3.0,
                width: float = 1.2, spacing: float = 0.2, roughness_deg: float = 10.0,
                friction: tuple[float, float] = (0.6, 0.9), bumps: float = 0.03) -> Terrain:
    """A slope rising along +x by ``slope_deg`` with footholds on a jittered grid.

    Normals lean up to ``roughness_deg`` away from the slope's; heights vary by ``bumps``.
    """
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
    rng = np.random.default_rng(seed)
    holds = []
    for i in range(int(length / spacing) + 1):
        for j in range(int(width / spacing) + 1):
            holds.append(Hold((-0.6 + i * spacing + rng.uniform(-0.02, 0.02),
                               -width / 2 + j * spacing + rng.uniform(-0.02, 0.02), 0.0),
                              (0.0, 0.0, 1.0), friction, name=f"g{i}_{j}"))
    return Terrain(tuple(holds), (Box((length / 2 - 0.6, 0.0, -0.05),
                                      (length + 1.0, width + 1.0, 0.1), name="ground"),))


GENERATORS = {"climbing_wall": climbing_wall, "rough_slope": rough_slope, "chimney": chimney,
              "flat_ground": flat_ground}
"""Terrain generators by name (scenario files use these names)."""
