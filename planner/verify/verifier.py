""":func:`verify_plan`: every rule of :mod:`robots.physical_rules`, on every configuration."""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import pinocchio as pin

from robots.physical_rules import (
    CONTACT_TOLERANCE,
    LIMIT_TOLERANCE,
    MARGIN_RELATIVE_TOLERANCE,
    MAX_CONFIGURATION_STEP,
    PENETRATION_TOLERANCE,
    SOLE_TILT_TOLERANCE,
    TORQUE_RATIO_TOLERANCE,
)

from ..plan import Plan, configuration_distance
from .contacts import HoldGeometry, contact_errors, feature
from .definition import check_definition, with_definition_files
from .equilibrium_check import (
    ContactPoints,
    Equilibrium,
    EquilibriumProblem,
    certificate_points,
    polygon_sides,
)
from .exact_penetration import DEPTH_RESOLUTION, ExactTerrain, bound_corners
from .model import VerifyModel, build_model
from .penetration import TerrainBoxes
from .report import MASS_RELATIVE_TOLERANCE, VerifyReport
from .torques import TorqueAnswer, TorqueChecker, TorquePoint
from .world import check_goal, check_world

GRAVITY_DIRECTION_TOLERANCE: float = 1e-9
"""Largest horizontal part (relative, dimensionless) of the plan's gravity vector."""

STEP_SLACK: float = 1e-9
"""Relative slack (dimensionless) on :data:`MAX_CONFIGURATION_STEP` for rounding."""


def _stance_set(contacts: list[dict]) -> frozenset[tuple[str, int]]:
    return frozenset((str(c["limb"]), int(c["hold"])) for c in contacts)


def _fmt(stance: frozenset[tuple[str, int]]) -> str:
    return "{" + ", ".join(f"{limb}: {hold}" for limb, hold in sorted(stance)) + "}"


def _check_plan_level(plan: Plan, vm: VerifyModel, report: VerifyReport) -> None:
    """Mass, gravity, empty steps, stance sequence, start."""
    rel = abs(plan.mass - vm.mass) / vm.mass if vm.mass > 0 else math.inf
    if rel > MASS_RELATIVE_TOLERANCE:
        report.violation("mass", rel, f"plan mass {plan.mass:g} kg, URDF mass {vm.mass:g} kg")
    else:
        report.measure("mass", rel)
    g = np.asarray(plan.gravity, dtype=float)
    if g.shape != (3,) or not np.linalg.norm(g) > 0 or g[2] >= 0 \
            or np.linalg.norm(g[:2]) > GRAVITY_DIRECTION_TOLERANCE * np.linalg.norm(g):
        report.violation("model", 1.0, f"gravity {plan.gravity} does not point along -z")
    if not plan.steps:
        report.violation("empty steps", 1.0, "the plan has no steps")
        return
    sets = [_stance_set(plan.stances[s.stance]) for s in plan.steps]
    for i in range(1, len(sets)):
        diff = sets[i] ^ sets[i - 1]
        if len(diff) != 1 or len({limb for limb, _ in diff}) != 1:
            what = "the same stance again" if not diff else f"{len(diff)} contacts differ"
            report.violation("stance sequence", float(len(diff)),
                             f"step {i}: stance {_fmt(sets[i])} after {_fmt(sets[i - 1])}: "
                             f"{what} (one contact must be added or removed)")
    if plan.start is None:
        report.notes.append("start stance: not recorded in the plan; check skipped")
    elif _stance_set(plan.start) != sets[0]:
        report.violation("stance sequence", float(len(_stance_set(plan.start) ^ sets[0])),
                         f"step 0: stance {_fmt(sets[0])} is not the start "
                         f"{_fmt(_stance_set(plan.start))}")


def verify_plan(plan: Plan, world: Mapping[str, Any] | None = None) -> VerifyReport:
    """Check ``plan`` against every physical rule (see :mod:`planner.verify`) and, given its
    scenario's ``world`` (:func:`planner.scenario_world`), that it was made in that world."""
    if not isinstance(plan, Plan):
        raise TypeError(f"verify_plan takes a planner.Plan (Plan.load(path)), got "
                        f"{type(plan).__name__}")
    report = VerifyReport()
    written = plan
    plan = with_definition_files(plan, report)
    vm = build_model(plan)
    check_definition(written, vm, report)
    check_world(written, world, report)
    _check_plan_level(plan, vm, report)
    if vm.dropped_pairs:
        report.notes.append(f"{len(vm.dropped_pairs)} self pairs in contact at the reference "
                            f"posture {vm.reference!r} dropped")
    if plan.margin > 0:
        report.notes.append(f"margin {plan.margin:g} m: checked on the disc of radius "
                            f"{plan.margin:g} x (1 - {MARGIN_RELATIVE_TOLERANCE:g}) by the CM "
                            f"and a circumscribed {polygon_sides()}-gon")
    model, gmodel = vm.model, vm.geometry
    holds = [HoldGeometry.from_plan(h) for h in plan.holds]
    terrain = TerrainBoxes.from_plan(plan.boxes)
    bounds = []  # each geometry's bounding sphere in its frame (centre, radius, m) and box
    for obj in gmodel.geometryObjects:
        corners = bound_corners(obj.geometry)
        bounds.append((np.array(obj.geometry.aabb_center, dtype=float),
                       float(obj.geometry.aabb_radius), corners))
    weight = vm.mass * float(np.linalg.norm(plan.gravity))
    certificate_ring = len(certificate_points(np.zeros(2), plan.margin)) - 1
    torques = _torque_checker(plan, vm, holds, report)
    previous_end = None
    for step_i, step in enumerate(plan.steps):
        contacts = plan.stances[step.stance]
        here = _stance_set(contacts)
        features = [(limb, hold) for limb, hold in here]
        if step_i + 1 < len(plan.steps):  # touch-down at the end of this step
            features += sorted(_stance_set(plan.stances[plan.steps[step_i + 1].stance]) - here)
        if step_i > 0:  # lift-off at the start of this step
            features += sorted(_stance_set(plan.stances[plan.steps[step_i - 1].stance]) - here)
        shapes = [feature(vm.limbs[limb], holds[hold]) for limb, hold in features]
        if previous_end is not None:
            mismatch = configuration_distance(previous_end, step.path[0])
            if mismatch > CONTACT_TOLERANCE:
                report.violation("continuity", mismatch,
                                 f"step {step_i}: starts {mismatch:.3g} from where step "
                                 f"{step_i - 1} ended (tolerance {CONTACT_TOLERANCE:g})")
        prev = None
        for i, q in enumerate(step.path):
            report.configurations += 1
            where = f"step {step_i} configuration {i}"
            if len(q) != model.nq:
                report.violation("model", 1.0, f"{where}: {len(q)} coordinates, the model has "
                                               f"{model.nq}")
                continue
            q = q.copy()
            q[3:7] /= np.linalg.norm(q[3:7])
            if prev is not None:
                d = configuration_distance(prev, q)
                if d > MAX_CONFIGURATION_STEP * (1 + STEP_SLACK):
                    report.violation("continuity", d, f"{where}: {d:.3g} from the previous "
                                     f"configuration (at most {MAX_CONFIGURATION_STEP:g})")
                else:
                    report.measure("continuity", d)
            prev = q
            _check_configuration(plan, vm, report, holds, terrain, bounds, shapes, contacts,
                                 q, where, weight, certificate_ring, torques)
        previous_end = step.path[-1]
    check_goal(written, world, _final_com(plan, vm), report)
    return report


def _final_com(plan: Plan, vm: VerifyModel) -> np.ndarray | None:
    """The CM (m) of the plan's last configuration by verify's model (``None`` without one)."""
    if not plan.steps or not len(plan.steps[-1].path):
        return None
    q = np.array(plan.steps[-1].path[-1], dtype=float)
    if len(q) != vm.model.nq:
        return None
    q[3:7] /= np.linalg.norm(q[3:7])
    return np.array(pin.centerOfMass(vm.model, vm.model.createData(), q))


def _torque_checker(plan: Plan, vm: VerifyModel, holds: list[HoldGeometry],
                    report: VerifyReport) -> TorqueChecker | None:
    """Rule 7's checker, for a plan made with torque limits (else the kind is skipped)."""
    if not plan.torque_limits:
        report.skipped["torque"] = "the plan was made without torque limits"
        return None
    checker = TorqueChecker(vm.model, plan.joint_torque_limits,
                            {i: h.max_normal_force for i, h in enumerate(holds)},
                            np.asarray(plan.gravity, dtype=float))
    if checker.missing or checker.unknown:
        what = (f"no limit for joint {checker.missing[0]!r}" if checker.missing
                else f"a limit for {checker.unknown[0]!r}, which is not a joint of the URDF")
        report.violation("model", 1.0, f"joint_torque_limits: {what}: torques not checked")
        report.skipped["torque"] = "the plan's joint_torque_limits do not match the URDF"
        return None
    # The plan's limits may be lower than the motors' (a robot file's choice), never higher:
    # the URDF's effort limit is what the motor gives.
    effort = np.asarray(vm.model.effortLimit, dtype=float)[checker.rows]
    above = [(j, t, e) for j, t, e in zip(checker.joints, checker.tau_max, effort, strict=True)
             if e > 0 and t > e * (1.0 + TORQUE_RATIO_TOLERANCE)]
    if above:
        j, t, e = max(above, key=lambda a: a[1] / a[2])
        report.violation("model", float(t / e), f"joint_torque_limits: {j} {t:g} N·m is above "
                         f"the URDF's effort limit {e:g} N·m ({len(above)} joints above)")
    low, high = float(np.min(checker.tau_max)), float(np.max(checker.tau_max))
    report.notes.append(f"torque limits: {len(checker.joints)} joints, {low:g}–{high:g} N·m "
                        f"(the plan's joint_torque_limits), checked with a fresh SOCP")
    return checker


def _check_torques(torques: TorqueChecker, report: VerifyReport, q: np.ndarray,
                   points: list[TorquePoint], where: str) -> None:
    """Rule 7 at one configuration."""
    result = torques.check(q, points)
    if result.answer is TorqueAnswer.SOLVER_FAILED:
        report.violation("solver failure", 1.0, f"{where}: torque SOCP failed ({result.status})")
    elif result.answer is TorqueAnswer.NO_EQUILIBRIUM:
        report.violation("torque", math.inf, f"{where}: no contact forces at the contact "
                                             "points balance gravity")
    elif result.ratio > 1.0 + TORQUE_RATIO_TOLERANCE:
        report.violation("torque", result.ratio,
                         f"{where}: joint {result.joint} needs {result.required:.3g} N·m, "
                         f"limit {result.available:.3g} N·m (ratio {result.ratio:.3f})")
    else:
        report.measure("torque", result.ratio)


def _check_configuration(plan: Plan, vm: VerifyModel, report: VerifyReport,
                         holds: list[HoldGeometry], terrain: TerrainBoxes,
                         bounds: list[tuple[np.ndarray, float, np.ndarray]],
                         shapes: list[np.ndarray],
                         contacts: list[dict], q: np.ndarray, where: str, weight: float,
                         certificate_ring: int, torques: TorqueChecker | None = None) -> None:
    model, data, gmodel, gdata = vm.model, vm.data, vm.geometry, vm.geometry_data
    pin.framesForwardKinematics(model, data, q)
    # joint limits (rule 4)
    viol = float(max(0.0, np.max(vm.lower - q[7:], initial=0.0),
                     np.max(q[7:] - vm.upper, initial=0.0)))
    if viol > LIMIT_TOLERANCE:
        report.violation("joint limit", viol, f"{where}: joint limit violated by {viol:.3g}")
    else:
        report.measure("joint limit", viol)
    # contacts (rule 1)
    points, normals, friction, hold_of = [], [], [], []
    torque_points: list[TorquePoint] = []
    for c in contacts:
        limb, h = c["limb"], int(c["hold"])
        oMf = data.oMf[vm.frames[limb]]
        err = contact_errors(vm.limbs[limb], holds[h], oMf.rotation, oMf.translation)
        if err.position > CONTACT_TOLERANCE:
            report.violation("contact", err.position,
                             f"{where}: {limb} {err.position:.3g} m off hold {h}")
        else:
            report.measure("contact", err.position)
        tilt = math.degrees(err.tilt)
        if err.tilt > SOLE_TILT_TOLERANCE:
            report.violation("sole tilt", tilt, f"{where}: {limb} tilted {tilt:.3g} deg from "
                                                f"hold {h}'s normal")
        else:
            report.measure("sole tilt", tilt)
        if err.patch > CONTACT_TOLERANCE:
            report.violation("patch", err.patch,
                             f"{where}: {limb} {err.patch:.3g} m outside hold {h}'s patch")
        else:
            report.measure("patch", err.patch)
        torque_points += [TorquePoint(vm.frames[limb], p, holds[h].normal, holds[h].friction, h)
                          for p in err.points]
        pts = holds[h].position[None, :] if vm.limbs[limb].kind == "point" else err.points
        points.append(pts)
        normals += [holds[h].normal] * len(pts)
        friction += [holds[h].friction] * len(pts)
        hold_of += [h] * len(pts)
    # terrain (rule 2)
    pin.updateGeometryPlacements(model, data, gmodel, gdata)
    _check_terrain(plan, vm, report, terrain, bounds, shapes, where)
    # self collisions (rule 2): coal on the exact geometry
    if len(gmodel.collisionPairs) and pin.computeCollisions(gmodel, gdata, False):
        names = [f"{gmodel.geometryObjects[p.first].name}-{gmodel.geometryObjects[p.second].name}"
                 for p, r in zip(gmodel.collisionPairs, gdata.collisionResults, strict=True)
                 if r.isCollision()]
        report.violation("self collision", float(len(names)),
                         f"{where}: self collision {', '.join(names[:3])}")
    # equilibrium with margin (rule 3)
    com = pin.centerOfMass(model, data, q)[:2]
    if not points:
        report.violation("equilibrium", 1.0, f"{where}: no contacts")
        return
    limits = {int(c["hold"]): holds[int(c["hold"])].max_normal_force for c in contacts}
    problem = EquilibriumProblem.build(ContactPoints(np.vstack(points), np.array(normals),
                                                     np.array(friction), np.array(hold_of),
                                                     limits), weight)
    queries = certificate_points(com, plan.margin)
    answer, status = problem.solve(queries[0])
    if answer is Equilibrium.SOLVER_FAILED:
        report.violation("solver failure", 1.0, f"{where}: solver failed at the CM ({status})")
        return
    if answer is Equilibrium.INFEASIBLE:
        report.violation("equilibrium", 1.0, f"{where}: CM {np.round(com, 4).tolist()} not in "
                                             "static equilibrium")
        return
    if torques is not None:
        _check_torques(torques, report, q, torque_points, where)
    outside, failed, failed_status = 0, 0, ""
    for p in queries[1:]:
        answer, status = problem.solve(p)
        outside += answer is Equilibrium.INFEASIBLE
        if answer is Equilibrium.SOLVER_FAILED:
            failed += 1
            failed_status = failed_status or str(status)
    if failed:
        report.violation("solver failure", float(failed),
                         f"{where}: solver failed on {failed} margin points ({failed_status})")
    if outside:
        report.violation("margin", float(outside),
                         f"{where}: {outside} of {certificate_ring} points at the margin "
                         f"{plan.margin:g} m around the CM are outside the support region")


def _check_terrain(plan: Plan, vm: VerifyModel, report: VerifyReport, terrain: TerrainBoxes,
                   bounds: list[tuple[np.ndarray, float, np.ndarray]],
                   shapes: list[np.ndarray], where: str) -> None:
    """Rule 2 against the terrain at the placements of the last kinematics pass: every
    geometry whose bounding sphere reaches a box, on the exact geometry
    (:class:`planner.verify.exact_penetration.ExactTerrain`). At most two violations per
    configuration, each the worst of its kind: a part deeper than PENETRATION_TOLERANCE (at a
    feature), a part deeper than SURFACE_TOLERANCE away from every feature."""
    if not len(terrain.centers):
        return
    exact = ExactTerrain(terrain)
    gmodel, gdata = vm.geometry, vm.geometry_data
    at_feature: tuple[float, str] | None = None
    away: tuple[float, str] | None = None
    for g, obj in enumerate(gmodel.geometryObjects):
        M = gdata.oMg[g]
        local, radius, box_corners = bounds[g]
        centre = M.rotation @ local + M.translation
        near = np.flatnonzero(terrain.signed_distance(centre) <= radius)
        corners = box_corners @ M.rotation.T + M.translation if len(near) else box_corners
        for k in near:
            try:
                verdict = exact.pair_verdict(obj.geometry, M, corners, int(k), shapes)
            except RuntimeError as exn:  # a geometry type coal cannot collide with a box
                report.violation("model", 1.0, f"geometry {obj.name}: {exn}: terrain "
                                               "collisions not checked for it")
                return
            if verdict is None:
                continue
            box = plan.boxes[int(k)].get("name") or f"box {int(k)}"
            if verdict.outside_depth > 0:
                report.worst_depth_outside_features = max(report.worst_depth_outside_features,
                                                          verdict.outside_depth)
                if away is None or verdict.outside_depth > away[0]:
                    at = np.round(verdict.at, 3).tolist() if verdict.at is not None else None
                    away = (verdict.outside_depth,
                            f"{where}: {obj.name} {verdict.outside_depth * 1e3:.3g} mm inside "
                            f"{box} at {at}, away from any contact feature")
            if verdict.outside_depth and verdict.depth <= verdict.outside_depth + DEPTH_RESOLUTION:
                continue  # the deepest part is away from the features: reported as such
            report.worst_depth_inside_features = max(report.worst_depth_inside_features,
                                                     verdict.depth)
            too_deep = verdict.violation or verdict.depth > PENETRATION_TOLERANCE
            if too_deep and (at_feature is None or verdict.depth > at_feature[0]):
                at_feature = (verdict.depth,
                              f"{where}: {obj.name} more than {PENETRATION_TOLERANCE * 1e3:g} mm "
                              f"({verdict.depth * 1e3:.4g} mm) inside {box}, at a contact "
                              "feature")
    for found in (at_feature, away):
        if found is not None:
            report.violation("terrain penetration", *found)
