<?xml version="1.0"?>
<!-- A two-joint planar arm written with xacro: properties, a macro with parameters,
     arguments with defaults, a conditional, an include through $(find) and a YAML
     file read through $(find). Used by tests/test_xacro.py. -->
<robot name="demo_arm" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:arg name="prefix" default=""/>
  <xacro:arg name="tool_length" default="0.1"/>
  <xacro:arg name="with_tool" default="true"/>

  <xacro:property name="prefix" value="$(arg prefix)"/>
  <xacro:property name="dims" value="${xacro.load_yaml('$(find demo_description)/config/dims.yaml')}"/>
  <xacro:property name="L1" value="${dims['upper_arm']}"/>
  <xacro:property name="L2" value="${L1 * 2 / 3}"/>

  <xacro:include filename="$(find demo_description)/urdf/macros.xacro"/>

  <link name="${prefix}base_link"/>
  <xacro:arm_segment name="shoulder" parent="${prefix}base_link" child="${prefix}upper_arm"
                     xyz="0 0 ${dims['base_height']}" lower="${-pi/2}" upper="${pi/2}"/>
  <xacro:arm_segment name="elbow" parent="${prefix}upper_arm" child="${prefix}forearm"
                     xyz="${L1} 0 0" lower="-2.5" upper="2.5"/>

  <xacro:if value="$(arg with_tool)">
    <link name="${prefix}tool">
      <visual>
        <geometry>
          <mesh filename="package://demo_description/meshes/tool.stl"/>
        </geometry>
      </visual>
    </link>
    <joint name="${prefix}tool_joint" type="fixed">
      <parent link="${prefix}forearm"/>
      <child link="${prefix}tool"/>
      <origin xyz="${L2 + $(arg tool_length)} 0 0" rpy="0 0 ${radians(90)}"/>
    </joint>
  </xacro:if>
</robot>
