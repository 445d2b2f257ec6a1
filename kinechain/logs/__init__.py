"""ROS 2 logs (MCAP) without a ROS install: joint states into a buffer, detections resolved.

Optional extra ``kinechain[logs]`` (``mcap``, ``mcap-ros2-support``, ``pyarrow``),
imported inside the functions.

* :func:`read_joint_states` (:mod:`~kinechain.logs.states`) fills a
  :class:`~kinechain.sensing.timebuffer.StateBuffer` from the
  ``sensor_msgs/msg/JointState`` messages of a topic, mapping their ``name`` entries
  onto the robot's joints (names the robot lacks, and joints no message sets, are
  reported), and optionally a moving base from ``tf2_msgs/msg/TFMessage`` (``/tf``) or
  ``nav_msgs/msg/Odometry``: the base pose ``T_<odom>_<base_frame>`` is interpolated
  (SLERP and linear) at each joint-state stamp.
* :func:`resolve_log` (:mod:`~kinechain.logs.detections`) resolves every
  ``geometry_msgs/msg/PointStamped`` of a detection topic at its own ``header.stamp``;
  :class:`~kinechain.logs.states.LogTopics` names the topics and frame ids it reads the
  states from.
* :mod:`~kinechain.logs.mcap_reading`: the messages, stamps and samples themselves.
"""

from __future__ import annotations

from kinechain.logs.detections import LOG_COLUMNS, LogResolution, resolve_log
from kinechain.logs.states import JointStateLog, LogTopics, read_joint_states

__all__ = [
    "LOG_COLUMNS",
    "JointStateLog",
    "LogResolution",
    "LogTopics",
    "read_joint_states",
    "resolve_log",
]
