<!-- Two free bodies with joints inside: which is the robot cannot be told. -->
<mujoco model="two_robots">
  <worldbody>
    <body name="a" pos="0 0 1"><freejoint/><geom size="0.1"/>
      <body name="a_leg"><joint name="a_hip"/><geom size="0.05"/></body>
    </body>
    <body name="b" pos="1 0 1"><freejoint/><geom size="0.1"/>
      <body name="b_leg"><joint name="b_hip"/><geom size="0.05"/></body>
    </body>
  </worldbody>
</mujoco>
