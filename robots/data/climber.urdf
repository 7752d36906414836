<?xml version="1.0"?>
<robot name="climber">
  <material name="chassis"><color rgba="0.25 0.35 0.55 1"/></material>
  <material name="limb"><color rgba="0.8 0.5 0.2 1"/></material>
  <material name="foot"><color rgba="0.1 0.1 0.1 1"/></material>
  <link name="base_link">
    <inertial><origin xyz="0 0 0"/><mass value="3.0"/><inertia ixx="0.0117" ixy="0" ixz="0" iyy="0.0117" iyz="0" izz="0.0216"/></inertial>
    <visual><geometry><cylinder radius="0.12" length="0.06"/></geometry><material name="chassis"/></visual>
    <collision><geometry><cylinder radius="0.12" length="0.06"/></geometry></collision>
  </link>
  <joint name="fl_hip_yaw" type="revolute">
    <parent link="base_link"/><child link="fl_coxa"/>
    <origin xyz="0.084853 0.084853 0" rpy="0 0 0.785398"/><axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.0" effort="20" velocity="3"/>
  </joint>
  <link name="fl_coxa">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.2"/><inertia ixx="6.25e-05" ixy="0" ixz="0" iyy="7.29167e-05" iyz="0" izz="7.29167e-05"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.025" length="0.05"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.025 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.025" length="0.05"/></geometry></collision>
  </link>
  <joint name="fl_hip_pitch" type="revolute">
    <parent link="fl_coxa"/><child link="fl_femur"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="20" velocity="3"/>
  </joint>
  <link name="fl_femur">
    <inertial><origin xyz="0.09 0 0"/><mass value="0.4"/><inertia ixx="6.48e-05" ixy="0" ixz="0" iyy="0.0011124" iyz="0" izz="0.0011124"/></inertial>
    <visual><origin xyz="0.09 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.018" length="0.18"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.09 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.018" length="0.18"/></geometry></collision>
  </link>
  <joint name="fl_knee" type="revolute">
    <parent link="fl_femur"/><child link="fl_tibia"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="2.6" effort="20" velocity="3"/>
  </joint>
  <link name="fl_tibia">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.4"/><inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.00135583" iyz="0" izz="0.00135583"/></inertial>
    <visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry></collision>
  </link>
  <joint name="fl_foot_joint" type="fixed">
    <parent link="fl_tibia"/><child link="fl_foot"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="fl_foot">
    <visual><geometry><sphere radius="0.02"/></geometry><material name="foot"/></visual>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="hl_hip_yaw" type="revolute">
    <parent link="base_link"/><child link="hl_coxa"/>
    <origin xyz="-0.084853 0.084853 0" rpy="0 0 2.356194"/><axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.0" effort="20" velocity="3"/>
  </joint>
  <link name="hl_coxa">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.2"/><inertia ixx="6.25e-05" ixy="0" ixz="0" iyy="7.29167e-05" iyz="0" izz="7.29167e-05"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.025" length="0.05"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.025 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.025" length="0.05"/></geometry></collision>
  </link>
  <joint name="hl_hip_pitch" type="revolute">
    <parent link="hl_coxa"/><child link="hl_femur"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="20" velocity="3"/>
  </joint>
  <link name="hl_femur">
    <inertial><origin xyz="0.09 0 0"/><mass value="0.4"/><inertia ixx="6.48e-05" ixy="0" ixz="0" iyy="0.0011124" iyz="0" izz="0.0011124"/></inertial>
    <visual><origin xyz="0.09 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.018" length="0.18"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.09 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.018" length="0.18"/></geometry></collision>
  </link>
  <joint name="hl_knee" type="revolute">
    <parent link="hl_femur"/><child link="hl_tibia"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="2.6" effort="20" velocity="3"/>
  </joint>
  <link name="hl_tibia">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.4"/><inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.00135583" iyz="0" izz="0.00135583"/></inertial>
    <visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry></collision>
  </link>
  <joint name="hl_foot_joint" type="fixed">
    <parent link="hl_tibia"/><child link="hl_foot"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hl_foot">
    <visual><geometry><sphere radius="0.02"/></geometry><material name="foot"/></visual>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="hr_hip_yaw" type="revolute">
    <parent link="base_link"/><child link="hr_coxa"/>
    <origin xyz="-0.084853 -0.084853 0" rpy="0 0 3.926991"/><axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.0" effort="20" velocity="3"/>
  </joint>
  <link name="hr_coxa">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.2"/><inertia ixx="6.25e-05" ixy="0" ixz="0" iyy="7.29167e-05" iyz="0" izz="7.29167e-05"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.025" length="0.05"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.025 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.025" length="0.05"/></geometry></collision>
  </link>
  <joint name="hr_hip_pitch" type="revolute">
    <parent link="hr_coxa"/><child link="hr_femur"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="20" velocity="3"/>
  </joint>
  <link name="hr_femur">
    <inertial><origin xyz="0.09 0 0"/><mass value="0.4"/><inertia ixx="6.48e-05" ixy="0" ixz="0" iyy="0.0011124" iyz="0" izz="0.0011124"/></inertial>
    <visual><origin xyz="0.09 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.018" length="0.18"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.09 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.018" length="0.18"/></geometry></collision>
  </link>
  <joint name="hr_knee" type="revolute">
    <parent link="hr_femur"/><child link="hr_tibia"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="2.6" effort="20" velocity="3"/>
  </joint>
  <link name="hr_tibia">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.4"/><inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.00135583" iyz="0" izz="0.00135583"/></inertial>
    <visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry></collision>
  </link>
  <joint name="hr_foot_joint" type="fixed">
    <parent link="hr_tibia"/><child link="hr_foot"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="hr_foot">
    <visual><geometry><sphere radius="0.02"/></geometry><material name="foot"/></visual>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
  <joint name="fr_hip_yaw" type="revolute">
    <parent link="base_link"/><child link="fr_coxa"/>
    <origin xyz="0.084853 -0.084853 0" rpy="0 0 5.497787"/><axis xyz="0 0 1"/>
    <limit lower="-1.0" upper="1.0" effort="20" velocity="3"/>
  </joint>
  <link name="fr_coxa">
    <inertial><origin xyz="0.025 0 0"/><mass value="0.2"/><inertia ixx="6.25e-05" ixy="0" ixz="0" iyy="7.29167e-05" iyz="0" izz="7.29167e-05"/></inertial>
    <visual><origin xyz="0.025 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.025" length="0.05"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.025 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.025" length="0.05"/></geometry></collision>
  </link>
  <joint name="fr_hip_pitch" type="revolute">
    <parent link="fr_coxa"/><child link="fr_femur"/>
    <origin xyz="0.05 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-1.6" upper="1.6" effort="20" velocity="3"/>
  </joint>
  <link name="fr_femur">
    <inertial><origin xyz="0.09 0 0"/><mass value="0.4"/><inertia ixx="6.48e-05" ixy="0" ixz="0" iyy="0.0011124" iyz="0" izz="0.0011124"/></inertial>
    <visual><origin xyz="0.09 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.018" length="0.18"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.09 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.018" length="0.18"/></geometry></collision>
  </link>
  <joint name="fr_knee" type="revolute">
    <parent link="fr_femur"/><child link="fr_tibia"/>
    <origin xyz="0.18 0 0" rpy="0 0 0"/><axis xyz="0 1 0"/>
    <limit lower="-0.2" upper="2.6" effort="20" velocity="3"/>
  </joint>
  <link name="fr_tibia">
    <inertial><origin xyz="0.1 0 0"/><mass value="0.4"/><inertia ixx="4.5e-05" ixy="0" ixz="0" iyy="0.00135583" iyz="0" izz="0.00135583"/></inertial>
    <visual><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry><material name="limb"/></visual>
    <collision><origin xyz="0.1 0 0" rpy="0 1.5707963 0"/><geometry><cylinder radius="0.015" length="0.2"/></geometry></collision>
  </link>
  <joint name="fr_foot_joint" type="fixed">
    <parent link="fr_tibia"/><child link="fr_foot"/>
    <origin xyz="0.2 0 0" rpy="0 0 0"/>
  </joint>
  <link name="fr_foot">
    <visual><geometry><sphere radius="0.02"/></geometry><material name="foot"/></visual>
    <collision><geometry><sphere radius="0.02"/></geometry></collision>
  </link>
</robot>
