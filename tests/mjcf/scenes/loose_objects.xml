<!-- A robot fixed to the world among loose objects (free bodies without other joints), the
     first before it in the file: its unnamed body, joint and site keep MuJoCo's ids. -->
<mujoco model="loose_objects">
  <compiler angle="radian"/>
  <worldbody>
    <geom name="floor" type="plane" size="2 2 0.1"/>
    <site name="world_mark" pos="0.3 0 0"/>
    <body name="cube" pos="0.5 0.2 0.05" euler="0 0 0.4">
      <freejoint/>
      <geom type="box" size="0.02 0.02 0.02"/>
      <site pos="0 0 0.02"/>
    </body>
    <body name="base" pos="0 0 0.1" euler="0 0 0.3">
      <geom type="cylinder" size="0.05 0.05"/>
      <body pos="0 0 0.1">
        <joint axis="0 0 1" range="-3 3"/>
        <geom type="capsule" fromto="0 0 0 0.2 0 0" size="0.02"/>
        <site pos="0.1 0 0.02"/>
        <body name="fore" pos="0.2 0 0" euler="0.2 0 0">
          <joint name="elbow" axis="0 1 0" range="-2 2"/>
          <geom type="capsule" fromto="0 0 0 0.15 0 0" size="0.015"/>
          <camera name="wrist" pos="0.15 0 0.02" euler="0 1.2 0" fovy="60"/>
        </body>
      </body>
    </body>
    <body name="ball" pos="0.3 -0.2 0.05">
      <joint type="free"/>
      <geom type="sphere" size="0.03"/>
    </body>
  </worldbody>
</mujoco>
