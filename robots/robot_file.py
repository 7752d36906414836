"""Robot files: bring your own URDF (a TOML file accepted wherever a robot name is).

Format::

    name = "go2"                                  # required
    description = "Unitree Go2 (15 kg)"           # optional
    urdf = "package://go2_description/urdf/go2.urdf"   # required: a path relative to this file,
                                                  #   an absolute path, or a package:// URI
    srdf = "package://go2_description/srdf/go2.srdf"   # optional (postures, disabled pairs)
    package_dirs = ["../my_meshes"]               # optional, relative to this file; then
                                                  #   example-robot-data's robots and share
                                                  #   folders
    reference = "standing"                        # optional: an SRDF posture (needs srdf)
    reference_joints = { FL_calf_joint = -1.5 }   # optional: joint values (rad, m) over it,
                                                  #   within the joints' limits; the rest of
                                                  #   the posture (the SRDF's, else the
                                                  #   neutral zeros) is clipped into them

    [limbs.fl]                                    # one table per limb
    frame = "FL_foot"                             # required: the end frame
    radius = 0.022                                # point contact: foot sphere radius (m);
                                                  #   omitted: the collision sphere on the
                                                  #   frame, if any, else a bare point
    points = [[0, 0, 0]]                          # optional: the point in the frame (m), or
                                                  #   ≥ 3 sole corners (a surface contact)

    [torque_limits]                               # optional: the joint-torque limits of the
                                                  #   torque test (robots.torques)
    scale = 0.5                                   # optional: the URDF's effort limits × scale
                                                  #   (dimensionless, > 0; default 1)
    joints = { fl_knee = 4.0 }                    # optional: N·m (N for a prismatic joint) per
                                                  #   joint, instead of the scaled URDF value

With a ``[torque_limits]`` table every actuated joint must end with a positive finite limit:
a joint whose URDF effort is missing (0) needs an entry in ``joints``; negative, zero or
non-finite values and unknown joints are errors. The limits are resolved here, joint → N·m, in
:attr:`RobotFileSpec.torque_limits`.

Errors name the file and the field (``go2.toml: limbs.fl.frame: no frame 'FL_fot'; frames:
...``) and are :class:`robots.RobotFileError`.
"""

from __future__ import annotations

import math
import tomllib
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pinocchio as pin

from .catalog import RobotSpec
from .contact_model import ContactGeometry
from .exceptions import ModelDataError, RobotFileError
from .paths import example_robot_data_robots, example_robot_data_share
from .torques import UNLIMITED_EFFORT, actuated_joints

_TOP = {"name", "description", "urdf", "srdf", "package_dirs", "reference", "reference_joints",
        "limbs", "torque_limits"}
_LIMB = {"frame", "radius", "points"}
_TORQUE = {"scale", "joints"}

@dataclass(frozen=True)
class RobotFileSpec(RobotSpec):
    """A :class:`RobotSpec` read from a robot file, with what only robot files say."""

    torque_limits: dict[str, float] | None = None
    """Joint → torque limit (N·m) of every actuated joint, from ``[torque_limits]``; ``None``:
    the file has none (the torque test then uses the URDF's effort limits)."""

FRAMES_LISTED: int = 30
"""How many frame names an unknown-frame error lists at most."""


def _fail(path: Path, fld: str | None, message: str) -> RobotFileError:
    return RobotFileError(message, path=str(path), field=fld)


def _resolve(value: Any, fld: str, path: Path, package_dirs: list[Path]) -> Path:
    if not isinstance(value, str) or not value:
        raise _fail(path, fld, f"must be a path or a package:// URI, got {value!r}")
    if value.startswith("package://"):
        rest = value[len("package://"):]
        for d in package_dirs:
            if (d / rest).is_file():
                return (d / rest).resolve()
        raise _fail(path, fld, f"{value} not found in the package folders "
                               f"({', '.join(map(str, package_dirs))})")
    p = Path(value)
    p = p if p.is_absolute() else path.parent / p
    if not p.is_file():
        raise _fail(path, fld, f"no file {p}")
    return p.resolve()


def _limb(name: str, raw: Any, path: Path) -> tuple[str, dict[str, Any]]:
    where = f"limbs.{name}"
    if not isinstance(raw, dict):
        raise _fail(path, where, "must be a table with at least 'frame'")
    unknown = sorted(set(raw) - _LIMB)
    if unknown:
        raise _fail(path, f"{where}.{unknown[0]}", f"unknown field (expected one of "
                                                   f"{sorted(_LIMB)})")
    if "frame" not in raw or not isinstance(raw["frame"], str):
        raise _fail(path, f"{where}.frame", "missing: the limb's end frame (contact geometry "
                                            "is given in it)")
    return raw["frame"], raw


def load_robot_file(file: str | Path) -> RobotFileSpec:
    """Read and check a robot file; the :class:`RobotSpec` :class:`robots.Robot` builds from."""
    path = Path(file).expanduser()
    try:
        data = tomllib.loads(path.read_text())
    except OSError as exn:
        raise _fail(path, None, f"cannot read: {exn.strerror or exn}") from None
    except (tomllib.TOMLDecodeError, UnicodeDecodeError) as exn:
        raise _fail(path, None, f"malformed TOML: {exn}") from None
    path = path.resolve()
    unknown = sorted(set(data) - _TOP)
    if unknown:
        raise _fail(path, unknown[0], f"unknown field (expected one of {sorted(_TOP)})")
    for key in ("name", "urdf", "limbs"):
        if key not in data:
            raise _fail(path, key, "missing field")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise _fail(path, "name", "must be a non-empty string")
    dirs_raw = data.get("package_dirs", [])
    if not isinstance(dirs_raw, list) or not all(isinstance(d, str) for d in dirs_raw):
        raise _fail(path, "package_dirs", "must be a list of folder paths")
    package_dirs = [(Path(d) if Path(d).is_absolute() else path.parent / d).resolve()
                    for d in dirs_raw]
    for d, raw in zip(package_dirs, dirs_raw, strict=True):
        if not d.is_dir():
            raise _fail(path, "package_dirs", f"no folder {raw!r} ({d})")
    search = [*package_dirs, example_robot_data_robots(), example_robot_data_share()]
    urdf = _resolve(data["urdf"], "urdf", path, search)
    srdf = _resolve(data["srdf"], "srdf", path, search) if "srdf" in data else None
    reference = data.get("reference")
    if reference is not None and not isinstance(reference, str):
        raise _fail(path, "reference", "must be the name of an SRDF posture")
    if reference is not None and srdf is None:
        raise _fail(path, "reference", f"names an SRDF posture ({reference!r}) but the file has "
                                       "no srdf: give srdf = ..., or set the posture's joints "
                                       "in reference_joints")
    joints = data.get("reference_joints", {})
    if not isinstance(joints, dict) or not all(
            isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)
            for v in joints.values()):
        raise _fail(path, "reference_joints", "must be a table of joint name = finite value")
    limbs_raw = data["limbs"]
    if not isinstance(limbs_raw, dict) or not limbs_raw:
        raise _fail(path, "limbs", "needs at least one limb table ([limbs.NAME], frame = ...)")
    try:
        model = pin.buildModelFromUrdf(str(urdf), pin.JointModelFreeFlyer())
    except (RuntimeError, ValueError) as exn:
        raise _fail(path, "urdf", f"cannot build a model from {urdf}: {exn}") from None
    frames = [f.name for f in model.frames]
    bodies = [f.name for f in model.frames if f.type in (pin.FrameType.BODY,
                                                         pin.FrameType.OP_FRAME)]
    limbs: dict[str, str | ContactGeometry] = {}
    owner: dict[str, str] = {}  # end frame → the limb that has it
    for limb, raw in limbs_raw.items():
        frame, spec = _limb(limb, raw, path)
        if frame in owner:
            raise _fail(path, f"limbs.{limb}.frame", f"{frame!r} is already limb "
                                                     f"{owner[frame]}'s end frame: each limb "
                                                     "needs its own")
        owner[frame] = limb
        if frame not in frames:
            listed = ", ".join(bodies[:FRAMES_LISTED]) + (" ..." if len(bodies) > FRAMES_LISTED
                                                          else "")
            raise _fail(path, f"limbs.{limb}.frame", f"no frame {frame!r}; body frames: "
                                                     f"{listed}")
        if "radius" not in spec and "points" not in spec:
            limbs[limb] = frame  # the collision sphere on the frame, if any (Robot finds it)
            continue
        radius = spec.get("radius", 0.0)
        if isinstance(radius, bool) or not isinstance(radius, (int, float)):
            raise _fail(path, f"limbs.{limb}.radius", f"must be a number (m), got {radius!r}")
        points = spec.get("points", [[0.0, 0.0, 0.0]])
        try:
            limbs[limb] = ContactGeometry(frame, tuple(tuple(float(v) for v in p)  # type: ignore[misc]
                                                       for p in points), float(radius))
        except (TypeError, ValueError) as exn:
            raise _fail(path, f"limbs.{limb}.points", f"must be lists of 3 numbers: {exn}") \
                from None
        except ModelDataError as exn:
            raise _fail(path, f"limbs.{limb}", str(exn)) from None
    torque_limits = (_torque_limits(data["torque_limits"], model, path)
                     if "torque_limits" in data else None)
    return RobotFileSpec(name=name, urdf=str(urdf), srdf=None if srdf is None else str(srdf),
                     limbs=limbs, reference=reference, own=False,
                     description=str(data.get("description", f"robot file {path.name}")),
                     extra_package_dirs=tuple(str(d) for d in package_dirs),
                     reference_joints={k: float(v) for k, v in joints.items()},
                     source=str(path), torque_limits=torque_limits)


def _number(value: Any) -> bool:
    return isinstance(value, (int, float)) and not isinstance(value, bool)


def _torque_limits(raw: Any, model: pin.Model, path: Path) -> dict[str, float]:
    """``[torque_limits]`` → joint → N·m for every actuated joint (model order)."""
    if not isinstance(raw, dict):
        raise _fail(path, "torque_limits", "must be a table (scale = ..., joints = {...})")
    unknown = sorted(set(raw) - _TORQUE)
    if unknown:
        raise _fail(path, f"torque_limits.{unknown[0]}", f"unknown field (expected one of "
                                                         f"{sorted(_TORQUE)})")
    scale = raw.get("scale", 1.0)
    if not _number(scale) or not math.isfinite(scale) or scale <= 0:
        raise _fail(path, "torque_limits.scale", f"must be a positive number, got {scale!r}")
    given = raw.get("joints", {})
    if not isinstance(given, dict):
        raise _fail(path, "torque_limits.joints", "must be a table of joint name = N·m")
    joints = actuated_joints(model)
    names = [n for n, _ in joints]
    for joint, value in given.items():
        where = f"torque_limits.joints.{joint}"
        if joint not in names:
            raise _fail(path, where, f"no joint {joint!r}; joints: {', '.join(names)}")
        if not _number(value) or not math.isfinite(value) or value <= 0:
            raise _fail(path, where, f"must be a positive torque limit (N·m), got {value!r}")
    out: dict[str, float] = {}
    for joint, iv in joints:
        if joint in given:
            out[joint] = float(given[joint])
            continue
        effort = float(model.effortLimit[iv])
        if not (math.isfinite(effort) and 0 < effort < UNLIMITED_EFFORT):
            raise _fail(path, "torque_limits.joints", f"no limit for joint {joint!r}: its URDF "
                                                      f"effort is missing ({effort:g}); give "
                                                      "one here (N·m)")
        out[joint] = float(scale) * effort
    return out
