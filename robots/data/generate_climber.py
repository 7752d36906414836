"""Write climber.urdf and climber.srdf: a four-limbed free-climbing robot after JPL's LEMUR IIb.

As described in the free-climbing papers (Bretl et al.; Bretl, IJRR 2006): a round chassis and
four identical limbs of three revolute joints each (hip yaw, hip pitch, knee pitch), point
end-effectors, 7 kg in all. Dimensions here: chassis radius 0.12 m, coxa 0.05 m, femur
0.18 m, tibia 0.20 m; masses 3 kg chassis, 0.2 + 0.4 + 0.4 kg per limb. Run this file to
regenerate the two files next to it.
"""

from __future__ import annotations

import itertools
import math
from pathlib import Path

CHASSIS_RADIUS = 0.12
CHASSIS_HEIGHT = 0.06
CHASSIS_MASS = 3.0
SEGMENTS = (("coxa", 0.05, 0.2, 0.025), ("femur", 0.18, 0.4, 0.018), ("tibia", 0.20, 0.4, 0.015))
LIMBS = (("fl", 45.0), ("hl", 135.0), ("hr", 225.0), ("fr", 315.0))
JOINTS = (("hip_yaw", "0 0 1", -1.0, 1.0), ("hip_pitch", "0 1 0", -1.6, 1.6),
          ("knee", "0 1 0", -0.2, 2.6))
FOOT_RADIUS = 0.02
"""Foot sphere radius (m): larger than the tibia's (0.015 m), so that the sphere contains the
tibia's end and only the foot touches a hold."""


def _cylinder_inertia(m: float, r: float, h: float, axis: str) -> str:
    """Inertia of a solid cylinder of mass m, radius r, length h along ``axis``."""
    along = 0.5 * m * r * r
    across = m * (3 * r * r + h * h) / 12
    ixx, iyy, izz = (along, across, across) if axis == "x" else (across, across, along)
    return (f'<inertia ixx="{ixx:.6g}" ixy="0" ixz="0" iyy="{iyy:.6g}" iyz="0" '
            f'izz="{izz:.6g}"/>')


def urdf() -> str:
    """The URDF text."""
    out = ['<?xml version="1.0"?>', '<robot name="climber">',
           '  <material name="chassis"><color rgba="0.25 0.35 0.55 1"/></material>',
           '  <material name="limb"><color rgba="0.8 0.5 0.2 1"/></material>',
           '  <material name="foot"><color rgba="0.1 0.1 0.1 1"/></material>',
           '  <link name="base_link">',
           f'    <inertial><origin xyz="0 0 0"/><mass value="{CHASSIS_MASS}"/>'
           f'{_cylinder_inertia(CHASSIS_MASS, CHASSIS_RADIUS, CHASSIS_HEIGHT, "z")}</inertial>',
           f'    <visual><geometry><cylinder radius="{CHASSIS_RADIUS}" '
           f'length="{CHASSIS_HEIGHT}"/></geometry><material name="chassis"/></visual>',
           f'    <collision><geometry><cylinder radius="{CHASSIS_RADIUS}" '
           f'length="{CHASSIS_HEIGHT}"/></geometry></collision>',
           '  </link>']
    for limb, angle in LIMBS:
        th = math.radians(angle)
        parent = "base_link"
        origin = (f'xyz="{CHASSIS_RADIUS * math.cos(th):.6f} {CHASSIS_RADIUS * math.sin(th):.6f} 0"'
                  f' rpy="0 0 {th:.6f}"')
        for (joint, axis, lo, hi), (seg, length, mass, radius) in zip(JOINTS, SEGMENTS,
                                                                      strict=True):
            link = f"{limb}_{seg}"
            out += [f'  <joint name="{limb}_{joint}" type="revolute">',
                    f'    <parent link="{parent}"/><child link="{link}"/>',
                    f'    <origin {origin}/><axis xyz="{axis}"/>',
                    f'    <limit lower="{lo}" upper="{hi}" effort="20" velocity="3"/>',
                    '  </joint>',
                    f'  <link name="{link}">',
                    f'    <inertial><origin xyz="{length / 2} 0 0"/><mass value="{mass}"/>'
                    f'{_cylinder_inertia(mass, radius, length, "x")}</inertial>',
                    f'    <visual><origin xyz="{length / 2} 0 0" rpy="0 1.5707963 0"/>'
                    f'<geometry><cylinder radius="{radius}" length="{length}"/></geometry>'
                    '<material name="limb"/></visual>',
                    f'    <collision><origin xyz="{length / 2} 0 0" rpy="0 1.5707963 0"/>'
                    f'<geometry><cylinder radius="{radius}" length="{length}"/></geometry>'
                    '</collision>',
                    '  </link>']
            parent = link
            origin = f'xyz="{length} 0 0" rpy="0 0 0"'
        out += [f'  <joint name="{limb}_foot_joint" type="fixed">',
                f'    <parent link="{parent}"/><child link="{limb}_foot"/>',
                f'    <origin {origin}/>', '  </joint>',
                f'  <link name="{limb}_foot">',
                f'    <visual><geometry><sphere radius="{FOOT_RADIUS}"/></geometry>'
                '<material name="foot"/></visual>',
                f'    <collision><geometry><sphere radius="{FOOT_RADIUS}"/></geometry></collision>',
                '  </link>']
    out.append('</robot>')
    return "\n".join(out) + "\n"


def srdf() -> str:
    """The SRDF text: adjacent-link collision pairs disabled, a reference posture."""
    out = ['<?xml version="1.0"?>', '<robot name="climber">',
           '  <group_state name="standing" group="all_joints">']
    for limb, _ in LIMBS:
        for joint, value in (("hip_yaw", 0.0), ("hip_pitch", 0.5), ("knee", 1.5)):
            out.append(f'    <joint name="{limb}_{joint}" value="{value}"/>')
    out.append('  </group_state>')
    for limb, _ in LIMBS:
        chain = ["base_link"] + [f"{limb}_{s[0]}" for s in SEGMENTS] + [f"{limb}_foot"]
        for a, b in itertools.pairwise(chain):
            out.append(f'  <disable_collisions link1="{a}" link2="{b}" reason="Adjacent"/>')
        out.append(f'  <disable_collisions link1="base_link" link2="{limb}_femur" '
                   'reason="Adjacent"/>')
        out.append(f'  <disable_collisions link1="{limb}_femur" link2="{limb}_foot" '
                   'reason="Never"/>')
        out.append(f'  <disable_collisions link1="{limb}_coxa" link2="{limb}_tibia" '
                   'reason="Adjacent"/>')
    out.append('</robot>')
    return "\n".join(out) + "\n"


if __name__ == "__main__":
    here = Path(__file__).resolve().parent
    (here / "climber.urdf").write_text(urdf())
    (here / "climber.srdf").write_text(srdf())
