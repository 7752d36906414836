"""The state-validity test of F_σ: joint limits, equilibrium, collisions, torques (cheapest first).

A configuration is valid for stance σ when its joints are within limits, its CM is at least the
planner's margin inside σ's support region (asked of the equilibrium backend, per stance), and
nothing touches the terrain but the active contact features (:mod:`robots.physical_rules`,
rule 2; :class:`robots.CollisionChecker`): σ's contacts, and while a limb swings, its feature at
the hold it lifts off or touches down on (:meth:`StanceValidity.swinging`). With
``torque_limits``, the motors must also hold it (rule 7, :mod:`robots.torques`: one SOCP of
contact forces and joint torques, built once per stance, at each configuration that passed the
other tests). The support region stays the fast necessary check: a CM outside it can be held by
no torques. Order, cheapest first: limits and the CM (a few µs, a cache hit), collisions
(10–160 µs on start-stance samples and plan replays, ``experiments/bench_checks.py``), the
torque SOCP last (the climber's ~200–400 µs). The CM's forward kinematics, computed in the
collision checker's data, also place the geometries
(:meth:`robots.CollisionChecker.in_collision_at_kinematics`): one pass per check.
"""

from __future__ import annotations

import logging
from collections.abc import Callable, Hashable, Iterable, Iterator, Sequence
from contextlib import contextmanager
from dataclasses import dataclass
from time import perf_counter

import numpy as np
import pinocchio as pin

from equilibrium import SolverError, Stance
from robots import CollisionChecker, Robot, Terrain
from robots.collision import stance_features
from robots.physical_rules import LIMIT_TOLERANCE
from robots.torques import TorqueEquilibrium, TorqueLimits, joint_torque_limits

from .equilibrium_backends import EquilibriumBackend
from .profile import StageProfile

log = logging.getLogger(__name__)

# The hot path's NumPy functions, looked up once (module globals, not attributes of np).
_copyto, _less, _count_nonzero = np.copyto, np.less, np.count_nonzero


@dataclass
class ValidityStats:
    """How many checks, and how many failed at each stage."""

    checks: int = 0
    limit_failures: int = 0
    equilibrium_failures: int = 0
    collision_failures: int = 0
    torque_failures: int = 0
    """Configurations in equilibrium and collision-free that the motors cannot hold."""
    torque_checks: int = 0
    """Torque SOCPs solved (with ``torque_limits`` only)."""
    time: float = 0.0
    """Seconds spent in :meth:`StanceValidity.valid_q` (all stages)."""
    torque_time: float = 0.0
    """Seconds of that spent in the torque SOCPs."""
    time_limits: float = 0.0
    """Seconds of ``time`` spent on joint limits."""
    time_equilibrium: float = 0.0
    """Seconds of ``time`` spent computing the CM and asking the equilibrium backend."""
    time_collisions: float = 0.0
    """Seconds of ``time`` spent in the collision checker."""
    solver_failures: int = 0
    """Equilibrium queries Clarabel could not decide (a numerical error at a CM on the region's
    boundary, say): the configuration is counted invalid, never certified."""

    def to_dict(self) -> dict[str, float]:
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
        margin: the CM's required distance (m) inside the support region.
        torque_limits: whether the motors must hold each configuration (rule 7).
        limits: the torque limits (default: :func:`robots.torques.joint_torque_limits`).
        profile: the search's stage profile (checks are charged to ``validity``).
    """

    def __init__(self, robot: Robot, terrain: Terrain, contacts: dict[str, int], stance: Stance,
                 backend: EquilibriumBackend, checker: CollisionChecker, stats: ValidityStats,
                 margin: float = 0.0, torque_limits: bool = False,
                 limits: TorqueLimits | None = None, profile: StageProfile | None = None):
        self.robot = robot
        self.terrain = terrain
        self.contacts = dict(contacts)
        self.key: Hashable = stance_key(self.contacts)
        self.stance = stance
        self.backend = backend
        self.checker = checker
        self.stats = stats
        self.margin = float(margin)
        self.features = stance_features(terrain, self.contacts)
        # Joint limits as one comparison (a NumPy call costs more than its work on 12-32
        # joints): a buffer [lower, q, upper] over the whole q (the root's coordinates
        # unbounded), q copied into its middle; [q, upper] < [lower, q] flags every bound
        # broken.
        free = np.full(robot.model.nq - len(robot.lower), np.inf)
        nq = robot.model.nq
        self._bounds = np.concatenate([-free, robot.lower - LIMIT_TOLERANCE, np.zeros(nq),
                                       free, robot.upper + LIMIT_TOLERANCE])
        self._bounds_q = self._bounds[nq:2 * nq]
        self._q_upper, self._lower_q = self._bounds[nq:], self._bounds[:2 * nq]
        self._broken = np.empty(2 * nq, dtype=bool)
        self._model = robot.model
        if checker.robot.model.nq != robot.model.nq or checker.robot.name != robot.name:
            raise ValueError(f"the collision checker is {checker.robot.name}'s, not "
                             f"{robot.name}'s")
        # One forward kinematics pass per check: the CM's, in the checker's data, places the
        # geometries too (CollisionChecker.in_collision_at_kinematics).
        self._data = checker.data
        # The backend's test for this stance and margin, bound at the first check (the
        # stance's tester is built then); its queries are counted in the backend's counters.
        self._query: Callable[..., bool] | None = None
        self._counters = backend.counters
        self.torque_limits = bool(torque_limits)
        self.limits = (limits if limits is not None or not torque_limits
                       else joint_torque_limits(robot))
        self._torques: TorqueEquilibrium | None = None
        self.profile = profile if profile is not None else StageProfile()

    @property
    def torques(self) -> TorqueEquilibrium:
        """The stance's torque SOCP (built at its first use)."""
        if self._torques is None:
            self._torques = TorqueEquilibrium(self.robot, self.terrain, self.contacts,
                                              self.limits)
        return self._torques

    @contextmanager
    def swinging(self, limb: str, holds: Sequence[int]) -> Iterator[None]:
        """While inside, ``limb`` (free in this stance) may touch the terrain with its contact
        feature at these holds (the one it lifts off, the one it touches down on)."""
        if limb in self.contacts:
            raise ValueError(f"{limb} stands in this stance: it does not swing")
        saved = self.features
        self.features = dict(saved)
        self.features[limb] = [self.terrain.hold(h) for h in holds]
        try:
            yield
        finally:
            self.features = saved

    def valid_q(self, q: np.ndarray) -> bool:
        """Whether the configuration q is in F_σ (closure assumed: the planner stays on the
        stance manifold)."""
        stats = self.stats
        stats.checks += 1
        profile = self.profile
        t0 = profile.enter("validity")
        try:
            _copyto(self._bounds_q, q)
            # count_nonzero: the same test as .any(), at half its cost on 12–32 joints.
            out = _count_nonzero(_less(self._q_upper, self._lower_q, out=self._broken)) > 0
            t = perf_counter()
            stats.time_limits += t - t0
            if out:
                stats.limit_failures += 1
                return False
            com = pin.centerOfMass(self._model, self._data, q, False)
            query = self._query
            if query is None:
                query = self._query = self.backend.query(self.key, self.stance, self.margin)
            counters = self._counters
            tq = perf_counter()
            undecided = None
            try:
                inside = query((float(com[0]), float(com[1])))
            except SolverError as exn:
                inside, undecided = False, exn
            t1 = perf_counter()
            counters.queries += 1
            counters.time += t1 - tq
            stats.time_equilibrium += t1 - t
            if undecided is not None:
                # Undecided is not in equilibrium: the planner only keeps what it certified.
                stats.solver_failures += 1
                log.debug("equilibrium query undecided, configuration rejected: %s",
                          undecided)
                return False
            if not inside:
                stats.equilibrium_failures += 1
                return False
            collides = self.checker.in_collision_at_kinematics(q, self.features)
            t = perf_counter()
            stats.time_collisions += t - t1
            if collides:
                stats.collision_failures += 1
                return False
            if self.torque_limits:
                held = self.torques.solve(q).feasible
                t1 = perf_counter()
                stats.torque_checks += 1
                stats.torque_time += t1 - t
                if not held:
                    stats.torque_failures += 1
                    return False
            return True
        finally:
            stats.time += profile.exit() - t0

    def __call__(self, x: np.ndarray) -> bool:
        """Validity at planner coordinates x."""
        return self.valid_q(self.robot.to_q(np.asarray(x, dtype=float)))


def all_valid(validity: StanceValidity, qs: Iterable[np.ndarray]) -> bool:
    """Whether every configuration of a path is valid."""
    return all(validity.valid_q(q) for q in qs)
