"""Sensor frames attached to links: the :class:`Sensor` record and :func:`attach_sensor`.

A sensor is a frame rigidly attached to a parent link by ``T_parent_sensor``; once
attached, ``fk``, ``transform`` and the CLI see it like any link. The Robot stores the
record as it is (``robot.sensors``) and reads only its ``name``, ``parent`` and
``T_parent_sensor``.

A camera's frame (a sensor with intrinsics) is its *optical* frame: z forward, x right,
y down (OpenCV, ROS ``*_optical_frame``), never a ROS body frame such as ``camera_link``
(x forward). The convention is part of the sensor: ``attach_sensor(..., convention=...)``
says what ``T_parent_sensor`` places (``"optical"``, or ``"body"``: kinechain appends
:data:`R_BODY_OPTICAL`); without it, a camera on a frame known to be a body frame is
refused, and one whose names say nothing is taken as optical with a warning
(:mod:`kinechain.sensing.optical` has the rules).

Detections are resolved out of sensor frames by :mod:`kinechain.sensing.resolve`
(re-exported here: ``resolve``, ``resolve_batch``, ``resolve_pixels``, ``Resolution``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import FrameMismatchError, SensorError, UnitMismatchError
from kinechain.sensing.arrays import issue_warnings
from kinechain.sensing.cameras import CameraIntrinsics
from kinechain.sensing.optical import R_BODY_OPTICAL, camera_convention
from kinechain.sensing.resolution import Resolution
from kinechain.sensing.resolve import resolve, resolve_batch, resolve_pixels
from kinechain.transform import Transform

__all__ = [
    "CameraIntrinsics",
    "Sensor",
    "Resolution",
    "attach_sensor",
    "attach_declared_sensors",
    "resolve",
    "resolve_batch",
    "resolve_pixels",
    "R_BODY_OPTICAL",
    "CAMERA_MAX_RANGE_M",
]

#: A camera's maximum range when none is declared [m]: detections farther from the camera
#: are flagged in ``Resolution.warnings`` (typically millimetres given as metres).
CAMERA_MAX_RANGE_M = 20.0


@dataclass(frozen=True)
class Sensor:
    """A sensor frame: ``name``, its ``parent`` link and ``T_parent_sensor`` (unit m).

    Attributes:
        intrinsics: the camera model of a camera (:class:`CameraIntrinsics`), else None.
        max_range: the largest plausible distance of a detection from the sensor [m];
            default :data:`CAMERA_MAX_RANGE_M` for cameras, None (no check) otherwise.
        convention: ``"optical"`` when the sensor frame is known to be a camera optical
            frame (z forward, x right, y down), None when nothing says so. Given
            ``"body"``, ``T_parent_sensor`` is taken as the camera's body frame and
            :data:`R_BODY_OPTICAL` is appended, so the record holds the optical frame and
            ``"optical"``. A camera on a frame known to be a body frame is refused
            (:func:`~kinechain.sensing.optical.camera_convention`).
    """

    name: str
    parent: str
    T_parent_sensor: Transform
    intrinsics: CameraIntrinsics | None = None
    max_range: float | None = None
    convention: str | None = None

    def __post_init__(self) -> None:
        check_record(self.name, self.parent, self.T_parent_sensor)
        camera = self.intrinsics is not None
        T, conv, _ = camera_convention(
            self.name, self.parent, self.T_parent_sensor, self.convention, camera
        )  # its warning is attach_sensor's to issue
        object.__setattr__(self, "T_parent_sensor", T)
        object.__setattr__(self, "convention", conv)
        r = self.max_range
        if r is None:
            if self.intrinsics is not None:
                object.__setattr__(self, "max_range", CAMERA_MAX_RANGE_M)
            return
        ok = isinstance(r, (int, float, np.number)) and not isinstance(r, (bool, np.bool_))
        try:
            ok = ok and 0.0 < float(r) < math.inf
        except OverflowError:  # an int beyond float64
            ok = False
        if not ok:
            raise SensorError(
                f'sensor "{self.name}": max_range = {r!r:.40} must be a positive finite number of '
                "metres (or None)"
            )
        object.__setattr__(self, "max_range", float(r))


def check_record(name: Any, parent: Any, T: Any) -> None:
    """A sensor record's own fields: a non-empty name UTF-8 can encode, a parent frame
    name, and ``T_parent_sensor`` a rigid Transform labelled ``T_parent_name`` in m."""
    if not isinstance(name, str) or not name:
        raise SensorError(f"sensor name must be a non-empty string, got {name!r:.60}")
    try:
        name.encode("utf-8")
    except UnicodeEncodeError:
        raise SensorError(
            f"sensor name {name!r:.60} holds a character UTF-8 cannot encode (a lone "
            "surrogate); choose another name"
        ) from None
    if not isinstance(parent, str) or not parent:
        raise SensorError(f'sensor "{name}": parent must be a frame name, got {parent!r:.60}')
    if not isinstance(T, Transform):
        raise SensorError(f'sensor "{name}": T_parent_sensor must be a Transform')
    if T.to_frame != parent or T.from_frame != name:
        raise FrameMismatchError(
            f'sensor "{name}" on "{parent}" needs T_{parent}_{name}, got {T.name}'
        )
    err = T.orthogonality_error()
    if err > ORTHOGONALITY_TOLERANCE:
        raise SensorError(
            f'sensor "{name}": T_parent_sensor is not rigid (||R^T R - I||_F = {err:.3e} > '
            f"{ORTHOGONALITY_TOLERANCE:g}): a sensor frame must be; pass T.reprojected()"
        )


def _check_attachment(robot: Any, name: Any, parent: str, T: Any) -> None:
    if not isinstance(T, Transform):
        raise SensorError(f'sensor "{name}": T_parent_sensor must be a Transform')
    if not isinstance(name, str) or not name:
        raise SensorError(f"sensor name must be a non-empty string, got {name!r:.60}")
    if name in robot.frame_names:
        kind = "sensor" if name in robot.sensors else "frame"
        raise SensorError(
            f'sensor "{name}" collides with an existing {kind} of {robot.name}; choose another name'
        )
    robot.layout.index(parent)  # raises FrameNotFoundError with suggestions
    check_record(name, parent, T)  # the labels, a name UTF-8 can encode, a rigid T
    if T.unit != "m":
        raise UnitMismatchError(
            f'sensor "{name}": T_parent_sensor is in [{T.unit}]; '
            'convert it explicitly with .to_unit("m")'
        )


def attach_sensor(
    robot: Any,
    name: str,
    parent: str,
    T_parent_sensor: Transform,
    *,
    intrinsics: CameraIntrinsics | None = None,
    max_range: float | None = None,
    convention: str | None = None,
) -> Sensor:
    """Attach a sensor frame ``name`` to link ``parent`` of ``robot``.

    Args:
        T_parent_sensor: labelled ``to_frame=parent, from_frame=name``, in metres.
        intrinsics: a camera's model (lens distortion included), or None.
        max_range: the largest plausible detection distance [m] (default 20 m for a camera).
        convention: what ``T_parent_sensor`` places: ``"optical"``, the camera's optical
            frame (z forward, x right, y down); ``"body"``, its ROS body frame (x forward,
            y left, z up), to which :data:`R_BODY_OPTICAL` is appended (``T_parent_sensor
            @ [R_BODY_OPTICAL | 0]``: the sensor frame is then the optical frame). None:
            a camera on a frame whose name (``*_link``, ``*_frame``), or whose parent's
            with no rotation of its own, says body frame is refused; a name ending in
            ``_optical_frame`` / ``_optical`` is optical; any other camera frame is taken
            as optical with a :class:`~kinechain.errors.KinechainWarning`.

    Raises :class:`SensorError` when ``name`` collides with an existing frame (or
    ``max_range`` is not positive, or a camera frame is a body frame, or ``convention``
    is not one of those), :class:`FrameNotFoundError` when ``parent`` does not
    exist, and :class:`FrameMismatchError` when ``T_parent_sensor`` is not labelled
    ``to_frame=parent, from_frame=name``.

    Safe while other threads use ``robot``: they see the robot without the sensor
    or with it, and every existing frame unchanged either way.
    """
    _check_attachment(robot, name, parent, T_parent_sensor)
    if intrinsics is not None and not isinstance(intrinsics, CameraIntrinsics):
        raise SensorError(f'sensor "{name}": intrinsics must be CameraIntrinsics or None')
    T, conv, warnings = camera_convention(
        name, parent, T_parent_sensor, convention, intrinsics is not None
    )
    sensor = Sensor(name, parent, T, intrinsics, max_range, conv)
    # the robot checks the name again under its lock, and publishes the frame and the
    # sensor together: threads computing meanwhile never see half of it
    issue_warnings(warnings)  # first: a warning raised as an error attaches nothing
    robot.add_sensor(sensor)
    return sensor


def attach_declared_sensors(robot: Any, entry: Any) -> None:
    """Attach the sensors ``robots/sensors.json`` declares for registry ``entry`` (its
    ``sensors``: dicts with ``name``, ``parent``, ``xyz`` [m], ``rpy`` [rad],
    ``optical_from_body``, ``intrinsics`` (``CameraIntrinsics`` keywords, distortion
    included) and ``max_range`` [m]).

    The file declares its cameras' frames optical: a camera's ``xyz`` / ``rpy`` place its
    optical frame (``convention="optical"``), or with ``optical_from_body`` its body frame
    (``convention="body"``: R_BODY_OPTICAL appended); a sensor declared without intrinsics
    is optical where it says ``"convention": "optical"`` (a camera whose intrinsics come
    later, as the worked example's ``wrist_camera`` with ``--camera-info``)."""
    for decl in entry.sensors:
        d: dict[str, Any] = dict(decl)
        T = Transform.from_xyz_rpy(
            d.get("xyz", (0, 0, 0)),
            d.get("rpy", (0, 0, 0)),
            to_frame=d["parent"],
            from_frame=d["name"],
        )
        intr = CameraIntrinsics(**d["intrinsics"]) if "intrinsics" in d else None
        conv = "body" if d.get("optical_from_body") else d.get("convention")
        conv = "optical" if conv is None and intr else conv
        attach_sensor(
            robot,
            d["name"],
            d["parent"],
            T,
            intrinsics=intr,
            max_range=d.get("max_range"),
            convention=conv,
        )
