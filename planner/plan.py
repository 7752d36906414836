"""A plan: the sequence of stances and, per step, a configuration path; as a JSON file.

The file is self-contained, so that anyone can check it with Pinocchio alone::

    {"robot": "climber", "urdf": "/abs/path/climber.urdf",       # free-flyer root joint
     "mass": 7.0, "gravity": [0, 0, -9.81],
     "holds": [{"position", "normal", "friction", "max_normal_force", "patch", "yaw"}, ...],
     "boxes": [{"center", "size", "rotation"}, ...],               # obstacles
     "limbs": {"fl": "fl_foot", ...},                              # limb -> contact geometry
     "stances": [[{"limb": "fl", "hold": 3}, ...], ...],           # hold: index into holds
     "steps": [{"stance": 0, "path": [q, q, ...]}, ...],           # q: Pinocchio order
     "start": [{"limb": "fl", "hold": 3}, ...],                    # optional: start stance
     "margin": 0.0,                                                # m, equilibrium margin
     "torque_limits": true, "joint_torque_limits": {"fl_knee": 5.0, ...},  # optional, N·m
     "package_dirs": [...], "srdf": "/abs/path.srdf",              # to rebuild the model
     "reference": "standing",                                      # optional SRDF posture
     "reference_joints": {"knee": 0.6},                            # optional, rad or m
     "ignored_pairs": [["link_a_0", "link_b_0"], ...],             # planner's, informative
     "extra_frames": {"name": {"parent": "frame", "offset": [x, y, z]}},  # contact frames
     "resolution": 0.05, "stats": {...}}

Keys:

* ``robot`` (name), ``urdf`` (absolute path; the model gets a free-flyer root joint),
  ``package_dirs`` (folders ``package://`` URIs resolve against), ``srdf`` (disabled collision
  pairs, reference postures; optional), ``reference`` (the SRDF posture at which self pairs in
  contact are dropped; optional, default the neutral configuration) and ``reference_joints``
  (joint values over it, from a robot file; optional).
* ``mass`` (kg, the planner's; ``verify`` recomputes it from the URDF), ``gravity`` (m/s²,
  along −z).
* ``holds``: ``position`` (m, world), ``normal`` (outward, normalised on use), ``friction``
  (μ ≥ 0), ``max_normal_force`` (N or null: a bound on the *sum* of the normal forces of the
  contact on that hold), optional ``patch`` (≥ 3 world points (m), planar, convex,
  counter-clockwise about the normal: the hold's usable surface) and ``yaw`` (rad, default 0:
  the heading of a surface contact on it, :func:`robots.physical_rules.hold_frame`).
* ``boxes``: terrain obstacles, ``center`` (m), full ``size`` (m), ``rotation`` (rotation
  vector, rad).
* ``limbs``: limb → contact geometry (:class:`LimbContact`, :meth:`Plan.contact_geometry`):

  - ``"fl_foot"``: a point contact at the frame's origin, radius 0;
  - ``{"frame": "fl_foot", "points": [[0, 0, 0]], "radius": 0.02}``: a point contact with a
    foot sphere (centre in the frame, m; ``radius`` m, default 0): on a hold the centre lies
    at ``hold + radius·normal``, the contact point at the hold;
  - ``{"frame": "left_sole_link", "points": [[x, y, z], ...]}``: a surface contact, ≥ 3
    corners (m) in a plane z = const of the frame, convex, counter-clockwise about the
    frame's +z, which is the sole's outward normal.
* ``stances``: lists of ``{limb, hold}``; ``steps``: ``{stance, path}``, q = (base position,
  base quaternion x y z w, joints in model order); consecutive steps share their boundary
  configuration.
* ``start`` (optional): the scenario's start stance, as a list of ``{limb, hold}``.
* ``margin`` (m ≥ 0, default 0): the distance the CM keeps from the support region's boundary.
* ``torque_limits`` (optional, default false): the plan was made with joint-torque limits
  (:mod:`robots.torques`, rule 7): at every configuration some contact forces balance gravity
  with every joint's |τ_j| within ``joint_torque_limits``, joint → τ_max (N·m, N for a
  prismatic joint; positive, finite; every actuated joint), the limits used. ``verify`` then
  checks them. Files without these keys (older ones) were made without torque limits.
* ``ignored_pairs`` (self pairs the planner did not check; ``verify`` never reads it),
  ``extra_frames`` (contact frames the URDF lacks: name → parent frame and offset, m),
  ``resolution`` (the planner's interpolation step), ``stats`` (free-form).
"""

from __future__ import annotations

import copy
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import PlanFileError

SOLE_PLANARITY_TOLERANCE: float = 1e-9
"""Largest spread (m) of a surface contact's corner z coordinates in its frame."""

PATCH_PLANARITY_TOLERANCE: float = 1e-6
"""Largest distance (m) of a hold patch's point from the plane through its first three."""


QUATERNION_NORM_TOLERANCE: float = 1e-6
"""Largest deviation (dimensionless) of a configuration's base quaternion from unit norm: the
planner writes them normalised to round-off; anything else is not a rotation and the file is
malformed (``verify`` does not rescale it into one)."""


def _is_number(value: Any, whole: bool = False) -> bool:
    """A JSON number (not a boolean, not a string); with ``whole``, an integer."""
    if isinstance(value, bool):
        return False
    return isinstance(value, int) if whole else isinstance(value, (int, float))


def configuration_distance(q1: np.ndarray, q2: np.ndarray) -> float:
    """Distance between configurations: the largest of the base displacement's coordinates
    (m), the base rotation angle (rad) and any joint's change (rad or m)."""
    dp = float(np.max(np.abs(q2[:3] - q1[:3])))
    c = abs(float(np.dot(q1[3:7], q2[3:7])) / (np.linalg.norm(q1[3:7]) * np.linalg.norm(q2[3:7])))
    angle = 2.0 * math.acos(min(1.0, float(c)))
    dj = float(np.max(np.abs(q2[7:] - q1[7:]))) if len(q1) > 7 else 0.0
    return max(dp, angle, dj)


REQUIRED_KEYS = ("robot", "urdf", "mass", "gravity", "holds", "limbs", "stances", "steps",
                 "stats")


@dataclass(frozen=True)
class LimbContact:
    """How a limb touches a hold (parsed from the plan's ``limbs``).

    Attributes:
        frame: end frame's name.
        kind: ``"point"`` (one point: a foot sphere's centre, or the frame's origin) or
            ``"surface"`` (≥ 3 corners in a plane z = const of the frame, counter-clockwise
            about its +z).
        points: the point or the corners, in the frame (m).
        radius: foot sphere radius (m); 0 for a surface.
    """

    frame: str
    kind: str
    points: tuple[tuple[float, float, float], ...]
    radius: float = 0.0

    @property
    def local_points(self) -> np.ndarray:
        """The points (k × 3, m) in the frame."""
        return np.array(self.points, dtype=float)


def _xyz_list(value: Any, key: str, where: str | None) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.ndim != 2 or arr.shape[1] != 3 or not np.all(np.isfinite(arr)):
        raise PlanFileError(f"{key}: a list of finite [x, y, z] points", path=where)
    return arr


def _ccw_convex(xy: np.ndarray) -> bool:
    """Whether 2-D points are a strictly convex polygon, counter-clockwise."""
    k = len(xy)
    for i in range(k):
        a, b, c = xy[i], xy[(i + 1) % k], xy[(i + 2) % k]
        if (b[0] - a[0]) * (c[1] - b[1]) - (b[1] - a[1]) * (c[0] - b[0]) <= 0:
            return False
    return True


def parse_limb(spec: Any, key: str, where: str | None = None) -> LimbContact:
    """One ``limbs`` entry → :class:`LimbContact` (:class:`PlanFileError` naming ``key``)."""
    if isinstance(spec, str):
        return LimbContact(spec, "point", ((0.0, 0.0, 0.0),), 0.0)
    if not isinstance(spec, dict) or not isinstance(spec.get("frame"), str):
        raise PlanFileError(f"{key}: a frame name or {{frame, points, radius}}", path=where)
    unknown = set(spec) - {"frame", "points", "radius"}
    if unknown:
        raise PlanFileError(f"{key}: unknown keys {sorted(unknown)}", path=where)
    pts = _xyz_list(spec.get("points", [[0.0, 0.0, 0.0]]), f"{key}.points", where)
    radius = float(spec.get("radius", 0.0))
    if not (math.isfinite(radius) and radius >= 0):
        raise PlanFileError(f"{key}.radius: must be ≥ 0, got {radius}", path=where)
    if len(pts) == 1:
        kind = "point"
    elif len(pts) < 3:
        raise PlanFileError(f"{key}.points: one point (a point contact) or at least 3 corners "
                            f"(a surface), got {len(pts)}", path=where)
    else:
        kind = "surface"
        if radius:
            raise PlanFileError(f"{key}.radius: a surface contact has no radius", path=where)
        if float(np.ptp(pts[:, 2])) > SOLE_PLANARITY_TOLERANCE:
            raise PlanFileError(f"{key}.points: a surface's corners must be coplanar, in a "
                                "plane z = const of the frame", path=where)
        if not _ccw_convex(pts[:, :2]):
            raise PlanFileError(f"{key}.points: a surface's corners must be a convex polygon, "
                                "counter-clockwise about the frame's +z", path=where)
    points = tuple((float(p[0]), float(p[1]), float(p[2])) for p in pts)
    return LimbContact(spec["frame"], kind, points, radius)


def _check_hold(i: int, hold: Any, where: str | None) -> None:
    key = f"holds[{i}]"
    if not isinstance(hold, dict):
        raise PlanFileError(f"{key}: a hold is an object", path=where)
    for name in ("position", "normal"):
        v = np.asarray(hold.get(name), dtype=float)
        if v.shape != (3,) or not np.all(np.isfinite(v)):
            raise PlanFileError(f"{key}.{name}: 3 finite numbers", path=where)
    normal = np.asarray(hold["normal"], dtype=float)
    if np.linalg.norm(normal) == 0:
        raise PlanFileError(f"{key}.normal: must not be zero", path=where)
    friction = float(hold.get("friction", math.nan))
    if not (math.isfinite(friction) and friction >= 0):
        raise PlanFileError(f"{key}.friction: must be ≥ 0", path=where)
    fmax = hold.get("max_normal_force")
    if fmax is not None and not (math.isfinite(float(fmax)) and float(fmax) >= 0):
        raise PlanFileError(f"{key}.max_normal_force: must be ≥ 0 or null", path=where)
    if not math.isfinite(float(hold.get("yaw", 0.0))):
        raise PlanFileError(f"{key}.yaw: must be finite", path=where)
    if "patch" in hold:
        patch = _xyz_list(hold["patch"], f"{key}.patch", where)
        if len(patch) < 3:
            raise PlanFileError(f"{key}.patch: at least 3 points", path=where)
        n = normal / np.linalg.norm(normal)
        if float(np.max(np.abs((patch - patch[0]) @ n))) > PATCH_PLANARITY_TOLERANCE:
            raise PlanFileError(f"{key}.patch: the points must lie in a plane normal to the "
                                "hold's normal", path=where)
        t = np.cross(n, [1.0, 0.0, 0.0] if abs(n[0]) < 0.9 else [0.0, 1.0, 0.0])
        t /= np.linalg.norm(t)
        xy = np.column_stack([patch @ t, patch @ np.cross(n, t)])
        if not _ccw_convex(xy):
            raise PlanFileError(f"{key}.patch: must be convex and counter-clockwise about the "
                                "hold's normal", path=where)


def _stance_list(value: Any, key: str, limbs: dict, n_holds: int,
                 where: str | None) -> list[dict[str, Any]]:
    if not isinstance(value, list):
        raise PlanFileError(f"{key}: a list of {{limb, hold}}", path=where)
    seen = set()
    for c in value:
        if not isinstance(c, dict) or set(c) != {"limb", "hold"}:
            raise PlanFileError(f"{key}: contacts are {{limb, hold}}", path=where)
        if c["limb"] not in limbs:
            raise PlanFileError(f"{key}: unknown limb {c['limb']!r}", path=where)
        if c["limb"] in seen:
            raise PlanFileError(f"{key}: limb {c['limb']!r} appears twice", path=where)
        seen.add(c["limb"])
        if isinstance(c["hold"], bool) or not isinstance(c["hold"], int) \
                or not 0 <= c["hold"] < n_holds:
            raise PlanFileError(f"{key}: bad hold {c['hold']!r}", path=where)
    return list(value)


def _torque_limits(data: dict[str, Any], where: str | None) -> tuple[bool, dict[str, float]]:
    """The ``torque_limits`` flag and ``joint_torque_limits`` (joint → N·m, each > 0)."""
    flag = data.get("torque_limits", False)
    if not isinstance(flag, bool):
        raise PlanFileError(f"torque_limits: true or false, got {flag!r}", path=where)
    raw = data.get("joint_torque_limits", {})
    if not isinstance(raw, dict):
        raise PlanFileError("joint_torque_limits: an object joint -> N·m", path=where)
    limits = {}
    for joint, value in raw.items():
        ok = isinstance(value, (int, float)) and not isinstance(value, bool) \
            and math.isfinite(value) and value > 0
        if not ok:
            raise PlanFileError(f"joint_torque_limits.{joint}: a positive torque limit (N·m), "
                                f"got {value!r}", path=where)
        limits[str(joint)] = float(value)
    if flag and not limits:
        raise PlanFileError("torque_limits: true needs joint_torque_limits (joint -> N·m)",
                            path=where)
    return flag, limits


@dataclass
class PlanStep:
    """One step: a stance (index into :attr:`Plan.stances`) and its configuration path."""

    stance: int
    path: list[np.ndarray]


@dataclass
class Plan:
    """A multi-step plan (see the module docstring for the file format).

    ``limbs`` keeps the file's raw entries (a frame name, or ``{frame, points, radius}``);
    :meth:`contact_geometry` parses one.
    """

    robot: str
    urdf: str
    mass: float
    gravity: list[float]
    holds: list[dict[str, Any]]
    limbs: dict[str, str | dict[str, Any]]
    stances: list[list[dict[str, Any]]]
    steps: list[PlanStep]
    boxes: list[dict[str, Any]] = field(default_factory=list)
    package_dirs: list[str] = field(default_factory=list)
    srdf: str | None = None
    ignored_pairs: list[list[str]] = field(default_factory=list)
    extra_frames: dict[str, dict[str, Any]] = field(default_factory=dict)
    resolution: float = 0.05
    stats: dict[str, Any] = field(default_factory=dict)
    margin: float = 0.0
    start: list[dict[str, Any]] | None = None
    reference: str | None = None
    reference_joints: dict[str, float] = field(default_factory=dict)
    torque_limits: bool = False
    joint_torque_limits: dict[str, float] = field(default_factory=dict)

    def __post_init__(self) -> None:
        # Contact-geometry objects (e.g. robots' ContactGeometry) are stored in file form.
        self.limbs = {limb: spec.to_plan() if hasattr(spec, "to_plan") else spec
                      for limb, spec in self.limbs.items()}

    @property
    def stance_changes(self) -> int:
        """Number of stance switches along the plan."""
        return max(0, len(self.steps) - 1)

    def contact_geometry(self, limb: str) -> LimbContact:
        """The parsed contact geometry of ``limb`` (:class:`PlanFileError` if malformed)."""
        return parse_limb(self.limbs[limb], f"limbs.{limb}")

    def configurations(self) -> list[tuple[int, np.ndarray]]:
        """(stance index, q) of every configuration, in order."""
        return [(s.stance, q) for s in self.steps for q in s.path]

    def to_dict(self) -> dict[str, Any]:
        """The file form (a copy: editing it leaves the plan as it is)."""
        out = {"robot": self.robot, "urdf": self.urdf, "mass": self.mass,
               "gravity": list(self.gravity), "holds": self.holds, "boxes": self.boxes,
               "limbs": self.limbs, "stances": self.stances,
               "steps": [{"stance": s.stance, "path": [np.asarray(q).tolist() for q in s.path]}
                         for s in self.steps],
               "package_dirs": self.package_dirs, "srdf": self.srdf,
               "ignored_pairs": self.ignored_pairs, "extra_frames": self.extra_frames,
               "resolution": self.resolution, "margin": self.margin, "stats": self.stats}
        if self.start is not None:
            out["start"] = self.start
        if self.reference is not None:
            out["reference"] = self.reference
        if self.reference_joints:
            out["reference_joints"] = dict(self.reference_joints)
        if self.torque_limits:
            out["torque_limits"] = True
            out["joint_torque_limits"] = dict(self.joint_torque_limits)
        return copy.deepcopy(out)

    def save(self, path: str | Path) -> None:
        """Write the plan as JSON (atomically)."""
        path = Path(path)
        tmp = path.with_name(path.name + ".tmp")
        tmp.write_text(json.dumps(self.to_dict(), indent=1))
        tmp.replace(path)

    @classmethod
    def load(cls, path: str | Path) -> Plan:
        """Read and validate a plan file."""
        where = str(path)
        try:
            data = json.loads(Path(path).read_text())
        except OSError as exn:
            raise PlanFileError(f"cannot read: {exn.strerror or exn}", path=where) from None
        except (json.JSONDecodeError, UnicodeDecodeError) as exn:
            raise PlanFileError(f"malformed JSON: {exn}", path=where) from None
        return cls.from_dict(data, where)

    @classmethod
    def from_dict(cls, data: Any, where: str | None = None) -> Plan:
        """Validate the file form."""
        if not isinstance(data, dict):
            raise PlanFileError("a plan must be a JSON object", path=where)
        for key in REQUIRED_KEYS:
            if key not in data:
                raise PlanFileError(f"missing key {key!r}", path=where)
        try:
            holds = list(data["holds"])
            for i, h in enumerate(holds):
                _check_hold(i, h, where)
            limbs = dict(data["limbs"])
            for limb, spec in limbs.items():
                parse_limb(spec, f"limbs.{limb}", where)
            stances = [_stance_list(s, f"stances[{i}]", limbs, len(holds), where)
                       for i, s in enumerate(data["stances"])]
            start = data.get("start")
            if start is not None:
                start = _stance_list(start, "start", limbs, len(holds), where)
            steps = []
            for i, s in enumerate(data["steps"]):
                if not _is_number(s["stance"], whole=True) \
                        or not 0 <= int(s["stance"]) < len(stances):
                    raise PlanFileError(f"steps[{i}]: bad stance index {s['stance']!r}",
                                        path=where)
                raw = s["path"]
                if not isinstance(raw, list) or not all(
                        isinstance(q, list) and all(_is_number(v) for v in q) for q in raw):
                    bad = next(k for k, q in enumerate(raw) if not isinstance(q, list)
                               or not all(_is_number(v) for v in q)) \
                        if isinstance(raw, list) else None
                    raise PlanFileError(f"steps[{i}].path" + ("" if bad is None else f"[{bad}]")
                                        + ": a configuration is a list of numbers", path=where)
                path = [np.asarray(q, dtype=float) for q in raw]
                if not path:
                    raise PlanFileError(f"steps[{i}]: empty path", path=where)
                for k, q in enumerate(path):
                    what = ("is not a list of numbers" if q.ndim != 1 else
                            f"has {len(q)} entries, the step's first {len(path[0])}"
                            if len(q) != len(path[0]) else
                            "has a non-finite entry" if not np.all(np.isfinite(q)) else
                            "has fewer than 7 entries (the base's position and quaternion)"
                            if len(q) < 7 else
                            f"has a base quaternion of norm {np.linalg.norm(q[3:7]):.6g} "
                            f"(a rotation's is 1, within {QUATERNION_NORM_TOLERANCE:g})"
                            if abs(np.linalg.norm(q[3:7]) - 1.0) > QUATERNION_NORM_TOLERANCE
                            else "")
                    if what:
                        raise PlanFileError(f"steps[{i}].path[{k}]: the configuration {what}",
                                            path=where)
                steps.append(PlanStep(int(s["stance"]), path))
            resolution = float(data.get("resolution", 0.05))
            if not (resolution > 0 and math.isfinite(resolution)):
                raise PlanFileError("resolution must be positive", path=where)
            margin = float(data.get("margin", 0.0))
            if not (margin >= 0 and math.isfinite(margin)):
                raise PlanFileError(f"margin: must be ≥ 0 (m), got {margin}", path=where)
            reference = data.get("reference")
            if reference is not None and not isinstance(reference, str):
                raise PlanFileError("reference: an SRDF posture name", path=where)
            reference_joints = data.get("reference_joints", {})
            if not isinstance(reference_joints, dict) or not all(
                    isinstance(k, str) and isinstance(v, (int, float))
                    and not isinstance(v, bool) and math.isfinite(v)
                    for k, v in reference_joints.items()):
                raise PlanFileError("reference_joints: a table of joint name = value (rad, m)",
                                    path=where)
            torque_limits, joint_limits = _torque_limits(data, where)
            return cls(robot=str(data["robot"]), urdf=str(data["urdf"]),
                       mass=float(data["mass"]), gravity=[float(g) for g in data["gravity"]],
                       holds=holds, limbs=limbs, stances=stances, steps=steps,
                       boxes=list(data.get("boxes", [])),
                       package_dirs=[str(d) for d in data.get("package_dirs", [])],
                       srdf=data.get("srdf"),
                       ignored_pairs=[list(p) for p in data.get("ignored_pairs", [])],
                       extra_frames=dict(data.get("extra_frames", {})),
                       resolution=resolution,
                       stats=dict(data["stats"]), margin=margin, start=start,
                       reference=reference,
                       reference_joints={k: float(v) for k, v in reference_joints.items()},
                       torque_limits=torque_limits,
                       joint_torque_limits=joint_limits)
        except PlanFileError:
            raise
        except (KeyError, TypeError, ValueError) as exn:
            raise PlanFileError(f"malformed plan: {exn}", path=where) from None
