"""Equilibrium backends of the validity checker, the plan file, and ``stanceplan verify``."""

from __future__ import annotations

import json

import numpy as np
import pytest

from equilibrium import Contact, InvalidQuery, SocpPerQuery, SolverError, Stance
from experiments.cli import main
from planner import (
    BACKENDS,
    Plan,
    PlanFileError,
    PlanStep,
    UnknownBackend,
    make_backend,
    verify_plan,
)
from planner.equilibrium_backends import SocpBackend
from planner.validity import StanceValidity, ValidityStats
from robots import (
    CollisionChecker,
    StanceKinematics,
    find_start_configuration,
    load_scenario,
    project_to_manifold,
)


@pytest.fixture(scope="module")
def wall():
    sc = load_scenario("climber-wall")
    robot = sc.robot()
    q0, _ = find_start_configuration(sc)
    kin = StanceKinematics(robot, sc.terrain, sc.start_stance)
    return sc, robot, q0, kin


def small_plan(sc, robot, q0, kin, shift=0.004, steps=10) -> Plan:
    """A one-step plan: the CM slides sideways along the stance manifold."""
    x = robot.to_x(q0)
    c0 = kin.com(x)[:2]
    path = [q0]
    for k in range(1, steps + 1):
        x = project_to_manifold(kin, x, com_target=c0 + np.array([0.0, shift * k])).x
        path.append(robot.to_q(x))
    return Plan(robot=robot.name, urdf=str(robot.spec.urdf_path()), mass=robot.mass,
                gravity=[0.0, 0.0, -9.81], holds=[h.to_dict() for h in sc.terrain.holds],
                limbs=robot.limbs,
                stances=[[{"limb": k, "hold": v} for k, v in sc.start_stance.items()]],
                steps=[PlanStep(0, path)], boxes=[b.to_dict() for b in sc.terrain.boxes],
                package_dirs=robot.spec.package_dirs(), srdf=str(robot.spec.srdf_path()),
                resolution=0.05, stats={"test": True})


def test_exact_backends_agree_with_one_socp_per_query(wall):
    sc, robot, q0, kin = wall
    stance = kin.equilibrium_stance()
    key = tuple(sorted(sc.start_stance.items()))
    rng = np.random.default_rng(0)
    pts = rng.uniform([-0.4, -0.6], [0.4, 0.4], size=(400, 2))
    truth = SocpPerQuery(stance).contains_many(pts)
    for name in ("test-sample", "socp"):
        backend = make_backend(name)
        got = np.array([backend.contains(key, stance, p) for p in pts])
        assert np.array_equal(got, truth), name
    ts = make_backend("test-sample")
    for p in pts:
        ts.contains(key, stance, p)
    stats = ts.stats.to_dict()
    assert stats["queries"] == 400 and stats["stances"] == 1
    assert stats["socp_fraction"] < 0.1  # the point of TEST-SAMPLE


def test_a_margin_query_answers_as_contains_and_contains_checks_every_point(wall):
    sc, robot, q0, kin = wall
    stance = kin.equilibrium_stance()
    key = tuple(sorted(sc.start_stance.items()))
    rng = np.random.default_rng(3)
    pts = [(float(x), float(y)) for x, y in rng.uniform([-0.4, -0.6], [0.4, 0.4], (300, 2))]
    fast, checked = make_backend("test-sample"), make_backend("test-sample")
    query = fast.query(key, stance, 0.01)
    assert [query(p) for p in pts] == [checked.contains(key, stance, p, 0.01) for p in pts]
    # contains checks any point, the fast query's callers make theirs
    for bad in ((0.0, 0.0, 0.0), ("a", "b"), (0.0, float("nan"))):
        with pytest.raises(InvalidQuery):
            checked.contains(key, stance, bad, 0.01)


def test_the_cache_is_per_stance_and_reused(wall):
    sc, robot, q0, kin = wall
    stance = kin.equilibrium_stance()
    backend = make_backend("test-sample")
    a = backend.cache(("a",), stance)
    assert backend.cache(("a",), stance) is a
    assert backend.cache(("b",), stance) is not a


def test_approximate_backends_exist_and_differ_on_steep_holds(wall):
    sc, robot, q0, kin = wall
    stance = kin.equilibrium_stance()
    rng = np.random.default_rng(1)
    pts = rng.uniform([-0.4, -0.6], [0.4, 0.4], size=(500, 2))
    truth = SocpPerQuery(stance).contains_many(pts)
    polygon = make_backend("polygon")
    wrong = sum(polygon.contains(("k",), stance, p) != t for p, t in zip(pts, truth, strict=True))
    assert wrong > 0  # the support polygon is wrong on a wall
    assert set(BACKENDS) == {"test-sample", "socp", "project", "polygon", "linear"}
    with pytest.raises(UnknownBackend, match="available"):
        make_backend("magic")


def test_a_plan_round_trips(tmp_path, wall):
    """The file form keeps every key; verification itself is in test_verify.py (this plan
    comes from the planner's kinematics, which verify need not accept)."""
    plan = small_plan(*wall)
    plan.margin, plan.start = 0.01, plan.stances[0]
    path = tmp_path / "plan.json"
    plan.save(path)
    doc = json.loads(path.read_text())
    for key in ("robot", "urdf", "mass", "gravity", "holds", "limbs", "stances", "steps",
                "stats", "margin", "start"):
        assert key in doc
    assert len(doc["steps"][0]["path"][0]) == 7 + wall[1].n_joints
    again = Plan.load(path)
    assert again.to_dict() == plan.to_dict()
    assert verify_plan(again).configurations == len(plan.steps[0].path)


def test_malformed_plan_files_are_typed_errors(tmp_path, capsys):
    path = tmp_path / "p.json"
    path.write_text("{")
    with pytest.raises(PlanFileError, match="malformed"):
        Plan.load(path)
    path.write_text(json.dumps({"robot": "climber"}))
    with pytest.raises(PlanFileError, match="missing key"):
        Plan.load(path)
    assert main(["verify", str(path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("error: ") and err.count("\n") == 1


def test_a_malformed_configuration_is_named_with_what_is_wrong(tmp_path, wall):
    """A configuration shorter than its step's first, or with a NaN, is refused with its step
    and index, and what is wrong with it."""
    doc = small_plan(*wall).to_dict()
    short = json.loads(json.dumps(doc))
    short["steps"][0]["path"][1] = short["steps"][0]["path"][1][:-2]
    path = tmp_path / "short.json"
    path.write_text(json.dumps(short))
    n = len(doc["steps"][0]["path"][0])
    with pytest.raises(PlanFileError, match=rf"steps\[0\]\.path\[1\]: .* {n - 2} entries, "
                                            rf"the step's first {n}"):
        Plan.load(path)
    bad = json.loads(json.dumps(doc))
    bad["steps"][0]["path"][0][3] = float("nan")
    path.write_text(json.dumps(bad))
    with pytest.raises(PlanFileError, match=r"steps\[0\]\.path\[0\]: .*non-finite"):
        Plan.load(path)
    for value, message in ((None, "a configuration is a list of numbers"),
                           ("0.5", "a configuration is a list of numbers"),
                           (1.5, "base quaternion of norm")):
        bad = json.loads(json.dumps(doc))
        if isinstance(value, float):
            bad["steps"][0]["path"][0][3:7] = [v * value for v in bad["steps"][0]["path"][0][3:7]]
        else:
            bad["steps"][0]["path"][0][3] = value
        path.write_text(json.dumps(bad))
        with pytest.raises(PlanFileError, match=rf"steps\[0\]\.path\[0\]: .*{message}"):
            Plan.load(path)


# A stance of anymal-stairs (seed 2, one SOCP per query) and a CM 0.2 mm from its region's
# edge where Clarabel stops with a NumericalError, fresh solve included (three parallel
# normals: the feasible forces there have no interior).
DEGENERATE = Stance(contacts=(
    Contact((0.7403971754631852, 0.3957750855552433, 0.45), (0.0, 0.0, 1.0), 0.8561448369466855),
    Contact((-0.04073636566520529, 0.4050673083625672, 0.0), (0.0, 0.0, 1.0), 0.767570840555851),
    Contact((0.3524618758144386, -0.200030808347541, 0.3), (0.0, 0.0, 1.0), 0.7073919396001394)),
    mass=52.13484999999999)
UNDECIDED_CM = (0.10133151040885276, 0.1864237974177094)


def test_an_undecided_equilibrium_query_rejects_the_configuration(wall):
    with pytest.raises(SolverError, match="NumericalError"):
        SocpPerQuery(DEGENERATE).contains(UNDECIDED_CM)

    class Degenerate(SocpBackend):  # the real solver, asked the recorded query
        def query(self, key, stance, margin=0.0):
            ask = super().query("degenerate", DEGENERATE, margin)
            return lambda cm_xy: ask(UNDECIDED_CM)

    sc, robot, q, _ = wall
    stats = ValidityStats()
    check = StanceValidity(robot, sc.terrain, dict(sc.start_stance),
                           StanceKinematics(robot, sc.terrain, sc.start_stance)
                           .equilibrium_stance(), Degenerate(),
                           CollisionChecker(robot, sc.terrain), stats)
    assert not check.valid_q(q)
    assert stats.solver_failures == 1 and stats.equilibrium_failures == 0


def test_verify_against_the_scenario_catches_an_edited_world(tmp_path, capsys):
    """A plan's holds and boxes are its world: raised with the robot, or removed, they still
    make a consistent plan. Given the scenario, verify compares them (kind "scenario")."""
    from planner import PlannerSettings, plan_scenario, scenario_world, verify_plan
    from robots import load_scenario

    sc = load_scenario("hyq-slope")
    result = plan_scenario(sc, PlannerSettings(time_limit=60, seed=1, margin=0.01))
    assert result.found, result.message
    plan = result.plan
    report = verify_plan(plan, scenario_world(sc))
    assert report.ok, report.failures
    assert "scenario" not in report.skipped
    assert "scenario" in verify_plan(plan).skipped  # without it: not checked, and said so
    doc = plan.to_dict()
    for hold in doc["holds"]:
        hold["position"][2] += 0.03
    edited = Plan.from_dict(json.loads(json.dumps(doc)))
    report = verify_plan(edited, scenario_world(sc))
    assert report.count("scenario") == 1
    assert "holds[0].position[2]" in report.tallies["scenario"].worst_message
    doc = plan.to_dict()
    doc["boxes"] = []
    path = tmp_path / "plan.json"
    path.write_text(json.dumps(doc))
    assert main(["verify", str(path), "--scenario", "hyq-slope"]) == 1
    out = capsys.readouterr().out
    assert "scenario: 1 violation" in out and "boxes (0 entries, not" in out
    assert main(["verify", str(path), "--scenario", "no-such-scenario"]) == 2
    # A plan cut short of the goal, and one whose limbs use holds the scenario does not
    # allow them: consistent plans of the scenario's world, which --scenario refuses.
    world = scenario_world(sc)
    doc = plan.to_dict()
    doc["steps"] = doc["steps"][:2]
    short = Plan.from_dict(json.loads(json.dumps(doc)))
    assert verify_plan(short).ok  # a valid motion on its own
    report = verify_plan(short, world)
    assert report.count("scenario") == 1
    assert "goal: the plan ends with the CM at" in report.tallies["scenario"].worst_message
    limb, hold = next((c["limb"], c["hold"]) for c in plan.stances[plan.steps[0].stance])
    others = [h for h in range(len(sc.terrain.holds)) if h != hold]
    report = verify_plan(plan, {**world, "limb_holds": {limb: others}})
    assert report.count("scenario") == 1
    assert f"step 0 puts {limb} on hold {hold}" in report.tallies["scenario"].worst_message
    last = {(c["limb"], c["hold"]) for c in plan.stances[plan.steps[-1].stance]}
    elsewhere = next(h for h in range(len(sc.terrain.holds)) if (limb, h) not in last)
    report = verify_plan(plan, {**world, "goal": {"limb": limb, "hold": elsewhere}})
    assert report.count("scenario") == 1
    assert f"does not have {limb} on hold {elsewhere}" in report.tallies["scenario"].worst_message
    at = next(iter(last))
    assert verify_plan(plan, {**world, "goal": {"limb": at[0], "hold": at[1]}}).ok
