"""Looking up ``T_target_sensor``: the sensor record, the target frame, a base pose's kind,
and the chain itself, for one configuration or a batch. Shared by
:mod:`kinechain.sensing.resolve`, :mod:`kinechain.sensing.project` and
:mod:`kinechain.sensing.timebuffer` (which import it; it imports neither)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.errors import (
    ConfigurationError,
    FrameMismatchError,
    FrameNotFoundError,
    SensorError,
)
from kinechain.robot.chain import relative_transform
from kinechain.transform import Transform

__all__ = [
    "find_sensor",
    "check_declared_frame",
    "classify_base_pose",
    "check_target",
    "lookup",
    "rigid_inverse",
    "relative_batch",
]


def find_sensor(robot: Any, name: Any) -> Any:
    """The attached sensor record ``robot.sensors[name]``; :class:`SensorError` with the
    attached sensors (and how to attach one) otherwise."""
    sensor = robot.sensors.get(name) if isinstance(name, str) else None
    if sensor is None:
        hint = ""
        if not robot.sensors:
            hint = "attach one with robot.attach_sensor(name, parent, T_parent_sensor)"
        raise SensorError.for_name(
            str(name), robot.name, list(robot.sensors), kind="sensor", hint=hint
        )
    return sensor


def check_declared_frame(frame: Any, sensor: str) -> None:
    """:class:`FrameMismatchError` unless ``frame`` is None or the sensor's own frame."""
    if frame is not None and frame != sensor:
        raise FrameMismatchError(
            f'Detections are declared in frame "{frame}" but sensor "{sensor}" reports points '
            f'in its own frame "{sensor}"; resolve them with the sensor whose frame they are '
            f'in, or map them into "{sensor}" first'
        )


def classify_base_pose(robot: Any, base_pose: Any) -> tuple[str, Transform]:
    """``("outer", T_outer_base)`` or, for a floating base, ``("floating", T_base_root)``; in m.

    An *outer* base pose places the robot's ``base_frame`` in a frame outside the robot
    (``odom``, ``map``): ``to_frame`` is that frame and ``from_frame`` is ``base_frame``;
    points can then be resolved into ``to_frame``. For a robot loaded with
    ``floating_base=True`` a pose labelled ``T_<base_frame>_<root link>`` sets the
    free-flyer joint instead.

    Raises:
        ConfigurationError: not a Transform. FrameMismatchError: labels of neither kind.
    """
    if not isinstance(base_pose, Transform):
        raise ConfigurationError(
            f"base_pose must be a Transform T_<outer>_{robot.base_frame} (e.g. "
            f'to_frame="odom", from_frame="{robot.base_frame}"), got {type(base_pose).__name__}'
        )
    T = base_pose.to_unit("m")
    root = robot.urdf.root
    if robot.layout.floating_base and T.to_frame == robot.base_frame and T.from_frame == root:
        return "floating", T
    if T.from_frame == robot.base_frame and T.to_frame not in robot.frame_names:
        return "outer", T
    want = f"T_<outer>_{robot.base_frame} (e.g. T_odom_{robot.base_frame})"
    if robot.layout.floating_base:
        want += f" or T_{robot.base_frame}_{root} (the free-flyer pose)"
    why = ""
    if T.from_frame == robot.base_frame:
        why = f'; "{T.to_frame}" is a frame of {robot.name}, not an outer frame'
    raise FrameMismatchError(f"base_pose of {robot.name} must be {want}, got {T.name}{why}")


def check_target(robot: Any, target: str, outer: str | None) -> None:
    """:class:`FrameNotFoundError` unless ``target`` is a robot frame or the outer frame."""
    if target == outer or target in robot.frame_names:
        return
    choices = list(robot.frame_names) + ([outer] if outer else [])
    err = FrameNotFoundError.for_name(str(target), robot.name, choices)
    if outer is None:  # the parenthesis is what the CLI rewrites into flags
        err.args = (
            f"{err.args[0]} (to resolve into an outer frame such as odom, pass "
            f"base_pose=T_odom_{robot.base_frame} or a StateBuffer holding base poses)",
        )
    raise err


def lookup(
    robot: Any, target: str, sensor: str, values: np.ndarray, kind: str | None, B: Any
) -> np.ndarray:
    """``T_target_sensor`` (4, 4) [m] for validated joint values (``joint_names`` order) and
    a classified base pose (``kind`` and ``B`` from :func:`classify_base_pose`, or None)."""
    q = robot.q(values, base_pose=B if kind == "floating" else None, check_limits=False)
    if kind == "outer" and target == B.to_frame:
        T_bs = relative_transform(robot, robot.base_frame, sensor, q)
        return np.asarray(B.matrix) @ np.asarray(T_bs.matrix)
    return np.array(relative_transform(robot, target, sensor, q).matrix)


def rigid_inverse(T: np.ndarray) -> np.ndarray:
    """Inverses of rigid transforms (M, 4, 4), in closed form ``(R^T, -R^T t)``."""
    out = np.empty_like(T)
    Rt = np.swapaxes(T[:, :3, :3], 1, 2)
    out[:, :3, :3] = Rt
    out[:, :3, 3] = -np.einsum("mij,mj->mi", Rt, T[:, :3, 3])
    out[:, 3] = (0.0, 0.0, 0.0, 1.0)
    return out


def relative_batch(T_bt: np.ndarray, T_bs: np.ndarray) -> np.ndarray:
    """``T_target_sensor = T_base_target^-1 T_base_sensor`` per row, (M, 4, 4) [m]."""
    return np.matmul(rigid_inverse(T_bt), T_bs)
