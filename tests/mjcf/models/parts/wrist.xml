<mujoco>
  <body name="wrist" pos="0 0 0.2" euler="10 0 0">
    <joint name="jw" axis="0 1 0" range="-90 90"/>
    <geom type="sphere" size="0.03"/>
    <include file="parts/tool.xml"/>
  </body>
</mujoco>
