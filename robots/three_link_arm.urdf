<?xml version="1.0"?>
<!-- The source document's exercise as a robot: world -> shoulder -> elbow -> gripper.
     At zero: T_world_shoulder = translate (0, 0, 1); T_shoulder_elbow = translate 0.4 m
     forward (x) with a 45 degree rotation about z; T_elbow_gripper = translate 0.3 m
     forward. Units: metres, radians. -->
<robot name="three_link_arm">
  <link name="world"/>
  <link name="shoulder"/>
  <link name="elbow"/>
  <link name="gripper"/>
  <joint name="shoulder_joint" type="revolute">
    <parent link="world"/>
    <child link="shoulder"/>
    <origin xyz="0 0 1" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-3.141592653589793" upper="3.141592653589793" effort="10" velocity="1"/>
  </joint>
  <joint name="elbow_joint" type="revolute">
    <parent link="shoulder"/>
    <child link="elbow"/>
    <origin xyz="0.4 0 0" rpy="0 0 0.7853981633974483"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.5" upper="2.5" effort="10" velocity="1"/>
  </joint>
  <joint name="gripper_mount" type="fixed">
    <parent link="elbow"/>
    <child link="gripper"/>
    <origin xyz="0.3 0 0" rpy="0 0 0"/>
  </joint>
</robot>
