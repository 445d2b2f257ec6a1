<?xml version="1.0"?>
<!-- A two-joint arm written in xacro but named .urdf, as franka_description's fr3.urdf is.
     Read as plain URDF it is one link ("world") and no joint; expanded it is
     world -> tl_joint1 (z, 0.1 up) -> tl_link1 -> tl_joint2 (z, 0.5 along x) -> tl_link2. -->
<robot name="twolink" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="arm_id" default="tl"/>
  <xacro:include filename="twolink_macro.xacro"/>
  <link name="world"/>
  <xacro:twolink arm_id="$(arg arm_id)" parent="world" length="${0.25 * 2}"/>
</robot>
