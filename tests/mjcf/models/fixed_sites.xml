<!-- Sites on a fixed body under another fixed body (the Panda's TCP under its hand). -->
<mujoco model="fixed_sites">
  <worldbody>
    <body name="link7" pos="0 0 0.5">
      <joint name="joint7" axis="0 0 1" range="-166 166"/>
      <geom type="cylinder" size="0.04 0.05"/>
      <body name="hand" pos="0 0 0.107" quat="0.9238795 0 0 -0.3826834">
        <geom type="box" size="0.02 0.1 0.03"/>
        <body name="tcp_holder" pos="0 0 0.05" euler="0 0 90">
          <site name="tcp" pos="0 0 0.0534" quat="0 1 0 0"/>
          <site name="tcp_side" pos="0.01 0 0.0534" xyaxes="0 1 0 -1 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
