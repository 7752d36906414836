"""Self-collision and robot–terrain collision checks (Pinocchio with its coal backend).

The robot's collision geometry (SRDF-disabled pairs removed) is joined with the terrain's
boxes; robot–terrain pairs are added for every robot geometry. For a stance, the terrain pairs
of each contact limb's last body (the one carrying its end-effector, and any body below it,
such as a gripper's fingers) are switched off: that body touches the terrain at its hold by
design.
"""

from __future__ import annotations

from collections.abc import Iterable

import coal
import numpy as np
import pinocchio as pin

from .robot import Robot
from .terrain import Terrain


def _subtree(robot: Robot, joint: int) -> set[int]:
    """``joint`` and every joint below it (a hand's fingers, say)."""
    out = {joint}
    for j in range(joint + 1, robot.model.njoints):
        if robot.model.parents[j] in out:
            out.add(j)
    return out


class CollisionChecker:
    """Collision queries for one robot in one terrain.

    Args:
        robot: the robot.
        terrain: obstacles (boxes).
    """

    def __init__(self, robot: Robot, terrain: Terrain):
        self.robot = robot
        gm = robot.collision_model.clone()
        self.self_pairs = len(gm.collisionPairs)
        robot_geoms = list(range(gm.ngeoms))
        self.terrain_geoms: list[int] = []
        for box in terrain.boxes:
            placement = pin.SE3(box.rotation_matrix(), np.array(box.center))
            obj = pin.GeometryObject(f"terrain_{box.name}", 0, 0, placement,
                                     coal.Box(*box.size))
            self.terrain_geoms.append(gm.addGeometryObject(obj))
        for t in self.terrain_geoms:
            for g in robot_geoms:
                gm.addCollisionPair(pin.CollisionPair(g, t))
        self.geometry_model = gm
        self.geometry_data = pin.GeometryData(gm)
        self._data = robot.model.createData()
        self._pair_index = {(p.first, p.second): k for k, p in enumerate(gm.collisionPairs)}
        # Geometries of each limb's end-effector body.
        self.limb_bodies: dict[str, list[int]] = {}
        for limb, fid in robot.limb_frames.items():
            subtree = _subtree(robot, robot.model.frames[fid].parentJoint)
            self.limb_bodies[limb] = [g for g in robot_geoms
                                      if gm.geometryObjects[g].parentJoint in subtree]
        self._active_contacts: frozenset[str] | None = None
        self.checks = 0

    def set_contacts(self, limbs: Iterable[str]) -> None:
        """Ignore terrain contact for these limbs' end bodies (those in contact)."""
        limbs = frozenset(limbs)
        if limbs == self._active_contacts:
            return
        gd = self.geometry_data
        for k in range(len(self.geometry_model.collisionPairs)):
            gd.activateCollisionPair(k)
        for limb in limbs:
            for g in self.limb_bodies[limb]:
                for t in self.terrain_geoms:
                    gd.deactivateCollisionPair(self._pair_index[(g, t)])
        self._active_contacts = limbs

    def in_collision(self, q: np.ndarray, contacts: Iterable[str] | None = None) -> bool:
        """Whether q collides (self or terrain); ``contacts`` as in :meth:`set_contacts`."""
        if contacts is not None:
            self.set_contacts(contacts)
        self.checks += 1
        return bool(pin.computeCollisions(self.robot.model, self._data, self.geometry_model,
                                          self.geometry_data, q, True))

    def colliding_pairs(self, q: np.ndarray, contacts: Iterable[str] | None = None
                        ) -> list[tuple[str, str]]:
        """Names of the geometry pairs in collision at q (for messages and tests)."""
        if contacts is not None:
            self.set_contacts(contacts)
        pin.computeCollisions(self.robot.model, self._data, self.geometry_model,
                              self.geometry_data, q, False)
        out = []
        gm = self.geometry_model
        for k, res in enumerate(self.geometry_data.collisionResults):
            if res.isCollision() and self.geometry_data.activeCollisionPairs[k]:
                p = gm.collisionPairs[k]
                out.append((gm.geometryObjects[p.first].name, gm.geometryObjects[p.second].name))
        return out
