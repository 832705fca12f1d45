<!-- HITF-Sim default desk scene: a 1.0 x 0.7 m desk (top at z = 0.75 m), the 6-DoF arm behind its
     far edge (y < 0), a seated user on the near side (y > 0) facing the robot, three cameras and two
     scene lights. Objects are added by the world builder at the hitf:objects marker (their
     materials at hitf:assets). World frame: z up, metres; the desk centre is at the origin in x, y. -->
<mujoco model="desk_default">
  <compiler angle="degree" autolimits="true"/>
  <option timestep="0.004" gravity="0 0 -9.81" cone="elliptic" tolerance="1e-6"/>
  <size nconmax="300" njmax="600"/>
  <visual>
    <global offwidth="640" offheight="480" fovy="45"/>
    <quality offsamples="0" shadowsize="1024"/>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.35 0.35 0.35" specular="0.1 0.1 0.1"/>
    <map znear="0.01" zfar="50"/>
  </visual>

  <include file="arm6.xml"/>

  <asset>
    <texture name="sky" type="skybox" builtin="gradient" rgb1="0.85 0.88 0.92" rgb2="0.55 0.58 0.62" width="64" height="64"/>
    <texture name="floor_tex" type="2d" builtin="checker" rgb1="0.42 0.40 0.38" rgb2="0.36 0.34 0.32" width="256" height="256"/>
    <material name="floor" texture="floor_tex" texrepeat="8 8"/>
    <texture name="wood_tex" type="2d" builtin="gradient" rgb1="0.72 0.55 0.36" rgb2="0.62 0.45 0.28" width="256" height="256"/>
    <material name="desk_wood" texture="wood_tex" texrepeat="1 1" specular="0.25" shininess="0.3"/>
    <material name="desk_leg" rgba="0.25 0.22 0.20 1" specular="0.4"/>
    <material name="wall" rgba="0.86 0.85 0.80 1" specular="0.05"/>
    <material name="chair" rgba="0.20 0.22 0.28 1" specular="0.2"/>
    <material name="shirt" rgba="0.30 0.45 0.60 1" specular="0.1"/>
    <material name="skin" rgba="0.87 0.72 0.60 1" specular="0.1" shininess="0.2"/>
    <material name="hair" rgba="0.20 0.12 0.06 1" specular="0.05"/>
    <!-- the face texture is painted per user at run time (World::SetFaceAppearance) -->
    <texture name="user_face" type="2d" builtin="flat" rgb1="0.87 0.72 0.60" width="256" height="256"/>
    <material name="user_face" texture="user_face" specular="0.1" shininess="0.2"/>
    <material name="user_cup" rgba="0.92 0.92 0.90 1" specular="0.3"/>
    <!-- hitf:assets -->
  </asset>

  <worldbody>
    <light name="ceiling" pos="0 0.1 2.6" dir="0 0 -1" directional="false" castshadow="false"
           diffuse="0.75 0.75 0.72" specular="0.3 0.3 0.3" ambient="0.1 0.1 0.1" attenuation="1 0 0" cutoff="70" exponent="2"/>
    <light name="window" pos="-2.0 0.8 2.2" dir="0.7 -0.25 -0.65" directional="true" castshadow="false"
           diffuse="0.35 0.35 0.38" specular="0.1 0.1 0.1" ambient="0.05 0.05 0.05"/>

    <geom name="floor" type="plane" size="4 4 0.1" material="floor"/>
    <geom name="wall_back" type="box" size="3 0.02 1.5" pos="0 2.2 1.5" material="wall" contype="0" conaffinity="0"/>

    <body name="desk" pos="0 0 0">
      <geom name="desk_top" type="box" size="0.5 0.35 0.015" pos="0 0 0.735" material="desk_wood" friction="0.8 0.005 0.0001"/>
      <geom name="desk_leg_1" type="box" size="0.025 0.025 0.36" pos="0.46 0.31 0.36" material="desk_leg"/>
      <geom name="desk_leg_2" type="box" size="0.025 0.025 0.36" pos="-0.46 0.31 0.36" material="desk_leg"/>
      <geom name="desk_leg_3" type="box" size="0.025 0.025 0.36" pos="0.46 -0.31 0.36" material="desk_leg"/>
      <geom name="desk_leg_4" type="box" size="0.025 0.025 0.36" pos="-0.46 -0.31 0.36" material="desk_leg"/>
    </body>

    <body name="chair" pos="0 0.78 0">
      <geom name="chair_seat" type="box" size="0.22 0.2 0.03" pos="0 0.05 0.46" material="chair" contype="0" conaffinity="0"/>
      <geom name="chair_back" type="box" size="0.22 0.025 0.25" pos="0 0.26 0.75" material="chair" contype="0" conaffinity="0"/>
      <geom name="chair_post" type="cylinder" size="0.03 0.21" pos="0 0.05 0.22" material="desk_leg" contype="0" conaffinity="0"/>
    </body>

    <!-- the seated user: a mocap body moved in or out of the seat (World::SetUserPresent) -->
    <body name="user" mocap="true" pos="0 0.78 0">
      <geom name="user_torso" type="box" size="0.17 0.1 0.24" pos="0 0.08 0.78" material="shirt" contype="0" conaffinity="0"/>
      <geom name="user_arm_l" type="capsule" fromto="0.2 0.06 0.98 0.22 -0.12 0.80" size="0.04" material="shirt" contype="0" conaffinity="0"/>
      <geom name="user_arm_r" type="capsule" fromto="-0.2 0.06 0.98 -0.22 -0.12 0.80" size="0.04" material="shirt" contype="0" conaffinity="0"/>
      <geom name="user_neck" type="cylinder" size="0.045 0.05" pos="0 0.06 1.06" material="skin" contype="0" conaffinity="0"/>
    </body>
    <!-- the user's head: a mocap body of its own, at the head's centre, so that it turns and nods
         (World::SetFaceConditions); World::SetUserPresent moves it with the body -->
    <body name="user_head" mocap="true" pos="0 0.84 1.2">
      <!-- the head is one ellipsoid with the face painted on it: its local z axis points at the robot
           (-y) and MuJoCo projects 2-D textures along local z, so face, skull and hair turn and nod as
           one surface; the hair cap sits on the skull's crown -->
      <geom name="user_face" type="ellipsoid" size="0.08 0.105 0.09" euler="90 0 0" material="user_face" contype="0" conaffinity="0"/>
      <geom name="user_hair" type="ellipsoid" size="0.085 0.095 0.055" pos="0 0.02 0.07" material="hair" contype="0" conaffinity="0"/>
    </body>

    <!-- what may pass in front of the face: the user's hand and a raised cup, parked out of every
         camera's view until World::SetFaceConditions raises one -->
    <body name="user_hand" mocap="true" pos="3 3.3 0">
      <geom name="user_hand" type="capsule" fromto="-0.05 0 0 0.05 0 0" size="0.04" material="skin" contype="0" conaffinity="0"/>
    </body>
    <body name="user_cup" mocap="true" pos="3 3.6 0">
      <geom name="user_cup" type="cylinder" size="0.042 0.055" material="user_cup" contype="0" conaffinity="0"/>
    </body>

    <!-- RealSense-like RGB-D camera above the robot's side of the desk, looking down at the desk -->
    <camera name="desk_rgbd" pos="0 -0.3 1.85" xyaxes="1 0 0 0 0.966 0.259" fovy="42.5"/>
    <!-- face camera at the robot's side, aimed at the seated user's face -->
    <camera name="face" pos="0.2 -0.35 1.15" xyaxes="0.983 0.179 0 0.011 -0.062 1" fovy="16"/>
    <!-- overview for pictures and videos -->
    <camera name="overview" pos="1.4 -1.1 1.8" xyaxes="0.651 0.760 0 -0.334 0.286 0.900" fovy="45"/>

    <!-- hitf:objects -->
  </worldbody>
</mujoco>
