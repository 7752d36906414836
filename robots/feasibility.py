"""Is a configuration feasible for a stance? Closure, joint limits, collisions, equilibrium.

The feasible set F_σ of a stance σ (Bretl, IJRR 2006) holds the configurations that keep σ's
contacts, respect joint limits, collide with nothing and put the CM inside σ's support region.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from equilibrium import TestSampleCache

from .collision import CollisionChecker, stance_features
from .exceptions import NoFeasibleConfiguration
from .kinematics import PROJECTION_TOLERANCE, StanceKinematics, project_to_manifold
from .scenario import Scenario


@dataclass(frozen=True)
class FeasibilityReport:
    """Each condition of F_σ at one configuration."""

    closure_error: float
    within_limits: bool
    collisions: tuple[tuple[str, str], ...]
    cm: tuple[float, float, float]
    cm_in_region: bool

    @property
    def feasible(self) -> bool:
        """All conditions hold."""
        return (self.closure_error <= 10 * PROJECTION_TOLERANCE and self.within_limits
                and not self.collisions and self.cm_in_region)

    def reasons(self) -> list[str]:
        """What fails, in words."""
        out = []
        if self.closure_error > 10 * PROJECTION_TOLERANCE:
            out.append(f"contacts off their holds by {self.closure_error:.3g} m")
        if not self.within_limits:
            out.append("joint limits violated")
        if self.collisions:
            out.append("collision: " + ", ".join(f"{a}-{b}" for a, b in self.collisions[:3]))
        if not self.cm_in_region:
            out.append(f"CM {np.round(self.cm, 3).tolist()} outside the support region")
        return out


def check(kin: StanceKinematics, checker: CollisionChecker, cache: TestSampleCache,
          q: np.ndarray, margin: float = 0.0) -> FeasibilityReport:
    """Evaluate every condition of F_σ at q (the CM at least ``margin`` m inside the region)."""
    robot = kin.robot
    x = robot.to_x(q)
    err = float(np.max(np.abs(kin.residual(x)))) if kin.contacts else 0.0
    pairs = tuple(checker.colliding_pairs(q, stance_features(kin.terrain, {
        c.limb: c.hold for c in kin.contacts})))
    com = robot.com(q)
    return FeasibilityReport(err, robot.within_limits(q), pairs, tuple(com.tolist()),
                             bool(cache.contains(com[:2], margin=margin) if margin
                                  else cache.contains(com[:2])))


def region_target(cache: TestSampleCache, near: np.ndarray | None = None,
                  inset: float = 0.2, refine: float | None = 1e-4) -> np.ndarray:
    """A CM target inside the support region: the centroid of the inner polygon, or, given
    ``near``, the inner polygon's point closest to it moved ``inset`` of the way towards the
    centroid (so that it lies well inside). The cache's polygons are first refined to a gap of
    ``refine`` × L² (``None``: used as they are — any inner point is in the region)."""
    if refine is not None:
        cache.refine_to(refine * max(1.0, cache.stance.length_scale ** 2))
    else:
        cache.approx.initialize()
        cache._pair = cache.approx.pair
    inner = cache.inner
    if len(inner) == 0:
        raise NoFeasibleConfiguration("the stance has no equilibrium anywhere",
                                      reason="empty support region")
    centre = inner.mean(axis=0)
    if near is None or len(inner) < 3:
        return centre
    if cache.contains(near):
        return np.asarray(near, dtype=float)
    best, best_d = centre, np.inf
    for a, b in zip(inner, np.roll(inner, -1, axis=0), strict=True):
        d = b - a
        s = float(np.clip((near - a) @ d / max(d @ d, 1e-300), 0.0, 1.0))
        p = a + s * d
        dist = float(np.linalg.norm(p - near))
        if dist < best_d:
            best, best_d = p, dist
    return best + inset * (centre - best)


def find_start_configuration(scenario: Scenario, *, seed: int = 0, attempts: int = 30,
                             margin: float = 0.0) -> tuple[np.ndarray, FeasibilityReport]:
    """A feasible configuration of the scenario's start stance, from its initial guess, with
    its CM at least ``margin`` (m) inside the support region.

    Projects the guess onto the stance manifold with the CM pulled to the middle of the
    support region, then retries from perturbed guesses. Raises
    :class:`NoFeasibleConfiguration` saying what failed last.
    """
    robot = scenario.robot()
    kin = StanceKinematics(robot, scenario.terrain, scenario.start_stance)
    checker = CollisionChecker(robot, scenario.terrain)
    cache = TestSampleCache(kin.equilibrium_stance())
    rng = np.random.default_rng(seed)
    guess = scenario.initial_guess()
    posture = guess.copy()
    last: FeasibilityReport | None = None
    for attempt in range(attempts):
        x0 = guess.copy()
        if attempt:
            x0[:3] += rng.normal(0, 0.05, 3)
            x0[3:6] += rng.normal(0, 0.1, 3)
            x0[6:] += rng.normal(0, 0.3, robot.n_joints)
        target = None
        for gain in (0.1, 0.3):  # as projected; then with the CM pulled into the region
            res = project_to_manifold(kin, x0, com_target=target, posture=posture,
                                      posture_gain=gain, max_iterations=300)
            if not res.success:
                break
            q = robot.to_q(res.x)
            last = check(kin, checker, cache, q, margin)
            if last.feasible:
                return q, last
            if last.cm_in_region:
                break
            target = region_target(cache, near=np.array(last.cm[:2]))
            x0 = res.x
    reason = "; ".join(last.reasons()) if last else "no projection onto the stance converged"
    raise NoFeasibleConfiguration(f"{scenario.name}: no feasible start configuration found "
                                  f"({reason})", reason=reason)
