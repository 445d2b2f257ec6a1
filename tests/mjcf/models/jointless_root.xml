<!-- A root body placed without joints (the MuJoCo Menagerie UR5e's base: pos and quat). -->
<mujoco model="jointless_root">
  <worldbody>
    <body name="base" pos="0.3 -0.2 0.9" quat="0 0 0 -1">
      <geom type="cylinder" size="0.06 0.04"/>
      <body name="shoulder" pos="0 0 0.163">
        <joint name="shoulder_pan" axis="0 0 1" range="-180 180"/>
        <geom type="capsule" size="0.05 0.1"/>
        <body name="upper_arm" pos="0 0.138 0" quat="1 0 1 0">
          <joint name="shoulder_lift" axis="0 1 0"/>
          <geom type="box" size="0.04 0.04 0.2" pos="0 0 0.2"/>
          <site name="elbow_tip" pos="0 0 0.425"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
