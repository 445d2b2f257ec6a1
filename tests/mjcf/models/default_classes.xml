<!-- Joint pos, axis and range and a site's pose from default classes; childclass nested. -->
<mujoco model="default_classes">
  <default>
    <joint axis="0 1 0" range="-60 60"/>
    <site pos="0 0 0.05"/>
    <default class="arm">
      <joint pos="0.1 0 0.02"/>
      <site pos="0.02 0.03 0.04" euler="10 20 30"/>
      <default class="wrist">
        <joint axis="1 0 0" pos="0 0.05 0" range="-10 100"/>
        <site zaxis="1 1 0"/>
      </default>
    </default>
  </default>
  <worldbody>
    <body name="link1" childclass="arm">
      <joint name="j1"/>
      <geom type="sphere" size="0.05"/>
      <site name="s_arm"/>
      <site name="s_main" class="main"/>
      <body name="link2" pos="0.3 0 0" childclass="wrist">
        <joint name="j2"/>
        <joint name="j3" class="arm" pos="0 0 0.1"/>
        <geom type="sphere" size="0.05"/>
        <site name="s_wrist"/>
        <site name="s_own" class="wrist" pos="0.1 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
