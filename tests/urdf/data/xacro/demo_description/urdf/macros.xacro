<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <!-- One revolute joint about z and its child link (a box of the segment's length). -->
  <xacro:macro name="arm_segment" params="name parent child xyz lower upper effort:=10">
    <link name="${child}">
      <visual>
        <geometry>
          <box size="0.05 0.05 0.05"/>
        </geometry>
      </visual>
    </link>
    <joint name="${prefix}${name}_joint" type="revolute">
      <parent link="${parent}"/>
      <child link="${child}"/>
      <origin xyz="${xyz}" rpy="0 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="${lower}" upper="${upper}" effort="${effort}" velocity="1.0"/>
    </joint>
  </xacro:macro>
</robot>
