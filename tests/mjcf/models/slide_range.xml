<!-- A slide joint's range is metres even when angles are degrees; a hinge's is degrees. -->
<mujoco model="slide_range">
  <worldbody>
    <body name="carriage" pos="0 0 0.1">
      <joint name="rail" type="slide" axis="1 0 0" range="-0.5 1.25"/>
      <geom type="box" size="0.1 0.1 0.05"/>
      <body name="arm" pos="0 0 0.1">
        <joint name="turn" axis="0 0 1" range="-45 90"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
        <body name="finger" pos="0.3 0 0">
          <joint name="extend" type="slide" axis="0 0 -1"/>
          <geom type="box" size="0.01 0.01 0.05"/>
          <site name="fingertip" pos="0 0 -0.05"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
