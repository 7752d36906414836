"""Multi-step planning: best-first search over the stance graph (Bretl, IJRR 2006).

Nodes are stances reached at a configuration. From a stance σ the robot moves a limb L from
its hold to another hold b in two stance changes: within σ to a configuration T1 whose CM is
inside the region of σ − L (so L can let go), then within σ − L to a configuration T2 with L
on b, CM still inside the region of σ − L (so the robot is in equilibrium before and after
touching b). A free limb can also be added to a hold directly (one stance change). Transition
configurations are sampled the way the support region suggests (:mod:`planner.transitions`).
Failed transitions are remembered; the frontier is ordered by f = g + w·h, g the stance
changes so far and h the heuristic (:class:`planner.heuristic.GoalHeuristic`, replaceable).
When a stance's region reaches a CM goal, the CM is moved into it within that stance. Once the
goal is reached, two moves of one limb in a row are merged into one where a direct swing is
found (:mod:`planner.shortcut`).
"""

from __future__ import annotations

import heapq
import itertools
import logging
import math
import numbers
import time
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from equilibrium import SolverError, Stance, TestSampleCache
from equilibrium.polygons import clip_half_plane
from robots import (
    CollisionChecker,
    Hold,
    Scenario,
    StanceKinematics,
    candidate_holds,
    find_start_configuration,
    project_to_manifold,
)

from .equilibrium_backends import EquilibriumBackend, TestSampleBackend, make_backend
from .exceptions import SettingsError
from .heuristic import GoalHeuristic, typical_step
from .one_step import (
    DEFAULT_RESOLUTION,
    FIRST_PLANNER_SHARE,
    PLANNERS,
    PORTFOLIO,
    plan_one_step,
    seed_ompl,
)
from .plan import Plan
from .plan_assembly import assemble_plan
from .profile import Stage, StageProfile
from .shortcut import merge_consecutive_moves
from .transitions import TransitionSampling
from .validity import StanceValidity, ValidityStats, stance_key

log = logging.getLogger(__name__)

Contacts = dict[str, int]

DEFAULT_MARGIN: float = 0.01
"""Equilibrium margin (m) the planner keeps by default: the CM stays at least this far inside
the support region of every stance it stands in (``--margin``)."""

HOLD_DISTANCE_WEIGHT: float = 1.0
"""Weight (dimensionless) of the part of a hold's distance from the limb's end-effector beyond
a typical step (:func:`planner.heuristic.typical_step`) when candidate holds are ordered; their
progress towards the goal (m, of the stance's holds' centroid) counts with weight 1. Beyond a
typical step a metre further then costs more than the centroid gains (it moves 1/n of the
limb's advance, n limbs), and within it the holds are ordered by progress alone."""


MAX_SEED: int = 2**32 - 1
"""Largest seed (OMPL's seeds are 32-bit unsigned; OMPL replaces a seed of 0 by 1, with a
warning, so seeds 0 and 1 share OMPL's stream and differ only in NumPy's)."""

SPREAD_TOLERANCE: float = 1e-6
"""Growth (m) of a stance's spread (:meth:`StancePlanner._spread`) below which it has not
widened."""


@dataclass
class PlannerSettings:
    """Parameters of a search (all with defaults)."""

    time_limit: float = 60.0
    seed: int = 0
    equilibrium: str = "test-sample"
    planner: str = PORTFOLIO
    """OMPL planner of the one-step motions (:data:`planner.one_step.PLANNERS`)."""
    resolution: float = DEFAULT_RESOLUTION
    step_time_limit: float = 0.6
    """OMPL's time (s) for one one-step motion (:func:`planner.plan_one_step`). Failures cost
    all of it and successes mostly need less: with 1.5 s, 0.6 s and 0.35 s side by side on
    16 tasks of six scenarios (60 s each, one process per core), all were found, and the
    summed planning time was 202 s at 1.5 s against 135 s at 0.6 s; 0.35 s was faster on 12
    of 16 but lost TALOS, whose checks cost twice the climber's, to 197 expansions on one
    seed (docs/NOTES.md)."""
    holds_per_limb: int = 6
    transition_samples: int = 6
    random_samples: int = 2
    guided: bool = True
    max_contacts_removed_to: int = 3
    margin: float = DEFAULT_MARGIN
    """Equilibrium margin (m): the CM's distance from the support region's boundary."""
    torque_limits: bool = False
    """Whether the motors must hold every configuration (joint-torque limits, robots.torques)."""
    free_limbs_first: bool = True
    """Whether an expansion places the free limbs before it moves the standing ones
    (:meth:`StancePlanner._limb_order`); else after them. A placement only adds support, and
    TALOS leaning on a wall needs its free hand placed at once (talos-wall-lean seeds 1-4:
    0.5-0.9 s first; last, 8.5-51 s and one not found); but a hand placed on a stair rail
    must then come along at every step (it votes, and lags, in :class:`GoalHeuristic`), and
    the hands on the rail hold the torso back over the rear foot's lift-off (talos-stairs
    seeds 1-10: summed 175-236 s first in three runs, 114 s last; docs/NOTES.md, session
    20). Neither is better everywhere, so a race (:mod:`planner.racing`) runs both. Without
    free limbs (every limb on a hold at the start) it changes nothing."""
    searches: int = 1
    """Independent searches raced on the machine's cores, the first plan winning
    (:mod:`planner.racing`); 1 is the plain search. More than the cores free for this task
    only slows each of them down."""

    def check(self) -> None:
        """Raise :class:`planner.SettingsError` naming the first setting out of its range:
        a seed from 0 to MAX_SEED; positive finite times and resolution; a finite margin
        ≥ 0; whole numbers ≥ 0 (searches ≥ 1); booleans; a one-step planner of
        :data:`planner.one_step.PLANNERS` (the equilibrium backend is checked when it is
        made: :class:`planner.UnknownBackend`). NumPy numbers count as numbers."""
        def whole(v: object) -> bool:
            return isinstance(v, numbers.Integral) and not isinstance(v, (bool, np.bool_))

        def finite(v: object) -> bool:
            return isinstance(v, numbers.Real) and not isinstance(v, (bool, np.bool_)) \
                and math.isfinite(float(v))

        if not whole(self.seed) or not 0 <= int(self.seed) <= MAX_SEED:
            raise SettingsError(f"seed must be a whole number from 0 to {MAX_SEED} (OMPL's "
                                f"seeds are 32-bit), got {self.seed!r}")
        for name in ("time_limit", "step_time_limit", "resolution"):
            v = getattr(self, name)
            if not finite(v) or v <= 0:
                raise SettingsError(f"{name} must be a positive finite number, got {v!r}")
        if not finite(self.margin) or self.margin < 0:
            raise SettingsError(f"margin must be a finite number >= 0 (m), got "
                                f"{self.margin!r}")
        for name in ("holds_per_limb", "transition_samples", "random_samples",
                     "max_contacts_removed_to", "searches"):
            v, least = getattr(self, name), 1 if name == "searches" else 0
            if not whole(v) or v < least:
                raise SettingsError(f"{name} must be a whole number >= {least}, got {v!r}")
        for name in ("guided", "torque_limits", "free_limbs_first"):
            if not isinstance(getattr(self, name), bool):
                raise SettingsError(f"{name} must be true or false, got "
                                    f"{getattr(self, name)!r}")
        if self.planner not in PLANNERS:
            raise SettingsError(f"unknown one-step planner {self.planner!r}; available: "
                                f"{', '.join(PLANNERS)}")


@dataclass
class SearchStats:
    """What a search did, for the plan's ``stats``."""

    nodes_expanded: int = 0
    transitions_tried: int = 0
    transitions_failed: int = 0
    transitions_memoized: int = 0
    guided_samples: int = 0
    guided_successes: int = 0
    patient_retries: int = 0
    patient_successes: int = 0
    guided_unreachable: int = 0
    """Guided samples whose contacts could not be reached from where they started (the
    sample's other CM targets are then skipped: :meth:`TransitionSampling._sample`)."""
    random_samples: int = 0
    random_successes: int = 0
    random_after_invalid_tried: int = 0
    """Transition samples that went on to random samples after every guided target was
    reached and found invalid (:meth:`TransitionSampling._random_samples_worth_trying`) ..."""
    random_after_invalid_found: int = 0
    """... and those the random samples found a transition for."""
    random_after_unreachable_tried: int = 0
    """The same after the guided targets' contacts were out of reach ..."""
    random_after_unreachable_found: int = 0
    """... and those found."""
    random_phases_skipped: int = 0
    """Random samples not run, drawn against their success rate so far."""
    time_total: float = 0.0
    time_sampling: float = 0.0
    time_one_step: float = 0.0
    one_step_calls: int = 0
    one_step_failures: int = 0
    restarts: int = 0
    swing_waypoint_paths: int = 0
    swing_line_paths: int = 0
    """Swings whose flight went along the task-space segment (no OMPL)."""
    fallbacks_tried: int = 0
    """Swings that ran the quick end-to-end OMPL fallback (:meth:`StancePlanner._swing`)."""
    fallbacks_found: int = 0
    """... and those it found a path for."""
    fallbacks_skipped: int = 0
    """Fallbacks not run, drawn against their success rate so far
    (:meth:`StancePlanner._fallback_worth_trying`)."""
    later_planners_tried: int = 0
    """One-step motions whose portfolio ran a planner after the first found nothing
    (:meth:`StancePlanner._later_planner_worth_trying`)."""
    later_planners_found: int = 0
    """... and those a later planner found a path for."""
    later_planners_skipped: int = 0
    """Later planners not run, drawn against their success rate so far."""
    placements_unapproached: int = 0
    """Placements of a free limb given up with no path from above the hold (no quick
    fallback: :meth:`StancePlanner._swing`)."""
    goal_approaches: int = 0
    """Plans ended by a move of the CM into the goal within the last stance."""
    lazy_edges_planned: int = 0
    """Children whose one-step paths were planned (when first popped: lazy edges)."""
    lazy_edges_failed: int = 0
    """... and those whose paths could not be planned (the child is dropped)."""
    moves_merged: int = 0
    """Pairs of moves of one limb in a row merged into one once the goal was reached
    (:func:`planner.shortcut.merge_consecutive_moves`: two stance changes fewer each)."""
    merges_tried: int = 0
    time_merging: float = 0.0
    """Seconds spent merging moves (part of ``time_total``)."""
    holds_clashing: int = 0
    """Candidate holds skipped because two soles' bodies would overlap there
    (:meth:`robots.CollisionChecker.contact_bodies_clash`)."""
    guide_failures: int = 0
    """Guiding-cache queries Clarabel could not decide (those samples fall back to random
    ones; the stance is skipped when its region cannot be started)."""
    laggards_stuck: int = 0
    """Expansions whose laggard could not let go of its hold (the robot cannot stand
    without it, or no lift-off posture was found): each charges the stances that keep it
    there (:meth:`StancePlanner._stuck_charge`)."""

    def to_dict(self) -> dict[str, Any]:
        """Plain-data form."""
        return dict(self.__dict__)


@dataclass(order=True)
class _Entry:
    f: float
    tie: int
    node: _Node = field(compare=False)


@dataclass
class _Node:
    contacts: Contacts
    x: np.ndarray
    g: int
    parent: _Node | None
    steps: list[tuple[Contacts, list[np.ndarray]]]  # steps from the parent to here
    pending: Callable[[], list[tuple[Contacts, list[np.ndarray]]] | None] | None = None
    """Plans the steps from the parent (lazy edges: run when the node is first popped)."""
    failed: bool = False
    """Its pending edge could not be planned."""


@dataclass
class PlanResult:
    """Outcome of :func:`plan_scenario`: a :class:`Plan` if found, and statistics."""

    found: bool
    plan: Plan | None
    stats: dict[str, Any]
    message: str = ""


class StancePlanner(TransitionSampling):
    """The search over the stance graph for one scenario (see the module docstring)."""

    def __init__(self, scenario: Scenario, settings: PlannerSettings | None = None,
                 heuristic: Callable[..., float] | None = None,
                 backend: EquilibriumBackend | None = None,
                 progress: Callable[[str], None] | None = None):
        self.scenario = scenario
        self.settings = settings or PlannerSettings()
        self.settings.check()
        self.robot = scenario.robot()
        self.terrain = scenario.terrain
        self.heuristic = heuristic or GoalHeuristic(scenario.goal)
        self.backend = backend or make_backend(self.settings.equilibrium)
        # CM targets come from TEST-SAMPLE caches whatever backend validates (they only guide
        # sampling; validity is always asked of the chosen backend).
        self.guide = self.backend if isinstance(self.backend, TestSampleBackend) \
            else TestSampleBackend()
        self.checker = CollisionChecker(self.robot, self.terrain)
        self.validity_stats = ValidityStats()
        self.stats = SearchStats()
        self.profile = StageProfile()
        self.rng = np.random.default_rng(self.settings.seed)
        self.progress = progress or (lambda message: None)
        self._kin: dict[tuple, StanceKinematics] = {}
        self._validity: dict[tuple, StanceValidity] = {}
        self._stances: dict[tuple, Stance] = {}
        self._failed: set[tuple] = set()
        self._stuck: dict[tuple[str, int], int] = {}  # (laggard, hold) -> expansions stuck
        self._holds = np.array([h.position for h in self.terrain.holds])
        self._deadline = time.perf_counter() + self.settings.time_limit

    # ------------------------------------------------------------------ per-stance objects
    def kinematics(self, contacts: Contacts) -> StanceKinematics:
        """Closure constraint of a stance (built once)."""
        key = stance_key(contacts)
        if key not in self._kin:
            self._kin[key] = StanceKinematics(self.robot, self.terrain, contacts)
        return self._kin[key]

    def equilibrium_stance(self, contacts: Contacts) -> Stance:
        """The stance's :class:`equilibrium.Stance` (built once)."""
        key = stance_key(contacts)
        if key not in self._stances:
            self._stances[key] = self.kinematics(contacts).equilibrium_stance()
        return self._stances[key]

    def validity(self, contacts: Contacts) -> StanceValidity:
        """Validity checker of a stance (built once; its equilibrium tester is kept)."""
        key = stance_key(contacts)
        if key not in self._validity:
            self._validity[key] = StanceValidity(
                self.robot, self.terrain, contacts, self.equilibrium_stance(contacts),
                self.backend, self.checker, self.validity_stats, self.settings.margin,
                torque_limits=self.settings.torque_limits, profile=self.profile)
        return self._validity[key]

    def guide_cache(self, contacts: Contacts) -> TestSampleCache:
        """TEST-SAMPLE cache of a stance, for CM targets."""
        return self.guide.cache(stance_key(contacts), self.equilibrium_stance(contacts))

    # ------------------------------------------------------------------ sampling
    def _one_step(self, contacts: Contacts, a: np.ndarray, b: np.ndarray,
                  deadline: float, quick: bool = False) -> list[np.ndarray] | None:
        """A one-step path in ``contacts`` from a to b (:func:`plan_one_step`), or ``None``.
        With ``quick``, a portfolio runs only its first planner, for its share of the budget
        (:data:`planner.one_step.FIRST_PLANNER_SHARE`); a single planner runs as usual."""
        t0 = time.perf_counter()
        self.stats.one_step_calls += 1
        planner, limit = self.settings.planner, self.settings.step_time_limit
        if quick and "+" in planner:
            planner, limit = planner.split("+")[0], FIRST_PLANNER_SHARE * limit
        budget = min(limit, deadline - time.perf_counter())
        if budget <= 0:
            return None
        res = plan_one_step(self.kinematics(contacts), self.validity(contacts), a, b,
                            time_limit=budget, resolution=self.settings.resolution,
                            planner=planner, continue_portfolio=self._later_planner_worth_trying)
        self.stats.time_one_step += time.perf_counter() - t0
        if res.planners_run > 1:
            self.stats.later_planners_tried += 1
            # Only a path kept counts (one rejected on re-checking is no success).
            self.stats.later_planners_found += res.path is not None and (res.solved_by or 0) > 0
        if res.path is None:
            self.stats.one_step_failures += 1
        return res.path

    def _swing(self, contacts: Contacts, limb: str, lift_off: int | None, touch_down: int,
               a: np.ndarray, b: np.ndarray, deadline: float) -> list[np.ndarray] | None:
        """A one-step path in ``contacts`` from a to b while ``limb`` swings from ``lift_off``
        (or from the air) to ``touch_down``: the direct path, else through lifted waypoints
        (straight lift-off and touch-down; in between the feature along the straight segment,
        :meth:`_swing_line`, else OMPL), else, for a limb that lifts off a hold, OMPL from a to
        b, quick (:meth:`_one_step`: the portfolio's first planner only). The caller holds
        :meth:`StanceValidity.swinging` for the limb.

        A free limb placed from the air (``lift_off`` ``None``) has no such fallback: when its
        touch-down cannot be approached from above the hold, or OMPL found no way to that
        approach, the placement fails. The fallback never placed one: 0 of 18 tries on
        talos-stairs and talos-walk (session 12) and 0 of 8 in session 11 (docs/NOTES.md),
        each costing the first planner's whole 0.2 s (0.25 s with its set-up), and a hand
        that cannot come down onto a rail from above has no straight touch-down to make
        contact with. Side by side on talos-stairs seeds 1-10: 8 → 10 found within 60 s,
        243.5 → 114.6 s summed.

        Why quick: that fallback runs when a lifted waypoint cannot be found or a segment
        through them failed, and it failed about 60 % of the time, each failure costing the
        portfolio's whole 0.8 s (a quarter of climber-traverse's and talos-stairs' planning
        time). With RRTConnect's 0.2 s alone, side by side on seeds 1-10 of both, the summed
        planning time fell from 174 to 100 s (climber-traverse) and from 170 to 109 s
        (talos-stairs), all found (docs/NOTES.md, session 10). The fallback itself runs only
        as often as it has found paths in this search (:meth:`_fallback_worth_trying`)."""
        validity, kin = self.validity(contacts), self.kinematics(contacts)
        t0 = time.perf_counter()
        direct = plan_one_step(kin, validity, a, b, resolution=self.settings.resolution,
                               use_ompl=False)
        self.stats.time_one_step += time.perf_counter() - t0
        if direct.path is not None:
            self.stats.one_step_calls += 1
            return direct.path
        t0 = time.perf_counter()
        # Both waypoints as high as the higher hold's, so that the swing between them clears
        # a step or a ledge.
        z_down = self.terrain.hold(touch_down).position[2]
        z_off = z_down if lift_off is None else self.terrain.hold(lift_off).position[2]
        waypoints = [a]
        lift: Hold | None = None
        if lift_off is not None:
            lifted = self._lift(contacts, limb, lift_off, a, max(0.0, z_down - z_off))
            if lifted is not None:
                lift = lifted[0]
                waypoints.append(lifted[1])
        landed = None
        if lift_off is None or lift is not None:
            landed = self._lift(contacts, limb, touch_down, b, max(0.0, z_off - z_down))
        land, landing = (None, None) if landed is None else landed
        self.stats.time_sampling += time.perf_counter() - t0
        if landing is not None:
            waypoints += [landing, b]
            path: list[np.ndarray] = [a]
            for k, (u, v) in enumerate(itertools.pairwise(waypoints)):
                part = None
                if k == 1 and lift is not None and land is not None:
                    # Through the air: the feature along the segment between the two lifted
                    # holds, else OMPL.
                    t0 = time.perf_counter()
                    part = self._swing_line(contacts, limb, lift, land, u, v)
                    self.stats.time_one_step += time.perf_counter() - t0
                    if part is not None:
                        self.stats.swing_line_paths += 1
                if part is None:
                    part = self._one_step(contacts, u, v, deadline)
                if part is None:
                    break
                path += part[1:]
            else:
                self.stats.swing_waypoint_paths += 1
                return path
        if lift_off is None:
            self.stats.placements_unapproached += 1
            return None
        if not self._fallback_worth_trying():
            self.stats.fallbacks_skipped += 1
            return None
        self.stats.fallbacks_tried += 1
        fallback = self._one_step(contacts, a, b, deadline, quick=True)
        self.stats.fallbacks_found += fallback is not None
        return fallback

    def _fallback_worth_trying(self) -> bool:
        """Whether a swing runs the quick end-to-end fallback (:meth:`_swing`): drawn with
        the probability that it succeeds, estimated from this search's own fallbacks so far
        (Laplace's rule, (found + 1)/(tried + 2): the first one at even odds).

        Its success rate is the robot's and the terrain's: on climber-traverse seeds 1–4, 9
        of 21 fallbacks found a path; on talos-stairs seeds 1–8, 4 of 79, each failure
        costing the first planner's whole budget (0.2 s), 17 % of those searches' time
        (docs/NOTES.md, session 23). A fallback that rarely works is mostly skipped, one
        that works as often as not mostly run, with no constant tuned to either: a skipped
        fallback is a transition failed, which the search replaces by another."""
        return self._drawn_by_success(self.stats.fallbacks_found, self.stats.fallbacks_tried)

    def _drawn_by_success(self, found: int, tried: int) -> bool:
        """A draw that is true with probability (found + 1)/(tried + 2): Laplace's estimate of
        a try's success rate from this search's own tries (even odds before the first)."""
        return bool(self.rng.random() < (found + 1) / (tried + 2))

    def _later_planner_worth_trying(self) -> bool:
        """Whether a one-step motion's portfolio runs its next planner once the first found
        nothing (:data:`planner.one_step.PORTFOLIO`: KPIECE1 with the whole budget after
        RRTConnect's third of it), drawn as the fallback is (:meth:`_fallback_worth_trying`)
        from this search's own later planners so far.

        Its success rate is the robot's and the terrain's too. Counted inside real searches
        (seeds 1-4, session 24): on talos-stairs the later planner found 17 of the 46 paths
        RRTConnect had not, at 36 s for the 46 (a quarter of those searches' time); on
        climber-traverse 10 of 12. A failure costs the whole budget again (0.6 s) after
        RRTConnect's 0.2 s, and a motion not found is a transition failed, which the search
        replaces by another (docs/NOTES.md, session 24)."""
        s = self.stats
        if self._drawn_by_success(s.later_planners_found, s.later_planners_tried):
            return True
        s.later_planners_skipped += 1
        return False

    # ------------------------------------------------------------------ the goal
    def _approach_goal(self, node: _Node, deadline: float) -> _Node | None:
        """A move within ``node``'s stance that puts the CM in a CM goal's box, when the
        stance's region (its cache's inner polygon) reaches the box horizontally: the CM is
        sent to the centroid of the region's part inside the box, and the node's
        configuration is joined to it by a one-step path. A node keeps the CM near where its
        transitions left it, so a stance from which the goal is in reach would otherwise need
        a further stance change to move the CM there."""
        goal = self.scenario.goal
        if goal.kind != "cm":
            return None
        try:
            cache = self.guide_cache(node.contacts)
            cache.approx.initialize()
        except SolverError:
            self.stats.guide_failures += 1
            return None
        region = cache.inner
        lo, hi = np.asarray(goal.cm_min, dtype=float), np.asarray(goal.cm_max, dtype=float)
        for axis in (0, 1):
            n = np.zeros(2)
            n[axis] = 1.0
            region = clip_half_plane(region, n, float(lo[axis]))
            region = clip_half_plane(region, -n, -float(hi[axis]))
        if len(region) < 3:
            return None
        kin, check = self.kinematics(node.contacts), self.validity(node.contacts)
        with Stage(self.profile, "ik"):
            res = project_to_manifold(kin, node.x, com_target=region.mean(axis=0),
                                      max_iterations=80)
        if not (res.success and goal.reached_by_cm(kin.com(res.x)) and check(res.x)):
            return None
        path = self._one_step(node.contacts, node.x, res.x, deadline)
        if path is None:
            return None
        self.stats.goal_approaches += 1
        return _Node(dict(node.contacts), res.x, node.g, node, [(dict(node.contacts), path)])

    # ------------------------------------------------------------------ expansion
    def _goal_reached(self, node: _Node) -> bool:
        goal = self.scenario.goal
        if goal.kind == "hold":
            return node.contacts.get(goal.limb or "") == goal.hold
        return goal.reached_by_cm(self.robot.com(self.robot.to_q(node.x)))

    def _ordered_holds(self, q: np.ndarray, limb: str, contacts: Contacts,
                       widen: bool = True) -> list[int]:
        """Candidate holds for ``limb``: within reach, best first: most progress of the
        stance's holds towards the goal, less :data:`HOLD_DISTANCE_WEIGHT` times the distance
        beyond a typical step; nearer first among equals. Unless ``widen``, none that takes
        the limb further ahead of the laggard (the stance's spread, :meth:`_spread`, grows)."""
        used = set(contacts.values())
        spread = None if widen else self._spread(contacts)
        cands = []
        for h in candidate_holds(self.robot, self.terrain, q, limb, used):
            if not self.scenario.allowed(limb, h):
                continue
            if self.checker.contact_bodies_clash({**contacts, limb: h}):
                self.stats.holds_clashing += 1  # e.g. a sole on a foothold the other overlaps
                continue
            cands.append(h)
        here = self.robot.limb_positions(q)[limb]
        step = typical_step(self.robot, limb)
        scored = []
        for h in cands:
            new = {k: v for k, v in contacts.items() if k != limb}
            new[limb] = h
            if spread is not None and self._spread(new) > spread + SPREAD_TOLERANCE:
                continue
            pts = self._holds[list(new.values())]
            # Score a hold by the heuristic at the new holds' centroid (a cheap proxy).
            goal = self.scenario.goal
            if goal.kind == "cm":
                c = pts.mean(axis=0)
                lo, hi = np.array(goal.cm_min), np.array(goal.cm_max)
                score = float(np.linalg.norm(np.maximum(lo - c, 0) + np.maximum(c - hi, 0)))
            else:
                target = self.terrain.hold(goal.hold or 0).r
                score = float(np.linalg.norm(self._holds[h] - target)) if limb == goal.limb \
                    else float(np.linalg.norm(pts.mean(axis=0) - target))
            # Prefer progress towards the goal within a typical step, then short reaches.
            distance = float(np.linalg.norm(self._holds[h] - here))
            scored.append((score + HOLD_DISTANCE_WEIGHT * max(0.0, distance - step),
                           distance, h))
        scored.sort()
        return [h for _, _, h in scored[: self.settings.holds_per_limb]]

    def _lags(self, contacts: Contacts) -> dict[str, float]:
        """The heuristic's ``lags`` of a stance (m per standing limb; none without them)."""
        lags = getattr(self.heuristic, "lags", None)
        return {} if lags is None else lags(self.robot, self.terrain, contacts)

    def _spread(self, contacts: Contacts) -> float:
        """How far (m) the leading limb is ahead of the laggard: the range of the lags."""
        lag = self._lags(contacts)
        return max(lag.values()) - min(lag.values()) if len(lag) > 1 else 0.0

    def _laggard(self, contacts: Contacts) -> str | None:
        """The standing limb that lags most, if the heuristic gives lags."""
        lag = self._lags(contacts)
        return max(lag, key=lag.__getitem__) if lag else None

    def _limb_order(self, node: _Node) -> list[str]:
        """The order in which ``node``'s limbs are moved: free limbs first (last, without
        ``settings.free_limbs_first``), then the standing limbs that lag most (the
        heuristic's ``lags``, when it has them; a limb it has no lag for counts as none),
        ties at random.

        At random, the limbs ahead were moved on while the one behind stayed put, until it
        could no longer let go: the CM cannot be brought over the others' region while it
        still holds on far behind (climber-wall seed 3: the left hand's removal failed 65 of
        67 times over 94 expansions; anymal-stairs: the left hind foot on the landing with
        three feet on the top tread). The rearmost limb first is the free gait's rule."""
        limbs = list(self.robot.limbs)
        self.rng.shuffle(limbs)
        if getattr(self.heuristic, "lags", None) is None:
            return limbs
        lag = self._lags(node.contacts)
        free = -np.inf if self.settings.free_limbs_first else np.inf
        return sorted(limbs, key=lambda limb: free if limb not in node.contacts
                      else -lag.get(limb, 0.0))

    def _lift_off(self, node: _Node, limb: str) -> np.ndarray | None:
        """T1 for ``limb``: on the node's stance manifold, valid for the stance without the
        limb (CM inside its region), the limb still touching its hold; the node's own
        configuration when it is, else a sample near it."""
        rest = {k: v for k, v in node.contacts.items() if k != limb}
        check = self.validity(rest)
        with check.swinging(limb, [node.contacts[limb]]):
            # Not drawn: no lift-off posture marks the limb stuck (_expand), so the random
            # samples always run here.
            return node.x if check(node.x) else self._sample(
                self.kinematics(node.contacts), node.x, check, rest, draw=False)

    def _expand(self, node: _Node, deadline: float) -> Iterator[_Node]:
        """Children of ``node``, one at a time (the search pulls them lazily)."""
        robot = self.robot
        q = robot.to_q(node.x)
        order = self._limb_order(node)
        # The first standing limb in that order (ties among laggards broken as there).
        laggard = next((limb for limb in order if limb in node.contacts), None) \
            if self._lags(node.contacts) else None
        # Once the laggard cannot let go, the other limbs may not move further ahead of it:
        # that would only deepen the trap (:meth:`_limb_order`); the search records it stuck.
        widen = True

        def cannot_let_go(limb: str) -> None:
            nonlocal widen
            if limb == laggard:
                widen = False
                self._stuck_on(node.contacts, limb)
        for limb in order:
            if time.perf_counter() > deadline:
                break
            if limb in node.contacts:
                rest = {k: v for k, v in node.contacts.items() if k != limb}
                if not rest:
                    continue
                try:
                    cache = self.guide_cache(rest)
                    standing = bool(cache.inner.size)
                except SolverError:
                    self.stats.guide_failures += 1
                    continue
                if not standing:
                    cannot_let_go(limb)
                    continue  # the robot cannot stand without this limb
                old_hold = node.contacts[limb]
                t1 = self._lift_off(node, limb)
                if t1 is None:
                    self.stats.transitions_tried += 1  # a lift-off tried: a transition too
                    self.stats.transitions_failed += 1
                    cannot_let_go(limb)
                    continue
                if limb == laggard:
                    self._stuck.pop((limb, old_hold), None)  # it let go: no longer stuck there
                shared: dict[str, list[np.ndarray] | None] = {}  # the path to t1, once planned
                for hold in self._ordered_holds(robot.to_q(t1), limb, node.contacts, widen):
                    key = (stance_key(node.contacts), limb, hold)
                    if key in self._failed:
                        self.stats.transitions_memoized += 1
                        continue
                    if time.perf_counter() > deadline:
                        break
                    if "a" in shared and shared["a"] is None:
                        break  # a sibling's edge found no path to t1: none of them has one
                    self.stats.transitions_tried += 1
                    new = dict(rest)
                    new[limb] = hold
                    with self.validity(rest).swinging(limb, [old_hold, hold]):
                        t2 = self._sample(self.kinematics(new), t1, self.validity(rest), rest,
                                          keep_cm=True)
                    if t2 is None:
                        self._failed.add(key)
                        self.stats.transitions_failed += 1
                        continue
                    yield _Node(new, t2, node.g + 2, node, [],
                                self._removal_edge(node, limb, old_hold, hold, t1, t2, shared,
                                                   deadline))
            else:
                for hold in self._ordered_holds(q, limb, node.contacts, widen):
                    key = (stance_key(node.contacts), limb, hold)
                    if key in self._failed:
                        continue
                    self.stats.transitions_tried += 1
                    new = dict(node.contacts)
                    new[limb] = hold
                    with self.validity(node.contacts).swinging(limb, [hold]):
                        t2 = self._sample(self.kinematics(new), node.x,
                                          self.validity(node.contacts), node.contacts,
                                          keep_cm=True)
                    if t2 is None:
                        self._failed.add(key)
                        self.stats.transitions_failed += 1
                        continue
                    yield _Node(new, t2, node.g + 1, node, [],
                                self._placement_edge(node, limb, hold, t2, deadline))

    # ------------------------------------------------------------------ lazy edges
    # A child's transition configurations are sampled when it is generated, but the one-step
    # paths that join them to its parent are planned only when the search pops the child
    # (:meth:`_resolve`): most generated children are never expanded, and one-step planning
    # is most of the planning time (the report's stage profile). An edge that fails then is
    # dropped and its transition remembered as failed.
    def _removal_edge(self, node: _Node, limb: str, old_hold: int, hold: int,
                      t1: np.ndarray, t2: np.ndarray,
                      shared: dict[str, list[np.ndarray] | None], deadline: float
                      ) -> Callable[[], list[tuple[Contacts, list[np.ndarray]]] | None]:
        """The steps of a limb's move from ``old_hold`` to ``hold``: node → t1 in the node's
        stance (``shared`` among the siblings that lift the limb at the same t1), then t1 → t2
        with the limb swinging."""
        rest = {k: v for k, v in node.contacts.items() if k != limb}
        key = (stance_key(node.contacts), limb, hold)

        def plan() -> list[tuple[Contacts, list[np.ndarray]]] | None:
            if "a" not in shared:
                shared["a"] = [node.x, t1] if t1 is node.x else self._one_step(
                    node.contacts, node.x, t1, deadline)
            path_a = shared["a"]
            if path_a is None:
                return None
            with self.validity(rest).swinging(limb, [old_hold, hold]):
                path_b = self._swing(rest, limb, old_hold, hold, t1, t2, deadline)
            if path_b is None:
                self._failed.add(key)
                return None
            return [(dict(node.contacts), path_a), (rest, path_b)]

        return plan

    def _placement_edge(self, node: _Node, limb: str, hold: int, t2: np.ndarray,
                        deadline: float
                        ) -> Callable[[], list[tuple[Contacts, list[np.ndarray]]] | None]:
        """The step that puts a free ``limb`` on ``hold``: node → t2, the limb swinging."""
        key = (stance_key(node.contacts), limb, hold)

        def plan() -> list[tuple[Contacts, list[np.ndarray]]] | None:
            with self.validity(node.contacts).swinging(limb, [hold]):
                path = self._swing(node.contacts, limb, None, hold, node.x, t2, deadline)
            if path is None:
                self._failed.add(key)
                return None
            return [(dict(node.contacts), path)]

        return plan

    def _resolve(self, node: _Node) -> bool:
        """Plan ``node``'s pending edge from its parent; whether it has its steps."""
        if node.pending is None:
            return not node.failed
        pending, node.pending = node.pending, None
        steps = pending()
        if steps is None:
            node.failed = True
            self.stats.transitions_failed += 1
            self.stats.lazy_edges_failed += 1
            return False
        node.steps = steps
        self.stats.lazy_edges_planned += 1
        return True

    # ------------------------------------------------------------------ search
    def solve(self, q_start: np.ndarray | None = None) -> PlanResult:
        """Search until the goal is reached or the time limit passes (with
        ``settings.searches`` > 1, that many searches race: :mod:`planner.racing`)."""
        searches = self.settings.searches
        self.settings.check()  # they may have changed since the planner was built
        started = time.perf_counter()
        self._deadline = started + self.settings.time_limit
        if q_start is None:
            q_start, _ = find_start_configuration(self.scenario, seed=self.settings.seed,
                                                  margin=self.settings.margin)
        if searches > 1:
            from .racing import race

            return race(self, q_start, searches, started)
        return self._search(q_start, started)

    def _search(self, q_start: np.ndarray, started: float) -> PlanResult:
        """The search from ``q_start`` (:meth:`solve`), until ``self._deadline``; its time
        counted from ``started``."""
        deadline = self._deadline
        seed_ompl(self.settings.seed)
        start = _Node(dict(self.scenario.start_stance), self.robot.to_x(q_start), 0, None, [])
        anchor = getattr(self.heuristic, "anchor", None)
        if anchor is not None:
            anchor(self.robot, self.terrain, start.contacts, q_start)
        if not self.validity(start.contacts)(start.x):
            if self.backend.exact:
                return self._result(None, started, "the start configuration is not valid")
            # An approximate test may reject a start that is in equilibrium: start anyway (the
            # point of those backends is to measure what they accept and reject).
            log.warning("the %s backend rejects the start configuration", self.backend.name)
        counter = itertools.count()
        # Partial expansion: a popped node yields one child at a time and goes back on the
        # frontier (its f raised by one stance change) while it has children left.
        frontier = [_Entry(self._f(start), next(counter), start)]
        generators: dict[int, Iterator[_Node]] = {}
        closed: set[tuple] = set()
        self._stuck.clear()
        best = start
        while time.perf_counter() < deadline:
            if not frontier:
                # Every transition sampled so far failed: restart from the start with fresh
                # samples (sampling is random, so a new round may succeed).
                self.stats.restarts += 1
                self._failed.clear()
                closed.clear()
                generators.clear()
                frontier = [_Entry(self._f(start), next(counter), start)]
            entry = heapq.heappop(frontier)
            node = entry.node
            if id(node) not in generators:
                key = stance_key(node.contacts)
                if key in closed or not self._resolve(node):
                    continue
                closed.add(key)
                if self._goal_reached(node):
                    return self._result(node, started, "goal reached")
                approach = self._approach_goal(node, deadline)
                if approach is not None:
                    return self._result(approach, started, "goal reached")
                self.stats.nodes_expanded += 1
                self.progress(f"expand #{self.stats.nodes_expanded}: {node.g} stance changes, "
                              f"h = {self._h(node):.1f}, frontier {len(frontier)}")
                generators[id(node)] = self._expand(node, deadline)
            child = next(generators[id(node)], None)
            if child is None:
                del generators[id(node)]
                continue
            heapq.heappush(frontier, _Entry(entry.f + 1.0, next(counter), node))
            if stance_key(child.contacts) in closed:
                continue
            if self._h(child) < self._h(best):
                best = child
            if self._goal_reached(child):
                if self._resolve(child):
                    return self._result(child, started, "goal reached")
                continue
            heapq.heappush(frontier, _Entry(self._f(child) + self._stuck_charge(child.contacts),
                                            next(counter), child))
        return self._result(None, started, "time limit reached", best)

    def _stuck_on(self, contacts: Contacts, limb: str) -> None:
        """Record an expansion in which ``limb``, the laggard, could not let go of its hold."""
        key = (limb, contacts[limb])
        self._stuck[key] = self._stuck.get(key, 0) + 1
        self.stats.laggards_stuck += 1

    def _stuck_charge(self, contacts: Contacts) -> float:
        """Stance changes added to the f of a stance whose laggard is on a hold it has been
        stuck on: 1/(number of limbs) per expansion that found it stuck there
        (:meth:`_stuck_on`). With limbs tied for the most lag, the charge is the one of
        :meth:`_laggard` (the first of them), while an expansion records whichever of them
        it moved first (ties at random): charging all of them was worse in a side-by-side
        run (talos-stairs summed 273 → 337 s, docs/NOTES.md, session 16).

        The heuristic is the laggard's vote (:class:`GoalHeuristic`), so the stances that
        keep a stuck laggard on its hold (the other limbs' holds combined) all have nearly
        one h, and the search expanded that whole plateau before it backed up: talos-stairs
        seed 9 spent 354 of 370 expansions with one foot on one tread and found nothing in
        60 s. A gait cycle moves every limb once, so a cycle's worth of expansions stuck
        behind one hold costs one stance change: a unit of the search, not of the terrain.
        A hold no expansion found its laggard stuck on is never charged, and a hold stops
        being charged once an expansion finds its laggard able to let go of it (a lift-off
        posture found, :meth:`_expand`): a laggard stuck once at a stair edge or behind a
        hand often frees itself a move or two later. The charge gives up admissibility,
        which the weighted heuristic has already given up."""
        if not self._stuck:
            return 0.0  # nothing stuck yet: no lags to compute
        limb = self._laggard(contacts)
        if limb is None:
            return 0.0
        return self._stuck.get((limb, contacts[limb]), 0) / len(self.robot.limbs)

    def _h(self, node: _Node) -> float:
        return float(self.heuristic(self.robot, self.terrain, node.contacts,
                                    self.robot.to_q(node.x)))

    def _f(self, node: _Node) -> float:
        w = getattr(self.heuristic, "weight", 1.0)
        return node.g + w * self._h(node)

    def _result(self, node: _Node | None, started: float, message: str,
                best: _Node | None = None) -> PlanResult:
        chain = None if node is None else merge_consecutive_moves(
            self, self._chain(node), self._deadline)
        self.stats.time_total = time.perf_counter() - started
        stats = {"search": self.stats.to_dict(), "validity": self.validity_stats.to_dict(),
                 # Exclusive seconds per stage (planner.profile); they sum to time_total.
                 "profile": self.profile.to_dict(self.stats.time_total),
                 "equilibrium": self.backend.stats.to_dict(),
                 # The TEST-SAMPLE caches that guide transition sampling, when the validity
                 # checker asks another backend: their work is not the backend's.
                 "guide": (None if self.guide is self.backend
                           else self.guide.stats.to_dict()),
                 "equilibrium_backend": self.backend.name, "seed": self.settings.seed,
                 "time_limit": self.settings.time_limit, "message": message}
        if best is not None and node is None:
            stats["best_stance_changes"] = best.g
            stats["best_heuristic"] = self._h(best)
        if node is None or chain is None:
            return PlanResult(False, None, stats, message)
        plan = self._plan_from(chain, stats)
        return PlanResult(True, plan, stats, message)

    @staticmethod
    def _chain(node: _Node) -> list[_Node]:
        """The nodes from the start to ``node``."""
        chain = []
        n: _Node | None = node
        while n is not None:
            chain.append(n)
            n = n.parent
        chain.reverse()
        return chain

    def _plan_from(self, chain: list[_Node], stats: dict[str, Any]) -> Plan:
        node = chain[-1]
        steps = [step for n in chain[1:] for step in n.steps]
        return assemble_plan(self.robot, self.terrain, steps, (node.contacts, node.x),
                             start=self.scenario.start_stance, margin=self.settings.margin,
                             resolution=self.settings.resolution, stats=stats,
                             torque_limits=self.settings.torque_limits)


def plan_scenario(scenario: Scenario, settings: PlannerSettings | None = None, **kwargs: Any
                  ) -> PlanResult:
    """Plan a scenario: ``planner.plan_scenario(robots.load_scenario("climber-wall"))``."""
    return StancePlanner(scenario, settings, **kwargs).solve()


__all__ = [
    "GoalHeuristic",
    "PlanResult",
    "PlannerSettings",
    "StancePlanner",
    "plan_scenario",
]
