"""``stanceplan verify``: re-check a plan independently of the planner.

Rebuilds the robot from the plan's URDF with Pinocchio alone and checks every configuration:
contacts on their holds (m), joint limits (rad), collisions (self and the plan's boxes; the
standing end bodies, and free end bodies within TOUCH_RADIUS of a hold, may touch the
terrain), static equilibrium by a fresh SOCP (8) at its CM (a new
Clarabel problem per stance, no cache), and continuity: consecutive configurations at most the
plan's resolution apart, consecutive steps sharing their boundary configuration.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import coal
import numpy as np
import pinocchio as pin

from equilibrium import Contact, FeasibilitySolver, Stance

from .plan import Plan, configuration_distance
from .validity import TOUCH_RADIUS

CONTACT_TOLERANCE: float = 1e-4
"""Largest accepted distance (m) between a contact's end-effector and its hold."""

LIMIT_TOLERANCE: float = 1e-6
"""Largest accepted joint-limit violation (rad or m)."""


@dataclass
class VerifyReport:
    """Worst violation of each kind, and the configurations that fail."""

    configurations: int = 0
    worst_contact_error: float = 0.0
    worst_limit_violation: float = 0.0
    collisions: int = 0
    not_in_equilibrium: int = 0
    worst_step: float = 0.0
    boundary_mismatch: float = 0.0
    resolution: float = 0.0
    failures: list[str] = field(default_factory=list)

    @property
    def ok(self) -> bool:
        """No violation of any kind."""
        return not self.failures

    def lines(self) -> list[str]:
        """Human-readable summary, one line per check."""
        return [
            f"configurations: {self.configurations}",
            f"contacts: worst error {self.worst_contact_error:.2e} m "
            f"(tolerance {CONTACT_TOLERANCE:g})",
            f"joint limits: worst violation {self.worst_limit_violation:.2e}",
            f"collisions: {self.collisions} configurations in collision",
            f"equilibrium (fresh SOCP): {self.not_in_equilibrium} configurations not in "
            "equilibrium",
            f"continuity: largest step {self.worst_step:.3g} (resolution {self.resolution:g}), "
            f"boundary mismatch {self.boundary_mismatch:.2e}",
        ]


def _subtree(model: pin.Model, joint: int) -> set[int]:
    out = {joint}
    for j in range(joint + 1, model.njoints):
        if model.parents[j] in out:
            out.add(j)
    return out


def verify_plan(plan: Plan) -> VerifyReport:
    """Check every configuration of ``plan``; see the module docstring."""
    model, cmodel, _ = pin.buildModelsFromUrdf(plan.urdf, package_dirs=plan.package_dirs,
                                               root_joint=pin.JointModelFreeFlyer())
    for name, spec in plan.extra_frames.items():  # contact frames the URDF does not have
        parent = model.getFrameId(spec["parent"])
        pf = model.frames[parent]
        model.addFrame(pin.Frame(name, pf.parentJoint, parent, pf.placement * pin.SE3(
            np.eye(3), np.array(spec["offset"], dtype=float)), pin.FrameType.OP_FRAME))
    data = model.createData()
    cmodel.addAllCollisionPairs()
    if plan.srdf:
        pin.removeCollisionPairs(model, cmodel, plan.srdf)
    names = {g.name: k for k, g in enumerate(cmodel.geometryObjects)}
    for first, second in plan.ignored_pairs:  # self pairs the planner does not check
        if first in names and second in names:
            i, j = sorted((names[first], names[second]))
            pair = pin.CollisionPair(i, j)
            if cmodel.existCollisionPair(pair):
                cmodel.removeCollisionPair(pair)
    robot_geoms = list(range(cmodel.ngeoms))
    terrain = []
    for b in plan.boxes:
        placement = pin.SE3(pin.exp3(np.array(b.get("rotation", [0, 0, 0]), dtype=float)),
                            np.array(b["center"], dtype=float))
        terrain.append(cmodel.addGeometryObject(pin.GeometryObject(
            f"terrain_{b.get('name', 'box')}", 0, 0, placement, coal.Box(*b["size"]))))
    for t in terrain:
        for g in robot_geoms:
            cmodel.addCollisionPair(pin.CollisionPair(g, t))
    gdata = pin.GeometryData(cmodel)
    frames = {limb: model.getFrameId(f) for limb, f in plan.limbs.items()}
    bodies = {limb: [g for g in robot_geoms if cmodel.geometryObjects[g].parentJoint in
                     _subtree(model, model.frames[f].parentJoint)] for limb, f in frames.items()}
    pair_index = {(p.first, p.second): k for k, p in enumerate(cmodel.collisionPairs)}
    lower, upper = model.lowerPositionLimit[7:], model.upperPositionLimit[7:]
    hold_positions = np.array([h["position"] for h in plan.holds], dtype=float)
    report = VerifyReport(resolution=plan.resolution)
    solvers: dict[int, FeasibilitySolver] = {}
    previous_end = None
    for step_i, step in enumerate(plan.steps):
        contacts = plan.stances[step.stance]
        if step.stance not in solvers:
            hold_contacts = [Contact.make(plan.holds[c["hold"]]["position"],
                                          plan.holds[c["hold"]]["normal"],
                                          plan.holds[c["hold"]]["friction"],
                                          plan.holds[c["hold"]].get("max_normal_force"))
                             for c in contacts]
            solvers[step.stance] = FeasibilitySolver(Stance.make(hold_contacts, plan.mass,
                                                                 plan.gravity))
        stance_limbs = {c["limb"] for c in contacts}
        if previous_end is not None:
            mismatch = configuration_distance(previous_end, step.path[0])
            report.boundary_mismatch = max(report.boundary_mismatch, mismatch)
            if mismatch > CONTACT_TOLERANCE:
                report.failures.append(f"step {step_i}: does not start where step "
                                       f"{step_i - 1} ended ({mismatch:.3g})")
        prev = None
        for i, q in enumerate(step.path):
            report.configurations += 1
            where = f"step {step_i} configuration {i}"
            pin.framesForwardKinematics(model, data, q)
            for c in contacts:
                err = float(np.linalg.norm(data.oMf[frames[c["limb"]]].translation
                                           - np.array(plan.holds[c["hold"]]["position"])))
                report.worst_contact_error = max(report.worst_contact_error, err)
                if err > CONTACT_TOLERANCE:
                    report.failures.append(f"{where}: {c['limb']} {err:.3g} m off its hold")
            viol = float(max(0.0, np.max(lower - q[7:]), np.max(q[7:] - upper)))
            report.worst_limit_violation = max(report.worst_limit_violation, viol)
            if viol > LIMIT_TOLERANCE:
                report.failures.append(f"{where}: joint limit violated by {viol:.3g}")
            touching = set(stance_limbs)
            for limb, f in frames.items():  # free end bodies touching down or lifting off
                if limb not in stance_limbs and float(np.min(np.linalg.norm(
                        hold_positions - data.oMf[f].translation, axis=1))) <= TOUCH_RADIUS:
                    touching.add(limb)
            for k in range(len(cmodel.collisionPairs)):
                gdata.activateCollisionPair(k)
            for limb in touching:
                for g in bodies[limb]:
                    for t in terrain:
                        gdata.deactivateCollisionPair(pair_index[(g, t)])
            if pin.computeCollisions(model, data, cmodel, gdata, q, True):
                report.collisions += 1
                report.failures.append(f"{where}: in collision")
            com = pin.centerOfMass(model, data, q)
            if not solvers[step.stance].feasible(com[:2]):
                report.not_in_equilibrium += 1
                report.failures.append(f"{where}: CM {np.round(com[:2], 4).tolist()} not in "
                                       "static equilibrium")
            if prev is not None:
                d = configuration_distance(prev, q)
                report.worst_step = max(report.worst_step, d)
                if d > plan.resolution * (1 + 1e-6):
                    report.failures.append(f"{where}: jump of {d:.3g} from the previous "
                                           "configuration")
            prev = q
        previous_end = step.path[-1]
    return report
