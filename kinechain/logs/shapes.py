"""The fields kinechain reads from each ROS 2 message type, checked on decoded messages.

An MCAP schema carries its name and its definition separately: a log can name a schema
``sensor_msgs/msg/JointState`` while its definition describes another message (a
hand-written writer, a renamed type). The decoder then builds messages without the
fields the name promises. :func:`check_message` compares a decoded message with what
kinechain reads from its type and raises a :class:`ConfigurationError` naming the topic,
the schema and the first missing or mistyped field, instead of failing later on an
attribute that is not there.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from kinechain.errors import ConfigurationError

__all__ = ["FIELDS", "check_message"]

_STAMP = (("header.stamp.sec", int), ("header.stamp.nanosec", int), ("header.frame_id", str))
_NUMBER = (int, float)

#: Per schema name: ``(dotted field, kind)`` pairs kinechain reads; a kind is a type, a
#: tuple of types, or ``("sequence", item types)`` for an array field.
FIELDS: dict[str, tuple[tuple[str, Any], ...]] = {
    "sensor_msgs/msg/JointState": (
        *_STAMP,
        ("name", ("sequence", (str,))),
        ("position", ("sequence", _NUMBER)),
    ),
    "geometry_msgs/msg/PointStamped": (
        *_STAMP,
        *((f"point.{c}", _NUMBER) for c in "xyz"),
    ),
    "nav_msgs/msg/Odometry": (
        *_STAMP,
        ("child_frame_id", str),
        *((f"pose.pose.position.{c}", _NUMBER) for c in "xyz"),
        *((f"pose.pose.orientation.{c}", _NUMBER) for c in "xyzw"),
    ),
    "tf2_msgs/msg/TFMessage": (("transforms", ("sequence", (object,))),),
}

#: The fields of one ``geometry_msgs/msg/TransformStamped`` of a TFMessage.
TRANSFORM_FIELDS: tuple[tuple[str, Any], ...] = (
    *_STAMP,
    ("child_frame_id", str),
    *((f"transform.translation.{c}", _NUMBER) for c in "xyz"),
    *((f"transform.rotation.{c}", _NUMBER) for c in "xyzw"),
)

_MISSING = object()


def _get(msg: Any, dotted: str) -> Any:
    for part in dotted.split("."):
        msg = getattr(msg, part, _MISSING)
        if msg is _MISSING:
            return _MISSING
    return msg


def _fits(value: Any, kind: Any) -> bool:
    """Whether ``value`` is of ``kind`` (booleans are not numbers here)."""
    if isinstance(kind, tuple) and kind and kind[0] == "sequence":
        if isinstance(value, (str, bytes)) or not isinstance(value, Sequence):
            return False
        return all(_fits(v, kind[1]) for v in value[:1])  # the decoder types every item alike
    types = kind if isinstance(kind, tuple) else (kind,)
    return isinstance(value, types) and not isinstance(value, bool)


def _problem(msg: Any, fields: tuple[tuple[str, Any], ...]) -> str:
    """The first field of ``fields`` that ``msg`` lacks or holds with another type, or ``""``."""
    for dotted, kind in fields:
        value = _get(msg, dotted)
        if value is _MISSING:
            return f'it has no field "{dotted}"'
        if not _fits(value, kind):
            return f'its field "{dotted}" holds {type(value).__name__} {repr(value)[:40]}'
    return ""


def check_message(schema: str, msg: Any, topic: str) -> bool:
    """Raise a ConfigurationError when the decoded ``msg`` of ``topic`` lacks a field
    kinechain reads from the type ``schema`` names. Returns whether the check was
    complete (a TFMessage without transforms leaves its transforms unchecked)."""
    fields = FIELDS.get(schema)
    if fields is None:
        return True
    why = _problem(msg, fields)
    complete = True
    if not why and schema == "tf2_msgs/msg/TFMessage":
        complete = bool(len(msg.transforms))
        why = _problem(msg.transforms[0], TRANSFORM_FIELDS) if complete else ""
        why = f"transforms[0]: {why}" if why else ""
    if why:
        needed = ", ".join(dotted for dotted, _ in fields)
        raise ConfigurationError(
            f'topic "{topic}": its schema is named {schema} but its definition is another '
            f"message: {why} (kinechain reads {needed}); write the log with the ROS 2 "
            f"definition of {schema}"
        )
    return complete
