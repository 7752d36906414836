"""planner.profile: exclusive stage times, and a search's profile partitions its time."""

from __future__ import annotations

import itertools

import pytest

import planner.profile as profile_module
from planner import PlannerSettings, StancePlanner
from planner.profile import STAGES, Stage, StageProfile
from robots import find_start_configuration, load_scenario


def test_the_innermost_stage_is_charged(monkeypatch):
    clock = itertools.count()  # one second per reading
    monkeypatch.setattr(profile_module, "perf_counter", lambda: float(next(clock)))
    p = StageProfile()          # t = 0
    p.enter("ik")               # 1
    with Stage(p, "validity"):  # 2 .. 5
        p.enter("projection")   # 3
        p.exit()                # 4
    p.exit()                    # 6
    times = p.to_dict(total=10.0)
    assert times["ik"] == 1 + 1 and times["validity"] == 1 + 1 and times["projection"] == 1
    assert times["search"] == pytest.approx(10.0 - 5)
    assert set(times) == {*STAGES, "search"}


def test_a_search_profile_sums_to_its_time_and_splits_validity():
    scenario = load_scenario("hyq-slope")
    q0, _ = find_start_configuration(scenario, seed=1)
    result = StancePlanner(scenario, PlannerSettings(time_limit=8.0, seed=1)).solve(q0)
    stages, search = result.stats["profile"], result.stats["search"]
    assert sum(stages.values()) == pytest.approx(search["time_total"], rel=1e-9)
    assert min(stages.values()) >= 0.0 and stages["validity"] > 0 and stages["ik"] > 0
    v = result.stats["validity"]
    parts = v["time_limits"] + v["time_equilibrium"] + v["time_collisions"] + v["torque_time"]
    assert 0 < parts <= v["time"] <= stages["validity"] * (1 + 1e-9)
    # Lazy edges: every stance on the plan had its one-step paths planned when popped.
    assert search["lazy_edges_planned"] >= 1
    if result.found:
        assert search["lazy_edges_planned"] >= result.plan.stats["stance_changes"] // 2
