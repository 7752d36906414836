"""Scenarios: shipped ones are feasible; collisions; every bad input is a typed error."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from equilibrium import TestSampleCache
from experiments.cli import main
from robots import (
    Box,
    CollisionChecker,
    NoFeasibleConfiguration,
    ScenarioError,
    StanceKinematics,
    Terrain,
    UnknownHold,
    available_scenarios,
    find_start_configuration,
    flat_ground,
    generator_options,
    load,
    load_scenario,
)


def test_the_suite_covers_every_catalogued_robot():
    used = {load_scenario(name).robot().name for name in available_scenarios()}
    assert used >= {"climber", "hyq", "anymal", "solo12", "talos", "go2", "anymal_c"}
    assert len(available_scenarios()) >= 12
    assert all(load_scenario(name).description for name in available_scenarios())


@pytest.mark.parametrize("name", available_scenarios())
def test_every_shipped_scenario_has_a_feasible_start(name):
    sc = load_scenario(name)
    q, report = find_start_configuration(sc, margin=0.01)  # the planner's default margin
    assert report.feasible, report.reasons()
    assert sc.robot().within_limits(q)


def test_a_start_within_the_margin_of_the_edge_is_pulled_inside(tmp_path):
    """climber-wall's start stance on another 70° wall: projected as guessed, the CM lands
    4 mm inside the region's edge. The start search must pull it the margin inside, although
    the CM is already in the region (it used to aim at the CM itself there, and the posture
    pull held it back), and say "margin" when it cannot."""
    text = (Path(__file__).parents[2] / "robots" / "scenarios" / "climber-wall.toml").read_text()
    text = text.replace("seed = 3", "seed = 11\noptions = { steepness_deg = 70.0 }")
    sc = load_scenario(write(tmp_path, text))
    _, loose = find_start_configuration(sc, margin=0.0)
    assert loose.feasible
    q, report = find_start_configuration(sc, margin=0.01)
    assert report.feasible, report.reasons()
    kin = StanceKinematics(sc.robot(), sc.terrain, sc.start_stance)
    cache = TestSampleCache(kin.equilibrium_stance())
    assert cache.contains(sc.robot().com(q)[:2], margin=0.01)
    with pytest.raises(NoFeasibleConfiguration, match="less than the margin 5 m inside"):
        find_start_configuration(sc, margin=5.0, attempts=2)


def test_collisions_are_found_and_standing_contacts_ignored():
    robot = load("climber")
    terrain = flat_ground(0)
    checker = CollisionChecker(robot, terrain)
    q = robot.q_ref.copy()
    radius = robot.contact_geometry["fl"].radius
    q[2] -= min(p[2] for p in robot.limb_positions(q).values()) - radius
    H = np.array([h.position for h in terrain.holds])
    holds = {limb: [terrain.holds[int(np.argmin(np.linalg.norm(H - p + [0, 0, radius],
                                                                axis=1)))]]
             for limb, p in robot.limb_positions(q).items()}
    # Feet resting on the ground at (or within the feature radius of) their holds: allowed.
    assert not checker.in_collision(q, holds)
    sunk = q.copy()
    sunk[2] -= 0.25  # chassis through the ground
    assert checker.in_collision(sunk, holds)
    boxed = CollisionChecker(robot, Terrain(terrain.holds, terrain.boxes + (
        Box(tuple(q[:3]), (0.05, 0.05, 0.05), name="post"),)))
    assert ("base_link_0", "terrain_post") in boxed.colliding_pairs(q, holds)


def test_self_collision_is_found():
    robot = load("climber")
    checker = CollisionChecker(robot, Terrain(flat_ground(0).holds, ()))
    q = robot.q_ref.copy()
    idx = {robot.model.names[j]: robot.model.joints[j].idx_q for j in range(2, robot.model.njoints)}
    assert not checker.colliding_pairs(q)
    # Two neighbouring legs stretched out horizontally and yawed towards each other: their
    # tibias cross about 0.41 m from the hips (the legs are 0.43 m long).
    for name, value in (("fl_hip_yaw", 1.0), ("hl_hip_yaw", -1.0), ("fl_hip_pitch", 0.0),
                        ("hl_hip_pitch", 0.0), ("fl_knee", 0.0), ("hl_knee", 0.0)):
        q[idx[name]] = value
    pairs = {frozenset(p) for p in checker.colliding_pairs(q)}
    assert frozenset(("fl_tibia_0", "hl_tibia_0")) in pairs


def write(tmp_path, text, name="s.toml"):
    p = tmp_path / name
    p.write_text(text)
    return p


GOOD = """
name = "t"
robot = "climber"
[terrain]
generator = "flat_ground"
[start]
stance = { fl = 0 }
[goal]
cm_min = [0.5, -1.0, -1.0]
"""


@pytest.mark.parametrize("text,field", [
    (GOOD.replace('robot = "climber"', 'robot = "climbr"'), "robot"),
    (GOOD.replace('generator = "flat_ground"', 'generator = "flat_groud"'), "terrain.generator"),
    (GOOD.replace("[start]", "[start]\nbase_positon = [0, 0, 1]"), "start.base_positon"),
    (GOOD.replace("stance = { fl = 0 }", "stance = { flx = 0 }"), "start.stance.flx"),
    (GOOD.replace("stance = { fl = 0 }", "stance = { fl = 99999 }"), "start.stance.fl"),
    (GOOD.replace("stance = { fl = 0 }", 'stance = { fl = "nowhere" }'), "start.stance.fl"),
    (GOOD.replace('name = "t"', 'nme = "t"'), "nme"),
    (GOOD.replace("cm_min = [0.5, -1.0, -1.0]", 'limb = "fl"'), "goal"),
    (GOOD.replace("[goal]\ncm_min = [0.5, -1.0, -1.0]", ""), "goal"),
    (GOOD.replace("[goal]", "[limb_holds]\nflx = [0]\n[goal]"), "limb_holds.flx"),
    (GOOD.replace("[goal]", '[limb_holds]\nfl = ["zz*"]\n[goal]'), "limb_holds.fl"),
    (GOOD.replace("[goal]", "[limb_holds]\nfl = []\n[goal]"), "start.stance.fl"),  # never placed
    (GOOD.replace("[goal]", "[limb_holds]\nfl = [1, 2]\n[goal]"), "start.stance.fl"),
    (GOOD.replace("cm_min = [0.5, -1.0, -1.0]", 'limb = "fl"\nhold = 3\ncm_min = [0, 0, 0]'),
     "goal"),
    (GOOD.replace("cm_min = [0.5, -1.0, -1.0]", "cm_min = [50.0, -1.0, -1.0]"), "goal"),
    (GOOD.replace('generator = "flat_ground"', 'generator = "flat_ground"\n'
                  'options = { spacng = 0.1 }'), "terrain.options.spacng"),
])
def test_a_scenario_typo_names_the_field_and_the_file(tmp_path, text, field):
    path = write(tmp_path, text)
    with pytest.raises(ScenarioError) as info:
        load_scenario(path)
    assert info.value.field == field
    assert str(path) in str(info.value) and field in str(info.value)


def test_a_typo_is_met_with_what_exists(tmp_path):
    """An unknown generator option suggests the nearest one and lists them all; an unknown
    hold name gives the holds' count, their first and last names and the nearest ones."""
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, GOOD.replace(
            'generator = "flat_ground"', 'generator = "flat_ground"\noptions = { spacng = 0.1 }')))
    message = str(info.value)
    assert "did you mean 'spacing'?" in message
    assert all(k in message for k in generator_options("flat_ground"))
    with pytest.raises(ScenarioError) as info:
        load_scenario(write(tmp_path, GOOD.replace("stance = { fl = 0 }",
                                                   'stance = { fl = "g1_99" }')))
    holds = flat_ground(0).holds
    message = str(info.value)
    assert f"{len(holds)} holds: {holds[0].name} … {holds[-1].name}" in message
    assert "closest: g1_" in message


def test_show_holds_lists_the_holds_of_a_file_whose_stance_names_none(tmp_path, capsys):
    """``scenario show FILE --holds`` on a file whose start stance names a hold that does not
    exist: every hold on standard output, then one error line and exit status 2."""
    path = write(tmp_path, GOOD.replace("stance = { fl = 0 }", 'stance = { fl = "g1_99" }'))
    assert main(["scenario", "show", str(path), "--holds"]) == 2
    out, err = capsys.readouterr()
    holds = flat_ground(0).holds
    assert out.count("  hold ") == len(holds) and f" {holds[-1].name}: " in out
    assert err.startswith("error: ") and err.count("\n") == 1 and "g1_99" in err
    assert "--holds` lists them" in err


def test_a_cm_goal_out_of_every_stance_s_reach_is_refused(tmp_path):
    """The goal box's distance from the nearest hold against Robot.cm_reach: a box just
    within it loads, one just beyond it does not."""
    robot = load("climber")
    edge = max(h.position[0] for h in flat_ground(0).holds)
    near = edge + 0.9 * robot.cm_reach
    far = edge + 1.1 * robot.cm_reach
    load_scenario(write(tmp_path, GOOD.replace("cm_min = [0.5, -1.0, -1.0]",
                                               f"cm_min = [{near}, -1.0, -1.0]")))
    with pytest.raises(ScenarioError, match="never more than") as info:
        load_scenario(write(tmp_path, GOOD.replace("cm_min = [0.5, -1.0, -1.0]",
                                                   f"cm_min = [{far}, -1.0, -1.0]")))
    assert info.value.field == "goal"


@pytest.mark.parametrize("name", ["climber", "hyq", "talos", "g1"])
def test_cm_reach_bounds_the_cm_s_distance_from_every_contact(name):
    """At random joint angles (limits ignored: the bound holds for any), the CM's distance
    from each limb's farthest contact point (a sole's corners, a foot sphere's surface) never
    exceeds Robot.cm_reach; the largest seen is a sizeable part of it (not a vacuous bound)."""
    import pinocchio as pin

    robot = load(name)
    rng = np.random.default_rng(0)
    worst = 0.0
    for _ in range(200):
        q = pin.integrate(robot.model, pin.neutral(robot.model),
                          rng.uniform(-np.pi, np.pi, robot.model.nv))
        com = pin.centerOfMass(robot.model, robot.data, q)
        pin.updateFramePlacements(robot.model, robot.data)
        for limb, fid in robot.limb_frames.items():
            g = robot.contact_geometry[limb]
            M = robot.data.oMf[fid]
            pts = g.local_points @ M.rotation.T + M.translation
            far = float(np.max(np.linalg.norm(pts - com, axis=1))) + g.radius
            worst = max(worst, far)
    assert worst <= robot.cm_reach
    assert worst > 0.3 * robot.cm_reach


def test_command_line_lists_the_generators_with_every_option(capsys):
    """``scenario generators``: every generator, its docstring's first line, each of its
    options with its default as TOML (arrays for tuples, lower-case booleans)."""
    from robots import GENERATORS, generator_summary

    assert main(["scenario", "generators"]) == 0
    out = capsys.readouterr().out
    for name in GENERATORS:
        assert f"{name}: {generator_summary(name)}" in out
        for option in generator_options(name):
            assert f"{option} = " in out
    assert "friction = [0.7, 0.9]" in out and "handrail = true" in out


def test_cm_reach_counts_a_prismatic_joint_s_travel(tmp_path):
    """The climber with its front-left foot on a 0–0.6 m sliding joint: with the joint
    extended, the CM is farther from that foot than the revolute climber's bound; the bound
    grows by the travel and still holds; a slide with huge limits makes it as huge."""
    import pinocchio as pin

    climber = load("climber")
    urdf = climber.spec.urdf_path().read_text()
    fixed = '<joint name="fl_foot_joint" type="fixed">'
    assert fixed in urdf
    for k, (limit, expected) in enumerate((('lower="0" upper="0.6"', climber.cm_reach + 0.6),
                                           ('lower="-1e30" upper="1e30"', 1e30))):
        text = urdf.replace(fixed, '<joint name="fl_foot_joint" type="prismatic">').replace(
            '<origin xyz="0.2 0 0" rpy="0 0 0"/>\n  </joint>\n  <link name="fl_foot">',
            f'<origin xyz="0.2 0 0" rpy="0 0 0"/><axis xyz="1 0 0"/><limit {limit} '
            'effort="50" velocity="1"/>\n  </joint>\n  <link name="fl_foot">', 1)
        (tmp_path / f"tele{k}.urdf").write_text(text)  # one name each: load() caches
        (tmp_path / f"tele{k}.toml").write_text(
            f'name = "tele{k}"\nurdf = "tele{k}.urdf"\n'
            + "".join(f'[limbs.{n}]\nframe = "{n}_foot"\n' for n in ("fl", "hl", "hr", "fr")))
        robot = load(str(tmp_path / f"tele{k}.toml"))
        if expected == 1e30:
            assert robot.cm_reach >= 1e30
            continue
        assert robot.cm_reach == pytest.approx(expected, abs=1e-6)
        q = pin.neutral(robot.model)
        q[robot.model.joints[robot.model.getJointId("fl_foot_joint")].idx_q] = 0.6
        com = pin.centerOfMass(robot.model, robot.data, q)
        pin.updateFramePlacements(robot.model, robot.data)
        far = float(np.linalg.norm(robot.data.oMf[robot.limb_frames["fl"]].translation - com))
        assert climber.cm_reach < far + robot.contact_geometry["fl"].radius <= robot.cm_reach


def test_malformed_and_missing_scenario_files(tmp_path):
    with pytest.raises(ScenarioError, match="malformed"):
        load_scenario(write(tmp_path, "name = [", "bad.toml"))
    with pytest.raises(ScenarioError, match="malformed"):
        load_scenario(write(tmp_path, "{", "bad.json"))
    with pytest.raises(ScenarioError, match="no scenario"):
        load_scenario("no-such-scenario")
    ok = load_scenario(write(tmp_path, json.dumps({
        "name": "j", "robot": "climber", "terrain": {"generator": "flat_ground"},
        "start": {"stance": {"fl": 0}}, "goal": {"limb": "fl", "hold": 3}}), "ok.json"))
    assert ok.goal.kind == "hold"


def test_an_unreachable_start_stance_raises_a_typed_error(tmp_path):
    text = GOOD.replace("stance = { fl = 0 }", "stance = { fl = 0, hr = 180 }")
    sc = load_scenario(write(tmp_path, text))
    with pytest.raises(NoFeasibleConfiguration, match="no feasible start configuration"):
        find_start_configuration(sc, attempts=3)


def test_a_start_stance_with_no_equilibrium_names_the_scenario_and_its_holds(tmp_path):
    """On a 130° overhang the climber's four ledges hold no CM position in equilibrium: the
    error names the scenario and the stance, not only the empty region."""
    text = """
name = "overhang"
robot = "climber"
[terrain]
generator = "climbing_wall"
seed = 7
options = { steepness_deg = 130.0, spacing = 0.22, jitter = 0.03, ledge_deg = [55.0, 85.0] }
[start]
stance = { fl = "h1_3", fr = "h1_1", hl = "h3_3", hr = "h3_1" }
base_position = [0.3, -0.15, 0.66]
base_rotation = [0.0, 1.4835, 0.0]
[goal]
cm_min = [-10.0, -10.0, 1.12]
"""
    sc = load_scenario(write(tmp_path, text))
    with pytest.raises(NoFeasibleConfiguration,
                       match=r"overhang: .*fl on h1_3.*empty support region"):
        find_start_configuration(sc, attempts=3)


def test_unknown_hold_index_is_typed():
    with pytest.raises(UnknownHold, match=r"indices 0\.\."):
        flat_ground(0).hold(10**6)


def test_command_line_lists_robots_and_shows_a_scenario(capsys):
    assert main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in ("climber", "hyq", "anymal", "solo12", "talos"):
        assert name in out
    assert main(["scenario", "show", "climber-wall"]) == 0
    out = capsys.readouterr().out
    assert "feasible" in out and "fl on hold" in out
    q = np.array(json.loads(out.split("q = ")[1]))
    assert q.shape == (load("climber").model.nq,)


@pytest.mark.parametrize("argv", [["scenario", "show", "nope"], ["scenario", "show"],
                                  ["scenario", "frob"]])
def test_command_line_bad_scenarios_give_one_error_line(capsys, argv):
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1


def test_command_line_scenario_typo_exits_2(tmp_path, capsys):
    path = write(tmp_path, GOOD.replace('robot = "climber"', 'robot = "climbr"'))
    assert main(["scenario", "show", str(path)]) == 2
    err = capsys.readouterr().err
    assert str(path) in err and "robot" in err and "available" in err


@pytest.mark.parametrize("name", ["talos-walk", "talos-stairs"])
def test_the_talos_sole_scenarios_load_and_have_a_feasible_start(name):
    sc = load_scenario(name)
    assert sc.description and sc.robot_name == "talos"
    assert set(sc.start_stance) == {"left_foot", "right_foot"}
    feet = [sc.terrain.hold(i) for i in sc.start_stance.values()]
    assert sorted(round(h.position[1], 1) for h in feet) == [-0.1, 0.1]
    assert all(abs(h.position[0] - feet[0].position[0]) < 0.03 for h in feet)
    q, report = find_start_configuration(sc)
    assert report.feasible, report.reasons()


def test_talos_stairs_goal_is_beyond_the_top_nose_and_40_cm_up():
    sc = load_scenario("talos-stairs")
    robot = sc.robot()
    q, _ = find_start_configuration(sc)
    nose = (3 - 1) * 0.30  # step 3's nose (x, m)
    assert sc.goal.cm_min[0] == pytest.approx(nose)
    assert sc.goal.cm_min[2] >= robot.com(q)[2] + 0.4
    assert {h.name for h in sc.terrain.holds} >= {"rail_0", "s3_2_4"}


def test_limb_holds_restrict_the_holds_a_limb_may_use(tmp_path):
    sc = load_scenario(write(tmp_path, GOOD.replace("[goal]", "[limb_holds]\nfl = [0, 2]\n[goal]")))
    assert sc.limb_holds == {"fl": frozenset({0, 2})}
    assert sc.allowed("fl", 2) and not sc.allowed("fl", 1) and sc.allowed("fr", 1)
    stairs = load_scenario("talos-stairs")
    rail = {i for i, h in enumerate(stairs.terrain.holds) if h.name.startswith("rail_")}
    assert rail and stairs.limb_holds["left_hand"] == rail
