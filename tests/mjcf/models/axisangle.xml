<!-- Non-unit axisangle axes (MuJoCo normalises them), in degrees and in radians. -->
<mujoco model="axisangle">
  <worldbody>
    <body name="a" pos="0 0 0.2" axisangle="0 0 2 90">
      <joint name="ja" axis="0 3 4"/>
      <geom type="sphere" size="0.05"/>
      <body name="b" pos="0.2 0 0" axisangle="1 1 0 -60">
        <joint name="jb" axis="2 0 0" range="-30 30"/>
        <geom type="sphere" size="0.05"/>
        <site name="tip" pos="0.1 0 0" axisangle="0 0.5 0.5 120"/>
      </body>
    </body>
  </worldbody>
</mujoco>
