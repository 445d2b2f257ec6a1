"""Reading ROS 2 MCAP logs without ROS: decoded messages, stamps, base poses, joint
states and PointStamped detections.

Stamps are ``sec + nanosec * 1e-9`` seconds in float64: about 0.24 us resolution for
stamps near 1.7e9 s (Unix time today), far below any joint-state period.
"""

from __future__ import annotations

import math
import os
from collections.abc import Iterator
from typing import Any

import numpy as np

from kinechain.checks import path_text
from kinechain.dataset.deps import need
from kinechain.errors import ConfigurationError, KinechainError, TimestampError
from kinechain.logs.shapes import check_message

__all__ = [
    "FOREIGN",
    "JOINT_STATE",
    "ODOMETRY",
    "POINT",
    "TF",
    "check_topic",
    "detections",
    "joint_samples",
    "log_path",
    "message_values",
    "messages",
    "read_base",
    "stamp",
    "stamped",
    "topics",
]

JOINT_STATE = "sensor_msgs/msg/JointState"
TF = "tf2_msgs/msg/TFMessage"
ODOMETRY = "nav_msgs/msg/Odometry"
POINT = "geometry_msgs/msg/PointStamped"


def log_path(path: Any) -> str:
    """``path`` as a string; a ConfigurationError for what is not a path or not a file."""
    p = path_text(path, ConfigurationError, "the MCAP log must be a path, got {type} {value}")
    if not os.path.isfile(p):
        raise ConfigurationError(f'MCAP log "{p}" does not exist or is not a file')
    return p


def messages(path: str | os.PathLike[str], topics: list[str]) -> Iterator[tuple[str, Any]]:
    """``(schema name, decoded message)`` of ``topics``, in log-time order. A schema whose
    definition lacks the fields its name promises is a ConfigurationError
    (:func:`~kinechain.logs.shapes.check_message`, once per schema)."""
    reader = need("mcap.reader", "logs")
    decoder = need("mcap_ros2.decoder", "logs")
    p = log_path(path)
    checked: set[int] = set()
    with open(p, "rb") as f:
        try:
            mcap = reader.make_reader(f, decoder_factories=[decoder.DecoderFactory()])
            for schema, channel, _message, msg in mcap.iter_decoded_messages(
                topics=topics, log_time_order=True
            ):
                if schema.id not in checked and check_message(schema.name, msg, channel.topic):
                    checked.add(schema.id)
                yield schema.name, msg
        except KinechainError:
            raise
        except Exception as exc:  # the mcap readers raise their own exception types
            raise ConfigurationError(f'"{p}" is not a readable MCAP log: {exc}') from None


def topics(path: str | os.PathLike[str]) -> dict[str, str]:
    """``topic -> schema name`` of every channel of the log (from its summary; a log
    without one is read through)."""
    reader = need("mcap.reader", "logs")
    p = log_path(path)
    with open(p, "rb") as f:
        try:
            mcap = reader.make_reader(f)
            summary = mcap.get_summary()
            if summary is not None:
                schemas = {k: v.name for k, v in summary.schemas.items()}
                chans = summary.channels.values()
                return {c.topic: schemas.get(c.schema_id, "") for c in chans}
            return {c.topic: s.name if s else "" for s, c, _ in mcap.iter_messages()}
        except Exception as exc:  # the mcap readers raise their own exception types
            raise ConfigurationError(f'"{p}" is not a readable MCAP log: {exc}') from None


def check_topic(
    path: str | os.PathLike[str], topic: str, what: str, kinds: tuple[str, ...]
) -> None:
    """Raise a ConfigurationError when ``topic`` is not a topic of the log: a typo would
    otherwise read as a log without such messages. The message lists the log's topics and
    those that carry ``kinds``."""
    have = topics(path)
    if topic in have:
        return
    fit = [t for t, k in have.items() if k in kinds]
    hint = (
        f"{what}= names a {' or '.join(kinds)} topic; in this log: {fit}"
        if fit
        else f"the log has no {' or '.join(kinds)} topic"
    )
    raise ConfigurationError.for_name(
        topic, f'the MCAP log "{os.fspath(path)}"', sorted(have), kind="topic", hint=hint
    )


def stamp(header: Any) -> float:
    """A ROS header's stamp [s]; a TimestampError for a ``nanosec`` of 1e9 or more (a
    malformed stamp: ``builtin_interfaces/Time`` keeps it below one second)."""
    if not 0 <= header.stamp.nanosec < 1_000_000_000:
        raise TimestampError(
            f"header.stamp nanosec = {header.stamp.nanosec} is not within [0, 1e9): a "
            "malformed stamp (sec holds whole seconds, nanosec the rest)"
        )
    return float(header.stamp.sec) + float(header.stamp.nanosec) * 1e-9


def stamped(
    path: str | os.PathLike[str], topic: str, kind: str, dropped: list[str]
) -> tuple[list[tuple[float, Any]], int]:
    """``([(stamp, message)] sorted by stamp, messages of kind read)`` of ``topic``; a
    message with a malformed stamp is left out and reported in ``dropped``."""
    out: list[tuple[float, Any]] = []
    count = 0
    for k, msg in messages(path, [topic]):
        if k != kind:
            continue
        count += 1
        try:
            out.append((stamp(msg.header), msg))
        except TimestampError as exc:
            dropped.append(f"{topic} message #{count - 1}: {exc}; skipped")
    out.sort(key=lambda r: r[0])
    return out, count


def _sample(header: Any, t: Any, q: Any) -> tuple[float, np.ndarray, np.ndarray]:
    return stamp(header), np.array([t.x, t.y, t.z]), np.array([q.x, q.y, q.z, q.w])


def read_base(
    path: str | os.PathLike[str], topic: str, odom_frame: str, child: str,
    dropped: list[str] | None = None,
) -> tuple[np.ndarray, list[tuple[float, np.ndarray, np.ndarray]]]:  # fmt: skip
    """Base samples ``(stamp, xyz [m], quat_xyzw)`` of ``T_odom_child`` from /tf or Odometry;
    a pose with a malformed stamp is left out and reported in ``dropped``."""
    out: list[tuple[float, np.ndarray, np.ndarray]] = []
    dropped = [] if dropped is None else dropped
    for kind, msg in messages(path, [topic]):
        if kind == TF:
            poses = [
                (tr.header, tr.transform.translation, tr.transform.rotation)
                for tr in msg.transforms
                if tr.header.frame_id == odom_frame and tr.child_frame_id == child
            ]
        elif kind == ODOMETRY:
            pose = msg.pose.pose
            ok = msg.header.frame_id == odom_frame and msg.child_frame_id == child
            poses = [(msg.header, pose.position, pose.orientation)] if ok else []
        else:
            raise ConfigurationError(
                f'base_topic "{topic}" carries {kind}; give a {TF} topic (/tf) or a {ODOMETRY} topic'
            )
        for header, t, q in poses:
            try:
                out.append(_sample(header, t, q))
            except TimestampError as exc:
                dropped.append(f"base pose on {topic}: {exc}; skipped")
    out.sort(key=lambda r: r[0])
    return np.array([r[0] for r in out]), out


#: Why :func:`message_values` skips a message that sets no joint but names others.
FOREIGN = "names no joint of the robot"


def message_values(
    names: list[str], pos: list[float], index: dict[str, int], mimics: set[str], extra: set[str]
) -> tuple[dict[int, float], str]:
    """``(joint index -> value, "")`` that one JointState message sets, or ``({}, why)`` it
    is skipped: names and positions of different lengths, a non-finite position, a joint
    named twice with two values, no name of a joint (``FOREIGN``; an empty name list).
    Names that are not joints (mimic joints aside) are added to ``extra``."""
    if len(pos) != len(names):
        return {}, f"{len(names)} names but {len(pos)} positions"
    values: dict[int, float] = {}
    for name, value in zip(names, pos):
        k = index.get(name)
        if k is None:
            if name not in mimics:
                extra.add(name)
            continue
        v = float(value)
        if not math.isfinite(v):
            return {}, f'joint "{name}" has position {v}; positions must be finite'
        if k in values and values[k] != v:
            return {}, (
                f'joint "{name}" is named twice, with positions {values[k]!r} and {v!r}; '
                "which one holds is unknown"
            )
        values[k] = v
    if not values:
        return {}, FOREIGN if names else "an empty name list (no joint set)"
    return values, ""


def _clash(values: dict[int, float], earlier: dict[int, float], names: tuple[str, ...]) -> str:
    """Why a message contradicts an earlier one at the same stamp, or ``""``."""
    for k, v in values.items():
        if k in earlier and earlier[k] != v:
            return (
                f'joint "{names[k]}" has position {v!r} here and {earlier[k]!r} in an earlier '
                "message at the same stamp; two states at one instant contradict each other"
            )
    return ""


def joint_samples(
    path: str | os.PathLike[str], robot: Any, topic: str
) -> tuple[list[tuple[float, np.ndarray]], int, dict[str, float], set[str], list[str]]:
    """Joint values per distinct stamp (messages at one stamp merged; values carried
    forward): ``(samples, messages read, joint -> stamp it was first set [s], names not
    joints, dropped lines)``.
    A mimic joint's published value is not stored (kinechain derives it from its leader) and
    is not reported as a name the robot lacks. A message :func:`message_values` refuses,
    or one contradicting another at its stamp, is skipped with a line in ``dropped``;
    messages setting no joint are counted in one line."""
    index = {n: k for k, n in enumerate(robot.joint_names)}
    mimics = set(robot.layout.mimic_joint_names)
    current = np.asarray(robot.values(), dtype=float).copy()
    seen: dict[str, float] = {}
    extra: set[str] = set()
    dropped: list[str] = []
    by_stamp: dict[float, np.ndarray] = {}
    msgs, count = stamped(path, topic, JOINT_STATE, dropped)
    foreign: list[float] = []
    last, at_stamp = math.nan, {}
    for t, msg in msgs:
        values, why = message_values(list(msg.name), list(msg.position), index, mimics, extra)
        at_stamp = at_stamp if t == last else {}
        why = why or _clash(values, at_stamp, tuple(robot.joint_names))
        if why == FOREIGN:
            foreign.append(t)
            continue
        if why:
            dropped.append(f"{topic} at {t:.9f} s: {why}; skipped")
            continue
        last = t
        at_stamp.update(values)
        for k, v in values.items():
            current[k] = v
            seen.setdefault(robot.joint_names[k], t)
        by_stamp[t] = current.copy()
    if foreign:
        dropped.append(
            f"{topic}: {len(foreign)} message(s) named no joint of {robot.name} (first at "
            f"{foreign[0]:.9f} s; names not joints: {sorted(extra)}); not stored"
        )
    return sorted(by_stamp.items()), count, seen, extra, dropped


def detections(
    path: str | os.PathLike[str], topic: str
) -> tuple[np.ndarray, np.ndarray, list[str], list[str | None]]:
    """``(stamps (N,) [s], points (N, 3) [m], frame ids, problems)`` of a PointStamped
    topic; a message with a malformed stamp has a NaN stamp and its reason in
    ``problems`` (``None`` elsewhere). A topic that is not in the log is refused."""
    stamps, points, frames, problems = [], [], [], []
    for kind, msg in messages(path, [topic]):
        if kind != POINT:
            raise ConfigurationError(
                f'detection topic "{topic}" carries {kind}; it must carry {POINT}'
            )
        try:
            stamps.append(stamp(msg.header))
            problems.append(None)
        except TimestampError as exc:
            stamps.append(math.nan)
            problems.append(str(exc))
        points.append((msg.point.x, msg.point.y, msg.point.z))
        frames.append(msg.header.frame_id)
    if not stamps:
        check_topic(path, topic, "detections", (POINT,))
    return np.array(stamps, float), np.array(points, float).reshape(-1, 3), frames, problems
