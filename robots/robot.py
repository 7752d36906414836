"""A robot model built with Pinocchio: model, data, geometry, limbs, limits, mass, posture.

Configurations q are Pinocchio's (floating base: position, quaternion x y z w, joints). The
planner works in minimal coordinates x = (base position p, base rotation vector r, joints),
with q = (p, quat(exp(r)), joints); :meth:`Robot.to_q` and :meth:`Robot.to_x` convert.
"""

from __future__ import annotations

import logging
import math
from functools import cached_property
from pathlib import Path

import numpy as np
import pinocchio as pin

from .catalog import CATALOG, RobotSpec
from .contact_model import ContactGeometry
from .exceptions import (
    InvalidConfiguration,
    ModelDataError,
    RobotFileError,
    UnknownLimb,
    UnknownRobot,
)
from .paths import ROBOT_FILES
from .physical_rules import LIMIT_TOLERANCE, REFERENCE_CONTACT_DISTANCE, adjacent_bodies

log = logging.getLogger(__name__)

_PRISMATIC = frozenset({"JointModelPX", "JointModelPY", "JointModelPZ",
                        "JointModelPrismaticUnaligned"})
"""Pinocchio's prismatic joint models (by ``shortname()``): they move their child by q."""


class Robot:
    """One robot: Pinocchio model and data, collision and visual models, limbs.

    Attributes:
        spec: where the model came from.
        model, data: Pinocchio model and its data.
        collision_model, visual_model: Pinocchio geometry models.
        limbs: limb name → end-effector frame name.
        contact_geometry: limb name → its :class:`ContactGeometry` (point or surface).
        limb_frames: limb name → frame id.
        mass: total mass (kg).
        q_ref: reference standing configuration (SRDF posture, or neutral).
        lower, upper: joint position limits of the actuated joints (rad), in model order.
    """

    def __init__(self, spec: RobotSpec):
        self.spec = spec
        urdf = spec.urdf_path()
        if not urdf.is_file():
            raise ModelDataError(f"{spec.name}: URDF not found at {urdf}")
        try:
            self.model, self.collision_model, self.visual_model = pin.buildModelsFromUrdf(
                str(urdf), package_dirs=spec.package_dirs(), root_joint=pin.JointModelFreeFlyer())
        except (RuntimeError, ValueError) as exn:
            raise ModelDataError(f"{spec.name}: cannot build from {urdf}: {exn}") from exn
        if self.model.nq != self.model.nv + 1:
            raise ModelDataError(f"{spec.name}: only revolute/prismatic joints are supported")
        for name, (parent, offset) in spec.extra_frames.items():
            add_contact_frame(self.model, name, parent, offset)
        self.data = self.model.createData()
        self._nx = self.model.nq - 1  # planner coordinates: 6 for the base, then the joints
        self.contact_geometry: dict[str, ContactGeometry] = {}
        self.limbs: dict[str, str] = {}
        self.limb_frames: dict[str, int] = {}
        for limb, entry in spec.limbs.items():
            frame = entry if isinstance(entry, str) else entry.frame
            if not self.model.existFrame(frame):
                raise ModelDataError(f"{spec.name}: limb {limb}: no frame {frame!r}")
            self.limbs[limb] = frame
            self.limb_frames[limb] = self.model.getFrameId(frame)
            self.contact_geometry[limb] = (entry if isinstance(entry, ContactGeometry)
                                           else self._foot_sphere(frame))
        srdf = spec.srdf_path()
        self.q_ref = pin.neutral(self.model)
        if srdf is not None and srdf.is_file():
            pin.loadReferenceConfigurations(self.model, str(srdf))
            if spec.reference and spec.reference in self.model.referenceConfigurations:
                self.q_ref = self.model.referenceConfigurations[spec.reference].copy()
            elif spec.reference:
                known = [k.key() for k in self.model.referenceConfigurations]
                raise RobotFileError(f"no reference posture {spec.reference!r} in {srdf} "
                                     f"(postures: {', '.join(map(str, known)) or 'none'})",
                                     path=spec.source or spec.name, field="reference")
        for joint, value in spec.reference_joints.items():
            if not self.model.existJointName(joint):
                raise RobotFileError(f"no joint {joint!r}", path=spec.source or spec.name,
                                     field="reference_joints")
            j = self.model.joints[self.model.getJointId(joint)]
            if j.nq != 1:
                raise RobotFileError(f"{joint!r} is not a revolute or prismatic joint",
                                     path=spec.source or spec.name, field="reference_joints")
            low = float(self.model.lowerPositionLimit[j.idx_q])
            high = float(self.model.upperPositionLimit[j.idx_q])
            if not low - LIMIT_TOLERANCE <= float(value) <= high + LIMIT_TOLERANCE:
                unit = "m" if j.shortname() in _PRISMATIC else "rad"
                raise RobotFileError(f"{value:g} is outside the joint's limits [{low:g}, "
                                     f"{high:g}] {unit}", path=spec.source or spec.name,
                                     field=f"reference_joints.{joint}")
            self.q_ref[j.idx_q] = float(value)
        # A posture the file does not set (the SRDF's, or the neutral zeros of a URDF without
        # one) is clipped into the joint limits: it is the planner's posture pull and the start
        # search's first guess, and the posture at which self pairs in contact are dropped
        # (`verify` clips it the same way).
        joints = self.q_ref[7:]
        low, high = self.model.lowerPositionLimit[7:], self.model.upperPositionLimit[7:]
        outside = np.flatnonzero((joints < low) | (joints > high))
        self.reference_clipped: list[str] = [self._joint_name_at(7 + int(i)) for i in outside]
        if self.reference_clipped:
            np.clip(joints, low, high, out=joints)
            log.info("%s: the reference posture (%s) is outside the limits of %d joints "
                        "(%s): clipped into them", self.name, spec.reference or "neutral",
                        len(outside), ", ".join(self.reference_clipped))
        self.mass = float(sum(inertia.mass for inertia in self.model.inertias))
        self.lower = self.model.lowerPositionLimit[7:].copy()
        self.upper = self.model.upperPositionLimit[7:].copy()
        self.collision_model.addAllCollisionPairs()
        self.adjacent_pairs: list[tuple[str, str]] = []
        if srdf is not None and srdf.is_file():
            pin.removeCollisionPairs(self.model, self.collision_model, str(srdf))
        else:
            self._drop_adjacent_pairs()
        self.ignored_pairs: list[tuple[str, str]] = []
        self._drop_pairs_in_contact_at_reference()

    def _joint_name_at(self, idx_q: int) -> str:
        """The name of the joint that configuration coordinate ``idx_q`` belongs to."""
        for j in range(1, self.model.njoints):
            joint = self.model.joints[j]
            if joint.idx_q <= idx_q < joint.idx_q + joint.nq:
                return str(self.model.names[j])
        raise IndexError(idx_q)

    def _drop_adjacent_pairs(self) -> None:
        """Without an SRDF, remove the self pairs of adjacent bodies (rule 2 of
        :mod:`robots.physical_rules`, :func:`~robots.physical_rules.adjacent_bodies`): their
        meshes nest around the joint between them (an exact check of two of the G1's wrist
        links at a standing posture costs 5–9 ms)."""
        gm, parents = self.collision_model, self.model.parents
        # Indices first: removing a pair shifts the pair vector under its Python views.
        for i, j in [(int(p.first), int(p.second)) for p in gm.collisionPairs]:
            a, b = gm.geometryObjects[i], gm.geometryObjects[j]
            if adjacent_bodies(parents, a.parentJoint, b.parentJoint):
                self.adjacent_pairs.append((a.name, b.name))
                gm.removeCollisionPair(pin.CollisionPair(i, j))

    def _foot_sphere(self, frame: str) -> ContactGeometry:
        """A point contact at ``frame``: the collision sphere on the frame's joint that contains
        the frame's origin, if there is one (its centre and radius), else the bare origin."""
        fid = self.model.getFrameId(frame)
        f = self.model.frames[fid]
        for g in self.collision_model.geometryObjects:
            if g.parentJoint != f.parentJoint or type(g.geometry).__name__ != "Sphere":
                continue
            centre = (f.placement.inverse() * g.placement).translation
            if float(np.linalg.norm(centre)) <= g.geometry.radius:
                point = (float(centre[0]), float(centre[1]), float(centre[2]))
                return ContactGeometry(frame, (point,), float(g.geometry.radius))
        return ContactGeometry(frame)

    def _drop_pairs_in_contact_at_reference(self) -> None:
        """Remove self-collision pairs in contact at the reference posture (rule 2: mesh
        overlaps of neighbouring links that the SRDF does not list, and meshes that touch,
        within REFERENCE_CONTACT_DISTANCE, by design); logged."""
        data = pin.GeometryData(self.collision_model)
        pin.computeCollisions(self.model, self.data, self.collision_model, data, self.q_ref, False)
        pin.computeDistances(self.model, self.data, self.collision_model, data, self.q_ref)
        gm = self.collision_model
        drop = [k for k, (c, d) in enumerate(zip(data.collisionResults, data.distanceResults,
                                                  strict=True))
                if c.isCollision() or d.min_distance <= REFERENCE_CONTACT_DISTANCE]
        for k in reversed(drop):
            pair = gm.collisionPairs[k]
            self.ignored_pairs.append((gm.geometryObjects[pair.first].name,
                                       gm.geometryObjects[pair.second].name))
            log.info("%s: pair %s-%s in contact at the reference posture; ignored", self.name,
                     gm.geometryObjects[pair.first].name, gm.geometryObjects[pair.second].name)
            gm.removeCollisionPair(pair)

    # ------------------------------------------------------------------ basics
    @property
    def name(self) -> str:
        """The robot's name."""
        return self.spec.name

    @property
    def load_name(self) -> str:
        """What :func:`load` takes to build this robot again: its name, or the path of the
        robot file it came from (unless that file is one of the shipped ones)."""
        source = self.spec.source
        if source is None or Path(source).parent == ROBOT_FILES:
            return self.name
        return source

    @property
    def n_joints(self) -> int:
        """Number of actuated joint coordinates."""
        return self.model.nq - 7

    @property
    def n_coordinates(self) -> int:
        """Dimension of the planner's coordinates x (6 + joints)."""
        return 6 + self.n_joints

    def limb_frame(self, limb: str) -> int:
        """Frame id of a limb's end-effector (:class:`UnknownLimb` if none)."""
        try:
            return self.limb_frames[limb]
        except KeyError:
            raise UnknownLimb(self.name, limb, self.limbs) from None

    @cached_property
    def limb_roots(self) -> dict[str, int]:
        """Limb → id of the first joint of its chain (its hip or shoulder)."""
        roots = {}
        for limb, fid in self.limb_frames.items():
            j = self.model.frames[fid].parentJoint
            chain = []
            while j > 1:  # joint 1 is the free-flyer
                chain.append(j)
                j = self.model.parents[j]
            roots[limb] = chain[-1] if chain else 1
        return roots

    @cached_property
    def limb_reach(self) -> dict[str, float]:
        """Upper bound (m) on the distance from a limb's root joint to its end-effector:
        the sum of the joint-to-joint distances along the chain."""
        reach = {}
        for limb, fid in self.limb_frames.items():
            total = float(np.linalg.norm(self.model.frames[fid].placement.translation))
            j = self.model.frames[fid].parentJoint
            while j > self.limb_roots[limb]:
                total += float(np.linalg.norm(self.model.jointPlacements[j].translation))
                j = self.model.parents[j]
            reach[limb] = total
        return reach

    @cached_property
    def cm_reach(self) -> float:
        """Upper bound (m) on the distance from the CM to any hold a limb stands on, in any
        configuration. Along each kinematic chain a joint is at most the sum of the
        joint-to-joint distances from the base's origin, whatever the joint angles, plus each
        prismatic joint's largest travel; each massive body's centre of mass is at most that
        plus its lever, and so is the CM, their weighted mean; a limb's hold is at most its end
        frame's bound plus the contact's farthest point and its foot radius. As large as a
        prismatic joint's limits (infinite if they are). A CM goal farther than this from every
        hold cannot be reached (:func:`robots.scenario_from_dict` refuses it)."""
        model = self.model
        bound = np.zeros(model.njoints)  # joint origin's bound from the free flyer's (joint 1)
        for j in range(2, model.njoints):
            travel = 0.0
            if model.joints[j].shortname() in _PRISMATIC:
                i = model.joints[j].idx_q
                travel = max(abs(float(model.lowerPositionLimit[i])),
                             abs(float(model.upperPositionLimit[i])))
            bound[j] = bound[model.parents[j]] + travel + float(
                np.linalg.norm(model.jointPlacements[j].translation))
        body = max(bound[j] + float(np.linalg.norm(model.inertias[j].lever))
                   for j in range(1, model.njoints) if model.inertias[j].mass > 0)
        feature = 0.0
        for limb, fid in self.limb_frames.items():
            frame = model.frames[fid]
            g = self.contact_geometry[limb]
            extent = float(np.max(np.linalg.norm(g.local_points, axis=1))) + g.radius
            feature = max(feature, bound[frame.parentJoint]
                          + float(np.linalg.norm(frame.placement.translation)) + extent)
        return body + feature

    # ------------------------------------------------------------------ coordinates
    def check_q(self, q: np.ndarray) -> np.ndarray:
        """Validate a configuration (size nq, finite)."""
        q = np.asarray(q, dtype=float)
        if q.shape != (self.model.nq,) or not np.all(np.isfinite(q)):
            raise InvalidConfiguration(f"{self.name}: a configuration has {self.model.nq} "
                                       f"finite entries, got shape {q.shape}")
        return q

    def to_q(self, x: np.ndarray) -> np.ndarray:
        """Planner coordinates x = (p, r, joints) → Pinocchio configuration q."""
        if len(x) != self._nx:
            raise InvalidConfiguration(f"{self.name}: planner coordinates have "
                                       f"{self.n_coordinates} entries (base position, rotation "
                                       f"vector, {self.n_joints} joints), got {len(x)}")
        q = np.empty(self.model.nq)
        q[:3] = x[:3]
        # The unit quaternion of the rotation vector r: (sin(θ/2) r/θ, cos(θ/2)), θ = |r|.
        rx, ry, rz = float(x[3]), float(x[4]), float(x[5])
        theta2 = rx * rx + ry * ry + rz * rz
        theta = math.sqrt(theta2)
        s = math.sin(0.5 * theta) / theta if theta > 1e-6 else 0.5 - theta2 / 48.0
        q[3], q[4], q[5], q[6] = s * rx, s * ry, s * rz, math.cos(0.5 * theta)
        q[7:] = x[6:]
        return q

    def to_x(self, q: np.ndarray) -> np.ndarray:
        """Pinocchio configuration q → planner coordinates x (rotation vector |r| ≤ π)."""
        x = np.empty(self.n_coordinates)
        x[:3] = q[:3]
        quat = pin.Quaternion(np.asarray(q[3:7], dtype=float))
        quat.normalize()
        x[3:6] = pin.log3(quat.toRotationMatrix())
        x[6:] = q[7:]
        return x

    # ------------------------------------------------------------------ kinematics
    def com(self, q: np.ndarray) -> np.ndarray:
        """Centre of mass (m), world frame."""
        return pin.centerOfMass(self.model, self.data, q).copy()

    def limb_positions(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """World positions (m) of every limb's end-effector."""
        pin.framesForwardKinematics(self.model, self.data, q)
        return {limb: self.data.oMf[f].translation.copy() for limb, f in self.limb_frames.items()}

    def within_limits(self, q: np.ndarray, tolerance: float = 1e-9) -> bool:
        """Whether the actuated joints are within their position limits."""
        j = q[7:]
        return bool(np.all(j >= self.lower - tolerance) and np.all(j <= self.upper + tolerance))

    def __repr__(self) -> str:
        return (f"Robot({self.name!r}, {self.n_joints} joints, {self.mass:.2f} kg, "
                f"limbs={list(self.limbs)})")


def add_contact_frame(model: pin.Model, name: str, parent: str,
                      offset: tuple[float, float, float] | list[float]) -> int:
    """Add an operational frame ``name`` at ``offset`` (m) in frame ``parent``; its id."""
    if not model.existFrame(parent):
        raise ModelDataError(f"no frame {parent!r} to attach {name!r} to")
    pid = model.getFrameId(parent)
    pf = model.frames[pid]
    placement = pf.placement * pin.SE3(np.eye(3), np.asarray(offset, dtype=float))
    return model.addFrame(pin.Frame(name, pf.parentJoint, pid, placement,
                                    pin.FrameType.OP_FRAME))


_CACHE: dict[str, Robot] = {}


def available() -> list[str]:
    """Names :func:`load` accepts (the catalogue and the shipped robot files)."""
    return sorted(set(CATALOG) | {p.stem for p in ROBOT_FILES.glob("*.toml")})


def load(name: str, *, fresh: bool = False) -> Robot:
    """The robot called ``name``, or the robot file (``.toml``) at that path (one model per
    process unless ``fresh``)."""
    if name.endswith(".toml"):
        from .robot_file import load_robot_file

        spec = load_robot_file(name)
        key = f"file:{spec.source}"
        if fresh or key not in _CACHE:
            robot = Robot(spec)
            if fresh:
                return robot
            _CACHE[key] = robot
        return _CACHE[key]
    if name not in CATALOG:
        if (ROBOT_FILES / f"{name}.toml").is_file():
            return load(str(ROBOT_FILES / f"{name}.toml"), fresh=fresh)
        raise UnknownRobot(name, available())
    if fresh or name not in _CACHE:
        robot = Robot(CATALOG[name])
        if fresh:
            return robot
        _CACHE[name] = robot
    return _CACHE[name]
