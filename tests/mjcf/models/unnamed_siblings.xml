<!-- Unnamed sibling bodies, joints and sites: each is its own frame (body<id>, joint<id>). -->
<mujoco model="unnamed_siblings">
  <worldbody>
    <body pos="0 0 0.5">
      <joint axis="0 0 1"/>
      <geom type="sphere" size="0.05"/>
      <body pos="0.2 0 0">
        <joint axis="0 1 0"/>
        <geom type="sphere" size="0.03"/>
        <site pos="0.05 0 0"/>
      </body>
      <body pos="-0.2 0 0">
        <joint axis="0 1 0"/>
        <geom type="sphere" size="0.03"/>
        <site pos="-0.05 0 0"/>
      </body>
      <body pos="0 0.2 0" euler="0 0 90">
        <geom type="sphere" size="0.03"/>
      </body>
    </body>
  </worldbody>
</mujoco>
