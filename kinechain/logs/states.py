"""Joint states of a ROS 2 MCAP log in a StateBuffer, with an optional moving base."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from kinechain.errors import ConfigurationError, KinechainError
from kinechain.logs.mcap_reading import JOINT_STATE, joint_samples, read_base

__all__ = ["JointStateLog", "read_joint_states"]

#: Extra time a log's buffer keeps beyond the log's span [s].
WINDOW_MARGIN_S = 1.0


@dataclass(frozen=True, eq=False)
class JointStateLog:
    """The states read from a log.

    Attributes:
        buffer: the filled :class:`~kinechain.sensing.timebuffer.StateBuffer` (window: the log's span).
        messages: JointState messages read.
        missing_joints: robot joints no message named (held at neutral).
        extra_names: names in the messages that are not joints of the robot (ignored).
        base_samples: base poses read (0 without ``base_topic``).
        dropped: one line per message not stored, with kinechain's reason.
    """

    buffer: Any
    messages: int
    missing_joints: tuple[str, ...]
    extra_names: tuple[str, ...]
    base_samples: int = 0
    dropped: tuple[str, ...] = field(default=())


def _base_buffer(
    robot: Any, samples: list[Any], odom_frame: str, window: float, dropped: list[str]
) -> Any:
    """A buffer of base poses only (joints at neutral), used to interpolate the base; a sample
    kinechain refuses (no rotation in its quaternion, two poses at one stamp) is reported in
    ``dropped`` and left out, as joint states are."""
    from kinechain.sensing.timebuffer import StateBuffer
    from kinechain.transform import Transform

    bb = StateBuffer(robot, window=window, check_limits=False)
    neutral = robot.values()
    for t, xyz, q in samples:
        try:
            T = Transform.from_xyz_quat(xyz, q, to_frame=odom_frame, from_frame=robot.base_frame)
            bb.add(t, neutral, base_pose=T)
        except KinechainError as exc:
            dropped.append(f"base pose at {t:.9f} s: {exc}")
    return bb


def _base(path: Any, robot: Any, topic: str, odom_frame: str, child: str | None,
          window: float, dropped: list[str]) -> tuple[Any, int, float]:  # fmt: skip
    """``(base buffer, base samples, window [s])`` from a /tf or Odometry topic."""
    child = child or robot.base_frame
    bt, bs = read_base(path, topic, odom_frame, child)
    if not bs:
        raise ConfigurationError(
            f'"{topic}" has no pose of "{child}" in "{odom_frame}"; set odom_frame= '
            "and base_child_frame= to the frame ids the log uses"
        )
    window = max(window, float(bt[-1] - bt[0]) + WINDOW_MARGIN_S)
    return _base_buffer(robot, bs, odom_frame, window, dropped), len(bs), window


def read_joint_states(
    path: str | os.PathLike[str],
    robot: Any,
    topic: str = "/joint_states",
    *,
    base_topic: str | None = None,
    odom_frame: str = "odom",
    base_child_frame: str | None = None,
    check_limits: bool = True,
) -> JointStateLog:
    """Fill a :class:`~kinechain.sensing.timebuffer.StateBuffer` from a ROS 2 MCAP log.

    ``topic``: the ``sensor_msgs/msg/JointState`` topic; messages may name a subset of the
    joints (values carry forward), messages sharing a stamp are merged. ``base_topic``:
    optional ``/tf`` or an odometry topic placing the base in ``odom_frame``
    (``header.frame_id``); ``base_child_frame``: its ``child_frame_id`` (default the base
    frame). ``check_limits``: refuse joint values outside the URDF limits (reported,
    not stored). With a base topic, joint states outside the span of the base poses are
    dropped (reported): their base pose is unknown.

    Raises ConfigurationError (no such file, not an MCAP log, no JointState on ``topic``,
    a base topic of another type, no base pose for the base frame) and
    MissingDependencyError (``mcap-ros2-support`` is not installed).
    """
    from kinechain.sensing.timebuffer import StateBuffer

    samples, count, seen, extra, dropped = joint_samples(path, robot, topic)
    if not samples:
        raise ConfigurationError(
            f'"{os.fspath(path)}" has no {JOINT_STATE} messages on topic "{topic}"; '
            "pass topic= the joint-state topic of the log"
        )
    window = (samples[-1][0] - samples[0][0]) + WINDOW_MARGIN_S
    base, n_base = None, 0
    if base_topic is not None:
        base, n_base, window = _base(
            path, robot, base_topic, odom_frame, base_child_frame, window, dropped
        )
    buf = StateBuffer(robot, window=window, check_limits=check_limits)
    for t, v in samples:
        try:
            pose = base.configuration_at(t).base_pose if base is not None else None
            buf.add(t, v, base_pose=pose)
        except KinechainError as exc:
            dropped.append(f"{topic} at {t:.9f} s: {exc}")
    missing = tuple(n for n in robot.joint_names if n not in seen)
    return JointStateLog(buf, count, missing, tuple(sorted(extra)), n_base, tuple(dropped))
