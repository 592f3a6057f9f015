<?xml version="1.0" encoding="utf-8"?>
<!-- This URDF was automatically created by SolidWorks to URDF Exporter! Originally created by Stephen Brawner (brawner@gmail.com)
     Commit Version: 1.6.0-4-g7f85cfe  Build Version: 1.6.7995.38578
     For more information, please see http://wiki.ros.org/sw_urdf_exporter -->
<!-- Variant: the part frames follow the CAD sketch planes, so every joint frame is rotated and the
     first joint axis is the local -z, the second the local +z (opposite directions); the pendulum
     swings in the world x-z plane. -->
<robot
  name="pendulum_rotated_frames">
  <link
    name="base_link">
    <inertial>
      <origin
        xyz="0 0 0.02"
        rpy="0 0 0" />
      <mass
        value="1.2" />
      <inertia
        ixx="1.0E-03"
        ixy="0"
        ixz="0"
        iyy="1.0E-03"
        iyz="0"
        izz="1.0E-03" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum_rotated_frames/meshes/base_link.STL" />
      </geometry>
    </visual>
  </link>
  <link
    name="Link1">
    <inertial>
      <origin
        xyz="0.11963 -1.3878E-17 0.012"
        rpy="0 0 0" />
      <mass
        value="0.34172" />
      <inertia
        ixx="4.2154E-05"
        ixy="2.1684E-19"
        ixz="-3.0002E-06"
        iyy="0.0018411"
        iyz="8.4703E-21"
        izz="0.0018322" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum_rotated_frames/meshes/Link1.STL" />
      </geometry>
    </visual>
    <collision>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum_rotated_frames/meshes/Link1.STL" />
      </geometry>
    </collision>
  </link>
  <joint
    name="Joint1"
    type="revolute">
    <origin
      xyz="0.02 0 0.3"
      rpy="1.5708 -0.5236 0" />
    <parent
      link="base_link" />
    <child
      link="Link1" />
    <axis
      xyz="0 0 -1" />
    <limit
      lower="-3.1416"
      upper="3.1416"
      effort="10"
      velocity="6.2832" />
    <dynamics
      damping="0.01"
      friction="0.002" />
  </joint>
  <link
    name="Link2">
    <inertial>
      <origin
        xyz="0.086 0.004 0.006"
        rpy="0 0 0" />
      <mass
        value="0.15031" />
      <inertia
        ixx="1.2035E-05"
        ixy="-1.1E-06"
        ixz="2.0E-07"
        iyy="0.00046218"
        iyz="0"
        izz="0.00045889" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://pendulum_rotated_frames/meshes/Link2.STL" />
      </geometry>
    </visual>
  </link>
  <joint
    name="Joint2"
    type="revolute">
    <origin
      xyz="0.24 0 0.024"
      rpy="0 0 0.7854" />
    <parent
      link="Link1" />
    <child
      link="Link2" />
    <axis
      xyz="0 0 1" />
    <limit
      lower="-2.618"
      upper="2.618"
      effort="0"
      velocity="0" />
  </joint>
  <link
    name="tool">
  </link>
  <joint
    name="tool_joint"
    type="fixed">
    <origin
      xyz="0.18 0 0.006"
      rpy="0 0 0" />
    <parent
      link="Link2" />
    <child
      link="tool" />
  </joint>
</robot>
