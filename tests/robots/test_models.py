"""Robot models: loading, limbs, masses (against the URDF text), coordinates."""

from __future__ import annotations

import xml.etree.ElementTree as ET

import numpy as np
import pytest

from robots import CATALOG, UnknownLimb, UnknownRobot, available, load
from robots.paths import example_robot_data_share


@pytest.mark.parametrize("name", sorted(CATALOG))
def test_each_robot_loads_with_its_limbs_and_the_urdfs_mass(name):
    robot = load(name)
    for limb, frame in robot.limbs.items():
        assert robot.model.existFrame(frame), (limb, frame)
    urdf_mass = sum(float(m.get("value")) for m in
                    ET.parse(robot.spec.urdf_path()).getroot().iter("mass"))
    assert robot.mass == pytest.approx(urdf_mass, rel=1e-9)
    assert robot.within_limits(robot.q_ref)
    assert robot.model.nq == 7 + robot.n_joints


def test_the_climber_is_a_seven_kilogram_four_limbed_three_joint_robot():
    robot = load("climber")
    assert robot.mass == pytest.approx(7.0)
    assert len(robot.limbs) == 4 and robot.n_joints == 12


def test_example_robot_data_is_found_from_the_installed_distribution():
    share = example_robot_data_share()
    assert (share / "example-robot-data" / "robots" / "hyq_description").is_dir()


def test_a_wrong_name_lists_the_available_robots():
    with pytest.raises(UnknownRobot) as info:
        load("hyqq")
    assert "climber" in str(info.value) and "talos" in str(info.value)
    assert info.value.available == available()
    with pytest.raises(UnknownLimb, match="limbs: "):
        load("climber").limb_frame("tail")


@pytest.mark.parametrize("name", ["climber", "solo12"])
def test_planner_coordinates_round_trip(name):
    robot = load(name)
    rng = np.random.default_rng(0)
    for _ in range(20):
        x = robot.to_x(robot.q_ref)
        x[:3] += rng.normal(0, 1, 3)
        x[3:6] = rng.normal(0, 0.8, 3)
        x[6:] = rng.uniform(robot.lower, robot.upper)
        q = robot.to_q(x)
        assert np.linalg.norm(q[3:7]) == pytest.approx(1.0)
        assert np.allclose(robot.to_x(q), x, atol=1e-9)
