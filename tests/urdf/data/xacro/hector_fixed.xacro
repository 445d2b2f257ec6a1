<?xml version="1.0" ?>
<!-- example-robot-data's hector_description/robots/quadrotor_base.xacro with its include
     path corrected: the original names .../hector_description/urdf/quadrotor_base.urdf.xacro,
     but the file ships in .../hector_description/robots/. Used by tests/test_xacro.py. -->
<robot name="hector" xmlns:xacro="http://www.ros.org/wiki/xacro">
  <xacro:include filename="package://example-robot-data/robots/hector_description/robots/quadrotor_base.urdf.xacro"/>
  <xacro:quadrotor_base_macro/>
</robot>
