"""Where points appear in a camera's image: :func:`project`, the inverse of resolving
pixels (what users compare detections against).

Points given in a frame of the robot (default its base frame), or in the outer frame of a
base pose, are mapped into the camera's optical frame (z forward, x right, y down) with
``T_sensor_frame`` and projected through the camera model, lens distortion included.

Error policy for points the camera cannot see: no exception. A point behind the camera, in
its plane (``Z <= 0``) or beyond its lens's field gets a NaN pixel row and
``in_front = False``; a point that projects outside the image rectangle gets its (finite)
pixel and ``visible = False``.
"""

from __future__ import annotations

from collections.abc import Iterator
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.arrays import as_points
from kinechain.camera.arrays import readonly
from kinechain.camera.pixels import in_image
from kinechain.errors import ConfigurationError, SensorError
from kinechain.robot.state import RobotState
from kinechain.sensing.lookup import check_target, find_sensor, state_chain
from kinechain.transform import Transform

__all__ = ["Projection", "project"]


@dataclass(frozen=True, eq=False)
class Projection:
    """Points projected into a camera image (immutable; arrays read-only).

    Unpacks as ``pixels, visible = kinechain.project(state, points, sensor=...)``.

    Attributes:
        pixels: distorted pixels ``(u, v)`` [px], shape (N, 2) or (2,) as the points; NaN
            rows where ``in_front`` is False.
        visible: (N,) bool (a bool for one point): in front, within the lens's field and
            inside the image rectangle ``[-0.5, width - 0.5] x [-0.5, height - 0.5]``.
        in_front: (N,) bool: ``Z > 0`` in the optical frame and within the lens's field.
        points_sensor: the points in the sensor's optical frame [m], (N, 3) or (3,).
        sensor: the camera sensor; frame: the frame the points were given in.
        transform: ``T_sensor_frame`` used [m].
    """

    pixels: np.ndarray
    visible: np.ndarray | bool
    in_front: np.ndarray | bool
    points_sensor: np.ndarray
    sensor: str
    frame: str
    transform: Transform

    def __iter__(self) -> Iterator[Any]:
        return iter((self.pixels, self.visible))

    def __len__(self) -> int:
        return 1 if self.pixels.ndim == 1 else len(self.pixels)


def project(state: Any, points: Any, *, sensor: str, frame: str | None = None) -> Projection:
    """Project points given in ``frame`` [m] into the image of camera sensor ``sensor``.

    Args:
        state: the configuration, a ``RobotState`` (``robot.at(joints, base_pose=...)``,
            ``buffer.at(stamp)``; joint limits are the state's to check).
        points: shape (3,) or (N, 3) [m], in ``frame``.
        sensor: an attached sensor with ``CameraIntrinsics``.
        frame: a robot frame (default ``robot.base_frame``), or the outer frame of the
            state's outer base pose (``T_<outer>_<base_frame>``, e.g. ``"odom"``).

    Returns:
        A :class:`Projection` (see the module docstring for points the camera cannot see).

    Raises:
        SensorError: unknown sensor or one without intrinsics. FrameNotFoundError: unknown
        frame. ShapeError: bad points (a (3, N) array gets the transpose hint).
        ConfigurationError: not a ``RobotState``.
    """
    if not isinstance(state, RobotState):
        raise ConfigurationError(
            "project takes one configuration: robot.at(joints, base_pose=...) or "
            f"buffer.at(stamp); got {type(state).__name__}"
        )
    robot = state.robot
    s = find_sensor(robot, sensor)
    if s.intrinsics is None:
        raise SensorError(
            f'sensor "{s.name}" of {robot.name} has no camera intrinsics; points cannot be '
            "projected (attach it with intrinsics=CameraIntrinsics(...))"
        )
    p = as_points(points)
    frame = robot.base_frame if frame is None else frame
    check_target(robot, frame, state.outer_frame)
    T_fs = state_chain(state, frame, s.name)  # T_frame_sensor
    R, t = T_fs[:3, :3], T_fs[:3, 3]
    P = (np.atleast_2d(p).astype(float) - t) @ R  # R^T (p - t), row-wise
    cam = s.intrinsics
    uv = np.atleast_2d(cam.project(P))
    front = np.asarray(cam.projectable(P)).reshape(-1)
    with np.errstate(invalid="ignore"):
        vis = front & in_image(uv[:, 0], uv[:, 1], cam.width, cam.height)
    one = np.ndim(points) == 1
    T = Transform.from_rigid(np.array(_inverse(T_fs)), s.name, frame, "m")
    return Projection(
        readonly(uv[0] if one else uv),
        bool(vis[0]) if one else readonly(vis),
        bool(front[0]) if one else readonly(front),
        readonly(P[0] if one else P),
        s.name,
        frame,
        T,
    )


def _inverse(T: np.ndarray) -> np.ndarray:
    out = np.eye(4)
    out[:3, :3] = T[:3, :3].T
    out[:3, 3] = -T[:3, :3].T @ T[:3, 3]
    return out
