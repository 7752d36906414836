"""Torque-limited static equilibrium (robots/torques.py) against independent computations.

Ground truth: τ = RNEA(q, 0, 0) − Σ J_iᵀ f_i with each contact point's Jacobian taken by finite
differences of its position along Pinocchio's tangent directions (not the module's analytic
Jacobians, nor its ``computeGeneralizedGravity``), and the URDF's effort limits read from its
text.
"""

from __future__ import annotations

import re
import shutil
from pathlib import Path

import numpy as np
import pinocchio as pin
import pytest

from equilibrium import TestSampleCache
from robots import (
    RobotFileError,
    StanceKinematics,
    find_start_configuration,
    load,
    load_robot_file,
    load_scenario,
)
from robots.catalog import CATALOG
from robots.exceptions import TorqueLimitError, TorqueSolverError
from robots.robot import ROBOT_FILES
from robots.torques import (
    TorqueEquilibrium,
    TorqueLimits,
    TorqueStatus,
    joint_torque_limits,
    torque_test,
    urdf_torque_limits,
)

FD_STEP = 1e-7
"""Finite-difference step (rad or m) of the independent Jacobians."""


@pytest.fixture(scope="module")
def wall():
    sc = load_scenario("climber-wall")
    q, _ = find_start_configuration(sc, margin=0.01)
    return sc, q


def contact_points(robot, terrain, contacts, q) -> list[tuple[int, np.ndarray]]:
    """(frame id, contact point in the frame) of every point contact or sole corner at q: a foot
    sphere's point nearest its hold (centre − radius·normal), fixed to the foot's body."""
    data = robot.model.createData()
    pin.framesForwardKinematics(robot.model, data, q)
    out = []
    for limb, h in sorted(contacts.items()):
        g = robot.contact_geometry[limb]
        fid = robot.limb_frame(limb)
        M = data.oMf[fid]
        for p in g.local_points:
            world = M.act(p) - (g.radius * terrain.hold(h).nu if not g.is_surface else 0.0)
            out.append((fid, M.actInv(world)))
    return out


def fd_jacobian(model, q, fid, local) -> np.ndarray:
    """3 × nv world Jacobian of a body point by central differences along pin.integrate."""
    data = model.createData()
    J = np.zeros((3, model.nv))
    for k in range(model.nv):
        dv = np.zeros(model.nv)
        dv[k] = FD_STEP
        ends = []
        for sign in (1.0, -1.0):
            qk = pin.integrate(model, q, sign * dv)
            pin.framesForwardKinematics(model, data, qk)
            ends.append(data.oMf[fid].act(local))
        J[:, k] = (ends[0] - ends[1]) / (2 * FD_STEP)
    return J


def independent_tau(robot, terrain, contacts, q, forces) -> np.ndarray:
    model = robot.model
    data = model.createData()
    tau = pin.rnea(model, data, q, np.zeros(model.nv), np.zeros(model.nv)).copy()
    for (fid, local), f in zip(contact_points(robot, terrain, contacts, q), forces, strict=True):
        tau -= fd_jacobian(model, q, fid, local).T @ f
    return tau


def test_torques_equal_rnea_minus_finite_difference_jacobians_times_known_forces(wall):
    sc, q = wall
    robot = sc.robot()
    problem = TorqueEquilibrium(robot, sc.terrain, sc.start_stance)
    forces = np.random.default_rng(3).normal(0.0, 20.0, (problem.points, 3))
    ours = problem.generalized_forces(q, forces)
    theirs = independent_tau(robot, sc.terrain, sc.start_stance, q, forces)
    assert np.allclose(ours, theirs, atol=1e-6)


def test_the_optimal_forces_balance_gravity_and_give_the_reported_torques(wall):
    sc, q = wall
    robot = sc.robot()
    result = torque_test(robot, sc.terrain, sc.start_stance, q)
    assert result.status is TorqueStatus.OK and result.feasible
    tau = independent_tau(robot, sc.terrain, sc.start_stance, q, result.forces)
    assert np.max(np.abs(tau[:6])) < 1e-5 * robot.mass * 9.81  # eqs. (1)-(2): base unloaded
    assert np.allclose(tau[6:], result.torques, atol=1e-5)
    limits = joint_torque_limits(robot)
    ratios = np.abs(result.torques) / np.array(limits.values)
    assert result.ratio == pytest.approx(ratios.max())
    assert result.worst_joint == limits.joints[int(np.argmax(ratios))]
    assert result.required == pytest.approx(result.ratio * result.available)
    # every force is in its friction cone (the holds' μ) and pushes
    for f, limb in zip(result.forces, sorted(sc.start_stance), strict=True):
        hold = sc.terrain.hold(sc.start_stance[limb])
        fn = f @ hold.nu
        assert fn > 0 and np.linalg.norm(f - fn * hold.nu) <= hold.friction * fn * (1 + 1e-6)


def test_the_ratio_is_the_smallest_achievable_largest_ratio(wall):
    """Scaling every limit by s divides the optimum by s; no forces do better than it (the
    optimum is below the ratio of any feasible force choice, e.g. one found with other
    limits)."""
    sc, q = wall
    robot = sc.robot()
    limits = joint_torque_limits(robot)
    base = torque_test(robot, sc.terrain, sc.start_stance, q, limits)
    half = torque_test(robot, sc.terrain, sc.start_stance, q, limits.scaled(0.5))
    assert half.ratio == pytest.approx(2 * base.ratio, rel=1e-5)
    skewed = limits.replaced({j: 100.0 for j in limits.joints if j.endswith("knee")})
    other = torque_test(robot, sc.terrain, sc.start_stance, q, skewed)
    problem = TorqueEquilibrium(robot, sc.terrain, sc.start_stance, limits)
    tau = problem.generalized_forces(q, other.forces)[6:]
    assert np.max(np.abs(tau) / np.array(limits.values)) >= base.ratio * (1 - 1e-6)


def test_a_posture_inside_the_region_with_a_knee_over_its_limit_is_rejected_until_raised(wall):
    sc, q = wall
    robot = sc.robot()
    kin = StanceKinematics(robot, sc.terrain, sc.start_stance)
    assert TestSampleCache(kin.equilibrium_stance()).contains(robot.com(q)[:2], margin=0.01)
    limits = joint_torque_limits(robot)
    ok = torque_test(robot, sc.terrain, sc.start_stance, q, limits)
    knees = [j for j in limits.joints if j.endswith("knee")]
    need = max(abs(t) for j, t in zip(limits.joints, ok.torques, strict=True) if j in knees)
    weak = limits.replaced({j: 0.1 for j in knees})
    result = torque_test(robot, sc.terrain, sc.start_stance, q, weak)
    assert result.status is TorqueStatus.INFEASIBLE and not result.feasible
    assert result.worst_joint in knees and result.ratio > 1
    assert result.required > result.available == pytest.approx(0.1)
    assert "needs" in result.describe() and result.worst_joint in result.describe()
    raised = torque_test(robot, sc.terrain, sc.start_stance, q,
                         limits.replaced({j: 2 * need for j in knees}))
    assert raised.feasible


def test_a_cm_outside_the_support_region_has_no_equilibrium(wall):
    sc, q = wall
    robot = sc.robot()
    one = {"fl": sc.start_stance["fl"]}  # a single ledge under one foot
    result = torque_test(robot, sc.terrain, one, q)
    assert result.status is TorqueStatus.NO_EQUILIBRIUM and result.ratio == np.inf
    assert result.worst_joint is None and not result.feasible


def test_the_data_changes_with_the_configuration_but_not_its_pattern(wall):
    sc, q = wall
    robot = sc.robot()
    problem = TorqueEquilibrium(robot, sc.terrain, sc.start_stance)
    A1, b1 = problem.matrices(q)
    q2 = q.copy()
    q2[7:] += 0.05
    A2, b2 = problem.matrices(q2)
    assert A1.shape == A2.shape and np.array_equal(A1.indices, A2.indices)
    assert np.array_equal(A1.indptr, A2.indptr) and not np.allclose(A1.data, A2.data)
    assert not np.allclose(b1, b2)
    # updated solves agree with a fresh problem at each configuration
    for x in (q, q2, q):
        fresh = TorqueEquilibrium(robot, sc.terrain, sc.start_stance).solve(x)
        assert problem.solve(x).ratio == pytest.approx(fresh.ratio, rel=1e-6)


def test_surface_contacts_give_the_same_torques_as_rnea_minus_jacobians():
    sc = load_scenario("talos-walk")
    q, _ = find_start_configuration(sc, margin=0.01)
    robot = sc.robot()
    problem = TorqueEquilibrium(robot, sc.terrain, sc.start_stance)
    assert problem.points == 8  # two soles' corners
    forces = np.random.default_rng(4).normal(0.0, 50.0, (problem.points, 3))
    assert np.allclose(problem.generalized_forces(q, forces),
                       independent_tau(robot, sc.terrain, sc.start_stance, q, forces), atol=1e-5)
    result = problem.solve(q)
    assert result.feasible and 0 < result.ratio < 1


def test_an_unknown_solver_status_is_a_typed_error(wall, monkeypatch):
    import robots.torques as torques

    sc, q = wall
    original = torques.solver_settings

    def one_iteration():
        s = original()
        s.max_iter = 1
        return s

    monkeypatch.setattr(torques, "solver_settings", one_iteration)
    with pytest.raises(TorqueSolverError) as info:
        torque_test(sc.robot(), sc.terrain, sc.start_stance, q)
    assert "MaxIterations" in str(info.value.status)


# ------------------------------------------------------------------------------ limits
def test_limits_come_from_the_urdf_effort_limits():
    robot = load("climber")
    text = CATALOG["climber"].urdf_path().read_text()
    efforts = dict(re.findall(r'<joint name="(\w+)" type="revolute">\s*<parent[^>]*/>'
                              r'<child[^>]*/>\s*<origin[^>]*/>\s*<axis[^>]*/>\s*'
                              r'<limit [^>]*effort="([\d.]+)"', text))
    limits = joint_torque_limits(robot)
    assert limits.source == "urdf" and len(limits.joints) == robot.n_joints == 12
    assert limits.as_dict() == {j: float(v) for j, v in efforts.items()}


def test_the_torque_limited_climber_file_scales_the_urdf_limits():
    import tomllib

    path = ROBOT_FILES / "climber_torque_limited.toml"
    scale = tomllib.loads(path.read_text())["torque_limits"]["scale"]
    robot = load("climber_torque_limited")
    limits = joint_torque_limits(robot)
    urdf = urdf_torque_limits(robot.model)
    assert limits.source == str(path) and 0 < scale < 1
    assert limits.as_dict() == pytest.approx({j: scale * urdf[j] for j in urdf.joints})
    assert load_robot_file(path).torque_limits == limits.as_dict()


def climber_file(tmp_path: Path, extra: str, effort_zero: str | None = None,
                 top: str = "") -> Path:
    """A robot file of the climber (a copy of its URDF, one joint's effort 0 if asked)."""
    data = CATALOG["climber"].data_folder()
    urdf = tmp_path / "climber.urdf"
    text = (data / "climber.urdf").read_text()
    if effort_zero:
        text = re.sub(rf'(<joint name="{effort_zero}".*?effort=")20(")', r"\g<1>0\2", text,
                      count=1, flags=re.S)
    urdf.write_text(text)
    shutil.copy(data / "climber.srdf", tmp_path / "climber.srdf")
    path = tmp_path / "c.toml"
    path.write_text(top + 'name = "c"\nurdf = "climber.urdf"\nsrdf = "climber.srdf"\n'
                    'reference = "standing"\n[limbs.fl]\nframe = "fl_foot"\n' + extra)
    return path


def test_a_robot_file_overrides_joint_limits_and_scales_the_others(tmp_path):
    path = climber_file(tmp_path, "[torque_limits]\nscale = 0.5\njoints = { fl_knee = 3.5 }\n")
    limits = joint_torque_limits(load(str(path), fresh=True))
    assert limits["fl_knee"] == 3.5 and limits["hr_hip_yaw"] == 10.0


@pytest.mark.parametrize(("top", "extra", "field", "message"), [
    ("", "[torque_limits]\njoints = { fl_knee = -2.0 }\n", "torque_limits.joints.fl_knee",
     "positive"),
    ("", "[torque_limits]\nscale = -1\n", "torque_limits.scale", "positive"),
    ("", "[torque_limits]\njoints = { fl_kne = 2.0 }\n", "torque_limits.joints.fl_kne",
     "no joint"),
    ("", "[torque_limits]\nunits = 'Nm'\n", "torque_limits.units", "unknown field"),
    ("torque_limits = 3\n", "", "torque_limits", "table"),
])
def test_bad_torque_limits_in_a_robot_file_name_the_field(tmp_path, top, extra, field, message):
    path = climber_file(tmp_path, extra, top=top)
    with pytest.raises(RobotFileError) as info:
        load_robot_file(path)
    assert info.value.field == field and message in str(info.value)


def test_a_joint_without_an_effort_limit_needs_one_in_the_robot_file(tmp_path):
    path = climber_file(tmp_path, "[torque_limits]\nscale = 1.0\n", effort_zero="hl_knee")
    with pytest.raises(RobotFileError, match="no limit for joint 'hl_knee'"):
        load_robot_file(path)
    path.write_text(path.read_text().replace("scale = 1.0", "joints = { hl_knee = 4.0 }"))
    assert joint_torque_limits(load(str(path), fresh=True))["hl_knee"] == 4.0
    # without a [torque_limits] table the file loads; the torque test then refuses it
    path.write_text(path.read_text().split("[torque_limits]")[0])
    with pytest.raises(TorqueLimitError) as info:
        joint_torque_limits(load(str(path), fresh=True))
    assert info.value.joint == "hl_knee"


def test_torque_limits_validate_their_values():
    with pytest.raises(TorqueLimitError) as info:
        TorqueLimits(("a", "b"), (1.0, -2.0))
    assert info.value.joint == "b" and info.value.value == -2.0
    with pytest.raises(TorqueLimitError):
        TorqueLimits(("a",), (float("nan"),))
    with pytest.raises(TorqueLimitError, match="no torque limit for joint 'b'"):
        TorqueLimits.from_mapping({"a": 1.0}, ["a", "b"])
    with pytest.raises(TorqueLimitError, match="no joint 'c'"):
        TorqueLimits.from_mapping({"a": 1.0, "b": 1.0, "c": 1.0}, ["a", "b"])
