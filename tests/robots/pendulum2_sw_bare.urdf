<?xml version="1.0" encoding="utf-8"?>
<!-- This URDF was automatically created by SolidWorks to URDF Exporter! Originally created by Stephen Brawner (brawner@gmail.com)
     Commit Version: 1.5.1-0-g916b5db  Build Version: 1.5.7152.31018
     For more information, please see http://wiki.ros.org/sw_urdf_exporter -->
<robot
  name="pendulum2_bare">
  <link
    name="base_link">
    <inertial>
      <origin
        xyz="0.0041 1.3E-13 0.027"
        rpy="0 0 0" />
      <mass
        value="0.12" />
      <inertia
        ixx="3.1E-05"
        ixy="-1.1E-16"
        ixz="-2.1E-06"
        iyy="2.2E-05"
        iyz="-4.1E-09"
        izz="2.05E-05" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum2_description/meshes/base_link.STL" />
      </geometry>
      <material
        name="">
        <color
          rgba="0.9 0.9 0.2 1" />
      </material>
    </visual>
    <collision>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum2_description/meshes/base_link.STL" />
      </geometry>
    </collision>
  </link>
  <link
    name="link1">
    <inertial>
      <origin
        xyz="0.0079 1.9E-06 0.041"
        rpy="0 0 0" />
      <mass
        value="0.29" />
      <inertia
        ixx="0.00044"
        ixy="1.1E-09"
        ixz="1.7E-05"
        iyy="0.00041"
        iyz="3.2E-08"
        izz="3.9E-05" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum2_description/meshes/link1.STL" />
      </geometry>
    </visual>
    <collision>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum2_description/meshes/link1.STL" />
      </geometry>
    </collision>
  </link>
  <joint
    name="joint1"
    type="revolute">
    <origin
      xyz="0.0055 0 0.04"
      rpy="0 0 0" />
    <parent
      link="base_link" />
    <child
      link="link1" />
    <axis
      xyz="1 0 0" />
    <limit
      lower="0"
      upper="0"
      effort="0"
      velocity="0" />
    <dynamics
      damping="0.04" />
  </joint>
  <link
    name="link2">
    <inertial>
      <origin
        xyz="-0.0046 2.1E-10 0.095"
        rpy="0 0 0" />
      <mass
        value="0.31" />
      <inertia
        ixx="0.0011"
        ixy="-3.5E-13"
        ixz="-2.7E-08"
        iyy="0.00109"
        iyz="-4.9E-12"
        izz="1.6E-05" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum2_description/meshes/link2.STL" />
      </geometry>
    </visual>
    <collision>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum2_description/meshes/link2.STL" />
      </geometry>
    </collision>
  </link>
  <joint
    name="joint2"
    type="revolute">
    <origin
      xyz="0.021 0 0.11"
      rpy="0 0 0" />
    <parent
      link="link1" />
    <child
      link="link2" />
    <axis
      xyz="1 0 0" />
    <limit
      lower="0"
      upper="0"
      effort="0"
      velocity="0" />
    <dynamics
      damping="0.04" />
  </joint>
</robot>
