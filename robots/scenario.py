"""Scenarios: a robot, a terrain, a start stance and a goal, read from TOML or JSON files.

Format (TOML shown; JSON has the same structure)::

    name = "climber-wall"
    description = "..."            # optional
    robot = "climber"              # a name robots.load takes

    [terrain]
    generator = "climbing_wall"    # optional: climbing_wall, rough_slope, chimney, flat_ground,
                                   #   stairs
    seed = 3                       # generator seed (default 0)
    options = { steepness_deg = 80.0 }   # generator keyword arguments (optional)
    holds = [ {position = [x, y, z], normal = [nx, ny, nz], friction = 0.8,
               max_normal_force = 100.0, name = "extra",
               yaw = 0.0,                   # heading of a sole on it (rad, optional)
               patch = [[x, y, z], ...]} ]  # convex, counter-clockwise about the normal, in
                                            #   the hold's plane (m, optional); holds appended
    boxes = [ {center = [x, y, z], size = [sx, sy, sz], rotation = [rx, ry, rz]} ]

    [start]
    stance = { fl = 13, fr = "h2_3" }  # limb = hold index or hold name
    base_position = [0.3, 0.0, 0.6]    # initial guess of the base position (m)
    base_rotation = [0.0, 1.4, 0.0]    # initial guess, rotation vector (rad)

    [limb_holds]                       # optional: the holds a limb may use (names with
    left_hand = ["rail_*"]             #   shell-style wildcards, or indices; [] for none:
                                       #   the limb is never placed); others: any

    [goal]                             # one of:
    limb = "fl"                        #   a limb on a hold ...
    hold = 40
    cm_min = [-inf, -inf, 1.2]         #   ... or the CM inside a box (m); either bound optional
    cm_max = [inf, inf, inf]
"""

from __future__ import annotations

import copy
import difflib
import fnmatch
import json
import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from .exceptions import (
    ModelDataError,
    RobotFileError,
    ScenarioError,
    TerrainError,
    UnknownHold,
    UnknownLimb,
    UnknownRobot,
)
from .robot import Robot, load
from .terrain import GENERATORS, Box, Hold, Terrain, generator_options

SCENARIO_DIR = Path(__file__).resolve().parent / "scenarios"
"""Folder of the shipped scenarios (``NAME.toml``)."""

SUGGESTIONS: int = 3
"""How many of the nearest names an unknown hold name is answered with."""

SIMILARITY: float = 0.5
"""Least similarity (:class:`difflib.SequenceMatcher` ratio, 0–1) of a suggested name."""

SUGGESTIONS_LISTED_ALL: int = 30
"""Terrains with at most this many named holds list every name when one is unknown."""

_TOP = {"name", "description", "robot", "terrain", "start", "goal", "limb_holds"}
_TERRAIN = {"generator", "seed", "options", "holds", "boxes"}
_HOLD = {"position", "normal", "friction", "max_normal_force", "name", "yaw", "patch"}
_BOX = {"center", "size", "rotation", "name"}
_START = {"stance", "base_position", "base_rotation"}
_GOAL = {"limb", "hold", "cm_min", "cm_max"}


@dataclass(frozen=True)
class Goal:
    """A limb on a hold, or the CM in an axis-aligned box (bounds may be infinite)."""

    limb: str | None = None
    hold: int | None = None
    cm_min: tuple[float, float, float] = (-math.inf, -math.inf, -math.inf)
    cm_max: tuple[float, float, float] = (math.inf, math.inf, math.inf)

    @property
    def kind(self) -> str:
        """``"hold"`` or ``"cm"``."""
        return "hold" if self.limb is not None else "cm"

    def reached_by_cm(self, com: np.ndarray) -> bool:
        """Whether a CM position (m) lies in the goal box."""
        return bool(np.all(com >= np.array(self.cm_min)) and np.all(com <= np.array(self.cm_max)))

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        if self.kind == "hold":
            return {"limb": self.limb, "hold": self.hold}
        return {"cm_min": list(self.cm_min), "cm_max": list(self.cm_max)}


@dataclass
class Scenario:
    """A planning problem: robot, terrain, start stance, goal."""

    name: str
    robot_name: str
    terrain: Terrain
    start_stance: dict[str, int]
    goal: Goal
    base_position: np.ndarray = field(default_factory=lambda: np.zeros(3))
    base_rotation: np.ndarray = field(default_factory=lambda: np.zeros(3))
    description: str = ""
    source: str | None = None
    limb_holds: dict[str, frozenset[int]] = field(default_factory=dict)
    """Limb → the holds it may use (``[limb_holds]``); a limb not listed may use any."""
    data: dict[str, Any] | None = field(default=None, repr=False)
    """The plain-data form it was built from (``scenario_from_dict(data)`` rebuilds it)."""

    def source_data(self) -> dict[str, Any]:
        """The plain-data form (TOML/JSON structure) this scenario was read from."""
        if self.data is None:
            raise ScenarioError("built in code, not from a file: no plain-data form",
                                path=self.source)
        return copy.deepcopy(self.data)

    def allowed(self, limb: str, hold: int) -> bool:
        """Whether ``limb`` may use ``hold`` (``[limb_holds]``)."""
        holds = self.limb_holds.get(limb)
        return holds is None or hold in holds

    def robot(self) -> Robot:
        """The scenario's robot (loaded once per process)."""
        return load(self.robot_name)

    def initial_guess(self) -> np.ndarray:
        """Planner coordinates from the start guess and the reference joint posture."""
        robot = self.robot()
        x = robot.to_x(robot.q_ref)
        x[:3] = self.base_position
        x[3:6] = self.base_rotation
        return x


def _fail(msg: str, path: str | None, fld: str | None = None) -> ScenarioError:
    return ScenarioError(msg, path=path, field=fld)


def _check_keys(data: Any, allowed: set[str], where: str, path: str | None) -> dict:
    if not isinstance(data, dict):
        raise _fail("must be a table/object", path, where or None)
    unknown = sorted(set(data) - allowed)
    if unknown:
        prefix = f"{where}." if where else ""
        raise _fail(f"unknown field (expected one of {sorted(allowed)})", path,
                    f"{prefix}{unknown[0]}")
    return data


def _vector(value: Any, fld: str, path: str | None, allow_inf: bool = False) -> np.ndarray:
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        raise _fail(f"must be 3 numbers, got {value!r}", path, fld) from None
    if arr.shape != (3,) or (np.any(np.isnan(arr)) or (not allow_inf and
                                                        not np.all(np.isfinite(arr)))):
        raise _fail(f"must be 3 finite numbers, got {value!r}", path, fld)
    return arr


def _patch(value: Any, fld: str, path: str | None) -> tuple[tuple[float, float, float], ...]:
    if not isinstance(value, (list, tuple)) or len(value) < 3:
        raise _fail(f"must be a list of at least 3 points [x, y, z] (m), got {value!r}", path, fld)
    return tuple(tuple(float(c) for c in _vector(p, fld, path)) for p in value)  # type: ignore[misc]


def _hold_index(value: Any, terrain: Terrain, fld: str, path: str | None) -> int:
    if isinstance(value, str):
        for i, h in enumerate(terrain.holds):
            if h.name == value:
                return i
        names = [h.name for h in terrain.holds if h.name]
        close = difflib.get_close_matches(value, names, n=SUGGESTIONS, cutoff=SIMILARITY)
        listed = (", ".join(names) if len(names) <= SUGGESTIONS_LISTED_ALL
                  else f"{names[0]} … {names[-1]}" if names else "none named")
        raise _fail(f"no hold named {value!r} (the terrain has {len(terrain.holds)} holds: "
                    f"{listed}" + (f"; closest: {', '.join(close)}" if close else "")
                    + ("" if len(names) <= SUGGESTIONS_LISTED_ALL else
                       "; `stanceplan scenario show FILE --holds` lists them") + ")",
                    path, fld)
    if isinstance(value, bool) or not isinstance(value, int):
        raise _fail(f"must be a hold index or name, got {value!r}", path, fld)
    try:
        terrain.hold(value)
    except UnknownHold as exn:
        raise _fail(str(exn), path, fld) from None
    return value


def _limb_holds(raw: Any, robot: Robot, terrain: Terrain, path: str | None
                ) -> dict[str, frozenset[int]]:
    raw = _check_keys(raw, set(robot.limbs), "limb_holds", path)
    out = {}
    for limb, patterns in raw.items():
        fld = f"limb_holds.{limb}"
        if not isinstance(patterns, list):
            raise _fail("must be a list of hold names (wildcards allowed) or indices, or [] "
                        "(the limb is never placed)", path, fld)
        holds: set[int] = set()
        for pattern in patterns:
            if isinstance(pattern, str) and any(c in pattern for c in "*?["):
                found = {i for i, h in enumerate(terrain.holds)
                         if h.name and fnmatch.fnmatchcase(h.name, pattern)}
                if not found:
                    raise _fail(f"no hold name matches {pattern!r}", path, fld)
                holds |= found
            else:
                holds.add(_hold_index(pattern, terrain, fld, path))
        out[limb] = frozenset(holds)
    return out


def scenario_from_dict(data: Any, source: str | None = None) -> Scenario:
    """Build and validate a scenario from its plain-data form."""
    path = source
    data = _check_keys(data, _TOP, "", path)
    for key in ("name", "robot", "terrain", "start", "goal"):
        if key not in data:
            raise _fail("missing field", path, key)
    robot_name = data["robot"]
    if isinstance(robot_name, str) and robot_name.endswith(".toml"):
        # A robot file, relative to the scenario file; kept as an absolute path so that the
        # plain-data form (batch tasks) rebuilds the same scenario anywhere on this machine.
        robot_path = Path(robot_name).expanduser()
        if not robot_path.is_absolute() and source is not None:
            robot_path = Path(source).resolve().parent / robot_path
        robot_name = str(robot_path.resolve())
        data = {**data, "robot": robot_name}
    try:
        robot = load(robot_name) if isinstance(robot_name, str) else None
    except UnknownRobot as exn:
        raise _fail(str(exn), path, "robot") from None
    except (RobotFileError, ModelDataError) as exn:
        raise _fail(str(exn), path, "robot") from None
    if robot is None:
        raise _fail(f"must be a robot name, got {robot_name!r}", path, "robot")
    terrain = _terrain(data["terrain"], path)
    start = _check_keys(data["start"], _START, "start", path)
    if "stance" not in start:
        raise _fail("missing field", path, "start.stance")
    stance_raw = _check_keys(start["stance"], set(robot.limbs), "start.stance", path)
    if not stance_raw:
        raise _fail("a start stance needs at least one contact", path, "start.stance")
    stance = {limb: _hold_index(v, terrain, f"start.stance.{limb}", path)
              for limb, v in stance_raw.items()}
    if len(set(stance.values())) != len(stance):
        raise _fail("two limbs on the same hold", path, "start.stance")
    limb_holds = _limb_holds(data.get("limb_holds", {}), robot, terrain, path)
    for limb, h in stance.items():
        if limb in limb_holds and h not in limb_holds[limb]:
            raise _fail(f"{limb} stands on hold {terrain.holds[h].name or h!r}, which "
                        f"limb_holds.{limb} does not allow", path, f"start.stance.{limb}")
        if not robot.contact_geometry[limb].fits(terrain.holds[h]):
            raise _fail(f"the {robot.contact_geometry[limb].kind} contact of {limb} does not fit "
                        f"in the patch of hold {terrain.holds[h].name or h!r}", path,
                        f"start.stance.{limb}")
    goal_raw = _check_keys(data["goal"], _GOAL, "goal", path)
    if ("limb" in goal_raw or "hold" in goal_raw) and ("cm_min" in goal_raw
                                                       or "cm_max" in goal_raw):
        raise _fail("a goal is a limb on a hold ('limb', 'hold') or the CM in a box "
                    "('cm_min'/'cm_max'), not both", path, "goal")
    if "limb" in goal_raw or "hold" in goal_raw:
        if "limb" not in goal_raw or "hold" not in goal_raw:
            raise _fail("a hold goal needs both 'limb' and 'hold'", path, "goal")
        if goal_raw["limb"] not in robot.limbs:
            raise _fail(str(UnknownLimb(robot.name, str(goal_raw["limb"]), robot.limbs)), path,
                        "goal.limb")
        goal = Goal(limb=goal_raw["limb"],
                    hold=_hold_index(goal_raw["hold"], terrain, "goal.hold", path))
        if goal.limb in limb_holds and goal.hold not in limb_holds[goal.limb]:
            raise _fail(f"limb_holds.{goal.limb} does not allow the goal hold", path,
                        "goal.hold")
    elif "cm_min" in goal_raw or "cm_max" in goal_raw:
        lo = _vector(goal_raw.get("cm_min", [-math.inf] * 3), "goal.cm_min", path, True)
        hi = _vector(goal_raw.get("cm_max", [math.inf] * 3), "goal.cm_max", path, True)
        if np.any(lo > hi):
            raise _fail("cm_min must not exceed cm_max", path, "goal")
        goal = Goal(cm_min=(float(lo[0]), float(lo[1]), float(lo[2])),
                    cm_max=(float(hi[0]), float(hi[1]), float(hi[2])))
        holds = np.array([h.position for h in terrain.holds])
        gap = float(np.min(np.linalg.norm(holds - np.clip(holds, lo, hi), axis=1)))
        if gap > robot.cm_reach:
            raise _fail(f"the CM box is {gap:.2f} m from the nearest hold, and {robot.name}'s "
                        f"CM is never more than {robot.cm_reach:.2f} m from a hold it stands "
                        "on (Robot.cm_reach): no stance reaches it", path, "goal")
    else:
        raise _fail("needs 'limb' and 'hold', or 'cm_min'/'cm_max'", path, "goal")
    name = data["name"]
    if not isinstance(name, str) or not name:
        raise _fail("must be a non-empty string", path, "name")
    return Scenario(
        name=name, robot_name=robot.load_name, terrain=terrain, start_stance=stance, goal=goal,
        base_position=_vector(start.get("base_position", [0, 0, 0]), "start.base_position",
                              path),
        base_rotation=_vector(start.get("base_rotation", [0, 0, 0]), "start.base_rotation",
                              path),
        description=str(data.get("description", "")), source=source,
        limb_holds=limb_holds, data=copy.deepcopy(data))


def _terrain(raw: Any, path: str | None) -> Terrain:
    raw = _check_keys(raw, _TERRAIN, "terrain", path)
    holds: list[Hold] = []
    boxes: list[Box] = []
    if "generator" in raw:
        gen = raw["generator"]
        if gen not in GENERATORS:
            raise _fail(f"unknown generator {gen!r}; available: {', '.join(sorted(GENERATORS))}",
                        path, "terrain.generator")
        seed = raw.get("seed", 0)
        if isinstance(seed, bool) or not isinstance(seed, int):
            raise _fail(f"must be an integer, got {seed!r}", path, "terrain.seed")
        options = raw.get("options", {})
        if not isinstance(options, dict):
            raise _fail("must be a table", path, "terrain.options")
        known = generator_options(gen)
        unknown = [k for k in options if k not in known]
        if unknown:
            close = difflib.get_close_matches(unknown[0], list(known), n=1, cutoff=SIMILARITY)
            raise _fail(f"{gen} has no option {unknown[0]!r}"
                        + (f" (did you mean {close[0]!r}?)" if close else "")
                        + f"; its options: {', '.join(known)} (`stanceplan scenario "
                        "generators` lists their defaults)", path,
                        f"terrain.options.{unknown[0]}")
        try:
            t = GENERATORS[gen](seed, **options)
        except TypeError as exn:
            raise _fail(f"bad generator option: {exn}", path, "terrain.options") from None
        except TerrainError as exn:
            where = f"terrain.options.{exn.field}" if exn.field in options else "terrain.options"
            raise _fail(str(exn), path, where) from None
        except ValueError as exn:
            raise _fail(str(exn), path, "terrain.options") from None
        holds += t.holds
        boxes += t.boxes
    for i, h in enumerate(raw.get("holds", [])):
        h = _check_keys(h, _HOLD, f"terrain.holds[{i}]", path)
        for key in ("position", "normal", "friction"):
            if key not in h:
                raise _fail("missing field", path, f"terrain.holds[{i}].{key}")
        yaw = h.get("yaw", 0.0)
        if isinstance(yaw, bool) or not isinstance(yaw, (int, float)) or not math.isfinite(yaw):
            raise _fail(f"must be a finite number (rad), got {yaw!r}", path,
                        f"terrain.holds[{i}].yaw")
        patch = h.get("patch")
        if patch is not None:
            patch = _patch(patch, f"terrain.holds[{i}].patch", path)
        try:
            holds.append(Hold(tuple(_vector(h["position"], f"terrain.holds[{i}].position",
                                            path)),
                              tuple(_vector(h["normal"], f"terrain.holds[{i}].normal", path)),
                              h["friction"], h.get("max_normal_force"), str(h.get("name", "")),
                              yaw=float(yaw), patch=patch))
        except TerrainError as exn:
            where = f"terrain.holds[{i}].{exn.field}" if exn.field else f"terrain.holds[{i}]"
            raise _fail(str(exn), path, where) from None
        except ValueError as exn:
            if isinstance(exn, ScenarioError):
                raise
            raise _fail(str(exn), path, f"terrain.holds[{i}]") from None
    for i, b in enumerate(raw.get("boxes", [])):
        b = _check_keys(b, _BOX, f"terrain.boxes[{i}]", path)
        for key in ("center", "size"):
            if key not in b:
                raise _fail("missing field", path, f"terrain.boxes[{i}].{key}")
        try:
            boxes.append(Box(tuple(b["center"]), tuple(b["size"]),
                             tuple(b.get("rotation", (0.0, 0.0, 0.0))), str(b.get("name", "box"))))
        except (ValueError, TypeError) as exn:
            raise _fail(str(exn), path, f"terrain.boxes[{i}]") from None
    if not holds:
        raise _fail("the terrain has no holds", path, "terrain")
    return Terrain(tuple(holds), tuple(boxes))


def available_scenarios() -> list[str]:
    """Names of the shipped scenarios."""
    return sorted(p.stem for p in SCENARIO_DIR.glob("*.toml"))


def _read(name_or_path: str | Path) -> tuple[Any, Path]:
    """A scenario file's plain data and path (a shipped scenario by name, or a file)."""
    text = str(name_or_path)
    path = Path(text)
    if not path.exists() and (SCENARIO_DIR / f"{text}.toml").exists():
        path = SCENARIO_DIR / f"{text}.toml"
    if not path.exists():
        raise ScenarioError(f"no scenario {text!r}: not a file, and not one of "
                            f"{', '.join(available_scenarios())}")
    try:
        raw = path.read_bytes()
    except OSError as exn:
        raise ScenarioError(f"cannot read: {exn.strerror or exn}", path=str(path)) from None
    try:
        data = json.loads(raw) if path.suffix.lower() == ".json" else tomllib.loads(raw.decode())
    except (json.JSONDecodeError, tomllib.TOMLDecodeError, UnicodeDecodeError) as exn:
        raise ScenarioError(f"malformed file: {exn}", path=str(path)) from None
    return data, path


def load_scenario(name_or_path: str | Path) -> Scenario:
    """A shipped scenario by name, or a scenario file (``.toml`` or ``.json``)."""
    data, path = _read(name_or_path)
    return scenario_from_dict(data, str(path))


def load_terrain(name_or_path: str | Path) -> Terrain:
    """Only the terrain of a scenario file (its ``[terrain]`` table), whatever the rest holds:
    what a user fixing a start stance's or a goal's hold name needs to list the holds."""
    data, path = _read(name_or_path)
    if not isinstance(data, dict) or "terrain" not in data:
        raise _fail("missing field", str(path), "terrain")
    return _terrain(data["terrain"], str(path))
