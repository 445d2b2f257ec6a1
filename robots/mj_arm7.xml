<!--
  kinechain's MuJoCo arm: seven revolute joints (shoulder pan, pitch, roll; elbow; forearm
  roll; wrist pitch, roll) on a mobile base that slides along world x, a parallel gripper (two
  slide fingers, the right one coupled to the left by a joint equality) with its tool centre
  point site "tcp", and a wrist RGB-D camera "wrist_camera" looking along the gripper's
  approach axis (the hand's +z). Primitive geoms only; the arm's geoms do not collide
  (contype 0): the pick example measures where the arm reaches, not a grasp's contacts.
  Joint values are MuJoCo's qpos [rad, m]; at zero the arm points straight up.

  Load the robot with kc.load("mj_arm7"); simulate robots/mj_arm7_scene.xml, which includes
  this file and adds the floor, the table, the lights and a free block.
-->
<mujoco model="mj_arm7">
  <compiler angle="radian" autolimits="true"/>

  <default>
    <default class="mj_arm7">
      <joint armature="0.05" damping="2"/>
      <geom contype="0" conaffinity="0" density="800" rgba="0.82 0.83 0.86 1"/>
      <position kp="400" dampratio="1" inheritrange="1"/>
      <default class="finger">
        <joint type="slide" axis="0 1 0" range="0 0.04" armature="0.01" damping="5"/>
        <geom type="box" size="0.006 0.008 0.035" pos="0 0 0.035" rgba="0.25 0.25 0.28 1"/>
        <position kp="200" dampratio="1" inheritrange="1"/>
      </default>
    </default>
  </default>

  <worldbody>
    <body name="base" childclass="mj_arm7">
      <joint name="base_x" type="slide" axis="1 0 0" range="-3 5" damping="0" armature="0"/>
      <geom name="base_platform" type="box" size="0.25 0.2 0.15" pos="0 0 0.15" rgba="0.2 0.22 0.28 1"/>
      <body name="link1" pos="0 0 0.3" gravcomp="1">
        <joint name="joint1" axis="0 0 1" range="-2.9 2.9"/>
        <geom type="cylinder" size="0.07 0.15" pos="0 0 0.15"/>
        <body name="link2" pos="0 0 0.3" gravcomp="1">
          <joint name="joint2" axis="0 1 0" range="-2.0 2.0"/>
          <geom type="capsule" fromto="0 -0.07 0 0 0.07 0" size="0.06"/>
          <body name="link3" gravcomp="1">
            <joint name="joint3" axis="0 0 1" range="-2.9 2.9"/>
            <geom type="capsule" fromto="0 0 0.06 0 0 0.34" size="0.05"/>
            <body name="link4" pos="0 0 0.4" gravcomp="1">
              <joint name="joint4" axis="0 1 0" range="-2.6 2.6"/>
              <geom type="capsule" fromto="0 -0.055 0 0 0.055 0" size="0.05"/>
              <body name="link5" gravcomp="1">
                <joint name="joint5" axis="0 0 1" range="-2.9 2.9"/>
                <geom type="capsule" fromto="0 0 0.05 0 0 0.3" size="0.04"/>
                <body name="link6" pos="0 0 0.35" gravcomp="1">
                  <joint name="joint6" axis="0 1 0" range="-2.2 2.2"/>
                  <geom type="capsule" fromto="0 -0.045 0 0 0.045 0" size="0.04"/>
                  <body name="hand" gravcomp="1">
                    <joint name="joint7" axis="0 0 1" range="-2.9 2.9"/>
                    <geom type="cylinder" size="0.035 0.03" pos="0 0 0.04"/>
                    <geom type="box" size="0.025 0.07 0.015" pos="0 0 0.085"/>
                    <geom name="camera_housing" type="box" size="0.02 0.04 0.012" pos="0.07 0 0.045" rgba="0.1 0.1 0.12 1"/>
                    <camera name="wrist_camera" pos="0.07 0 0.06" quat="0 1 0 0" fovy="45" resolution="320 240"/>
                    <site name="tcp" pos="0 0 0.17" size="0.005" rgba="1 0.6 0 1"/>
                    <body name="left_finger" pos="0 0.01 0.1" childclass="finger" gravcomp="1">
                      <joint name="finger_left"/>
                      <geom/>
                    </body>
                    <body name="right_finger" pos="0 -0.01 0.1" childclass="finger" gravcomp="1">
                      <joint name="finger_right" axis="0 -1 0"/>
                      <geom/>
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
    <joint joint1="finger_right" joint2="finger_left" polycoef="0 1 0 0 0" solref="0.005 1"/>
  </equality>

  <actuator>
    <position class="mj_arm7" name="joint1" joint="joint1"/>
    <position class="mj_arm7" name="joint2" joint="joint2"/>
    <position class="mj_arm7" name="joint3" joint="joint3"/>
    <position class="mj_arm7" name="joint4" joint="joint4"/>
    <position class="mj_arm7" name="joint5" joint="joint5"/>
    <position class="mj_arm7" name="joint6" joint="joint6"/>
    <position class="mj_arm7" name="joint7" joint="joint7"/>
    <position class="finger" name="gripper" joint="finger_left"/>
  </actuator>
</mujoco>
