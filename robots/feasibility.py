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
from .kinematics import (
    PROJECTION_TOLERANCE,
    StanceKinematics,
    independent_rows,
    project_to_manifold,
)
from .scenario import Scenario


@dataclass(frozen=True)
class FeasibilityReport:
    """Each condition of F_σ at one configuration."""

    closure_error: float
    within_limits: bool
    collisions: tuple[tuple[str, str], ...]
    cm: tuple[float, float, float]
    cm_in_region: bool
    """The CM is at least ``margin`` inside the support region."""
    margin: float = 0.0
    """The margin (m) asked for."""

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
            where = (f"less than the margin {self.margin:g} m inside" if self.margin > 0
                     else "outside")
            out.append(f"CM {np.round(self.cm, 3).tolist()} {where} the support region")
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
                                  else cache.contains(com[:2])), float(margin))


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


START_CM_INSET: float = 0.2
"""Fraction (dimensionless) of the way from the CM (or, outside the region, its nearest point
of the inner polygon) to the inner polygon's centroid at which the start search aims the CM."""


def _inward_target(cache: TestSampleCache, cm: np.ndarray) -> np.ndarray:
    """The start search's CM target (see :data:`START_CM_INSET`)."""
    target = region_target(cache, near=cm, inset=START_CM_INSET)
    if len(cache.inner) >= 3 and cache.contains(cm):
        target = target + START_CM_INSET * (cache.inner.mean(axis=0) - target)
    return target


def find_start_configuration(scenario: Scenario, *, seed: int = 0, attempts: int = 30,
                             margin: float = 0.0) -> tuple[np.ndarray, FeasibilityReport]:
    """A feasible configuration of the scenario's start stance, from its initial guess, with
    its CM at least ``margin`` (m) inside the support region.

    Projects the guess onto the stance manifold; if its CM is not ``margin`` inside the
    support region, pulls the CM towards the region's middle (:func:`region_target` from the
    CM, moved START_CM_INSET of the way to the inner polygon's centroid even when the CM is
    already inside, where the margin may still be missing), first with the posture held near
    the guess, then with the CM task alone (a posture pull competes with the CM task: on a 70°
    wall it kept the CM 4 mm inside, short of a 1 cm margin); then retries from perturbed
    guesses. Raises :class:`NoFeasibleConfiguration` saying what failed last.
    """
    robot = scenario.robot()
    kin = StanceKinematics(robot, scenario.terrain, scenario.start_stance)
    checker = CollisionChecker(robot, scenario.terrain)
    cache = TestSampleCache(kin.equilibrium_stance())
    rng = np.random.default_rng(seed)
    guess = scenario.initial_guess()
    posture = guess.copy()
    last: FeasibilityReport | None = None
    closest: np.ndarray | None = None  # the projection that came nearest, if none converged
    closest_error = np.inf
    for attempt in range(attempts):
        x0 = guess.copy()
        if attempt:
            x0[:3] += rng.normal(0, 0.05, 3)
            x0[3:6] += rng.normal(0, 0.1, 3)
            x0[6:] += rng.normal(0, 0.3, robot.n_joints)
        target = None
        # As projected; then with the CM pulled inwards, the posture held, then free.
        for gain in (0.1, 0.3, 0.0):
            res = project_to_manifold(kin, x0, com_target=target, posture=posture,
                                      posture_gain=gain, max_iterations=300)
            if not res.success:
                if res.error < closest_error:
                    closest, closest_error = res.x, res.error
                break
            q = robot.to_q(res.x)
            last = check(kin, checker, cache, q, margin)
            if last.feasible:
                return q, last
            if last.cm_in_region:
                break
            if target is None:
                try:
                    target = _inward_target(cache, np.array(last.cm[:2]))
                except NoFeasibleConfiguration as exn:
                    stance = ", ".join(f"{limb} on {scenario.terrain.hold(h).name or h}"
                                       for limb, h in scenario.start_stance.items())
                    raise NoFeasibleConfiguration(
                        f"{scenario.name}: no feasible start configuration: the start stance "
                        f"({stance}) has an empty support region: no CM position is in static "
                        "equilibrium on those holds, with their normals and friction",
                        reason=exn.reason) from None
            x0 = res.x
    reason = "; ".join(last.reasons()) if last else _unreachable(kin, closest)
    raise NoFeasibleConfiguration(f"{scenario.name}: no feasible start configuration found "
                                  f"({reason})", reason=reason)


def _unreachable(kin: StanceKinematics, closest: np.ndarray | None) -> str:
    """Why no projection onto the stance converged, from the one that came nearest: each
    contact's distance from its hold there, and whether the contacts constrain the robot
    redundantly (their Jacobian's rank below the constraint count: legs without a sideways
    joint, say, whose holds must then line up exactly)."""
    reason = "no projection onto the stance converged"
    if closest is None or not kin.contacts:
        return reason
    errors = kin.contact_errors(closest)
    off = sorted(((e, limb) for limb, e in errors.items() if e > 10 * PROJECTION_TOLERANCE),
                 reverse=True)
    if off:
        reason += "; the nearest attempt left " + ", ".join(
            f"{limb} {e * 1000:.3g} mm" for e, limb in off) + " from " \
            + ("its hold" if len(off) == 1 else "their holds")
    rank = len(independent_rows(kin.jacobian(closest)))
    if rank < kin.codimension:
        reason += (f"; the contacts' {kin.codimension} constraints have rank {rank} there: "
                   "the limbs cannot place them independently, so these holds may admit no "
                   "posture")
    return reason
