<!-- Joint equalities with a linear polycoef as mimic joints (a gripper's coupled fingers),
     refs included; a follower of a follower composes onto the first leader. -->
<mujoco model="equality">
  <worldbody>
    <body name="palm" pos="0 0 0.5">
      <geom type="box" size="0.05 0.05 0.02"/>
      <body name="left_finger" pos="0 0.03 -0.05">
        <joint name="left" type="slide" axis="0 1 0" range="0 0.04"/>
        <geom type="box" size="0.01 0.01 0.03"/>
      </body>
      <body name="right_finger" pos="0 -0.03 -0.05">
        <joint name="right" type="slide" axis="0 -1 0" range="-0.01 0.05" ref="0.01"/>
        <geom type="box" size="0.01 0.01 0.03"/>
      </body>
      <body name="knuckle" pos="0.03 0 -0.05">
        <joint name="knuckle" axis="1 0 0" ref="10" range="-90 90"/>
        <geom type="box" size="0.01 0.01 0.03"/>
        <body name="tip" pos="0 0 -0.05">
          <joint name="tip" axis="1 0 0" range="-180 180"/>
          <geom type="box" size="0.01 0.01 0.02"/>
          <site name="tip_site" pos="0 0 -0.02"/>
        </body>
      </body>
    </body>
  </worldbody>
  <equality>
    <joint joint1="right" joint2="left" polycoef="0.002 1.5 0 0 0"/>
    <joint joint1="knuckle" joint2="left" polycoef="0.1 -20 0 0 0"/>
    <joint joint1="tip" joint2="knuckle" polycoef="-0.05 0.8 0 0 0"/>
  </equality>
</mujoco>
