"""Stances whose soles' bodies overlap (robots.CollisionChecker.contact_bodies_clash): the
test rejects what every configuration of the stance collides at, against the exact meshes,
and never a shipped start stance."""

from __future__ import annotations

import numpy as np
import pytest

from robots import (
    CollisionChecker,
    StanceKinematics,
    available_scenarios,
    find_start_configuration,
    load_scenario,
    project_to_manifold,
)

NEAR: float = 0.35
"""Holds within this distance (m) of the standing foot's are tried for the other foot."""


@pytest.fixture(scope="module")
def talos_walk():
    sc = load_scenario("talos-walk")
    robot = sc.robot()
    q, _ = find_start_configuration(sc, seed=0)
    return sc, robot, CollisionChecker(robot, sc.terrain), robot.to_x(q)


def test_a_clash_is_a_collision_of_the_exact_meshes(talos_walk):
    """Ground truth from the other side: for every right-foot hold near the left foot's, the
    stance projected onto its manifold from the start. Where the test says the feet clash,
    the exact-mesh checker finds the two feet in collision at that configuration."""
    sc, robot, checker, x0 = talos_walk
    exact = CollisionChecker(robot, sc.terrain, simplified=False)
    left = sc.start_stance["left_foot"]
    feet = {checker.geometry_model.geometryObjects[g].name.removesuffix("_0")
            for g, _, _ in checker._rigid_end["left_foot"] + checker._rigid_end["right_foot"]}
    clashing = projected = 0
    for h, hold in enumerate(sc.terrain.holds):
        if h == left or not sc.allowed("right_foot", h) or \
                np.linalg.norm(hold.r - sc.terrain.hold(left).r) > NEAR:
            continue
        stance = {"left_foot": left, "right_foot": h}
        if not checker.contact_bodies_clash(stance):
            continue
        clashing += 1
        kin = StanceKinematics(robot, sc.terrain, stance)
        res = project_to_manifold(kin, x0)
        if not res.success:
            continue
        projected += 1
        q = robot.to_q(res.x)
        pairs = exact.colliding_pairs(q, {limb: [sc.terrain.hold(i)] for limb, i in
                                          stance.items()})
        assert any({a.removesuffix("_0"), b.removesuffix("_0")} <= feet for a, b in pairs), \
            (h, pairs)
    assert clashing >= 4 and projected >= 2  # the level grid has footholds the feet share


def test_one_hold_for_both_feet_clashes_and_the_start_does_not(talos_walk):
    sc, _, checker, _ = talos_walk
    left = sc.start_stance["left_foot"]
    assert checker.contact_bodies_clash({"left_foot": left, "right_foot": left})
    assert not checker.contact_bodies_clash(dict(sc.start_stance))


@pytest.mark.parametrize("name", sorted(available_scenarios()))
def test_no_shipped_start_stance_is_rejected(name):
    """A necessary condition never rejects a feasible stance: every shipped start is one."""
    sc = load_scenario(name)
    checker = CollisionChecker(sc.robot(), sc.terrain)
    assert not checker.contact_bodies_clash(dict(sc.start_stance))


def test_point_contacts_are_never_rejected():
    """The climber's feet and hands are points: their end bodies may turn, nothing is
    decided from the holds alone, even two limbs on one hold."""
    sc = load_scenario("climber-wall")
    checker = CollisionChecker(sc.robot(), sc.terrain)
    h = next(iter(sc.start_stance.values()))
    assert not checker.contact_bodies_clash({limb: h for limb in sc.robot().limbs})
