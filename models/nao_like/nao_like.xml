<!-- nao_like: written by models/generate.py from the parameter tables there (sources: the
     README in this folder and ../shared/reference/robot-parameters.md). Total mass 5.3054 kg. -->
<mujoco model="nao_like">
  <compiler angle="radian" autolimits="true"/>
  <!-- 1 ms step, implicitfast, elliptic cones, impratio 10 (library-notes.md sections 1-2) -->
  <option timestep="0.001" integrator="implicitfast" cone="elliptic" impratio="10"/>
  <default>
    <default class="robot">
      <geom contype="2" conaffinity="1" condim="3" group="1" rgba="0.85 0.85 0.88 1"/>
      <site group="4" rgba="1 0.3 0.1 0.5"/>
      <!-- Nao leg motor, gear ratio 201.3 -->
      <default class="leg_201">
        <joint armature="0.00324174" damping="0.1" frictionloss="0.05"/>
        <position kp="75" kv="2.85714" forcerange="-12 12" inheritrange="1"/>
      </default>
      <!-- Nao leg motor, gear ratio 130.85 -->
      <default class="leg_131">
        <joint armature="0.00136974" damping="0.1" frictionloss="0.05"/>
        <position kp="48.75" kv="1.21875" forcerange="-7.8 7.8" inheritrange="1"/>
      </default>
      <!-- Nao HipYawPitch: half of one 201.3 motor per joint (2 joints, 1 motor) -->
      <default class="hyp_half">
        <joint armature="0.00162087" damping="0.05" frictionloss="0.025"/>
        <position kp="37.5" kv="1.42857" forcerange="-6 6" inheritrange="1"/>
      </default>
      <!-- Nao head/arm motor, gear ratio 150.27 (HeadYaw, ShoulderPitch, ElbowYaw) -->
      <default class="arm_150">
        <joint armature="0.00180649" damping="0.05" frictionloss="0.02"/>
        <position kp="9.66875" kv="0.187108" forcerange="-1.547 1.547" inheritrange="1"/>
      </default>
      <!-- Nao head/arm motor, gear ratio 173.22 (HeadPitch, ShoulderRoll, ElbowRoll) -->
      <default class="arm_173">
        <joint armature="0.00240041" damping="0.05" frictionloss="0.02"/>
        <position kp="9.575" kv="0.212953" forcerange="-1.532 1.532" inheritrange="1"/>
      </default>
      <!-- Nao wrist motor, gear ratio 50.61 (WristYaw) -->
      <default class="wrist">
        <joint armature="0.00020491" damping="0.01" frictionloss="0.005"/>
        <position kp="2.54688" kv="0.0165496" forcerange="-0.4075 0.4075" inheritrange="1"/>
      </default>
      <!-- Foot collision box: the whole sole. Its load (one contact sensor per foot) is shared among the -->
      <!-- 4 FSR points by sim3d.robot.physics (a rigid plate on 4 load cells); the fsr sites mark them. -->
      <!-- Feet collide with the floor, obstacles and each other; other robot geoms only with the floor. -->
      <!-- priority 1: the foot's condim, friction, solref and solimp govern its contacts (else MuJoCo -->
      <!-- averages solref/solimp with the other geom's). -->
      <default class="foot">
        <geom type="box" contype="4" conaffinity="5" condim="3" priority="1"
              friction="0.7 0.005 0.0001" solref="0.005 1" solimp="0.95 0.99 0.001"
              group="3" rgba="0.2 0.6 0.9 0.4"/>
      </default>
      <default class="sole_visual">
        <geom type="box" contype="0" conaffinity="0" group="2" rgba="0.3 0.3 0.35 1"/>
      </default>
      <default class="fsr">
        <site type="sphere" size="0.004" group="4" rgba="1 0.8 0 0.6"/>
      </default>
    </default>
  </default>
  <worldbody>
    <!-- torso: Nao torso frame (free joint); IMU at (-0.008, 0.006, 0.027) m -->
    <body name="torso" childclass="robot" pos="0 0 0.333">
      <freejoint name="root"/>
      <inertial pos="-0.00413 0 0.04342" mass="1.04956" fullinertia="0.00308361 0.0028835 0.0015924 1.43116e-05 -3.30211e-05 -2.70793e-05"/>
      <geom name="torso_geom" type="box" pos="-0.005 0 0.04" size="0.045 0.06 0.075"/>
      <geom type="box" pos="-0.01 0 -0.06" size="0.035 0.05 0.02" contype="0" conaffinity="0"/>
      <site name="imu" pos="-0.008 0.006 0.027" size="0.006"/>
      <!-- NeckOffsetZ 126.5 mm -->
      <body name="neck" pos="0 0 0.1265">
        <inertial pos="0 0 -0.02742" mass="0.07842" fullinertia="1.60324e-05 1.70394e-05 5.53372e-06 1.57e-09 3.16276e-09 -5.295e-08"/>
        <joint name="head_yaw" class="arm_150" axis="0 0 1" range="-2.08567 2.08567"/>
        <body name="head" pos="0 0 0">
          <inertial pos="-0.00112 0 0.05258" mass="0.60533" fullinertia="0.000957766 0.000816836 0.000984976 8.78814e-06 5.33702e-06 -2.99579e-05"/>
          <joint name="head_pitch" class="arm_173" axis="0 1 0" range="-0.671952 0.514872"/>
          <geom type="sphere" pos="0 0 0.055" size="0.06"/>
        </body>
      </body>
      <!-- left arm: ShoulderOffsetY 98, Z 100 mm -->
      <body name="l_shoulder" pos="0 0.098 0.1">
        <inertial pos="-0.00165 -0.02663 0.00014" mass="0.09304" fullinertia="1.83025e-05 1.39005e-05 2.01862e-05 2.06011e-06 1.88776e-09 -3.66592e-07"/>
        <joint name="l_shoulder_pitch" class="arm_150" axis="0 1 0" range="-2.08567 2.08567"/>
        <geom type="sphere" size="0.025" contype="0" conaffinity="0"/>
        <body name="l_bicep" pos="0 0 0">
          <inertial pos="0.02455 0.00563 0.0033" mass="0.15777" fullinertia="8.7181e-05 0.000274712 0.000241812 -2.53381e-05 -1.4213e-05 4.71439e-07"/>
          <joint name="l_shoulder_roll" class="arm_173" axis="0 0 1" range="-0.314159 1.32645"/>
          <geom type="capsule" fromto="0.015 0 0 0.085 0 0" size="0.024"/>
          <body name="l_elbow" pos="0.105 0.015 0">
            <inertial pos="-0.02744 0 -0.00014" mass="0.06483" fullinertia="5.59588e-06 2.66179e-05 2.76294e-05 4.21e-09 2.92241e-07 -1.84e-09"/>
            <joint name="l_elbow_yaw" class="arm_150" axis="1 0 0" range="-2.08567 2.08567"/>
            <body name="l_forearm" pos="0 0 0">
              <inertial pos="0.02556 0.00281 0.00076" mass="0.07761" fullinertia="2.46746e-05 3.83837e-05 3.59708e-05 3.23152e-06 1.58221e-06 1.39194e-07"/>
              <joint name="l_elbow_roll" class="arm_173" axis="0 0 1" range="-1.54462 -0.0349066"/>
              <geom type="capsule" fromto="0.01 0 0 0.05 0 0" size="0.02"/>
              <body name="l_hand" pos="0.05595 0 0">
                <inertial pos="0.03434 -0.00088 0.00308" mass="0.18533" fullinertia="6.86477e-05 0.000135756 0.000133228 1.15465e-07 -2.87254e-06 2.67539e-06"/>
                <joint name="l_wrist_yaw" class="wrist" axis="1 0 0" range="-1.82387 1.82387"/>
                <geom type="capsule" fromto="0.01 0 0 0.06 0 0" size="0.018"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <!-- right arm: ShoulderOffsetY 98, Z 100 mm -->
      <body name="r_shoulder" pos="0 -0.098 0.1">
        <inertial pos="-0.00165 0.02663 0.00014" mass="0.09304" fullinertia="1.83025e-05 1.39005e-05 2.01862e-05 -2.06011e-06 1.88776e-09 3.66592e-07"/>
        <joint name="r_shoulder_pitch" class="arm_150" axis="0 1 0" range="-2.08567 2.08567"/>
        <geom type="sphere" size="0.025" contype="0" conaffinity="0"/>
        <body name="r_bicep" pos="0 0 0">
          <inertial pos="0.02455 -0.00563 0.0033" mass="0.15777" fullinertia="8.7181e-05 0.000274712 0.000241812 2.53381e-05 -1.4213e-05 -4.71439e-07"/>
          <joint name="r_shoulder_roll" class="arm_173" axis="0 0 1" range="-1.32645 0.314159"/>
          <geom type="capsule" fromto="0.015 0 0 0.085 0 0" size="0.024"/>
          <body name="r_elbow" pos="0.105 -0.015 0">
            <inertial pos="-0.02744 0 -0.00014" mass="0.06483" fullinertia="5.59588e-06 2.66179e-05 2.76294e-05 -4.21e-09 2.92241e-07 1.84e-09"/>
            <joint name="r_elbow_yaw" class="arm_150" axis="1 0 0" range="-2.08567 2.08567"/>
            <body name="r_forearm" pos="0 0 0">
              <inertial pos="0.02556 -0.00281 0.00076" mass="0.07761" fullinertia="2.46746e-05 3.83837e-05 3.59708e-05 -3.23152e-06 1.58221e-06 -1.39194e-07"/>
              <joint name="r_elbow_roll" class="arm_173" axis="0 0 1" range="0.0349066 1.54462"/>
              <geom type="capsule" fromto="0.01 0 0 0.05 0 0" size="0.02"/>
              <body name="r_hand" pos="0.05595 0 0">
                <inertial pos="0.03434 0.00088 0.00308" mass="0.18533" fullinertia="6.86477e-05 0.000135756 0.000133228 -1.15465e-07 -2.87254e-06 -2.67539e-06"/>
                <joint name="r_wrist_yaw" class="wrist" axis="1 0 0" range="-1.82387 1.82387"/>
                <geom type="capsule" fromto="0.01 0 0 0.06 0 0" size="0.018"/>
              </body>
            </body>
          </body>
        </body>
      </body>
      <!-- left leg: HipOffsetY 50, HipOffsetZ 85 mm -->
      <body name="l_pelvis" pos="0 0.05 -0.085">
        <inertial pos="-0.00781 -0.01114 0.02661" mass="0.06981" fullinertia="2.3407e-05 4.76355e-05 4.97021e-05 1.07922e-06 -1.76003e-06 2.76058e-06"/>
        <joint name="l_hip_yaw" class="hyp_half" axis="0 0.70710678118654757 -0.70710678118654757" range="-1.14529 0.740718"/>
        <body name="l_hip" pos="0 0 0">
          <inertial pos="-0.01549 0.00029 -0.00515" mass="0.14053" fullinertia="2.38445e-05 6.08246e-05 5.43691e-05 -6.53605e-07 7.12893e-06 -2.14072e-07"/>
          <joint name="l_hip_roll" class="leg_201" axis="1 0 0" range="-0.379435 0.79046"/>
          <geom type="cylinder" size="0.02 0.025" zaxis="1 0 0" contype="0" conaffinity="0"/>
          <body name="l_thigh" pos="0 0 0">
            <inertial pos="0.00138 0.00221 -0.05373" mass="0.38968" fullinertia="0.000509844 0.000465358 0.000301098 2.11296e-06 5.64129e-05 -7.91029e-06"/>
            <joint name="l_hip_pitch" class="leg_131" axis="0 1 0" range="-1.53589 0.48398"/>
            <geom type="capsule" fromto="0 0 -0.02 0 0 -0.08" size="0.03"/>
            <body name="l_tibia" pos="0 0 -0.1">
              <inertial pos="0.00453 0.00225 -0.04936" mass="0.30142" fullinertia="0.000446171 0.000388084 0.000185516 3.70584e-06 -3.09008e-05 6.01953e-06"/>
              <joint name="l_knee" class="leg_131" axis="0 1 0" range="-0.0923279 2.11255"/>
              <geom type="capsule" fromto="0.005 0 -0.02 0.005 0 -0.08" size="0.028"/>
              <body name="l_ankle" pos="0 0 -0.1029">
                <inertial pos="0.00045 0.00029 0.00685" mass="0.13416" fullinertia="3.22034e-05 6.7943e-05 5.48269e-05 -8.83212e-09 4.27549e-06 2.84849e-07"/>
                <joint name="l_ankle_pitch" class="leg_131" axis="0 1 0" range="-1.18944 0.922581"/>
                <geom type="cylinder" size="0.018 0.02" zaxis="0 1 0" contype="0" conaffinity="0"/>
                <body name="l_foot" pos="0 0 0">
                  <inertial pos="0.02542 0.0033 -0.03239" mass="0.17184" fullinertia="8.72911e-05 0.000353024 0.000412846 8.71925e-06 -2.10563e-06 3.73459e-07"/>
                  <joint name="l_ankle_roll" class="leg_201" axis="1 0 0" range="-0.397761 0.768992"/>
                  <geom name="l_foot_collision" class="foot" pos="0.033 0.005 -0.03519" size="0.081 0.043 0.01"/>
                  <geom name="l_sole_visual" class="sole_visual" pos="0.033 0.005 -0.03919" size="0.081 0.043 0.006"/>
                  <geom name="l_foot_shell" type="box" contype="0" conaffinity="0" group="2" pos="0.02 0.004 -0.025" size="0.05 0.035 0.014" rgba="0.9 0.9 0.92 1"/>
                  <site name="l_sole" pos="0 0 -0.04519" size="0.005"/>
                  <site name="l_fsr_fl" class="fsr" pos="0.07025 0.0299 -0.04519"/>
                  <site name="l_fsr_fr" class="fsr" pos="0.07025 -0.0211 -0.04519"/>
                  <site name="l_fsr_rl" class="fsr" pos="-0.02995 0.0299 -0.04519"/>
                  <site name="l_fsr_rr" class="fsr" pos="-0.02995 -0.0211 -0.04519"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
      <!-- right leg: HipOffsetY 50, HipOffsetZ 85 mm -->
      <body name="r_pelvis" pos="0 -0.05 -0.085">
        <inertial pos="-0.00781 0.01114 0.02661" mass="0.06981" fullinertia="2.3407e-05 4.76355e-05 4.97021e-05 -1.07922e-06 -1.76003e-06 -2.76058e-06"/>
        <joint name="r_hip_yaw" class="hyp_half" axis="0 0.70710678118654757 0.70710678118654757" range="-1.14529 0.740718"/>
        <body name="r_hip" pos="0 0 0">
          <inertial pos="-0.01549 -0.00029 -0.00515" mass="0.14053" fullinertia="2.38445e-05 6.08246e-05 5.43691e-05 6.53605e-07 7.12893e-06 2.14072e-07"/>
          <joint name="r_hip_roll" class="leg_201" axis="1 0 0" range="-0.79046 0.379435"/>
          <geom type="cylinder" size="0.02 0.025" zaxis="1 0 0" contype="0" conaffinity="0"/>
          <body name="r_thigh" pos="0 0 0">
            <inertial pos="0.00138 -0.00221 -0.05373" mass="0.38968" fullinertia="0.000509844 0.000465358 0.000301098 -2.11296e-06 5.64129e-05 7.91029e-06"/>
            <joint name="r_hip_pitch" class="leg_131" axis="0 1 0" range="-1.53589 0.48398"/>
            <geom type="capsule" fromto="0 0 -0.02 0 0 -0.08" size="0.03"/>
            <body name="r_tibia" pos="0 0 -0.1">
              <inertial pos="0.00453 -0.00225 -0.04936" mass="0.30142" fullinertia="0.000446171 0.000388084 0.000185516 -3.70584e-06 -3.09008e-05 -6.01953e-06"/>
              <joint name="r_knee" class="leg_131" axis="0 1 0" range="-0.0923279 2.11255"/>
              <geom type="capsule" fromto="0.005 0 -0.02 0.005 0 -0.08" size="0.028"/>
              <body name="r_ankle" pos="0 0 -0.1029">
                <inertial pos="0.00045 -0.00029 0.00685" mass="0.13416" fullinertia="3.22034e-05 6.7943e-05 5.48269e-05 8.83212e-09 4.27549e-06 -2.84849e-07"/>
                <joint name="r_ankle_pitch" class="leg_131" axis="0 1 0" range="-1.18944 0.922581"/>
                <geom type="cylinder" size="0.018 0.02" zaxis="0 1 0" contype="0" conaffinity="0"/>
                <body name="r_foot" pos="0 0 0">
                  <inertial pos="0.02542 -0.0033 -0.03239" mass="0.17184" fullinertia="8.72911e-05 0.000353024 0.000412846 -8.71925e-06 -2.10563e-06 -3.73459e-07"/>
                  <joint name="r_ankle_roll" class="leg_201" axis="1 0 0" range="-0.768992 0.397761"/>
                  <geom name="r_foot_collision" class="foot" pos="0.033 -0.005 -0.03519" size="0.081 0.043 0.01"/>
                  <geom name="r_sole_visual" class="sole_visual" pos="0.033 -0.005 -0.03919" size="0.081 0.043 0.006"/>
                  <geom name="r_foot_shell" type="box" contype="0" conaffinity="0" group="2" pos="0.02 -0.004 -0.025" size="0.05 0.035 0.014" rgba="0.9 0.9 0.92 1"/>
                  <site name="r_sole" pos="0 0 -0.04519" size="0.005"/>
                  <site name="r_fsr_fl" class="fsr" pos="0.07025 0.0211 -0.04519"/>
                  <site name="r_fsr_fr" class="fsr" pos="0.07025 -0.0299 -0.04519"/>
                  <site name="r_fsr_rl" class="fsr" pos="-0.02995 0.0211 -0.04519"/>
                  <site name="r_fsr_rr" class="fsr" pos="-0.02995 -0.0299 -0.04519"/>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
  <!-- Nao HipYawPitch: one motor, both joints: l_hip_yaw == r_hip_yaw -->
  <equality>
    <joint name="hip_yaw_coupling" joint1="l_hip_yaw" joint2="r_hip_yaw" polycoef="0 1 0 0 0" solref="0.002 1"/>
  </equality>
  <actuator>
    <position name="head_yaw" joint="head_yaw" class="arm_150"/>
    <position name="head_pitch" joint="head_pitch" class="arm_173"/>
    <position name="l_shoulder_pitch" joint="l_shoulder_pitch" class="arm_150" kp="8.30625" kv="0.160741" forcerange="-1.329 1.329"/>
    <position name="l_shoulder_roll" joint="l_shoulder_roll" class="arm_173" kp="11.1469" kv="0.247913" forcerange="-1.7835 1.7835"/>
    <position name="l_elbow_yaw" joint="l_elbow_yaw" class="arm_150"/>
    <position name="l_elbow_roll" joint="l_elbow_roll" class="arm_173"/>
    <position name="l_wrist_yaw" joint="l_wrist_yaw" class="wrist"/>
    <position name="r_shoulder_pitch" joint="r_shoulder_pitch" class="arm_150" kp="8.30625" kv="0.160741" forcerange="-1.329 1.329"/>
    <position name="r_shoulder_roll" joint="r_shoulder_roll" class="arm_173" kp="11.1469" kv="0.247913" forcerange="-1.7835 1.7835"/>
    <position name="r_elbow_yaw" joint="r_elbow_yaw" class="arm_150"/>
    <position name="r_elbow_roll" joint="r_elbow_roll" class="arm_173"/>
    <position name="r_wrist_yaw" joint="r_wrist_yaw" class="wrist"/>
    <position name="l_hip_yaw" joint="l_hip_yaw" class="hyp_half"/>
    <position name="l_hip_roll" joint="l_hip_roll" class="leg_201"/>
    <position name="l_hip_pitch" joint="l_hip_pitch" class="leg_131"/>
    <position name="l_knee" joint="l_knee" class="leg_131"/>
    <position name="l_ankle_pitch" joint="l_ankle_pitch" class="leg_131"/>
    <position name="l_ankle_roll" joint="l_ankle_roll" class="leg_201"/>
    <position name="r_hip_yaw" joint="r_hip_yaw" class="hyp_half"/>
    <position name="r_hip_roll" joint="r_hip_roll" class="leg_201"/>
    <position name="r_hip_pitch" joint="r_hip_pitch" class="leg_131"/>
    <position name="r_knee" joint="r_knee" class="leg_131"/>
    <position name="r_ankle_pitch" joint="r_ankle_pitch" class="leg_131"/>
    <position name="r_ankle_roll" joint="r_ankle_roll" class="leg_201"/>
  </actuator>
  <sensor>
    <contact name="l_sole_load" geom1="l_foot_collision" data="found force pos normal" reduce="maxforce" num="16"/>
    <contact name="r_sole_load" geom1="r_foot_collision" data="found force pos normal" reduce="maxforce" num="16"/>
    <accelerometer name="imu_acc" site="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <jointpos name="head_yaw_pos" joint="head_yaw"/>
    <jointpos name="head_pitch_pos" joint="head_pitch"/>
    <jointpos name="l_shoulder_pitch_pos" joint="l_shoulder_pitch"/>
    <jointpos name="l_shoulder_roll_pos" joint="l_shoulder_roll"/>
    <jointpos name="l_elbow_yaw_pos" joint="l_elbow_yaw"/>
    <jointpos name="l_elbow_roll_pos" joint="l_elbow_roll"/>
    <jointpos name="l_wrist_yaw_pos" joint="l_wrist_yaw"/>
    <jointpos name="r_shoulder_pitch_pos" joint="r_shoulder_pitch"/>
    <jointpos name="r_shoulder_roll_pos" joint="r_shoulder_roll"/>
    <jointpos name="r_elbow_yaw_pos" joint="r_elbow_yaw"/>
    <jointpos name="r_elbow_roll_pos" joint="r_elbow_roll"/>
    <jointpos name="r_wrist_yaw_pos" joint="r_wrist_yaw"/>
    <jointpos name="l_hip_yaw_pos" joint="l_hip_yaw"/>
    <jointpos name="l_hip_roll_pos" joint="l_hip_roll"/>
    <jointpos name="l_hip_pitch_pos" joint="l_hip_pitch"/>
    <jointpos name="l_knee_pos" joint="l_knee"/>
    <jointpos name="l_ankle_pitch_pos" joint="l_ankle_pitch"/>
    <jointpos name="l_ankle_roll_pos" joint="l_ankle_roll"/>
    <jointpos name="r_hip_yaw_pos" joint="r_hip_yaw"/>
    <jointpos name="r_hip_roll_pos" joint="r_hip_roll"/>
    <jointpos name="r_hip_pitch_pos" joint="r_hip_pitch"/>
    <jointpos name="r_knee_pos" joint="r_knee"/>
    <jointpos name="r_ankle_pitch_pos" joint="r_ankle_pitch"/>
    <jointpos name="r_ankle_roll_pos" joint="r_ankle_roll"/>
  </sensor>
  <!-- home: walking posture, hip 230.0 mm above the ground, CoM over the FSR centre -->
  <keyframe>
    <key name="home" qpos="0.01130049887 0 0.315 1 0 0 0 0 0 1.45 0.15 -1.2 -0.45 0 1.45 -0.15 1.2 0.45 0 0 0 -0.3667160938 0.8427605852 -0.4760444914 0 0 0 -0.3667160938 0.8427605852 -0.4760444914 0"
         ctrl="0 0 1.45 0.15 -1.2 -0.45 0 1.45 -0.15 1.2 0.45 0 0 0 -0.3667160938 0.8427605852 -0.4760444914 0 0 0 -0.3667160938 0.8427605852 -0.4760444914 0"/>
  </keyframe>
</mujoco>
