<!-- A free robot (a torso on a free joint with a hip) beside fixed scenery without joints
     and a loose box: the robot is the torso, floating; the table and the box are left out. -->
<mujoco model="free_robot_scenery">
  <worldbody>
    <site name="origin_mark"/>
    <body name="table" pos="1 0 0.4">
      <geom type="box" size="0.3 0.3 0.02"/>
      <site name="table_top" pos="0 0 0.02"/>
    </body>
    <body name="torso" pos="0 0.2 1" euler="10 0 30">
      <freejoint name="root"/>
      <geom type="sphere" size="0.1"/>
      <body name="leg" pos="0 0 -0.3">
        <joint name="hip" axis="0 1 0" range="-60 60"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.03"/>
        <site name="foot" pos="0 0 -0.4"/>
      </body>
    </body>
    <body name="box" pos="1 0 0.5">
      <freejoint/>
      <geom type="box" size="0.05 0.05 0.05"/>
    </body>
  </worldbody>
</mujoco>
