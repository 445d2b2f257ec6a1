"""Looking up ``T_target_sensor``: the sensor record, the target frame, and the chain
itself, at one state or for a batch. Shared by :mod:`kinechain.sensing.resolve`,
:mod:`kinechain.sensing.project` and :mod:`kinechain.sensing.timebuffer` (which import it;
it imports neither)."""

from __future__ import annotations

from typing import Any

import numpy as np

from kinechain.errors import FrameMismatchError, FrameNotFoundError, SensorError

__all__ = [
    "find_sensor",
    "check_declared_frame",
    "check_target",
    "state_chain",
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


def state_chain(state: Any, target: str, sensor: str) -> np.ndarray:
    """``T_target_sensor`` (4, 4) [m] at a :class:`~kinechain.robot.state.RobotState`:
    from its stored poses, or through its outer base pose when ``target`` is the outer
    frame (``T_outer_sensor = T_outer_base @ T_base_sensor``)."""
    if target is not None and target == state.outer_frame:
        return np.asarray(state.base_pose.matrix) @ np.asarray(state[sensor].matrix)
    return np.array(state.transform(target, sensor).matrix)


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
