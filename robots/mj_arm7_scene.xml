<!--
  The pick scene: robots/mj_arm7.xml (included, as MuJoCo Menagerie's scene.xml files include
  their robot) beside a table along world x and a free green block. kinechain loads the robot
  file; MuJoCo simulates this one (examples/pick_in_mujoco.py).
-->
<mujoco model="mj_arm7 pick scene">
  <include file="mj_arm7.xml"/>

  <option timestep="0.001" integrator="implicitfast"/>
  <statistic center="0.5 0.4 0.5" extent="1.5"/>
  <visual>
    <headlight ambient="0.25 0.25 0.25" diffuse="0.35 0.35 0.35" specular="0 0 0"/>
    <global offwidth="640" offheight="480"/>
  </visual>

  <worldbody>
    <light name="top" directional="true" pos="0 0 3" dir="0 0 -1" diffuse="0.6 0.6 0.6" specular="0 0 0" castshadow="false"/>
    <geom name="floor" type="plane" size="6 3 0.05" rgba="0.55 0.55 0.58 1"/>
    <body name="table" pos="1.0 0.65 0.2">
      <geom name="table_top" type="box" size="2.5 0.3 0.2" rgba="0.35 0.42 0.55 1"/>
    </body>
    <body name="block" pos="0.5 0.55 0.42">
      <freejoint name="block"/>
      <geom name="block" type="box" size="0.02 0.02 0.02" mass="0.1" rgba="0.1 0.75 0.15 1"/>
    </body>
  </worldbody>
</mujoco>
