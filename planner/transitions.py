"""Transition sampling for the stance-graph search (Bretl, IJRR 2006, Sec. 4).

A transition configuration lies on the manifolds of two stances at once (σ and σ − L, or
σ − L and σ − L + b) with the CM inside the support region of the smaller one. It is sampled
the way the support region suggests: CM targets inside the inner polygon that the stance's
TEST-SAMPLE cache already holds (Fig. 7's polygons, refined only as queries needed them),
reached by inverse kinematics with a CM task (:func:`robots.project_to_manifold`); random
configurations on the manifold are the fallback. A swinging limb's lift-off and touch-down go
through *lifted* configurations, its contact feature :func:`swing_clearance` off the hold, and
between them along a straight segment in task space (:meth:`TransitionSampling._swing_line`).

:class:`TransitionSampling` holds these methods for :class:`planner.StancePlanner`, which
provides the per-stance objects (kinematics, validity, guide caches), the random generator,
the settings and the statistics they use.
"""

from __future__ import annotations

import itertools
import time
from typing import TYPE_CHECKING

import numpy as np

from equilibrium import SolverError, TestSampleCache, points_in_convex_polygon
from robots import (
    Hold,
    Robot,
    StanceKinematics,
    Terrain,
    project_to_manifold,
    region_target,
    sample_on_manifold,
)

from .one_step import densify
from .profile import Stage
from .validity import StanceValidity

if TYPE_CHECKING:
    from .search import PlannerSettings, SearchStats

Contacts = dict[str, int]

CM_TARGET_INSET: float = 0.03
"""How far (m) a CM target is placed inside the region beyond its point nearest the CM."""

CM_TARGET_SPREAD: float = 0.04
"""Standard deviation (m) of the further CM targets around the first."""

SWING_CLEARANCE_RADII: float = 3.0
"""A swinging limb lifts its contact feature at least this many foot-sphere radii off a hold."""

SWING_CLEARANCE_REACH: float = 0.1
"""... and at least this fraction (dimensionless) of the limb's reach."""

SWING_SPACING_REACH: float = 0.1
"""Spacing of a task-space swing's waypoints (:meth:`TransitionSampling._swing_line`), as a
fraction (dimensionless) of the limb's reach: between two of them the path is interpolated in
joint space, so the feature strays from the segment by a fraction of this."""


SAMPLE_STALL_WINDOW: int = 4
"""Stall window (iterations, :func:`robots.project_to_manifold`'s ``stall_window``) of the
transition samples' inverse kinematics; the default (10) stays for projections that must
succeed (paths, the start). Four: an unobstructed CM task at the default ``com_weight`` (0.3)
falls to 0.7⁴ = 24 % of its error in four iterations, twice past the stall test's 50 %. Most
samples end by a stall (a CM target the contacts keep out of reach, a hold out of reach), so
the window is most of their cost: paired on the same calls of real searches (climber-traverse
seed 3, talos-stairs seed 3, climber-wall seed 2), 4 instead of 10 cut the samples' time by
51-62 %, as many valid (225, 84, 90 against 222, 82, 68; docs/NOTES.md, session 11)."""


LIFT_RISE_FRACTIONS: tuple[float, ...] = (1.0, 0.5, 0.0)
"""Fractions (dimensionless) of the height difference between a swing's two holds at which a
lifted waypoint is tried in turn, the whole difference first (:meth:`TransitionSampling._lift`)."""


def swing_clearance(robot: Robot, limb: str) -> float:
    """How far (m) a swinging limb's feature is lifted off a hold before it moves on: the
    larger of SWING_CLEARANCE_RADII foot radii and SWING_CLEARANCE_REACH of its reach."""
    return max(SWING_CLEARANCE_RADII * robot.contact_geometry[limb].radius,
               SWING_CLEARANCE_REACH * robot.limb_reach[limb])


def _unit(v: np.ndarray) -> np.ndarray:
    n = float(np.linalg.norm(v))
    return v / n if n > 0 else v


class TransitionSampling:
    """Sampling of transition and lifted configurations (a mix-in of
    :class:`planner.StancePlanner`: it uses ``robot``, ``terrain``, ``settings``, ``stats``,
    ``rng``, ``kinematics()``, ``validity()`` and ``guide_cache()``)."""

    robot: Robot
    terrain: Terrain
    settings: PlannerSettings
    stats: SearchStats
    rng: np.random.Generator

    def kinematics(self, contacts: Contacts) -> StanceKinematics:
        """Closure constraint of a stance (the planner's, built once)."""
        raise NotImplementedError

    def validity(self, contacts: Contacts) -> StanceValidity:
        """Validity checker of a stance (the planner's, built once)."""
        raise NotImplementedError

    def guide_cache(self, contacts: Contacts) -> TestSampleCache:
        """TEST-SAMPLE cache of a stance, for CM targets (the planner's)."""
        raise NotImplementedError

    def _drawn_by_success(self, found: int, tried: int) -> bool:
        """True with probability (found + 1)/(tried + 2) (the planner's)."""
        raise NotImplementedError

    def _random_samples_worth_trying(self, unreachable: bool) -> bool:
        """Whether a transition sample whose guided targets all failed goes on to its random
        samples (:meth:`_sample`), drawn against the success rate of those so far in this
        search, counted apart for the two ways the guided targets fail (their contacts out
        of reach from where they start, or reached and every one invalid), by Laplace's
        rule as the swing fallback and the later planner are
        (:meth:`planner.StancePlanner._drawn_by_success`).

        Their success rate is the robot's and the terrain's: counted inside real searches
        (single searches, seeds 1-4, session 25), on talos-stairs 17 of 411 after invalid
        targets and 40 of 393 after unreachable ones found a transition, on
        climber-traverse 12 of 343 and 4 of 133, each costing two projections from random
        starts (about 15 ms on TALOS, a fifth of those searches' sampling time). A skipped
        one is a transition failed, which the search replaces by another
        (docs/NOTES.md, session 25)."""
        s = self.stats
        if unreachable:
            drawn = self._drawn_by_success(s.random_after_unreachable_found,
                                           s.random_after_unreachable_tried)
        else:
            drawn = self._drawn_by_success(s.random_after_invalid_found,
                                           s.random_after_invalid_tried)
        if not drawn:
            s.random_phases_skipped += 1
        return drawn

    def _cm_targets(self, contacts: Contacts, near: np.ndarray, count: int) -> list[np.ndarray]:
        """CM targets inside the inner polygon of ``contacts``'s cache, close to ``near``: the
        polygon's point nearest to it moved CM_TARGET_INSET inwards, then random points
        around it (spread CM_TARGET_SPREAD) that lie inside the polygon."""
        cache = self.guide_cache(contacts)
        cache.approx.initialize()
        cache._pair = cache.approx.pair
        inner = cache.inner
        if len(inner) < 3:
            return []
        centre = inner.mean(axis=0)
        if cache.contains(near):
            first = np.asarray(near, dtype=float)
        else:
            first = region_target(cache, near=near, inset=0.0, refine=None)
            d = centre - first
            first = first + d * min(1.0, CM_TARGET_INSET / max(float(np.linalg.norm(d)), 1e-12))
        out = [first]
        tries = 0
        while len(out) < count - 1 and tries < 20 * count:
            tries += 1
            p = first + self.rng.normal(0.0, CM_TARGET_SPREAD, 2)
            if points_in_convex_polygon(p[None, :], inner)[0]:
                out.append(p)
        out.append(first + 0.3 * (centre - first))  # a deeper one, for a firmer stance
        return out

    def _sample(self, kin: StanceKinematics, x_from: np.ndarray, check: StanceValidity,
                cm_contacts: Contacts, keep_cm: bool = False, draw: bool = True
                ) -> np.ndarray | None:
        """A configuration on ``kin``'s manifold, valid for ``check``, near ``x_from``.

        Guided first (CM targets inside the region of ``cm_contacts``), then random: always
        when there were no guided targets, else as often as such random samples have found
        transitions (:meth:`_random_samples_worth_trying`; always with ``draw`` off: a
        lift-off's caller takes no posture found for a limb that cannot let go).
        """
        t0 = time.perf_counter()
        profile = check.profile
        profile.enter("sampling")
        try:
            near = kin.com(x_from)[:2]
            targets = [near] if keep_cm else []
            if self.settings.guided:
                try:
                    targets += self._cm_targets(cm_contacts, near,
                                                self.settings.transition_samples)
                except SolverError:  # the guide only advises: sample at random instead
                    self.stats.guide_failures += 1
            if keep_cm and len(targets) > 1 and np.array_equal(targets[1], near):
                # The region holds the CM already, so the guide's first target is the CM
                # itself: the same projection from the same start, the same configuration
                # and verdict (all 278 such pairs on climber-traverse and talos-stairs seed 3,
                # docs/NOTES.md, session 26).
                del targets[1]
            unreachable = False
            for target in targets:
                self.stats.guided_samples += 1
                with Stage(profile, "ik"):
                    res = project_to_manifold(kin, x_from, com_target=target, posture=x_from,
                                              posture_gain=0.05, max_iterations=80,
                                              stall_window=SAMPLE_STALL_WINDOW)
                if not res.success:
                    # The contacts are out of reach from x_from: the CM targets differ only in
                    # the secondary task, and the contacts are polished alone at the end, so
                    # the others fail too (none of 1109 did, paired, on six searches of four
                    # scenarios; docs/NOTES.md, session 11). Random starts may still reach.
                    self.stats.guided_unreachable += 1
                    unreachable = True
                    break
                if check(res.x):
                    self.stats.guided_successes += 1
                    return res.x
            else:
                if targets:
                    # Every target reached the contacts but none was valid: the first once
                    # more, with the default stall window (a humanoid's CM moving over a sole
                    # may converge only after a pause the short window takes for a stall).
                    self.stats.patient_retries += 1
                    with Stage(profile, "ik"):
                        res = project_to_manifold(kin, x_from, com_target=targets[0],
                                                  posture=x_from, posture_gain=0.05,
                                                  max_iterations=80)
                    if res.success and check(res.x):
                        self.stats.patient_successes += 1
                        return res.x
            gated = (draw and self.settings.guided and bool(targets)
                     and self.settings.random_samples > 0)
            if gated and not self._random_samples_worth_trying(unreachable):
                return None
            found = None
            for _ in range(self.settings.random_samples):
                self.stats.random_samples += 1
                with Stage(profile, "projection"):
                    res = sample_on_manifold(kin, self.rng, x_from, base_spread=0.03,
                                             rotation_spread=0.1, attempts=3)
                if res.success and check(res.x):
                    self.stats.random_successes += 1
                    found = res.x
                    break
            if gated:
                s = self.stats
                if unreachable:
                    s.random_after_unreachable_tried += 1
                    s.random_after_unreachable_found += found is not None
                else:
                    s.random_after_invalid_tried += 1
                    s.random_after_invalid_found += found is not None
            return found
        finally:
            profile.exit()
            self.stats.time_sampling += time.perf_counter() - t0

    def _lifted_hold(self, limb: str, hold: int, x: np.ndarray, rise: float = 0.0,
                     toward_base: bool = True) -> Hold:
        """A virtual hold :func:`swing_clearance` off ``hold`` for ``limb``'s contact feature,
        along the mean of the hold's normal and the direction from the hold to the robot's
        base at x (``toward_base``; else along the normal), and ``rise`` (m) higher; the
        hold's normal, friction and heading."""
        h = self.terrain.hold(hold)
        up = h.nu + _unit(x[:3] - h.r) if toward_base else h.nu
        up = _unit(up) if np.linalg.norm(up) > 1e-9 else h.nu
        lifted = h.r + swing_clearance(self.robot, limb) * up + np.array([0.0, 0.0, rise])
        return Hold((float(lifted[0]), float(lifted[1]), float(lifted[2])), h.normal,
                    h.friction, yaw=h.yaw, name="lifted")

    def _lift(self, contacts: Contacts, limb: str, hold: int, x: np.ndarray, rise: float
              ) -> tuple[Hold, np.ndarray] | None:
        """A lifted waypoint near x: its virtual hold and configuration (valid for
        ``contacts``). Off the hold towards the base first (out of a wall, say), else
        straight along the hold's normal (towards the base can drive a foot into the riser of
        the step ahead); each as high as ``rise`` asks, else at LIFT_RISE_FRACTIONS of it (a
        leg whose other feet stay put may not reach a whole step's height above its own hold:
        the swing then climbs between the waypoints, :meth:`_swing_line`)."""
        check = self.validity(contacts)
        rises = [rise] if rise <= 0.0 else [f * rise for f in LIFT_RISE_FRACTIONS]
        # The posture pulled towards: x's own, else the robot's reference joints (at x's base):
        # lifting a humanoid's foot from a narrow posture swings its thigh into the other.
        reference = x.copy()
        reference[6:] = self.robot.to_x(self.robot.q_ref)[6:]
        for r in rises:
            for posture in (x, reference):
                for toward_base in (True, False):
                    virtual = self._lifted_hold(limb, hold, x, r, toward_base)
                    y = self._on_virtual_hold(contacts, limb, virtual, x, check, posture)
                    if y is not None:
                        return virtual, y
        return None

    def _on_virtual_hold(self, contacts: Contacts, limb: str, virtual: Hold, x: np.ndarray,
                         check: StanceValidity, posture: np.ndarray | None = None
                         ) -> np.ndarray | None:
        """A configuration of ``contacts`` near x with ``limb``'s feature on ``virtual`` (a
        hold that is not the terrain's: the feature in the air), valid for ``check``. The CM
        is held where it is at x (a secondary task): x is in equilibrium on ``contacts``, and
        a swinging leg's mass would otherwise carry the CM out of their region. The null space
        pulls towards ``posture`` (x itself by default)."""
        terrain = Terrain(self.terrain.holds + (virtual,), self.terrain.boxes)
        kin = StanceKinematics(self.robot, terrain, {**contacts, limb: len(self.terrain.holds)})
        with Stage(check.profile, "ik"):
            res = project_to_manifold(kin, x, com_target=kin.com(x)[:2],
                                      posture=x if posture is None else posture,
                                      posture_gain=0.05, max_iterations=80)
        if not res.success or not check(res.x):
            return None
        return res.x

    def _swing_line(self, contacts: Contacts, limb: str, start: Hold, end: Hold,
                    x_start: np.ndarray, x_end: np.ndarray) -> list[np.ndarray] | None:
        """A path of ``contacts`` (``limb`` free) from x_start (its feature on the virtual hold
        ``start``) to x_end (on ``end``) with the feature carried through the air in task
        space: along the straight segment between them, else, when the two are at different
        heights, over the polyline that first rises (or last descends) to the higher one's
        height at the middle of the way (clearing a step's nose when the lower waypoint could
        not be lifted to the higher one's height). ``None`` when no path is valid (the caller
        then asks OMPL)."""
        path = self._swing_polyline(contacts, limb, [start, end], x_start, x_end)
        if path is not None or abs(float(end.r[2] - start.r[2])) < 1e-9:
            return path
        middle = 0.5 * (start.r + end.r)
        middle[2] = max(float(start.r[2]), float(end.r[2]))
        apex = _hold_between(start, end, 0.5, middle, name="apex")
        return self._swing_polyline(contacts, limb, [start, apex, end], x_start, x_end)

    def _swing_polyline(self, contacts: Contacts, limb: str, corners: list[Hold],
                        x_start: np.ndarray, x_end: np.ndarray) -> list[np.ndarray] | None:
        """A path of ``contacts`` (``limb`` free) from x_start (its feature on the virtual hold
        ``corners[0]``) to x_end (on ``corners[-1]``) with the feature carried along the
        polyline through the corners: waypoints on virtual holds every SWING_SPACING_REACH of
        the limb's reach (normal and heading interpolated by arc length, so a sole turns
        gradually), each projected from the previous one, then densified on the stance
        manifold and every state checked. The task-space swing of legged locomotion; ``None``
        when a waypoint or a state fails."""
        check = self.validity(contacts)
        start, end = corners[0], corners[-1]
        spacing = SWING_SPACING_REACH * self.robot.limb_reach[limb]
        lengths = [float(np.linalg.norm(v.r - u.r)) for u, v in itertools.pairwise(corners)]
        total = sum(lengths)
        points: list[tuple[np.ndarray, float]] = []  # (position, arc-length fraction)
        done = 0.0
        for (u, v), length in zip(itertools.pairwise(corners), lengths, strict=True):
            n = max(1, int(np.ceil(length / spacing)))
            for k in range(1, n + 1):
                points.append((u.r + (k / n) * (v.r - u.r),
                               (done + length * k / n) / total if total > 0 else 1.0))
            done += length
        points = points[:-1]  # the last is the end, where x_end already is
        path = [x_start]
        with Stage(check.profile, "sampling"):
            for p, s in points:
                virtual = _hold_between(start, end, s, p, name="swing")
                x = self._on_virtual_hold(contacts, limb, virtual, path[-1], check)
                if x is None:
                    return None
                path.append(x)
        path.append(x_end)
        with Stage(check.profile, "projection"):
            dense = densify(self.kinematics(contacts), path, self.settings.resolution)
        if dense is None or not all(check(x) for x in dense[1:-1]):
            return None
        return dense


def _hold_between(start: Hold, end: Hold, s: float, p: np.ndarray, name: str) -> Hold:
    """A virtual hold at p with the normal and heading a fraction s of the way from
    ``start``'s to ``end``'s (the heading along the shorter turn), ``start``'s friction."""
    normal = _unit((1.0 - s) * start.nu + s * end.nu)
    turn = float(np.angle(np.exp(1j * (end.yaw - start.yaw))))  # wrapped to (−π, π]
    return Hold((float(p[0]), float(p[1]), float(p[2])),
                (float(normal[0]), float(normal[1]), float(normal[2])),
                start.friction, yaw=start.yaw + s * turn, name=name)
