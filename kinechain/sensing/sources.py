"""The transform(s) a resolve call applies, from its
:class:`~kinechain.sensing.options.StateSource`: ``T_target_sensor`` at joint values (and a
base pose), or interpolated from a state buffer at one stamp or at one stamp per point."""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from kinechain.arrays import real_floats
from kinechain.errors import ConfigurationError, ShapeError, TimestampError
from kinechain.sensing.arrays import readonly
from kinechain.sensing.lookup import check_target, classify_base_pose, lookup
from kinechain.sensing.options import StateSource
from kinechain.sensing.stamps import stamps_array

__all__ = ["Chain", "chain_for"]


class Chain(NamedTuple):
    """The target frame, ``T_target_sensor`` (4, 4) [m] when one transform serves every
    point (else None), the transforms (M, 4, 4) per distinct stamp for per-point stamps
    (else None), and the stamp fields of the ``Resolution``."""

    target: str
    M: np.ndarray | None  # None when per-point stamps need several transforms
    Ms: np.ndarray | None
    extra: dict[str, Any]


def chain_for(
    robot: Any, sensor: str, target: str | None, n: tuple[int, bool], state: StateSource
) -> Chain:
    """The :class:`Chain` of ``state`` for ``n = (points, one point given)``.

    Raises:
        TimestampError: a stamp without a buffer, a buffer without a stamp, a NaN stamp.
        ConfigurationError: joints or base_pose with a buffer, a buffer of another robot.
        ExtrapolationError: a stamp outside the buffer. FrameNotFoundError: unknown target.
        ShapeError: per-point stamps of the wrong shape.
    """
    if state.buffer is None:
        if state.stamp is not None:
            raise TimestampError(
                "a stamp needs buffer=StateBuffer(...) holding the robot's states around it"
            )
        B = state.base_pose
        kind, B = (None, None) if B is None else classify_base_pose(robot, B)
        target = robot.base_frame if target is None else target
        check_target(robot, target, B.to_frame if kind == "outer" else None)
        values = robot.values(state.joints, check_limits=state.check_limits)
        return Chain(target, lookup(robot, target, sensor, values, kind, B), None, {})
    buffer = _checked_buffer(robot, state)
    target = robot.base_frame if target is None else target
    check_target(robot, target, buffer.outer_frame)
    stamp = state.stamp
    if isinstance(stamp, (list, tuple)):  # strictly: ragged, bools, strings refused
        stamp = real_floats(
            stamp, "stamps: real numbers of seconds, one per point;", TimestampError
        )
    if np.ndim(stamp) == 0:
        st = buffer.configuration_at(stamp)
        M = lookup(robot, target, sensor, st.values, buffer.base_pose_kind, st.base_pose)
        extra = {"stamp": st.stamp, "gap_before": st.gap_before, "gap_after": st.gap_after}
        return Chain(target, M, None, extra)
    return _per_point(buffer, sensor, target, n, stamp)


def _checked_buffer(robot: Any, state: StateSource) -> Any:
    buffer = state.buffer
    if not all(hasattr(buffer, a) for a in ("robot", "configuration_at", "check_range")):
        raise TimestampError(
            f"buffer must be a StateBuffer holding {robot.name}'s states "
            f"(kinechain.StateBuffer(robot)), got {type(buffer).__name__}"
        )
    if buffer.robot is not robot:
        raise ConfigurationError(
            f"buffer holds states of {buffer.robot.name}, not of this {robot.name} instance"
        )
    if state.joints is not None or state.base_pose is not None:
        raise ConfigurationError(
            "with buffer=, joint values and base poses come from the buffer at the stamp; "
            "do not pass joints= or base_pose="
        )
    if state.stamp is None:
        raise TimestampError(
            "buffer= needs the detection's stamp= (its sensor timestamp, not the latest "
            "state: a stale lookup misplaces detections while the robot moves); pass "
            "stamp=buffer.latest to use the latest state deliberately"
        )
    return buffer


def _per_point(buffer: Any, sensor: str, target: str, n: tuple[int, bool], stamp: Any) -> Chain:
    count, single = n
    st = stamp
    if not isinstance(stamp, np.ndarray):
        st = real_floats(stamp, "stamps: real numbers of seconds;", TimestampError)
    if single or st.shape != (count,):
        raise ShapeError(
            f"stamp must be a scalar or have one stamp per point, shape ({count},), got {st.shape}"
        )
    st = stamps_array(st)
    buffer.check_range(st)  # before np.unique, so the message names the caller's rows
    uniq, index = np.unique(st, return_inverse=True)
    index = index.reshape(-1)
    Ms, gb, ga = buffer.lookup_many(target, sensor, uniq)
    extra = {
        "stamp": readonly(st.copy()),
        "gap_before": readonly(gb[index]),
        "gap_after": readonly(ga[index]),
        "transforms": readonly(Ms),
        "transform_index": readonly(index),
    }
    M = np.array(Ms[0]) if len(uniq) == 1 else None
    return Chain(target, M, Ms, extra)
