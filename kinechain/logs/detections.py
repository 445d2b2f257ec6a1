"""Every PointStamped of a ROS 2 MCAP log resolved at its own ``header.stamp``.

One row per detection, in log order: ``index`` (the message's place on the detection
topic, from 0), ``stamp`` [s], ``frame_id`` and ``point_x, point_y, point_z`` [m, in
``frame_id``] as the message holds them (so results join back to the log), ``x, y, z``
[m, target frame, default the base frame], ``round_trip_error`` [m], ``gap`` [s],
``trusted`` and ``error``. A detection the buffer cannot answer (stamped before the first
or after the last state, or in another frame) is a row with NaN coordinates and its
message, never fatal.
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.checks import path_text
from kinechain.dataset.deps import need
from kinechain.dataset.detections import resolve_rows
from kinechain.dataset.writing import remove_stale, write_atomically
from kinechain.errors import ConfigurationError, OutputPathError
from kinechain.logs.mcap_reading import detections as read_detections
from kinechain.logs.states import JointStateLog, LogTopics, read_joint_states
from kinechain.sensing.lookup import find_sensor

__all__ = ["LOG_COLUMNS", "LogResolution", "resolve_log"]

#: The columns of :func:`resolve_log`'s table, in order.
LOG_COLUMNS = (
    "index", "stamp", "frame_id", "point_x", "point_y", "point_z",
    "x", "y", "z", "round_trip_error", "gap", "trusted", "error",
)  # fmt: skip

#: The columns resolved from the buffer (the others are copied from the messages).
_RESOLVED = LOG_COLUMNS[6:]


@dataclass(frozen=True, eq=False)
class LogResolution:
    """Detections of a log resolved at their stamps.

    Attributes:
        columns: ``LOG_COLUMNS`` -> arrays (``frame_id`` and ``error``: lists), one entry
            per detection, in log order.
        frame: the frame ``x, y, z`` are in. sensor: the sensor they came from.
        states: the :class:`~kinechain.logs.states.JointStateLog` used.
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
        pa = need("pyarrow", "logs")
        table = pa.table({k: self.columns[k] for k in LOG_COLUMNS})
        meta = {
            "kinechain.frame": self.frame,
            "kinechain.sensor": self.sensor,
            "kinechain.units": (
                "stamp [s], point_x point_y point_z [m, frame_id], x y z [m, kinechain.frame], "
                "round_trip_error [m], gap [s]"
            ),
        }
        return table.replace_schema_metadata(meta)

    def write_parquet(self, path: str | os.PathLike[str]) -> None:
        """Write :meth:`to_arrow` to ``path`` (Parquet), atomically: through a temporary
        beside it, removed on any error; temporaries of ``path`` that a killed writer left
        are removed first (:func:`~kinechain.dataset.writing.remove_stale`)."""
        pq = need("pyarrow.parquet", "logs")
        pa = need("pyarrow", "logs")
        p = path_text(path, OutputPathError, "the output must be a path, got {type}")
        if not p:
            raise OutputPathError("the output path is empty; give a file path such as out.parquet")
        table = self.to_arrow()
        try:
            remove_stale([p])
            write_atomically(p, lambda tmp: pq.write_table(table, tmp))
        except (OSError, pa.ArrowException) as exc:
            raise OutputPathError(f'cannot write "{p}": {exc}') from None


def _columns(
    stamps: np.ndarray, points: np.ndarray, frames: list[str], in_sensor: np.ndarray,
    cols: dict[str, Any],
) -> dict:  # fmt: skip
    """The full table: the messages' own values, resolved rows where ``in_sensor``, empty
    rows elsewhere."""
    n = len(stamps)
    out: dict[str, Any] = {"index": np.arange(n, dtype=np.int64), "stamp": stamps,
                           "frame_id": list(frames)}  # fmt: skip
    for k, c in enumerate(("point_x", "point_y", "point_z")):
        out[c] = np.ascontiguousarray(points[:, k])
    for k in _RESOLVED:
        full = np.full(n, None, dtype=object) if k == "error" else np.full(n, np.nan)
        if k == "trusted":
            full = np.zeros(n, bool)
        full[in_sensor] = cols[k]
        out[k] = full
    return out


def _other_frame(frame: str, sensor: str) -> str:
    return (
        f'detection frame_id "{frame}" is not the sensor "{sensor}"; resolve it with '
        "the sensor whose frame it is in"
    )


def _at(stamp: float) -> str:
    return f" at {stamp:.9f} s" if np.isfinite(stamp) else ""


def resolve_log(
    path: str | os.PathLike[str],
    robot: Any,
    *,
    sensor: str,
    detections: str,
    topics: LogTopics | None = None,
    target: str | None = None,
    check_limits: bool = True,
) -> LogResolution:
    """Resolve every ``PointStamped`` on ``detections`` at its own ``header.stamp``.

    ``sensor``: the attached sensor whose frame the points are in (``header.frame_id``);
    ``detections``: the ``geometry_msgs/msg/PointStamped`` topic (points in metres);
    ``topics``: where the log keeps the robot's states, a
    :class:`~kinechain.logs.states.LogTopics` (joint topic, base topic, odom frame, base
    child frame; ``None``: ``LogTopics()``, the joint states on ``/joint_states``); it and ``check_limits`` as :func:`~kinechain.logs.states.read_joint_states`;
    ``target``: the frame to resolve into (default the base frame; with a base topic,
    ``odom_frame`` too).

    Returns a :class:`LogResolution`, one row per detection in log order; rows not
    resolved carry NaN coordinates, ``trusted=False`` and their reason in ``error``
    (also listed in ``problems``): outside the buffer, in another frame, or with a
    malformed ``header.stamp`` (``nanosec`` >= 1e9). Raises SensorError (unknown sensor),
    FrameNotFoundError (unknown target), ConfigurationError (as read_joint_states; a
    detection topic of another type, or one that is not in the log: the message lists the
    log's topics, since a misspelt topic would otherwise read as no detections at all).
    """
    find_sensor(robot, sensor)  # SensorError with suggestions
    topics = LogTopics() if topics is None else topics
    if not isinstance(topics, LogTopics):
        raise ConfigurationError(
            "topics must be a LogTopics, e.g. topics=LogTopics(joint_topic='/joint_states', "
            f"base_topic='/odom'), got {type(topics).__name__}"
        )
    states = read_joint_states(
        path, robot, topics.joint_topic, base_topic=topics.base_topic,
        odom_frame=topics.odom_frame, base_child_frame=topics.base_child_frame,
        check_limits=check_limits,
    )  # fmt: skip
    stamps, points, frames, bad = read_detections(path, detections)
    errors = [b or (None if f == sensor else _other_frame(f, sensor)) for b, f in zip(bad, frames)]
    use = np.array([e is None for e in errors], bool)
    cols = resolve_rows(
        robot, states.buffer, points[use], stamps[use], sensor=sensor, target=target
    )
    out = _columns(stamps, points, frames, use, cols)
    for i in np.flatnonzero(~use).tolist():
        out["error"][i] = errors[i]
    out["error"] = out["error"].tolist()
    problems = tuple(
        f"{detections} #{i}{_at(stamps[i])}: {e}" for i, e in enumerate(out["error"]) if e
    )
    return LogResolution(out, target or robot.base_frame, sensor, states, problems)
