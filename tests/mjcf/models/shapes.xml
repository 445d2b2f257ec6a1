<!-- Geoms as the links' shapes (snapshots draw them at their MJCF placements): a mesh under
     the compiler's meshdir with a scale, a box, a capsule by fromto, a visual-only class. -->
<mujoco model="shapes">
  <compiler meshdir="assets"/>
  <default>
    <default class="visual"><geom contype="0" conaffinity="0" rgba="0.2 0.6 0.9 1"/></default>
  </default>
  <asset><mesh name="part" file="part.stl" scale="2 2 2"/></asset>
  <worldbody>
    <body name="base" pos="0 0 0.2" euler="0 0 30">
      <joint name="j" axis="0 1 0" range="-90 90"/>
      <geom class="visual" type="mesh" mesh="part" pos="0.1 0 0" euler="90 0 0"/>
      <geom class="visual" type="box" size="0.05 0.1 0.02" pos="0 0.2 0" euler="10 20 30"/>
      <geom class="visual" type="capsule" fromto="0 0 0 0.1 0 0.3" size="0.02"/>
      <geom type="sphere" size="0.08"/>
      <site name="tip" pos="0 0 0.3"/>
    </body>
  </worldbody>
</mujoco>
