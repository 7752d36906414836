"""The robot rebuilt from the plan's URDF and SRDF alone (rule 1's geometry, rule 2's pairs).

Nothing the planner computed is trusted: the mass is the sum of the URDF's inertias, the
self-collision pairs are URDF × URDF minus the SRDF's disabled pairs (without an SRDF: minus the
pairs of adjacent bodies, rule 2) minus the pairs already in contact at the reference posture
(the plan's SRDF ``reference`` or the neutral one, with its ``reference_joints`` over it,
clipped into the joint limits; computed here; the plan's ``ignored_pairs`` is never read).
Only the plan's ``extra_frames`` (geometry the URDF lacks) are added.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pinocchio as pin

from robots.physical_rules import REFERENCE_CONTACT_DISTANCE, adjacent_bodies

from ..exceptions import PlanFileError
from ..plan import LimbContact, Plan


@dataclass
class VerifyModel:
    """Pinocchio model, data and robot-only geometry with its self pairs.

    Attributes:
        model, data: the kinematic model (free-flyer root) and its data.
        geometry, geometry_data: robot collision geometry; its collision pairs are the self
            pairs checked.
        mass: sum of the URDF's link masses (kg).
        limbs: limb → parsed contact geometry; frames: limb → frame id.
        dropped_pairs: self pairs in contact at the reference posture (dropped: overlapping,
            or within REFERENCE_CONTACT_DISTANCE).
        reference: name of the SRDF posture used (``None``: the neutral configuration).
    """

    model: pin.Model
    data: pin.Data
    geometry: pin.GeometryModel
    geometry_data: pin.GeometryData
    mass: float
    limbs: dict[str, LimbContact]
    frames: dict[str, int]
    dropped_pairs: list[tuple[str, str]] = field(default_factory=list)
    reference: str | None = None

    @property
    def lower(self) -> np.ndarray:
        """Joint lower limits (actuated joints, model order)."""
        return self.model.lowerPositionLimit[7:]

    @property
    def upper(self) -> np.ndarray:
        """Joint upper limits (actuated joints, model order)."""
        return self.model.upperPositionLimit[7:]


def build_model(plan: Plan) -> VerifyModel:
    """Rebuild the robot of ``plan`` (:class:`PlanFileError` if its files do not load)."""
    if not Path(plan.urdf).is_file():  # before urdfdom, which prints its own lines
        raise PlanFileError(f"urdf: no such file {plan.urdf} (the plan names the robot's files "
                            "by absolute path: were they moved?)")
    try:
        model, gmodel, _ = pin.buildModelsFromUrdf(plan.urdf, package_dirs=plan.package_dirs,
                                                   root_joint=pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError, OSError) as exn:
        raise PlanFileError(f"urdf: cannot build {plan.urdf}: {exn}") from None
    for name, spec in plan.extra_frames.items():
        parent = str(spec["parent"])
        if not model.existFrame(parent):
            raise PlanFileError(f"extra_frames.{name}: no frame {parent!r}")
        pid = model.getFrameId(parent)
        pf = model.frames[pid]
        offset = pin.SE3(np.eye(3), np.asarray(spec["offset"], dtype=float))
        model.addFrame(pin.Frame(name, pf.parentJoint, pid, pf.placement * offset,
                                 pin.FrameType.OP_FRAME))
    if model.nq != model.nv + 1:
        raise PlanFileError("urdf: only revolute and prismatic joints are supported")
    data = model.createData()
    limbs = {limb: plan.contact_geometry(limb) for limb in plan.limbs}
    frames = {}
    for limb, contact in limbs.items():
        if not model.existFrame(contact.frame):
            raise PlanFileError(f"limbs.{limb}: no frame {contact.frame!r} in the model")
        frames[limb] = model.getFrameId(contact.frame)
    q_ref = pin.neutral(model)
    reference = None
    gmodel.addAllCollisionPairs()
    if plan.srdf:
        try:
            pin.loadReferenceConfigurations(model, plan.srdf)
            pin.removeCollisionPairs(model, gmodel, plan.srdf)
        except (RuntimeError, ValueError, OSError) as exn:
            raise PlanFileError(f"srdf: cannot read {plan.srdf}: {exn}") from None
        keys = [entry.key() for entry in model.referenceConfigurations]
        if plan.reference is not None and plan.reference not in keys:
            raise PlanFileError(f"reference: no posture {plan.reference!r} in the SRDF; "
                                f"it has {keys}")
        reference = plan.reference
        if reference is not None:
            q_ref = model.referenceConfigurations[reference].copy()
    else:
        # Rule 2: without an SRDF, bodies one joint apart are not checked against each other.
        pairs = [(int(p.first), int(p.second)) for p in gmodel.collisionPairs]
        for i, j in pairs:  # by index: a removal shifts the pair vector under its views
            if adjacent_bodies(model.parents, gmodel.geometryObjects[i].parentJoint,
                               gmodel.geometryObjects[j].parentJoint):
                gmodel.removeCollisionPair(pin.CollisionPair(i, j))
    for joint, value in plan.reference_joints.items():
        if not model.existJointName(joint) or model.joints[model.getJointId(joint)].nq != 1:
            raise PlanFileError(f"reference_joints: no revolute or prismatic joint {joint!r}")
        q_ref[model.joints[model.getJointId(joint)].idx_q] = float(value)
    # The planner's robot clips a reference posture outside the joint limits into them (an
    # SRDF's, or a URDF's neutral zeros): the pairs in contact are judged there.
    np.clip(q_ref[7:], model.lowerPositionLimit[7:], model.upperPositionLimit[7:],
            out=q_ref[7:])
    gdata = exact_geometry_data(gmodel)
    pin.computeCollisions(model, data, gmodel, gdata, q_ref, False)
    dropped = []
    for k in reversed(range(len(gmodel.collisionPairs))):
        if gdata.collisionResults[k].isCollision() or _pair_distance(gmodel, gdata, k) \
                <= REFERENCE_CONTACT_DISTANCE:
            pair = gmodel.collisionPairs[k]
            dropped.append((gmodel.geometryObjects[pair.first].name,
                            gmodel.geometryObjects[pair.second].name))
            gmodel.removeCollisionPair(pair)
    mass = float(sum(inertia.mass for inertia in model.inertias))
    return VerifyModel(model, data, gmodel, exact_geometry_data(gmodel), mass, limbs, frames,
                       sorted(dropped), reference)


def _pair_distance(gmodel: pin.GeometryModel, gdata: pin.GeometryData, k: int) -> float:
    """Coal's distance (m) between pair k's geometries where the last query placed them."""
    import coal

    pair = gmodel.collisionPairs[k]
    placed = []
    for g in (pair.first, pair.second):
        M = gdata.oMg[g]
        placed += [gmodel.geometryObjects[g].geometry, coal.Transform3s(M.rotation, M.translation)]
    return float(coal.distance(*placed, coal.DistanceRequest(), coal.DistanceResult()))


def exact_geometry_data(gmodel: pin.GeometryModel) -> pin.GeometryData:
    """Geometry data whose collision queries compute contacts (GJK then EPA): coal's boolean
    query, Pinocchio's default, misses shallow penetrations of convex shapes (a cylinder
    0.5 mm into a box reported free; docs/NOTES.md, session 11)."""
    gdata = pin.GeometryData(gmodel)
    for request in gdata.collisionRequests:
        request.enable_contact = True
    return gdata
