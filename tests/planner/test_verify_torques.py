"""``stanceplan verify`` on plans made with torque limits (rule 7, planner/verify/torques.py)."""

from __future__ import annotations

import json

import numpy as np
import pinocchio as pin
import pytest

from experiments.cli import main
from planner import Plan, PlanFileError, verify_plan
from planner.plan_assembly import assemble_plan
from planner.verify.model import build_model
from planner.verify.torques import TorqueAnswer, TorqueChecker, TorquePoint
from robots import StanceKinematics, find_start_configuration, load_scenario, sample_on_manifold
from robots.physical_rules import TORQUE_RATIO_TOLERANCE
from robots.torques import TorqueEquilibrium, joint_torque_limits


@pytest.fixture(scope="module")
def start():
    sc = load_scenario("climber-wall-torques")
    q, _ = find_start_configuration(sc, margin=0.01)
    return sc, q


def standing_plan(sc, q, torque_limits: bool = True) -> Plan:
    """A one-configuration plan: standing at q in the start stance."""
    robot = sc.robot()
    return assemble_plan(robot, sc.terrain, [], (sc.start_stance, robot.to_x(q)),
                         start=sc.start_stance, margin=0.01, resolution=0.05, stats={},
                         torque_limits=torque_limits)


def test_a_plan_made_with_torque_limits_records_them_and_verifies(start):
    sc, q = start
    plan = standing_plan(sc, q)
    assert plan.torque_limits
    assert plan.joint_torque_limits == joint_torque_limits(sc.robot()).as_dict()
    again = Plan.from_dict(json.loads(json.dumps(plan.to_dict())))
    assert again.torque_limits and again.joint_torque_limits == plan.joint_torque_limits
    report = verify_plan(again)
    assert report.ok, report.lines()
    assert 0 < report.worst_torque_ratio <= 1
    assert any(line.startswith("torque: ok, largest") for line in report.lines())


def test_lowering_a_limit_in_the_plan_makes_verify_fail_naming_the_joint(start, tmp_path,
                                                                       capsys):
    sc, q = start
    plan = standing_plan(sc, q)
    need = TorqueEquilibrium(sc.robot(), sc.terrain, sc.start_stance).solve(q)
    data = plan.to_dict()
    data["joint_torque_limits"] = {j: 0.05 * v for j, v in plan.joint_torque_limits.items()}
    weak = Plan.from_dict(data)
    report = verify_plan(weak)
    assert not report.ok and report.count("torque") == 1
    assert report.tallies["torque"].worst > 1
    assert "needs" in report.tallies["torque"].worst_message
    assert any(j in report.tallies["torque"].worst_message for j in plan.joint_torque_limits)
    # the other rules still hold
    assert sum(t.count for k, t in report.tallies.items() if k != "torque") == 0
    path = tmp_path / "weak.json"
    weak.save(path)
    assert main(["verify", str(path)]) == 1
    assert "torque: 1 violation" in capsys.readouterr().out
    # a limit just above what the worst joint needs still verifies
    data["joint_torque_limits"] = {**plan.joint_torque_limits,
                                   need.worst_joint: need.required * 1.001}
    assert verify_plan(Plan.from_dict(data)).ok


def test_a_plan_made_without_torque_limits_is_not_checked_for_them(start):
    sc, q = start
    plan = standing_plan(sc, q, torque_limits=False)
    data = plan.to_dict()
    assert "torque_limits" not in data and "joint_torque_limits" not in data
    report = verify_plan(plan)
    assert report.ok
    assert any(line.startswith("torque: not checked") for line in report.lines())


def _start_points(sc, vm, q) -> list[TorquePoint]:
    """The torque check's contact points of the start stance at q (each foot's contact
    point on its hold), in the verifier's model ``vm``."""
    robot = sc.robot()
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    points = []
    for limb, h in sorted(sc.start_stance.items()):
        hold = sc.terrain.hold(h)
        centre = data.oMf[robot.limb_frame(limb)].translation
        points.append(TorquePoint(vm.frames[limb],
                                  centre - robot.contact_geometry[limb].radius * hold.nu,
                                  hold.nu, hold.friction, h))
    return points


def test_verify_and_the_planner_find_the_same_ratio_with_their_own_formulations(start):
    """Two formulations of the same SOCP (robots.torques: computeGeneralizedGravity,
    LOCAL_WORLD_ALIGNED Jacobians, an updated solver; verify: RNEA, LOCAL Jacobians rotated,
    fresh solvers, per-hold force sums) on configurations sampled on the stance manifold."""
    sc, q = start
    robot = sc.robot()
    plan = standing_plan(sc, q)
    vm = build_model(plan)
    limits = joint_torque_limits(robot).scaled(0.5)  # so that some are over the limits
    checker = TorqueChecker(vm.model, limits.as_dict(), {}, np.array(plan.gravity))
    ours = TorqueEquilibrium(robot, sc.terrain, sc.start_stance, limits)
    kin = StanceKinematics(robot, sc.terrain, sc.start_stance)
    rng = np.random.default_rng(5)
    over = 0
    for _ in range(12):
        res = sample_on_manifold(kin, rng, robot.to_x(q), base_spread=0.02,
                                 rotation_spread=0.05, attempts=3)
        if not res.success:
            continue
        x = robot.to_q(res.x)
        a = ours.solve(x)
        b = checker.check(x, _start_points(sc, vm, x))
        if not a.feasible and a.worst_joint is None:
            assert b.answer is TorqueAnswer.NO_EQUILIBRIUM
            continue
        assert b.answer is TorqueAnswer.SOLVED
        assert b.ratio == pytest.approx(a.ratio, rel=10 * TORQUE_RATIO_TOLERANCE)
        over += a.ratio > 1
    assert over >= 1


@pytest.mark.parametrize(("change", "message"), [
    ({"torque_limits": "yes"}, "torque_limits: true or false"),
    ({"torque_limits": True, "joint_torque_limits": {}}, "needs joint_torque_limits"),
    ({"torque_limits": True, "joint_torque_limits": {"fl_knee": -1.0}}, "positive"),
    ({"joint_torque_limits": [1, 2]}, "an object"),
])
def test_malformed_torque_keys_are_plan_file_errors(start, change, message):
    sc, q = start
    data = {**standing_plan(sc, q).to_dict(), **change}
    with pytest.raises(PlanFileError, match=message):
        Plan.from_dict(data)


def test_a_plan_whose_limits_miss_a_joint_is_a_model_violation(start):
    sc, q = start
    data = standing_plan(sc, q).to_dict()
    data["joint_torque_limits"].pop("fl_knee")
    report = verify_plan(Plan.from_dict(data))
    assert report.count("model") == 1 and "fl_knee" in report.tallies["model"].worst_message
    assert any(line.startswith("torque: not checked") for line in report.lines())


def test_limits_above_the_urdfs_motors_are_a_model_violation(start):
    """A plan may record limits below the URDF's effort limits (a robot file's choice), never
    above them: verify compares with the URDF, not with the plan's own data."""
    sc, q = start
    plan = standing_plan(sc, q)
    data = plan.to_dict()
    joint = sorted(plan.joint_torque_limits)[0]
    data["joint_torque_limits"] = {**plan.joint_torque_limits, joint: 1000.0}  # URDF: 20 N·m
    report = verify_plan(Plan.from_dict(data))
    assert not report.ok and report.count("model") == 1
    assert joint in report.tallies["model"].worst_message


def test_an_almost_solved_torque_answer_must_respect_the_holds_limits(start, monkeypatch):
    """A solution labelled ``AlmostSolved`` is judged by its forces (the residual check), all
    of them: one that balances the robot but pushes a hold harder than its limit is a solver
    failure, not a torque ratio (the real solver finds no equilibrium under that limit)."""
    import clarabel
    import scipy.sparse as sp

    sc, q = start
    robot = sc.robot()
    plan = standing_plan(sc, q)
    vm = build_model(plan)
    limits = joint_torque_limits(robot).as_dict()
    points = _start_points(sc, vm, q)
    assert all(p.friction > 0 for p in points)  # no frictionless rows: the limit row is first
    limited = {points[0].hold: 1.0}  # newtons: far below its share of the weight
    checker = TorqueChecker(vm.model, limits, limited, np.array(plan.gravity))
    assert checker.check(q, points).answer is TorqueAnswer.NO_EQUILIBRIUM
    real = clarabel.DefaultSolver
    n_zero = 6  # the base's wrench rows

    def without_the_limit(P, c, A, b, cones, settings):  # solves with the limit row dropped
        A = sp.csc_matrix(A)
        keep = np.delete(np.arange(A.shape[0]), n_zero)
        lin = A.shape[0] - n_zero - 3 * (len(cones) - 2)
        cones = [clarabel.ZeroConeT(n_zero), clarabel.NonnegativeConeT(lin - 1),
                 *cones[2:]]
        inner = real(P, c, A[keep], np.asarray(b)[keep], cones, settings)

        class Relabelled:
            def solve(self):
                solution = inner.solve()
                assert solution.status == clarabel.SolverStatus.Solved
                return type("Solution", (), {"status": clarabel.SolverStatus.AlmostSolved,
                                             "x": np.asarray(solution.x)})()
        return Relabelled()
    monkeypatch.setattr(clarabel, "DefaultSolver", without_the_limit)
    assert checker.check(q, points).answer is TorqueAnswer.SOLVER_FAILED
