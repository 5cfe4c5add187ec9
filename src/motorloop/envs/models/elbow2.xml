<!--
  motorloop elbow2: a one-joint, two-muscle planar forearm, the second model of the muSim environment's
  generality test (other joint and muscle counts, hand site named "fingertip", muscle length ranges left
  for MuJoCo's compiler to compute). Not a model of any animal.

  A 0.3 m, 1 kg forearm hinged at the origin about +z (0-135 deg); a flexor and an extensor wrap a
  3 cm cylinder on the joint axis on opposite sides (constant moment arms of -/+3 cm).
-->
<mujoco model="motorloop_elbow2">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="Euler"/>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.8 0.7 0.6 1"/>
    <site size="0.004" rgba="0.8 0.2 0.2 1"/>
    <muscle ctrlrange="0 1" timeconst="0.01 0.04"/>
  </default>

  <worldbody>
    <geom name="joint_wrap" type="cylinder" size="0.03 0.02" group="4"/>
    <site name="flexor_origin" pos="-0.0052 -0.0598 0"/>
    <site name="flexor_side" pos="-0.0564 -0.0205 0" group="4"/>
    <site name="extensor_origin" pos="-0.0386 -0.0460 0"/>
    <site name="extensor_side" pos="0.0254 -0.0544 0" group="4"/>
    <body name="forearm">
      <joint name="elbow" type="hinge" axis="0 0 1" range="0 2.356194"/>
      <inertial pos="0.15 0 0" mass="1.0" diaginertia="0.008 0.008 0.0075"/>
      <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.012"/>
      <site name="flexor_insertion" pos="0.06 0 0"/>
      <site name="extensor_insertion" pos="0.06 0 0"/>
      <site name="fingertip" pos="0.3 0 0" size="0.01"/>
    </body>
  </worldbody>

  <tendon>
    <spatial name="flexor">
      <site site="flexor_origin"/>
      <geom geom="joint_wrap" sidesite="flexor_side"/>
      <site site="flexor_insertion"/>
    </spatial>
    <spatial name="extensor">
      <site site="extensor_origin"/>
      <geom geom="joint_wrap" sidesite="extensor_side"/>
      <site site="extensor_insertion"/>
    </spatial>
  </tendon>

  <actuator>
    <muscle name="flexor" tendon="flexor" force="200"/>
    <muscle name="extensor" tendon="extensor" force="200"/>
  </actuator>

  <keyframe>
    <key name="home" qpos="1.0"/>
  </keyframe>
</mujoco>
