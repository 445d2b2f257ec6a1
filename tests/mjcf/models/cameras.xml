<!-- Cameras as sensors: fovy with a resolution, focal length on a sensor, focal length and
     principal point offset in pixels, a tracking
     camera (left out), a camera without resolution (a frame only). -->
<mujoco model="cameras">
  <worldbody>
    <body name="head" pos="0 0 1">
      <joint name="pan" axis="0 0 1" range="-90 90"/>
      <geom type="sphere" size="0.05"/>
      <camera name="eye" pos="0.05 0 0" xyaxes="0 -1 0 0 0 1" fovy="58" resolution="640 480"/>
      <camera name="pinhole" pos="0.05 0.02 0" euler="90 0 -90" resolution="1280 720"
              sensorsize="0.00512 0.00288" focal="0.0035 0.0036"/>
      <camera name="offset" pos="0.05 -0.02 0" xyaxes="0 -1 0 0 0 1" resolution="640 480"
              sensorsize="0.004 0.003" focalpixel="500 510" principalpixel="12 -7"/>
      <camera name="chase" mode="trackcom" pos="0 -1 0.5" xyaxes="1 0 0 0 0.5 1"/>
      <camera name="plain" pos="0 0 0.1"/>
    </body>
  </worldbody>
</mujoco>
