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
    reference = "standing"                        # optional: an SRDF posture
    reference_joints = { FL_calf_joint = -1.5 }   # optional: joint values (rad, m) over it

    [limbs.fl]                                    # one table per limb
    frame = "FL_foot"                             # required: the end frame
    radius = 0.022                                # point contact: foot sphere radius (m);
                                                  #   omitted: the collision sphere on the
                                                  #   frame, if any, else a bare point
    points = [[0, 0, 0]]                          # optional: the point in the frame (m), or
                                                  #   ≥ 3 sole corners (a surface contact)

Errors name the file and the field (``go2.toml: limbs.fl.frame: no frame 'FL_fot'; frames:
...``) and are :class:`robots.RobotFileError`.
"""

from __future__ import annotations

import math
import tomllib
from pathlib import Path
from typing import Any

import pinocchio as pin

from .catalog import RobotSpec
from .contact_model import ContactGeometry
from .exceptions import ModelDataError, RobotFileError
from .paths import example_robot_data_robots, example_robot_data_share

_TOP = {"name", "description", "urdf", "srdf", "package_dirs", "reference", "reference_joints",
        "limbs"}
_LIMB = {"frame", "radius", "points"}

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


def load_robot_file(file: str | Path) -> RobotSpec:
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
    for limb, raw in limbs_raw.items():
        frame, spec = _limb(limb, raw, path)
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
    return RobotSpec(name=name, urdf=str(urdf), srdf=None if srdf is None else str(srdf),
                     limbs=limbs, reference=reference, own=False,
                     description=str(data.get("description", f"robot file {path.name}")),
                     extra_package_dirs=tuple(str(d) for d in package_dirs),
                     reference_joints={k: float(v) for k, v in joints.items()},
                     source=str(path))
