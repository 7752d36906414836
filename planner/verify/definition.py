"""The robot's own definition against the plan's copy of it.

A plan carries what ``verify`` needs to rebuild the robot: the URDF and SRDF paths, each limb's
contact geometry (a foot sphere, a sole's corners), the frames added to the URDF and the
reference posture. Rule 1 checks the contacts on that geometry and rule 2 the self pairs the
SRDF and the posture leave, so none of it may be taken on the plan's word: a plan whose soles
were drawn three times larger certified a margin the real soles do not have. The robot's
definition is the reference: its catalogue entry (:data:`robots.catalog.CATALOG`) or its robot
file (read by :func:`robots.robot_file.load_robot_file`, the file's own parser; a shipped one
by name from :data:`robots.paths.ROBOT_FILES`), its URDF and SRDF compared by content (a plan
made in another checkout names its own copy of them). A limb the definition gives as a bare
frame touches with the URDF's collision sphere on that frame (the one containing the frame's
origin), found here on the verifier's own model. Every difference is a ``model`` violation,
and so is a definition that does not load.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ..plan import Plan
from .model import VerifyModel
from .report import VerifyReport

DEFINITION_TOLERANCE: float = 1e-9
"""Largest difference (m) between a contact point, sphere radius or frame offset of the plan
and the robot's definition (the plan writes them to round-off)."""


def _definition(name: str):
    """The robot's spec (catalogue entry or robot file), by the plan's ``robot``."""
    from robots.catalog import CATALOG
    from robots.paths import ROBOT_FILES
    from robots.robot_file import load_robot_file

    if name.endswith(".toml"):
        return load_robot_file(name)
    if name in CATALOG:
        return CATALOG[name]
    if (ROBOT_FILES / f"{name}.toml").is_file():
        return load_robot_file(ROBOT_FILES / f"{name}.toml")
    raise LookupError(f"no catalogued robot or robot file {name!r}")


def with_definition_files(plan: Plan, report: VerifyReport) -> Plan:
    """``plan`` as the model is rebuilt from it: the robot's own URDF and SRDF files when the
    plan's have the same content, and always its package folders (meshes are looked up there,
    and a copied URDF's relative mesh paths would otherwise resolve next to the copy); the
    robot's reference posture when the plan records none (files written before plans recorded
    it: the self pairs in contact are then judged at the robot's posture, not the neutral
    one; noted). :func:`check_definition` compares the plan as written."""
    import dataclasses

    try:
        spec = _definition(plan.robot)
    except (LookupError, OSError, ValueError):
        return plan  # check_definition reports it
    changes: dict = {"package_dirs": list(spec.package_dirs())}
    if _same_file(plan.urdf, spec.urdf_path()):
        changes["urdf"] = str(spec.urdf_path())
    srdf = spec.srdf_path()
    if srdf is not None and _same_file(plan.srdf, srdf):
        changes["srdf"] = str(srdf)
    if plan.reference is None and not plan.reference_joints and (
            spec.reference is not None or spec.reference_joints):
        report.notes.append(f"reference posture: not recorded in the plan; {spec.name}'s "
                            f"({spec.reference or 'neutral'}) used")
        changes.update(reference=spec.reference, reference_joints=dict(spec.reference_joints))
    return dataclasses.replace(plan, **changes)


def _frame_sphere(vm: VerifyModel, frame: str) -> tuple[np.ndarray, float]:
    """A bare frame's contact: the collision sphere on its joint that contains its origin
    (centre in the frame, radius), else the origin itself."""
    model = vm.model
    if not model.existFrame(frame):
        return np.zeros(3), 0.0
    f = model.frames[model.getFrameId(frame)]
    for g in vm.geometry.geometryObjects:
        if g.parentJoint != f.parentJoint or type(g.geometry).__name__ != "Sphere":
            continue
        centre = (f.placement.inverse() * g.placement).translation
        if float(np.linalg.norm(centre)) <= g.geometry.radius:
            return np.asarray(centre, dtype=float), float(g.geometry.radius)
    return np.zeros(3), 0.0


def _same_file(a: str | None, b: Path | None) -> bool:
    """Whether the plan's file is the definition's: the same path, or the same bytes (a plan
    made in another checkout or installation names its own copy of the robot's files)."""
    if a is None or b is None:
        return a is None and b is None
    pa, pb = Path(a), Path(b)
    if pa.resolve() == pb.resolve():
        return True
    try:
        return pa.read_bytes() == pb.read_bytes()
    except OSError:
        return False


def check_definition(plan: Plan, vm: VerifyModel, report: VerifyReport) -> None:
    """Compare the plan's robot files, contact geometry, added frames and reference posture
    with its robot's definition; record each difference in ``report``."""
    try:
        spec = _definition(plan.robot)
    except (LookupError, OSError, ValueError) as exn:
        report.violation("model", 1.0, f"robot {plan.robot!r}: its definition does not load "
                                       f"({exn}): the plan's contact geometry, SRDF and "
                                       "reference posture cannot be checked")
        return
    name = spec.name
    if not _same_file(plan.urdf, spec.urdf_path()):
        report.violation("model", 1.0, f"urdf: {plan.urdf} is not {name}'s "
                                       f"({spec.urdf_path()})")
    if not _same_file(plan.srdf, spec.srdf_path()):
        report.violation("model", 1.0, f"srdf: {plan.srdf} is not {name}'s "
                                       f"({spec.srdf_path()})")
    recorded = plan.reference is not None or bool(plan.reference_joints)  # else the robot's
    if recorded and (plan.reference != spec.reference or dict(plan.reference_joints) != dict(
            spec.reference_joints)):
        report.violation("model", 1.0, f"reference posture: {plan.reference!r} "
                                       f"{dict(plan.reference_joints)} is not {name}'s "
                                       f"({spec.reference!r} {dict(spec.reference_joints)})")
    frames = {k: (str(v["parent"]), np.asarray(v["offset"], dtype=float))
              for k, v in plan.extra_frames.items()}
    own = {k: (p, np.asarray(o, dtype=float)) for k, (p, o) in spec.extra_frames.items()}
    if frames.keys() != own.keys() or any(
            frames[k][0] != own[k][0] or frames[k][1].shape != own[k][1].shape
            or np.max(np.abs(frames[k][1] - own[k][1])) > DEFINITION_TOLERANCE for k in own):
        report.violation("model", 1.0, f"extra_frames: not {name}'s")
    for limb in plan.limbs:
        entry = spec.limbs.get(limb)
        if entry is None:
            report.violation("model", 1.0, f"limbs.{limb}: {name} has no such limb (its limbs: "
                                           f"{', '.join(spec.limbs)})")
            continue
        if isinstance(entry, str):
            centre, radius = _frame_sphere(vm, entry)
            frame, points = entry, centre.reshape(1, 3)
        else:
            frame, radius = entry.frame, float(entry.radius)
            points = np.array(entry.points, dtype=float).reshape(-1, 3)
        ours = plan.contact_geometry(limb)
        a = ours.local_points
        if ours.frame != frame:
            what = f"frame {ours.frame}, not {frame}"
        elif a.shape != points.shape:
            what = f"{len(a)} points, not {len(points)}"
        elif np.max(np.abs(a - points)) > DEFINITION_TOLERANCE:
            what = (f"points up to {np.max(np.linalg.norm(a - points, axis=1)):.3g} m from "
                    f"{name}'s")
        elif abs(ours.radius - radius) > DEFINITION_TOLERANCE:
            what = f"radius {ours.radius:g} m, not {radius:g} m"
        else:
            report.measure("model", 0.0)
            continue
        report.violation("model", 1.0, f"limbs.{limb}: the plan's contact geometry is not "
                                       f"{name}'s: {what}")
