"""Plan shortening (planner.shortcut): two moves of one limb in a row become one move."""

from __future__ import annotations

import time

import pytest

from planner import PlannerSettings, StancePlanner, verify_plan
from planner.search import _Node
from planner.shortcut import _move, merge_consecutive_moves
from robots import find_start_configuration, load_scenario


def _two_moves_of_one_limb(name: str, seed: int):
    """A planner, and a chain start → a limb moved → the same limb moved again, from the
    search's own expansion (children generated and their lazy edges planned)."""
    scenario = load_scenario(name)
    planner = StancePlanner(scenario, PlannerSettings(seed=seed))
    q0, _ = find_start_configuration(scenario, seed=seed, margin=planner.settings.margin)
    start = _Node(dict(scenario.start_stance), planner.robot.to_x(q0), 0, None, [])
    deadline = time.perf_counter() + 60
    for first in planner._expand(start, deadline):
        if not planner._resolve(first):
            continue
        limb = _move(start, first)[0]
        for second in planner._expand(first, deadline):
            move = _move(first, second)
            if move is not None and move[0] == limb and move[2] != start.contacts[limb] \
                    and planner._resolve(second):
                return planner, [start, first, second]
    pytest.fail("no two moves of one limb in a row")


def test_two_moves_of_one_limb_become_one_and_the_plan_verifies():
    planner, chain = _two_moves_of_one_limb("hyq-slope", 1)
    start, _, second = chain
    merged = merge_consecutive_moves(planner, chain, time.perf_counter() + 60)
    assert len(merged) == 2 and planner.stats.moves_merged == 1
    node = merged[1]
    assert node.contacts == second.contacts and node.x is second.x
    stats: dict = {}
    before = planner._plan_from(chain, dict(stats))
    after = planner._plan_from(merged, stats)
    assert before.stance_changes == 4 and after.stance_changes == 2
    assert verify_plan(after).ok
    # The move starts where the first one let go of its hold, and ends where the second
    # touched down.
    assert after.steps[0].path[0] == pytest.approx(planner.robot.to_q(start.x))
    assert after.steps[-1].path[-1] == pytest.approx(planner.robot.to_q(second.x))


def test_a_merge_whose_swing_fails_keeps_both_moves(monkeypatch):
    planner, chain = _two_moves_of_one_limb("hyq-slope", 1)
    monkeypatch.setattr(planner, "_swing", lambda *args, **kwargs: None)
    assert merge_consecutive_moves(planner, chain, time.perf_counter() + 60) == chain
    assert planner.stats.moves_merged == 0


def test_moves_of_different_limbs_are_not_merged():
    planner, chain = _two_moves_of_one_limb("hyq-slope", 1)
    start, first, _ = chain
    limb = _move(start, first)[0]
    deadline = time.perf_counter() + 60
    other = next(c for c in planner._expand(first, deadline)
                 if _move(first, c) is not None and _move(first, c)[0] != limb
                 and planner._resolve(c))
    assert merge_consecutive_moves(planner, [start, first, other], deadline) == \
        [start, first, other]
