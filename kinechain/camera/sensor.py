"""The sensor record: a frame rigidly attached to a parent frame, optionally a camera.

A sensor is a frame attached to a parent link by ``T_parent_sensor``; once attached
(``Robot.attach_sensor``), ``fk``, ``transform`` and the CLI see it like any link. The record
is validated once, when it is made (:class:`Sensor`): its name, its parent's name, the labels,
unit and rigidity of ``T_parent_sensor``, the intrinsics, ``max_range`` and, for a camera, the
optical-frame convention (:mod:`kinechain.camera.optical`). The robot then checks only what
belongs to it: the name is free and the parent exists.

A camera's frame (a sensor with intrinsics) is its *optical* frame: z forward, x right,
y down (OpenCV, ROS ``*_optical_frame``), never a ROS body frame such as ``camera_link``
(x forward). ``convention=`` says what ``T_parent_sensor`` places (``"optical"``, or
``"body"``: :data:`R_BODY_OPTICAL` is appended); without it, a camera on a frame known to be a
body frame is refused, and one whose names say nothing is taken as optical with a warning.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from kinechain.camera.arrays import issue_warnings
from kinechain.camera.cameras import CameraIntrinsics
from kinechain.camera.optical import R_BODY_OPTICAL, camera_convention
from kinechain.constants import ORTHOGONALITY_TOLERANCE
from kinechain.errors import FrameMismatchError, SensorError, UnitMismatchError
from kinechain.transform import Transform

__all__ = ["Sensor", "CAMERA_MAX_RANGE_M", "R_BODY_OPTICAL", "check_record"]

#: A camera's maximum range when none is declared [m]: detections farther from the camera
#: are flagged in ``Resolution.warnings`` (typically millimetres given as metres).
CAMERA_MAX_RANGE_M = 20.0


@dataclass(frozen=True)
class Sensor:
    """A sensor frame: ``name``, its ``parent`` frame and ``T_parent_sensor`` (unit m),
    validated once when made (see the module docstring).

    Attributes:
        intrinsics: the camera model of a camera (:class:`CameraIntrinsics`), else None.
        max_range: the largest plausible distance of a detection from the sensor [m];
            default :data:`CAMERA_MAX_RANGE_M` for cameras, None (no check) otherwise.
        convention: ``"optical"`` when the sensor frame is known to be a camera optical
            frame (z forward, x right, y down), None when nothing says so. Given
            ``"body"``, ``T_parent_sensor`` is taken as the camera's body frame and
            :data:`R_BODY_OPTICAL` is appended, so the record holds the optical frame and
            ``"optical"``. A camera on a frame known to be a body frame is refused
            (:func:`~kinechain.camera.optical.camera_convention`); a camera frame whose
            names say nothing is taken as optical with a
            :class:`~kinechain.errors.KinechainWarning`.

    Raises:
        SensorError: a bad name or parent, a non-rigid ``T_parent_sensor``, intrinsics not
        ``CameraIntrinsics``, a bad ``max_range`` or ``convention``, a camera on a body
        frame. FrameMismatchError: ``T_parent_sensor`` not labelled ``T_parent_name``.
        UnitMismatchError: ``T_parent_sensor`` not in metres.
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
        if camera and not isinstance(self.intrinsics, CameraIntrinsics):
            raise SensorError(f'sensor "{self.name}": intrinsics must be CameraIntrinsics or None')
        T, conv, warnings = camera_convention(
            self.name, self.parent, self.T_parent_sensor, self.convention, camera
        )
        object.__setattr__(self, "max_range", _max_range(self.name, self.max_range, camera))
        object.__setattr__(self, "T_parent_sensor", T)
        object.__setattr__(self, "convention", conv)
        issue_warnings(warnings)  # last: a warning raised as an error leaves no record


def _max_range(name: str, r: Any, camera: bool) -> float | None:
    """``max_range`` [m] checked: a positive finite number, or None (a camera's default)."""
    if r is None:
        return CAMERA_MAX_RANGE_M if camera else None
    ok = isinstance(r, (int, float, np.number)) and not isinstance(r, (bool, np.bool_))
    try:
        ok = ok and 0.0 < float(r) < math.inf
    except OverflowError:  # an int beyond float64
        ok = False
    if not ok:
        raise SensorError(
            f'sensor "{name}": max_range = {r!r:.40} must be a positive finite number of '
            "metres (or None)"
        )
    return float(r)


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
    if T.unit != "m":
        raise UnitMismatchError(
            f'sensor "{name}": T_parent_sensor is in [{T.unit}]; '
            'convert it explicitly with .to_unit("m")'
        )
