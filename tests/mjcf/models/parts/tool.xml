<mujoco>
  <site name="tool" pos="0 0 0.08" zaxis="0 -1 1"/>
</mujoco>
