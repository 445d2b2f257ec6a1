"""Reading ROS 2 MCAP logs without ROS: decoded messages, stamps, base poses, joint
states and PointStamped detections.

Stamps are ``sec + nanosec * 1e-9`` seconds in float64: about 0.24 us resolution for
stamps near 1.7e9 s (Unix time today), far below any joint-state period.
"""

from __future__ import annotations

import os
from collections.abc import Iterator
from typing import Any

import numpy as np

from kinechain.dataset.deps import need
from kinechain.errors import ConfigurationError, KinechainError

__all__ = [
    "JOINT_STATE",
    "ODOMETRY",
    "POINT",
    "TF",
    "detections",
    "joint_samples",
    "messages",
    "read_base",
    "stamp",
]

JOINT_STATE = "sensor_msgs/msg/JointState"
TF = "tf2_msgs/msg/TFMessage"
ODOMETRY = "nav_msgs/msg/Odometry"
POINT = "geometry_msgs/msg/PointStamped"


def messages(path: str | os.PathLike[str], topics: list[str]) -> Iterator[tuple[str, Any]]:
    """``(schema name, decoded message)`` of ``topics``, in log-time order."""
    reader = need("mcap.reader", "logs")
    decoder = need("mcap_ros2.decoder", "logs")
    p = os.fspath(path)
    if not os.path.isfile(p):
        raise ConfigurationError(f'MCAP log "{p}" does not exist or is not a file')
    with open(p, "rb") as f:
        try:
            mcap = reader.make_reader(f, decoder_factories=[decoder.DecoderFactory()])
            for schema, _channel, _message, msg in mcap.iter_decoded_messages(
                topics=topics, log_time_order=True
            ):
                yield schema.name, msg
        except KinechainError:
            raise
        except Exception as exc:  # the mcap readers raise their own exception types
            raise ConfigurationError(f'"{p}" is not a readable MCAP log: {exc}') from None


def stamp(header: Any) -> float:
    """A ROS header's stamp [s]."""
    return float(header.stamp.sec) + float(header.stamp.nanosec) * 1e-9


def _sample(header: Any, t: Any, q: Any) -> tuple[float, np.ndarray, np.ndarray]:
    return stamp(header), np.array([t.x, t.y, t.z]), np.array([q.x, q.y, q.z, q.w])


def read_base(
    path: str | os.PathLike[str], topic: str, odom_frame: str, child: str
) -> tuple[np.ndarray, list[tuple[float, np.ndarray, np.ndarray]]]:
    """Base samples ``(stamp, xyz [m], quat_xyzw)`` of ``T_odom_child`` from /tf or Odometry."""
    out: list[tuple[float, np.ndarray, np.ndarray]] = []
    for kind, msg in messages(path, [topic]):
        if kind == TF:
            for tr in msg.transforms:
                if tr.header.frame_id == odom_frame and tr.child_frame_id == child:
                    out.append(_sample(tr.header, tr.transform.translation, tr.transform.rotation))
        elif kind == ODOMETRY:
            if msg.header.frame_id == odom_frame and msg.child_frame_id == child:
                pose = msg.pose.pose
                out.append(_sample(msg.header, pose.position, pose.orientation))
        else:
            raise ConfigurationError(
                f'base_topic "{topic}" carries {kind}; give a {TF} topic (/tf) or a {ODOMETRY} topic'
            )
    out.sort(key=lambda r: r[0])
    return np.array([r[0] for r in out]), out


def joint_samples(
    path: str | os.PathLike[str], robot: Any, topic: str
) -> tuple[list[tuple[float, np.ndarray]], int, set[str], set[str], list[str]]:
    """Joint values per distinct stamp (messages at one stamp merged; values carried
    forward): ``(samples, messages read, names seen, names not joints, dropped lines)``.
    A mimic joint's published value is not stored (kinechain derives it from its leader) and
    is not reported as a name the robot lacks."""
    index = {n: k for k, n in enumerate(robot.joint_names)}
    mimics = set(robot.mimic_joint_names)
    current = np.asarray(robot.values(), dtype=float).copy()
    seen: set[str] = set()
    extra: set[str] = set()
    dropped: list[str] = []
    by_stamp: dict[float, np.ndarray] = {}
    msgs = sorted(
        ((stamp(msg.header), msg) for kind, msg in messages(path, [topic]) if kind == JOINT_STATE),
        key=lambda r: r[0],
    )
    for t, msg in msgs:
        names, pos = list(msg.name), list(msg.position)
        if len(pos) != len(names):
            dropped.append(
                f"{topic} at {t:.9f} s: {len(names)} names but {len(pos)} positions; skipped"
            )
            continue
        for name, value in zip(names, pos):
            k = index.get(name)
            if k is None:
                if name not in mimics:
                    extra.add(name)
            else:
                current[k] = float(value)
                seen.add(name)
        by_stamp[t] = current.copy()
    return sorted(by_stamp.items()), len(msgs), seen, extra, dropped


def detections(
    path: str | os.PathLike[str], topic: str
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    """``(stamps (N,) [s], points (N, 3) [m], frame ids)`` of a PointStamped topic."""
    stamps, points, frames = [], [], []
    for kind, msg in messages(path, [topic]):
        if kind != POINT:
            raise ConfigurationError(
                f'detection topic "{topic}" carries {kind}; it must carry {POINT}'
            )
        stamps.append(stamp(msg.header))
        points.append((msg.point.x, msg.point.y, msg.point.z))
        frames.append(msg.header.frame_id)
    return np.array(stamps, float), np.array(points, float).reshape(-1, 3), frames
