<?xml version="1.0"?>
<!-- A wrist with a parallel gripper whose joints follow each other through URDF mimic
     relations with nonzero multipliers AND offsets (issue 21), so that every mimic path of
     kinechain (value = multiplier x leader + offset) is checked against the oracle:
     * finger_right_joint (prismatic) mirrors finger_left_joint: multiplier -1, offset -0.005 m;
     * thumb_joint (revolute, unaligned axis) follows knuckle_joint: multiplier 2, offset 0.1 rad;
     * turret_follower_joint (continuous) follows turret_joint: multiplier 0.5, offset -0.2 rad;
     * slide_joint (prismatic, unaligned axis) follows finger_left_joint: multiplier 3,
       offset 0.01 m.
     Origins carry rotations, so an error in a mimic value moves and turns its child frame.
     Independent joints: wrist_joint, finger_left_joint, knuckle_joint, turret_joint.
     Units: metres, radians. -->
<robot name="parallel_gripper">
  <link name="base_link"/>
  <link name="palm"/>
  <link name="finger_left"/>
  <link name="finger_right"/>
  <link name="knuckle"/>
  <link name="thumb"/>
  <link name="tool"/>
  <link name="turret"/>
  <link name="turret_follower"/>
  <link name="slider"/>
  <joint name="wrist_joint" type="revolute">
    <parent link="base_link"/>
    <child link="palm"/>
    <origin xyz="0 0 0.1" rpy="0 0 0.3"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2" upper="2" effort="10" velocity="1"/>
  </joint>
  <joint name="finger_left_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_left"/>
    <origin xyz="0.02 0.01 0.08" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.04" effort="10" velocity="0.1"/>
  </joint>
  <joint name="finger_right_joint" type="prismatic">
    <parent link="palm"/>
    <child link="finger_right"/>
    <origin xyz="0.02 -0.01 0.08" rpy="0 0 3.141592653589793"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.05" upper="0" effort="10" velocity="0.1"/>
    <mimic joint="finger_left_joint" multiplier="-1" offset="-0.005"/>
  </joint>
  <joint name="knuckle_joint" type="revolute">
    <parent link="palm"/>
    <child link="knuckle"/>
    <origin xyz="-0.03 0 0.05" rpy="0.1 0.2 0.3"/>
    <axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="10" velocity="1"/>
  </joint>
  <joint name="thumb_joint" type="revolute">
    <parent link="knuckle"/>
    <child link="thumb"/>
    <origin xyz="0 0.02 0.04" rpy="0 0.4 0"/>
    <axis xyz="0.3 0.4 0.866"/>
    <limit lower="-3" upper="3" effort="10" velocity="1"/>
    <mimic joint="knuckle_joint" multiplier="2" offset="0.1"/>
  </joint>
  <joint name="tool_mount" type="fixed">
    <parent link="thumb"/>
    <child link="tool"/>
    <origin xyz="0 0 0.03" rpy="0.5 0 0"/>
  </joint>
  <joint name="turret_joint" type="continuous">
    <parent link="base_link"/>
    <child link="turret"/>
    <origin xyz="0.1 0 0.02" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
  </joint>
  <joint name="turret_follower_joint" type="continuous">
    <parent link="turret"/>
    <child link="turret_follower"/>
    <origin xyz="0.05 0 0" rpy="0 -0.2 0"/>
    <axis xyz="1 0 0"/>
    <mimic joint="turret_joint" multiplier="0.5" offset="-0.2"/>
  </joint>
  <joint name="slide_joint" type="prismatic">
    <parent link="turret_follower"/>
    <child link="slider"/>
    <origin xyz="0 0.03 0" rpy="0.2 0 0"/>
    <axis xyz="0.6 0 0.8"/>
    <limit lower="-1" upper="1" effort="10" velocity="0.1"/>
    <mimic joint="finger_left_joint" multiplier="3" offset="0.01"/>
  </joint>
</robot>
