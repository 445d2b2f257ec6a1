<!-- Ball joints (unlimited, as MuJoCo's default class gives them): one at the body origin,
     one off it (pos) inside a turned <frame> after a hinge in the same body (MuJoCo allows
     no rotation after a ball in one body), and the
     dm_control test model's pattern of an unnamed body holding them. -->
<mujoco model="ball_chain">
  <compiler angle="radian"/>
  <default>
    <joint type="ball" damping="0.005"/>
  </default>
  <worldbody>
    <body name="base" pos="0.1 0 0.2" euler="0.3 0 0">
      <geom type="capsule" fromto="0 0 0 0 0 0.1" size="0.01"/>
      <body name="upper" pos="0 0 0.1" euler="0 0.4 0.2">
        <joint name="shoulder"/>
        <geom type="capsule" fromto="0 0 0 0 0.1 0.1" size="0.01"/>
        <body name="fore" pos="0 0.1 0.1">
          <joint name="twist" type="hinge" axis="0 1 0" range="-2 2"/>
          <frame euler="0.5 0 0.7">
            <joint name="elbow" pos="0.02 -0.01 0.03"/>
          </frame>
          <geom type="capsule" fromto="0 0 0 0 0.1 0" size="0.01"/>
          <site name="grip" pos="0 0.1 0" euler="0 0 1"/>
          <body pos="0 0.1 0">
            <joint/>
            <geom type="sphere" size="0.01"/>
            <site pos="0.05 0 0"/>
          </body>
        </body>
      </body>
    </body>
  </worldbody>
</mujoco>
