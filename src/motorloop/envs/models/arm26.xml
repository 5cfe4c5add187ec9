<!--
  motorloop arm26: a planar two-joint, six-muscle arm with the skeleton and muscle set of MotorNet
  0.3.0's RigidTendonArm26 (Nijhof & Kouwenhoven 2000 lumped-muscle arm), written for MuJoCo so that
  P1 (MotorNet) and P2 (muSim) act on the same arm.

  Skeleton (MotorNet TwoDofArm as built by RigidTendonArm26): shoulder at the origin, both hinges about
  +z, angles counter-clockwise, 0 = segment along +x; upper arm l1 = 0.309 m, m1 = 1.82 kg, centre of
  mass 0.135 m from the shoulder, I1 = 0.051 kg m^2 about it; forearm l2 = 0.333 m, m2 = 1.43 kg,
  0.165 m, I2 = 0.057 kg m^2; limits shoulder 0-135 deg, elbow 0-155 deg; no joint damping. The hand
  (MotorNet's "fingertip") is the site "hand" at the end of the forearm. Gravity acts along -z, normal
  to the plane of motion, so it does no work, as in MotorNet's horizontal arm.

  Muscles (MotorNet names and order), with MotorNet's max isometric force F0, optimal fibre length L0 and
  tendon length LT:
      pectoralis      shoulder flexor            F0  838 N  L0 0.134 m  LT 0.039 m
      deltoid         shoulder extensor          F0 1207 N  L0 0.140 m  LT 0.066 m
      brachioradialis elbow flexor               F0 1422 N  L0 0.092 m  LT 0.172 m
      tricepslat      elbow extensor             F0 1549 N  L0 0.093 m  LT 0.187 m
      biceps          bi-articular flexor        F0  414 N  L0 0.137 m  LT 0.204 m
      tricepslong     bi-articular extensor      F0  603 N  L0 0.127 m  LT 0.217 m

  MotorNet gives arm26 no fixation points: its musculotendon lengths are polynomials in the joint angles,
      length = a0 + sum_j (a1_j + a2_j (q_j - a3_j)) (q_j - a3_j),  moment arm = a1_j + 2 a2_j (q_j - a3_j),
  constant moment arms of -/+3 cm at the shoulder and linear ones at the elbow (brachioradialis
  -0.014 - 0.008 q_e, tricepslat 0.025 - 0.0044 q_e, biceps -0.016 - 0.0114 q_e, tricepslong
  0.03 - 0.0064 q_e; negative = the muscle shortens as the angle grows = flexor). Here every muscle is a
  spatial tendon through sites that reproduces those moment arms:
  - shoulder: the tendon wraps the cylinder "shoulder_wrap" (radius 3 cm, on the shoulder axis) on the
    side its side site picks, so its moment arm is exactly the radius over the whole joint range;
  - elbow: the tendon wraps a cylinder fixed to the upper arm, off the elbow axis, and inserts on the
    forearm; centre, radius, insertion and the via/side sites were fitted (least squares on MuJoCo's own
    tendon Jacobian, -3 to 158 deg) to MotorNet's linear moment arms, within 1.0 mm everywhere.
  Path lengths differ from MotorNet's a0 by a constant per muscle (the moment arms match), which the
  actuator's lengthrange absorbs: MuJoCo derives L0 = (lr1 - lr0) / (range1 - range0) and the tendon
  length LT' = lr0 - range0 L0, so lengthrange = LT' + range L0 with LT' = LT + (our path length -
  MotorNet's length), which makes the normalised fibre length (length - LT') / L0 equal MotorNet's
  (length - LT) / L0.

  Muscle dynamics: MuJoCo's muscle model (a <general> actuator with muscle dynamics and gain and no
  bias), set as close to MotorNet's RigidTendonHillMuscle as it allows: activation time constants
  15 / 50 ms (the same first-order ODE as MotorNet's); force-length bump with lmin 0.07, lmax 1.93
  (least-squares fit to MotorNet's 1 - ((l - 1) / 0.66)^2 on 0.45-1.4 L0, within 0.03 F0); vmax 74 L0/s
  (MuJoCo's concentric curve then has MotorNet's slope at the isometric point and stays within 0.01 F0
  of it up to 6 L0/s); fvmax 1.5 (MotorNet's eccentric asymptote); no passive force (MotorNet's passive
  element starts at 1.4 L0, which no arm26 muscle reaches within the joint limits, and MuJoCo's starts
  at 1 L0, so it is left out).
-->
<mujoco model="motorloop_arm26">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.002" integrator="Euler"/>

  <default>
    <geom contype="0" conaffinity="0" rgba="0.8 0.7 0.6 1"/>
    <site size="0.004" rgba="0.8 0.2 0.2 1"/>
    <default class="side">
      <site group="4" rgba="0.2 0.2 0.8 0.5"/>
    </default>
    <default class="wrap">
      <geom type="cylinder" group="4" rgba="0.3 0.6 0.9 0.3"/>
    </default>
    <!-- MuJoCo's muscle (activation dynamics + active force-length-velocity gain) without its passive
         bias: <muscle> cannot switch the passive force off (fpmax must be > 0), <general> can.
         gainprm = range0 range1 F0 scale lmin lmax vmax fpmax fvmax; F0 is set per muscle below. -->
    <general dyntype="muscle" gaintype="muscle" biastype="none" ctrlrange="0 1" dynprm="0.015 0.05 0"/>
  </default>

  <worldbody>
    <light pos="0 0 1.5" dir="0 0 -1"/>
    <camera name="top" pos="0 0.2 1.4" xyaxes="1 0 0 0 1 0"/>
    <geom name="shoulder_wrap" class="wrap" size="0.03 0.02"/>
    <site name="pectoralis_origin" pos="-0.0052 -0.0598 0"/>
    <site name="pectoralis_shoulder_side" class="side" pos="-0.0564 -0.0205 0"/>
    <site name="deltoid_origin" pos="-0.0386 -0.0460 0"/>
    <site name="deltoid_shoulder_side" class="side" pos="0.0254 -0.0544 0"/>
    <site name="biceps_origin" pos="-0.0052 -0.0598 0"/>
    <site name="biceps_shoulder_side" class="side" pos="-0.0564 -0.0205 0"/>
    <site name="tricepslong_origin" pos="-0.0386 -0.0460 0"/>
    <site name="tricepslong_shoulder_side" class="side" pos="0.0254 -0.0544 0"/>

    <body name="upper_arm">
      <joint name="shoulder" type="hinge" axis="0 0 1" range="0 2.356194"/>
      <inertial pos="0.135 0 0" mass="1.82" diaginertia="0.03 0.03 0.051"/>
      <geom type="capsule" fromto="0 0 0 0.309 0 0" size="0.015"/>
      <geom name="brachioradialis_elbow_wrap" class="wrap" pos="0.2967 0.0010 0" size="0.0239 0.01"/>
      <geom name="tricepslat_elbow_wrap" class="wrap" pos="0.3057 -0.0058 0" size="0.0194 0.01"/>
      <geom name="biceps_elbow_wrap" class="wrap" pos="0.2939 -0.0099 0" size="0.0327 0.01"/>
      <geom name="tricepslong_elbow_wrap" class="wrap" pos="0.3041 -0.0087 0" size="0.0220 0.01"/>
      <site name="pectoralis_insertion" pos="0.0600 0 0"/>
      <site name="deltoid_insertion" pos="0.0600 0 0"/>
      <site name="biceps_shoulder_via" pos="0.0600 0 0"/>
      <site name="tricepslong_shoulder_via" pos="0.0600 0 0"/>
      <site name="brachioradialis_elbow_via" pos="0.2524 -0.0003 0"/>
      <site name="brachioradialis_elbow_side" class="side" pos="0.3035 0.0273 0"/>
      <site name="tricepslat_elbow_via" pos="0.2590 0.0400 0"/>
      <site name="tricepslat_elbow_side" class="side" pos="0.3034 -0.0406 0"/>
      <site name="biceps_elbow_via" pos="0.2590 -0.0400 0"/>
      <site name="biceps_elbow_side" class="side" pos="0.2578 0.0127 0"/>
      <site name="tricepslong_elbow_via" pos="0.2590 0.0400 0"/>
      <site name="tricepslong_elbow_side" class="side" pos="0.3034 -0.0406 0"/>

      <body name="forearm" pos="0.309 0 0">
        <joint name="elbow" type="hinge" axis="0 0 1" range="0 2.705260"/>
        <inertial pos="0.165 0 0" mass="1.43" diaginertia="0.03 0.03 0.057"/>
        <geom type="capsule" fromto="0 0 0 0.333 0 0" size="0.012"/>
        <site name="brachioradialis_insertion" pos="0.0300 -0.0197 0"/>
        <site name="tricepslat_insertion" pos="0.0126 -0.0231 0"/>
        <site name="biceps_insertion" pos="0.0503 -0.0088 0"/>
        <site name="tricepslong_insertion" pos="0.0182 -0.0265 0"/>
        <site name="hand" pos="0.333 0 0" size="0.01" rgba="0.2 0.8 0.2 1"/>
      </body>
    </body>
  </worldbody>

  <tendon>
    <spatial name="pectoralis">
      <site site="pectoralis_origin"/>
      <geom geom="shoulder_wrap" sidesite="pectoralis_shoulder_side"/>
      <site site="pectoralis_insertion"/>
    </spatial>
    <spatial name="deltoid">
      <site site="deltoid_origin"/>
      <geom geom="shoulder_wrap" sidesite="deltoid_shoulder_side"/>
      <site site="deltoid_insertion"/>
    </spatial>
    <spatial name="brachioradialis">
      <site site="brachioradialis_elbow_via"/>
      <geom geom="brachioradialis_elbow_wrap" sidesite="brachioradialis_elbow_side"/>
      <site site="brachioradialis_insertion"/>
    </spatial>
    <spatial name="tricepslat">
      <site site="tricepslat_elbow_via"/>
      <geom geom="tricepslat_elbow_wrap" sidesite="tricepslat_elbow_side"/>
      <site site="tricepslat_insertion"/>
    </spatial>
    <spatial name="biceps">
      <site site="biceps_origin"/>
      <geom geom="shoulder_wrap" sidesite="biceps_shoulder_side"/>
      <site site="biceps_shoulder_via"/>
      <site site="biceps_elbow_via"/>
      <geom geom="biceps_elbow_wrap" sidesite="biceps_elbow_side"/>
      <site site="biceps_insertion"/>
    </spatial>
    <spatial name="tricepslong">
      <site site="tricepslong_origin"/>
      <geom geom="shoulder_wrap" sidesite="tricepslong_shoulder_side"/>
      <site site="tricepslong_shoulder_via"/>
      <site site="tricepslong_elbow_via"/>
      <geom geom="tricepslong_elbow_wrap" sidesite="tricepslong_elbow_side"/>
      <site site="tricepslong_insertion"/>
    </spatial>
  </tendon>

  <actuator>
    <general name="pectoralis" tendon="pectoralis" lengthrange="0.12126 0.16146"
             gainprm="0.75 1.05 838 200 0.07 1.93 74 1.3 1.5"/>
    <general name="deltoid" tendon="deltoid" lengthrange="0.09513 0.13713"
             gainprm="0.75 1.05 1207 200 0.07 1.93 74 1.3 1.5"/>
    <general name="brachioradialis" tendon="brachioradialis" lengthrange="0.07098 0.09858"
             gainprm="0.75 1.05 1422 200 0.07 1.93 74 1.3 1.5"/>
    <general name="tricepslat" tendon="tricepslat" lengthrange="0.12072 0.14862"
             gainprm="0.75 1.05 1549 200 0.07 1.93 74 1.3 1.5"/>
    <general name="biceps" tendon="biceps" lengthrange="0.46441 0.50551"
             gainprm="0.75 1.05 414 200 0.07 1.93 74 1.3 1.5"/>
    <general name="tricepslong" tendon="tricepslong" lengthrange="0.48443 0.52253"
             gainprm="0.75 1.05 603 200 0.07 1.93 74 1.3 1.5"/>
  </actuator>

  <keyframe>
    <!-- shoulder 45 deg, elbow 90 deg: hand at (-0.017, 0.454), mid-workspace -->
    <key name="home" qpos="0.785398 1.570796"/>
  </keyframe>
</mujoco>
