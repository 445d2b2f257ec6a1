<!-- A mixed eulerseq: x about the moving frame, then Y fixed, then z moving. Degrees. -->
<mujoco model="eulerseq_mixed">
  <compiler eulerseq="xYz"/>
  <worldbody>
    <body name="a" pos="0.1 0 0" euler="20 -35 70">
      <joint name="ja" axis="0 1 0"/>
      <geom type="sphere" size="0.05"/>
      <site name="s" euler="-80 10 45"/>
    </body>
  </worldbody>
</mujoco>
