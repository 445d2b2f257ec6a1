"""Joint states of a ROS 2 MCAP log in a StateBuffer, with an optional moving base."""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import Any

from kinechain.errors import ConfigurationError, KinechainError
from kinechain.logs.mcap_reading import (
    JOINT_STATE,
    ODOMETRY,
    TF,
    check_topic,
    joint_samples,
    read_base,
    topics,
)

__all__ = ["JointStateLog", "LogTopics", "read_joint_states"]

#: Extra time a log's buffer keeps beyond the log's span [s].
WINDOW_MARGIN_S = 1.0


@dataclass(frozen=True)
class LogTopics:
    """Where a log keeps the robot's states: its topics and frame ids (as
    :func:`read_joint_states` takes them).

    Attributes:
        joint_topic: the ``sensor_msgs/msg/JointState`` topic.
        base_topic: an optional ``/tf`` or ``nav_msgs/msg/Odometry`` topic placing the base
            in ``odom_frame``; ``None``: the base does not move.
        odom_frame: the base pose's ``header.frame_id``.
        base_child_frame: its ``child_frame_id`` (default the robot's base frame).
    """

    joint_topic: str = "/joint_states"
    base_topic: str | None = None
    odom_frame: str = "odom"
    base_child_frame: str | None = None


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
        late_joints: joints first named after the first stored state: the states before
            hold them at neutral (a joint carries its last value forward only once set).
    """

    buffer: Any
    messages: int
    missing_joints: tuple[str, ...]
    extra_names: tuple[str, ...]
    base_samples: int = 0
    dropped: tuple[str, ...] = field(default=())
    late_joints: tuple[str, ...] = field(default=())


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
    bt, bs = read_base(path, topic, odom_frame, child, dropped)
    if not bs:
        check_topic(path, topic, "base_topic", (TF, ODOMETRY))
        raise ConfigurationError(
            f'"{topic}" has no pose of "{child}" in "{odom_frame}"; set odom_frame= '
            "and base_child_frame= to the frame ids the log uses"
        )
    window = max(window, float(bt[-1] - bt[0]) + WINDOW_MARGIN_S)
    return _base_buffer(robot, bs, odom_frame, window, dropped), len(bs), window


def _no_samples(path: Any, topic: str, count: int, dropped: list[str]) -> None:
    """Raise the ConfigurationError for a joint topic that gave no state: not in the log,
    of another type, or with every message skipped."""
    if count:
        raise ConfigurationError(
            f'none of the {count} {JOINT_STATE} messages on "{topic}" could be stored: '
            + "; ".join(dropped[:3])
            + (f" (and {len(dropped) - 3} more)" if len(dropped) > 3 else "")
        )
    check_topic(path, topic, "topic", (JOINT_STATE,))
    fit = [t for t, k in topics(path).items() if k == JOINT_STATE]
    raise ConfigurationError(
        f'"{os.fspath(path)}" has no {JOINT_STATE} messages on topic "{topic}"; '
        f"pass topic= the joint-state topic of the log ({JOINT_STATE} topics: {fit})"
    )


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
    dropped (reported): their base pose is unknown. Also skipped and reported in
    ``dropped``: a message whose ``header.stamp`` is malformed (``nanosec`` >= 1e9), with a
    non-finite position, naming a joint twice with two positions, contradicting another
    message at its stamp, or naming no joint (an empty name list; messages naming only
    names that are not joints are counted in one line).

    Raises ConfigurationError (no such file, not an MCAP log, a topic that is not in the
    log (the message lists its topics), no JointState on ``topic`` or none that could be
    stored, a base topic of another type, no base pose for the base frame) and
    MissingDependencyError (``mcap-ros2-support`` is not installed).
    """
    from kinechain.sensing.timebuffer import StateBuffer

    samples, count, seen, extra, dropped = joint_samples(path, robot, topic)
    if not samples:
        _no_samples(path, topic, count, dropped)
    window = (samples[-1][0] - samples[0][0]) + WINDOW_MARGIN_S
    base, n_base = None, 0
    if base_topic is not None:
        base, n_base, window = _base(
            path, robot, base_topic, odom_frame, base_child_frame, window, dropped
        )
    buf = StateBuffer(robot, window=window, check_limits=check_limits)
    for t, v in samples:
        try:
            pose = base.at(t).base_pose if base is not None else None
            buf.add(t, v, base_pose=pose)
        except KinechainError as exc:
            dropped.append(f"{topic} at {t:.9f} s: {exc}")
    missing = tuple(n for n in robot.joint_names if n not in seen)
    t0 = buf.oldest if len(buf) else samples[0][0]
    late = tuple(n for n in robot.joint_names if n in seen and seen[n] > t0)
    return JointStateLog(buf, count, missing, tuple(sorted(extra)), n_base, tuple(dropped), late)
