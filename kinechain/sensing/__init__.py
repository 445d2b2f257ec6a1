"""kinechain.sensing: cameras (with lens distortion), sensor frames, detections resolved into
robot frames, projection into images, the time buffer, and first-order covariance.

Modules, one concept each: ``cameras`` (the one camera interface, ``CameraIntrinsics``) on
``lens``, ``undistort``, ``calibration``, ``camera_info``, ``pixels``, ``camera_results``;
``sensors`` (``Sensor``, ``attach_sensor``) on ``optical`` (a camera's frame is its optical
frame: the convention, ``R_BODY_OPTICAL``); ``resolve`` (``resolve``, ``resolve_batch``,
``resolve_pixels``) on ``options``, ``sources``, ``lookup``, ``roundtrip``, ``propagation``,
``resolution``; ``project``; ``timebuffer`` (``StateBuffer``) on ``samples`` and ``stamps``;
``covariance``.

The functions ``resolve`` and ``project`` are ``robot.resolve`` / ``robot.project`` (or
``kinechain.sensing.resolve.resolve``): ``kinechain.sensing.resolve`` and
``kinechain.sensing.project`` stay the modules.
"""

from kinechain.sensing.cameras import CameraIntrinsics
from kinechain.sensing.options import Noise, StateSource
from kinechain.sensing.project import Projection
from kinechain.sensing.resolution import Resolution
from kinechain.sensing.resolve import resolve_batch, resolve_pixels
from kinechain.sensing.samples import State
from kinechain.sensing.sensors import (
    CAMERA_MAX_RANGE_M,
    R_BODY_OPTICAL,
    Sensor,
    attach_declared_sensors,
    attach_sensor,
)
from kinechain.sensing.timebuffer import StateBuffer

__all__ = [
    "CameraIntrinsics",
    "Sensor",
    "attach_sensor",
    "attach_declared_sensors",
    "R_BODY_OPTICAL",
    "CAMERA_MAX_RANGE_M",
    "Resolution",
    "resolve_batch",
    "resolve_pixels",
    "Noise",
    "StateSource",
    "Projection",
    "StateBuffer",
    "State",
]
