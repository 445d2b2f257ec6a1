<?xml version="1.0"?>
<!-- The source document's worked example as a robot: base -> wrist -> camera.
     At wrist_joint = 0: T_base_wrist = translate (0, 0, 1.00), T_wrist_camera =
     translate (0.50, 0, 0.25), every rotation the identity, so the camera point
     (0.30, 0.10, 0.20) lands at (0.80, 0.10, 1.45) in base. Units: metres, radians. -->
<robot name="worked_example_arm">
  <link name="base"/>
  <link name="wrist"/>
  <link name="camera"/>
  <joint name="wrist_joint" type="revolute">
    <parent link="base"/>
    <child link="wrist"/>
    <origin xyz="0 0 1.0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/>
  </joint>
  <joint name="camera_mount" type="fixed">
    <parent link="wrist"/>
    <child link="camera"/>
    <origin xyz="0.5 0 0.25" rpy="0 0 0"/>
  </joint>
</robot>
