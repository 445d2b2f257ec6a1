<?xml version="1.0"?>
<!-- A wall-climbing base with an arm: the base moves on a wall, the plane whose normal is
     the world's x axis (a planar joint whose axis is not z), 0.5 m above the floor; the arm
     is a revolute shoulder, a prismatic slide and a continuous wrist, with a fixed tool; a
     lidar is fixed to the chassis. Chassis, lidar and upper arm have inertials.
     Coordinates of the planar joint "wall": wall:x, wall:y [m] in the plane (for the normal
     x they run along -z and +y of the joint frame: kinechain's in-plane axes are the images
     of x and y under the shortest rotation taking z onto the normal), wall:yaw [rad] about
     the normal. -->
<robot name="wall_crawler">
  <link name="world"/>
  <link name="chassis">
    <inertial>
      <origin xyz="0.02 -0.03 0.04" rpy="0 0 0"/>
      <mass value="3.0"/>
      <inertia ixx="0.05" ixy="0" ixz="0" iyy="0.06" iyz="0" izz="0.07"/>
    </inertial>
  </link>
  <link name="lidar">
    <inertial>
      <origin xyz="0.01 0 0.02" rpy="0 0 0"/>
      <mass value="0.5"/>
      <inertia ixx="0.001" ixy="0" ixz="0" iyy="0.001" iyz="0" izz="0.001"/>
    </inertial>
  </link>
  <link name="upper_arm">
    <inertial>
      <origin xyz="0 0.15 0" rpy="0 0 0"/>
      <mass value="1.0"/>
      <inertia ixx="0.01" ixy="0" ixz="0" iyy="0.002" iyz="0" izz="0.01"/>
    </inertial>
  </link>
  <link name="forearm"/>
  <link name="hand"/>
  <link name="tool"/>
  <joint name="wall" type="planar">
    <parent link="world"/>
    <child link="chassis"/>
    <origin xyz="0 0 0.5" rpy="0 0 0"/>
    <axis xyz="1 0 0"/>
  </joint>
  <joint name="lidar_mount" type="fixed">
    <parent link="chassis"/>
    <child link="lidar"/>
    <origin xyz="0 0.2 0.1" rpy="0.1 0 0"/>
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
