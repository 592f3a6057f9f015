<?xml version="1.0" encoding="utf-8"?>
<!-- This URDF was automatically created by SolidWorks to URDF Exporter! Originally created by Stephen Brawner (brawner@gmail.com)
     Commit Version: 1.6.0-4-g7f85cfe  Build Version: 1.6.7995.38578
     For more information, please see http://wiki.ros.org/sw_urdf_exporter -->
<robot
  name="double_pendulum">
  <link
    name="base_link">
    <inertial>
      <origin
        xyz="-1.2535E-18 0.0125 0.05"
        rpy="0 0 0" />
      <mass
        value="0.39" />
      <inertia
        ixx="0.00035225"
        ixy="-1.7694E-21"
        ixz="-2.8215E-20"
        iyy="0.00065"
        iyz="-3.6847E-19"
        izz="0.00035225" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://double_pendulum/meshes/base_link.STL" />
      </geometry>
      <material
        name="">
        <color
          rgba="0.79216 0.81961 0.93333 1" />
      </material>
    </visual>
    <collision>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://double_pendulum/meshes/base_link.STL" />
      </geometry>
    </collision>
  </link>
  <link
    name="upper_arm">
    <inertial>
      <origin
        xyz="4.4409E-18 0.0075 -0.13655"
        rpy="0 0 0" />
      <mass
        value="0.24882" />
      <inertia
        ixx="0.0016591"
        ixy="1.2143E-20"
        ixz="-3.1212E-19"
        iyy="0.0016705"
        iyz="-2.1284E-19"
        izz="2.0694E-05" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://double_pendulum/meshes/upper_arm.STL" />
      </geometry>
    </visual>
    <collision>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://double_pendulum/meshes/upper_arm.STL" />
      </geometry>
    </collision>
  </link>
  <joint
    name="shoulder"
    type="continuous">
    <origin
      xyz="0 0.025 0.05"
      rpy="0 0 0" />
    <parent
      link="base_link" />
    <child
      link="upper_arm" />
    <axis
      xyz="0 1 0" />
  </joint>
  <link
    name="lower_arm">
    <inertial>
      <origin
        xyz="1.1102E-17 0.0075 -0.10712"
        rpy="0 0 0" />
      <mass
        value="0.1988" />
      <inertia
        ixx="0.00086513"
        ixy="-1.3951E-20"
        ixz="1.3878E-19"
        iyy="0.00087425"
        iyz="2.5371E-19"
        izz="1.6571E-05" />
    </inertial>
    <visual>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://double_pendulum/meshes/lower_arm.STL" />
      </geometry>
    </visual>
    <collision>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <geometry>
        <mesh
          filename="package://double_pendulum/meshes/lower_arm.STL" />
      </geometry>
    </collision>
  </link>
  <joint
    name="elbow"
    type="revolute">
    <origin
      xyz="0 0.015 -0.25"
      rpy="0 0 0" />
    <parent
      link="upper_arm" />
    <child
      link="lower_arm" />
    <axis
      xyz="0 1 0" />
    <limit
      lower="0"
      upper="0"
      effort="0"
      velocity="0" />
  </joint>
  <link
    name="bob">
    <inertial>
      <origin
        xyz="0 0 0"
        rpy="0 0 0" />
      <mass
        value="5.0E-02" />
      <inertia
        ixx="2.0E-06"
        ixy="0"
        ixz="0"
        iyy="2.0E-06"
        iyz="0"
        izz="2.0E-06" />
    </inertial>
  </link>
  <joint
    name="bob_joint"
    type="fixed">
    <origin
      xyz="0 0.0075 -0.2"
      rpy="0 0 0" />
    <parent
      link="lower_arm" />
    <child
      link="bob" />
    <axis
      xyz="0 0 0" />
  </joint>
</robot>
