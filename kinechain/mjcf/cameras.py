"""MJCF cameras as sensor declarations in the optical convention.

A MuJoCo camera looks along its own -z with y up and x right; kinechain's camera frame is
optical (z forward, x right, y down), so the sensor's frame is the MuJoCo camera's frame
turned a half-turn about x: ``T_body_optical = T_body_camera @ diag(1, -1, -1)``.

Intrinsics (pixels, pixel centres at whole numbers, as ROS ``camera_info`` and OpenCV):
with ``sensorsize`` [m] and ``resolution`` [px], the focal lengths are ``focal`` [m] times
pixels per metre (or ``focalpixel`` [px]), the principal point the image centre
``((W - 1) / 2, (H - 1) / 2)`` moved by ``principal`` [m] (or ``principalpixel`` [px]) left
and up (the offsets of MuJoCo's frustum); without ``sensorsize``, square pixels from the
vertical field of view ``fovy`` [deg, always] over ``H``: ``fy = fx = H / 2 / tan(fovy / 2)``.
A camera without ``resolution`` (MuJoCo's 1 x 1) has no intrinsics: a frame only. A camera
whose ``mode`` tracks a body is not a frame of the robot: left out (``None``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from kinechain.errors import MJCFError
from kinechain.mjcf.frames import numbers
from kinechain.mjcf.xml_tree import Element
from kinechain.rotation import rpy_from_rotation

__all__ = ["MUJOCO_FROM_OPTICAL", "camera_declaration"]

#: ``R_mujococamera_optical``: optical x, y, z are the MuJoCo camera's x, -y, -z.
MUJOCO_FROM_OPTICAL = np.diag([1.0, -1.0, -1.0])
#: MuJoCo's default vertical field of view [deg].
DEFAULT_FOVY_DEG = 45.0


def camera_declaration(
    element: Element, attrs: dict[str, str], name: str, parent: str, T: np.ndarray
) -> dict[str, Any] | None:
    """The sensors.json-style declaration of a camera at ``T`` (``T_parent_camera``, MuJoCo's
    axes) on link ``parent``, or ``None`` for a tracking camera."""
    if attrs.get("mode", "fixed") != "fixed":
        return None
    T_optical = T.copy()
    T_optical[:3, :3] = T[:3, :3] @ MUJOCO_FROM_OPTICAL
    declared: dict[str, Any] = {
        "name": name,
        "parent": parent,
        "xyz": [float(v) for v in T_optical[:3, 3]],
        "rpy": list(rpy_from_rotation(T_optical[:3, :3])),
        "convention": "optical",
    }
    intrinsics = _intrinsics(element, attrs)
    if intrinsics is not None:
        declared["intrinsics"] = intrinsics
    return declared


def _pair(element: Element, attrs: dict[str, str], name: str) -> tuple[float, float] | None:
    if name not in attrs:
        return None
    a, b = numbers(element, attrs, name, 2)
    return float(a), float(b)


def _intrinsics(element: Element, attrs: dict[str, str]) -> dict[str, Any] | None:
    """``CameraIntrinsics`` keywords, or ``None`` without a resolution."""
    resolution = _pair(element, attrs, "resolution")
    if resolution is None:
        return None
    W, H = resolution
    if not (W >= 1 and H >= 1 and W == int(W) and H == int(H)):
        raise MJCFError(f'{element.where()}: resolution="{attrs["resolution"]}": two whole numbers')
    sensor = _pair(element, attrs, "sensorsize")
    if sensor is not None and sensor[0] > 0 and sensor[1] > 0:
        per_m = (W / sensor[0], H / sensor[1])  # pixels per metre
        focal = _pair(element, attrs, "focal")
        fx, fy = (
            (focal[0] * per_m[0], focal[1] * per_m[1])
            if focal is not None
            else _pair(element, attrs, "focalpixel") or (0.0, 0.0)
        )
        principal = _pair(element, attrs, "principal")
        px, py = (
            (principal[0] * per_m[0], principal[1] * per_m[1])
            if principal is not None
            else _pair(element, attrs, "principalpixel") or (0.0, 0.0)
        )
        if not (fx > 0 and fy > 0):
            raise MJCFError(f"{element.where()}: sensorsize without a positive focal length")
    else:
        fovy = float(numbers(element, attrs, "fovy", 1)[0]) if "fovy" in attrs else DEFAULT_FOVY_DEG
        if not 0 < fovy < 180:
            raise MJCFError(f'{element.where()}: fovy="{attrs["fovy"]}" must be in (0, 180) deg')
        fy = H / 2.0 / math.tan(math.radians(fovy) / 2.0)
        fx, px, py = fy, 0.0, 0.0
    return {
        "fx": fx, "fy": fy, "cx": (W - 1) / 2.0 - px, "cy": (H - 1) / 2.0 - py,
        "width": int(W), "height": int(H),
    }  # fmt: skip
