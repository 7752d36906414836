"""The search's heuristic: how many stance changes remain to the goal (:class:`GoalHeuristic`).

Its unit is the CM progress one stance change typically makes, from the robot's own reach
(:func:`typical_advance`), so that the same weight means the same greediness for a 2.5 kg
Solo-12 and an 87 kg HyQ. Users may pass any callable ``h(robot, terrain, contacts, q)`` to
:class:`planner.StancePlanner` instead.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from robots import Goal, Robot, Terrain

Contacts = dict[str, int]

STEP_PER_REACH: float = 0.5
"""A limb's typical step, as a fraction (dimensionless) of its reach (hip to foot)."""


def typical_step(robot: Robot, limb: str) -> float:
    """A limb's typical step (m): STEP_PER_REACH × its reach."""
    return STEP_PER_REACH * float(robot.limb_reach[limb])


def typical_advance(robot: Robot) -> float:
    """CM progress (m) one stance change typically makes.

    In a gait cycle every limb is lifted and placed once (2 stance changes per limb) and the
    CM moves one step, STEP_PER_REACH × the median reach: the advance per stance change is
    that step over 2 × the number of limbs (2.7 cm for the climber, 5 cm for HyQ).

    A larger estimate makes h too small and the search close to breadth-first: with 1/8 of
    the reach (twice this for four limbs) Solo-12 on level ground expanded 400–650 stances for
    a 40-change plan and found 1 of 3 seeds in 60 s; with this, 3 of 3 (seeds 1–3), 43–97
    expansions (docs/NOTES.md).
    """
    reach = float(np.median(list(robot.limb_reach.values())))
    return STEP_PER_REACH * reach / (2 * len(robot.limbs))


STANCE_WEIGHT: float = 0.5
"""Share (dimensionless) of :class:`GoalHeuristic`'s CM estimate taken from the stance's holds
rather than from the configuration's CM (see there)."""


@dataclass
class GoalHeuristic:
    """h(node): distance still to cover, in stance changes.

    For a CM goal: the distance (m) from an estimate of the CM to the goal box divided by
    ``advance`` (m of CM progress one stance change typically makes; by default
    :func:`typical_advance` of the robot). The estimate blends the configuration's CM with
    the CM the stance itself suggests (``stance_weight`` of the latter): each standing limb
    votes for its hold plus its offset to the start CM (from its start hold, or, for a limb
    free at the start, from its end-effector there; :meth:`anchor`), and the stance suggests
    the vote of the limb that lags most (farthest from the goal). A node's configuration
    keeps the CM where the last transition left it, so without the stance's vote a foot step
    forward and a step sideways look alike until a later transition moves the CM. The
    laggard's vote, not the mean, because every limb must come along: with the mean a stance
    with one foot far ahead looked half-way there, and the search spent its time on split
    stances the trailing limb could not leave (TALOS with one foot on the top step, the other
    on the landing). For a hold goal: the distance from the limb's end-effector to the goal
    hold divided by ``advance``, plus 1 while the limb is not on it. ``weight`` multiplies h
    in f = g + weight·h (weight > 1: greedier).
    """

    goal: Goal
    advance: float | None = None
    weight: float = 4.0
    stance_weight: float = STANCE_WEIGHT
    _offsets: dict[str, np.ndarray] = field(default_factory=dict, repr=False)

    def anchor(self, robot: Robot, terrain: Terrain, contacts: Contacts, q: np.ndarray
               ) -> None:
        """Record the start: each limb's offset to the CM from its hold, or, for a free limb,
        from its end-effector (a hand placed later then votes, and lags, like the feet)."""
        com = robot.com(q)
        ends = robot.limb_positions(q)
        self._offsets = {limb: com - (terrain.hold(contacts[limb]).r if limb in contacts
                                      else ends[limb]) for limb in robot.limbs}

    def _votes(self, terrain: Terrain, contacts: Contacts) -> dict[str, np.ndarray]:
        """Each standing limb's vote (m): its hold plus its start offset to the CM."""
        return {limb: terrain.hold(h).r + self._offsets[limb] for limb, h in contacts.items()
                if limb in self._offsets}

    def estimated_com(self, robot: Robot, terrain, contacts: Contacts, q: np.ndarray
                      ) -> np.ndarray:
        """The blended CM estimate (m) of the class docstring."""
        com = robot.com(q)
        votes = list(self._votes(terrain, contacts).values())
        if not votes or self.stance_weight <= 0:
            return com
        if self.goal.kind != "cm":
            return (1.0 - self.stance_weight) * com + self.stance_weight * np.mean(votes, axis=0)
        laggard = max(votes, key=self._gap)
        return (1.0 - self.stance_weight) * com + self.stance_weight * laggard

    def lags(self, robot: Robot, terrain: Terrain, contacts: Contacts) -> dict[str, float]:
        """How far (m) each standing limb's vote is from the goal: the CM goal's box, or the
        goal hold. The search moves the limbs that lag most first
        (``StancePlanner._limb_order``)."""
        votes = self._votes(terrain, contacts)
        if self.goal.kind == "cm":
            return {limb: self._gap(vote) for limb, vote in votes.items()}
        target = terrain.hold(self.goal.hold or 0).r
        return {limb: float(np.linalg.norm(vote - target)) for limb, vote in votes.items()}

    def _gap(self, point: np.ndarray) -> float:
        """Distance (m) from a point to the CM goal's box."""
        lo, hi = np.array(self.goal.cm_min), np.array(self.goal.cm_max)
        return float(np.linalg.norm(np.maximum(lo - point, 0.0) + np.maximum(point - hi, 0.0)))

    def __call__(self, robot: Robot, terrain, contacts: Contacts, q: np.ndarray) -> float:
        advance = self.advance if self.advance is not None else typical_advance(robot)
        if self.goal.kind == "cm":
            return self._gap(self.estimated_com(robot, terrain, contacts, q)) / advance
        assert self.goal.limb is not None and self.goal.hold is not None
        if contacts.get(self.goal.limb) == self.goal.hold:
            return 0.0
        p = robot.limb_positions(q)[self.goal.limb]
        d = float(np.linalg.norm(p - terrain.hold(self.goal.hold).r))
        return d / advance + 1.0
