<?xml version="1.0"?>
<robot xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:macro name="twolink" params="arm_id parent length">
    <link name="${arm_id}_link1"/>
    <link name="${arm_id}_link2"/>
    <joint name="${arm_id}_joint1" type="revolute">
      <parent link="${parent}"/>
      <child link="${arm_id}_link1"/>
      <origin xyz="0 0 0.1"/>
      <axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/>
    </joint>
    <joint name="${arm_id}_joint2" type="revolute">
      <parent link="${arm_id}_link1"/>
      <child link="${arm_id}_link2"/>
      <origin xyz="${length} 0 0"/>
      <axis xyz="0 0 1"/>
      <limit lower="-1" upper="1" effort="1" velocity="1"/>
    </joint>
  </xacro:macro>
</robot>
