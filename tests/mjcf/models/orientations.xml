<!-- Every orientation form: an unnormalised quat, xyaxes (y not orthogonal to x), zaxis
     (also -z, MuJoCo's half-turn about x), euler; and a site placed by fromto. -->
<mujoco model="orientations">
  <worldbody>
    <body name="q" quat="2 1 -0.5 0.3">
      <joint name="jq" axis="1 1 1"/>
      <geom type="sphere" size="0.05"/>
      <body name="xy" pos="0.1 0 0" xyaxes="1 1 0 0.5 1 1">
        <joint name="jxy" axis="0 0 1"/>
        <geom type="sphere" size="0.05"/>
        <site name="z_down" zaxis="0 0 -1"/>
        <site name="z_tilt" zaxis="0.3 -0.2 0.9" pos="0 0.1 0"/>
        <site name="z_up" zaxis="0 0 5"/>
        <site name="segment" type="capsule" fromto="0 0 0 0.1 0.2 -0.3" size="0.01"/>
      </body>
    </body>
  </worldbody>
</mujoco>
