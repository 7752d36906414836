"""A plan: the sequence of stances and, per step, a configuration path; as a JSON file.

The file is self-contained, so that anyone can check it with Pinocchio alone::

    {"robot": "climber", "urdf": "/abs/path/climber.urdf",       # free-flyer root joint
     "mass": 7.0, "gravity": [0, 0, -9.81],
     "holds": [{"position", "normal", "friction", "max_normal_force"}, ...],
     "boxes": [{"center", "size", "rotation"}, ...],               # obstacles
     "limbs": {"fl": "fl_foot", ...},                              # limb -> frame
     "stances": [[{"limb": "fl", "hold": 3}, ...], ...],           # hold: index into holds
     "steps": [{"stance": 0, "path": [q, q, ...]}, ...],           # q: Pinocchio order
     "package_dirs": [...], "srdf": "/abs/path.srdf",              # to rebuild the model
     "ignored_pairs": [["link_a_0", "link_b_0"], ...],             # self pairs not checked
     "extra_frames": {"name": {"parent": "frame", "offset": [x, y, z]}},  # contact frames
     "resolution": 0.05, "stats": {...}}

q is (base position, base quaternion x y z w, joints in model order); consecutive steps share
their boundary configuration.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import PlanFileError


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


@dataclass
class PlanStep:
    """One step: a stance (index into :attr:`Plan.stances`) and its configuration path."""

    stance: int
    path: list[np.ndarray]


@dataclass
class Plan:
    """A multi-step plan (see the module docstring for the file format)."""

    robot: str
    urdf: str
    mass: float
    gravity: list[float]
    holds: list[dict[str, Any]]
    limbs: dict[str, str]
    stances: list[list[dict[str, Any]]]
    steps: list[PlanStep]
    boxes: list[dict[str, Any]] = field(default_factory=list)
    package_dirs: list[str] = field(default_factory=list)
    srdf: str | None = None
    ignored_pairs: list[list[str]] = field(default_factory=list)
    extra_frames: dict[str, dict[str, Any]] = field(default_factory=dict)
    resolution: float = 0.05
    stats: dict[str, Any] = field(default_factory=dict)

    @property
    def stance_changes(self) -> int:
        """Number of stance switches along the plan."""
        return max(0, len(self.steps) - 1)

    def configurations(self) -> list[tuple[int, np.ndarray]]:
        """(stance index, q) of every configuration, in order."""
        return [(s.stance, q) for s in self.steps for q in s.path]

    def to_dict(self) -> dict[str, Any]:
        """The file form."""
        return {"robot": self.robot, "urdf": self.urdf, "mass": self.mass,
                "gravity": list(self.gravity), "holds": self.holds, "boxes": self.boxes,
                "limbs": self.limbs, "stances": self.stances,
                "steps": [{"stance": s.stance, "path": [np.asarray(q).tolist() for q in s.path]}
                          for s in self.steps],
                "package_dirs": self.package_dirs, "srdf": self.srdf,
                "ignored_pairs": self.ignored_pairs, "extra_frames": self.extra_frames,
                "resolution": self.resolution, "stats": self.stats}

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
            stances = [list(s) for s in data["stances"]]
            for i, s in enumerate(stances):
                for c in s:
                    if not isinstance(c, dict) or set(c) != {"limb", "hold"}:
                        raise PlanFileError(f"stances[{i}]: contacts are {{limb, hold}}",
                                            path=where)
                    if c["limb"] not in data["limbs"]:
                        raise PlanFileError(f"stances[{i}]: unknown limb {c['limb']!r}",
                                            path=where)
                    if not isinstance(c["hold"], int) or not 0 <= c["hold"] < len(holds):
                        raise PlanFileError(f"stances[{i}]: bad hold {c['hold']!r}", path=where)
            steps = []
            for i, s in enumerate(data["steps"]):
                if not 0 <= int(s["stance"]) < len(stances):
                    raise PlanFileError(f"steps[{i}]: bad stance index {s['stance']!r}",
                                        path=where)
                path = [np.asarray(q, dtype=float) for q in s["path"]]
                if not path:
                    raise PlanFileError(f"steps[{i}]: empty path", path=where)
                for q in path:
                    if q.ndim != 1 or len(q) != len(path[0]) or not np.all(np.isfinite(q)):
                        raise PlanFileError(f"steps[{i}]: a configuration is malformed",
                                            path=where)
                steps.append(PlanStep(int(s["stance"]), path))
            resolution = float(data.get("resolution", 0.05))
            if not (resolution > 0 and math.isfinite(resolution)):
                raise PlanFileError("resolution must be positive", path=where)
            return cls(robot=str(data["robot"]), urdf=str(data["urdf"]),
                       mass=float(data["mass"]), gravity=[float(g) for g in data["gravity"]],
                       holds=holds, limbs=dict(data["limbs"]), stances=stances, steps=steps,
                       boxes=list(data.get("boxes", [])),
                       package_dirs=[str(d) for d in data.get("package_dirs", [])],
                       srdf=data.get("srdf"),
                       ignored_pairs=[list(p) for p in data.get("ignored_pairs", [])],
                       extra_frames=dict(data.get("extra_frames", {})),
                       resolution=resolution,
                       stats=dict(data["stats"]))
        except PlanFileError:
            raise
        except (KeyError, TypeError, ValueError) as exn:
            raise PlanFileError(f"malformed plan: {exn}", path=where) from None
