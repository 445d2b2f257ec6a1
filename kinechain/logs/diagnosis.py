"""A stale lookup or a drifted calibration, read from a ROS 2 MCAP log.

The joint states fill a buffer (:func:`~kinechain.logs.states.read_joint_states`); each
``PointStamped`` detection of the static object is taken at its ``header.stamp``; the stamp
the system looked the sensor's transform up at is the message's log time (when it arrived:
what a "latest" lookup uses), or ``header.stamp + lookup_delay``. Then
:func:`~kinechain.calibration.diagnosis.diagnose_detections`.
"""

from __future__ import annotations

import os
from typing import Any

import numpy as np

from kinechain.calibration.diagnosis import DetectionDiagnosis, diagnose_detections
from kinechain.dataset.deps import need
from kinechain.errors import ConfigurationError
from kinechain.logs.mcap_reading import detections as read_detections
from kinechain.logs.mcap_reading import log_path
from kinechain.logs.states import LogTopics, read_joint_states

__all__ = ["diagnose_log", "log_times"]


def log_times(path: str | os.PathLike[str], topic: str) -> np.ndarray:
    """The log time [s] of every message on ``topic``, in log-time order."""
    reader = need("mcap.reader", "logs")
    with open(log_path(path), "rb") as f:
        mcap = reader.make_reader(f)
        return np.array(
            [
                m.log_time * 1e-9
                for _, _, m in mcap.iter_messages(topics=[topic], log_time_order=True)
            ]
        )


def diagnose_log(
    path: str | os.PathLike[str],
    robot: Any,
    *,
    sensor: str,
    detections: str,
    topics: LogTopics | None = None,
    lookup_delay: float | None = None,
    target: str | None = None,
    reference: Any = None,
) -> DetectionDiagnosis:
    """:func:`~kinechain.calibration.diagnosis.diagnose_detections` of the static object's
    detections on ``detections`` (``PointStamped`` in ``sensor``'s frame [m]); ``topics`` as
    :func:`~kinechain.logs.detections.resolve_log`; ``lookup_delay`` [s]: the lookups' lag
    behind each stamp (None: each message's log time is its lookup's stamp).

    Raises ConfigurationError: a detection in another frame, or with a malformed stamp."""
    topics = LogTopics() if topics is None else topics
    log = read_joint_states(
        path, robot, topics.joint_topic, base_topic=topics.base_topic,
        odom_frame=topics.odom_frame, base_child_frame=topics.base_child_frame,
    )  # fmt: skip
    stamps, points, frames, problems = read_detections(path, detections)
    bad = [f for f in frames if f != sensor]
    if bad:
        raise ConfigurationError(
            f'detection frame_id "{bad[0]}" is not the sensor "{sensor}"; diagnose the '
            "detections of one sensor (--sensor)"
        )
    if any(p is not None for p in problems):
        raise ConfigurationError(next(p for p in problems if p is not None))
    lookups = log_times(path, detections) if lookup_delay is None else stamps + lookup_delay
    return diagnose_detections(
        log.buffer, points, sensor=sensor, stamps=stamps, lookup_stamps=lookups,
        target=target, reference=reference,
    )  # fmt: skip
