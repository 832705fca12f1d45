<!-- HITF-Sim 6-DoF arm with a two-finger parallel gripper.
     Layout: pan (z) - shoulder (x) - elbow (x) - wrist pitch (x) - wrist roll (z) - wrist pitch 2 (x),
     then a palm with two fingers on slide joints coupled by an equality constraint; the gap
     between the finger pads is twice the finger joint position, 0 (closed) to 10 cm. Between the
     fingers a spring-loaded suction pad (a square cup) on a plunger (a slide joint pushed in by whatever the
     cup presses on) reaches 8 mm past the fingertips; an adhesion actuator is its vacuum, for
     objects too flat or too wide to pinch. A self-lit magenta sphere on the palm's side is the
     marker that camera-to-robot calibration observes.
     In the zero configuration the arm points straight up. Lengths: upper arm 0.53 m, forearm 0.48 m
     (long enough for top-down poses over the whole desk, its far corners included),
     wrist 0.06 + 0.06 m, palm to fingertip 0.13 m. Position actuators with force limits; joint
     limits via autolimits. Arm geoms collide with the desk and objects but not with each other
     (contype 2 / conaffinity 1). Included by scene files inside <mujoco>. -->
<mujoco>
  <default>
    <default class="arm">
      <joint damping="8" armature="0.05" frictionloss="0.1"/>
      <geom contype="2" conaffinity="1" condim="4" friction="1 0.005 0.0001" material="arm_grey" group="1"/>
      <position ctrllimited="true" forcelimited="true"/>
      <default class="arm_finger">
        <joint type="slide" damping="12" armature="0.01" frictionloss="0"/>
        <geom material="arm_dark" friction="1.5 0.01 0.0002" solref="0.01 1" solimp="0.95 0.99 0.001"/>
      </default>
    </default>
  </default>

  <asset>
    <material name="arm_grey" rgba="0.78 0.80 0.83 1" specular="0.6" shininess="0.6" reflectance="0.05"/>
    <material name="arm_blue" rgba="0.15 0.35 0.65 1" specular="0.5" shininess="0.5"/>
    <material name="arm_dark" rgba="0.12 0.12 0.14 1" specular="0.3" shininess="0.3"/>
    <material name="arm_marker" rgba="1 0 1 1" emission="1" specular="0" shininess="0"/>
    <material name="arm_suction" rgba="0.85 0.45 0.10 1" specular="0.2" shininess="0.2"/>
  </asset>

  <worldbody>
    <body name="arm/pedestal" pos="0 -0.47 0">
      <geom name="arm/pedestal" type="box" size="0.09 0.09 0.37" pos="0 0 0.37" material="arm_dark" contype="1" conaffinity="1"/>
      <body name="arm/base" pos="0 0 0.75" childclass="arm">
        <geom name="arm/base" type="cylinder" size="0.075 0.04" pos="0 0 0.04" material="arm_dark" mass="4"/>
        <body name="arm/shoulder" pos="0 0 0.08">
          <joint name="arm/j1_pan" axis="0 0 1" range="-170 170"/>
          <geom name="arm/shoulder" type="cylinder" size="0.06 0.05" pos="0 0 0.05" material="arm_blue" mass="3"/>
          <body name="arm/upper" pos="0 0 0.1">
            <joint name="arm/j2_shoulder" axis="1 0 0" range="-150 150"/>
            <geom name="arm/upper_joint" type="cylinder" size="0.055 0.06" euler="0 90 0" material="arm_blue" mass="1"/>
            <geom name="arm/upper" type="capsule" fromto="0 0 0.05 0 0 0.48" size="0.045" mass="3"/>
            <body name="arm/fore" pos="0 0 0.53">
              <joint name="arm/j3_elbow" axis="1 0 0" range="-165 165"/>
              <geom name="arm/elbow" type="cylinder" size="0.048 0.05" euler="0 90 0" material="arm_blue" mass="0.8"/>
              <geom name="arm/fore" type="capsule" fromto="0 0 0.05 0 0 0.44" size="0.038" mass="1.8"/>
              <body name="arm/wrist1" pos="0 0 0.48">
                <joint name="arm/j4_wrist_pitch" axis="1 0 0" range="-170 170"/>
                <geom name="arm/wrist1" type="cylinder" size="0.04 0.04" euler="0 90 0" material="arm_blue" mass="0.5"/>
                <body name="arm/wrist2" pos="0 0 0.06">
                  <joint name="arm/j5_wrist_roll" axis="0 0 1" range="-175 175"/>
                  <geom name="arm/wrist2" type="cylinder" size="0.035 0.03" pos="0 0 0.0" mass="0.4"/>
                  <body name="arm/wrist3" pos="0 0 0.06">
                    <joint name="arm/j6_wrist_pitch2" axis="1 0 0" range="-170 170"/>
                    <geom name="arm/wrist3" type="cylinder" size="0.035 0.03" euler="0 90 0" material="arm_blue" mass="0.3"/>
                    <body name="arm/palm" pos="0 0 0.05">
                      <geom name="arm/palm" type="box" size="0.055 0.025 0.02" material="arm_dark" mass="0.3"/>
                      <site name="arm/tcp" pos="0 0 0.11" size="0.008" group="4"/>
                      <geom name="arm/marker" type="sphere" size="0.012" pos="0 0.05 0" material="arm_marker" contype="0" conaffinity="0" mass="0.005"/>
                      <site name="arm/marker" pos="0 0.05 0" size="0.004" group="4"/>
                      <body name="arm/suction" pos="0 0 0.03">
                        <joint name="arm/suction" type="slide" axis="0 0 -1" range="0 0.08" stiffness="12" springref="0" damping="1" armature="0.005" frictionloss="0"/>
                        <geom name="arm/suction_rod" type="cylinder" size="0.005 0.04" pos="0 0 0.04" material="arm_dark" mass="0.01" contype="0" conaffinity="0"/>
                        <geom name="arm/suction_cup" type="box" size="0.014 0.014 0.004" pos="0 0 0.084" material="arm_suction" mass="0.01" friction="1.2 0.01 0.0002" condim="4" solref="0.008 1" solimp="0.95 0.99 0.001"/>
                      </body>
                      <body name="arm/finger_left" pos="0.003 0 0.02" childclass="arm_finger">
                        <joint name="arm/finger_left" axis="1 0 0" range="0 0.05"/>
                        <geom name="arm/finger_left" type="box" size="0.007 0.012 0.045" pos="0.004 0 0.045" mass="0.05"/>
                      </body>
                      <body name="arm/finger_right" pos="-0.003 0 0.02" childclass="arm_finger">
                        <joint name="arm/finger_right" axis="-1 0 0" range="0 0.05"/>
                        <geom name="arm/finger_right" type="box" size="0.007 0.012 0.045" pos="-0.004 0 0.045" mass="0.05"/>
                      </body>
                    </body>
                  </body>
                </body>
              </body>
            </body>
          </body>
        </body>
      </body>
    </body>
  </worldbody>

  <equality>
    <joint name="arm/finger_coupling" joint1="arm/finger_left" joint2="arm/finger_right" polycoef="0 1 0 0 0"/>
  </equality>

  <actuator>
    <position name="arm/j1_pan" class="arm" joint="arm/j1_pan" kp="1200" ctrlrange="-2.96 2.96" forcerange="-150 150"/>
    <position name="arm/j2_shoulder" class="arm" joint="arm/j2_shoulder" kp="2500" ctrlrange="-2.61 2.61" forcerange="-150 150"/>
    <position name="arm/j3_elbow" class="arm" joint="arm/j3_elbow" kp="1800" ctrlrange="-2.87 2.87" forcerange="-100 100"/>
    <position name="arm/j4_wrist_pitch" class="arm" joint="arm/j4_wrist_pitch" kp="500" ctrlrange="-2.96 2.96" forcerange="-28 28"/>
    <position name="arm/j5_wrist_roll" class="arm" joint="arm/j5_wrist_roll" kp="300" ctrlrange="-3.05 3.05" forcerange="-28 28"/>
    <position name="arm/j6_wrist_pitch2" class="arm" joint="arm/j6_wrist_pitch2" kp="300" ctrlrange="-2.96 2.96" forcerange="-28 28"/>
    <position name="arm/gripper" class="arm" joint="arm/finger_left" kp="2000" ctrlrange="0 0.05" forcerange="-20 20"/>
    <adhesion name="arm/suction" body="arm/suction" ctrlrange="0 1" gain="12"/>
  </actuator>
</mujoco>
