"""Small robots for the inverse-kinematics tests, as URDF text (metres, radians)."""

from __future__ import annotations

#: Upper arm and forearm lengths of the planar two-link arm [m].
L1, L2 = 1.0, 0.7


def two_link(shoulder: str = 'type="revolute"', shoulder_limits: tuple = (-3.0, 3.0),
             elbow_limits: tuple = (-2.9, 2.9)) -> str:  # fmt: skip
    """A planar arm in the base's XY plane: shoulder about z at the origin, elbow about z
    L1 along the upper arm's x, the tip L2 further; ``shoulder`` may make it continuous."""
    slim = "" if "continuous" in shoulder else (
        f'<limit lower="{shoulder_limits[0]}" upper="{shoulder_limits[1]}" effort="1" velocity="1"/>'
    )  # fmt: skip
    return f"""<robot name="two_link">
  <link name="base"/><link name="upper"/><link name="fore"/><link name="tip"/>
  <joint name="shoulder" {shoulder}>
    <parent link="base"/><child link="upper"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>{slim}
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="fore"/><origin xyz="{L1} 0 0"/><axis xyz="0 0 1"/>
    <limit lower="{elbow_limits[0]}" upper="{elbow_limits[1]}" effort="1" velocity="1"/>
  </joint>
  <joint name="wrist" type="fixed">
    <parent link="fore"/><child link="tip"/><origin xyz="{L2} 0 0"/>
  </joint>
</robot>"""


#: A slider along the base's x (prismatic, [-1, 1] m) carrying a revolute arm of 0.5 m.
SLIDER_ARM = """<robot name="slider_arm">
  <link name="base"/><link name="carriage"/><link name="arm"/><link name="tip"/>
  <joint name="slide" type="prismatic">
    <parent link="base"/><child link="carriage"/><origin xyz="0 0 0"/><axis xyz="1 0 0"/>
    <limit lower="-1" upper="1" effort="1" velocity="1"/>
  </joint>
  <joint name="turn" type="revolute">
    <parent link="carriage"/><child link="arm"/><origin xyz="0 0 0"/><axis xyz="0 0 1"/>
    <limit lower="0" upper="3.14159" effort="1" velocity="1"/>
  </joint>
  <joint name="tool" type="fixed">
    <parent link="arm"/><child link="tip"/><origin xyz="0.5 0 0"/>
  </joint>
</robot>"""
