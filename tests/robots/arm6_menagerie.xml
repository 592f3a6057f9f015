<!-- A six-joint arm in the style of the MuJoCo Menagerie models: default classes and childclass,
     inertia from the geoms and explicit inertials, armature, damping and frictionloss, ranges in
     radians, a joint anchor off its body's origin, an attachment site, and bodies that are not part
     of the arm (a free object and a mocap target). -->
<mujoco model="arm6_menagerie">
  <compiler angle="radian" autolimits="true"/>
  <option integrator="implicitfast"/>

  <default>
    <default class="arm6">
      <joint axis="0 0 1" armature="0.1" damping="1.5" frictionloss="0.2"/>
      <geom type="capsule" size="0.04" density="2700" contype="0" conaffinity="0"/>
      <default class="size3">
        <joint armature="0.05" damping="0.5" range="-3.1 3.1"/>
        <geom size="0.03"/>
      </default>
      <default class="size1">
        <joint armature="0.01" damping="0.1" frictionloss="0.05" range="-6.28 6.28"/>
        <geom size="0.02"/>
      </default>
    </default>
  </default>

  <worldbody>
    <light name="top" pos="0 0 2"/>
    <geom name="floor" type="plane" size="0 0 0.05" contype="0" conaffinity="0"/>
    <body name="base" pos="0.1 -0.2 0.05" quat="0.9238795 0 0 0.3826834" childclass="arm6">
      <inertial mass="4.0" pos="0 0 0.04" diaginertia="0.0061 0.0061 0.0095"/>
      <body name="shoulder" pos="0 0 0.16">
        <inertial mass="3.7" pos="0 -0.002 -0.02" fullinertia="0.0102 0.0101 0.0067 0.0001 -0.0002 0.0003"/>
        <joint name="shoulder_pan" range="-6.28 6.28"/>
        <body name="upper_arm" pos="0 0.138 0" quat="0.7071068 0 0.7071068 0">
          <joint name="shoulder_lift" axis="0 1 0" range="-3.1 3.1"/>
          <geom name="upper_arm_geom" fromto="0 0 0 0 0 0.425"/>
          <geom name="upper_arm_motor" type="cylinder" size="0.06 0.05" pos="0 0 0" euler="1.5707963 0 0" mass="1.2"/>
          <body name="forearm" pos="0 -0.131 0.425">
            <joint name="elbow" axis="0 1 0" class="size3"/>
            <geom fromto="0 0 0 0 0 0.392" class="size3"/>
            <body name="wrist_1" pos="0 0 0.392" quat="0.7071068 0 0.7071068 0">
              <joint name="wrist_1" axis="0 1 0" pos="0.004 0 0.002" class="size1"/>
              <geom fromto="0 0 0 0 0.127 0" class="size1"/>
              <body name="wrist_2" pos="0 0.127 0">
                <joint name="wrist_2" axis="0 0 1" class="size1"/>
                <geom fromto="0 0 0 0 0 0.1" class="size1"/>
                <body name="wrist_3" pos="0 0 0.1">
                  <joint name="wrist_3" axis="0 1 0" class="size1" limited="false"/>
                  <inertial mass="0.19" pos="0 0.071 0" quat="0.5 0.5 -0.5 0.5" diaginertia="0.000132 0.0000988 0.0000988"/>
                  <site name="attachment_site" pos="0 0.1 0" quat="-0.7071068 0.7071068 0 0"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
    <body name="target" mocap="true" pos="0.5 0 0.5">
      <geom type="sphere" size="0.03" rgba="0 1 0 0.5" contype="0" conaffinity="0"/>
    </body>
    <body name="object" pos="0.6 0.2 0.02">
      <freejoint name="object_free"/>
      <geom type="box" size="0.02 0.02 0.02" mass="0.2" contype="0" conaffinity="0"/>
    </body>
  </worldbody>

  <actuator>
    <general name="shoulder_pan" joint="shoulder_pan" gainprm="1000" biasprm="0 -1000 -100" forcerange="-150 150"/>
  </actuator>
</mujoco>
