"""Stance kinematics: Jacobians by finite differences, projection, sampling, reachability."""

from __future__ import annotations

import numpy as np
import pytest

from robots import (
    StanceKinematics,
    candidate_holds,
    flat_ground,
    load,
    load_scenario,
    project_to_manifold,
    reachable_holds,
    sample_on_manifold,
)
from robots.kinematics import PROJECTION_TOLERANCE, _KinematicsPass


def nearest_holds(robot, terrain, q, limbs):
    H = np.array([h.position for h in terrain.holds])
    pos = robot.limb_positions(q)
    return {limb: int(np.argmin(np.linalg.norm(H - pos[limb], axis=1))) for limb in limbs}


def stance_on_flat_ground(name, n_contacts):
    robot = load(name)
    terrain = flat_ground(0, spacing=0.1)
    q = robot.q_ref.copy()
    feet = [limb for limb in robot.limbs if "hand" not in limb]
    q[2] -= min(robot.limb_positions(q)[limb][2] for limb in feet)
    return robot, terrain, q, nearest_holds(robot, terrain, q, feet[:n_contacts])


@pytest.mark.parametrize("name", ["climber", "hyq", "anymal", "solo12", "talos"])
def test_closure_and_cm_jacobians_match_finite_differences(name):
    robot, terrain, q, contacts = stance_on_flat_ground(name, 3)
    kin = StanceKinematics(robot, terrain, contacts)
    rng = np.random.default_rng(1)
    x = robot.to_x(q)
    x[3:6] += rng.normal(0, 0.3, 3)
    x[6:] = np.clip(x[6:] + rng.normal(0, 0.2, robot.n_joints), robot.lower, robot.upper)
    h = 1e-6
    E = np.eye(len(x))
    fd = np.column_stack([(kin.residual(x + h * E[i]) - kin.residual(x - h * E[i])) / (2 * h)
                          for i in range(len(x))])
    assert np.abs(kin.jacobian(x) - fd).max() < 1e-6
    fdc = np.column_stack([(kin.com(x + h * E[i]) - kin.com(x - h * E[i])) / (2 * h)
                           for i in range(len(x))])
    assert np.abs(kin.com_jacobian(x) - fdc).max() < 1e-6


def test_stances_of_one_robot_sharing_a_kinematics_pass_answer_as_if_alone():
    """Every StanceKinematics of a robot shares one forward-kinematics pass (the pass does not
    depend on the stance): queries of two stances interleaved at different x give what a
    stance of a fresh robot gives at each x, residuals, Jacobians and CM alike."""
    robot, terrain, q, contacts = stance_on_flat_ground("talos", 2)
    one = StanceKinematics(robot, terrain, contacts)
    limb = next(iter(contacts))
    two = StanceKinematics(robot, terrain, {limb: contacts[limb]})
    rng = np.random.default_rng(5)
    x0 = robot.to_x(q)
    xs = [x0 + rng.normal(0.0, 0.05, len(x0)) for _ in range(4)]

    def answers(kin, x):
        return kin.residual(x), kin.jacobian(x), kin.com(x), kin.com_jacobian(x)

    # Each answer from a pass of its own (nothing cached, nothing shared).
    alone = {}
    for key, stance in (("one", contacts), ("two", {limb: contacts[limb]})):
        alone[key] = []
        for x in xs:
            ref = StanceKinematics(robot, terrain, stance)
            ref._pass = _KinematicsPass(robot)
            alone[key].append(answers(ref, x))
    # Interleaved on one robot, each stance at its own x in turn (the pass moves with every
    # query), back and forth.
    order = list(range(len(xs))) + list(range(len(xs)))[::-1]
    for i in order:
        j = (i + 1) % len(xs)
        for key, kin, k in (("one", one, i), ("two", two, j), ("one", one, i), ("two", two, j)):
            for got, want in zip(answers(kin, xs[k]), alone[key][k], strict=True):
                np.testing.assert_allclose(got, want, atol=1e-12)


@pytest.mark.parametrize("name,n", [("climber", 3), ("climber", 4), ("hyq", 4), ("solo12", 3)])
def test_projection_lands_on_the_manifold_inside_the_joint_limits(name, n):
    robot, terrain, q, contacts = stance_on_flat_ground(name, n)
    kin = StanceKinematics(robot, terrain, contacts)
    rng = np.random.default_rng(2)
    successes = 0
    for _ in range(20):
        x0 = robot.to_x(q) + rng.normal(0, 0.05, robot.n_coordinates)
        res = project_to_manifold(kin, x0)
        if res.success:
            successes += 1
            assert np.max(np.abs(kin.residual(res.x))) <= PROJECTION_TOLERANCE
            assert robot.within_limits(robot.to_q(res.x))
    assert successes >= 15


def test_projection_reports_failure_for_an_unreachable_hold():
    robot = load("climber")
    terrain = flat_ground(0, spacing=0.1)
    far = int(np.argmax([np.linalg.norm(h.position) for h in terrain.holds]))
    near = int(np.argmin([np.linalg.norm(h.position) for h in terrain.holds]))
    kin = StanceKinematics(robot, terrain, {"fl": near, "hr": far})  # 1.5 m apart
    res = project_to_manifold(kin, robot.to_x(robot.q_ref))
    assert not res.success and res.error > 0.1


def test_samples_on_the_manifold_keep_their_contacts():
    robot, terrain, q, contacts = stance_on_flat_ground("climber", 4)
    kin = StanceKinematics(robot, terrain, contacts)
    rng = np.random.default_rng(3)
    for _ in range(5):
        res = sample_on_manifold(kin, rng, robot.to_x(q))
        assert res.success
        assert np.max(np.abs(kin.residual(res.x))) <= PROJECTION_TOLERANCE


def test_projection_with_a_cm_target_moves_the_cm_there():
    robot, terrain, q, contacts = stance_on_flat_ground("climber", 4)
    kin = StanceKinematics(robot, terrain, contacts)
    target = kin.com(robot.to_x(q))[:2] + np.array([0.03, -0.02])
    res = project_to_manifold(kin, robot.to_x(q), com_target=target)
    assert res.success
    assert np.linalg.norm(kin.com(res.x)[:2] - target) < 2e-3


def test_reachable_holds_pass_the_distance_test_and_keep_the_other_contacts():
    sc = load_scenario("climber-wall")
    robot = sc.robot()
    from robots import find_start_configuration

    q, _ = find_start_configuration(sc)
    limb = "hl"
    cands = candidate_holds(robot, sc.terrain, q, limb, set(sc.start_stance.values()))
    reach = reachable_holds(robot, sc.terrain, sc.start_stance, q, limb)
    assert reach and {h for h, _ in reach} <= set(cands)
    for h, qh in reach:
        kin = StanceKinematics(robot, sc.terrain, {**sc.start_stance, limb: h})
        assert np.max(np.abs(kin.residual(robot.to_x(qh)))) <= PROJECTION_TOLERANCE


def test_equilibrium_stance_uses_the_holds_and_the_robots_mass():
    robot, terrain, _q, contacts = stance_on_flat_ground("hyq", 4)
    stance = StanceKinematics(robot, terrain, contacts).equilibrium_stance()
    assert stance.mass == pytest.approx(robot.mass)
    assert stance.n_contacts == 4


def test_malformed_arguments_are_typed_errors():
    """A wrong number of coordinates or a negative budget is named, not an IndexError or an
    UnboundLocalError from inside; a non-finite start fails to converge and says so."""
    from robots import InvalidConfiguration

    robot, terrain, q, contacts = stance_on_flat_ground("climber", 4)
    kin = StanceKinematics(robot, terrain, contacts)
    x = robot.to_x(q)
    with pytest.raises(InvalidConfiguration, match="18 entries"):
        kin.residual(np.zeros(5))
    with pytest.raises(InvalidConfiguration, match="18 planner coordinates"):
        project_to_manifold(kin, np.zeros(5))
    with pytest.raises(ValueError, match="max_iterations"):
        project_to_manifold(kin, x, max_iterations=-1)
    assert not project_to_manifold(kin, np.full(len(x), np.nan)).success


def _reference_projection(kin, x0, com_target, posture, posture_gain, com_weight,
                          max_iterations, stall_window):
    """project_to_manifold's damped Newton steps written out plainly: the null-space
    projector N = F − J_fᵀ (J_f J_fᵀ + λ²I)⁻¹ J_f formed, every solve by numpy.linalg.solve,
    the residual and Jacobian asked separately; a CM task and a posture task (either, both
    or neither), and when there was one, the contacts polished alone after it. A second
    formulation of the same iteration. Returns (success, x, iterations, how many times
    joints were frozen)."""
    from robots.kinematics import COM_TOLERANCE, DAMPING, MAX_STEP, _stalled, clamp_joints

    robot = kin.robot
    x = clamp_joints(robot, x0)
    n, m = len(x), kin.codimension
    guided = com_target is not None
    pulled = posture is not None and posture_gain > 0
    errors, com_errors = [], []
    frozen = 0
    for it in range(max_iterations + 1):
        e, J = kin.residual(x), kin.jacobian(x)
        err = float(np.max(np.abs(e)))
        errors.append(err)
        if guided:
            ec = kin.com(x)[:2] - com_target
            com_errors.append(float(np.linalg.norm(ec)))
        if err <= PROJECTION_TOLERANCE and (not guided or com_errors[-1] < COM_TOLERANCE):
            return True, x, it, frozen
        if it == max_iterations or _stalled(com_errors, stall_window) \
                or _stalled(errors, stall_window):
            break
        free = np.ones(n, dtype=bool)
        Jf = J
        for _ in range(3):
            A = Jf @ Jf.T + DAMPING * np.eye(m)
            step = -Jf.T @ np.linalg.solve(A, e)
            N = np.diag(free.astype(float)) - Jf.T @ np.linalg.solve(A, Jf)
            if guided:
                Jc = kin.com_jacobian(x)[:2] @ N
                step += N @ (-Jc.T @ np.linalg.solve(Jc @ Jc.T + DAMPING * np.eye(2),
                                                     com_weight * ec))
            if pulled:
                step += posture_gain * (N @ (posture - x))
            j, dj = x[6:], step[6:]
            blocked = free[6:] & (((j <= robot.lower) & (dj < 0))
                                  | ((j >= robot.upper) & (dj > 0)))
            if not blocked.any():
                break
            frozen += 1
            free[6:] &= ~blocked
            Jf = J * free
        step *= min(1.0, MAX_STEP / float(np.max(np.abs(step))))
        x = clamp_joints(robot, x + step)
    if guided or pulled:
        ok, x, more, also = _reference_projection(kin, x, None, None, 0.0, com_weight,
                                                  max_iterations, stall_window)
        return ok, x, it + more, frozen + also
    return False, x, it, frozen


@pytest.mark.parametrize("tasks", ["cm and posture", "cm", "posture"])
@pytest.mark.parametrize("name,n", [("climber", 3), ("talos", 2), ("hyq", 4)])
def test_guided_projection_takes_the_steps_of_the_plain_formulation(name, n, tasks):
    """The projection's steps (the null-space projector applied without forming it, the
    2 × 2 CM solve in closed form, the residual and Jacobian from one walk over the contacts)
    are those of the plain formulation (:func:`_reference_projection`), with each of the
    secondary tasks the planner sets (a CM target and a posture: transition samples; a CM
    target alone: the goal's approach; a posture alone: the start's search), joint limits
    frozen alike: starts far from the manifold drive joints onto their limits. The same
    verdict, the same number of iterations, the same configuration."""
    robot, terrain, q, contacts = stance_on_flat_ground(name, n)
    kin = StanceKinematics(robot, terrain, contacts)
    x_ref = robot.to_x(q)
    rng = np.random.default_rng(5)
    frozen = 0
    outcomes = set()
    for _ in range(12):
        x0 = x_ref.copy()
        x0[6:] += rng.normal(0.0, 0.8, robot.n_joints)
        target = kin.com(x_ref)[:2] + rng.normal(0.0, 0.05, 2) if "cm" in tasks else None
        posture, gain = (x_ref, 0.05) if "posture" in tasks else (None, 0.0)
        res = project_to_manifold(kin, x0, com_target=target, com_weight=0.4, posture=posture,
                                  posture_gain=gain, max_iterations=25, stall_window=6)
        ok, x, iterations, froze = _reference_projection(kin, x0, target, posture, gain, 0.4,
                                                         25, 6)
        assert (res.success, res.iterations) == (ok, iterations)
        np.testing.assert_allclose(res.x, x, atol=1e-8)
        outcomes.add(ok)
        frozen += froze
    assert frozen > 0 and True in outcomes  # the joint-limit branch ran; some succeeded


@pytest.mark.parametrize("name,n", [("climber", 3), ("talos", 2)])
def test_residual_and_jacobian_together_are_each_alone(name, n):
    """``residual_and_jacobian`` (one walk over the contacts, for the Newton steps) gives
    exactly what ``residual`` and ``jacobian`` give apart (OMPL's callbacks), point contacts
    with an offset and soles alike."""
    robot, terrain, q, contacts = stance_on_flat_ground(name, n)
    kin = StanceKinematics(robot, terrain, contacts)
    rng = np.random.default_rng(6)
    for _ in range(5):
        x = robot.to_x(q)
        x[6:] = np.clip(x[6:] + rng.normal(0.0, 0.3, robot.n_joints), robot.lower, robot.upper)
        e, J = kin.residual_and_jacobian(x)
        np.testing.assert_array_equal(e, kin.residual(x))
        np.testing.assert_array_equal(J, kin.jacobian(x))


def test_a_cm_target_must_be_a_horizontal_position():
    robot, terrain, q, contacts = stance_on_flat_ground("climber", 3)
    kin = StanceKinematics(robot, terrain, contacts)
    with pytest.raises(ValueError, match="com_target"):
        project_to_manifold(kin, robot.to_x(q), com_target=np.zeros(3))
