<!-- Several bodies under worldbody: two arms and a fixed table; sites and a camera in the world. -->
<mujoco model="several_bodies">
  <worldbody>
    <site name="world_marker" pos="1 0 0" euler="0 0 45"/>
    <camera name="overhead" pos="0 0 3" xyaxes="1 0 0 0 1 0" fovy="60" resolution="320 240"/>
    <body name="table" pos="0.5 0 0.4">
      <geom type="box" size="0.5 0.3 0.02"/>
    </body>
    <body name="left_base" pos="0 0.4 0.42">
      <joint name="left_j1" axis="0 0 1" range="-170 170"/>
      <geom type="cylinder" size="0.05 0.05"/>
      <body name="left_link" pos="0 0 0.1">
        <joint name="left_j2" axis="0 1 0" range="-90 90"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
        <site name="left_tip" pos="0.3 0 0"/>
      </body>
    </body>
    <body name="right_base" pos="0 -0.4 0.42" euler="0 0 180">
      <joint name="right_j1" axis="0 0 1" range="-170 170"/>
      <geom type="cylinder" size="0.05 0.05"/>
      <body name="right_link" pos="0 0 0.1">
        <joint name="right_j2" axis="0 1 0" range="-90 90"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
        <site name="right_tip" pos="0.3 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
