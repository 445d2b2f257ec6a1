<!-- Hinge and slide ref: the joint value at which the body sits as written (qpos0). The
     range stays in qpos (not shifted by ref). -->
<mujoco model="hinge_ref">
  <worldbody>
    <body name="upper" pos="0 0 1">
      <joint name="shoulder" axis="0 1 0" ref="30" range="-10 120" pos="0 0 0.05"/>
      <geom type="capsule" fromto="0 0 0 0.4 0 0" size="0.03"/>
      <body name="lower" pos="0.4 0 0">
        <joint name="elbow" axis="0 0 1" ref="-90"/>
        <joint name="telescope" type="slide" axis="1 0 0" ref="0.2" range="0.1 0.4"/>
        <geom type="capsule" fromto="0 0 0 0.3 0 0" size="0.02"/>
        <site name="hand" pos="0.3 0 0"/>
      </body>
    </body>
  </worldbody>
</mujoco>
