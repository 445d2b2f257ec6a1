"""ROS 2 logs (MCAP) without a ROS install: joint states into a buffer, detections resolved.

Optional extra ``kinechain[logs]`` (``mcap``, ``mcap-ros2-support``, ``pyarrow``),
imported inside the functions.

* :func:`read_joint_states` fills a :class:`~kinechain.sensing.timebuffer.StateBuffer` from the
  ``sensor_msgs/msg/JointState`` messages of a topic, mapping their ``name`` entries
  onto the robot's joints (names the robot lacks, and joints no message sets, are
  reported), and optionally a moving base from ``tf2_msgs/msg/TFMessage`` (``/tf``) or
  ``nav_msgs/msg/Odometry``: the base pose ``T_<odom>_<base_frame>`` is interpolated
  (SLERP and linear) at each joint-state stamp.
* :func:`resolve_log` resolves every ``geometry_msgs/msg/PointStamped`` of a detection
  topic (``header.frame_id`` = the sensor) at its own ``header.stamp``: one row per
  detection with ``stamp`` [s], ``x, y, z`` [m, target frame, default the base frame],
  ``round_trip_error`` [m], ``gap`` [s], ``trusted`` and ``error``. A detection the
  buffer cannot answer (stamped before the first or after the last state, or in
  another frame) is a row with NaN coordinates and its message, never fatal.

Stamps are ``sec + nanosec * 1e-9`` seconds in float64: about 0.24 us resolution for
stamps near 1.7e9 s (Unix time today), far below any joint-state period.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from kinechain.errors import ConfigurationError, KinechainError

from .dataset import _need, resolve_rows

if TYPE_CHECKING:  # pragma: no cover
    from kinechain.robot.model import Robot
    from kinechain.sensing.timebuffer import StateBuffer

__all__ = ["JointStateLog", "LogResolution", "read_joint_states", "resolve_log", "LOG_COLUMNS"]

#: The columns of :func:`resolve_log`'s table, in order.
LOG_COLUMNS = ("stamp", "x", "y", "z", "round_trip_error", "gap", "trusted", "error")

#: Extra time a log's buffer keeps beyond the log's span [s].
_WINDOW_MARGIN_S = 1.0

_JOINT_STATE = "sensor_msgs/msg/JointState"
_TF = "tf2_msgs/msg/TFMessage"
_ODOMETRY = "nav_msgs/msg/Odometry"
_POINT = "geometry_msgs/msg/PointStamped"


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

    buffer: StateBuffer
    messages: int
    missing_joints: tuple[str, ...]
    extra_names: tuple[str, ...]
    base_samples: int = 0
    dropped: tuple[str, ...] = field(default=())


@dataclass(frozen=True, eq=False)
class LogResolution:
    """Detections of a log resolved at their stamps.

    Attributes:
        columns: ``LOG_COLUMNS`` -> arrays, one entry per detection, in log order.
        frame: the frame ``x, y, z`` are in. sensor: the sensor they came from.
        states: the :class:`JointStateLog` used.
        problems: one line per detection not resolved (``error`` of its row).
    """

    columns: dict[str, Any]
    frame: str
    sensor: str
    states: JointStateLog
    problems: tuple[str, ...]

    def __len__(self) -> int:
        return len(self.columns["stamp"])

    def to_arrow(self) -> Any:
        """The table as a ``pyarrow.Table`` (metadata: frame, sensor, units)."""
        pa = _need("pyarrow", "logs")
        table = pa.table({k: self.columns[k] for k in LOG_COLUMNS})
        meta = {
            "kinechain.frame": self.frame,
            "kinechain.sensor": self.sensor,
            "kinechain.units": "stamp [s], x y z [m], round_trip_error [m], gap [s]",
        }
        return table.replace_schema_metadata(meta)

    def write_parquet(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_arrow` to ``path`` (Parquet)."""
        pq = _need("pyarrow.parquet", "logs")
        pq.write_table(self.to_arrow(), os.fspath(path))


def _messages(path: str | os.PathLike[str], topics: list[str]) -> Any:
    """``(schema name, decoded message)`` of ``topics``, in log-time order."""
    reader = _need("mcap.reader", "logs")
    decoder = _need("mcap_ros2.decoder", "logs")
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


def _stamp(header: Any) -> float:
    return float(header.stamp.sec) + float(header.stamp.nanosec) * 1e-9


def _read_base(
    path: str | os.PathLike[str], topic: str, odom_frame: str, child: str
) -> tuple[np.ndarray, list[tuple[float, np.ndarray, np.ndarray]]]:
    """Base samples ``(stamp, xyz, quat_xyzw)`` of ``T_odom_child`` from /tf or Odometry."""
    out: list[tuple[float, np.ndarray, np.ndarray]] = []
    for kind, msg in _messages(path, [topic]):
        if kind == _TF:
            for tr in msg.transforms:
                if tr.header.frame_id == odom_frame and tr.child_frame_id == child:
                    t, q = tr.transform.translation, tr.transform.rotation
                    out.append(
                        (
                            _stamp(tr.header),
                            np.array([t.x, t.y, t.z]),
                            np.array([q.x, q.y, q.z, q.w]),
                        )
                    )
        elif kind == _ODOMETRY:
            if msg.header.frame_id == odom_frame and msg.child_frame_id == child:
                p, q = msg.pose.pose.position, msg.pose.pose.orientation
                out.append(
                    (_stamp(msg.header), np.array([p.x, p.y, p.z]), np.array([q.x, q.y, q.z, q.w]))
                )
        else:
            raise ConfigurationError(
                f'base_topic "{topic}" carries {kind}; give a {_TF} topic (/tf) or a {_ODOMETRY} topic'
            )
    out.sort(key=lambda r: r[0])
    return np.array([r[0] for r in out]), out


def _base_buffer(robot: Robot, samples: list[Any], odom_frame: str, window: float) -> StateBuffer:
    """A buffer of base poses only (joints at neutral), used to interpolate the base."""
    from kinechain.sensing.timebuffer import StateBuffer
    from kinechain.transform import Transform

    bb = StateBuffer(robot, window=window, check_limits=False)
    neutral = robot.values()
    for t, xyz, q in samples:
        T = Transform.from_xyz_quat(xyz, q, to_frame=odom_frame, from_frame=robot.base_frame)
        bb.add(t, neutral, base_pose=T)
    return bb


def _joint_samples(
    path: str | os.PathLike[str], robot: Robot, topic: str
) -> tuple[list[tuple[float, np.ndarray]], int, set[str], set[str], list[str]]:
    """Joint values per distinct stamp (messages at one stamp merged; values carried forward)."""
    index = {n: k for k, n in enumerate(robot.joint_names)}
    current = np.asarray(robot.values(), dtype=float).copy()
    seen: set[str] = set()
    extra: set[str] = set()
    dropped: list[str] = []
    by_stamp: dict[float, np.ndarray] = {}
    count = 0
    msgs = sorted(
        ((_stamp(msg.header), msg) for kind, msg in _messages(path, [topic])
         if kind == _JOINT_STATE),
        key=lambda r: r[0],
    )  # fmt: skip
    for t, msg in msgs:
        count += 1
        names, pos = list(msg.name), list(msg.position)
        if len(pos) != len(names):
            dropped.append(
                f"{topic} at {t:.9f} s: {len(names)} names but {len(pos)} positions; skipped"
            )
            continue
        for name, value in zip(names, pos):
            k = index.get(name)
            if k is None:
                extra.add(name)
            else:
                current[k] = float(value)
                seen.add(name)
        by_stamp[t] = current.copy()
    return sorted(by_stamp.items()), count, seen, extra, dropped


def read_joint_states(
    path: str | os.PathLike[str],
    robot: Robot,
    topic: str = "/joint_states",
    *,
    base_topic: str | None = None,
    odom_frame: str = "odom",
    base_child_frame: str | None = None,
    check_limits: bool = True,
) -> JointStateLog:
    """Fill a :class:`~kinechain.sensing.timebuffer.StateBuffer` from a ROS 2 MCAP log.

    Args:
        path: the ``.mcap`` file.
        robot: the robot whose joints the JointState names refer to.
        topic: the ``sensor_msgs/msg/JointState`` topic. Messages may name a subset of
            the joints (values carry forward); messages sharing a stamp are merged.
        base_topic: optional ``/tf`` (``tf2_msgs/msg/TFMessage``) or an odometry topic
            (``nav_msgs/msg/Odometry``) placing the base in ``odom_frame``.
        odom_frame: the outer frame of the base pose (``header.frame_id``).
        base_child_frame: the base's ``child_frame_id`` (default ``robot.base_frame``).
        check_limits: refuse joint values outside the URDF limits (reported, not stored).

    Returns:
        A :class:`JointStateLog`. With a base topic, joint states outside the span
        of the base poses are dropped (reported): their base pose is unknown.

    Raises:
        ConfigurationError: no such file, not an MCAP log, no JointState on ``topic``,
        a base topic of another message type, no base pose for the base frame.
        MissingDependencyError: ``mcap-ros2-support`` is not installed.
    """
    from kinechain.sensing.timebuffer import StateBuffer

    samples, count, seen, extra, dropped = _joint_samples(path, robot, topic)
    if not samples:
        raise ConfigurationError(
            f'"{os.fspath(path)}" has no {_JOINT_STATE} messages on topic "{topic}"; '
            "pass topic= the joint-state topic of the log"
        )
    t_first, t_last = samples[0][0], samples[-1][0]
    window = (t_last - t_first) + _WINDOW_MARGIN_S
    base = None
    n_base = 0
    if base_topic is not None:
        child = base_child_frame or robot.base_frame
        bt, bs = _read_base(path, base_topic, odom_frame, child)
        if not bs:
            raise ConfigurationError(
                f'"{base_topic}" has no pose of "{child}" in "{odom_frame}"; set odom_frame= '
                "and base_child_frame= to the frame ids the log uses"
            )
        n_base = len(bs)
        window = max(window, float(bt[-1] - bt[0]) + _WINDOW_MARGIN_S)
        base = _base_buffer(robot, bs, odom_frame, window)
    buf = StateBuffer(robot, window=window, check_limits=check_limits)
    for t, v in samples:
        try:
            pose = base.configuration_at(t).base_pose if base is not None else None
            buf.add(t, v, base_pose=pose)
        except KinechainError as exc:
            dropped.append(f"{topic} at {t:.9f} s: {exc}")
    missing = tuple(n for n in robot.joint_names if n not in seen)
    return JointStateLog(buf, count, missing, tuple(sorted(extra)), n_base, tuple(dropped))


def _detections(
    path: str | os.PathLike[str], topic: str
) -> tuple[np.ndarray, np.ndarray, list[str]]:
    stamps, points, frames = [], [], []
    for kind, msg in _messages(path, [topic]):
        if kind != _POINT:
            raise ConfigurationError(
                f'detection topic "{topic}" carries {kind}; it must carry {_POINT}'
            )
        stamps.append(_stamp(msg.header))
        points.append((msg.point.x, msg.point.y, msg.point.z))
        frames.append(msg.header.frame_id)
    return np.array(stamps, float), np.array(points, float).reshape(-1, 3), frames


def resolve_log(
    path: str | os.PathLike[str],
    robot: Robot,
    *,
    sensor: str,
    detections: str,
    joint_topic: str = "/joint_states",
    base_topic: str | None = None,
    odom_frame: str = "odom",
    base_child_frame: str | None = None,
    target: str | None = None,
    check_limits: bool = True,
) -> LogResolution:
    """Resolve every ``PointStamped`` on ``detections`` at its own ``header.stamp``.

    Args:
        path: the ``.mcap`` file.
        robot: the robot; ``sensor`` must be attached to it.
        sensor: the sensor whose frame the points are in (``header.frame_id``).
        detections: the ``geometry_msgs/msg/PointStamped`` topic (points in metres).
        joint_topic, base_topic, odom_frame, base_child_frame, check_limits: as
            :func:`read_joint_states`.
        target: the frame to resolve into (default the base frame); with a base topic,
            ``odom_frame`` too.

    Returns:
        A :class:`LogResolution`, one row per detection in log order; rows not
        resolved carry NaN coordinates, ``trusted=False`` and their reason in ``error``
        (also listed in ``problems``).

    Raises:
        SensorError: unknown sensor. FrameNotFoundError: unknown target.
        ConfigurationError: as :func:`read_joint_states`; a detection topic of another type.
    """
    if sensor not in robot.sensors:
        robot.resolve(np.zeros(3), sensor=sensor)  # SensorError with suggestions
    states = read_joint_states(
        path, robot, joint_topic, base_topic=base_topic, odom_frame=odom_frame,
        base_child_frame=base_child_frame, check_limits=check_limits,
    )  # fmt: skip
    stamps, points, frames = _detections(path, detections)
    in_sensor = np.array([f == sensor for f in frames], bool)
    n = len(stamps)
    cols = resolve_rows(
        robot, states.buffer, points[in_sensor], stamps[in_sensor], sensor=sensor, target=target
    )
    out: dict[str, Any] = {"stamp": stamps}
    for k in LOG_COLUMNS[1:]:
        full = np.full(n, None, dtype=object) if k == "error" else np.full(n, np.nan)
        if k == "trusted":
            full = np.zeros(n, bool)
        full[in_sensor] = cols[k]
        out[k] = full
    for i in np.flatnonzero(~in_sensor).tolist():
        out["error"][i] = (
            f'detection frame_id "{frames[i]}" is not the sensor "{sensor}"; resolve it with '
            "the sensor whose frame it is in"
        )
    out["error"] = out["error"].tolist()
    problems = tuple(
        f"{detections} #{i} at {stamps[i]:.9f} s: {e}" for i, e in enumerate(out["error"]) if e
    )
    frame = target or robot.base_frame
    return LogResolution(out, frame, sensor, states, problems)
