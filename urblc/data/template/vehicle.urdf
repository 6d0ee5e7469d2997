<?xml version="1.0"?>
<!--
  A template vehicle written by `urblc init`: one box hull and eight T200 thrusters
  (four vectored horizontal, four vertical: every axis controllable). Edit it into yours:
  masses [kg] and inertias [kg·m²] here, buoyancy and drag in vehicle.yaml.
  Frame: SI units, FLU body axes (x forward, y left, z up), origin at the hull's centre.
  Hull: 0.40 × 0.30 × 0.15 m, 16.5 kg with its centre of mass 15 mm below the box's centre
  (batteries low), so the centre of buoyancy (the box's centre) is above it.
  Thrusters: T200 housings (0.3603 kg, a cylinder of radius 0.045 m), axis along the thrust,
  mounted level with the centre of mass (z = -0.015 m), so that thrust and drag, both taken
  there, do not pitch the vehicle.
-->
<robot name="NAME">
  <material name="hull"><color rgba="0.95 0.8 0.1 1.0"/></material>
  <material name="thruster"><color rgba="0.05 0.1 0.35 1.0"/></material>
  <link name="base_link"/>
  <link name="hull">
    <inertial>
      <origin xyz="0 0 -0.015" rpy="0 0 0"/>
      <mass value="16.5"/>
      <inertia ixx="0.15468749999999998" ixy="0" ixz="0" iyy="0.25093750000000004" iyz="0" izz="0.34375"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.3 0.15"/></geometry>
      <material name="hull"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="0.4 0.3 0.15"/></geometry>
    </collision>
  </link>
  <joint name="hull_joint" type="fixed">
    <parent link="base_link"/>
    <child link="hull"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
  </joint>
  <link name="thruster_1">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3603"/>
      <inertia ixx="0.00028722717046266154" ixy="7.757657953733841e-05" ixz="0" iyy="0.00028722717046266154" iyz="0" izz="0.00020965059092532313"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
      <material name="thruster"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
    </collision>
  </link>
  <joint name="thruster_1_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_1"/>
    <origin xyz="0.25 -0.12 -0.015" rpy="0 0 0"/>
  </joint>
  <link name="thruster_2">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3603"/>
      <inertia ixx="0.00028722717046266154" ixy="-7.757657953733841e-05" ixz="0" iyy="0.00028722717046266154" iyz="0" izz="0.00020965059092532313"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 -0.7853981633974483"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
      <material name="thruster"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 -0.7853981633974483"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
    </collision>
  </link>
  <joint name="thruster_2_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_2"/>
    <origin xyz="0.25 0.12 -0.015" rpy="0 0 0"/>
  </joint>
  <link name="thruster_3">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3603"/>
      <inertia ixx="0.00028722717046266154" ixy="-7.757657953733841e-05" ixz="0" iyy="0.00028722717046266154" iyz="0" izz="0.00020965059092532313"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 -0.7853981633974483"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
      <material name="thruster"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 -0.7853981633974483"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
    </collision>
  </link>
  <joint name="thruster_3_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_3"/>
    <origin xyz="-0.25 -0.12 -0.015" rpy="0 0 0"/>
  </joint>
  <link name="thruster_4">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3603"/>
      <inertia ixx="0.00028722717046266154" ixy="7.757657953733841e-05" ixz="0" iyy="0.00028722717046266154" iyz="0" izz="0.00020965059092532313"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
      <material name="thruster"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 1.5707963267948966 0.7853981633974483"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
    </collision>
  </link>
  <joint name="thruster_4_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_4"/>
    <origin xyz="-0.25 0.12 -0.015" rpy="0 0 0"/>
  </joint>
  <link name="thruster_5">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3603"/>
      <inertia ixx="0.00020965059092532313" ixy="0" ixz="0" iyy="0.00020965059092532313" iyz="0" izz="0.00036480374999999995"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
      <material name="thruster"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
    </collision>
  </link>
  <joint name="thruster_5_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_5"/>
    <origin xyz="0.12 -0.2 -0.015" rpy="0 0 0"/>
  </joint>
  <link name="thruster_6">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3603"/>
      <inertia ixx="0.00020965059092532313" ixy="0" ixz="0" iyy="0.00020965059092532313" iyz="0" izz="0.00036480374999999995"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
      <material name="thruster"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
    </collision>
  </link>
  <joint name="thruster_6_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_6"/>
    <origin xyz="0.12 0.2 -0.015" rpy="0 0 0"/>
  </joint>
  <link name="thruster_7">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3603"/>
      <inertia ixx="0.00020965059092532313" ixy="0" ixz="0" iyy="0.00020965059092532313" iyz="0" izz="0.00036480374999999995"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
      <material name="thruster"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
    </collision>
  </link>
  <joint name="thruster_7_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_7"/>
    <origin xyz="-0.12 -0.2 -0.015" rpy="0 0 0"/>
  </joint>
  <link name="thruster_8">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3603"/>
      <inertia ixx="0.00020965059092532313" ixy="0" ixz="0" iyy="0.00020965059092532313" iyz="0" izz="0.00036480374999999995"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
      <material name="thruster"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><cylinder radius="0.045" length="0.030125309165227158"/></geometry>
    </collision>
  </link>
  <joint name="thruster_8_joint" type="fixed">
    <parent link="base_link"/>
    <child link="thruster_8"/>
    <origin xyz="-0.12 0.2 -0.015" rpy="0 0 0"/>
  </joint>
</robot>
