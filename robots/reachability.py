"""Which holds a limb can reach from a stance: a distance test first, then inverse kinematics."""

from __future__ import annotations

import numpy as np

from .kinematics import StanceKinematics, project_to_manifold, with_contact
from .robot import Robot
from .terrain import Terrain


def candidate_holds(robot: Robot, terrain: Terrain, q: np.ndarray, limb: str,
                    exclude: set[int] | None = None, margin: float = 0.0) -> list[int]:
    """Holds within the limb's reach of its root joint at q (a necessary condition) on which
    its contact fits (a sole inside the hold's patch)."""
    robot.limb_frame(limb)
    robot.limb_positions(q)  # forward kinematics into robot.data
    root = robot.data.oMi[robot.limb_roots[limb]].translation
    reach = robot.limb_reach[limb] + margin
    H = np.array([h.position for h in terrain.holds])
    d = np.linalg.norm(H - root, axis=1)
    exclude = exclude or set()
    geometry = robot.contact_geometry[limb]
    return [int(i) for i in np.argsort(d) if d[i] <= reach and int(i) not in exclude
            and geometry.fits(terrain.holds[int(i)])]


def reachable_holds(robot: Robot, terrain: Terrain, contacts: dict[str, int], q: np.ndarray,
                    limb: str, *, max_candidates: int = 20) -> list[tuple[int, np.ndarray]]:
    """Holds ``limb`` reaches while the other contacts stay: (hold, configuration) pairs.

    The distance test prunes; inverse kinematics (projection onto the stance with the limb
    moved) confirms, from q.
    """
    others = {k: v for k, v in contacts.items() if k != limb}
    used = set(contacts.values())  # other limbs' holds, and this limb's current one
    out = []
    for h in candidate_holds(robot, terrain, q, limb, used)[:max_candidates]:
        kin: StanceKinematics = with_contact(robot, terrain, others, limb, h)
        res = project_to_manifold(kin, robot.to_x(q))
        if res.success:
            out.append((h, robot.to_q(res.x)))
    return out
