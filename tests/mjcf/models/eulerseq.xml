<!-- Uppercase eulerseq: extrinsic rotations about the parent's fixed axes; lowercase would
     rotate with the frame. Angles in radians here. -->
<mujoco model="eulerseq">
  <compiler angle="radian" eulerseq="ZYX"/>
  <worldbody>
    <body name="a" euler="0.3 -0.7 1.1">
      <joint name="ja" axis="1 0 0"/>
      <geom type="sphere" size="0.05"/>
      <body name="b" pos="0.1 0.2 0.3" euler="1.2 0.4 -2.0">
        <joint name="jb" axis="0 0 1" range="-1.5 1.5"/>
        <geom type="sphere" size="0.05"/>
        <site name="s" pos="0 0.1 0" euler="0.5 0.5 0.5"/>
      </body>
    </body>
  </worldbody>
</mujoco>
