<!-- <include> at the top and inside a body (paths relative to this file's folder, also
     for the nested include), <frame> inside bodies, with a childclass of its own. -->
<mujoco model="include_frame">
  <include file="parts/defaults.xml"/>
  <worldbody>
    <body name="base" pos="0 0 0.3">
      <joint name="j0" axis="0 0 1"/>
      <geom type="sphere" size="0.05"/>
      <frame pos="0.1 0 0" euler="0 0 90" childclass="framed">
        <site name="framed_site"/>
        <frame pos="0 0.1 0" quat="0.7071068 0.7071068 0 0">
          <body name="framed_body" pos="0.05 0 0">
            <joint name="jf"/>
            <geom type="sphere" size="0.02"/>
            <site name="framed_body_site" pos="0 0 0.03"/>
          </body>
        </frame>
      </frame>
      <include file="parts/wrist.xml"/>
    </body>
  </worldbody>
</mujoco>
