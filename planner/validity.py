"""The state-validity test of F_σ: joint limits, equilibrium, collisions (cheapest first).

A configuration is valid for stance σ when its joints are within limits, its CM is in σ's
support region (asked of the equilibrium backend, per-stance), and nothing collides. The end
bodies of σ's limbs may touch the terrain (they stand on holds); so may a free limb's end body
within :data:`TOUCH_RADIUS` of a hold (lifting off or touching down). Collisions are checked
last: they cost 30–600 µs, the others about 1 µs.
"""

from __future__ import annotations

from collections.abc import Hashable, Iterable
from dataclasses import dataclass
from time import perf_counter

import numpy as np
import pinocchio as pin

from equilibrium import Stance
from robots import CollisionChecker, Robot, Terrain

from .equilibrium_backends import EquilibriumBackend

TOUCH_RADIUS: float = 0.04
"""Distance (m) from a hold within which a free end-effector's body may touch the terrain."""


@dataclass
class ValidityStats:
    """How many checks, and how many failed at each stage."""

    checks: int = 0
    limit_failures: int = 0
    equilibrium_failures: int = 0
    collision_failures: int = 0
    time: float = 0.0
    """Seconds spent in :meth:`StanceValidity.valid_q` (all stages)."""

    def to_dict(self) -> dict[str, int]:
        """Plain-data form."""
        return dict(self.__dict__)


def stance_key(contacts: dict[str, int]) -> tuple[tuple[str, int], ...]:
    """Hashable identity of a stance: its sorted (limb, hold) pairs."""
    return tuple(sorted(contacts.items()))


class StanceValidity:
    """Validity of configurations for one stance (a callable on planner coordinates x).

    Args:
        robot, terrain: the problem.
        contacts: the stance (limb → hold).
        stance: its :class:`equilibrium.Stance`.
        backend: the equilibrium backend (its per-stance tester is reused across queries).
        checker: collision checker.
        stats: counters shared by every stance of a search.
    """

    def __init__(self, robot: Robot, terrain: Terrain, contacts: dict[str, int], stance: Stance,
                 backend: EquilibriumBackend, checker: CollisionChecker, stats: ValidityStats,
                 hold_positions: np.ndarray | None = None):
        self.robot = robot
        self.contacts = dict(contacts)
        self.key: Hashable = stance_key(self.contacts)
        self.stance = stance
        self.backend = backend
        self.checker = checker
        self.stats = stats
        self.free_limbs = [limb for limb in robot.limbs if limb not in self.contacts]
        self._free_frames = [robot.limb_frame(limb) for limb in self.free_limbs]
        self._holds = (np.array([h.position for h in terrain.holds]) if hold_positions is None
                       else hold_positions)
        self._lower = robot.lower
        self._upper = robot.upper
        self._model = robot.model
        self._data = robot.model.createData()

    def touching(self, q: np.ndarray) -> list[str]:
        """Limbs whose end body may touch the terrain at q: the stance's, and free limbs near
        a hold."""
        limbs = list(self.contacts)
        if self.free_limbs:
            pin.framesForwardKinematics(self._model, self._data, q)
            for limb, f in zip(self.free_limbs, self._free_frames, strict=True):
                p = self._data.oMf[f].translation
                if float(np.min(np.linalg.norm(self._holds - p, axis=1))) <= TOUCH_RADIUS:
                    limbs.append(limb)
        return limbs

    def valid_q(self, q: np.ndarray) -> bool:
        """Whether the configuration q is in F_σ (closure assumed: the planner stays on the
        stance manifold)."""
        stats = self.stats
        stats.checks += 1
        t0 = perf_counter()
        try:
            j = q[7:]
            if np.any(j < self._lower - 1e-9) or np.any(j > self._upper + 1e-9):
                stats.limit_failures += 1
                return False
            com = pin.centerOfMass(self._model, self._data, q, False)
            if not self.backend.contains(self.key, self.stance, (float(com[0]), float(com[1]))):
                stats.equilibrium_failures += 1
                return False
            if self.checker.in_collision(q, self.touching(q)):
                stats.collision_failures += 1
                return False
            return True
        finally:
            stats.time += perf_counter() - t0

    def __call__(self, x: np.ndarray) -> bool:
        """Validity at planner coordinates x."""
        return self.valid_q(self.robot.to_q(np.asarray(x, dtype=float)))


def all_valid(validity: StanceValidity, qs: Iterable[np.ndarray]) -> bool:
    """Whether every configuration of a path is valid."""
    return all(validity.valid_q(q) for q in qs)
