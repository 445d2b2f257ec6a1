<?xml version="1.0"?>
<!-- A wall-climbing base with an arm: the base moves on a wall, the plane whose normal is
     the world's x axis (a planar joint whose axis is not z), 0.5 m above the floor; the arm
     is a revolute shoulder, a prismatic slide and a continuous wrist, with a fixed tool.
     Coordinates of the planar joint "wall": wall:x, wall:y [m] in the plane (for the normal
     x they run along -z and +y of the joint frame: kinechain's in-plane axes are the images
     of x and y under the shortest rotation taking z onto the normal), wall:yaw [rad] about
     the normal. -->
<robot name="wall_crawler">
  <link name="world"/>
  <link name="chassis"/>
  <link name="upper_arm"/>
  <link name="forearm"/>
  <link name="hand"/>
  <link name="tool"/>
  <joint name="wall" type="planar">
    <parent link="world"/>
    <child link="chassis"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="shoulder" type="revolute">
    <parent link="chassis"/>
    <child link="upper_arm"/>
    <origin xyz="0.1 0 0.05" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>
  </joint>
  <joint name="slide" type="prismatic">
    <parent link="upper_arm"/>
    <child link="forearm"/>
    <origin xyz="0 0.3 0" rpy="0.2 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="0" upper="0.25" effort="10" velocity="0.2"/>
  </joint>
  <joint name="wrist" type="continuous">
    <parent link="forearm"/>
    <child link="hand"/>
    <origin xyz="0 0.1 0" rpy="0 0 0.3"/>
    <axis xyz="0 0.6 0.8"/>
  </joint>
  <joint name="tool_joint" type="fixed">
    <parent link="hand"/>
    <child link="tool"/>
    <origin xyz="0 0.05 0.02" rpy="0 0 0"/>
  </joint>
</robot>
