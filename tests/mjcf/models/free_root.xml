<!-- A free root body with both a position and a rotation (the CMU humanoid's pattern). -->
<mujoco model="free_root">
  <worldbody>
    <geom name="floor" type="plane" size="5 5 0.1"/>
    <body name="torso" pos="0.4 0.1 1.4" euler="30 -20 45">
      <freejoint name="root"/>
      <geom type="sphere" size="0.1"/>
      <site name="chest" pos="0 0.05 0.2" euler="0 90 0"/>
      <body name="thigh" pos="0 -0.1 -0.3" axisangle="1 0 0 -15">
        <joint name="hip" axis="0 1 0" range="-90 45"/>
        <geom type="capsule" fromto="0 0 0 0 0 -0.4" size="0.04"/>
      </body>
    </body>
  </worldbody>
</mujoco>
