<?xml version="1.0" encoding="utf-8"?>
<!-- This URDF was automatically created by SolidWorks to URDF Exporter! Originally created by Stephen Brawner (brawner@gmail.com)
     Commit Version: 1.6.0-4-g7f85cfe  Build Version: 1.6.7995.38578
     For more information, please see http://wiki.ros.org/sw_urdf_exporter -->
<!-- Variant: the elbow sits beside the upper link (an origin across it), the joint elements come
     before the links, a counterweight is bolted to the upper link by a fixed joint, and the
     exporter left placeholder limits. -->
<robot
  name="pendulum_offset_elbow">
  <joint
    name="joint_2"
    type="revolute">
    <limit
      effort="0"
      velocity="0"
      upper="0"
      lower="0" />
    <axis
      xyz="0 0 1" />
    <child
      link="link_2" />
    <parent
      link="link_1" />
    <origin
      rpy="0 0 0"
      xyz="0.3 0.05 0.02" />
  </joint>
  <joint
    name="joint_1"
    type="revolute">
    <origin
      xyz="0 0 0.1"
      rpy="0 0 0" />
    <parent
      link="base_link" />
    <child
      link="link_1" />
    <axis
      xyz="0 0 1" />
    <limit
      lower="0"
      upper="0"
      effort="0"
      velocity="0" />
  </joint>
  <joint
    name="counterweight_joint"
    type="fixed">
    <origin
      xyz="-0.05 0 0"
      rpy="0 0 0.3" />
    <parent
      link="link_1" />
    <child
      link="counterweight" />
  </joint>
  <joint
    name="end_joint"
    type="fixed">
    <origin
      xyz="0.25 -0.02 0"
      rpy="0 0 0" />
    <parent
      link="link_2" />
    <child
      link="end_effector" />
  </joint>
  <link
    name="link_2">
    <visual>
      <geometry>
        <box
          size="0.25 0.03 0.03" />
      </geometry>
    </visual>
    <inertial>
      <inertia
        izz="2.5E-03"
        iyz="1.0E-05"
        iyy="2.4E-03"
        ixz="-2.0E-05"
        ixy="3.0E-04"
        ixx="1.1E-04" />
      <mass
        value="0.6" />
      <origin
        rpy="0.1 0.2 0.3"
        xyz="0.12 0.01 0" />
    </inertial>
  </link>
  <link
    name="base_link">
    <inertial>
      <origin
        xyz="0 0 0.05"
        rpy="0 0 0" />
      <mass
        value="2.0" />
      <inertia
        ixx="1.0E-02"
        ixy="0"
        ixz="0"
        iyy="1.0E-02"
        iyz="0"
        izz="1.0E-02" />
    </inertial>
  </link>
  <link
    name="counterweight">
    <inertial>
      <origin
        xyz="0 0.01 0"
        rpy="0 0 0" />
      <mass
        value="0.3" />
      <inertia
        ixx="1.0E-05"
        ixy="0"
        ixz="0"
        iyy="2.0E-05"
        iyz="0"
        izz="3.0E-05" />
    </inertial>
  </link>
  <link
    name="link_1">
    <collision>
      <geometry>
        <box
          size="0.3 0.04 0.04" />
      </geometry>
    </collision>
    <inertial>
      <origin
        xyz="0.15 0 0"
        rpy="0 0 0" />
      <mass
        value="1.1" />
      <inertia
        ixx="2.9E-04"
        ixy="0"
        ixz="0"
        iyy="8.4E-03"
        iyz="0"
        izz="8.4E-03" />
    </inertial>
  </link>
  <link
    name="end_effector" />
</robot>
