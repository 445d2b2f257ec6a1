<mujoco>
  <default>
    <default class="framed">
      <joint axis="1 0 0" pos="0 0.01 0" range="-45 45"/>
      <site pos="0 0 0.02"/>
    </default>
  </default>
</mujoco>
