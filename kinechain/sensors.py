"""Sensor frames attached to links (a camera with a calibrated extrinsic).

A sensor is a frame rigidly attached to a parent link by ``T_parent_sensor``;
once attached, ``fk``, ``transform`` and the CLI see it like any link.
Camera frames are *optical* frames: z forward, x right, y down (OpenCV, ROS
``*_optical_frame``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from .errors import FrameMismatchError, SensorError, UnitMismatchError
from .transform import Transform

if TYPE_CHECKING:  # pragma: no cover
    from .model import Robot
    from .robots import RobotEntry

__all__ = ["CameraIntrinsics", "Sensor", "attach_sensor", "attach_declared_sensors", "R_BODY_OPTICAL"]

#: Rotation from a camera's optical frame (z forward, x right, y down) into the ROS body
#: frame of its link (x forward, y left, z up): rpy (-pi/2, 0, -pi/2). ``R_body_optical``.
R_BODY_OPTICAL = np.array([[0.0, 0.0, 1.0], [-1.0, 0.0, 0.0], [0.0, -1.0, 0.0]])
R_BODY_OPTICAL.flags.writeable = False


@dataclass(frozen=True)
class CameraIntrinsics:
    """Pinhole intrinsics [px]: focal lengths, principal point, image size."""

    fx: float
    fy: float
    cx: float
    cy: float
    width: int
    height: int

    def __post_init__(self) -> None:
        for k in ("fx", "fy", "cx", "cy"):
            v = getattr(self, k)
            if not math.isfinite(v) or (k in ("fx", "fy") and v <= 0):
                raise SensorError(f"camera intrinsics: {k} = {v} must be finite (and > 0 for focal lengths)")
        if self.width <= 0 or self.height <= 0:
            raise SensorError(f"camera intrinsics: image size {self.width}x{self.height} must be positive")


@dataclass(frozen=True)
class Sensor:
    """A sensor frame: ``name``, its ``parent`` link and ``T_parent_sensor`` (unit m)."""

    name: str
    parent: str
    T_parent_sensor: Transform
    intrinsics: CameraIntrinsics | None = None


def attach_sensor(
    robot: Robot,
    name: str,
    parent: str,
    T_parent_sensor: Transform,
    *,
    intrinsics: CameraIntrinsics | None = None,
) -> Sensor:
    """Attach a sensor frame ``name`` to link ``parent`` of ``robot``.

    Raises :class:`SensorError` when ``name`` collides with an existing frame,
    :class:`FrameNotFoundError` when ``parent`` does not exist, and
    :class:`FrameMismatchError` when ``T_parent_sensor`` is not labelled
    ``to_frame=parent, from_frame=name``.
    """
    if not isinstance(T_parent_sensor, Transform):
        raise SensorError(f'sensor "{name}": T_parent_sensor must be a Transform')
    if not isinstance(name, str) or not name:
        raise SensorError(f"sensor name must be a non-empty string, got {name!r}")
    if name in robot.frame_names:
        kind = "sensor" if name in robot.sensors else "frame"
        raise SensorError(f'sensor "{name}" collides with an existing {kind} of {robot.name}; choose another name')
    robot.frame_index(parent)  # raises FrameNotFoundError with suggestions
    if T_parent_sensor.to_frame != parent or T_parent_sensor.from_frame != name:
        raise FrameMismatchError(
            f'sensor "{name}" on "{parent}" needs T_{parent}_{name}, got {T_parent_sensor.name}'
        )
    if T_parent_sensor.unit != "m":
        raise UnitMismatchError(
            f'sensor "{name}": T_parent_sensor is in [{T_parent_sensor.unit}]; '
            'convert it explicitly with .to_unit("m")'
        )
    sensor = Sensor(name, parent, T_parent_sensor, intrinsics)
    robot._add_frame(name, parent, np.array(T_parent_sensor.matrix))
    robot.sensors[name] = sensor
    return sensor


def attach_declared_sensors(robot: Robot, entry: RobotEntry) -> None:
    """Attach the sensors ``robots/sensors.json`` declares for ``entry`` (units as the file states)."""
    for decl in entry.sensors:
        d: dict[str, Any] = dict(decl)
        T = Transform.from_xyz_rpy(d.get("xyz", (0, 0, 0)), d.get("rpy", (0, 0, 0)), to_frame=d["parent"], from_frame=d["name"])
        if d.get("optical_from_body"):
            R_opt = Transform(R_BODY_OPTICAL, (0, 0, 0), to_frame=d["name"], from_frame=d["name"])
            T = Transform._trusted(np.array(T.matrix @ R_opt.matrix), d["parent"], d["name"], "m")
        intr = CameraIntrinsics(**d["intrinsics"]) if "intrinsics" in d else None
        attach_sensor(robot, d["name"], d["parent"], T, intrinsics=intr)
