<!--
  Lola, the TUM humanoid (Hildebrandt et al. 2016), as one MJCF for MuJoCo and pinocchio.

  Sources: ../shared/notes/lola-robot.md (joint order and measured ranges are [known];
  dimensions and masses are [estimate], a scaled 1.8 m person). The design numbers and their
  reasoning (masses, reflected inertias, servo gains, contact softness) are in README.md beside
  this file; robot/model.py reads the constants the code needs from this file, never from
  copies of them.

  Frames: world x forward, y left, z up. With all joint angles zero the legs are straight and
  parallel, the arms hang, the soles are flat; the root body `torso` (the upper body, as in the
  robot's own model) has its origin at the pelvis joints, 1.015 m above the soles.

  Joints, in the robot's own order (qpos 7.., qvel 6..), ranges in degrees as measured (2011),
  and the sign of every joint (axes chosen so that the ranges apply as they stand on both sides):
    0  pelvis_rotation          +z   +: pelvis (and legs) turn left relative to the upper body
    1  pelvis_adduction         +x   +: pelvis tilts with its left side up
    2  right_hip_rotation       +z   +: right leg turns inward (toes toward the midline)
    3  right_hip_adduction      +x   +: right leg moves toward the midline
    4  right_hip_flexion        -y   +: right thigh forward
    5  right_knee               +y   +: knee bends (shank backward)
    6  right_ankle_adduction    +x   +: foot rotates with its sole toward the midline (inversion)
    7  right_ankle_flexion      -y   +: toes up (dorsiflexion)
    8  right_toe                -y   +: toe segment up relative to the foot
    9-15 left_...               the same with mirrored rotation/adduction axes (-z, -x),
                                so that + means inward / toward the midline on both sides
    16 right_shoulder_flexion   -y   +: arm forward
    17 right_shoulder_adduction +x   +: arm toward the body (abduction is negative, to -120)
    18 right_elbow              -y   +: elbow bends (forearm forward)
    19-21 left_...              the same with the mirrored adduction axis (-x)
    22 head_pan                 +z   +: look left
    23 head_tilt                -y   +: look up (the large range, to -51, looks down)
-->
<mujoco model="lola">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.0005" integrator="implicitfast" cone="elliptic" impratio="1"/>

  <default>
    <default class="lola">
      <joint type="hinge" damping="0.5" frictionloss="0.2"/>
      <position inheritrange="1" timeconst="0.004"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0" material="shell"/>
        <default class="visual_dark">
          <geom material="dark"/>
        </default>
      </default>
      <default class="collision">
        <geom group="3" density="0" condim="3" friction="0.8 0.005 0.0001"
              solref="0.01 1" solimp="0.9 0.95 0.001" rgba="0.3 0.5 0.9 0.35"/>
        <default class="sole">
          <geom type="box" condim="4" friction="1.0 0.05 0.0001" solref="0.015 1"
                solimp="0.9 0.95 0.001" priority="1"/>
        </default>
      </default>
      <!-- Joint groups: armature = reflected motor inertia J_r [kg m^2]; actuator gains
           kp = J_r * w^2, kv = 2 * zeta * J_r * w with w = 2 pi f_servo, zeta = 1
           (numbers and reasoning in README.md beside this file). -->
      <default class="hip_rotation">
        <joint armature="0.30"/>
        <position kp="1705.5" kv="45.239" forcerange="-120 120"/>
      </default>
      <default class="hip_adduction">
        <joint armature="0.80"/>
        <position kp="4547.9" kv="120.637" forcerange="-250 250"/>
      </default>
      <default class="hip_flexion">
        <joint armature="0.80"/>
        <position kp="4547.9" kv="120.637" forcerange="-250 250"/>
      </default>
      <default class="knee">
        <joint armature="1.20"/>
        <position kp="6821.9" kv="180.956" forcerange="-300 300"/>
      </default>
      <default class="ankle">
        <joint armature="0.60"/>
        <position kp="3410.9" kv="90.478" forcerange="-200 200"/>
      </default>
      <default class="toe">
        <joint armature="0.10"/>
        <position kp="568.5" kv="15.080" forcerange="-60 60"/>
      </default>
      <default class="pelvis">
        <joint armature="0.60"/>
        <position kp="3410.9" kv="90.478" forcerange="-200 200"/>
      </default>
      <default class="arm">
        <joint armature="0.10"/>
        <position kp="394.8" kv="12.566" forcerange="-60 60"/>
      </default>
      <default class="head">
        <joint armature="0.02"/>
        <position kp="79.0" kv="2.513" forcerange="-10 10"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="shell" rgba="0.82 0.84 0.88 1"/>
    <material name="dark" rgba="0.18 0.2 0.24 1"/>
    <material name="sole_mat" rgba="0.1 0.1 0.1 1"/>
  </asset>

  <worldbody>
    <body name="torso" pos="0 0 1.015" childclass="lola">
      <freejoint name="root"/>
      <inertial pos="0 0 0.22" mass="23.0" diaginertia="0.786 0.599 0.426"/>
      <site name="imu" pos="0 0 0.25" size="0.01"/>
      <camera name="track" mode="trackcom" pos="1.9 -2.7 0.35"
              xyaxes="0.8178 0.5755 0 -0.0607 0.0862 0.9944"/>
      <geom name="torso" class="collision" type="capsule" fromto="0 0 0.10 0 0 0.36" size="0.15"/>
      <geom name="shoulders" class="collision" type="capsule" fromto="0 -0.13 0.40 0 0.13 0.40" size="0.08"/>
      <geom class="visual" type="box" pos="0 0 0.24" size="0.12 0.15 0.2"/>
      <geom class="visual_dark" type="capsule" fromto="0 -0.14 0.40 0 0.14 0.40" size="0.07"/>

      <body name="pelvis_rotation_link" pos="0 0 0">
        <joint name="pelvis_rotation" class="pelvis" axis="0 0 1" range="-19.4 19.4"/>
        <inertial pos="0 0 -0.02" mass="1.0" diaginertia="0.004 0.004 0.004"/>
        <body name="pelvis" pos="0 0 0">
          <joint name="pelvis_adduction" class="pelvis" axis="1 0 0" range="-15.1 14.7"/>
          <inertial pos="0 0 -0.05" mass="5.0" diaginertia="0.0435 0.0154 0.0469"/>
          <geom name="pelvis" class="collision" type="capsule" fromto="0 -0.08 -0.06 0 0.08 -0.06" size="0.085"/>
          <geom class="visual_dark" type="box" pos="0 0 -0.05" size="0.08 0.13 0.06"/>

          <!-- right leg -->
          <body name="right_hip_rotation_link" pos="0 -0.095 -0.09">
            <joint name="right_hip_rotation" class="hip_rotation" axis="0 0 1" range="-26.1 24.7"/>
            <inertial pos="0 0 0" mass="1.0" diaginertia="0.002 0.002 0.002"/>
            <body name="right_hip_adduction_link">
              <joint name="right_hip_adduction" class="hip_adduction" axis="1 0 0" range="-34.5 40.4"/>
              <inertial pos="0 0 0" mass="1.0" diaginertia="0.002 0.002 0.002"/>
              <body name="right_thigh">
                <joint name="right_hip_flexion" class="hip_flexion" axis="0 -1 0" range="-44.9 92.0"/>
                <inertial pos="0 0 -0.15" mass="6.0" diaginertia="0.0956 0.0956 0.0147"/>
                <geom name="right_thigh" class="collision" type="capsule" fromto="0 0 -0.06 0 0 -0.37" size="0.065"/>
                <geom class="visual" type="capsule" fromto="0 0 -0.03 0 0 -0.39" size="0.062"/>
                <body name="right_shank" pos="0 0 -0.42">
                  <joint name="right_knee" class="knee" axis="0 1 0" range="-4.5 120.0"/>
                  <inertial pos="0 0 -0.17" mass="2.5" diaginertia="0.0383 0.0383 0.003"/>
                  <geom name="right_shank" class="collision" type="capsule" fromto="0 0 -0.05 0 0 -0.36" size="0.05"/>
                  <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.38" size="0.048"/>
                  <geom class="visual_dark" type="sphere" size="0.055"/>
                  <body name="right_ankle_link" pos="0 0 -0.42">
                    <joint name="right_ankle_adduction" class="ankle" axis="1 0 0" range="-23.5 23.9"/>
                    <inertial pos="0 0 0" mass="0.4" diaginertia="0.0005 0.0005 0.0005"/>
                    <body name="right_foot">
                      <joint name="right_ankle_flexion" class="ankle" axis="0 -1 0" range="-43.8 49.0"/>
                      <inertial pos="0.03 0 -0.06" mass="1.2" diaginertia="0.00169 0.00386 0.00505"/>
                      <site name="right_ankle_ft" pos="0 0 0" size="0.01"/>
                      <site name="right_sole" pos="0 0 -0.085" size="0.01"/>
                      <geom name="right_ankle" class="collision" type="capsule" fromto="-0.03 0 -0.035 0.05 0 -0.035" size="0.035"/>
                      <geom name="right_foot" class="sole" pos="0.015 0 -0.07" size="0.095 0.06 0.015"/>
                      <geom class="visual_dark" type="box" pos="0.015 0 -0.07" size="0.095 0.06 0.015"/>
                      <geom class="visual" type="capsule" fromto="-0.03 0 -0.035 0.05 0 -0.035" size="0.033"/>
                      <body name="right_toe" pos="0.11 0 -0.07">
                        <joint name="right_toe" class="toe" axis="0 -1 0" range="-14.3 49.5"/>
                        <inertial pos="0.035 0 0" mass="0.3" diaginertia="0.0004 0.0002 0.0005"/>
                        <geom name="right_toe" class="sole" pos="0.035 0 0" size="0.035 0.06 0.015"/>
                        <geom class="visual_dark" type="box" pos="0.035 0 0" size="0.035 0.06 0.015"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>

          <!-- left leg: rotation and adduction axes mirrored -->
          <body name="left_hip_rotation_link" pos="0 0.095 -0.09">
            <joint name="left_hip_rotation" class="hip_rotation" axis="0 0 -1" range="-24.3 25.7"/>
            <inertial pos="0 0 0" mass="1.0" diaginertia="0.002 0.002 0.002"/>
            <body name="left_hip_adduction_link">
              <joint name="left_hip_adduction" class="hip_adduction" axis="-1 0 0" range="-31.3 38.1"/>
              <inertial pos="0 0 0" mass="1.0" diaginertia="0.002 0.002 0.002"/>
              <body name="left_thigh">
                <joint name="left_hip_flexion" class="hip_flexion" axis="0 -1 0" range="-44.0 91.3"/>
                <inertial pos="0 0 -0.15" mass="6.0" diaginertia="0.0956 0.0956 0.0147"/>
                <geom name="left_thigh" class="collision" type="capsule" fromto="0 0 -0.06 0 0 -0.37" size="0.065"/>
                <geom class="visual" type="capsule" fromto="0 0 -0.03 0 0 -0.39" size="0.062"/>
                <body name="left_shank" pos="0 0 -0.42">
                  <joint name="left_knee" class="knee" axis="0 1 0" range="-4.4 119.5"/>
                  <inertial pos="0 0 -0.17" mass="2.5" diaginertia="0.0383 0.0383 0.003"/>
                  <geom name="left_shank" class="collision" type="capsule" fromto="0 0 -0.05 0 0 -0.36" size="0.05"/>
                  <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.38" size="0.048"/>
                  <geom class="visual_dark" type="sphere" size="0.055"/>
                  <body name="left_ankle_link" pos="0 0 -0.42">
                    <joint name="left_ankle_adduction" class="ankle" axis="-1 0 0" range="-23.0 24.5"/>
                    <inertial pos="0 0 0" mass="0.4" diaginertia="0.0005 0.0005 0.0005"/>
                    <body name="left_foot">
                      <joint name="left_ankle_flexion" class="ankle" axis="0 -1 0" range="-44.0 48.0"/>
                      <inertial pos="0.03 0 -0.06" mass="1.2" diaginertia="0.00169 0.00386 0.00505"/>
                      <site name="left_ankle_ft" pos="0 0 0" size="0.01"/>
                      <site name="left_sole" pos="0 0 -0.085" size="0.01"/>
                      <geom name="left_ankle" class="collision" type="capsule" fromto="-0.03 0 -0.035 0.05 0 -0.035" size="0.035"/>
                      <geom name="left_foot" class="sole" pos="0.015 0 -0.07" size="0.095 0.06 0.015"/>
                      <geom class="visual_dark" type="box" pos="0.015 0 -0.07" size="0.095 0.06 0.015"/>
                      <geom class="visual" type="capsule" fromto="-0.03 0 -0.035 0.05 0 -0.035" size="0.033"/>
                      <body name="left_toe" pos="0.11 0 -0.07">
                        <joint name="left_toe" class="toe" axis="0 -1 0" range="-15.8 48.8"/>
                        <inertial pos="0.035 0 0" mass="0.3" diaginertia="0.0004 0.0002 0.0005"/>
                        <geom name="left_toe" class="sole" pos="0.035 0 0" size="0.035 0.06 0.015"/>
                        <geom class="visual_dark" type="box" pos="0.035 0 0" size="0.035 0.06 0.015"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>

      <!-- right arm -->
      <body name="right_shoulder_link" pos="0 -0.23 0.43">
        <joint name="right_shoulder_flexion" class="arm" axis="0 -1 0" range="-60 170"/>
        <inertial pos="0 0 0" mass="0.5" diaginertia="0.0005 0.0005 0.0005"/>
        <body name="right_upper_arm">
          <joint name="right_shoulder_adduction" class="arm" axis="1 0 0" range="-120 1.5"/>
          <inertial pos="0 0 -0.13" mass="1.5" diaginertia="0.011 0.011 0.0015"/>
          <geom name="right_upper_arm" class="collision" type="capsule" fromto="0 0 -0.03 0 0 -0.26" size="0.045"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.27" size="0.043"/>
          <body name="right_forearm" pos="0 0 -0.29">
            <joint name="right_elbow" class="arm" axis="0 -1 0" range="-5 120"/>
            <inertial pos="0 0 -0.13" mass="1.0" diaginertia="0.0065 0.0065 0.0008"/>
            <geom name="right_forearm" class="collision" type="capsule" fromto="0 0 -0.03 0 0 -0.26" size="0.04"/>
            <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.26" size="0.038"/>
          </body>
        </body>
      </body>

      <!-- left arm: adduction axis mirrored -->
      <body name="left_shoulder_link" pos="0 0.23 0.43">
        <joint name="left_shoulder_flexion" class="arm" axis="0 -1 0" range="-60 170"/>
        <inertial pos="0 0 0" mass="0.5" diaginertia="0.0005 0.0005 0.0005"/>
        <body name="left_upper_arm">
          <joint name="left_shoulder_adduction" class="arm" axis="-1 0 0" range="-120 1.5"/>
          <inertial pos="0 0 -0.13" mass="1.5" diaginertia="0.011 0.011 0.0015"/>
          <geom name="left_upper_arm" class="collision" type="capsule" fromto="0 0 -0.03 0 0 -0.26" size="0.045"/>
          <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.27" size="0.043"/>
          <body name="left_forearm" pos="0 0 -0.29">
            <joint name="left_elbow" class="arm" axis="0 -1 0" range="-5 120"/>
            <inertial pos="0 0 -0.13" mass="1.0" diaginertia="0.0065 0.0065 0.0008"/>
            <geom name="left_forearm" class="collision" type="capsule" fromto="0 0 -0.03 0 0 -0.26" size="0.04"/>
            <geom class="visual" type="capsule" fromto="0 0 0 0 0 -0.26" size="0.038"/>
          </body>
        </body>
      </body>

      <!-- head: pan/tilt unit carrying the RGB-D camera (Asus Xtion PRO LIVE) -->
      <body name="head_pan_link" pos="0 0 0.50">
        <joint name="head_pan" class="head" axis="0 0 1" range="-113 113"/>
        <inertial pos="0 0 0.03" mass="0.5" diaginertia="0.0005 0.0005 0.0005"/>
        <body name="head" pos="0 0 0.08">
          <joint name="head_tilt" class="head" axis="0 -1 0" range="-51 11"/>
          <inertial pos="0.02 0 0.09" mass="1.5" diaginertia="0.007 0.007 0.007"/>
          <geom name="head" class="collision" type="sphere" pos="0.02 0 0.09" size="0.11"/>
          <geom class="visual" type="sphere" pos="0.02 0 0.09" size="0.105"/>
          <geom class="visual_dark" type="box" pos="0.11 0 0.10" size="0.025 0.09 0.02"/>
          <!-- Xtion: 640 x 480, about 58 x 45 degrees; MuJoCo takes the vertical field of view
               and the aspect ratio of the rendered image. Looks along the head's +x. -->
          <camera name="head_camera" pos="0.13 0 0.10" fovy="45" xyaxes="0 -1 0 0 0 1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <actuator>
    <position name="pelvis_rotation" joint="pelvis_rotation" class="pelvis"/>
    <position name="pelvis_adduction" joint="pelvis_adduction" class="pelvis"/>
    <position name="right_hip_rotation" joint="right_hip_rotation" class="hip_rotation"/>
    <position name="right_hip_adduction" joint="right_hip_adduction" class="hip_adduction"/>
    <position name="right_hip_flexion" joint="right_hip_flexion" class="hip_flexion"/>
    <position name="right_knee" joint="right_knee" class="knee"/>
    <position name="right_ankle_adduction" joint="right_ankle_adduction" class="ankle"/>
    <position name="right_ankle_flexion" joint="right_ankle_flexion" class="ankle"/>
    <position name="right_toe" joint="right_toe" class="toe"/>
    <position name="left_hip_rotation" joint="left_hip_rotation" class="hip_rotation"/>
    <position name="left_hip_adduction" joint="left_hip_adduction" class="hip_adduction"/>
    <position name="left_hip_flexion" joint="left_hip_flexion" class="hip_flexion"/>
    <position name="left_knee" joint="left_knee" class="knee"/>
    <position name="left_ankle_adduction" joint="left_ankle_adduction" class="ankle"/>
    <position name="left_ankle_flexion" joint="left_ankle_flexion" class="ankle"/>
    <position name="left_toe" joint="left_toe" class="toe"/>
    <position name="right_shoulder_flexion" joint="right_shoulder_flexion" class="arm"/>
    <position name="right_shoulder_adduction" joint="right_shoulder_adduction" class="arm"/>
    <position name="right_elbow" joint="right_elbow" class="arm"/>
    <position name="left_shoulder_flexion" joint="left_shoulder_flexion" class="arm"/>
    <position name="left_shoulder_adduction" joint="left_shoulder_adduction" class="arm"/>
    <position name="left_elbow" joint="left_elbow" class="arm"/>
    <position name="head_pan" joint="head_pan" class="head"/>
    <position name="head_tilt" joint="head_tilt" class="head"/>
  </actuator>

  <contact>
    <!-- Bodies joined through a joint group without collision geometry of its own
         (hip: three joints, ankle: two, shoulder: two, pelvis: two) count as adjacent. -->
    <exclude body1="pelvis" body2="right_thigh"/>
    <exclude body1="pelvis" body2="left_thigh"/>
    <exclude body1="torso" body2="pelvis"/>
    <exclude body1="right_shank" body2="right_foot"/>
    <exclude body1="left_shank" body2="left_foot"/>
    <exclude body1="torso" body2="right_upper_arm"/>
    <exclude body1="torso" body2="left_upper_arm"/>
    <exclude body1="torso" body2="head"/>
  </contact>

  <sensor>
    <force name="right_ankle_force" site="right_ankle_ft"/>
    <torque name="right_ankle_torque" site="right_ankle_ft"/>
    <force name="left_ankle_force" site="left_ankle_ft"/>
    <torque name="left_ankle_torque" site="left_ankle_ft"/>
    <framequat name="imu_orientation" objtype="site" objname="imu"/>
    <gyro name="imu_gyro" site="imu"/>
    <accelerometer name="imu_accel" site="imu"/>
  </sensor>

  <keyframe>
    <key name="home"
         qpos="0 0 0.910948662 1 0 0 0 0 0 0 0 0.523889117 1.00522225 0 0.48133313 0 0 0 0.523889117 1.00522225 0 0.48133313 0 0 -0.104719755 0.34906585 0 -0.104719755 0.34906585 0 0"
         ctrl="0 0 0 0 0.523889117 1.00522225 0 0.48133313 0 0 0 0.523889117 1.00522225 0 0.48133313 0 0 -0.104719755 0.34906585 0 -0.104719755 0.34906585 0 0"
         act="0 0 0 0 0.523889117 1.00522225 0 0.48133313 0 0 0 0.523889117 1.00522225 0 0.48133313 0 0 -0.104719755 0.34906585 0 -0.104719755 0.34906585 0 0"/>
  </keyframe>
</mujoco>
