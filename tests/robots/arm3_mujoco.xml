<!-- A vertical three-link arm in the style of the MuJoCo Menagerie / dm_control models:
     default classes, inertia from the geoms, armature and damping on the joints, a site as the tip,
     and bodies that are not part of the arm (a mocap target, a free prop, a cart on a rail). -->
<mujoco model="arm3">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.002" integrator="implicitfast"/>

  <default>
    <default class="arm">
      <joint type="hinge" axis="0 1 0" damping="0.2" armature="0.01" range="-160 160"/>
      <geom type="capsule" size="0.025" density="1200" rgba="0.8 0.5 0.2 1"/>
      <default class="wrist">
        <joint damping="0.05" armature="0.002" range="-120 120"/>
        <geom size="0.018"/>
      </default>
    </default>
    <default class="prop">
      <geom type="box" size="0.03 0.03 0.03" density="500"/>
    </default>
  </default>

  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <body name="pedestal" pos="0.1 0 0.4">
      <geom type="cylinder" size="0.06 0.2" pos="0 0 -0.2"/>
      <body name="upper" pos="0 0.05 0.02" childclass="arm">
        <joint name="shoulder"/>
        <geom name="upper_geom" fromto="0 0 0 0 0 0.35"/>
        <geom name="motor" type="cylinder" size="0.04 0.03" pos="0 0 0" euler="90 0 0" mass="0.4"/>
        <body name="fore" pos="0.02 0.03 0.35">
          <joint name="elbow" frictionloss="0.03"/>
          <geom fromto="0 0 0 0.25 0 0.05"/>
          <body name="hand" pos="0.25 0 0.05" childclass="wrist">
            <joint name="wrist" pos="0.01 0 0"/>
            <geom fromto="0.01 0 0 0.01 0 0.12"/>
            <site name="tip" pos="0.01 0 0.14" size="0.01"/>
            <site name="camera_mount" pos="0 0.02 0.06" size="0.005"/>
          </body>
        </body>
      </body>
    </body>
    <body name="target" mocap="true" pos="0.3 0 0.9">
      <geom type="sphere" size="0.02" contype="0" conaffinity="0" rgba="0 1 0 0.5"/>
    </body>
    <body name="prop" pos="0.6 0.4 0.1" childclass="prop">
      <freejoint name="prop_free"/>
      <geom/>
    </body>
    <body name="cart" pos="-0.5 0 0.05">
      <joint name="rail" type="slide" axis="1 0 0" range="-0.3 0.3"/>
      <geom type="box" size="0.1 0.05 0.03" mass="2"/>
    </body>
  </worldbody>

  <actuator>
    <motor joint="shoulder" gear="50" ctrlrange="-1 1"/>
    <motor joint="elbow" gear="30" ctrlrange="-1 1"/>
    <motor joint="wrist" gear="10" ctrlrange="-1 1"/>
  </actuator>
</mujoco>
