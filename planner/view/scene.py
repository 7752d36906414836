"""Meshcat scenes of scenarios, stances, support regions and plans.

``view = Viewer(scenario); view.show(q, stance); view.animate(plan); view.save_html(path)``.
The scene holds the terrain (boxes), the holds (spheres coloured by friction, or by use in a
plan), the robot's visual meshes (Pinocchio's Meshcat visualiser), and for the current stance
its contacts' friction cones (translucent, sized by μ), the support region's inner polygon
(filled) and outer polygon (outline) drawn under the robot, and the CM as a sphere with a
vertical line down to the region: green when in equilibrium, red when not.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path

import meshcat
import meshcat.animation
import meshcat.geometry as g
import numpy as np
import pinocchio as pin
from pinocchio.visualize import MeshcatVisualizer

from equilibrium import RegionStatus, TestSampleCache, project
from robots import Scenario, StanceKinematics

from ..plan import Plan
from .local_window import LocalWindow

CONE_HEIGHT: float = 0.08
"""Height (m) of the drawn friction cones (their radius is μ times it)."""

HOLD_RADIUS: float = 0.015
"""Radius (m) of the hold markers."""

CM_RADIUS: float = 0.025
"""Radius (m) of the CM marker."""

GREEN, RED = 0x22AA44, 0xDD2222


def _friction_colour(mu: float) -> int:
    """Blue (slippery, μ ≤ 0.3) to orange (grippy, μ ≥ 1.2)."""
    t = min(1.0, max(0.0, (mu - 0.3) / 0.9))
    r, gr, b = int(40 + 215 * t), int(90 + 60 * t), int(220 - 200 * t)
    return (r << 16) | (gr << 8) | b


def _translation(p) -> np.ndarray:
    T = np.eye(4)
    T[:3, 3] = p
    return T


def _align_y(axis: np.ndarray) -> np.ndarray:
    """Rotation taking +Y (Meshcat's cylinder axis) to ``axis``."""
    y = np.array([0.0, 1.0, 0.0])
    a = axis / np.linalg.norm(axis)
    v = np.cross(y, a)
    c = float(y @ a)
    if np.linalg.norm(v) < 1e-9:
        return np.eye(3) if c > 0 else np.diag([1.0, -1.0, -1.0])
    vx = pin.skew(v)
    return np.eye(3) + vx + vx @ vx * (1.0 / (1.0 + c))


class _StickFigure:
    """The robot drawn as one cylinder per link (joint to joint) and a sphere per joint: the
    light alternative to inlining its meshes (a few kB instead of megabytes, at the cost of
    looking like a stick figure). Mimics the part of Pinocchio's visualiser we use."""

    RADIUS = 0.012

    def __init__(self, robot, vis) -> None:
        self.robot = robot
        self.viewer = vis
        self.data = robot.model.createData()
        model = robot.model
        self.links = [(int(model.parents[j]), j) for j in range(2, model.njoints)]
        self.ends = list(robot.limb_frames.items())
        for _parent, child in self.links:
            length = float(np.linalg.norm(model.jointPlacements[child].translation))
            vis["robot"]["links"][f"l{child}"].set_object(
                g.Cylinder(max(length, 1e-3), self.RADIUS),
                g.MeshLambertMaterial(color=0xCC7733))
            vis["robot"]["joints"][f"j{child}"].set_object(
                g.Sphere(1.3 * self.RADIUS), g.MeshLambertMaterial(color=0x333333))
        for limb, _ in self.ends:
            vis["robot"]["ends"][limb].set_object(g.Sphere(1.6 * self.RADIUS),
                                                  g.MeshLambertMaterial(color=0x111111))
        vis["robot"]["base"].set_object(g.Box([0.12, 0.12, 0.06]),
                                        g.MeshLambertMaterial(color=0x335588))

    def display(self, q: np.ndarray) -> None:
        model, data, vis = self.robot.model, self.data, self.viewer
        pin.framesForwardKinematics(model, data, q)
        vis["robot"]["base"].set_transform(data.oMi[1].homogeneous)
        for parent, child in self.links:
            a, b = data.oMi[parent].translation, data.oMi[child].translation
            T = np.eye(4)
            if np.linalg.norm(b - a) > 1e-9:
                T[:3, :3] = _align_y(b - a)
            T[:3, 3] = 0.5 * (a + b)
            vis["robot"]["links"][f"l{child}"].set_transform(T)
            vis["robot"]["joints"][f"j{child}"].set_transform(_translation(b))
        for limb, f in self.ends:
            vis["robot"]["ends"][limb].set_transform(_translation(data.oMf[f].translation))


def scenario_from_plan(plan: Plan) -> Scenario:
    """A scenario holding a plan's robot and terrain (for viewing a plan file)."""
    from robots import Box, Goal, Hold, Terrain

    holds = tuple(Hold(tuple(h["position"]), tuple(h["normal"]), h["friction"],
                       h.get("max_normal_force"), yaw=float(h.get("yaw", 0.0)),
                       patch=None if h.get("patch") is None else tuple(
                           tuple(p) for p in h["patch"])) for h in plan.holds)
    boxes = tuple(Box(tuple(b["center"]), tuple(b["size"]), tuple(b.get("rotation", (0, 0, 0))),
                      b.get("name", "box")) for b in plan.boxes)
    first = {c["limb"]: c["hold"] for c in plan.stances[plan.steps[0].stance]}
    return Scenario(name=f"plan of {plan.robot}", robot_name=plan.robot,
                    terrain=Terrain(holds, boxes), start_stance=first, goal=Goal())


CAMERA_DISTANCE: float = 1.8
"""Camera distance from the start stance's holds, in multiples of their spread plus the robot's
longest limb reach (dimensionless)."""

CAMERA_SIDE: tuple[float, float, float] = (0.35, -1.0, 0.55)
"""Direction (world, unnormalised) the camera looks from, before the holds' facing direction is
added: from the side (−y), slightly ahead and above."""


class Viewer:
    """A Meshcat scene of one scenario (live or as static HTML).

    Args:
        scenario: the planning problem.
        serve: start a live server on 127.0.0.1 (``port`` 0 picks a free one).
    """

    def __init__(self, scenario: Scenario, *, serve: bool = False, port: int = 0,
                 light: bool = False):
        self.scenario = scenario
        self.robot = scenario.robot()
        self.window = LocalWindow()
        self.vis = meshcat.Visualizer(window=self.window)
        self.url = self.window.serve(port) if serve else ""
        self.light = light
        if light:
            self.viz: MeshcatVisualizer | _StickFigure = _StickFigure(self.robot, self.vis)
        else:
            self.viz = MeshcatVisualizer(self.robot.model, self.robot.collision_model,
                                         self.robot.visual_model)
            self.viz.initViewer(viewer=self.vis)
            self.viz.loadViewerModel(rootNodeName="robot")
        self._draw_terrain()
        self.frame_camera()
        self._stance_paths: list[str] = []
        self._region_cache: dict[tuple, tuple[np.ndarray, np.ndarray, TestSampleCache]] = {}

    # ------------------------------------------------------------------ static parts
    def _draw_terrain(self, used: set[int] | None = None) -> None:
        for i, box in enumerate(self.scenario.terrain.boxes):
            T = np.eye(4)
            T[:3, :3] = box.rotation_matrix()
            T[:3, 3] = box.center
            node = self.vis["terrain"][f"box{i}"]
            node.set_object(g.Box(list(box.size)), g.MeshLambertMaterial(
                color=0x999999, opacity=0.6, transparent=True))
            node.set_transform(T)
        for i, hold in enumerate(self.scenario.terrain.holds):
            colour = (0x222222 if used is not None and i not in used
                      else _friction_colour(hold.friction))
            node = self.vis["holds"][f"h{i}"]
            node.set_object(g.Sphere(HOLD_RADIUS), g.MeshLambertMaterial(color=colour))
            node.set_transform(_translation(hold.position))

    def frame_camera(self, contacts: Mapping[str, int] | None = None) -> None:
        """Aim the camera at a stance's holds (the scenario's start by default) from a distance
        that shows them and the robot: from the side and above on the ground, from the front of
        a wall (the holds' mean normal)."""
        contacts = self.scenario.start_stance if contacts is None else contacts
        holds = [self.scenario.terrain.hold(h) for h in contacts.values()]
        if not holds:
            return
        points = np.array([h.position for h in holds])
        target = points.mean(axis=0)
        size = float(np.max(np.linalg.norm(points - target, axis=1))) + max(
            self.robot.limb_reach.values())
        normal = np.mean([h.nu for h in holds], axis=0)
        facing = np.array([normal[0], normal[1], 0.0])
        direction = 2.0 * facing + np.array([CAMERA_SIDE[0], CAMERA_SIDE[1], CAMERA_SIDE[2]])
        direction /= np.linalg.norm(direction)
        offset = CAMERA_DISTANCE * size * direction
        self.vis["/Cameras/default"].set_transform(_translation(target))
        # The camera's own frame is three.js's (y up): world (x, y, z) is (x, z, -y) there.
        self.vis["/Cameras/default/rotated/<object>"].set_property(
            "position", [float(offset[0]), float(offset[2]), float(-offset[1])])

    def mark_used_holds(self, used: set[int]) -> None:
        """Colour the holds a plan uses by friction, the others dark."""
        self._draw_terrain(used)

    def _region(self, contacts: Mapping[str, int]):
        key = tuple(sorted(contacts.items()))
        if key not in self._region_cache:
            kin = StanceKinematics(self.robot, self.scenario.terrain, contacts)
            stance = kin.equilibrium_stance()
            res = project(stance, 1e-5)
            inner = res.inner if res.status is not RegionStatus.EMPTY else np.zeros((0, 2))
            self._region_cache[key] = (inner, res.outer, TestSampleCache(stance))
        return self._region_cache[key]

    def _draw_stance(self, path: str, contacts: Mapping[str, int]) -> float:
        """Cones and region of a stance under ``path``; returns the region's drawing height."""
        node = self.vis[path]
        holds = [self.scenario.terrain.hold(h) for h in contacts.values()]
        for limb, hold in zip(contacts, holds, strict=True):
            r = CONE_HEIGHT * max(hold.friction, 0.02)
            cone = node["cones"][limb]
            cone.set_object(g.Cylinder(CONE_HEIGHT, radiusTop=r, radiusBottom=0.0),
                            g.MeshLambertMaterial(color=0xFFAA00, opacity=0.35,
                                                  transparent=True))
            T = np.eye(4)
            T[:3, :3] = _align_y(hold.nu)
            T[:3, 3] = hold.r + 0.5 * CONE_HEIGHT * hold.nu
            cone.set_transform(T)
        inner, outer, _ = self._region(contacts)
        z = min(h.position[2] for h in holds) - 0.005
        if len(inner) >= 3:
            verts = np.column_stack([inner, np.full(len(inner), z)])
            centre = verts.mean(axis=0)
            allv = np.vstack([centre, verts])
            faces = np.array([[0, 1 + i, 1 + (i + 1) % len(inner)] for i in range(len(inner))])
            node["region_inner"].set_object(
                g.TriangularMeshGeometry(allv, faces),
                g.MeshBasicMaterial(color=GREEN, opacity=0.45, transparent=True))
            ring = np.column_stack([outer, np.full(len(outer), z + 0.001)])
            ring = np.vstack([ring, ring[:1]]).T
            node["region_outer"].set_object(g.Line(g.PointsGeometry(ring),
                                                   g.LineBasicMaterial(color=0x116622)))
        return z

    # ------------------------------------------------------------------ configurations
    def show(self, q: np.ndarray, stance: Mapping[str, int] | None = None) -> bool:
        """Display the robot at q with a stance's cones, region and CM; returns whether the
        CM is in equilibrium for that stance (``True`` with no stance)."""
        q = self.robot.check_q(q)
        self.viz.display(q)
        self.vis["stance"].delete()
        if stance is None:
            return True
        z = self._draw_stance("stance", stance)
        com = self.robot.com(q)
        ok = bool(self._region(stance)[2].contains(com[:2]))
        self._draw_cm("stance/cm", com, z, ok)
        return ok

    def _draw_cm(self, path: str, com: np.ndarray, z: float, ok: bool) -> None:
        colour = GREEN if ok else RED
        self.vis[path]["sphere"].set_object(g.Sphere(CM_RADIUS),
                                            g.MeshLambertMaterial(color=colour))
        self.vis[path]["sphere"].set_transform(_translation(com))
        line = np.array([[com[0], com[0]], [com[1], com[1]], [com[2], z]])
        self.vis[path]["line"].set_object(g.Line(g.PointsGeometry(line),
                                                 g.LineBasicMaterial(color=colour)))

    # ------------------------------------------------------------------ plans
    def animate(self, plan: Plan, speed: float = 1.0, fps: int = 30) -> int:
        """Animate a plan: the robot moves through every step, each stance's cones and
        region shown during its steps, the CM marker following (green in equilibrium).
        ``speed`` is in configurations per frame. Returns the number of frames."""
        if speed <= 0 or not math.isfinite(speed):
            raise ValueError(f"speed must be positive, got {speed!r}")
        self.mark_used_holds({c["hold"] for s in plan.stances for c in s})
        self.vis["stance"].delete()
        heights = []
        for i, contacts in enumerate(plan.stances):
            heights.append(self._draw_stance(f"plan_stances/s{i}",
                                             {c["limb"]: c["hold"] for c in contacts}))
        for colour, name in ((GREEN, "cm_ok"), (RED, "cm_bad")):
            self.vis["plan_cm"][name].set_object(g.Sphere(CM_RADIUS),
                                                 g.MeshLambertMaterial(color=colour))
        frames = []
        for step in plan.steps:
            path = step.path
            k = 0.0
            while k < len(path):
                frames.append((step.stance, path[int(k)]))
                k += speed
            frames.append((step.stance, path[-1]))
        anim = meshcat.animation.Animation(default_framerate=fps)
        viewer = self.viz.viewer
        for f, (stance_index, q) in enumerate(frames):
            here = {c["limb"]: c["hold"] for c in plan.stances[stance_index]}
            com = self.robot.com(q)
            ok = bool(self._region(here)[2].contains(com[:2]))
            with anim.at_frame(self.vis, f) as frame:
                self.viz.viewer = frame
                self.viz.display(q)
                for i in range(len(plan.stances)):
                    frame["plan_stances"][f"s{i}"].set_property("visible", "boolean",
                                                                i == stance_index)
                T = _translation(com)
                frame["plan_cm"]["cm_ok"].set_transform(T)
                frame["plan_cm"]["cm_bad"].set_transform(T)
                frame["plan_cm"]["cm_ok"].set_property("visible", "boolean", ok)
                frame["plan_cm"]["cm_bad"].set_property("visible", "boolean", not ok)
        self.viz.viewer = viewer
        self.viz.display(frames[0][1])
        self.vis.set_animation(anim, play=True, repetitions=0)
        return len(frames)

    # ------------------------------------------------------------------ output
    def save_html(self, path: str | Path) -> Path:
        """Write the scene (and its animation) as a self-contained HTML page."""
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(self.window.static_html(f"stanceplan: {self.scenario.name}"))
        return path

    def close(self) -> None:
        """Stop the live server, if any."""
        self.window.close()
