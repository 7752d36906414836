"""Robot files: a URDF of one's own, with its limbs, loaded wherever a robot name is."""

from __future__ import annotations

import shutil
from pathlib import Path

import pytest

from experiments.cli import main
from planner import PlannerSettings, plan_scenario, verify_plan
from robots import (
    CATALOG,
    RobotFileError,
    ScenarioError,
    available,
    load,
    load_scenario,
)
from robots.robot import ROBOT_FILES

GO2 = ROBOT_FILES / "go2.toml"


def test_a_shipped_robot_file_loads_by_name_and_by_path():
    assert "go2" in available() and "go2" not in CATALOG
    robot = load("go2")
    assert robot.name == "go2" and robot.n_joints == 12
    assert robot.contact_geometry["hl"].frame == "RL_foot"
    assert robot.contact_geometry["fl"].radius == pytest.approx(0.0263)
    assert load(str(GO2)) is robot  # one model per process and file
    assert robot.load_name == "go2"


def write_scenario(tmp_path: Path, robot_file: Path) -> Path:
    """A tiny walk on level ground for the robot file's quadruped."""
    robot = load(str(robot_file))
    q = robot.q_ref.copy()
    feet = robot.limb_positions(q)
    lowest = min(p[2] for p in feet.values())
    radius = robot.contact_geometry["fl"].radius
    holds, stance = [], {}
    for limb, p in feet.items():
        for k, dx in enumerate((0.0, 0.06, 0.12)):  # its feet's spots and two steps ahead
            holds.append(f'{{ position = [{p[0] + dx:.4f}, {p[1]:.4f}, 0.0], normal = [0, 0, 1], '
                         f'friction = 0.8, name = "{limb}{k}" }}')
        stance[limb] = f'"{limb}0"'
    base = q[:3] - [0.0, 0.0, lowest - radius]
    text = f"""name = "go2-tiny"
robot = "{robot_file.name}"
[terrain]
holds = [{", ".join(holds)}]
boxes = [ {{ center = [0.0, 0.0, -0.05], size = [2.0, 2.0, 0.1], name = "ground" }} ]
[start]
stance = {{ {", ".join(f"{k} = {v}" for k, v in stance.items())} }}
base_position = [{base[0]:.4f}, {base[1]:.4f}, {base[2]:.4f}]
[goal]
cm_min = [{robot.com(q)[0] + 0.03:.4f}, -10.0, -10.0]
"""
    path = tmp_path / "go2-tiny.toml"
    path.write_text(text)
    return path


def test_a_robot_file_outside_the_catalogue_plans_a_tiny_scenario_that_verifies(tmp_path):
    robot_file = tmp_path / "my_go2.toml"  # a copy: a user's own file, next to the scenario
    shutil.copy(GO2, robot_file)
    sc = load_scenario(write_scenario(tmp_path, robot_file))
    assert Path(sc.robot_name) == robot_file.resolve()
    result = plan_scenario(sc, PlannerSettings(time_limit=60, seed=1))
    assert result.found, result.message
    assert result.plan.robot == str(robot_file.resolve())
    report = verify_plan(result.plan)
    assert report.ok, report.failures[:5]


def bad_file(tmp_path: Path, old: str, new: str) -> Path:
    path = tmp_path / "bad.toml"
    path.write_text(GO2.read_text().replace(old, new))
    return path


@pytest.mark.parametrize("old,new,field", [
    ('urdf = "package://go2_description/urdf/go2.urdf"', 'urdf = "nowhere/go2.urdf"', "urdf"),
    ('frame = "RL_foot"', 'frame = "RL_fot"', "limbs.hl.frame"),
    ('frame = "RL_foot"\nradius = 0.0263', 'radius = 0.0263', "limbs.hl.frame"),
    ('radius = 0.0263\n\n[limbs.hr]', 'radius = -1.0\n\n[limbs.hr]', "limbs.hl"),
    ('reference = "standing"', 'reference = "sitting"', "reference"),
    ('name = "go2"', 'nmae = "go2"', "nmae"),
    ('srdf = "package://go2_description/srdf/go2.srdf"\n', '', "reference"),  # no SRDF
    ('frame = "RL_foot"', 'frame = "FL_foot"', "limbs.hl.frame"),  # fl's frame again
    ('reference = "standing"', 'reference = "standing"\n'
     'reference_joints = { FL_calf_joint = -3.5 }', "reference_joints.FL_calf_joint"),
    ('frame = "RR_foot"\nradius = 0.0263', 'frame = "RR_foot"\nradius = 0.0263\n'
     '[torque_limits]\njoints = { FL_calf_joint = -5.0 }', "torque_limits.joints.FL_calf_joint"),
    ('frame = "RR_foot"\nradius = 0.0263', 'frame = "RR_foot"\nradius = 0.0263\n'
     '[torque_limits]\nscale = 0', "torque_limits.scale"),
])
def test_bad_robot_files_give_one_error_line_naming_the_file_and_field(tmp_path, capsys, old,
                                                                       new, field):
    path = bad_file(tmp_path, old, new)
    assert main(["robots", "--check", str(path)]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and err[0].startswith("error: ") and str(path) in err[0], err
    assert f": {field}: " in err[0]
    with pytest.raises(RobotFileError):
        load(str(path), fresh=True)


def test_a_reference_posture_outside_the_limits_is_clipped_and_verify_agrees(tmp_path, capsys):
    """Laikago's URDF has no SRDF and its neutral zeros put the calves outside their limits:
    the reference posture is clipped into them, ``--check`` says so, and verify judges the
    pairs in contact at the same clipped posture (rule 2)."""
    from planner.plan import Plan
    from planner.verify.model import build_model

    path = tmp_path / "laikago.toml"
    path.write_text('name = "laikago"\n'
                    'urdf = "package://laikago_description/urdf/laikago.urdf"\n'
                    + "".join(f'[limbs.{limb}]\nframe = "{frame}"\n' for limb, frame in
                              [("fl", "FL_foot"), ("fr", "FR_foot"), ("hl", "RL_foot"),
                               ("hr", "RR_foot")]))
    robot = load(str(path), fresh=True)
    raw = robot.model.referenceConfigurations  # untouched: no SRDF
    assert not len(raw)
    calves = ["FL_calf_joint", "FR_calf_joint", "RL_calf_joint", "RR_calf_joint"]
    assert robot.reference_clipped == calves
    assert robot.within_limits(robot.q_ref)
    assert main(["robots", "--check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "neutral (zeros), clipped into the limits at 4 joints (FL_calf_joint" in out
    plan = Plan(robot=str(path), urdf=str(robot.spec.urdf_path()), mass=robot.mass,
                gravity=[0.0, 0.0, -9.81], holds=[], limbs=dict(robot.contact_geometry),
                stances=[], steps=[], package_dirs=robot.spec.package_dirs())
    assert _pair_names(build_model(plan).geometry) == _pair_names(robot.collision_model)


def test_check_names_srdf_joints_the_urdf_lacks(tmp_path, capsys):
    """Solo-8 shares Solo-12's SRDF, which names hip abduction joints Solo-8 has not."""
    path = tmp_path / "solo8.toml"
    path.write_text(SOLO8)
    assert main(["robots", "--check", str(path)]) == 0
    out = capsys.readouterr().out
    assert "reference posture: standing (SRDF)" in out
    assert "note: the SRDF names 8 joints or links the URDF does not have (FL_HAA" in out


SOLO8 = """name = "solo8"
urdf = "package://solo_description/robots/solo.urdf"
srdf = "package://solo_description/srdf/solo.srdf"
reference = "standing"
""" + "".join(f'[limbs.{limb}]\nframe = "{limb.upper()}_FOOT"\nradius = 0.0161\n'
              for limb in ("fl", "fr", "hl", "hr"))
"""Solo-8 (example-robot-data's solo.urdf): legs without a sideways (HAA) joint."""


def test_a_scenario_naming_a_bad_robot_file_names_its_robot_field(tmp_path):
    robot_file = bad_file(tmp_path, 'frame = "RL_foot"', 'frame = "RL_fot"')
    scenario = write_scenario(tmp_path, GO2)
    scenario.write_text(scenario.read_text().replace('robot = "go2.toml"',
                                                     f'robot = "{robot_file.name}"'))
    with pytest.raises(ScenarioError, match=r"robot: .*limbs\.hl\.frame"):
        load_scenario(scenario)


def test_a_robot_file_gives_torque_limits_over_the_urdf_effort_limits(tmp_path):
    from robots.torques import joint_torque_limits, urdf_torque_limits

    path = bad_file(tmp_path, 'frame = "RR_foot"\nradius = 0.0263',
                    'frame = "RR_foot"\nradius = 0.0263\n[torque_limits]\nscale = 0.5\n'
                    'joints = { FL_calf_joint = 9.0 }')
    robot = load(str(path), fresh=True)
    urdf = urdf_torque_limits(robot.model)
    limits = joint_torque_limits(robot)
    assert limits["FL_calf_joint"] == 9.0
    assert limits["FR_calf_joint"] == pytest.approx(0.5 * urdf["FR_calf_joint"])
    assert joint_torque_limits(load("go2")).as_dict() == urdf.as_dict()  # no table: the URDF's


def _pair_names(gm) -> set[frozenset[str]]:
    return {frozenset((gm.geometryObjects[p.first].name, gm.geometryObjects[p.second].name))
            for p in gm.collisionPairs}


def test_without_an_srdf_adjacent_bodies_are_not_paired_but_siblings_are():
    g1 = load("g1")
    assert g1.spec.srdf_path() is None and g1.adjacent_pairs
    pairs = _pair_names(g1.collision_model)
    assert frozenset(("left_wrist_roll_link_0", "left_wrist_pitch_link_0")) not in pairs
    # Two legs on one pelvis are siblings, not neighbours: still checked.
    assert frozenset(("left_hip_pitch_link_0", "right_hip_pitch_link_0")) in pairs
    assert frozenset(("left_knee_link_0", "right_knee_link_0")) in pairs
    assert not load("hyq").adjacent_pairs  # an SRDF says which pairs to skip


def test_pairs_touching_at_the_reference_posture_are_not_checked(tmp_path):
    """Rule 2: a pair in contact at the reference posture is not checked, touching (within
    REFERENCE_CONTACT_DISTANCE) as well as overlapping: Solo-8's four base–upper-leg pairs,
    which coal's collide calls apart. The shipped robots have no such pair."""
    import coal
    import pinocchio as pin

    from robots.physical_rules import REFERENCE_CONTACT_DISTANCE

    path = tmp_path / "solo8.toml"
    path.write_text(SOLO8)  # its SRDF, Solo-12's, disables base-shoulder pairs, not these
    solo8 = load(str(path), fresh=True)
    touching = {frozenset(("base_link_0", f"{leg}_UPPER_LEG_0"))
                for leg in ("FL", "FR", "HL", "HR")}
    assert touching <= {frozenset(p) for p in solo8.ignored_pairs}
    assert not touching & _pair_names(solo8.collision_model)
    model, gm = solo8.model, solo8.collision_model
    data, gd = model.createData(), pin.GeometryData(gm)
    pin.framesForwardKinematics(model, data, solo8.q_ref)
    pin.updateGeometryPlacements(model, data, gm, gd)
    ids = {gm.geometryObjects[i].name: i for i in range(gm.ngeoms)}
    a, b = ids["base_link_0"], ids["FR_UPPER_LEG_0"]

    def placed(g):
        M = gd.oMg[g]
        return gm.geometryObjects[g].geometry, coal.Transform3s(M.rotation, M.translation)
    assert coal.distance(*placed(a), *placed(b), coal.DistanceRequest(),
                         coal.DistanceResult()) <= REFERENCE_CONTACT_DISTANCE
    assert not coal.collide(*placed(a), *placed(b), coal.CollisionRequest(),
                            coal.CollisionResult())  # touching, not overlapping
    assert not load("talos").ignored_pairs  # nothing of TALOS's touches at its reference


@pytest.mark.parametrize("name", ["g1", "go2", "talos", "climber", "solo8"])
def test_verify_rebuilds_the_planners_self_pairs(name, tmp_path):
    """One specification (rule 2): verify's own model has the planner robot's self pairs,
    reference_joints included (the G1's bent knees), pairs touching at the reference posture
    dropped alike (Solo-8's robot file)."""
    from planner.plan import Plan
    from planner.verify.model import build_model

    if name == "solo8":
        path = tmp_path / "solo8.toml"
        path.write_text(SOLO8)
        name = str(path)
    robot = load(name)
    plan = Plan(robot=robot.load_name, urdf=str(robot.spec.urdf_path()), mass=robot.mass,
                gravity=[0.0, 0.0, -9.81], holds=[], limbs=dict(robot.contact_geometry),
                stances=[], steps=[], package_dirs=robot.spec.package_dirs(),
                srdf=str(robot.spec.srdf_path()) if robot.spec.srdf_path() else None,
                extra_frames={k: {"parent": p, "offset": list(o)}
                              for k, (p, o) in robot.spec.extra_frames.items()},
                reference=robot.spec.reference,
                reference_joints=dict(robot.spec.reference_joints))
    assert _pair_names(build_model(plan).geometry) == _pair_names(robot.collision_model)
