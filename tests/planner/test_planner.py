"""The planner: validity checking, one-step plans on the manifold, a short multi-step plan."""

from __future__ import annotations

import itertools
import math
import time
from pathlib import Path

import numpy as np
import pytest

from experiments.cli import main
from planner import (
    GoalHeuristic,
    PlannerSettings,
    StancePlanner,
    make_backend,
    plan_one_step,
    verify_plan,
)
from planner.plan import Plan
from robots import (
    Goal,
    available_scenarios,
    find_start_configuration,
    load_scenario,
    project_to_manifold,
    region_target,
)
from robots.kinematics import PROJECTION_TOLERANCE


@pytest.fixture(scope="module")
def wall():
    sc = load_scenario("climber-wall")
    q0, _ = find_start_configuration(sc)
    return sc, q0


def test_the_checker_rejects_a_cm_outside_the_region_and_accepts_one_inside(wall):
    sc, q0 = wall
    planner = StancePlanner(sc, PlannerSettings(seed=0))
    validity = planner.validity(sc.start_stance)
    kin = planner.kinematics(sc.start_stance)
    x0 = sc.robot().to_x(q0)
    assert validity(x0)
    cache = planner.guide_cache(sc.start_stance)
    outside = project_to_manifold(kin, x0, com_target=kin.com(x0)[:2] + np.array([0.5, 0.0]),
                      max_iterations=300)
    assert outside.success
    assert not cache.contains(kin.com(outside.x)[:2])
    before = validity.stats.equilibrium_failures
    assert not validity(outside.x)
    assert validity.stats.equilibrium_failures == before + 1


def test_the_cache_is_per_stance_and_reused_across_one_step_queries(wall):
    sc, q0 = wall
    planner = StancePlanner(sc, PlannerSettings(seed=0))
    v1 = planner.validity(sc.start_stance)
    assert planner.validity(dict(sc.start_stance)) is v1
    key = v1.key
    tester = planner.backend.tester(key, v1.stance)
    kin = planner.kinematics(sc.start_stance)
    x0 = sc.robot().to_x(q0)
    cache = planner.guide_cache(sc.start_stance)
    for shift in (0.01, -0.01):
        target = region_target(cache, near=kin.com(x0)[:2] + shift, refine=None)
        goal = project_to_manifold(kin, x0, com_target=target).x
        plan_one_step(kin, v1, x0, goal, time_limit=5.0)
    assert planner.backend.tester(key, v1.stance) is tester
    assert planner.backend.stats.stances == 1


def test_a_one_step_plan_stays_on_the_manifold_and_valid(wall):
    sc, q0 = wall
    planner = StancePlanner(sc, PlannerSettings(seed=3))
    kin = planner.kinematics(sc.start_stance)
    validity = planner.validity(sc.start_stance)
    x0 = sc.robot().to_x(q0)
    target = kin.com(x0)[:2] + np.array([0.0, 0.06])
    goal = project_to_manifold(kin, x0, com_target=target, max_iterations=200)
    assert goal.success and validity(goal.x)
    res = plan_one_step(kin, validity, x0, goal.x, time_limit=10.0, resolution=0.05)
    assert res.path is not None
    for x in res.path:
        assert np.max(np.abs(kin.residual(x))) <= 10 * PROJECTION_TOLERANCE
        assert validity(x)
    assert np.allclose(res.path[0], x0) and np.allclose(res.path[-1], goal.x)


def test_a_short_multi_step_plan_is_found_and_verified(wall, tmp_path):
    sc, q0 = wall
    z0 = sc.robot().com(q0)[2]
    sc.goal = Goal(cm_min=(-10.0, -10.0, z0 + 0.1))
    result = StancePlanner(sc, PlannerSettings(time_limit=60, seed=1)).solve(q0)
    assert result.found, result.message
    plan = result.plan
    assert plan.stance_changes >= 2
    report = verify_plan(plan)
    assert report.ok, report.failures[:5]
    # Made with the default 1 cm margin, the plan fails verification against a larger one.
    assert plan.margin == pytest.approx(0.01)
    strict = Plan.from_dict({**plan.to_dict(), "margin": 0.2})
    strict_report = verify_plan(strict)
    assert not strict_report.ok and strict_report.count("margin") > 0
    eq = result.stats["equilibrium"]
    # Most CM queries need no SOCP (margin queries refine a little more than plain ones).
    assert eq["hits"] > 0.5 * eq["lookups"]
    assert eq["socp_fraction"] < 0.5
    path = tmp_path / "plan.json"
    plan.save(path)
    assert main(["verify", str(path)]) == 0


def test_an_impossible_goal_ends_with_exit_1_within_its_time_limit(tmp_path, capsys):
    """A CM goal above the wall's top holds (3.6 m; the highest is at 2.94 m), within the
    robot's loose reach bound (Robot.cm_reach, 1.02 m) so that the file loads, is searched for
    until the time limit: exit 1, "no plan". Nine metres up is refused at once (exit 2)."""
    source = Path(load_scenario("climber-wall").source or "")
    for z, expected in ((3.6, 1), (9.0, 2)):
        src = source.read_text().replace("cm_min = [-10.0, -10.0, 1.3]",
                                         f"cm_min = [-10.0, -10.0, {z}]")
        path = tmp_path / "far.toml"
        path.write_text(src)
        code = main(["plan", str(path), "--time-limit", "8", "--quiet"])
        assert code == expected
        out, err = capsys.readouterr()
        if expected == 1:
            assert out.startswith("no plan: time limit reached; nearest the goal after")
        else:
            assert err.startswith("error: ") and "goal" in err and err.count("\n") == 1


@pytest.mark.parametrize("argv", [
    ["plan", "no-such-scenario"], ["plan", "climber-wall", "--equilibrium", "magic"],
    ["plan", "climber-wall", "--time-limit", "-1"], ["plan"],
    ["plan", "climber-wall", "--planner", "Dijkstra"],
    ["plan", "climber-wall", "--seed", "-1"], ["plan", "climber-wall", "--seed", str(2**32)],
])
def test_bad_plan_arguments_give_one_error_line_and_exit_2(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1


@pytest.mark.parametrize("field,value", [
    ("seed", -1), ("seed", 2**32), ("seed", 1.5), ("time_limit", 0.0),
    ("time_limit", math.nan), ("resolution", -0.1), ("step_time_limit", math.inf),
    ("margin", -0.01), ("searches", 0), ("searches", True), ("holds_per_limb", -1),
    ("transition_samples", 2.0), ("guided", 1), ("planner", "Dijkstra"),
])
def test_settings_out_of_range_are_a_typed_error_naming_the_setting(field, value):
    """Out of range, a setting raises SettingsError (a PlannerError and a ValueError) before
    any work: when the planner is built, and again when it solves (a setting changed since)."""
    from planner import SettingsError

    with pytest.raises(SettingsError, match=field):
        PlannerSettings(**{field: value}).check()
    sc = load_scenario("hyq-slope")
    with pytest.raises(SettingsError, match=field):
        StancePlanner(sc, PlannerSettings(**{field: value}))
    planner = StancePlanner(sc, PlannerSettings(seed=1))
    setattr(planner.settings, field, value)
    with pytest.raises(SettingsError, match=field):
        planner.solve()


def test_settings_at_the_ends_of_their_ranges_and_numpy_numbers_pass():
    PlannerSettings(seed=0).check()
    PlannerSettings(seed=2**32 - 1, margin=0.0, random_samples=0).check()
    PlannerSettings(seed=np.int64(3), time_limit=np.float32(5.0), searches=np.int32(2)).check()
    PlannerSettings(time_limit=60, planner="KPIECE1").check()  # a whole number of seconds


def test_quiet_prints_only_the_summary(capsys):
    """With --quiet, nothing goes to standard error and the result is one line."""
    assert main(["plan", "hyq-slope", "--seed", "1", "--time-limit", "30", "--quiet"]) == 0
    out, err = capsys.readouterr()
    assert err == "" and out.startswith("found: goal reached;") and out.count("\n") == 1


class _Enough(Exception):
    pass


def test_the_heuristic_is_the_users_to_change(wall):
    """A user's heuristic orders the search: once stances with fl off its start hold exist
    (h = 0), the search expands them rather than the others (h = 10). The test stops the
    search after a fixed amount of work, whatever the machine's speed."""
    _, q0 = wall
    sc = load_scenario("climber-wall")  # its own goal (other tests change the fixture's)
    start_fl = sc.start_stance["fl"]
    expanded: list[str] = []
    moved = []

    def h(robot, terrain, contacts, q):
        if contacts.get("fl", start_fl) != start_fl:
            moved.append(dict(contacts))
            if len([e for e in expanded if "h = 0.0" in e]) >= 4:
                raise _Enough
            return 0.0
        return 10.0

    planner = StancePlanner(sc, PlannerSettings(time_limit=600, seed=0), heuristic=h,
                            progress=expanded.append)
    assert planner.heuristic is h
    with pytest.raises(_Enough):
        planner.solve(q0)
    first = next(i for i, e in enumerate(expanded) if "h = 0.0" in e)
    after = expanded[first:]
    assert sum("h = 0.0" in e for e in after) >= 0.8 * len(after)
    default = GoalHeuristic(sc.goal)
    assert default(sc.robot(), sc.terrain, sc.start_stance, q0) > 0
    assert make_backend("test-sample").name == "test-sample"


def test_a_hold_goal_is_reached_by_putting_the_limb_on_the_hold(wall):
    _, q0 = wall
    sc = load_scenario("climber-wall")
    robot = sc.robot()
    # A hold within fl's reach that no other limb stands on.
    from robots import candidate_holds

    target = candidate_holds(robot, sc.terrain, q0, "fl", set(sc.start_stance.values()))[0]
    sc.goal = Goal(limb="fl", hold=target)
    result = StancePlanner(sc, PlannerSettings(time_limit=60, seed=1)).solve(q0)
    assert result.found, result.message
    final = result.plan.stances[result.plan.steps[-1].stance]
    assert {"limb": "fl", "hold": target} in final
    assert verify_plan(result.plan).ok


def test_limb_holds_keep_a_limb_to_its_holds():
    sc = load_scenario("talos-stairs")
    planner = StancePlanner(sc, PlannerSettings(seed=0))
    q0, _ = find_start_configuration(sc, seed=0)
    from robots import candidate_holds

    for limb in ("left_hand", "right_hand"):
        holds = planner._ordered_holds(q0, limb, sc.start_stance)
        assert holds and set(holds) <= sc.limb_holds[limb]
        reach = candidate_holds(sc.robot(), sc.terrain, q0, limb, set(sc.start_stance.values()))
        assert not set(reach) <= sc.limb_holds[limb]  # treads within reach, refused


def test_a_plan_can_end_with_a_move_of_the_cm_into_the_goal(wall):
    """When the start stance's region already reaches the goal box, the search moves the CM
    into it without changing stance; the plan ends with that move and verifies."""
    sc, q0 = wall
    sc = load_scenario("climber-wall")
    robot = sc.robot()
    com = robot.com(q0)
    # A goal box just ahead of the start CM, inside the start stance's region.
    planner = StancePlanner(sc, PlannerSettings(time_limit=30, seed=1))
    cache = planner.guide_cache(sc.start_stance)
    cache.approx.initialize()
    centre = cache.inner.mean(axis=0)
    target = com[:2] + 0.5 * (centre - com[:2])
    sc.goal = Goal(cm_min=(target[0] - 0.01, target[1] - 0.01, -np.inf),
                   cm_max=(target[0] + 0.01, target[1] + 0.01, np.inf))
    assert not sc.goal.reached_by_cm(com)
    result = StancePlanner(sc, PlannerSettings(time_limit=30, seed=1)).solve(q0)
    assert result.found, result.message
    assert result.stats["search"]["goal_approaches"] == 1
    assert result.plan.stance_changes == 0 and len(result.plan.steps) == 1
    assert verify_plan(result.plan).count("stance sequence") == 0


def test_the_search_restarts_when_every_transition_failed(wall, monkeypatch):
    """With every transition sample failing, the frontier empties and the search restarts from
    the start (fresh samples), until its time limit."""
    sc, q0 = wall
    planner = StancePlanner(sc, PlannerSettings(time_limit=3, seed=1))
    monkeypatch.setattr(planner, "_sample", lambda *args, **kwargs: None)
    result = planner.solve(q0)
    assert not result.found
    assert result.stats["search"]["restarts"] >= 1


@pytest.mark.parametrize("name", available_scenarios())
def test_a_short_search_runs_on_every_shipped_scenario(name):
    """A few seconds of search on each shipped scenario: it expands stances and, if it finds a
    plan, the plan verifies."""
    sc = load_scenario(name)
    result = StancePlanner(sc, PlannerSettings(time_limit=4, seed=1)).solve()
    assert result.stats["search"]["nodes_expanded"] >= 1, result.message
    if result.found:
        assert verify_plan(result.plan).ok


def test_a_lazy_edge_that_cannot_be_planned_drops_its_child():
    from planner.search import _Node

    scenario = load_scenario("hyq-slope")
    planner = StancePlanner(scenario, PlannerSettings(time_limit=1.0, seed=1))
    q0, _ = find_start_configuration(scenario, seed=1)
    parent = _Node(dict(scenario.start_stance), planner.robot.to_x(q0), 0, None, [])
    calls = []
    failing = _Node(dict(scenario.start_stance), parent.x, 1, parent, [],
                    lambda: calls.append(1))  # plans nothing: returns None
    assert not planner._resolve(failing) and not planner._resolve(failing)  # planned once
    assert calls == [1] and planner.stats.lazy_edges_failed == 1
    steps = [(dict(scenario.start_stance), [parent.x, parent.x])]
    ok = _Node(dict(scenario.start_stance), parent.x, 1, parent, [], lambda: steps)
    assert planner._resolve(ok) and ok.steps == steps and ok.pending is None
    assert planner.stats.lazy_edges_planned == 1


def test_candidate_holds_rank_progress_within_a_typical_step_first():
    """ANYmal on its stairs, footholds every 10 cm: the first candidate for a front foot is a
    step of about a typical step towards the goal, not the nearest hold; every candidate within
    a typical step ranks by the progress of the stance's holds alone."""
    from planner.heuristic import typical_step

    sc = load_scenario("anymal-stairs")
    planner = StancePlanner(sc, PlannerSettings(seed=0))
    robot = sc.robot()
    q0, _ = find_start_configuration(sc, seed=0)
    limb = "lf"
    here = robot.limb_positions(q0)[limb]
    step = typical_step(robot, limb)
    holds = planner._ordered_holds(q0, limb, sc.start_stance)
    positions = np.array([sc.terrain.hold(h).r for h in holds])
    distance = np.linalg.norm(positions - here, axis=1)
    nearest = min(np.linalg.norm(sc.terrain.hold(h).r - here)
                  for h in range(len(sc.terrain.holds)) if h not in sc.start_stance.values())
    assert distance[0] > 1.5 * nearest  # not the nearest hold
    assert distance[0] <= step + 1e-9
    assert positions[0][0] > here[0]  # towards the goal (+x)
    # Within a typical step the order follows the progress of the holds' centroid.
    others = [sc.terrain.hold(h).r for k, h in sc.start_stance.items() if k != limb]
    gap = [max(0.6 - float(np.mean([*others, p], axis=0)[0]), 0.0)
           for p in positions[distance <= step]]
    assert gap == sorted(gap) or np.allclose(np.diff(gap)[np.diff(gap) < 0], 0, atol=0.02)


def _one_limb_free(name: str, seed: int, limb: str):
    """A scenario's planner and start configuration (planner coordinates) at ``seed``, and its
    start stance without ``limb``."""
    sc = load_scenario(name)
    planner = StancePlanner(sc, PlannerSettings(seed=seed))
    robot = sc.robot()
    q0, _ = find_start_configuration(sc, seed=seed)
    rest = {k: v for k, v in sc.start_stance.items() if k != limb}
    return sc, planner, robot, robot.to_x(q0), limb, rest


def test_a_swing_line_carries_the_foot_along_the_segment_and_every_state_is_valid():
    """The task-space swing between two lifted holds: every state valid for the three
    standing feet (equilibrium, collisions, limits), on their manifold, at most the resolution
    apart, and the swinging foot within a fraction of the waypoint spacing of the segment."""
    from planner.transitions import SWING_SPACING_REACH

    sc, planner, robot, x0, limb, rest = _one_limb_free("anymal-slope", 0, "lf")
    check = planner.validity(rest)
    t1 = x0 if check(x0) else planner._sample(planner.kinematics(sc.start_stance), x0, check,
                                              rest)
    assert t1 is not None
    target = planner._ordered_holds(robot.to_q(t1), limb, sc.start_stance)[0]
    with check.swinging(limb, [sc.start_stance[limb], target]):
        lift = planner._lifted_hold(limb, sc.start_stance[limb], t1)
        land = planner._lifted_hold(limb, target, t1)
        a = planner._on_virtual_hold(rest, limb, lift, t1, check)
        assert a is not None
        b = planner._on_virtual_hold(rest, limb, land, a, check)
        assert b is not None
        path = planner._swing_line(rest, limb, lift, land, a, b)
        assert path is not None
        assert all(check(x) for x in path)
    kin = planner.kinematics(rest)
    assert max(float(np.max(np.abs(kin.residual(x)))) for x in path) < 1e-4
    from planner.plan import configuration_distance
    assert max(configuration_distance(robot.to_q(u), robot.to_q(v))
               for u, v in itertools.pairwise(path)) <= planner.settings.resolution
    p0, p1 = lift.r, land.r
    u = (p1 - p0) / np.linalg.norm(p1 - p0)
    off = []
    for x in path:
        p = robot.limb_positions(robot.to_q(x))[limb] - p0
        off.append(float(np.linalg.norm(p - (p @ u) * u)))
    assert max(off) < SWING_SPACING_REACH * robot.limb_reach[limb]


def test_a_lifted_waypoint_out_of_reach_falls_back_to_a_lower_one():
    """A rise the leg cannot reach with its other feet planted (three times its reach above
    the hold) gives a waypoint at a lower fraction of it (LIFT_RISE_FRACTIONS), the foot still
    lifted off its hold, valid and on the three feet's manifold; a single height gave none."""
    from planner.transitions import LIFT_RISE_FRACTIONS, swing_clearance

    sc, planner, robot, x0, limb, rest = _one_limb_free("anymal-stairs", 1, "rf")
    hold = sc.start_stance[limb]
    check = planner.validity(rest)
    rise = 3.0 * robot.limb_reach[limb]
    with check.swinging(limb, [hold]):
        assert check(x0)
        for toward_base in (True, False):
            virtual = planner._lifted_hold(limb, hold, x0, rise, toward_base)
            assert planner._on_virtual_hold(rest, limb, virtual, x0, check) is None
        lifted = planner._lift(rest, limb, hold, x0, rise)
        assert lifted is not None
        virtual, x = lifted
        assert check(x)
    h = sc.terrain.hold(hold)
    height = float((virtual.r - h.r) @ h.nu)
    assert swing_clearance(robot, limb) * 0.5 < height < rise * max(
        f for f in LIFT_RISE_FRACTIONS if f < 1.0) + swing_clearance(robot, limb) + 1e-9
    foot = robot.limb_positions(robot.to_q(x))[limb]
    assert float((foot - h.r) @ h.nu) > 0.5 * swing_clearance(robot, limb)
    assert float(np.max(np.abs(planner.kinematics(rest).residual(x)))) < 1e-4


def test_a_swing_up_a_step_climbs_over_the_nose_when_the_straight_segment_cannot():
    """From a waypoint lifted only its clearance off the landing to one above a hold on the
    first step, the straight segment cuts the step's nose; the swing line then rises to the
    higher waypoint's height midway: every state valid, and the foot above the tread (z ≥
    0.15 m) wherever it is over the step (x ≥ 0)."""
    sc, planner, robot, x0, limb, rest = _one_limb_free("anymal-stairs", 1, "rf")
    off = sc.start_stance[limb]
    hold = next(i for i, h in enumerate(sc.terrain.holds) if h.name == "s1_1_2")
    check = planner.validity(rest)
    with check.swinging(limb, [off, hold]):
        lift = planner._lift(rest, limb, off, x0, 0.0)
        assert lift is not None
        new = {**rest, limb: hold}
        t2 = planner._sample(planner.kinematics(new), x0, check, rest, keep_cm=True)
        assert t2 is not None
        land = planner._lift(rest, limb, hold, t2, 0.0)
        assert land is not None
        assert planner._swing_polyline(rest, limb, [lift[0], land[0]], lift[1], land[1]) is None
        path = planner._swing_line(rest, limb, lift[0], land[0], lift[1], land[1])
        assert path is not None
        assert all(check(x) for x in path)
    feet = np.array([robot.limb_positions(robot.to_q(x))[limb] for x in path])
    assert np.all(feet[feet[:, 0] >= 0.0][:, 2] >= 0.15)


def test_densify_joins_a_smooth_segment_with_few_splits():
    """The contraction rule (each half of a split at most DENSIFY_CONTRACTION of it) keeps
    smooth segments: a 20 cm shift of the body on the stance manifold densifies into states
    on the manifold, at most the resolution apart, about as many as a straight line needs."""
    from planner.one_step import densify
    from planner.plan import configuration_distance

    sc = load_scenario("anymal-slope")
    robot = sc.robot()
    q0, _ = find_start_configuration(sc, seed=0)
    planner = StancePlanner(sc, PlannerSettings(seed=0))
    kin = planner.kinematics(sc.start_stance)
    x0 = robot.to_x(q0)
    shifted = x0.copy()
    shifted[0] += 0.1
    shifted[2] -= 0.05
    x1 = project_to_manifold(kin, shifted)
    assert x1.success
    path = densify(kin, [x0, x1.x], 0.05)
    assert path is not None
    steps = [configuration_distance(robot.to_q(u), robot.to_q(v))
             for u, v in itertools.pairwise(path)]
    assert max(steps) <= 0.05
    total = configuration_distance(robot.to_q(x0), robot.to_q(x1.x))
    assert len(path) <= 4 * total / 0.05 + 2
    assert all(float(np.max(np.abs(kin.residual(x)))) < 1e-4 for x in path)


def _one_limb_ahead(name: str, limb: str, dx: float):
    """A scenario's planner (heuristic anchored at the start), its start, and the start stance
    with ``limb`` on the free hold nearest ``dx`` ahead of it (+x)."""
    sc = load_scenario(name)
    planner = StancePlanner(sc, PlannerSettings(seed=1))
    q0, _ = find_start_configuration(sc, seed=1)
    planner.heuristic.anchor(planner.robot, sc.terrain, sc.start_stance, q0)
    H = np.array([h.position for h in sc.terrain.holds])
    here = H[sc.start_stance[limb]]
    ahead = next(int(i) for i in np.argsort(np.linalg.norm(H - (here + [dx, 0, 0]), axis=1))
                 if i not in sc.start_stance.values())
    return sc, planner, q0, {**sc.start_stance, limb: ahead}


def test_free_limbs_move_first_then_the_laggards():
    """The limb stepped ahead is moved last; a free limb (TALOS's hands) before any foot."""
    from planner.search import _Node

    sc, planner, q0, stance = _one_limb_ahead("hyq-flat-sparse", "lf", 0.15)
    for _ in range(5):  # ties are broken at random: the stepped limb is last every time
        order = planner._limb_order(_Node(stance, planner.robot.to_x(q0), 0, None, []))
        assert sorted(order) == sorted(planner.robot.limbs) and order[-1] == "lf"
    assert planner._laggard(stance) != "lf"
    talos = load_scenario("talos-stairs")
    tp = StancePlanner(talos, PlannerSettings(seed=1))
    tq, _ = find_start_configuration(talos, seed=1)
    tp.heuristic.anchor(tp.robot, talos.terrain, talos.start_stance, tq)
    order = tp._limb_order(_Node(dict(talos.start_stance), tp.robot.to_x(tq), 0, None, []))
    free = [limb for limb in tp.robot.limbs if limb not in talos.start_stance]
    assert free and sorted(order[: len(free)]) == sorted(free)
    # The other strategy (a race's odd-numbered searches): the free limbs after the feet,
    # which keep their laggard-first order.
    tp.settings = PlannerSettings(seed=1, free_limbs_first=False)
    last = tp._limb_order(_Node(dict(talos.start_stance), tp.robot.to_x(tq), 0, None, []))
    assert sorted(last[-len(free):]) == sorted(free)
    feet = [limb for limb in last if limb in talos.start_stance]
    lags = tp._lags(talos.start_stance)
    assert [lags[f] for f in feet] == sorted((lags[f] for f in feet), reverse=True)


def test_once_the_laggard_cannot_let_go_no_limb_moves_further_ahead(monkeypatch):
    """HyQ with its left front foot a step ahead: the laggard's lift-off (T1) made to fail,
    every child of the expansion keeps the stance's spread; with it, some child widens it
    (the limbs ahead are free to go further). Candidate holds filtered the same way."""
    sc, planner, q0, stance = _one_limb_ahead("hyq-flat-sparse", "lf", 0.15)
    from planner.search import _Node

    spread = planner._spread(stance)
    assert spread > 0.1
    holds = planner._ordered_holds(q0, "rf", stance)
    kept = planner._ordered_holds(q0, "rf", stance, widen=False)
    assert any(planner._spread({**stance, "rf": h}) > spread + 1e-6 for h in holds)
    assert kept and all(planner._spread({**stance, "rf": h}) <= spread + 1e-6 for h in kept)

    x0 = planner.robot.to_x(q0)
    limb_order, lift_off = planner._limb_order, planner._lift_off

    def children(laggard_stuck: bool) -> list[dict]:
        order: list[list[str]] = []  # the expansion's limb order: its first is the laggard

        def recorded(node):
            order.append(limb_order(node))
            return order[-1]

        def patched(node, limb):
            return None if laggard_stuck and limb == order[0][0] else lift_off(node, limb)
        monkeypatch.setattr(planner, "_limb_order", recorded)
        monkeypatch.setattr(planner, "_lift_off", patched)
        node = _Node(dict(stance), x0, 0, None, [])
        out = [c.contacts for c in planner._expand(node, float("inf"))]
        assert order[0][0] != "lf"  # a laggard: lf is ahead
        return out

    stuck = children(True)
    assert stuck and all(planner._spread(c) <= spread + 1e-6 for c in stuck)
    assert any(planner._spread(c) > spread + 1e-6 for c in children(False))


def test_a_stuck_laggard_charges_the_stances_that_keep_it_on_its_hold(monkeypatch):
    """HyQ with its left front foot a step ahead: an expansion whose laggard (the first limb
    it moves) cannot lift off records it stuck on its hold, and a stance is then charged
    1/(number of limbs) stance changes per such record of its laggard (the limb that lags
    most, the first of those tied) on its hold; an expansion whose laggard lifts off records
    nothing and releases that hold's records."""
    from planner.search import _Node

    sc, planner, q0, stance = _one_limb_ahead("hyq-flat-sparse", "lf", 0.15)
    n = len(planner.robot.limbs)
    assert planner._stuck_charge(stance) == 0.0
    x0 = planner.robot.to_x(q0)
    limb_order, lift_off = planner._limb_order, planner._lift_off
    moved_first: list[str] = []  # each expansion's laggard: HyQ has no free limbs

    def expand(laggard_stuck: bool, first: str | None = None) -> list[dict]:
        def recorded(node):
            order = limb_order(node)
            if first is not None:  # a limb tied for the most lag, first of the tied ones
                order = [first] + [limb for limb in order if limb != first]
            moved_first.append(order[0])
            return order

        def patched(node, limb):
            return None if laggard_stuck and limb == moved_first[-1] else lift_off(node, limb)
        monkeypatch.setattr(planner, "_limb_order", recorded)
        monkeypatch.setattr(planner, "_lift_off", patched)
        return [c.contacts for c in planner._expand(_Node(dict(stance), x0, 0, None, []),
                                                    float("inf"))]

    def expected(contacts: dict, stuck: list[str]) -> float:
        """The charge recounted from the recorded laggards and the heuristic's lags."""
        lags = planner.heuristic.lags(planner.robot, sc.terrain, contacts)
        first = next(k for k in lags if lags[k] == max(lags.values()))  # ties: the first
        return sum(1 for limb in stuck if limb == first and contacts[first] == stance[first]
                   ) / n

    assert expand(False) and planner.stats.laggards_stuck == 0 and not planner._stuck
    stuck: list[str] = []
    for _ in range(3):
        children = expand(True)
        stuck.append(moved_first[-1])
        assert moved_first[-1] != "lf"  # lf is ahead: never the laggard
    assert planner.stats.laggards_stuck == 3
    assert sum(planner._stuck.values()) == 3
    assert planner._stuck_charge(stance) == pytest.approx(expected(stance, stuck))
    charges = [planner._stuck_charge(child) for child in children]
    assert charges == pytest.approx([expected(child, stuck) for child in children])
    assert any(c > 0 for c in charges)  # children that moved another limb keep the charge
    free = (h for h in range(len(sc.terrain.holds)) if h not in stance.values())
    elsewhere = {**stance, **{limb: next(free) for limb in set(stuck)}}
    assert planner._stuck_charge(elsewhere) == 0.0  # the stuck limbs moved on
    held = dict(planner._stuck)
    released = (stuck[-1], stance[stuck[-1]])
    assert released in held
    expand(False, first=stuck[-1])  # it lifts off: that hold is no longer charged
    assert moved_first[-1] == stuck[-1] and released not in planner._stuck
    assert planner._stuck == {k: v for k, v in held.items() if k != released}
    assert planner.stats.laggards_stuck == 3


def test_the_default_portfolio_runs_rrtconnect_then_kpiece1_on_what_it_leaves(wall, monkeypatch):
    """RRTConnect gets the first share of the budget and KPIECE1 the whole budget when
    RRTConnect finds nothing (here nothing can be found: every state but the two ends is
    invalid)."""
    import planner.one_step as one_step
    from experiments.cli.planning_cmds import PLANNER_CHOICES

    assert PlannerSettings().planner == one_step.PORTFOLIO == PLANNER_CHOICES[0]
    assert PLANNER_CHOICES == one_step.PLANNERS
    sc, q0 = wall
    planner = StancePlanner(sc, PlannerSettings(seed=0))
    kin = planner.kinematics(sc.start_stance)
    x0 = sc.robot().to_x(q0)
    target = kin.com(x0)[:2] + np.array([0.0, 0.06])
    goal = project_to_manifold(kin, x0, com_target=target, max_iterations=200).x
    validity = planner.validity(sc.start_stance)
    ends = [x0, goal]

    class OnlyTheEnds:
        stats, profile = validity.stats, validity.profile

        def __call__(self, x):
            return any(np.allclose(x, e, atol=1e-9) for e in ends)

    built = []
    real = one_step._ompl

    def recording():
        ob, og, ou = real()

        class Planners:
            def __getattr__(self, name):
                attr = getattr(og, name)
                if name in ("RRTConnect", "KPIECE1"):
                    def make(si):
                        built.append(name)
                        return attr(si)
                    return make
                return attr
        return ob, Planners(), ou

    monkeypatch.setattr(one_step, "_ompl", recording)
    res = plan_one_step(kin, OnlyTheEnds(), x0, goal, time_limit=0.3)
    assert res.path is None and built == ["RRTConnect", "KPIECE1"]


def _swing_with_no_waypoint(monkeypatch):
    """An ANYmal leg's swing where no lifted waypoint exists and every state but the two ends
    is invalid (so the direct path fails and OMPL runs its whole budget), with every
    :func:`plan_one_step` call recorded as (use_ompl, planner, time limit) before the real
    planner runs. Returns (planner, rest, limb, hold, x0, goal, deadline, calls)."""
    import planner.search as search

    sc, planner, robot, x0, limb, rest = _one_limb_free("anymal-slope", 0, "lf")
    calls = []
    real = search.plan_one_step

    def recording(kin, validity, a, b, *, time_limit=2.0, planner=search.PORTFOLIO,
                  use_ompl=True, **kwargs):
        calls.append((use_ompl, planner, time_limit))  # then the real planner (OMPL) runs
        return real(kin, validity, a, b, time_limit=time_limit, planner=planner,
                    use_ompl=use_ompl, **kwargs)

    kin = planner.kinematics(rest)
    goal = project_to_manifold(kin, x0, com_target=kin.com(x0)[:2] + np.array([0.03, 0.0]),
                               max_iterations=200).x
    validity = planner.validity(rest)
    ends = [x0, goal]

    class OnlyTheEnds:  # every state but the two ends invalid: no path, OMPL runs its budget
        stats, profile = validity.stats, validity.profile

        def __call__(self, x):
            return any(np.allclose(x, e, atol=1e-9) for e in ends)

    monkeypatch.setattr(search, "plan_one_step", recording)
    monkeypatch.setattr(planner, "_lift", lambda *args, **kwargs: None)
    monkeypatch.setattr(planner, "validity", lambda contacts: OnlyTheEnds())
    monkeypatch.setattr(planner, "_fallback_worth_trying", lambda: True)  # drawn: see below
    deadline = time.perf_counter() + 60.0
    return planner, rest, limb, sc.start_stance[limb], x0, goal, deadline, calls


def test_a_swing_without_lifted_waypoints_falls_back_to_the_quick_planner(monkeypatch):
    """When no lifted waypoint can be found, the end-to-end OMPL fallback runs only the
    portfolio's first planner for its share of the budget (it failed ~60 % of the time at the
    whole 0.8 s); a single planner setting keeps its whole budget."""
    from planner.one_step import FIRST_PLANNER_SHARE

    planner, rest, limb, hold, x0, goal, deadline, calls = _swing_with_no_waypoint(monkeypatch)
    assert planner._swing(rest, limb, hold, hold, x0, goal, deadline) is None
    step = planner.settings.step_time_limit
    assert calls[0][0] is False  # the direct path first
    assert calls[1][:2] == (True, "RRTConnect")
    assert calls[1][2] == pytest.approx(FIRST_PLANNER_SHARE * step)
    calls.clear()
    planner.settings.planner = "KPIECE1"
    planner._swing(rest, limb, hold, hold, x0, goal, deadline)
    assert calls[1][:2] == (True, "KPIECE1") and calls[1][2] == pytest.approx(step)


def test_a_placement_from_the_air_without_an_approach_from_above_runs_no_fallback(monkeypatch):
    """A free limb placed on a hold (``lift_off`` None) whose touch-down has no lifted
    waypoint fails after the direct path: the quick OMPL fallback never placed one (0 of 26
    tries on TALOS's hands, docs/NOTES.md, sessions 11 and 12). A limb that lifts off a hold
    keeps it (the test above)."""
    planner, rest, limb, hold, x0, goal, deadline, calls = _swing_with_no_waypoint(monkeypatch)
    one_step_calls = planner.stats.one_step_calls
    assert planner._swing(rest, limb, None, hold, x0, goal, deadline) is None
    assert [c[0] for c in calls] == [False]  # the direct path only
    assert planner.stats.placements_unapproached == 1
    assert planner.stats.one_step_calls == one_step_calls
    calls.clear()
    assert planner._swing(rest, limb, hold, hold, x0, goal, deadline) is None
    assert [c[0] for c in calls] == [False, True]  # a move: the direct path, then the fallback
    assert planner.stats.placements_unapproached == 1


def test_the_fallback_runs_as_often_as_it_has_found_paths(monkeypatch):
    """The quick fallback is drawn with its Laplace success rate in this search: at even odds
    before any try, rarely after 98 failures, about half the time after 49 paths in 98; a
    skipped fallback is a failed swing, counted."""
    planner, rest, limb, hold, x0, goal, deadline, calls = _swing_with_no_waypoint(monkeypatch)
    draw = type(planner)._fallback_worth_trying.__get__(planner)  # the real draw
    stats = planner.stats

    def rate(found: int, tried: int, draws: int = 4000) -> float:
        stats.fallbacks_found, stats.fallbacks_tried = found, tried
        return sum(draw() for _ in range(draws)) / draws

    assert rate(0, 0) == pytest.approx(0.5, abs=0.05)
    assert rate(0, 98) == pytest.approx(0.01, abs=0.01)
    assert rate(49, 98) == pytest.approx(0.5, abs=0.05)
    assert rate(98, 98) == pytest.approx(0.99, abs=0.01)
    monkeypatch.setattr(planner, "_fallback_worth_trying", lambda: False)
    calls.clear()
    stats.fallbacks_found = stats.fallbacks_tried = stats.fallbacks_skipped = 0
    assert planner._swing(rest, limb, hold, hold, x0, goal, deadline) is None
    assert [c[0] for c in calls] == [False]  # the direct path only
    assert (stats.fallbacks_skipped, stats.fallbacks_tried) == (1, 0)
    monkeypatch.setattr(planner, "_fallback_worth_trying", lambda: True)
    assert planner._swing(rest, limb, hold, hold, x0, goal, deadline) is None
    assert (stats.fallbacks_tried, stats.fallbacks_found) == (1, 0)


def test_the_later_planner_runs_as_often_as_it_has_found_paths(monkeypatch):
    """A portfolio's later planner (KPIECE1 after RRTConnect) runs only when the search's
    Laplace draw says so (``continue_portfolio``): skipped, the motion ends after the first
    planner with the skip counted and said; run, it is counted tried and (no path here) not
    found. The draw itself is the fallback's rule over the later planners' own counts."""
    from planner.one_step import plan_one_step

    planner, rest, limb, hold, x0, goal, deadline, calls = _swing_with_no_waypoint(monkeypatch)
    stats = planner.stats

    class Fixed:  # the search's generator, drawing one fixed number
        def __init__(self, u):
            self.u = u

        def random(self):
            return self.u

    planner.rng = Fixed(0.99)  # above (0 + 1)/(0 + 2): skipped
    assert planner._one_step(rest, x0, goal, deadline) is None
    assert (stats.later_planners_skipped, stats.later_planners_tried) == (1, 0)
    planner.rng = Fixed(0.0)  # below any rate: run
    assert planner._one_step(rest, x0, goal, deadline) is None
    assert (stats.later_planners_tried, stats.later_planners_found) == (1, 0)
    stats.later_planners_found, stats.later_planners_tried = 0, 98
    planner.rng = Fixed(0.02)  # above 1/100 after 98 failures: skipped
    assert not planner._later_planner_worth_trying()
    stats.later_planners_found = 49
    planner.rng = Fixed(0.49)  # below 50/100 after 49 paths in 98: run
    assert planner._later_planner_worth_trying()
    # plan_one_step itself: what ran, and why it stopped.
    kin, validity = planner.kinematics(rest), planner.validity(rest)
    skipped = plan_one_step(kin, validity, x0, goal, time_limit=0.3,
                            continue_portfolio=lambda: False)
    assert skipped.path is None and skipped.planners_run == 1 and skipped.solved_by is None
    assert "later planner skipped" in skipped.reason
    both = plan_one_step(kin, validity, x0, goal, time_limit=0.3,
                         continue_portfolio=lambda: True)
    assert both.path is None and both.planners_run == 2 and "skipped" not in both.reason


class _FixedDraw:
    """The search's generator with ``random()`` (the Laplace draws) fixed at ``u``; every
    other draw its own."""

    def __init__(self, rng: np.random.Generator, u: float):
        self._rng, self.u = rng, u

    def random(self) -> float:
        return self.u

    def __getattr__(self, name: str):
        return getattr(self._rng, name)


def test_a_hold_out_of_reach_skips_the_other_cm_targets_and_tries_random_starts(monkeypatch):
    """When a transition sample's first projection cannot reach the contacts (a hold beyond
    the leg's reach with the other feet planted), its other CM targets, which differ only in
    the secondary task, are not tried: one guided projection, then the random samples (when
    the search's draw runs them: :meth:`TransitionSampling._random_samples_worth_trying`)."""
    import planner.transitions as transitions

    sc, planner, robot, x0, limb, rest = _one_limb_free("anymal-stairs", 1, "rf")
    foot = robot.limb_positions(robot.to_q(x0))[limb]
    far = max(range(len(sc.terrain.holds)),
              key=lambda h: float(np.linalg.norm(sc.terrain.hold(h).r - foot)))
    assert np.linalg.norm(sc.terrain.hold(far).r - foot) > 2.0 * robot.limb_reach[limb]
    guided = []
    real = transitions.project_to_manifold

    def counting(kin, x, **kwargs):
        guided.append(kwargs.get("com_target") is not None)
        return real(kin, x, **kwargs)

    monkeypatch.setattr(transitions, "project_to_manifold", counting)
    check = planner.validity(rest)
    planner.rng = _FixedDraw(planner.rng, 0.0)  # the draw runs the random samples
    with check.swinging(limb, [sc.start_stance[limb], far]):
        t2 = planner._sample(planner.kinematics({**rest, limb: far}), x0, check, rest,
                             keep_cm=True)
    assert t2 is None
    assert guided == [True]
    assert planner.stats.guided_unreachable == 1
    assert planner.stats.random_samples == planner.settings.random_samples
    assert (planner.stats.random_after_unreachable_tried,
            planner.stats.random_after_unreachable_found) == (1, 0)


def test_a_cm_the_region_holds_is_projected_once(monkeypatch):
    """A transition sample that keeps the CM (T2) projects towards the CM first; when the
    guide's region holds the CM, the guide's own first target is that same point, and it is
    not projected again (the same start and target give the same configuration): with every
    configuration refused, each CM target is tried once, then the patient retry."""
    import planner.transitions as transitions

    sc, planner, robot, x0, limb, rest = _one_limb_free("anymal-stairs", 1, "rf")
    check = planner.validity(rest)
    near = planner.kinematics(sc.start_stance).com(x0)[:2]
    assert planner.guide_cache(rest).contains(near)  # the three feet's region holds the CM
    foot = robot.limb_positions(robot.to_q(x0))[limb]
    hold = min((h for h in range(len(sc.terrain.holds)) if h != sc.start_stance[limb]),
               key=lambda h: float(np.linalg.norm(sc.terrain.hold(h).r - foot)))
    targets = []
    real = transitions.project_to_manifold

    def recording(kin, x, **kwargs):
        if kwargs.get("com_target") is not None:
            targets.append(np.array(kwargs["com_target"], dtype=float))
        return real(kin, x, **kwargs)

    monkeypatch.setattr(transitions, "project_to_manifold", recording)
    monkeypatch.setattr(check, "valid_q", lambda q: False)  # every sample refused
    planner.rng = _FixedDraw(planner.rng, 0.99)  # no random samples
    with check.swinging(limb, [sc.start_stance[limb], hold]):
        assert planner._sample(planner.kinematics({**rest, limb: hold}), x0, check, rest,
                               keep_cm=True) is None
    assert planner.stats.guided_unreachable == 0  # every target reached the contacts
    guided, patient = targets[:-1], targets[-1]
    assert len(guided) == planner.settings.transition_samples  # the CM, then 5 of the guide's
    np.testing.assert_array_equal(guided[0], near)
    assert not any(np.array_equal(t, near) for t in guided[1:])
    np.testing.assert_array_equal(patient, near)


def test_random_samples_run_as_often_as_they_have_found_transitions():
    """After guided targets that all failed, a transition sample's random samples run when
    the search's Laplace draw says so, counted apart for targets out of reach and targets
    reached but invalid; skipped, none is drawn and the skip is counted. Without guided
    targets (``guided`` off), and for a lift-off (``draw`` off: no posture found marks the
    limb stuck), they always run."""
    sc, planner, robot, x0, limb, rest = _one_limb_free("anymal-stairs", 1, "rf")
    foot = robot.limb_positions(robot.to_q(x0))[limb]
    far = max(range(len(sc.terrain.holds)),
              key=lambda h: float(np.linalg.norm(sc.terrain.hold(h).r - foot)))
    stats, check = planner.stats, planner.validity(rest)
    kin = planner.kinematics({**rest, limb: far})

    rng = planner.rng

    def sample(u: float, guided: bool = True):
        planner.rng = _FixedDraw(rng, u)
        planner.settings.guided = guided
        with check.swinging(limb, [sc.start_stance[limb], far]):
            return planner._sample(kin, x0, check, rest, keep_cm=True)
    assert sample(0.99) is None  # above (0 + 1)/(0 + 2): skipped
    assert (stats.random_phases_skipped, stats.random_samples) == (1, 0)
    assert stats.random_after_unreachable_tried == 0
    assert sample(0.0) is None  # below any rate: run, nothing found (out of reach)
    assert stats.random_samples == planner.settings.random_samples
    assert (stats.random_after_unreachable_tried, stats.random_after_invalid_tried) == (1, 0)
    stats.random_after_unreachable_tried = 98
    assert sample(0.02) is None  # above 1/100 after 98 failures: skipped
    assert stats.random_phases_skipped == 2
    stats.random_after_invalid_found, stats.random_after_invalid_tried = 49, 98
    planner.rng = _FixedDraw(rng, 0.02)
    assert not planner._random_samples_worth_trying(unreachable=True)  # its own counts
    assert planner._random_samples_worth_trying(unreachable=False)  # 0.02 < 50/100
    before = stats.random_samples
    assert sample(0.99, guided=False) is None  # no guided targets: not drawn, always run
    assert stats.random_samples == before + planner.settings.random_samples
    assert stats.random_phases_skipped == 3  # (the draw above, not this sample)
    planner.settings.guided = True
    planner.rng = _FixedDraw(rng, 0.99)
    before = stats.random_samples
    with check.swinging(limb, [sc.start_stance[limb], far]):  # a lift-off's: never drawn
        assert planner._sample(kin, x0, check, rest, keep_cm=True, draw=False) is None
    assert stats.random_samples == before + planner.settings.random_samples
    assert stats.random_phases_skipped == 3


def test_a_shorter_stall_window_gives_up_sooner_on_a_hold_out_of_reach_only():
    """``stall_window``: on a hold out of reach the projection fails either way, sooner with a
    short window; on a reachable one it converges to the same configuration."""
    sc, planner, robot, x0, limb, rest = _one_limb_free("anymal-stairs", 1, "rf")
    foot = robot.limb_positions(robot.to_q(x0))[limb]
    holds = sorted(range(len(sc.terrain.holds)),
                   key=lambda h: float(np.linalg.norm(sc.terrain.hold(h).r - foot)))
    near, far = sc.start_stance[limb], holds[-1]
    for hold, reachable in ((near, True), (far, False)):
        kin = planner.kinematics({**rest, limb: hold})
        target = kin.com(x0)[:2]
        long_ = project_to_manifold(kin, x0, com_target=target, max_iterations=80)
        short = project_to_manifold(kin, x0, com_target=target, max_iterations=80,
                                    stall_window=4)
        assert long_.success is short.success is reachable
        if reachable:
            assert np.allclose(long_.x, short.x, atol=1e-5)
        else:
            assert short.iterations < long_.iterations
